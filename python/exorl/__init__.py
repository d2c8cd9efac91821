"""exorl: Rust-accelerated reinforcement learning of exoskeleton squat balance controllers.

The physics runs in Rust (`exorl._core`, Rapier); this package offers it as gymnasium
environments and supplies PPO, the CLIs, evaluation and export.
"""

from exorl._core import ConfigError, ExorlError, ShapeError, SimulationError, UrdfError, WriteError
from exorl.config import REWARD_TERMS, model_info, ppo_preset, presets, resolve_config
from exorl.envs import SquatEnv, SquatVecEnv, make_vec

__all__ = [
    "ConfigError",
    "ExorlError",
    "REWARD_TERMS",
    "ShapeError",
    "SimulationError",
    "SquatEnv",
    "SquatVecEnv",
    "UrdfError",
    "WriteError",
    "make_vec",
    "model_info",
    "ppo_preset",
    "presets",
    "resolve_config",
]


def _register() -> None:
    import gymnasium

    if "exorl/Squat-v0" not in gymnasium.registry:
        gymnasium.register(
            id="exorl/Squat-v0",
            entry_point="exorl.envs:SquatEnv",
            vector_entry_point="exorl.envs:make_vec",
            disable_env_checker=True,
        )


_register()
