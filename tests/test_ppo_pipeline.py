"""Pipelined sampling (``LocalSampling`` over blocks of envs) computes the rollout of one block of
all the envs, bit for bit: the pipeline changes when the envs step, not what they compute."""

import numpy as np
import torch

import exorl
from exorl import _core
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import ObsNormalizer
from exorl.ppo.sampler import LocalSampling
from exorl.ppo.storage import RolloutStorage

N, T = 6, 40


def rollouts(sizes: list[int], threads: int) -> tuple[RolloutStorage, list]:
    """Two rollouts of N case-2 envs (pushes, randomization) stepped as blocks of ``sizes``."""
    starts = np.cumsum([0, *sizes[:-1]])
    envs = [exorl.make_vec("case2", num_envs=n, seed=3, first_env=int(s), num_threads=threads,
                           action_mode="residual", randomization="train", **{"episode.cycles": 1})
            for n, s in zip(sizes, starts)]
    torch.manual_seed(0)
    model = ActorCritic(_core.OBS_DIM, _core.ACTION_DIM, (32, 32), (32, 32), init_log_std=-1.0)
    normalizer = ObsNormalizer(_core.OBS_DIM)
    sampling = LocalSampling(envs, seed=5)
    for m in sampling.reset(11):
        normalizer.merge(m)
    storage = RolloutStorage(T, N, _core.OBS_DIM, _core.ACTION_DIM)
    results = []
    for update in range(2):
        results = sampling.sample(update, model, normalizer, storage)
    sampling.close()
    for env in envs:
        env.close()
    return storage, results


def test_pipelined_blocks_give_the_single_block_rollout_bit_for_bit() -> None:
    whole, [one] = rollouts([N], threads=1)
    split, parts = rollouts([3, 3], threads=1)
    assert split.step == T
    for name in ("obs", "actions", "log_probs", "values", "rewards", "terminated", "truncated", "final_values"):
        assert torch.equal(getattr(whole, name), getattr(split, name)), name
    assert whole.terminated.any() or whole.truncated.any()  # episodes ended inside the rollout
    assert torch.equal(one.last_values, torch.cat([p.last_values for p in parts]))
    assert sorted(one.episodes) == sorted(e for p in parts for e in p.episodes)
    assert np.isclose(one.reward_sum, sum(p.reward_sum for p in parts), rtol=1e-12)


def test_uneven_blocks_and_thread_counts_do_not_change_the_rollout() -> None:
    whole, _ = rollouts([N], threads=2)
    split, _ = rollouts([1, 2, 3], threads=1)
    assert torch.equal(whole.obs, split.obs) and torch.equal(whole.rewards, split.rewards)
