"""Rollout collection, the one loop that fills PPO's rollout buffer, on this process or on a worker.

A run's ``N`` envs are numbered globally; a sampler steps a contiguous block of them, global envs
``first_env .. first_env + M``: all of them on a single machine, a share of them on each worker of a
cluster (``exorl.distributed``). So that ``K`` workers of ``M`` envs train on the same episodes as one
machine with ``K * M`` envs, nothing in a rollout depends on how the envs are split:

- each env's dynamics are seeded from the run seed and its global index (``first_env`` of
  ``exorl.SquatVecEnv``, ``exo_core::batch::env_seed``);
- each env's exploration noise is a counter-based hash of the run seed, the update, its global index,
  the step and the action component (``action_noise``), not draws from a shared generator, filtered
  in time (``correlate``) only by the env's own episode ends;
- the observation normaliser is held fixed during a rollout: every step is normalised with the
  statistics at the rollout's start, and the rollout's observations come back as ``Moments``, which
  the learner merges exactly (parallel mean and variance) before its update;
- the policy acts in float64 (a float64 copy of the networks, results stored as float32): float32
  matrix products round differently for different batch sizes, and the envs' dynamics amplify a
  last-bit difference in an action into another episode, while float64 results round to the same
  float32 whatever the batch.

``T`` steps per rollout, ``M`` envs of the block, ``D`` observation size, ``A`` action size.
"""

from __future__ import annotations

import copy
import math
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Callable, Generator, Protocol, Sequence

import gymnasium as gym
import numpy as np
import torch

from exorl.config import REWARD_TERMS  # the columns of infos["reward_terms"], logged as reward/<name>

from .models import ActorCritic
from .normalizer import Moments, ObsNormalizer
from .storage import RolloutStorage


_MASK64 = (1 << 64) - 1

StepResult = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]
"""What ``VectorEnv.step`` returns: obs, rewards, terminated, truncated, infos."""


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64's output function of each uint64 of ``x`` (wrapping arithmetic)."""
    z = x + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def action_noise(seed: int, update: int, first_env: int, num_envs: int, num_steps: int,
                 action_dim: int) -> torch.Tensor:
    """(T, M, A) float64 standard normal exploration noise of global envs ``first_env ..
    first_env + num_envs`` in rollout ``update`` of a run seeded ``seed``: Box-Muller of a
    SplitMix64 hash of (seed, update, global env, step, action component), so one env's noise is
    the same whichever block of envs it is stepped in."""
    key = _splitmix64(np.array([(seed * 0x100000001B3 + update) & _MASK64], dtype=np.uint64))
    envs = _splitmix64(key + np.arange(first_env, first_env + num_envs, dtype=np.uint64))
    counter = np.arange(num_steps * action_dim, dtype=np.uint64).reshape(num_steps, 1, action_dim)
    h = _splitmix64(envs[None, :, None] + counter * np.uint64(0xD1B54A32D192ED03))
    u1 = ((h >> np.uint64(32)).astype(np.float64) + 0.5) / 2.0**32
    u2 = ((h & np.uint64(0xFFFFFFFF)).astype(np.float64) + 0.5) / 2.0**32
    return torch.from_numpy(np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2))


def correlate(draws: torch.Tensor, previous: torch.Tensor, fresh: torch.Tensor, c: float) -> torch.Tensor:
    """One step of ``PPOConfig.noise_correlation``'s AR(1) filter: standard normal ``draws`` (M, A)
    and the last step's noise ``previous`` (M, A) -> this step's noise, ``c previous + sqrt(1 - c^2)
    draws``, or ``draws`` itself in the envs where ``fresh`` (M,) (an episode or a rollout starts)."""
    filtered = c * previous + math.sqrt(1.0 - c * c) * draws
    return torch.where(fresh[:, None], draws, filtered)


class EpisodeTracker:
    """Running return and length per env, and the last ``window`` finished episodes."""

    def __init__(self, num_envs: int, window: int = 100) -> None:
        self.returns = np.zeros(num_envs)
        self.lengths = np.zeros(num_envs, dtype=np.int64)
        self.finished: deque[tuple[float, int, bool]] = deque(maxlen=window)

    def step(self, rewards: np.ndarray, done: np.ndarray, fell: np.ndarray) -> list[tuple[int, float, int, bool]]:
        """Add one step: rewards (N,), done (N,) bool (terminated or truncated), fell (N,) bool;
        return the episodes it ended as (env, return, length, fell)."""
        self.returns += rewards
        self.lengths += 1
        ended = [(int(i), float(self.returns[i]), int(self.lengths[i]), bool(fell[i])) for i in np.flatnonzero(done)]
        self.finished.extend(e[1:] for e in ended)
        self.returns[done] = 0.0
        self.lengths[done] = 0
        return ended

    def stats(self) -> dict[str, float]:
        """Means over the window: ``return``, ``length``, ``fall_rate``; empty before any episode ends."""
        if not self.finished:
            return {}
        ret, length, fell = np.array(self.finished, dtype=np.float64).T
        return {"return": float(ret.mean()), "length": float(length.mean()), "fall_rate": float(fell.mean())}


@dataclass
class RolloutResult:
    """What a rollout of a block of envs gives the learner besides the filled storage."""

    obs_moments: Moments
    """Moments of the observations the envs returned (the normaliser's update)."""
    last_values: torch.Tensor
    """(M,) ``V(obs[T])``, the observation after the last step, for GAE."""
    episodes: list[tuple[int, int, float, int, bool]]
    """Episodes that ended, as (step, global env, return, length, fell), in step then env order."""
    reward_sum: float
    """Sum of the rewards over the T steps and M envs."""
    term_sums: np.ndarray | None
    """(terms,) sums of ``infos["reward_terms"]`` over steps and envs; None when the env has none."""
    env_s: float
    """Wall time inside ``env.step``."""


class RolloutSampler:
    """Collects rollouts of ``env``'s M envs, global envs ``first_env ..`` of a run, with a policy
    and an observation normaliser that are held fixed during each rollout (the learner updates
    them between rollouts). It keeps the envs' state and running episodes from one rollout to the next.

    Args:
        env: vector env with SAME_STEP autoreset, Box observation (D,) and action (A,) spaces.
            Actions are clipped to the action space's bounds before stepping.
        seed: the run seed (of the exploration noise).
        first_env: global index of ``env``'s first env.
        noise_correlation: ``PPOConfig.noise_correlation``.
        reward_terms: names of the columns of ``infos["reward_terms"]`` when the env reports it.
        on_step: called after every env step (the runner's interrupt check).
    """

    def __init__(self, env: gym.vector.VectorEnv, seed: int, first_env: int = 0,
                 reward_terms: Sequence[str] = REWARD_TERMS, on_step: Callable[[], None] | None = None,
                 noise_correlation: float = 0.0) -> None:
        self.env = env
        self.num_envs = env.num_envs
        self.seed = seed
        self.first_env = first_env
        self.noise_correlation = noise_correlation
        self.reward_terms = tuple(reward_terms)
        self.on_step = on_step
        self.action_dim = int(np.prod(env.single_action_space.shape))
        self.action_low = env.single_action_space.low
        self.action_high = env.single_action_space.high
        self.obs: np.ndarray | None = None
        """Raw observations the next rollout starts from (set by ``reset``)."""
        self.episodes = EpisodeTracker(env.num_envs)

    def reset(self, seed: int) -> Moments:
        """Reset the envs with ``seed`` (each env seeded from (seed, its global index)) and the
        running episodes; return the moments of the first observations."""
        self.obs, _ = self.env.reset(seed=seed)
        self.episodes = EpisodeTracker(self.env.num_envs)
        return Moments.of(torch.as_tensor(self.obs))

    def sample(self, update: int, model: ActorCritic, normalizer: ObsNormalizer,
               storage: RolloutStorage) -> RolloutResult:
        """Fill ``storage`` (T, M) with rollout number ``update`` (the noise's counter), acting
        with ``model`` on observations normalised by ``normalizer`` (not updated), from the
        observations the last rollout or ``reset`` left."""
        rollout = self.rollout(update, policy_copy(model), normalizer, storage)
        actions = next(rollout)
        while True:
            try:
                actions = rollout.send(_timed_step(self.env, actions))
            except StopIteration as done:
                return done.value

    @torch.no_grad()
    def rollout(self, update: int, policy: ActorCritic, normalizer: ObsNormalizer,
                storage: RolloutStorage) -> Generator[np.ndarray, tuple[StepResult, float], RolloutResult]:
        """``sample`` as a coroutine that leaves the stepping to its caller: it yields each step's
        env actions (M, A) and is sent back ``(env.step(actions), seconds the step took)``; it
        returns the ``RolloutResult``. ``policy`` is the float64 copy of the model
        (``policy_copy``), read only, so that blocks of envs may share it."""
        if self.obs is None:
            raise RuntimeError("RolloutSampler.sample before reset")
        device = storage.obs.device

        def normalize(x: np.ndarray) -> torch.Tensor:
            return normalizer(torch.as_tensor(x, dtype=torch.float64, device=device))

        noise = action_noise(self.seed, update, self.first_env, self.num_envs, storage.num_steps,
                             self.action_dim).to(device)
        storage.clear()
        moments = Moments(0.0, torch.zeros(0, dtype=torch.float64), torch.zeros(0, dtype=torch.float64))
        episodes: list[tuple[int, int, float, int, bool]] = []
        reward_sum, term_sums, env_s = 0.0, None, 0.0
        obs = normalize(self.obs)
        eps, fresh = noise[0], torch.ones(self.num_envs, dtype=torch.bool, device=device)
        for t in range(storage.num_steps):
            eps = correlate(noise[t], eps, fresh, self.noise_correlation)
            actions, log_probs, values = policy.act(obs, eps)
            env_actions = np.clip(actions.cpu().numpy(), self.action_low, self.action_high)
            (next_obs, rewards, terminated, truncated, infos), seconds = yield env_actions
            env_s += seconds
            if self.on_step is not None:
                self.on_step()
            done = terminated | truncated
            fresh = torch.as_tensor(done, device=device)
            fell = terminated | np.asarray(infos.get("fell", False), dtype=bool)
            episodes += [(t, self.first_env + i, *rest) for i, *rest in self.episodes.step(rewards, done, fell & done)]
            reward_sum += float(np.sum(rewards, dtype=np.float64))
            if "reward_terms" in infos:
                sums = np.asarray(infos["reward_terms"], dtype=np.float64).sum(0)
                term_sums = sums if term_sums is None else term_sums + sums
            time_out = truncated & ~terminated
            final_values = torch.zeros(self.num_envs, device=device)
            if time_out.any():  # bootstrap from V(final_obs) where the time limit cut the episode
                final = np.stack(infos["final_obs"][time_out])
                final_values[torch.as_tensor(time_out, device=device)] = policy.value(normalize(final)).float()
            storage.insert(obs, actions, log_probs, values,
                           torch.as_tensor(rewards, dtype=torch.float32, device=device),
                           torch.as_tensor(terminated, device=device), torch.as_tensor(truncated, device=device),
                           final_values)
            moments = moments.merge(Moments.of(torch.as_tensor(next_obs)))
            self.obs = next_obs
            obs = normalize(next_obs)
        return RolloutResult(moments, policy.value(obs).float(), episodes, reward_sum, term_sums, env_s)


def policy_copy(model: ActorCritic) -> ActorCritic:
    """The float64 copy of ``model`` that a rollout acts with (see the module's doc)."""
    return copy.deepcopy(model).to(torch.float64)


class Sampling(Protocol):
    """Where a runner's rollouts come from: this process (``LocalSampling``) or a cluster's
    workers (``exorl.distributed.RaySampling``). The blocks of envs are in global env order."""

    num_envs: int
    """N, the envs of all blocks together."""

    def reset(self, seed: int) -> list[Moments]:
        """Reset every block's envs with ``seed``; the moments of each block's first observations."""
        ...

    def sample(self, update: int, model: ActorCritic, normalizer: ObsNormalizer,
               storage: RolloutStorage) -> list[RolloutResult]:
        """Fill ``storage`` (T, N) with rollout ``update`` of every block, acting with ``model``
        and ``normalizer``; one result per block."""
        ...


class LocalSampling:
    """``Sampling`` on this process, writing straight into the learner's storage.

    One env steps and acts in turn. Two or more envs (blocks of the run's envs, in global env
    order, each ``first_env`` after the last) are pipelined: block ``k`` steps on a thread of its
    own (the core releases the GIL while stepping) while the policy acts for the next block, so
    the envs and the policy do not take turns. Each block is a ``RolloutSampler``: the pipeline
    changes when things run, never what they compute, so a rollout is the same bit for bit as one
    block's of all the envs (see the module's doc; each env's dynamics depend on neither its
    block nor the block's thread count).
    """

    def __init__(self, envs: gym.vector.VectorEnv | Sequence[gym.vector.VectorEnv], seed: int,
                 reward_terms: Sequence[str] = REWARD_TERMS, on_step: Callable[[], None] | None = None,
                 noise_correlation: float = 0.0) -> None:
        self.envs = list(envs) if isinstance(envs, Sequence) else [envs]
        self.samplers, first = [], 0
        for env in self.envs:
            if getattr(env, "first_env", first) != first:
                raise ValueError(f"the blocks of envs must follow each other: expected first_env {first}, "
                                 f"got {env.first_env}")
            self.samplers.append(RolloutSampler(env, seed, first, reward_terms, on_step, noise_correlation))
            first += env.num_envs
        self.num_envs = first
        self.pool = ThreadPoolExecutor(len(self.envs), "exorl-env") if len(self.envs) > 1 else None

    def reset(self, seed: int) -> list[Moments]:
        """See ``Sampling.reset``."""
        return [s.reset(seed) for s in self.samplers]

    def sample(self, update: int, model: ActorCritic, normalizer: ObsNormalizer,
               storage: RolloutStorage) -> list[RolloutResult]:
        """See ``Sampling.sample``."""
        if self.pool is None:
            return [self.samplers[0].sample(update, model, normalizer, storage)]
        policy = policy_copy(model)
        bounds = np.cumsum([0] + [s.num_envs for s in self.samplers])
        rollouts = [s.rollout(update, policy, normalizer, storage.block(lo, hi))
                    for s, lo, hi in zip(self.samplers, bounds[:-1], bounds[1:])]
        pending = [self.pool.submit(_timed_step, s.env, next(r)) for s, r in zip(self.samplers, rollouts)]
        results: list[RolloutResult | None] = [None] * len(rollouts)
        try:
            while any(r is None for r in results):
                for k, (sampler, rollout) in enumerate(zip(self.samplers, rollouts)):
                    if results[k] is not None:
                        continue
                    try:
                        actions = rollout.send(pending[k].result())
                    except StopIteration as done:
                        results[k] = done.value
                        continue
                    pending[k] = self.pool.submit(_timed_step, sampler.env, actions)
        finally:  # an interrupt: let the steps under way end before the envs are touched again
            for p in pending:
                p.exception()
        storage.step = storage.num_steps
        return results  # type: ignore[return-value]

    def close(self) -> None:
        """Stop the stepping threads (the envs are the caller's to close)."""
        if self.pool is not None:
            self.pool.shutdown()


def _timed_step(env: gym.vector.VectorEnv, actions: np.ndarray) -> tuple[StepResult, float]:
    """``env.step(actions)`` and the seconds it took."""
    t0 = time.perf_counter()
    out = env.step(actions)
    return out, time.perf_counter() - t0
