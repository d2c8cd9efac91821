"""Running observation normaliser against numpy statistics."""

import numpy as np
import pytest
import torch

from exorl.ppo.normalizer import ObsNormalizer


def test_merged_batches_match_numpy():
    rng = np.random.default_rng(0)
    batches = [rng.normal(loc=rng.uniform(-50, 50, 5), scale=rng.uniform(0.1, 20, 5), size=(n, 5))
               for n in (1, 7, 300, 2, 1000, 1)]
    norm = ObsNormalizer(5)
    for b in batches:
        norm.update(torch.as_tensor(b, dtype=torch.float64))
    allx = np.concatenate(batches)
    np.testing.assert_allclose(norm.mean.numpy(), allx.mean(0), rtol=1e-12)
    np.testing.assert_allclose(norm.var.numpy(), allx.var(0), rtol=1e-10)
    assert norm.count.item() == len(allx)

    x = torch.as_tensor(allx[:10], dtype=torch.float32)
    expected = np.clip((allx[:10] - allx.mean(0)) / np.sqrt(allx.var(0) + norm.eps), -10, 10)
    y = norm(x)
    assert y.dtype == torch.float32
    np.testing.assert_allclose(y.numpy(), expected, rtol=1e-5, atol=1e-5)


def test_identity_before_update_clip_and_freeze():
    norm = ObsNormalizer(2, clip=3.0)
    x = torch.tensor([[0.5, -2.0]])
    torch.testing.assert_close(norm(x), x)
    norm.update(torch.tensor([[0.0, 0.0], [2.0, 2.0]]))  # mean 1, var 1
    torch.testing.assert_close(norm(torch.tensor([[100.0, 1.0]])), torch.tensor([[3.0, 0.0]]))
    norm.frozen = True
    norm.update(torch.full((4, 2), 1e6))
    assert norm.count.item() == 2 and norm.mean.tolist() == [1.0, 1.0]


def test_statistics_live_in_state_dict():
    a = ObsNormalizer(3)
    a.update(torch.randn(64, 3) * 4 + 1)
    b = ObsNormalizer(3)
    b.load_state_dict(a.state_dict())
    assert set(a.state_dict()) == {"mean", "var", "count"}
    for k in ("mean", "var", "count"):
        assert torch.equal(getattr(a, k), getattr(b, k))
    x = torch.randn(4, 3)
    assert torch.equal(a(x), b(x))
    with pytest.raises(RuntimeError):
        ObsNormalizer(4).load_state_dict(a.state_dict())
