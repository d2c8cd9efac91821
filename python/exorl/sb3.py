"""Stable-Baselines3 `VecEnv` adapter of the batched env (`pip install exorl[sb3]`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from exorl.envs import SquatVecEnv


class ExoVecEnv(VecEnv):
    """SB3 view of `SquatVecEnv`: auto-reset envs report `terminal_observation` and
    `TimeLimit.truncated` in their info dict, as SB3 expects."""

    def __init__(self, config: str = "case1", num_envs: int = 8, seed: int = 0, **overrides: Any):
        self.venv = SquatVecEnv(config, num_envs=num_envs, seed=seed, **overrides)
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._seed = seed
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        """Resets all envs (seeded by `seed()` or the constructor seed the first time)."""
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Stores the actions, clipped to the action space as SB3 policies expect."""
        self._actions = np.clip(actions, self.action_space.low, self.action_space.high).astype(np.float32)

    def step_wait(self):
        """Steps and converts the infos to SB3's list of dicts."""
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(term | trunc):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        return obs, rew, term | trunc, infos

    def close(self) -> None:
        """Closes the native batch."""
        self.venv.close()

    def seed(self, seed: int | None = None):
        """Seeds the next reset."""
        self._seed = seed
        return [seed] * self.num_envs

    def get_attr(self, attr_name: str, indices=None):
        """Attributes of the (single, shared) vector env, repeated per index."""
        return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        """Sets an attribute on the vector env."""
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        """Calls a method of the vector env once per index."""
        return [getattr(self.venv, method_name)(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        """No gymnasium wrappers are involved."""
        return [False] * len(self._get_indices(indices))
