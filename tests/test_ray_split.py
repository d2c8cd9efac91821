"""What makes Ray sampling equal to single-process sampling, checked without Ray: exploration noise,
observation moments and whole rollouts do not depend on how the envs are split into blocks; and
exorl runs without Ray installed (a bare `--ray` then says what to install)."""

import subprocess
import sys

import pytest
import torch

import exorl
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import Moments, ObsNormalizer
from exorl.ppo.sampler import RolloutSampler, action_noise, correlate
from exorl.ppo.storage import RolloutStorage

SETTING = dict(motion="stand", episode_cycles=1, randomization="train", action_mode="residual", num_threads=1)


def test_noise_of_an_env_depends_on_its_global_index_not_its_block():
    whole = action_noise(7, 3, 0, 8, 50, 8)
    assert torch.equal(whole[:, 5:], action_noise(7, 3, 5, 3, 50, 8))
    assert not torch.equal(whole, action_noise(7, 4, 0, 8, 50, 8))
    assert not torch.equal(whole, action_noise(8, 3, 0, 8, 50, 8))
    big = action_noise(0, 0, 0, 1000, 100, 8).double()
    assert abs(big.mean()) < 0.01 and abs(big.std() - 1) < 0.01
    assert abs(torch.corrcoef(big.reshape(-1, 8).T)[0, 1]) < 0.01


def test_correlated_noise_has_unit_variance_the_stated_lag_correlation_and_restarts():
    draws = action_noise(1, 0, 0, 2000, 40, 2)
    c, eps, fresh = 0.9, draws[0], torch.zeros(2000, dtype=torch.bool)
    steps = [eps]
    for t in range(1, 40):
        fresh[:] = t == 20
        eps = correlate(draws[t], eps, fresh, c)
        steps.append(eps)
    noise = torch.stack(steps)
    assert abs(noise.std() - 1) < 0.01
    lag1 = (noise[1:20] * noise[:19]).mean()
    assert abs(lag1 - c) < 0.01, lag1
    assert torch.equal(noise[20], draws[20]), "a fresh start takes the draw itself"
    assert abs((noise[20] * noise[19]).mean()) < 0.03


def test_merged_moments_equal_those_of_the_whole_batch():
    x = torch.randn(300, 5, dtype=torch.float64) * torch.arange(1, 6) + 3
    parts = [Moments.of(p) for p in (x[:10], x[10:200], x[200:])]
    merged = parts[0].merge(parts[1]).merge(parts[2])
    whole = Moments.of(x)
    assert merged.count == 300
    torch.testing.assert_close(merged.mean, whole.mean, rtol=1e-13, atol=0)
    torch.testing.assert_close(merged.var, whole.var, rtol=1e-13, atol=0)
    n = ObsNormalizer(5)
    n.update(x[:100])
    n.merge(Moments.of(x[100:]))
    torch.testing.assert_close(n.var, whole.var, rtol=1e-13, atol=0)


@pytest.mark.parametrize("correlation", [0.0, 0.9])
def test_two_blocks_of_envs_sample_the_rollout_of_all_envs(correlation):
    model, normalizer = ActorCritic(exorl._core.OBS_DIM, 8, (16,), (16,), init_log_std=-1.0), ObsNormalizer(exorl._core.OBS_DIM)
    normalizer.merge(Moments.of(torch.randn(50, exorl._core.OBS_DIM) * 0.1))

    def rollout(first, n):
        env = exorl.make_vec("case1", num_envs=n, seed=2, first_env=first, **SETTING)
        sampler = RolloutSampler(env, 2, first, noise_correlation=correlation)
        storage = RolloutStorage(60, n, exorl._core.OBS_DIM, 8)
        moments = sampler.reset(9)
        results = [sampler.sample(u, model, normalizer, storage) for u in range(2)]
        return storage, moments, results

    whole, m, (_, r) = rollout(0, 4)
    (a, ma, (_, ra)), (b, mb, (_, rb)) = rollout(0, 2), rollout(2, 2)
    for name in ("obs", "actions", "log_probs", "values", "rewards", "terminated", "truncated", "final_values"):
        torch.testing.assert_close(getattr(whole, name), torch.cat([getattr(a, name), getattr(b, name)], 1), msg=name)
    torch.testing.assert_close(ma.merge(mb).var, m.var)
    torch.testing.assert_close(ra.obs_moments.merge(rb.obs_moments).mean, r.obs_moments.mean)
    assert sorted(ra.episodes + rb.episodes) == r.episodes and r.episodes, "episodes end, in both"
    assert r.reward_sum == pytest.approx(ra.reward_sum + rb.reward_sum, rel=1e-12)
    with torch.no_grad():  # the noise the actions were drawn with, and its correlation in time
        eps = (whole.actions - model.distribution(whole.obs).loc) / model.log_std.exp()
    same_episode = ~(whole.terminated | whole.truncated)[:-1, :, None]
    lag1 = float((eps[1:] * eps[:-1])[same_episode.expand(-1, -1, 8)].mean() / (eps * eps).mean())
    assert abs(lag1 - correlation) < 0.1, lag1


def test_exorl_imports_without_ray_and_ray_option_names_the_extra(tmp_path):
    code = ("import sys; sys.modules['ray'] = None\n"
            "import exorl, exorl.train, exorl.evaluate, exorl.ppo, exorl.cli\n"
            f"rc = exorl.cli.main(['train', '--ray', '--out', {str(tmp_path / 'run')!r}, '--total-steps', '64'])\n"
            "assert rc == 2, rc\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "pip install 'exorl[ray]'" in proc.stderr
