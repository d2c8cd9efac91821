"""The statistics of an evaluation's ``summary.json``, from a ``Rollout`` (``exorl.rollout``).

Conventions:

- steps of an environment after its fall count as reward 0 in the per-cycle rewards and in the
  reward-over-time figure; every other statistic is over the steps each environment lived;
- a foot's CoP is in the stable region S when the foot bears load and the CoP lies inside the
  ``stable_region`` rectangle (lateral x forward, centred on the foot's centre); an unloaded foot
  counts as outside;
- torque peaks are of the applied |tau| of every physics step (the ``torque_peak`` info field),
  over all environments ("max") and the median over environments of each one's own peak
  ("median_env", the figure to compare with the paper's single rollout); ``motor_limit`` counts the
  control steps in which a joint applied more than its motor's limit (the URDF effort limit times
  ``pd.torque_scale`` times the env's drawn motor strength) and by how much;
- every fall is listed with its time, its reason (``exorl._core.FALL_REASONS``), the direction it
  tipped (``TIP_DIRECTIONS``: where the whole-system CoP sat on the support of both feet when the
  episode ended, see ``tip_direction``) and the environment's randomization draw (friction,
  latency, weakest motor, total mass), so a failure can be placed in the randomization space and
  on the support polygon (figure ``falls.png``);
- under pushes (Case 2's schedule: a push begins every ``perturbation.resample_s`` from the
  episode's start and lasts ``pulse_s``), ``cop_in_region_after_push`` gives each foot's CoP-in-S
  fraction against the time since the last push began, one value per control period, with the mean
  of the largest perturbation force at that time: how a controller rides out a push (figure
  ``push_recovery.png``; null without pushes);
- ``foot_squeeze`` sums up the lateral force pair between the feet (``foot_squeeze``) over the
  steps with both feet loaded: its median and 95th percentile, the fraction above ``threshold_N``,
  and for each foot the share of its steps with the lateral CoP outside S that carry such a preload;
- ``foot_travel`` sums up how far the feet moved from where each episode put them down (the
  ``foot_travel`` info field, which ``episode.foot_slide`` and ``episode.foot_lift`` bound): each
  environment's largest horizontal slide and rise of either foot, as the median and 90th percentile
  over environments and the largest of all.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from exorl._core import FALL_REASONS
from exorl.config import FEET, FORCE_BODIES, REWARD_TERMS
from exorl.rollout import Rollout

#: Directions a fall tips in (``tip_direction``): over an edge of the support of both feet, over a
#: corner (two edges), or with no foot on the ground.
TIP_DIRECTIONS = ("left", "right", "forward", "backward", "forward-left", "forward-right",
                  "backward-left", "backward-right", "airborne")
#: A foot squeeze (``foot_squeeze``) above this, N, is a lateral preload: on a foot bearing 100 N its
#: moment alone puts the CoP 2.5 cm aside, most of the way to the border of S (3.5 cm).
SQUEEZE_N = 50.0
#: A whole-system CoP this far out (fraction of the support's half-width or half-length) is on that edge.
EDGE = 0.75


def tip_direction(support_cop: np.ndarray, loaded: np.ndarray) -> np.ndarray:
    """Index into ``TIP_DIRECTIONS`` of each state (…, 2 lateral/forward) on the support of both
    feet: the edges the whole-system CoP lies on (beyond ``EDGE`` of the support's half-width or
    half-length; the edge a foot pivots on once the other has risen), else the nearer edge; or
    ``airborne`` when no foot (…, 2) bears load."""
    lateral, forward = np.abs(support_cop[..., 0]), np.abs(support_cop[..., 1])
    side = np.where(support_cop[..., 0] >= 0, 0, 1)      # left, right
    fore = np.where(support_cop[..., 1] >= 0, 2, 3)      # forward, backward
    sideways = (lateral >= EDGE) | (lateral >= forward)
    sagittal = (forward >= EDGE) | (forward > lateral)
    corner = 4 + 2 * (fore - 2) + side                   # forward-left ... backward-right
    code = np.where(sideways & sagittal, corner, np.where(sideways, side, fore))
    return np.where(loaded.any(-1), code, TIP_DIRECTIONS.index("airborne"))


def foot_squeeze(sensor_forces: np.ndarray) -> np.ndarray:
    """(…) lateral force pair between the two feet, N, from the sensor forces (…, 2 feet, sensors,
    3; foot frames, y to the left): half the difference of the ground's lateral forces on the right
    and on the left foot, positive when the ground presses the feet towards each other. Without hip
    ab/adduction the pelvis and legs are one rigid frame in the frontal plane, closed through the
    ground, so this pair is in equilibrium at any size; its moment about each inversion axis (the
    sole lies 5 cm below it) moves that foot's CoP sideways, to the outer edge when positive."""
    fy = sensor_forces[..., 1].sum(-1)
    return (fy[..., 1] - fy[..., 0]) / 2


def fall_directions(r: Rollout) -> np.ndarray:
    """(N,) ``TIP_DIRECTIONS`` index of each env's last step (meaningful where ``r.fell``)."""
    return tip_direction(r.last_step(r.support_cop), r.last_step(r.cop_loaded))


def push_recovery(r: Rollout, perturbation: dict[str, Any]) -> dict[str, Any] | None:
    """Each foot's CoP-in-S fraction, the mean largest perturbation force (N, of any body) and the mean
    absolute foot squeeze (N, ``foot_squeeze``) against
    the time since the last push began (s, at the end of each control step, in (0, resample_s]),
    over the steps the environments lived; None unless ``perturbation`` pushes (scale > 0 and
    ``pulse_s < resample_s``)."""
    resample = float(perturbation["resample_s"])
    if perturbation["scale"] <= 0 or perturbation["pulse_s"] >= resample:
        return None
    t_end = np.arange(1, len(r.alive) + 1) / r.control_hz
    since = np.mod(t_end - 1e-9, resample) + 1e-9
    period = np.rint(since * r.control_hz).astype(np.int64)
    inside = r.cop_in_region
    force = np.linalg.norm(r.perturbation_forces, axis=-1).max(-1)
    squeeze = np.abs(foot_squeeze(r.sensor_forces))
    rows: dict[str, list[float]] = {"time_s": [], "left": [], "right": [], "force_N": [], "squeeze_N": []}
    for k in np.unique(period):
        m = r.alive & (period == k)[:, None]
        if not m.any():
            continue
        rows["time_s"].append(float(k / r.control_hz))
        for i, foot in enumerate(FEET):
            rows[foot].append(float(inside[..., i][m].mean()))
        rows["force_N"].append(float(force[m].mean()))
        rows["squeeze_N"].append(float(squeeze[m].mean()))
    return {"resample_s": resample, "pulse_s": float(perturbation["pulse_s"]), **rows}


def _named(values: np.ndarray, names: tuple[str, ...] | list[str]) -> dict[str, float]:
    return {n: float(v) for n, v in zip(names, values)}


#: Applied torque beyond a motor's limit by more than this, N·m, counts as an excess (the info
#: arrays are float32: a clipped torque reads back within ~1e-5 N·m of its limit).
LIMIT_TOLERANCE_NM = 1e-3


def motor_limit(r: Rollout, joints: list[str]) -> dict[str, Any]:
    """How often and by how much any joint applied more than its motor's limit (the draw
    ``motor_limit``, (N, J) N·m) over the steps each env lived (from the per-interval peaks ``torque_peak``)."""
    limits = np.asarray(r.draws["motor_limit"], dtype=np.float64)
    excess = np.abs(r.torque_peak) - limits[None]
    over = (excess > LIMIT_TOLERANCE_NM) & r.alive[..., None]
    ratio = np.where(r.alive[..., None], np.abs(r.torque_peak) / limits[None], 0.0)
    return {
        "steps_over_fraction": float(over.any(-1).sum() / max(r.alive.sum(), 1)),
        "envs_over": int(over.any((0, 2)).sum()),
        "largest_excess_Nm": float(max(np.where(r.alive[..., None], excess, 0.0).max(), 0.0)),
        "largest_ratio": float(ratio.max()),
        "steps_over_by_joint": _named(over.sum((0, 1)), joints),
    }


def summarize(r: Rollout, region: dict[str, float], joints: list[str]) -> dict[str, Any]:
    """The statistics of ``summary.json`` (see the module docstring for their conventions)."""
    alive = r.alive
    m = alive[..., None]
    N = alive.shape[1]
    inside = r.cop_in_region & alive[..., None]
    lived = alive.sum()
    per_cycle = r.reward_per_cycle()

    abs_tau = np.where(m, np.abs(r.torque_peak), 0.0)
    first = abs_tau[: r.steps_per_cycle]

    def peaks(a: np.ndarray) -> dict[str, dict[str, float]]:
        per_env = a.max(0)  # (N, J)
        return {"max": _named(per_env.max(0), joints), "median_env": _named(np.median(per_env, 0), joints)}

    err = np.where(m, r.joint_pos - r.ref_pos, 0.0)
    rms = np.sqrt((err ** 2).sum((0, 1)) / lived)

    def force_peaks(f: np.ndarray) -> dict[str, float]:
        mag = np.where(m, np.linalg.norm(f, axis=-1), 0.0)
        return _named(mag.max((0, 1)), FORCE_BODIES)

    both_loaded = alive & r.cop_loaded.all(-1)
    lat_l, lat_r = r.cop[..., 0, 0][both_loaded], r.cop[..., 1, 0][both_loaded]
    if lat_l.size > 1 and lat_l.std() > 1e-9 and lat_r.std() > 1e-9:
        corr = float(np.corrcoef(lat_l, -lat_r)[0, 1])
    else:
        corr = 0.0
    s = lat_l + lat_r if lat_l.size else np.zeros(1)
    terms = (r.reward_terms * m).sum((0, 1)) / lived
    squeeze_all = np.abs(foot_squeeze(r.sensor_forces))
    squeeze = squeeze_all[both_loaded]
    lateral_out = both_loaded[..., None] & (np.abs(r.cop[..., 0]) > region["lateral"] / 2)
    preloaded = (squeeze_all > SQUEEZE_N)[..., None] & lateral_out
    return {
        "episodes": int(N),
        **_falls(r, joints),
        "mean_episode_length_s": float(r.length.mean() / r.control_hz),
        "episode_length_steps": [int(v) for v in r.length],
        "cop_in_region_fraction": {"left": float(inside[..., 0].sum() / lived),
                                   "right": float(inside[..., 1].sum() / lived),
                                   "both": float(inside.all(-1).sum() / lived)},
        "cop_loaded_fraction": {f: float((r.cop_loaded[..., i] & alive).sum() / lived) for i, f in enumerate(FEET)},
        "reward_mean": float(r.reward[alive].mean()),
        "reward_terms_mean": _named(terms, REWARD_TERMS),
        "reward_per_cycle_mean": [float(v) for v in per_cycle.mean(0)],
        "reward_per_cycle": [[float(v) for v in row] for row in per_cycle],
        "peak_abs_torque": {"first_cycle": peaks(first), "overall": peaks(abs_tau)},
        "motor_limit": motor_limit(r, joints),
        "rms_tracking_error": _named(rms, joints),
        "peak_perturbation_force": force_peaks(r.perturbation_forces),
        "peak_strap_force": force_peaks(r.strap_forces),
        "foot_squeeze": {
            "median_abs_N": float(np.median(squeeze)) if squeeze.size else 0.0,
            "p95_abs_N": float(np.percentile(squeeze, 95)) if squeeze.size else 0.0,
            "over_threshold_fraction": float((squeeze > SQUEEZE_N).mean()) if squeeze.size else 0.0,
            "threshold_N": SQUEEZE_N,
            "lateral_exits_under_preload": _named(
                preloaded.sum((0, 1)) / np.maximum(lateral_out.sum((0, 1)), 1), FEET),
        },
        "foot_travel": foot_travel(r),
        "cop_lateral_symmetry": {
            "mean_left": float(lat_l.mean()) if lat_l.size else 0.0,
            "mean_right": float(lat_r.mean()) if lat_r.size else 0.0,
            "mean_sum": float(s.mean()),
            "rms_sum": float(np.sqrt((s ** 2).mean())),
            "correlation_left_vs_mirrored_right": corr,
        },
    }


def foot_travel(r: Rollout) -> dict[str, dict[str, float]]:
    """Each environment's largest slide and rise of either foot over the steps it lived (m): their
    median and 90th percentile over environments, and the largest."""
    lived = r.alive[..., None, None]
    per_env = np.where(lived, r.foot_travel, -np.inf).max((0, 2))  # (N, [slide, rise])
    return {name: {"median_env": float(np.median(v)), "p90_env": float(np.percentile(v, 90)), "max": float(v.max())}
            for name, v in (("slide_m", per_env[:, 0]), ("rise_m", per_env[:, 1]))}


def _falls(r: Rollout, joints: list[str]) -> dict[str, Any]:
    """Fall rate and count, falls by reason and by tip direction, and each fall with its time,
    direction, whole-system CoP on the support and randomization draw."""
    fallen = np.flatnonzero(r.fell)
    strength = r.draws["strength"]
    weakest = strength.argmin(1)
    direction = fall_directions(r)
    last = r.last_step(r.support_cop)
    return {
        "fall_rate": float(r.fell.mean()),
        "falls": int(r.fell.sum()),
        "falls_by_reason": {name: int((r.fall_reason[fallen] == code).sum())
                            for code, name in enumerate(FALL_REASONS) if code > 0},
        "falls_by_direction": {name: int((direction[fallen] == code).sum()) for code, name in enumerate(TIP_DIRECTIONS)},
        "fallen": [{"env": int(i), "time_s": float(r.length[i] / r.control_hz),
                    "reason": FALL_REASONS[r.fall_reason[i]], "direction": TIP_DIRECTIONS[direction[i]],
                    "support_cop": [float(v) for v in last[i]],
                    "friction": float(r.draws["friction"][i]), "latency_s": float(r.draws["latency"][i]),
                    "weakest_motor": joints[weakest[i]], "weakest_strength": float(strength[i, weakest[i]]),
                    "total_mass_kg": float(r.draws["total_mass"][i]), "strength": _named(strength[i], joints)}
                   for i in fallen],
    }
