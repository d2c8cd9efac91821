"""Actor-critic networks: layer sizes, initialisation, Gaussian log-probabilities."""

import math

import torch
from torch import nn

from exorl.ppo.models import ActorCritic


def test_layers_init_and_shapes():
    torch.manual_seed(0)
    m = ActorCritic(10, 4, init_log_std=-0.5)
    linears = [l for l in m.actor if isinstance(l, nn.Linear)]
    assert [l.out_features for l in linears] == [256, 256, 128, 4]
    assert [l.out_features for l in m.critic if isinstance(l, nn.Linear)] == [256, 256, 128, 1]
    assert sum(isinstance(l, nn.ReLU) for l in m.actor) == 3
    for l in linears:  # Xavier-uniform bound sqrt(6 / (fan_in + fan_out)), zero bias
        bound = math.sqrt(6 / (l.in_features + l.out_features))
        assert l.weight.abs().max() <= bound and l.weight.abs().max() > 0.9 * bound
        assert torch.count_nonzero(l.bias) == 0
    torch.testing.assert_close(m.log_std.data, torch.full((4,), -0.5))
    assert m.actor is not m.critic and not set(m.actor.parameters()) & set(m.critic.parameters())
    obs = torch.randn(7, 10)
    a, logp, v = m.act(obs)
    assert a.shape == (7, 4) and logp.shape == (7,) and v.shape == (7,)
    assert m.act_deterministic(obs).shape == (7, 4)


def test_log_prob_and_entropy_are_diagonal_gaussian():
    torch.manual_seed(1)
    m = ActorCritic(3, 2, (8,), (8,), init_log_std=0.3)
    obs, actions = torch.randn(5, 3), torch.randn(5, 2)
    logp, ent, v, mean = m.evaluate(obs, actions)
    torch.testing.assert_close(mean, m.act_deterministic(obs))
    std = math.exp(0.3)
    by_hand = (-0.5 * ((actions - mean) / std) ** 2 - math.log(std) - 0.5 * math.log(2 * math.pi)).sum(-1)
    torch.testing.assert_close(logp, by_hand)
    torch.testing.assert_close(ent, torch.full((5,), 2 * (0.5 + 0.5 * math.log(2 * math.pi) + 0.3)))
    torch.testing.assert_close(v, m.value(obs))


def test_actor_output_gain_scales_only_the_policy_output_layer():
    torch.manual_seed(2)
    plain = ActorCritic(10, 4)
    torch.manual_seed(2)
    small = ActorCritic(10, 4, actor_output_gain=0.01)
    torch.testing.assert_close(small.actor[-1].weight, 0.01 * plain.actor[-1].weight)
    torch.testing.assert_close(small.actor[0].weight, plain.actor[0].weight)
    torch.testing.assert_close(small.critic[-1].weight, plain.critic[-1].weight)
