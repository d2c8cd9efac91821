"""Loading a trained policy for evaluation and export, with the environment it was trained on.

The networks, the normaliser and the PPO config come from the checkpoint; the env it was trained on
from the checkpoint's ``run`` metadata or the run folder's ``config.toml`` (both written by
``exorl train``: the preset name and the resolved env config). Evaluation and export then build their
env with the training's values of the keys that define what the policy's observations and actions
mean (``INTERFACE_KEYS``) and refuse, with a message naming each key, an env that differs in them.
Everything else (randomization, perturbations, episode length, reference initialisation) is an
evaluation condition and free.
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

import exorl
from exorl.ppo.checkpoint import CheckpointError, load_checkpoint
from exorl.ppo.config import PPOConfig
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import ObsNormalizer

#: Dotted env-config keys that fix what the policy's observations and actions mean: the control
#: and physics rates, the PD law, the action mode and filter, the model and whether the human is in it.
INTERFACE_KEYS = (
    "sim.physics_hz", "sim.control_hz", "pd.kp", "pd.kv", "pd.torque_scale",
    "action.mode", "action.residual_range", "action.filter_cutoff_hz", "model.urdf", "human.enabled",
)

#: The run folder's settings file written by ``exorl train``: tables ``run`` (``config`` = preset
#: name), ``ppo`` (with ``env`` = the env overrides) and ``env`` (the resolved env config).
RUN_CONFIG = "config.toml"


class EvaluationError(exorl.ExorlError, ValueError):
    """A checkpoint or controller cannot be evaluated or exported as asked; the message says why."""


@dataclass
class TrainingEnv:
    """What is known of the env a checkpoint was trained on."""

    config: str | None = None
    """Preset name (``case1`` ...), when the run folder says it."""
    overrides: dict[str, Any] = field(default_factory=dict)
    """Overrides given to the training env, when the run folder says them."""
    resolved: dict[str, Any] | None = None
    """The resolved env config, when the run folder holds it."""
    source: str | None = None
    """File it was read from; None when nothing was found."""


def flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out |= flat(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out


def find_training_env(checkpoint: str | Path, data: dict[str, Any] | None = None) -> TrainingEnv:
    """The training env of ``checkpoint``: from the checkpoint's ``run`` entry (``config`` and
    ``env_toml``, saved by ``exorl train`` through the runner's metadata) with the overrides of its
    PPO config's ``env``; else from ``config.toml`` in its folder. An empty ``TrainingEnv`` when
    neither says anything (a checkpoint saved outside ``exorl train``)."""
    data = data or {}
    ppo = data.get("config") if isinstance(data.get("config"), dict) else {}
    overrides = dict(ppo.get("env") or {})
    run = data.get("run") if isinstance(data.get("run"), dict) else {}
    if isinstance(run.get("env_toml"), str) or isinstance(run.get("config"), str):
        resolved = tomllib.loads(run["env_toml"]) if isinstance(run.get("env_toml"), str) else None
        return TrainingEnv(run.get("config"), overrides, resolved, f"{checkpoint} (run metadata)")
    path = Path(checkpoint).parent / RUN_CONFIG
    if path.is_file():
        try:
            d = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise EvaluationError(f"cannot read the run's settings {path}: {e}") from e
        name = d.get("run", {}).get("config")
        resolved = d.get("env") if isinstance(d.get("env"), dict) else None
        return TrainingEnv(name, dict(d.get("ppo", {}).get("env") or overrides), resolved, str(path))
    return TrainingEnv(overrides=overrides)


def interface_overrides(training: TrainingEnv) -> dict[str, Any]:
    """Dotted overrides that give an env the training's values of ``INTERFACE_KEYS`` (except
    ``human.enabled`` and ``model.urdf``, which the chosen preset decides and ``check_interface``
    checks). Without the resolved training config: the training's overrides of the action, PD and
    simulation settings, when the PPO config names them."""
    if training.resolved is None:
        return {k: v for k, v in training.overrides.items()
                if k == "action_mode" or k.startswith(("action.", "pd.", "sim."))}
    values = flat(training.resolved)
    # Whole floats as ints: the override parser takes an int for a float key, not the reverse
    # (the resolved TOML writes `sim.physics_hz = 900.0`, an override of it must be 900).
    whole = lambda v: int(v) if isinstance(v, float) and v.is_integer() else v  # noqa: E731
    return {k: whole(values[k]) for k in INTERFACE_KEYS
            if k in values and k not in ("human.enabled", "model.urdf")}


#: The contact model of a resolved training config that names none: configs written before the
#: elastic pads existed were trained on Rapier's rigid contacts.
LEGACY_CONTACT_MODEL = "rigid"


def training_contact_model(training: TrainingEnv) -> str | None:
    """The foot contact model a policy was trained on (``contact.model``); None when nothing is
    known of its training env."""
    if training.resolved is None:
        return None
    return flat(training.resolved).get("contact.model", LEGACY_CONTACT_MODEL)


def training_overrides(training: TrainingEnv) -> dict[str, Any]:
    """Overrides that rebuild the training env around a policy: ``interface_overrides`` and, when
    the resolved training config names them, the reference motion and the foot contact model it
    was trained on."""
    overrides = interface_overrides(training)
    if training.resolved is not None and "motion.name" in (values := flat(training.resolved)):
        overrides["motion"] = values["motion.name"]
    if (contact := training_contact_model(training)) is not None:
        overrides["contact.model"] = contact
    return overrides


def check_interface(checkpoint: str | Path, training: TrainingEnv, env_config: dict[str, Any],
                    allowed: Sequence[str] = ()) -> None:
    """Raise ``EvaluationError`` listing every ``INTERFACE_KEYS`` entry, except those in ``allowed``,
    whose value differs between the training env (when known) and ``env_config`` (a resolved
    config); an ``allowed`` key that is not an interface key is an error too."""
    if unknown := [k for k in allowed if k not in INTERFACE_KEYS]:
        raise EvaluationError(f"not an interface key: {', '.join(unknown)} (the keys: {', '.join(INTERFACE_KEYS)})")
    if training.resolved is None:
        return
    want, have = flat(training.resolved), flat(env_config)
    diffs = [f"{k}: trained with {want[k]!r}, this env has {have.get(k)!r}"
             for k in INTERFACE_KEYS if k in want and k not in allowed and want[k] != have.get(k)]
    if diffs:
        raise EvaluationError(
            f"checkpoint {checkpoint} was trained on another env config ({training.source}): "
            + "; ".join(diffs))


@dataclass
class LoadedPolicy:
    """A checkpoint ready to act, and what is known of its training."""

    model: ActorCritic
    normalizer: ObsNormalizer
    ppo: PPOConfig
    data: dict[str, Any]
    training: TrainingEnv

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic (mean) actions for ``obs`` (N, D) -> (N, A) float32, not clipped."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        return self.model.act_deterministic(self.normalizer(x)).numpy()


def load_for_env(checkpoint: str | Path | None, obs_dim: int, action_dim: int) -> LoadedPolicy:
    """Load ``checkpoint`` for an env of ``obs_dim`` observations and ``action_dim`` actions;
    ``EvaluationError`` when it is missing, unreadable, or made for other sizes or other networks."""
    if checkpoint is None:
        raise EvaluationError("--checkpoint is required for --controller policy")
    try:
        data = load_checkpoint(checkpoint)
    except CheckpointError as e:
        raise EvaluationError(str(e)) from e
    if (data["obs_dim"], data["action_dim"]) != (obs_dim, action_dim):
        raise EvaluationError(
            f"checkpoint {checkpoint} takes {data['obs_dim']} observations and gives {data['action_dim']} "
            f"actions; this env has {obs_dim} observations and {action_dim} actions")
    try:
        cfg = PPOConfig.from_dict(data["config"])
        model = ActorCritic(obs_dim, action_dim, cfg.actor_hidden, cfg.critic_hidden)
        model.load_state_dict(data["model"])
        normalizer = ObsNormalizer(obs_dim, clip=cfg.obs_clip)
        normalizer.load_state_dict(data["obs_normalizer"])
    except (RuntimeError, KeyError, ValueError, TypeError) as e:
        raise EvaluationError(f"checkpoint {checkpoint} does not fit its own PPO config: {e}") from e
    normalizer.frozen = True
    return LoadedPolicy(model.eval(), normalizer.eval(), cfg, data, find_training_env(checkpoint, data))
