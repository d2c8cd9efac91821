"""The PPO losses against hand values, and the update's learning-rate schedules."""

import math

import pytest
import torch

from exorl.ppo.algorithm import PPO, approx_kl, surrogate_loss, value_loss
from exorl.ppo.config import PPOConfig
from exorl.ppo.models import ActorCritic
from exorl.ppo.storage import RolloutStorage

RATIO = torch.tensor([0.5, 1.0, 1.5, 1.1])
ADV = torch.tensor([1.0, -1.0, 2.0, -2.0])


def test_clipped_surrogate_hand_values_and_gradient():
    log_probs = RATIO.log().requires_grad_()
    loss, clip_fraction = surrogate_loss(log_probs, torch.zeros(4), ADV, clip_range=0.2)
    # min(r A, clip(r) A): min(.5, .8) = .5; -1; min(3, 2.4) = 2.4; -2.2  -> mean -0.075
    assert loss.item() == pytest.approx(0.075)
    assert clip_fraction.item() == 0.5  # r = 0.5 and 1.5 lie outside [0.8, 1.2]
    loss.backward()
    # d/d logp of -r A / 4 where the unclipped term is the minimum, 0 where the clipped one is
    torch.testing.assert_close(log_probs.grad, torch.tensor([-0.125, 0.25, 0.0, 0.55]))


def test_value_loss_hand_values():
    values, old, returns = torch.tensor([1.0, 2.0, 3.0]), torch.full((3,), 1.5), torch.tensor([0.0, 3.0, 2.0])
    assert value_loss(values, old, returns, None).item() == pytest.approx(1.0)
    # clipped predictions 1.3, 1.7, 1.7 -> errors 1.69, 1.69, 0.09; elementwise max with 1, 1, 1
    assert value_loss(values, old, returns, 0.2).item() == pytest.approx((1.69 + 1.69 + 1.0) / 3)


def test_approx_kl_matches_gaussian_kl():
    old = torch.distributions.Normal(0.0, 1.0)
    new = torch.distributions.Normal(0.3, 1.2)
    torch.manual_seed(0)
    x = old.sample((400_000,))
    exact = math.log(1.2) + (1.0 + 0.3 ** 2) / (2 * 1.2 ** 2) - 0.5
    assert approx_kl(new.log_prob(x), old.log_prob(x)).item() == pytest.approx(exact, rel=0.02)


def filled_storage(model, num_steps=16, num_envs=4):
    """A rollout from ``model`` where actions above the mean earn a positive advantage."""
    s = RolloutStorage(num_steps, num_envs, model.obs_dim, model.action_dim)
    for _ in range(num_steps):
        obs = torch.randn(num_envs, model.obs_dim)
        with torch.no_grad():
            actions, log_probs, values = model.act(obs)
            rewards = (actions - model.act_deterministic(obs)).sum(-1)
        no = torch.zeros(num_envs, dtype=torch.bool)
        s.insert(obs, actions, log_probs, values, rewards, ~no, no, torch.zeros(num_envs))
    s.compute_returns(torch.zeros(num_envs), 0.99, 0.95)
    return s


def make(**kw):
    torch.manual_seed(0)
    cfg = PPOConfig(num_envs=4, rollout_size=64, minibatch_size=16, num_epochs=2, **kw)
    model = ActorCritic(3, 2, (16, 16), (16, 16))
    return model, PPO(model, cfg), filled_storage(model)


def test_update_follows_the_advantage_and_reports_stats():
    model, ppo, s = make(learning_rate=1e-2, lr_schedule="constant")
    obs = s.obs.flatten(0, 1)
    before = model.act_deterministic(obs).detach()
    stats = ppo.update(s, progress=0.0)
    assert set(stats) == {"policy_loss", "value_loss", "entropy", "approx_kl", "clip_fraction", "mirror_loss",
                          "learning_rate", "action_std"}
    assert stats["learning_rate"] == 1e-2 and stats["approx_kl"] > 0.0
    # rewards were (a - mean): the mean action must move up on average
    assert (model.act_deterministic(obs) - before).mean().item() > 0.0
    assert ppo.optimizer.state[model.log_std]["step"].item() == 2 * 4  # epochs x minibatches


def test_linear_schedule_decays_to_zero():
    _, ppo, s = make(learning_rate=3e-4, lr_schedule="linear")
    assert ppo.update(s, progress=0.25)["learning_rate"] == pytest.approx(3e-4 * 0.75)
    assert ppo.update(s, progress=1.0)["learning_rate"] == 0.0


def test_adaptive_schedule_shrinks_lr_when_kl_is_too_large():
    _, ppo, s = make(learning_rate=1e-2, lr_schedule="adaptive", desired_kl=1e-9, min_lr=1e-3)
    lr = ppo.update(s, progress=0.0)["learning_rate"]
    # the first minibatch sees KL = 0 (no change); each of the other 7 divides by 1.5 down to min_lr
    assert lr == pytest.approx(max(1e-3, 1e-2 / 1.5 ** 7))
    _, ppo, s = make(learning_rate=1e-4, lr_schedule="adaptive", desired_kl=1e3, max_lr=1e-3)
    assert ppo.update(s, progress=0.0)["learning_rate"] == pytest.approx(1e-3)


def test_value_network_has_its_own_step_size_and_clip():
    # Returns of O(100) (the squat's): with the paper's single small step size the critic barely
    # moves in one update; its own larger step size fits them, and the policy's step is unchanged
    # because each network's gradient is clipped on its own.
    def after_update(**kw):
        model, ppo, s = make(learning_rate=1e-5, lr_schedule="linear", max_grad_norm=0.5, **kw)
        s.returns += 100.0
        actor_before = [p.detach().clone() for p in model.actor.parameters()]
        stats = ppo.update(s, progress=0.5)
        moved = sum((p - q).abs().sum().item() for p, q in zip(model.actor.parameters(), actor_before))
        with torch.no_grad():
            err = (model.value(s.obs.flatten(0, 1)) - s.returns.flatten()).abs().mean().item()
        return err, moved, ppo.optimizer.param_groups[1]["lr"], stats["learning_rate"]

    err_shared, moved_shared, lr_shared, _ = after_update()
    err_own, moved_own, lr_own, lr_policy = after_update(critic_learning_rate=1.0)
    assert err_own < 0.5 * err_shared and err_shared > 95.0
    assert moved_own == pytest.approx(moved_shared, rel=1e-3)
    assert (lr_shared, lr_own, lr_policy) == pytest.approx((0.5e-5, 0.5, 0.5e-5))
