"""Training loop: collect rollouts from a gymnasium vector env, update PPO, log, checkpoint, resume.

The env must autoreset in SAME_STEP mode (gymnasium 1.x): when an episode ends, ``step`` returns the
first observation of the next one and the last one in ``infos["final_obs"]`` (masked by
``infos["_final_obs"]``). ``N`` is the number of envs, ``D`` the observation size, ``A`` the action size.
Rollouts come from a ``Sampling`` (``exorl.ppo.sampler``): this process's env by default, or the
workers of a Ray cluster (``exorl.distributed``); the update is the same either way.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import gymnasium as gym
import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

from .algorithm import PPO
from .checkpoint import (RESUME_KEYS, CheckpointError, check_sizes, checkpoint_name, checkpoints,
                         load_checkpoint, save_checkpoint)
from .config import PPOConfig
from .models import ActorCritic
from .normalizer import ObsNormalizer
from .sampler import REWARD_TERMS, EpisodeTracker, LocalSampling, RolloutResult, Sampling
from .storage import RolloutStorage
from .symmetry import Mirror


class DeferredInterrupts:
    """Context manager turning SIGINT (Ctrl-C) and SIGTERM into a request that ``check`` raises as
    ``KeyboardInterrupt`` at a safe point (between env steps, after a whole update); a second signal
    raises at once. Outside the main thread it installs nothing and ``check`` never raises."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> "DeferredInterrupts":
        self.requested = False
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if a signal arrived."""
        if self.requested:
            raise KeyboardInterrupt

    def __exit__(self, *exc: Any) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()


class OnPolicyRunner:
    """PPO on a ``gymnasium.vector.VectorEnv`` with running observation normalisation.

    Checkpoints ``out_dir/model_<updates>.pt`` every ``save_every`` updates and at the end
    (also on Ctrl-C); TensorBoard event files go to ``out_dir`` too.

    Args:
        env: vector env with Box observation (D,) and Box action (A,) spaces, SAME_STEP autoreset,
            ``cfg.num_envs`` envs, or a list of such envs that are blocks of the run's envs in global
            env order (``first_env``), pipelined by ``LocalSampling``. Actions are clipped to the
            action space's bounds before stepping. With ``sampling`` given, only the spaces of
            ``env`` are used (it may have any number of envs).
        cfg: PPO hyper-parameters.
        out_dir: run folder.
        device: torch device for the networks and the rollout buffer.
        torch_threads: ``torch.set_num_threads`` value; keep it small so the env's own threads get
            the remaining cores.
        save_every: checkpoint interval in updates.
        progress: show a tqdm progress bar: always (True), never (False) or only when stderr is a
            terminal (None).
        reward_terms: names of the columns of ``infos["reward_terms"]`` when the env reports it.
        on_update: called after each update's logging with ``(runner, scalars)``, ``scalars`` being
            the values written to TensorBoard (``losses/...``, ``episode/...``, ``time/...``, ...);
            before the checkpoint of that update, so what it stores in ``runner.timings`` is saved.
        metadata: saved in every checkpoint under ``"run"`` (plain values only: the run's env
            config name, its resolved env TOML, ...).
        sampling: where the rollouts come from (``cfg.num_envs`` envs in all); default
            ``LocalSampling`` of ``env`` (its blocks).
    """

    def __init__(self, env: gym.vector.VectorEnv | Sequence[gym.vector.VectorEnv], cfg: PPOConfig, out_dir: str | os.PathLike, *,
                 device: str | torch.device = "cpu", torch_threads: int = 1, save_every: int = 50,
                 progress: bool | None = True, reward_terms: Sequence[str] = REWARD_TERMS,
                 on_update: Callable[["OnPolicyRunner", dict[str, float]], None] | None = None,
                 metadata: dict[str, Any] | None = None, sampling: Sampling | None = None) -> None:
        blocks = list(env) if isinstance(env, Sequence) else [env]
        for block in blocks:
            mode = block.metadata.get("autoreset_mode")
            if mode is not None and mode != gym.vector.AutoresetMode.SAME_STEP:
                raise ValueError(f"the env autoresets in mode {mode}; the runner needs SAME_STEP")
        env = blocks[0]
        num_envs = sum(b.num_envs for b in blocks) if sampling is None else sampling.num_envs
        if num_envs != cfg.num_envs:
            raise ValueError(f"the env has {num_envs} envs, the config's num_envs is {cfg.num_envs}")
        torch.set_num_threads(torch_threads)
        torch.manual_seed(cfg.seed)
        self.env = env
        self.cfg = cfg
        self.out_dir = Path(out_dir)
        self.device = torch.device(device)
        self.save_every = save_every
        self.progress = progress
        self.reward_terms = tuple(reward_terms)
        self.on_update = on_update
        self.metadata = dict(metadata or {})
        self.obs_dim = int(np.prod(env.single_observation_space.shape))
        self.action_dim = int(np.prod(env.single_action_space.shape))
        self.action_low = env.single_action_space.low
        self.action_high = env.single_action_space.high

        self.model = ActorCritic(self.obs_dim, self.action_dim, cfg.actor_hidden, cfg.critic_hidden,
                                 cfg.init_log_std, cfg.actor_output_gain).to(self.device)
        self.normalizer = ObsNormalizer(self.obs_dim, clip=cfg.obs_clip).to(self.device)
        mirror = Mirror(self.normalizer, self.device) if cfg.symmetry_coef > 0.0 else None
        self.ppo = PPO(self.model, cfg, mirror)
        self.storage = RolloutStorage(cfg.num_steps, cfg.num_envs, self.obs_dim, self.action_dim, self.device)
        self.episodes = EpisodeTracker(cfg.num_envs)
        self.global_step = 0
        """Env samples (all envs) used in completed updates."""
        self.num_updates = 0
        """Completed PPO updates."""
        self.interrupts = DeferredInterrupts()
        self.sampling = sampling if sampling is not None else LocalSampling(
            blocks, cfg.seed, self.reward_terms, on_step=self.interrupts.check,
            noise_correlation=cfg.noise_correlation)
        self.timings = {"sample_s": 0.0, "env_s": 0.0, "update_s": 0.0}
        """Cumulative wall time: rollouts (``sample_s``, of which ``env_s`` inside ``env.step``, the
        mean over the blocks of envs) and GAE + PPO updates (``update_s``); carried over on resume."""

    # ## Checkpoints

    def save(self) -> Path:
        """Write ``out_dir/model_<num_updates>.pt`` atomically and return its path."""
        return save_checkpoint(self.out_dir / checkpoint_name(self.num_updates), {
            "model": self.model.state_dict(),
            "obs_normalizer": self.normalizer.state_dict(),
            "optimizer": self.ppo.optimizer.state_dict(),
            "global_step": self.global_step,
            "num_updates": self.num_updates,
            "timings": dict(self.timings),
            "config": self.cfg.to_dict(),
            "obs_dim": self.obs_dim,
            "action_dim": self.action_dim,
            "run": self.metadata,
        })

    def load(self, path: str | os.PathLike | None = None) -> Path:
        """Restore networks, normaliser, optimiser (with its learning rate), step counters and
        timings from ``path``, by default from the newest checkpoint in ``out_dir`` that reads back
        whole (a newer one that does not, truncated or corrupt, is named on stderr and skipped);
        raise ``CheckpointError`` when there is none or it does not fit this env and config."""
        candidates = [Path(path)] if path is not None else checkpoints(self.out_dir)[::-1]
        if not candidates:
            raise CheckpointError(f"no checkpoint to resume from in {self.out_dir}")
        for i, path in enumerate(candidates):
            try:
                data = load_checkpoint(path, map_location=self.device)
                missing = [k for k in RESUME_KEYS if k not in data]
                if missing:
                    raise CheckpointError(f"checkpoint {path} lacks {', '.join(missing)}: it holds a policy, not a run to resume")
                break
            except CheckpointError as e:
                if i + 1 == len(candidates):
                    raise
                print(f"{e}; trying the checkpoint before it, {candidates[i + 1]}", file=sys.stderr)
        self.init_weights(data, path)  # checks the observation and action sizes
        try:
            self.ppo.optimizer.load_state_dict(data["optimizer"])
            global_step, num_updates = int(data["global_step"]), int(data["num_updates"])
            self.timings.update({k: float(v) for k, v in data["timings"].items()})
        except (RuntimeError, KeyError, ValueError, TypeError, AttributeError) as e:
            raise CheckpointError(f"checkpoint {path} does not fit this model: {e}") from e
        self.global_step, self.num_updates = global_step, num_updates
        return path

    def init_weights(self, data: dict[str, Any], path: str | os.PathLike) -> None:
        """Take the networks (with the action std) and observation normaliser from checkpoint
        ``data`` (read from ``path``: a full ``model_*.pt`` or a shipped slim policy); optimiser,
        step counters and timings are left as they are. ``CheckpointError`` when it does not fit
        this model."""
        check_sizes(data, path, self.obs_dim, self.action_dim)
        try:
            self.model.load_state_dict(data["model"])
            self.normalizer.load_state_dict(data["obs_normalizer"])
        except (RuntimeError, KeyError, ValueError) as e:
            raise CheckpointError(f"checkpoint {path} does not fit this model: {e}") from e

    # ## Training

    def _collect(self) -> tuple[torch.Tensor, dict[str, float]]:
        """Sample one rollout into the storage (normaliser and policy fixed), then merge its
        observations into the normaliser and its episodes into the window; return ``V(obs[T])``
        (N,) and the per-step means of the reward and of each reward term."""
        results: list[RolloutResult] = self.sampling.sample(self.num_updates, self.model, self.normalizer,
                                                            self.storage)
        for r in results:
            self.normalizer.merge(r.obs_moments)
        for _, _, *episode in sorted(e for r in results for e in r.episodes):
            self.episodes.finished.append(tuple(episode))
        self.timings["env_s"] += sum(r.env_s for r in results) / len(results)
        samples = self.cfg.rollout_size
        means = {"reward/total": sum(r.reward_sum for r in results) / samples}
        if all(r.term_sums is not None for r in results):
            terms = sum(r.term_sums for r in results) / samples
            means |= {f"reward/{n}": float(v) for n, v in zip(self.reward_terms, terms)}
        return torch.cat([r.last_values for r in results]).to(self.device), means

    def learn(self) -> dict[str, Any]:
        """Train until ``cfg.total_steps`` samples (continuing from the counters after ``load``).
        Ctrl-C or SIGTERM stops at the next env step, or after the update under way, and saves a
        checkpoint of the updates completed; a second one stops at once (still saving).

        Returns:
            ``global_step``, ``num_updates``, ``interrupted``, ``checkpoint`` (path), the timings
            (``sample_s``, ``env_s``, ``update_s``, ``sample_fraction``), the last update's losses and
            the episode statistics of the last 100 episodes (``return``, ``length``, ``fall_rate``).
        """
        cfg = self.cfg
        torch.manual_seed(cfg.seed + self.num_updates)
        writer = SummaryWriter(str(self.out_dir))
        bar = tqdm(total=cfg.total_steps, initial=self.global_step, unit="sample", dynamic_ncols=True,
                   disable=None if self.progress is None else not self.progress)
        for m in self.sampling.reset(cfg.seed + self.num_updates):
            self.normalizer.merge(m)
        stats: dict[str, float] = {}
        saved_at = -1
        interrupted = False
        try:
            with self.interrupts:
                while self.global_step < cfg.total_steps:
                    t0 = time.perf_counter()
                    last_values, reward_means = self._collect()
                    t1 = time.perf_counter()
                    self.storage.compute_returns(last_values, cfg.gamma, cfg.gae_lambda)
                    stats = self.ppo.update(self.storage, self.global_step / cfg.total_steps)
                    t2 = time.perf_counter()
                    self.timings["sample_s"] += t1 - t0
                    self.timings["update_s"] += t2 - t1
                    self.global_step += cfg.rollout_size
                    self.num_updates += 1
                    self._log(writer, bar, stats, reward_means, cfg.rollout_size / (t2 - t0), t1 - t0, t2 - t1)
                    if self.num_updates % self.save_every == 0:
                        self.save()
                        saved_at = self.num_updates
                    self.interrupts.check()
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
            writer.close()
        path = self.save() if saved_at != self.num_updates else self.out_dir / checkpoint_name(saved_at)
        return {"global_step": self.global_step, "num_updates": self.num_updates,
                "interrupted": interrupted, "checkpoint": path, **self.timings,
                "sample_fraction": self.sample_fraction, **stats, **self.episodes.stats()}

    @property
    def sample_fraction(self) -> float:
        """Share of the training wall time spent collecting rollouts (the rest is updating)."""
        total = self.timings["sample_s"] + self.timings["update_s"]
        return self.timings["sample_s"] / total if total else 0.0

    def _log(self, writer: SummaryWriter, bar: tqdm, stats: dict[str, float],
             reward_means: dict[str, float], sps: float, sample_s: float, update_s: float) -> None:
        """Write one update's scalars to TensorBoard and the progress bar."""
        step = self.global_step
        episodes = self.episodes.stats()
        scalars = {
            "losses/policy": stats["policy_loss"], "losses/value": stats["value_loss"],
            "losses/entropy": stats["entropy"], "losses/mirror": stats["mirror_loss"], "policy/approx_kl": stats["approx_kl"],
            "policy/clip_fraction": stats["clip_fraction"], "policy/learning_rate": stats["learning_rate"],
            "policy/action_std": stats["action_std"], "perf/samples_per_s": sps,
            "time/sample_s": sample_s, "time/update_s": update_s, "time/sample_fraction": self.sample_fraction,
            **reward_means, **{f"episode/{k}": v for k, v in episodes.items()},
        }
        for tag, value in scalars.items():
            writer.add_scalar(tag, value, step)
        if self.on_update is not None:
            self.on_update(self, scalars)
        bar.update(self.cfg.rollout_size)
        postfix = {"sps": f"{sps:.0f}"}
        if episodes:
            postfix |= {"ret": f"{episodes['return']:.1f}", "len": f"{episodes['length']:.0f}",
                        "fall": f"{episodes['fall_rate']:.2f}"}
        bar.set_postfix(postfix, refresh=False)


@torch.no_grad()
def evaluate_policy(env: gym.vector.VectorEnv, model: ActorCritic, normalizer: ObsNormalizer,
                    seed: int = 0) -> dict[str, np.ndarray]:
    """Play the first episode of every env of ``env`` (SAME_STEP autoreset) with the mean action
    ``model.act_deterministic`` and without updating ``normalizer``.

    Returns:
        ``return`` (N,) summed reward, ``length`` (N,) steps, ``fell`` (N,) bool (terminated, or
        ``infos["fell"]``) of each env's first episode.
    """
    device = next(model.parameters()).device
    n = env.num_envs
    low, high = env.single_action_space.low, env.single_action_space.high
    returns, lengths = np.zeros(n), np.zeros(n, dtype=np.int64)
    fell, done = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    obs, _ = env.reset(seed=seed)
    while not done.all():
        x = normalizer(torch.as_tensor(obs, dtype=torch.float32, device=device))
        actions = np.clip(model.act_deterministic(x).cpu().numpy(), low, high)
        obs, rewards, terminated, truncated, infos = env.step(actions)
        live = ~done
        returns[live] += rewards[live]
        lengths[live] += 1
        ended = live & (terminated | truncated)
        fell[ended] = (terminated | np.asarray(infos.get("fell", False), dtype=bool))[ended]
        done |= ended
    return {"return": returns, "length": lengths, "fell": fell}
