"""`exorl evaluate`: deterministic rollouts of a controller in the batched env (``exorl.rollout``),
the paper's statistics (``summary.json``, ``exorl.statistics``), its figures (PNG, ``exorl.plots``)
and a Foxglove-ready MCAP log of environment 0 (written by the core: ``exorl._core.write_mcap``).

Controllers: ``policy`` (the checkpoint's mean action, clipped to the action bounds) and
``pd-reference`` (no learning: residual action 0, i.e. the PD targets are the reference pose).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import exorl
from exorl import _core
from exorl.config import overrides_json, parse_assignments, protocol
from exorl.distributed import LOCAL, address_help
from exorl.policy_io import RUN_CONFIG, EvaluationError, check_interface, load_for_env, training_overrides
from exorl.rollout import collect
from exorl.statistics import push_recovery, summarize

CONTROLLERS = ("policy", "pd-reference")


@dataclass
class EvaluateOptions:
    """Evaluate a controller: deterministic rollouts, summary.json, figures and rollout.mcap in --out."""

    out: str = field(metadata={"help": "output folder (created)"})
    checkpoint: str | None = field(default=None, metadata={"help": "model_<updates>.pt of a run folder (policy controller)"})
    controller: str = field(default="policy", metadata={"help": "policy | pd-reference (plain PD tracking of the reference, no learning)"})
    config: str | None = field(default=None, metadata={"help": "env preset; default: the training's, else case1"})
    protocol: str | None = field(default=None, metadata={
        "help": "a named protocol of presets.toml (success | validation): its envs, randomization, cycles and "
                "seed, where those options are not given"})
    envs: int | None = field(default=None, metadata={"help": "environments, one episode each (default 200)"})
    randomization: str | None = field(default=None, metadata={"help": "dynamics randomization ranges: none | train | test (default test)"})
    perturbation_scale: float | None = field(default=None, metadata={"help": "scale of the perturbation forces (1.75 = robustness test); default: the preset's"})
    cycles: int | None = field(default=None, metadata={"help": "squat cycles per episode (default 3)"})
    motion: str | None = field(default=None, metadata={
        "help": "reference motion; default: the policy's training motion when its run metadata says, else the preset's"})
    seed: int | None = field(default=None, metadata={"help": "seed of the environments' randomization and perturbations (default 0)"})
    env: list[str] = field(default_factory=list, metadata={
        "help": "further env overrides KEY=VALUE (make_vec keywords or dotted keys such as pd.kp), over "
                "everything above; a policy refuses any that changes its interface"})
    threads: int = field(default=0, metadata={"help": "threads of the batched env (0: all cores)"})
    mcap: bool = field(default=True, metadata={"help": "write rollout.mcap of environment 0"})
    figures: bool = field(default=True, metadata={"help": "write the PNG figures"})
    progress: bool | None = field(default=None, metadata={
        "help": "show a progress bar (default: only when stderr is a terminal)"})
    ray: str | None = field(default=None, metadata={
        "const": LOCAL, "help": address_help("shard the episodes over Ray tasks, with the summary of an unsharded run")})
    workers: int = field(default=2, metadata={"help": "shards of the episodes (with --ray), one Ray task each"})
    worker_cpus: int = field(default=1, metadata={"help": "CPUs of each shard's task, its env threads (with --ray)"})


def env_overrides(opts: EvaluateOptions, training: dict[str, Any]) -> dict[str, Any]:
    """The evaluation env's overrides: the policy's ``training_overrides`` (interface and training
    motion), then the conditions (``opts.motion`` over the training motion), then ``opts.env``."""
    overrides: dict[str, Any] = dict(training)
    overrides |= {"randomization": opts.randomization, "episode_cycles": opts.cycles, "rsi": False,
                  "num_threads": opts.threads}
    if opts.perturbation_scale is not None:
        overrides["perturbation_scale"] = opts.perturbation_scale
    if opts.motion is not None:
        overrides["motion"] = opts.motion
    if opts.controller == "pd-reference":
        overrides.pop("action.mode", None)
        overrides["action_mode"] = "residual"
    return overrides | parse_assignments(opts.env, "env")


#: What an evaluation without a protocol runs where its options are not given.
DEFAULT_CONDITIONS = {"envs": 200, "randomization": "test", "cycles": 3, "seed": 0}


def with_protocol(opts: EvaluateOptions) -> EvaluateOptions:
    """``opts`` with its unset conditions (envs, randomization, cycles, seed) from ``opts.protocol``
    (``exorl.config.protocol``), else from ``DEFAULT_CONDITIONS``."""
    base = DEFAULT_CONDITIONS | (protocol(opts.protocol) if opts.protocol is not None else {})
    unset = {k: v for k, v in base.items() if getattr(opts, k) is None}
    return dataclasses.replace(opts, **unset)


def run(opts: EvaluateOptions) -> int:
    """Evaluate and write everything into ``opts.out``; print the headline numbers."""
    opts = with_protocol(opts)
    if opts.controller not in CONTROLLERS:
        raise EvaluationError(f"--controller {opts.controller!r} is not one of {', '.join(CONTROLLERS)}")
    if opts.envs < 1 or opts.cycles < 1:
        raise EvaluationError("--envs and --cycles must be >= 1")
    info = exorl.model_info(opts.config or "case1")
    policy = None
    config = opts.config or "case1"
    training: dict[str, Any] = {}
    if opts.controller == "policy":
        policy = load_for_env(opts.checkpoint, int(info["obs_dim"]), int(info["action_dim"]))
        config = opts.config or policy.training.config or "case1"
        training = training_overrides(policy.training)
        if policy.training.resolved is None:
            print(f"exorl evaluate: warning: {opts.checkpoint} says nothing of its training env (no run "
                  f"metadata, no {RUN_CONFIG} beside it); using {config}'s action settings"
                  + (f" with its PPO config's {training}" if training else ""),
                  file=sys.stderr)
    overrides = env_overrides(opts, training)
    resolved = exorl.resolve_config(config, **overrides)
    default_contact = exorl.resolve_config(config)["contact"]["model"]
    if resolved["contact"]["model"] != default_contact:
        trained = "the contact model the policy was trained on" if "contact.model" in training else "as asked"
        print(f"exorl evaluate: on {resolved['contact']['model']} foot contacts ({trained}; "
              f"the default is {default_contact})", file=sys.stderr)
    if policy is not None:
        check_interface(opts.checkpoint, policy.training, resolved)
    # sharded over Ray, this process's env only gives the action size and the episode length
    env = exorl.make_vec(config, num_envs=opts.envs if opts.ray is None else 1, seed=opts.seed, **overrides)
    action_dim = env.single_action_space.shape[0]
    act = policy.act if policy is not None else lambda obs: np.zeros((obs.shape[0], action_dim), np.float32)
    region = resolved["stable_region"]
    control_hz = float(resolved["sim"]["control_hz"])
    steps_per_cycle = env.episode_steps // opts.cycles
    t0 = time.perf_counter()
    try:
        if opts.ray is None:
            rollout = collect(env, act, opts.seed, steps_per_cycle, control_hz, opts.progress)
        else:
            from exorl.distributed.evaluation import collect_sharded

            rollout = collect_sharded(opts.ray, config, overrides, opts.envs, opts.workers, opts.worker_cpus,
                                      policy, opts.seed, steps_per_cycle, control_hz)
    finally:
        env.close()
    wall = time.perf_counter() - t0

    out = Path(opts.out)
    out.mkdir(parents=True, exist_ok=True)
    info = exorl.model_info(config)
    summary = {
        "config": config, "overrides": overrides, "controller": opts.controller,
        "checkpoint": str(opts.checkpoint) if policy is not None else None,
        "training_env_source": policy.training.source if policy is not None else None,
        "protocol": opts.protocol, "seed": opts.seed, "randomization": opts.randomization,
        "perturbation_scale": float(resolved["perturbation"]["scale"]),
        "human": bool(resolved["human"]["enabled"]), "cycles": opts.cycles,
        "steps_per_cycle": steps_per_cycle, "control_hz": control_hz, "stable_region": region,
        "contact_model": resolved["contact"]["model"],
        **summarize(rollout, region, list(info["joint_names"])),
        "cop_in_region_after_push": push_recovery(rollout, resolved["perturbation"]),
        "rollout_wall_s": wall,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    files = [out / "summary.json"]
    if opts.figures:
        from exorl import plots
        files += plots.write_all(rollout, summary, list(info["joint_names"]), out)
    if opts.mcap:
        meta = {k: summary[k] for k in ("config", "controller", "checkpoint", "seed", "randomization",
                                        "perturbation_scale", "cycles")} | {"overrides": overrides}
        _core.write_mcap(out / "rollout.mcap", config, overrides_json(overrides), rollout.env0,
                         {k: json.dumps(v) for k, v in meta.items()})
        files.append(out / "rollout.mcap")
    cop = summary["cop_in_region_fraction"]
    print(f"{config} {opts.controller}: {opts.envs} episodes of {opts.cycles} cycles in {wall:.1f} s; "
          f"fall rate {summary['fall_rate']:.3f}; CoP in S left {cop['left']:.3f} right {cop['right']:.3f} "
          f"both {cop['both']:.3f}; mean reward {summary['reward_mean']:.3f}")
    if summary["falls"]:
        print("  falls by reason: " + ", ".join(f"{k} {v}" for k, v in summary["falls_by_reason"].items() if v))
        print("  falls by tip direction: " + ", ".join(f"{k} {v}" for k, v in summary["falls_by_direction"].items() if v))
    after = summary["cop_in_region_after_push"]
    if after:
        low = int(np.argmin(np.add(after["left"], after["right"])))
        print(f"  CoP in S after a push (left / right): lowest {after['left'][low]:.3f} / {after['right'][low]:.3f} "
              f"at {1000 * after['time_s'][low]:.0f} ms, {after['left'][-1]:.3f} / {after['right'][-1]:.3f} "
              f"at {1000 * after['time_s'][-1]:.0f} ms")
    for f in files:
        print(f"  wrote {f}")
    return 0



def summary_of(opts: EvaluateOptions) -> dict[str, Any]:
    """Run ``opts`` without its printout and return the summary it wrote (for tools that tabulate
    many evaluations)."""
    with contextlib.redirect_stdout(io.StringIO()):
        run(opts)
    return json.loads((Path(opts.out) / "summary.json").read_text())

__all__ = ["EvaluateOptions", "EvaluationError", "run", "summary_of"]
