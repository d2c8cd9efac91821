"""PPO rollouts sampled on Ray actors: ``RaySampling``, a ``exorl.ppo.sampler.Sampling``.

Worker ``k`` of ``K`` is a Ray actor (``SamplerWorker``) in bundle ``k`` of a placement group of
``{"CPU": worker_cpus}`` bundles spread over the nodes. It owns a ``SquatVecEnv`` of the run's global
envs ``k*M .. (k+1)*M`` (seeded from the run seed and their global indices; ``worker_cpus`` env
threads), a CPU copy of the policy and a (T, M) rollout buffer, and runs the same ``RolloutSampler`` as
a single-process run. Each update the learner puts the policy's and the normaliser's state into the
object store once, every worker samples its block from it, and the learner copies the blocks into its
(T, N) buffer, merges the observation moments and runs GAE and the PPO update as on one machine.

Faults: the actors are restarted by Ray (``max_restarts=-1``) and their calls retried
(``max_task_retries=-1``). A restarted worker has lost its envs' state, so it resets them with
``seed + update`` (the rule of ``--resume``) before sampling its block again; the update goes on with
it and the learner logs the restart.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, Sequence

import numpy as np
import torch

import exorl
from exorl.distributed import DistributedError, connect, placement_group, require_ray
from exorl.ppo.config import PPOConfig
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import Moments, ObsNormalizer
from exorl.ppo.sampler import REWARD_TERMS, RolloutResult, RolloutSampler
from exorl.ppo.storage import RolloutStorage

ray = require_ray()
from ray.util.placement_group import remove_placement_group  # noqa: E402
from ray.util.scheduling_strategies import PlacementGroupSchedulingStrategy  # noqa: E402

#: The (T, M) tensors of ``RolloutStorage`` a worker sends back.
COLUMNS = ("obs", "actions", "log_probs", "values", "rewards", "terminated", "truncated", "final_values")


@ray.remote
class SamplerWorker:
    """A Ray actor sampling the run's global envs ``first_env .. first_env + num_envs``.

    Args:
        config: env preset.
        ppo: the run's ``PPOConfig.to_dict()`` (its ``env`` overrides, seed, networks, rollout length).
        first_env: global index of the worker's first env.
        num_envs: M, envs of the worker.
        num_threads: env threads (the worker's CPUs).
        reward_terms: names of the columns of ``infos["reward_terms"]``.
    """

    def __init__(self, config: str, ppo: dict[str, Any], first_env: int, num_envs: int, num_threads: int,
                 reward_terms: Sequence[str]) -> None:
        torch.set_num_threads(1)
        cfg = PPOConfig.from_dict(ppo)
        self.env = exorl.make_vec(config, num_envs=num_envs, seed=cfg.seed, first_env=first_env,
                                  num_threads=num_threads, **cfg.env)
        obs_dim = int(np.prod(self.env.single_observation_space.shape))
        action_dim = int(np.prod(self.env.single_action_space.shape))
        self.model = ActorCritic(obs_dim, action_dim, cfg.actor_hidden, cfg.critic_hidden)
        self.normalizer = ObsNormalizer(obs_dim, clip=cfg.obs_clip)
        self.storage = RolloutStorage(cfg.num_steps, num_envs, obs_dim, action_dim)
        self.sampler = RolloutSampler(self.env, cfg.seed, first_env, reward_terms,
                                      noise_correlation=cfg.noise_correlation)

    def pid(self) -> int:
        """The worker's process id."""
        return os.getpid()

    def reset(self, seed: int) -> Moments:
        """``RolloutSampler.reset`` of the worker's envs."""
        return self.sampler.reset(seed)

    def sample(self, weights: dict[str, Any], update: int, reset_seed: int
               ) -> tuple[dict[str, np.ndarray], RolloutResult, bool]:
        """Sample rollout ``update`` with ``weights`` (``model`` and ``normalizer`` state dicts);
        a worker restarted since the last call first resets its envs with ``reset_seed``. Returns
        the buffer's ``COLUMNS`` (T, M, ...), the result, and whether it had been restarted."""
        restarted = self.sampler.obs is None
        if restarted:
            self.sampler.reset(reset_seed)
        self.model.load_state_dict(weights["model"])
        self.normalizer.load_state_dict(weights["normalizer"])
        result = self.sampler.sample(update, self.model, self.normalizer, self.storage)
        return {name: getattr(self.storage, name).numpy() for name in COLUMNS}, result, restarted


class RaySampling:
    """``Sampling`` on ``workers`` Ray actors of ``envs_per_worker`` envs each (``cfg.num_envs`` in all).

    Connects to Ray (``exorl.distributed.connect(address)``) unless this process already is, and
    reserves the workers' CPUs in a placement group; ``close`` releases them (and ends the Ray
    instance it started).

    Args:
        address: ``exorl.distributed.LOCAL``, ``auto``, ``HOST:PORT`` or ``ray://HOST:10001``.
        config: env preset.
        cfg: the run's PPO config (``num_envs`` = workers x envs per worker).
        workers: K, Ray actors.
        worker_cpus: CPUs of each actor (its env threads).
        reward_terms: names of the columns of ``infos["reward_terms"]``.
        log: where restarts are reported (default: stderr).
    """

    def __init__(self, address: str, config: str, cfg: PPOConfig, workers: int, worker_cpus: int = 1,
                 reward_terms: Sequence[str] = REWARD_TERMS, log: Callable[[str], None] | None = None) -> None:
        if workers < 1 or worker_cpus < 1:
            raise DistributedError("--workers and --worker-cpus must be >= 1")
        if cfg.num_envs % workers:
            raise DistributedError(f"{cfg.num_envs} envs do not split evenly over {workers} workers")
        self.num_envs = cfg.num_envs
        self.envs_per_worker = cfg.num_envs // workers
        self.seed = cfg.seed
        self.log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
        self.restarts = 0
        """Worker restarts seen so far."""
        self.workers: list[Any] = []
        self.pg = None
        self.started_ray = connect(address)
        try:
            self.pg = placement_group(workers, worker_cpus)
            m = self.envs_per_worker
            self.workers = [
                SamplerWorker.options(
                    num_cpus=worker_cpus, max_restarts=-1, max_task_retries=-1,
                    scheduling_strategy=PlacementGroupSchedulingStrategy(self.pg, placement_group_bundle_index=k),
                ).remote(config, cfg.to_dict(), k * m, m, worker_cpus, tuple(reward_terms))
                for k in range(workers)]
        except BaseException:
            self.close()
            raise

    def reset(self, seed: int) -> list[Moments]:
        """See ``exorl.ppo.sampler.Sampling.reset``."""
        return ray.get([w.reset.remote(seed) for w in self.workers])

    def sample(self, update: int, model: ActorCritic, normalizer: ObsNormalizer,
               storage: RolloutStorage) -> list[RolloutResult]:
        """Broadcast the policy and the normaliser once, sample every block, copy the blocks into
        ``storage`` (see ``exorl.ppo.sampler.Sampling.sample``)."""
        weights = ray.put({"model": {k: v.detach().cpu() for k, v in model.state_dict().items()},
                           "normalizer": {k: v.cpu() for k, v in normalizer.state_dict().items()}})
        reset_seed = self.seed + update
        outs = ray.get([w.sample.remote(weights, update, reset_seed) for w in self.workers])
        storage.clear()
        results = []
        m = self.envs_per_worker
        for k, (columns, result, restarted) in enumerate(outs):
            for name, block in columns.items():
                getattr(storage, name)[:, k * m:(k + 1) * m] = torch.tensor(block)
            if restarted:
                self.restarts += 1
                self.log(f"ray: worker {k} (envs {k * m}..{(k + 1) * m - 1}) was restarted during update "
                         f"{update + 1}; it reset its envs with seed {reset_seed} and sampled its share again")
            results.append(result)
        storage.step = storage.num_steps
        return results

    def worker_pids(self) -> list[int]:
        """Process ids of the workers (to watch or, in a fault test, kill them)."""
        return ray.get([w.pid.remote() for w in self.workers])

    def close(self) -> None:
        """Stop the workers, free the placement group and end the Ray instance this started."""
        for w in self.workers:
            ray.kill(w)
        self.workers = []
        if self.pg is not None:
            remove_placement_group(self.pg)
            self.pg = None
        if self.started_ray:
            ray.shutdown()
            self.started_ray = False
