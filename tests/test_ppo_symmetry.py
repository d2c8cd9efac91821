"""The left-right mirror of observations and actions, and the mirror loss that makes a policy symmetric."""

import numpy as np
import pytest
import torch

import exorl
from exorl.ppo import PPO, ActorCritic, Mirror, ObsNormalizer, PPOConfig, RolloutStorage

D, A = exorl._core.OBS_DIM, 8


def env_normalizer():
    """A normaliser fed with the observations of a few randomized squat steps (non-trivial statistics)."""
    env = exorl.make_vec("case1", num_envs=4, seed=3, num_threads=1, randomization="train", action_mode="residual")
    obs, _ = env.reset(seed=3)
    n = ObsNormalizer(D)
    for _ in range(10):
        n.update(torch.as_tensor(obs))
        obs, *_ = env.step(np.zeros((4, A), np.float32))
    env.close()
    return n, torch.as_tensor(obs)


def test_the_symmetric_start_is_its_own_mirror_image():
    # standing at the reference's start without randomization, both legs are in the same state
    env = exorl.make_vec("case1", num_envs=1, seed=0, num_threads=1, randomization="none", rsi=False)
    obs, _ = env.reset(seed=0)
    env.close()
    index, sign = np.asarray(exorl._core.OBS_MIRROR_INDEX), np.asarray(exorl._core.OBS_MIRROR_SIGN)
    assert sorted(index) == list(range(D)) and set(sign) == {-1.0, 1.0}
    np.testing.assert_allclose(obs[0][index] * sign, obs[0], atol=1e-4)


def test_normalised_mirror_is_the_raw_mirror_and_an_involution():
    n, raw = env_normalizer()
    m = Mirror(n)
    x = n(raw)
    index, sign = np.asarray(exorl._core.OBS_MIRROR_INDEX), np.asarray(exorl._core.OBS_MIRROR_SIGN)
    mirrored_raw = torch.as_tensor((raw.numpy()[:, index] * sign).astype(np.float32))
    torch.testing.assert_close(m.observations(x), n(mirrored_raw), atol=1e-4, rtol=0)
    inside = (x.abs() < n.clip) & (m.observations(x).abs() < n.clip)[:, m.obs_index]  # away from the clip
    torch.testing.assert_close(m.observations(m.observations(x))[inside], x[inside], atol=1e-4, rtol=0)
    assert (m.observations(x) - x).abs().max() > 0.1  # randomized squats are lopsided
    a = torch.arange(A, dtype=torch.float32)[None]
    assert m.actions(a).tolist() == [[4, 5, 6, 7, 0, 1, 2, 3]]


def mirror_loss_after_updates(symmetry_coef, updates=15):
    torch.manual_seed(0)
    cfg = PPOConfig(num_envs=8, rollout_size=128, minibatch_size=32, num_epochs=2, learning_rate=1e-3,
                    lr_schedule="constant", init_log_std=-2.0, symmetry_coef=symmetry_coef)
    model = ActorCritic(D, A, (32, 32), (32, 32), cfg.init_log_std)  # plain Xavier output: lopsided
    n = ObsNormalizer(D)
    mirror = Mirror(n)
    ppo = PPO(model, cfg, mirror)
    probe = torch.randn(512, D)
    before = mirror.loss(model, probe).item()
    for _ in range(updates):
        s = RolloutStorage(cfg.num_steps, cfg.num_envs, D, A)
        for _ in range(cfg.num_steps):
            obs = torch.randn(cfg.num_envs, D)
            with torch.no_grad():
                actions, log_probs, values = model.act(obs)
                rewards = (actions - model.act_deterministic(obs)).sum(-1)  # a symmetric objective
            no = torch.zeros(cfg.num_envs, dtype=torch.bool)
            s.insert(obs, actions, log_probs, values, rewards, ~no, no, torch.zeros(cfg.num_envs))
        s.compute_returns(torch.zeros(cfg.num_envs), 0.99, 0.95)
        stats = ppo.update(s, progress=0.0)
    assert (stats["mirror_loss"] > 0.0) == (symmetry_coef > 0.0)
    return before, mirror.loss(model, probe).item()


def test_mirror_loss_makes_the_policy_symmetric():
    before, after = mirror_loss_after_updates(1.0)
    _, without = mirror_loss_after_updates(0.0)
    print(f"mirror loss: {before:.1f} at init, {after:.2f} after 15 updates with it, {without:.1f} without")
    assert after < 0.1 * before and without > 0.5 * before


def test_symmetry_needs_a_mirror():
    with pytest.raises(ValueError, match="Mirror"):
        PPO(ActorCritic(D, A, (8,), (8,)), PPOConfig(num_envs=1, rollout_size=8, minibatch_size=8, symmetry_coef=0.1))
