"""One episode per environment of a batched env, recorded for the statistics, figures and MCAP
log of an evaluation: ``Rollout`` and ``collect``.

Every environment runs exactly one episode from the reference's first frame (no reference-state
initialisation): all start together, and an environment that falls is masked out from its fall on
(its autoreset episode is ignored).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from tqdm import tqdm

import exorl

#: Per-episode randomization draws kept from the reset's info.
DRAWS = ("friction", "latency", "strength", "motor_limit", "total_mass")


@dataclass
class Rollout:
    """One episode per environment: ``T`` control steps (the longest episode), ``N`` environments.

    Per-step arrays are (T, N, ...) and hold the step's info (for the step an env ended on, its final
    step); ``alive`` (T, N) says which entries belong to the env's one episode. ``env0`` holds every
    info array of environment 0 (T0, ...) plus ``action``, ``reward`` and ``link_poses`` (T0, L, 7).
    """

    alive: np.ndarray
    reward: np.ndarray
    reward_terms: np.ndarray
    cop: np.ndarray
    cop_loaded: np.ndarray
    cop_in_region: np.ndarray
    """(T, N, 2) whether each foot bears load and its CoP lies in S (the core's ``cop_in_region``)."""
    support_cop: np.ndarray
    """(T, N, 2) whole-system CoP on the support of both feet (lateral, forward), fractions of the
    support rectangle's half-width and half-length (the ``support_cop`` info field)."""
    joint_pos: np.ndarray
    ref_pos: np.ndarray
    torque: np.ndarray
    """(T, N, J) applied joint torque, mean over each control interval, N·m."""
    torque_peak: np.ndarray
    """(T, N, J) applied joint torque of largest magnitude within each control interval, N·m."""
    action: np.ndarray
    perturbation_forces: np.ndarray
    foot_travel: np.ndarray
    """(T, N, 2, 2) each foot's horizontal slide and rise since the episode's start, m."""
    strap_forces: np.ndarray
    fell: np.ndarray
    length: np.ndarray
    fall_reason: np.ndarray
    """(N,) code of each env's fall reason (index into ``FALL_REASONS``; 0 = did not fall)."""
    draws: dict[str, np.ndarray]
    """Each env's randomization draw by ``DRAWS`` name: (N,) or (N, joints) arrays."""
    env0: dict[str, np.ndarray]
    steps_per_cycle: int
    control_hz: float
    episode_steps: int
    """Control steps of a whole episode (``T`` is shorter when every env fell before its end)."""

    @property
    def cycles(self) -> int:
        """Cycles of a whole episode."""
        return self.episode_steps // self.steps_per_cycle

    def reward_filled(self) -> np.ndarray:
        """(episode_steps, N) reward, 0 after an env's fall and after the last step taken."""
        filled = np.where(self.alive, self.reward, 0.0)
        return np.pad(filled, ((0, self.episode_steps - len(filled)), (0, 0)))

    def reward_per_cycle(self) -> np.ndarray:
        """(N, cycles) mean reward per step of each cycle, a fallen env's later steps counting 0."""
        n = self.alive.shape[1]
        return self.reward_filled()[: self.cycles * self.steps_per_cycle].reshape(
            self.cycles, self.steps_per_cycle, n).mean(1).T

    def last_step(self, a: np.ndarray) -> np.ndarray:
        """(N, ...) each env's entry of the per-step array ``a`` (T, N, ...) at its episode's last
        step (its fall, for an env that fell)."""
        return a[np.maximum(self.length - 1, 0), np.arange(len(self.length))]

    sensor_forces: np.ndarray
    """(T, N, 2 feet, 4 sensors, 3) ground force on each sensor, its foot's frame, N."""

    RECORDED = ("reward_terms", "cop", "cop_loaded", "cop_in_region", "support_cop", "joint_pos", "ref_pos", "torque",
                "torque_peak", "perturbation_forces", "strap_forces", "sensor_forces", "foot_travel")


def collect(env: exorl.SquatVecEnv, act: Callable[[np.ndarray], np.ndarray], seed: int,
            steps_per_cycle: int, control_hz: float, progress: bool | None = True) -> Rollout:
    """Run every env of ``env`` through one episode with ``act`` (obs (N, D) -> actions (N, A));
    ``progress``: show a progress bar always (True), never (False) or only on a terminal (None)."""
    n, steps = env.num_envs, env.episode_steps
    obs, reset_info = env.reset(seed=seed)
    draws = {k: np.array(reset_info[k]) for k in DRAWS}
    rec: dict[str, list[np.ndarray]] = {k: [] for k in (*Rollout.RECORDED, "alive", "reward", "action")}
    env0: dict[str, list[np.ndarray]] = {}
    active = np.ones(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    length = np.zeros(n, dtype=np.int64)
    fall_reason = np.zeros(n, dtype=np.int64)
    poses_prev = env.link_poses(0)
    low, high = env.single_action_space.low, env.single_action_space.high
    bar = tqdm(total=steps, unit="step", desc="evaluate", dynamic_ncols=True,
               disable=None if progress is None else not progress)
    for _ in range(steps):
        action = np.clip(act(obs), low, high).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated | truncated
        rec["alive"].append(active.copy())
        rec["reward"].append(reward)
        rec["action"].append(action)
        for k in Rollout.RECORDED:
            rec[k].append(info[k])
        if active[0]:
            # A reset env's link poses are those of its next episode: keep the last ones instead.
            poses = poses_prev if done[0] else env.link_poses(0)
            for k, v in info.items():
                if not k.startswith(("final", "_final")):
                    env0.setdefault(k, []).append(v[0])
            env0.setdefault("action", []).append(action[0])
            env0.setdefault("reward", []).append(reward[0])
            env0.setdefault("link_poses", []).append(poses)
            poses_prev = poses
        length += active
        falls = active & (terminated | info["fell"])
        fall_reason[falls] = info["fall_reason"][falls]
        fell |= falls
        active &= ~done
        bar.update(1)
        bar.set_postfix(alive=int(active.sum()), fell=int(fell.sum()), refresh=False)
        if not active.any():
            break
    bar.close()
    arrays = {k: np.stack(v) for k, v in rec.items()}
    return Rollout(**arrays, fell=fell, length=length, fall_reason=fall_reason, draws=draws,
                   env0={k: np.stack(v) for k, v in env0.items()},
                   steps_per_cycle=steps_per_cycle, control_hz=control_hz, episode_steps=steps)
