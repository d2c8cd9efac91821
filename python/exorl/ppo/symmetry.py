"""Left-right symmetry of the policy: the mirror image of observations and actions and the mirror
loss (Yu, Turk and Liu 2018, "Learning symmetric and low-energy locomotion").

The squat is symmetric, but nothing in PPO makes the policy so: a learned habit of loading one leg
more than the other is as good as any other on the training rewards, and costs margin when that leg's
motor is the weak one. The mirror loss pulls the action at the mirrored state toward the mirrored action.
The index maps come from the Rust core, which owns the observation layout.
"""

from __future__ import annotations

import torch

from .models import ActorCritic
from .normalizer import ObsNormalizer


class Mirror:
    """The sagittal-plane mirror of exorl's observations and actions, on normalised observations.

    Args:
        normalizer: the runner's observation normaliser (read at every call: its statistics move).
        device: where the index tensors live.
    """

    def __init__(self, normalizer: ObsNormalizer, device: torch.device | str = "cpu") -> None:
        from exorl import _core

        self.normalizer = normalizer
        self.obs_index = torch.as_tensor(_core.OBS_MIRROR_INDEX, dtype=torch.long, device=device)
        self.obs_sign = torch.as_tensor(_core.OBS_MIRROR_SIGN, dtype=torch.float64, device=device)
        self.action_index = torch.as_tensor(_core.MIRRORED_JOINT, dtype=torch.long, device=device)
        if normalizer.mean.shape[0] != self.obs_index.shape[0]:
            raise ValueError(f"the observation has {normalizer.mean.shape[0]} values; exorl's mirror "
                             f"needs {self.obs_index.shape[0]}")

    def observations(self, x: torch.Tensor) -> torch.Tensor:
        """Normalised observations (B, D) -> the normalised observations of their mirror images (B, D)."""
        n = self.normalizer
        raw = x.to(torch.float64) * n.std + n.mean
        return n(raw[:, self.obs_index] * self.obs_sign).to(x.dtype)

    def actions(self, a: torch.Tensor) -> torch.Tensor:
        """Actions (B, A) -> their mirror images (B, A)."""
        return a[:, self.action_index]

    def loss(self, model: ActorCritic, obs: torch.Tensor, mean: torch.Tensor | None = None) -> torch.Tensor:
        """``mean_B 1/2 sum_A ((mu(s) - mirror(mu(mirror(s)))) / sigma)^2`` for normalised ``obs``
        (B, D): the KL divergence of the policy from its own mirror image (exact when sigma is
        itself symmetric); differentiable through both means, sigma held fixed. ``mean`` is
        ``mu(obs)`` (B, A) when the caller has it already (PPO's update does)."""
        if mean is None:
            mean = model.actor(obs)
        mirrored = self.actions(model.actor(self.observations(obs)))
        std = model.log_std.detach().exp()
        return 0.5 * ((mean - mirrored) / std).square().sum(-1).mean()
