"""Running observation normaliser whose statistics are buffers, so they travel in the state_dict."""

from __future__ import annotations

import torch
from torch import nn


class ObsNormalizer(nn.Module):
    """``clip((x - mean) / sqrt(var + eps), -clip, clip)`` with mean and (population) variance of
    every observation seen so far, merged batch by batch (Chan et al.'s parallel update, float64).

    Before the first update the statistics are mean 0, var 1 (identity up to ``eps``).
    Set ``frozen = True`` for evaluation: ``update`` then leaves the statistics alone.

    Args:
        size: D, observation size.
        eps: added to the variance before the square root.
        clip: bound on the normalised value.
    """

    mean: torch.Tensor
    var: torch.Tensor
    count: torch.Tensor

    def __init__(self, size: int, eps: float = 1e-8, clip: float = 10.0) -> None:
        super().__init__()
        self.eps = eps
        self.clip = clip
        self.frozen = False
        self.register_buffer("mean", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("var", torch.ones(size, dtype=torch.float64))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the statistics of a batch ``x`` (B, D) into the running ones (no-op when frozen)."""
        if self.frozen or x.shape[0] == 0:
            return
        x = x.to(torch.float64)
        n_b = float(x.shape[0])
        mean_b = x.mean(0)
        var_b = x.var(0, unbiased=False)
        n = self.count + n_b
        delta = mean_b - self.mean
        self.mean += delta * (n_b / n)
        self.var.copy_((self.var * self.count + var_b * n_b + delta.square() * self.count * n_b / n) / n)
        self.count.copy_(n)

    @property
    def std(self) -> torch.Tensor:
        """The divisor of the normalisation, ``sqrt(var + eps)`` (D,), float64."""
        return (self.var + self.eps).sqrt()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Normalise ``x`` (B, D) -> (B, D) in ``x``'s dtype; statistics are not updated."""
        mean = self.mean.to(x.dtype)
        std = self.std.to(x.dtype)
        return ((x - mean) / std).clamp(-self.clip, self.clip)
