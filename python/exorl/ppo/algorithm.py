"""The PPO update (Schulman et al. 2017): clipped surrogate, value loss, entropy bonus, lr schedules.

``B`` is the minibatch size.
"""

from __future__ import annotations

import torch
from torch import nn

from .config import PPOConfig
from .models import ActorCritic
from .storage import RolloutStorage
from .symmetry import Mirror


def surrogate_loss(log_probs: torch.Tensor, old_log_probs: torch.Tensor, advantages: torch.Tensor,
                   clip_range: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Negated clipped surrogate ``-mean(min(r * A, clip(r, 1 - eps, 1 + eps) * A))`` with
    ``r = exp(log_probs - old_log_probs)``; all inputs (B,).

    Returns (loss (), clip fraction (): share of samples with ``|r - 1| > eps``).
    """
    ratio = (log_probs - old_log_probs).exp()
    unclipped = ratio * advantages
    clipped = ratio.clamp(1.0 - clip_range, 1.0 + clip_range) * advantages
    clip_fraction = ((ratio - 1.0).abs() > clip_range).float().mean()
    return -torch.min(unclipped, clipped).mean(), clip_fraction


def value_loss(values: torch.Tensor, old_values: torch.Tensor, returns: torch.Tensor,
               clip_range: float | None) -> torch.Tensor:
    """Mean squared error of ``values`` (B,) against ``returns`` (B,); with a ``clip_range`` the
    elementwise worse of that and the error of ``old_values + clip(values - old_values, +-clip_range)``."""
    loss = (values - returns).square()
    if clip_range is not None:
        clipped = old_values + (values - old_values).clamp(-clip_range, clip_range)
        loss = torch.max(loss, (clipped - returns).square())
    return loss.mean()


def approx_kl(log_probs: torch.Tensor, old_log_probs: torch.Tensor) -> torch.Tensor:
    """Estimate of KL(old || new) from samples of the old policy: ``mean((r - 1) - log r)`` (B,) -> ()."""
    log_ratio = log_probs - old_log_probs
    return (log_ratio.exp() - 1.0 - log_ratio).mean()


class PPO:
    """Adam on policy and value parameters (one loss, two step sizes), ``cfg.num_epochs`` passes of
    ``cfg.num_minibatches`` minibatches per update.

    Args:
        model: the actor-critic to train.
        cfg: hyper-parameters (clip, coefficients, learning-rate schedule, ...).
        mirror: the observation and action mirror; needed when ``cfg.symmetry_coef`` > 0.
    """

    def __init__(self, model: ActorCritic, cfg: PPOConfig, mirror: Mirror | None = None) -> None:
        if cfg.symmetry_coef > 0.0 and mirror is None:
            raise ValueError("symmetry_coef > 0 needs a Mirror of the observations and actions")
        self.model = model
        self.cfg = cfg
        self.mirror = mirror if cfg.symmetry_coef > 0.0 else None
        actor = [*model.actor.parameters(), model.log_std]
        critic = list(model.critic.parameters())
        # Two parameter groups: the policy's (group 0, the schedule's ``learning_rate``) and the
        # value network's (``critic_learning_rate`` when set): a value of O(100) fitted from 0 at a
        # policy-sized step would leave the advantages meaningless for most of a short training.
        self.optimizer = torch.optim.Adam([{"params": actor, "lr": cfg.learning_rate},
                                           {"params": critic, "lr": self.critic_learning_rate_start}])
        # Gradients are clipped per group, so early value errors cannot use up the policy's norm.
        self._clip_groups = (actor, critic)

    @property
    def learning_rate(self) -> float:
        """Current Adam step size of the policy."""
        return self.optimizer.param_groups[0]["lr"]

    @property
    def critic_learning_rate_start(self) -> float:
        """The value network's step size before any schedule: ``critic_learning_rate`` or, when
        that is 0, ``learning_rate``."""
        cfg = self.cfg
        return cfg.critic_learning_rate if cfg.critic_learning_rate > 0.0 else cfg.learning_rate

    def _set_learning_rate(self, lr: float) -> None:
        self.optimizer.param_groups[0]["lr"] = lr

    def _adapt_learning_rate(self, kl: float) -> None:
        """rsl_rl's rule: divide by 1.5 above 2x the desired KL, multiply by 1.5 below half of it."""
        cfg = self.cfg
        if kl > 2.0 * cfg.desired_kl:
            self._set_learning_rate(max(cfg.min_lr, self.learning_rate / 1.5))
        elif 0.0 < kl < 0.5 * cfg.desired_kl:
            self._set_learning_rate(min(cfg.max_lr, self.learning_rate * 1.5))

    def update(self, storage: RolloutStorage, progress: float) -> dict[str, float]:
        """One PPO update on a filled ``storage`` whose returns are computed.

        Args:
            storage: the rollout.
            progress: share of training done before this update, in [0, 1); the "linear"
                schedule uses ``learning_rate * (1 - progress)``.

        Returns:
            Means over minibatches of ``policy_loss``, ``value_loss``, ``entropy``, ``approx_kl``,
            ``clip_fraction`` and ``mirror_loss`` (0 without the mirror); the final
            ``learning_rate``; the mean ``action_std``.
        """
        cfg = self.cfg
        if cfg.lr_schedule == "linear":
            policy, critic = self.optimizer.param_groups
            policy["lr"] = cfg.learning_rate * (1.0 - progress)
            critic["lr"] = self.critic_learning_rate_start * (1.0 - progress)
        value_clip = cfg.clip_range if cfg.clip_value_loss else None
        sums = dict.fromkeys(("policy_loss", "value_loss", "entropy", "approx_kl", "clip_fraction", "mirror_loss"), 0.0)
        n = 0
        for batch in storage.minibatches(cfg.num_minibatches, cfg.num_epochs):
            log_probs, entropy, values, mean = self.model.evaluate(batch.obs, batch.actions)
            with torch.no_grad():
                kl = approx_kl(log_probs, batch.log_probs).item()
            if cfg.lr_schedule == "adaptive":
                self._adapt_learning_rate(kl)
            adv = batch.advantages
            if cfg.normalize_advantage:
                adv = (adv - adv.mean()) / (adv.std(unbiased=False) + 1e-8)
            pg_loss, clip_fraction = surrogate_loss(log_probs, batch.log_probs, adv, cfg.clip_range)
            v_loss = value_loss(values, batch.values, batch.returns, value_clip)
            entropy = entropy.mean()
            loss = pg_loss + cfg.value_coef * v_loss - cfg.entropy_coef * entropy
            mirror_loss = torch.zeros(())
            if self.mirror is not None:
                mirror_loss = self.mirror.loss(self.model, batch.obs, mean)
                loss = loss + cfg.symmetry_coef * mirror_loss

            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            for group in self._clip_groups:
                nn.utils.clip_grad_norm_(group, cfg.max_grad_norm)
            self.optimizer.step()

            for key, value in (("policy_loss", pg_loss.item()), ("value_loss", v_loss.item()),
                               ("entropy", entropy.item()), ("approx_kl", kl),
                               ("clip_fraction", clip_fraction.item()), ("mirror_loss", mirror_loss.item())):
                sums[key] += value
            n += 1
        stats = {k: v / n for k, v in sums.items()}
        stats["learning_rate"] = self.learning_rate
        stats["action_std"] = self.model.log_std.exp().mean().item()
        return stats
