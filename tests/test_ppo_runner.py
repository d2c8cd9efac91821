"""The training loop on Pendulum (SAME_STEP autoreset): resume, Ctrl-C, truncation, logging."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from exorl.ppo.checkpoint import latest_checkpoint
from exorl.ppo.config import PPOConfig
from exorl.ppo.runner import REWARD_TERMS, OnPolicyRunner

N, STEPS = 8, 32
ROLLOUT = N * STEPS


def pendulum(mode=gym.vector.AutoresetMode.SAME_STEP, n=N):
    return gym.make_vec("Pendulum-v1", num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode})


def config(updates, **kw):
    return PPOConfig(num_envs=N, total_steps=updates * ROLLOUT, rollout_size=ROLLOUT, minibatch_size=64,
                     num_epochs=2, actor_hidden=(32, 32), critic_hidden=(32, 32), learning_rate=1e-3,
                     **kw)


class RewardTerms(gym.vector.VectorWrapper):
    """Adds a constant ``infos["reward_terms"]`` (N, terms) = 0.1 * (1, 2, ...), like exorl's env."""

    def step(self, actions):
        obs, r, term, trunc, infos = self.env.step(actions)
        infos["reward_terms"] = np.tile(0.1 * np.arange(1, len(REWARD_TERMS) + 1), (self.num_envs, 1))
        return obs, r, term, trunc, infos


class InterruptAfter(gym.vector.VectorWrapper):
    """Raises KeyboardInterrupt at step ``k`` (a Ctrl-C in the middle of a rollout)."""

    def __init__(self, env, k):
        super().__init__(env)
        self.k = k

    def step(self, actions):
        self.k -= 1
        if self.k < 0:
            raise KeyboardInterrupt
        return self.env.step(actions)


def test_resume_continues_optimizer_normalizer_and_counters(tmp_path):
    first = OnPolicyRunner(pendulum(), config(2), tmp_path, progress=False)
    out = first.learn()
    assert (out["global_step"], out["num_updates"]) == (2 * ROLLOUT, 2)
    assert out["checkpoint"] == latest_checkpoint(tmp_path) == tmp_path / "model_000002.pt"

    second = OnPolicyRunner(pendulum(), config(4), tmp_path, progress=False)
    second.load()
    for a, b in zip(first.model.parameters(), second.model.parameters()):
        assert torch.equal(a, b)
    assert torch.equal(first.normalizer.mean, second.normalizer.mean)
    assert second.normalizer.count.item() == first.normalizer.count.item() == 2 * ROLLOUT + N
    assert second.timings == first.timings
    out = second.learn()
    assert (out["global_step"], out["num_updates"]) == (4 * ROLLOUT, 4)
    assert latest_checkpoint(tmp_path).name == "model_000004.pt"
    # Adam's step counter went on from the first run's: 4 updates x 2 epochs x 4 minibatches
    assert second.ppo.optimizer.state[second.model.log_std]["step"].item() == 32
    # the normaliser kept the first run's samples (plus one reset observation per run)
    assert second.normalizer.count.item() == 4 * ROLLOUT + 2 * N
    # the linear schedule resumed at progress 3/4: lr = 1e-3 * (1 - 3/4)
    assert out["learning_rate"] == pytest.approx(2.5e-4)
    assert out["sample_s"] > first.timings["sample_s"] and 0 < out["sample_fraction"] < 1


def test_ctrl_c_saves_a_loadable_checkpoint(tmp_path):
    runner = OnPolicyRunner(InterruptAfter(pendulum(), STEPS * 3 + 5), config(10), tmp_path, progress=False)
    out = runner.learn()
    assert out["interrupted"] and out["num_updates"] == 3 and out["global_step"] == 3 * ROLLOUT
    again = OnPolicyRunner(pendulum(), config(10), tmp_path, progress=False)
    assert again.load() == tmp_path / "model_000003.pt" and again.global_step == 3 * ROLLOUT


def test_time_limit_bootstraps_from_final_obs_and_counts_episodes(tmp_path):
    runner = OnPolicyRunner(pendulum(), config(7), tmp_path, progress=False)
    runner.learn()  # steps 192..223 in the last rollout: Pendulum truncates after 200 steps
    s = runner.storage
    assert s.truncated[7].all() and s.truncated.sum() == N and not s.terminated.any()
    assert (s.final_values[7] != 0).all() and (s.final_values[s.truncated.logical_not()] == 0).all()
    stats = runner.episodes.stats()
    assert len(runner.episodes.finished) == N
    assert stats["length"] == 200 and stats["fall_rate"] == 0.0 and stats["return"] < 0


def test_tensorboard_scalars_include_reward_terms_and_timing(tmp_path):
    OnPolicyRunner(RewardTerms(pendulum()), config(2), tmp_path, progress=False, save_every=1).learn()
    assert sorted(p.name for p in tmp_path.glob("model_*.pt")) == ["model_000001.pt", "model_000002.pt"]
    acc = EventAccumulator(str(tmp_path))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"losses/policy", "losses/value", "losses/entropy", "policy/approx_kl", "policy/learning_rate",
            "time/sample_s", "time/update_s", "perf/samples_per_s", "reward/total"} <= tags
    for i, name in enumerate(REWARD_TERMS):
        events = acc.Scalars(f"reward/{name}")
        assert [e.step for e in events] == [ROLLOUT, 2 * ROLLOUT]
        assert events[-1].value == pytest.approx(0.1 * (i + 1))


def test_rejects_wrong_autoreset_mode_and_env_count(tmp_path):
    with pytest.raises(ValueError, match="SAME_STEP"):
        OnPolicyRunner(pendulum(gym.vector.AutoresetMode.NEXT_STEP), config(1), tmp_path)
    with pytest.raises(ValueError, match="has 4 envs"):
        OnPolicyRunner(pendulum(n=4), config(1), tmp_path)
