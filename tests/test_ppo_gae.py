"""GAE and rollout storage: hand-computed advantages with a truncation and a termination."""

import pytest
import torch

from exorl.ppo.storage import RolloutStorage, compute_gae

GAMMA, LAM = 0.9, 0.8  # gamma * lam = 0.72


def example():
    """Two envs, four steps. Env 0 is truncated (time limit) at t=1 with V(final_obs) = 10;
    env 1 terminates at t=2 (its final value 99 must be ignored)."""
    rewards = torch.tensor([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [4.0, 1.0]])
    values = torch.tensor([[0.5, 0.2], [1.0, 0.4], [1.5, 0.6], [2.0, 0.8]])
    last_values = torch.tensor([3.0, 1.0])
    terminated = torch.zeros(4, 2, dtype=torch.bool)
    truncated = torch.zeros(4, 2, dtype=torch.bool)
    final_values = torch.zeros(4, 2)
    truncated[1, 0], final_values[1, 0] = True, 10.0
    terminated[2, 1], final_values[2, 1] = True, 99.0
    return rewards, values, last_values, terminated, truncated, final_values


def test_gae_hand_computed_with_truncation_and_termination():
    adv, ret = compute_gae(*example(), GAMMA, LAM)
    # env 0: d3 = 4 + .9*3 - 2 = 4.7; d2 = 3 + .9*2 - 1.5 = 3.3, A2 = 3.3 + .72*4.7 = 6.684;
    # t=1 truncated: d1 = 2 + .9*10 - 1 = 10 (chain cut); d0 = 1 + .9*1 - .5 = 1.4, A0 = 1.4 + .72*10 = 8.6
    # env 1: d3 = 1 + .9*1 - .8 = 1.1; t=2 terminated: d2 = 1 - .6 = .4 (no bootstrap, chain cut);
    # d1 = 1 + .9*.6 - .4 = 1.14, A1 = 1.14 + .72*.4 = 1.428; d0 = 1 + .9*.4 - .2 = 1.16, A0 = 1.16 + .72*1.428
    expected = torch.tensor([[8.6, 2.18816], [10.0, 1.428], [6.684, 0.4], [4.7, 1.1]])
    torch.testing.assert_close(adv, expected, rtol=0, atol=1e-5)
    torch.testing.assert_close(ret, expected + example()[1], rtol=0, atol=1e-5)


def test_truncation_equals_termination_with_bootstrapped_reward():
    rewards, values, last_values, terminated, truncated, final_values = example()
    adv, _ = compute_gae(rewards, values, last_values, terminated, truncated, final_values, GAMMA, LAM)
    boot = rewards + GAMMA * final_values * truncated
    adv2, _ = compute_gae(boot, values, last_values, terminated | truncated, torch.zeros_like(truncated),
                          torch.zeros_like(final_values), GAMMA, LAM)
    torch.testing.assert_close(adv, adv2)


def test_terminated_and_truncated_same_step_gets_no_bootstrap():
    rewards, values, last_values, terminated, truncated, final_values = example()
    terminated[1, 0] = True  # env 0 at t=1 now both terminated and truncated
    adv, _ = compute_gae(rewards, values, last_values, terminated, truncated, final_values, GAMMA, LAM)
    assert adv[1, 0].item() == pytest.approx(2.0 - 1.0)
    assert adv[0, 0].item() == pytest.approx(1.4 + 0.72 * 1.0)


def test_lambda_one_gives_discounted_return_minus_value():
    rewards, values = torch.tensor([[1.0], [2.0], [3.0]]), torch.tensor([[0.1], [0.2], [0.3]])
    no = torch.zeros(3, 1, dtype=torch.bool)
    _, ret = compute_gae(rewards, values, torch.tensor([5.0]), no, no, torch.zeros(3, 1), 0.5, 1.0)
    torch.testing.assert_close(ret[:, 0], torch.tensor([1 + 0.5 * 2 + 0.25 * 3 + 0.125 * 5,
                                                        2 + 0.5 * 3 + 0.25 * 5, 3 + 0.5 * 5]))


def test_storage_minibatches_cover_every_sample_once_per_epoch():
    s = RolloutStorage(num_steps=4, num_envs=3, obs_dim=2, action_dim=1)
    for t in range(4):
        ids = torch.arange(3.0) + 10 * t
        s.insert(ids[:, None].repeat(1, 2), ids[:, None], ids, ids, ids,
                 torch.zeros(3, dtype=torch.bool), torch.zeros(3, dtype=torch.bool), torch.zeros(3))
    with pytest.raises(IndexError):
        s.insert(*[torch.zeros(3, 2), torch.zeros(3, 1)] + [torch.zeros(3)] * 6)
    s.compute_returns(torch.zeros(3), GAMMA, LAM)
    batches = list(s.minibatches(num_minibatches=4, num_epochs=2))
    assert len(batches) == 8 and all(b.obs.shape == (3, 2) for b in batches)
    for epoch in (batches[:4], batches[4:]):
        seen = torch.cat([b.log_probs for b in epoch]).sort().values
        torch.testing.assert_close(seen, s.log_probs.flatten().sort().values)
    b = batches[0]  # fields stay aligned after shuffling
    torch.testing.assert_close(b.obs[:, 0], b.log_probs)
    torch.testing.assert_close(b.actions[:, 0], b.values)
    torch.testing.assert_close(b.returns - b.values, b.advantages)
