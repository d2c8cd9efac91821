"""PPO for exorl: networks (``models``), observation normaliser, rollout storage with GAE, the update
(``algorithm``), checkpoints and the training loop (``runner``). Hyper-parameters in ``PPOConfig``."""

from .algorithm import PPO, approx_kl, surrogate_loss, value_loss
from .checkpoint import CheckpointError, latest_checkpoint, load_checkpoint, load_policy, save_checkpoint
from .config import PPOConfig
from .models import ActorCritic
from .normalizer import ObsNormalizer
from .runner import REWARD_TERMS, OnPolicyRunner, evaluate_policy
from .storage import Batch, RolloutStorage, compute_gae

__all__ = [
    "PPO", "approx_kl", "surrogate_loss", "value_loss",
    "CheckpointError", "latest_checkpoint", "load_checkpoint", "load_policy", "save_checkpoint",
    "PPOConfig", "ActorCritic", "ObsNormalizer", "REWARD_TERMS", "OnPolicyRunner", "evaluate_policy",
    "Batch", "RolloutStorage", "compute_gae",
]
