"""PPO hyper-parameters: one dataclass, filled from a preset table (e.g. ``[ppo.paper]`` in TOML).

The defaults are the paper's settings (Luo et al., Table of training settings) where the paper
gives them; the presets file is the place for named variants, not this module.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

LR_SCHEDULES = ("linear", "adaptive", "constant")


@dataclass
class PPOConfig:
    """Everything PPO and its runner need besides the environment."""

    num_envs: int = 8
    """Parallel environments; the runner checks that the env it is given has this many."""
    total_steps: int = 20_000_000
    """Environment samples (steps summed over all envs) in the whole training; the paper collects about 20M."""
    rollout_size: int = 2048
    """Samples per update, all envs together (the paper's "memory buffer"); each env runs
    ``rollout_size // num_envs`` steps per rollout, so it must divide evenly."""
    minibatch_size: int = 128
    """Samples per gradient step (the paper's "batch size"); must divide ``rollout_size``."""
    num_epochs: int = 10
    """Passes over the rollout per update."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE lambda (the paper does not state it; 0.95 is the common choice)."""
    clip_range: float = 0.2
    """PPO ratio clip epsilon; also the value clip range when ``clip_value_loss`` is on."""
    clip_value_loss: bool = False
    """Clip the value prediction to ``old_value +- clip_range`` and take the worse of both losses."""
    value_coef: float = 0.5
    """Weight of the value loss (mean squared error, no 1/2 factor) in the total loss."""
    entropy_coef: float = 0.0
    """Weight of the entropy bonus (subtracted from the loss)."""
    max_grad_norm: float = 0.5
    """L2 norm the gradients are clipped to, of the policy's (with ``log_std``) and of the value
    network's parameters separately."""
    learning_rate: float = 1e-4
    """Adam step size: the initial value ("linear"), the fixed value ("constant") or the start ("adaptive")."""
    critic_learning_rate: float = 0.0
    """Adam step size of the value network (decayed like the policy's by "linear", fixed otherwise);
    0 = the same as ``learning_rate`` (the paper's single step size)."""
    lr_schedule: str = "linear"
    """"linear": decays to 0 at ``total_steps`` (the paper); "adaptive": scaled by 1.5 to keep the
    approximate KL near ``desired_kl`` (rsl_rl); "constant"."""
    desired_kl: float = 0.01
    """Target KL(old || new) per minibatch for the "adaptive" schedule."""
    min_lr: float = 1e-5
    """Lower bound of the "adaptive" learning rate."""
    max_lr: float = 1e-2
    """Upper bound of the "adaptive" learning rate."""
    symmetry_coef: float = 0.0
    """Weight of the mirror loss (``ppo.symmetry``): the KL divergence of the policy from its
    left-right mirror image; 0 = off (the paper's PPO)."""
    normalize_advantage: bool = True
    """Standardise advantages within each minibatch."""
    init_log_std: float = 0.0
    """Initial log standard deviation of the Gaussian policy (state-independent, learned)."""
    noise_correlation: float = 0.0
    """Correlation ``c`` of each env's exploration noise from one control step to the next: the
    standard normal draws ``n_t`` pass through ``eps_t = c eps_(t-1) + sqrt(1 - c^2) n_t`` (unit
    variance at every step), restarted at ``eps = n`` where an episode or a rollout starts;
    0 = independent draws (the paper's PPO)."""
    actor_output_gain: float = 1.0
    """Factor on the Xavier-uniform weights of the policy's output layer (1 = the paper's plain
    Xavier init); a small value starts the mean action near 0, i.e. at the reference in residual mode."""
    actor_hidden: tuple[int, ...] = (256, 256, 128)
    """Hidden layer widths of the policy MLP (the paper: 256, 256, 128, ReLU)."""
    critic_hidden: tuple[int, ...] = (256, 256, 128)
    """Hidden layer widths of the value MLP."""
    obs_clip: float = 10.0
    """Normalised observations are clipped to ``[-obs_clip, obs_clip]``."""
    seed: int = 0
    """Seed of torch and of the first ``env.reset``."""
    env: dict[str, Any] = field(default_factory=dict)
    """Environment overrides that go with these settings (``make_vec`` keywords or dotted keys of the
    env presets, e.g. ``{"action_mode": "residual"}``); ``exorl train`` applies them under its
    ``--env`` options and stores the merged overrides here, so a checkpoint names its env. PPO itself
    ignores them."""

    def __post_init__(self) -> None:
        self.actor_hidden = tuple(self.actor_hidden)
        self.critic_hidden = tuple(self.critic_hidden)
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"lr_schedule {self.lr_schedule!r} is not one of {LR_SCHEDULES}")
        for name in ("num_envs", "total_steps", "rollout_size", "minibatch_size", "num_epochs"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not 0.0 <= self.noise_correlation < 1.0:
            raise ValueError(f"noise_correlation must be in [0, 1), got {self.noise_correlation}")
        if self.rollout_size % self.num_envs:
            raise ValueError(f"rollout_size {self.rollout_size} is not a multiple of num_envs {self.num_envs}")
        if self.rollout_size % self.minibatch_size:
            raise ValueError(
                f"minibatch_size {self.minibatch_size} does not divide rollout_size {self.rollout_size}")

    @property
    def num_steps(self) -> int:
        """Steps per env per rollout: ``rollout_size // num_envs``."""
        return self.rollout_size // self.num_envs

    @property
    def num_minibatches(self) -> int:
        """Minibatches per epoch: ``rollout_size // minibatch_size``."""
        return self.rollout_size // self.minibatch_size

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "PPOConfig":
        """Build from a plain mapping (a TOML table); an unknown key or a wrongly typed value raises
        ``ValueError`` naming the key. Integers are accepted for float fields, lists for tuples."""
        fields = {f.name: f for f in dataclasses.fields(cls)}
        defaults = cls()
        kwargs = {}
        for key, value in d.items():
            if key not in fields:
                raise ValueError(f"unknown PPO config key {key!r}; valid keys: {', '.join(fields)}")
            kwargs[key] = _coerce(key, value, getattr(defaults, key))
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists) for checkpoints and the run folder; ``from_dict`` inverts it."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}


def _coerce(key: str, value: Any, default: Any) -> Any:
    """Check ``value`` against the type of the field's default and convert int->float, list->tuple."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        value = float(value) if ok else value
    elif isinstance(default, tuple):
        ok = isinstance(value, (list, tuple)) and all(
            isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value)
        value = tuple(value) if ok else value
    else:
        ok = isinstance(value, type(default))
    if not ok:
        raise ValueError(f"PPO config key {key!r}: expected {type(default).__name__}, got {value!r}")
    return value
