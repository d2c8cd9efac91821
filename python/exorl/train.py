"""`exorl train`: PPO on a squat env preset, with a run folder a researcher can come back to.

The run folder holds ``config.toml`` (the run's names and seed, the PPO settings and the resolved env
config; written atomically), TensorBoard events, ``curve.csv`` (the learning curve) and checkpoints
``model_<updates>.pt`` (every ``--save-every`` updates, at the end and on Ctrl-C or SIGTERM).
``--resume`` continues the run in ``--out`` from its last checkpoint: networks, optimiser, normaliser,
step counters and timings; options not given on the command line come from the run's ``config.toml``.
``--ray [ADDRESS]`` samples the rollouts on ``--workers`` Ray actors of ``--envs-per-worker`` envs
each (``exorl.distributed``, docs/cluster.md); the run folder and the update are those of a
single-process run with as many envs.
``--init-from CHECKPOINT`` starts a new run (a fine-tune) from another run's checkpoint or a shipped
``policy.pt``: its networks, action std and normaliser, its preset and PPO settings (env overrides
included) unless given, a fresh optimiser and counters; the env must keep the checkpoint's interface
(``exorl.policy_io.INTERFACE_KEYS``), except the keys ``--allow-interface-change`` names.

Threads: the env steps its envs on ``--env-threads`` rayon threads (0 = one per core) and torch uses
``--torch-threads`` (default 1) for inference and updates. The two phases alternate, so the env gets
every core while it samples. Measured on the 2-core machine (fast preset, 32 envs, 16k samples):
env 2 / torch 1 threads 900-1050 samples/s, env 2 / torch 2 810, env 1 / torch 1 610, env 1 / torch 2
240 (torch's spinning threads fight the env's); a 4096-sample update (5 epochs) takes 0.38 s on one
torch thread and 0.48 s on two, and sampling is ~92 % of the wall time.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import exorl
from exorl import ConfigError
from exorl.atomic import write_atomic
from exorl.config import parse_assignments
from exorl.distributed import LOCAL, address_help
from exorl.policy_io import flat

#: Columns of ``curve.csv``, one row every ``--curve-every`` updates (and after the last one).
CURVE_COLUMNS = ("update", "samples", "wall_s", "samples_per_s", "return", "length", "fall_rate",
                 "reward_per_step", "reward_cop", "sample_fraction", "learning_rate", "action_std",
                 "approx_kl", "mirror_loss")

#: Env config tables that change what the policy's outputs mean: a run cannot resume across them.
FIXED_ON_RESUME = ("action.",)


@dataclass
class TrainOptions:
    """Train a PPO controller. The run folder gets config.toml, TensorBoard events, curve.csv and
    checkpoints model_<updates>.pt; --resume continues it from its last checkpoint."""

    config: str | None = field(default=None, metadata={
        "help": "env preset: case1, case2, case2_smooth or case3 (default case1; with --resume, the run's)"})
    preset: str | None = field(default=None, metadata={
        "help": "PPO preset of presets.toml: fast or paper (default fast; with --resume, the run's)"})
    total_steps: int | None = field(default=None, metadata={
        "help": "env samples (all envs) in the whole training, resumed parts included (default: the preset's)"})
    num_envs: int | None = field(default=None, metadata={
        "help": "parallel envs (default: the preset's); must divide the rollout size"})
    out: str | None = field(default=None, metadata={
        "help": "run folder (default runs/<config>_<preset>_s<seed>_<date-time>)"})
    resume: bool = field(default=False, metadata={
        "help": "continue the run in --out from its last checkpoint (optimiser, normaliser, counters)"})
    init_from: str | None = field(default=None, metadata={
        "help": "start a new run from this checkpoint (a model_*.pt or a shipped policy.pt): its networks, "
                "action std and normaliser, its preset and PPO settings unless given; fresh optimiser and counters"})
    allow_interface_change: list[str] = field(default_factory=list, metadata={
        "help": "with --init-from: interface keys the fine-tune may change (e.g. action.filter_cutoff_hz); "
                "the others must match the checkpoint's"})
    seed: int | None = field(default=None, metadata={
        "help": "seed of torch and of the envs (default 0; with --resume, the run's)"})
    env: list[str] = field(default_factory=list, metadata={
        "help": "env overrides KEY=VALUE (make_vec keywords such as action_mode, or dotted keys such as "
                "reward.sigma_p; values read as JSON when they parse, else as strings), over the preset's"})
    ppo: list[str] = field(default_factory=list, metadata={
        "help": "PPO overrides KEY=VALUE (PPOConfig fields, e.g. learning_rate=3e-4), over the preset's"})
    torch_threads: int | None = field(default=None, metadata={
        "help": "torch threads for inference and updates (default 1; with --resume, the run's)"})
    env_threads: int | None = field(default=None, metadata={
        "help": "rayon threads stepping the envs; 0 = one per core (default 0; with --resume, the run's)"})
    env_blocks: int | None = field(default=None, metadata={
        "help": "blocks the envs are stepped in, each stepping while the policy acts for another, "
                "the env threads shared among them; 1 = the envs and the policy take turns; the rollouts "
                "are the same either way (default 2; with --resume, the run's)"})
    save_every: int | None = field(default=None, metadata={
        "help": "updates between checkpoints (default 50; with --resume, the run's)"})
    curve_every: int | None = field(default=None, metadata={
        "help": "updates between rows of curve.csv (default 5; with --resume, the run's)"})
    progress: bool | None = field(default=None, metadata={
        "help": "show the progress bar (default: only when stderr is a terminal)"})
    ray: str | None = field(default=None, metadata={
        "const": LOCAL, "help": address_help("sample on Ray workers")})
    workers: int = field(default=2, metadata={"help": "Ray workers (with --ray), each a Ray actor owning a block of envs"})
    envs_per_worker: int | None = field(default=None, metadata={
        "help": "envs of each Ray worker (with --ray; sets --num-envs to workers x this; default: num_envs / workers)"})
    worker_cpus: int = field(default=1, metadata={
        "help": "CPUs each Ray worker reserves, its env threads (with --ray; --env-threads is for this process)"})


#: The run options kept in the ``[run]`` table of the run's ``config.toml`` (a resume reuses them
#: unless given again), each with its default and its least value.
RUN_OPTIONS = {"save_every": (50, 1), "curve_every": (5, 1), "torch_threads": (1, 1), "env_threads": (0, 0),
               "env_blocks": (2, 1)}


# ## Options and the run's config


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} {v!r} as TOML")


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def to_toml(data: Mapping[str, Any], prefix: str = "") -> str:
    """A small TOML writer for nested dicts of numbers, strings, booleans and lists of those."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, Mapping)]
    text = "\n".join(lines) + ("\n" if lines else "")
    for k, v in data.items():
        if isinstance(v, Mapping):
            name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
            text += f"\n[{name}]\n" + to_toml(v, name)
    return text


@dataclass
class RunPlan:
    """What one invocation trains: names, seed, PPO settings (their ``env`` = the env overrides), folder."""

    config: str
    preset: str
    seed: int
    cfg: Any  # PPOConfig
    out: Path
    saved: dict[str, Any] | None
    """The run folder's ``config.toml`` when resuming (None for a new run)."""
    init: dict[str, Any] | None = None
    """The ``--init-from`` checkpoint's contents (None without it)."""
    options: dict[str, int] = field(default_factory=dict)
    """The ``RUN_OPTIONS`` in force: given, else the resumed run's, else the defaults."""


def plan_run(opts: TrainOptions) -> RunPlan:
    """Resolve the options: preset (or, on resume, the run's saved settings), then ``--ppo``,
    ``--env``, ``--total-steps``, ``--num-envs``; check the run folder."""
    from exorl.ppo import PPOConfig, latest_checkpoint
    from exorl.ppo.checkpoint import CheckpointError, load_checkpoint

    saved, init = None, None
    if opts.init_from is not None:
        if opts.resume:
            raise ConfigError("--init-from starts a new run; --resume continues one: give one of them")
        try:
            init = load_checkpoint(opts.init_from)
        except CheckpointError as e:
            raise ConfigError(f"--init-from: {e}") from e
    if opts.resume:
        if opts.out is None:
            raise ConfigError("--resume needs --out, the run folder to continue")
        out = Path(opts.out)
        if latest_checkpoint(out) is None:
            raise ConfigError(f"--resume: no checkpoint model_*.pt in {out}")
        path = out / "config.toml"
        if path.is_file():
            import tomllib

            try:
                saved = tomllib.loads(path.read_text())
            except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
                raise ConfigError(f"--resume: cannot read the run's settings {path}: {e}") from e
    run = (saved or {}).get("run", {}) or (init or {}).get("run", {})
    for name in ("config", "preset"):
        given = getattr(opts, name)
        if saved is not None and given is not None and given != run.get(name):
            raise ConfigError(f"--resume: the run in {opts.out} was trained with --{name} "
                              f"{run.get(name)!r}, not {given!r}")
    config = opts.config or run.get("config", "case1")
    preset = opts.preset or run.get("preset", "fast")
    seed = opts.seed if opts.seed is not None else (int(run.get("seed", 0)) if saved is not None else 0)

    if saved is not None:
        ppo = dict(saved["ppo"])
    elif init is not None and opts.preset is None:
        ppo = dict(init["config"])
    else:
        ppo = exorl.ppo_preset(preset)
    ppo |= parse_assignments(opts.ppo, "ppo")
    ppo["env"] = dict(ppo.get("env", {})) | parse_assignments(opts.env, "env")
    for key in ("num_threads", "batch.num_threads"):  # a speed knob: --env-threads
        ppo["env"].pop(key, None)
    if opts.total_steps is not None:
        ppo["total_steps"] = opts.total_steps
    if opts.num_envs is not None:
        ppo["num_envs"] = opts.num_envs
    if opts.ray is not None and opts.envs_per_worker is not None:
        if opts.num_envs is not None and opts.num_envs != opts.workers * opts.envs_per_worker:
            raise ConfigError(f"--num-envs {opts.num_envs} is not --workers x --envs-per-worker")
        ppo["num_envs"] = opts.workers * opts.envs_per_worker
    ppo["seed"] = seed
    try:
        cfg = PPOConfig.from_dict(ppo)
    except ValueError as e:
        raise ConfigError(f"PPO settings: {e}") from e
    saved_run = (saved or {}).get("run", {})
    options = {}
    for name, (default, least) in RUN_OPTIONS.items():
        value = getattr(opts, name)
        options[name] = value if value is not None else saved_run.get(name, default)
        if not isinstance(options[name], int) or options[name] < least:
            raise ConfigError(f"--{name.replace('_', '-')} must be a whole number >= {least}, got {options[name]!r}")

    if opts.out is None:
        out = Path("runs") / f"{config}_{preset}_s{seed}_{time.strftime('%Y%m%d-%H%M%S')}"
    else:
        out = Path(opts.out)
        if not opts.resume and latest_checkpoint(out) is not None:
            raise ConfigError(f"{out} already holds a run; continue it with --resume or choose another --out")
    return RunPlan(config, preset, seed, cfg, out, saved, init, options)


def config_changes(saved: Mapping[str, Any], ppo: Mapping[str, Any], env: Mapping[str, Any]) -> list[str]:
    """Differences ``key: old -> new`` between a saved ``config.toml`` and this run's PPO and env
    configs (the env's thread count left out)."""
    old = flat({"ppo": saved.get("ppo", {}), "env": saved.get("env", {})})
    new = flat({"ppo": ppo, "env": env})
    keys = [k for k in dict.fromkeys([*old, *new]) if k != "env.batch.num_threads"]
    norm = lambda v: list(v) if isinstance(v, tuple) else v  # noqa: E731
    return [f"{k}: {old.get(k, '<unset>')!r} -> {new.get(k, '<unset>')!r}"
            for k in keys if norm(old.get(k)) != norm(new.get(k))]


# ## Learning curve


class CurveWriter:
    """Appends rows of ``CURVE_COLUMNS`` to ``curve.csv`` every ``every`` updates and keeps the
    run's cumulative wall time in ``runner.timings["wall_s"]`` (saved with each checkpoint)."""

    def __init__(self, path: Path, every: int, num_updates: int, wall_s: float) -> None:
        self.path = path
        self.every = max(1, every)
        self.start = time.perf_counter()
        self.wall_s0 = wall_s
        rows = self._rows(num_updates)  # drop rows of updates a resumed run will redo
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(CURVE_COLUMNS)
            w.writerows(rows)

    def _rows(self, num_updates: int) -> list[list[str]]:
        if not self.path.is_file():
            return []
        with open(self.path, newline="") as f:
            rows = list(csv.reader(f))
        return [r for r in rows[1:] if r and r[0].isdigit() and int(r[0]) <= num_updates]

    def __call__(self, runner: Any, scalars: Mapping[str, float]) -> None:
        wall = self.wall_s0 + time.perf_counter() - self.start
        runner.timings["wall_s"] = wall
        last = runner.global_step >= runner.cfg.total_steps
        if runner.num_updates % self.every and not last:
            return
        get = lambda k: scalars.get(k, float("nan"))  # noqa: E731
        row = [runner.num_updates, runner.global_step, f"{wall:.1f}", f"{get('perf/samples_per_s'):.0f}",
               f"{get('episode/return'):.2f}", f"{get('episode/length'):.1f}", f"{get('episode/fall_rate'):.3f}",
               f"{get('reward/total'):.4f}", f"{get('reward/cop'):.4f}", f"{get('time/sample_fraction'):.4f}",
               f"{get('policy/learning_rate'):.3g}", f"{get('policy/action_std'):.4f}",
               f"{get('policy/approx_kl'):.4g}", f"{get('losses/mirror'):.4g}"]
        with open(self.path, "a", newline="") as f:
            csv.writer(f).writerow(row)


# ## The command


def env_blocks(config: str, cfg: Any, seed: int, threads: int, blocks: int, full: bool) -> list[exorl.SquatVecEnv]:
    """The run's ``cfg.num_envs`` envs (one env when not ``full``: under Ray, where this process
    needs only the spaces) as up to ``blocks`` blocks of near-equal size in global env order,
    ``threads`` env threads (0 = one per core) shared among them."""
    total = cfg.num_envs if full else 1
    blocks = min(blocks, total)
    threads = threads or os.cpu_count() or 1
    sizes = [total // blocks + (k < total % blocks) for k in range(blocks)]
    starts = [sum(sizes[:k]) for k in range(blocks)]
    return [exorl.make_vec(config, num_envs=n, seed=seed, first_env=first, num_threads=max(1, threads // blocks), **cfg.env)
            for n, first in zip(sizes, starts)]


def run(opts: TrainOptions) -> int:
    """Train (or resume) as ``opts`` says; print the time split at the end. 0 on success, 130 when
    interrupted (after saving); a bad option or checkpoint raises an ``ExorlError``."""
    from exorl.ppo import OnPolicyRunner

    plan = plan_run(opts)
    cfg = plan.cfg
    # under Ray this process's env only gives the spaces and the resolved config
    blocks = env_blocks(plan.config, cfg, plan.seed, plan.options["env_threads"],
                        plan.options["env_blocks"] if opts.ray is None else 1, opts.ray is None)
    env = blocks[0]
    sampling, runner = None, None
    try:
        import tomllib

        env_config = tomllib.loads(env.config_toml)
        if plan.saved is not None:
            changes = config_changes(plan.saved, cfg.to_dict(), env_config)
            fixed = [c for c in changes if c.startswith(tuple(f"env.{p}" for p in FIXED_ON_RESUME))]
            if fixed:
                raise ConfigError("--resume: the action settings differ from the run's: " + "; ".join(fixed))
            for c in changes:
                print(f"resume: changed {c}", file=sys.stderr)
        if plan.init is not None:
            from exorl.policy_io import check_interface, find_training_env

            check_interface(opts.init_from, find_training_env(opts.init_from, plan.init), env_config,
                            allowed=opts.allow_interface_change)
        plan.out.mkdir(parents=True, exist_ok=True)
        meta = {"config": plan.config, "preset": plan.preset, "seed": plan.seed,
                "command": shlex.join(["exorl", "train", *sys.argv[2:]]) if sys.argv[1:2] == ["train"] else "",
                "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        if opts.init_from is not None:
            meta["init_from"] = str(opts.init_from)
        meta |= plan.options
        text = ("# written by `exorl train`: the run's settings, PPO config and resolved env config\n"
                + to_toml({"run": meta, "ppo": cfg.to_dict(), "env": env_config}))
        write_atomic(plan.out / "config.toml", lambda f: f.write(text.encode()))

        if opts.ray is not None:
            from exorl.distributed.training import RaySampling

            sampling = RaySampling(opts.ray, plan.config, cfg, opts.workers, opts.worker_cpus)
            print(f"sampling on {opts.workers} Ray workers x {sampling.envs_per_worker} envs", file=sys.stderr)
        runner = OnPolicyRunner(blocks, cfg, plan.out, torch_threads=plan.options["torch_threads"],
                                save_every=plan.options["save_every"], progress=opts.progress, sampling=sampling,
                                metadata={"config": plan.config, "preset": plan.preset, "seed": plan.seed,
                                          "env_toml": env.config_toml})
        if opts.resume:
            path = runner.load()  # a CheckpointError is reported by the command
            print(f"resuming {path} at {runner.global_step:,} samples, update {runner.num_updates}",
                  file=sys.stderr)
        elif opts.init_from is not None:
            runner.init_weights(plan.init, opts.init_from)
            print(f"starting from the networks and normaliser of {opts.init_from}", file=sys.stderr)
        runner.on_update = CurveWriter(plan.out / "curve.csv", plan.options["curve_every"], runner.num_updates,
                                       float(runner.timings.get("wall_s", 0.0)))
        print(f"training {plan.config} with preset {plan.preset} (seed {plan.seed}, {cfg.num_envs} envs, "
              f"env overrides {cfg.env or 'none'}) into {plan.out}", file=sys.stderr)

        step0, t0 = runner.global_step, time.perf_counter()
        result = runner.learn()  # Ctrl-C and SIGTERM stop it after saving
        elapsed = time.perf_counter() - t0
    finally:
        for block in blocks:
            block.close()
        # the runner's sampling (it made the local one), else a Ray sampling the runner never took
        owned = runner.sampling if runner is not None else sampling
        if owned is not None:
            owned.close()

    t = result
    total = t["sample_s"] + t["update_s"]
    share = lambda x: 100.0 * x / total if total else 0.0  # noqa: E731
    print(f"{'interrupted' if t['interrupted'] else 'done'}: {t['global_step']:,} samples, "
          f"{t['num_updates']} updates; this session {t['global_step'] - step0:,} samples in {elapsed:.0f} s "
          f"({(t['global_step'] - step0) / max(elapsed, 1e-9):.0f} samples/s)")
    print(f"wall time: sampling {share(t['sample_s']):.1f} % (of it inside env.step {share(t['env_s']):.1f} %), "
          f"updating {share(t['update_s']):.1f} %  [{t['sample_s']:.1f} s / {t['update_s']:.1f} s]")
    if "return" in t:
        print(f"last {len(runner.episodes.finished)} episodes: return {t['return']:.1f}, "
              f"length {t['length']:.1f}, fall rate {t['fall_rate']:.3f}")
    print(f"checkpoint: {t['checkpoint']}")
    return 130 if t["interrupted"] else 0
