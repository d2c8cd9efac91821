"""The squat in MuJoCo next to exorl: an MJCF model built from the same URDFs and presets, the
same PD targets, timed over the same env-steps (`exorl bench --mujoco`; needs `exorl[mujoco]`).

The same in both engines:

- the exoskeleton of `urdf/exo.urdf` and, for Case 3, the human of `urdf/human.urdf` (links,
  masses, inertias, joint axes and limits, spherical human hips), on a free-floating pelvis;
- 1/900 s physics steps, 30 per 30 Hz env-step, gravity and the Coulomb coefficient of `[env.sim]`;
- the PD law `clip(kp (q_ref - q) - kv qdot, ±tau_max)` of `[env.pd]`, evaluated in every physics
  step with the damping term implicit (MuJoCo's `implicitfast`), and the 0.01 kg·m² armature;
- the PD targets: exorl's own filtered targets for zero residual actions (the reference through
  the 6 Hz filter), interpolated linearly over the 30 physics steps (an integrator actuator whose
  activation ramps from one target to the next, `actearly` so that step k uses the k-th point);
- the feet: the four sensor spheres under each foot are its only ground contact; the waist,
  thigh and shank collisions (cylinders as capsules of the same length, as exorl makes them) touch
  the ground and nothing else;
- Case 3: the human pelvis on a vertical slide of the waist with the `k_pelvis`/`c_pelvis` spring
  (±0.15 m), four zero-length `k_strap` springs 90° apart at each thigh and shank strap, each
  human foot held by four `k_weld` springs at exorl's clamp anchors, the passive joint stiffness
  and damping of `[env.human]`.

What differs:

- Contacts. exorl stands each sensor on an explicit elastic pad (normal and shear spring-dampers,
  Coulomb-capped; or Rapier's rigid contacts on `contact.model = rigid`); MuJoCo solves its soft
  contact constraints, the same for both models: elliptic friction cone, the Coulomb coefficient,
  impedance 0.99 and the stiffest reference MuJoCo advises (time constant 2 physics steps,
  critically damped), for normal and friction alike. Standing, the whole load rests on the
  spheres in both, but MuJoCo's feet barely sink and do not shear elastically. (A reference
  matched to the pads' whole-body bounce instead, 45 Hz for the exoskeleton and 22 Hz with the
  human, leaves MuJoCo's friction so soft that case3's loaded feet creep back 5 cm by 1.6 s.)
- Springs. The straps and foot clamps are zero-length MuJoCo tendons: the same force k d, but
  their damping acts along the spring's line only (exorl's on the whole relative velocity), and
  it is implicit as is the pelvis spring's (exorl's springs are explicit forces).
- Limits: MuJoCo clips the actuator force of the step, where exorl re-solves a joint whose
  end-of-step velocity carries the torque past the limit (docs/physics.md); joint stops are
  MuJoCo's soft limit constraints.
- The env: exorl also computes observations, rewards, CoPs, fall checks and info arrays, and
  restarts an env that falls; the MuJoCo loop only steps the physics (its fall check runs
  untimed) and a MuJoCo env that falls carries on.
"""

from __future__ import annotations

import math
import os
import time
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

import exorl
from exorl import _core

#: Anchors of each foot clamp in the foot frame (exo_core::human::foot_clamp_anchors).
FOOT_CLAMP = ((0.095, 0.04, -0.03), (0.095, -0.04, -0.03), (-0.065, 0.0, -0.03), (0.015, 0.0, 0.02))
#: Exoskeleton link -> human link held by a strap (femur straps, then tibia straps).
STRAPPED = (("thigh_l", "human_thigh_l"), ("thigh_r", "human_thigh_r"), ("shank_l", "human_shank_l"), ("shank_r", "human_shank_r"))
#: Exoskeleton foot -> human foot held by a clamp.
CLAMPED = (("foot_l", "human_foot_l"), ("foot_r", "human_foot_r"))
#: Impedance of every MuJoCo contact (see the module doc).
CONTACT_IMPEDANCE = 0.99


def require_mujoco() -> Any:
    """The `mujoco` module, or an ExorlError naming the extra that installs it."""
    try:
        import mujoco
    except ImportError as e:
        raise exorl.ExorlError("the MuJoCo comparison needs the optional dependency mujoco: "
                               "pip install 'exorl[mujoco]'") from e
    return mujoco


def _vec(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _rpy_quat(rpy: list[float]) -> list[float]:
    """URDF roll-pitch-yaw (extrinsic x, y, z) as a MuJoCo quaternion (w, x, y, z)."""
    (cr, sr), (cp, sp), (cy, sy) = ((math.cos(a / 2), math.sin(a / 2)) for a in rpy)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def _origin(el: ET.Element | None) -> dict[str, str]:
    """MJCF `pos` and `quat` attributes of a URDF `<origin>`."""
    if el is None:
        return {"pos": "0 0 0"}
    xyz = [float(v) for v in el.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in el.get("rpy", "0 0 0").split()]
    return {"pos": _vec(xyz), **({"quat": _vec(_rpy_quat(rpy))} if any(rpy) else {})}


class _Urdf:
    """A URDF's links and, per parent link, the joints to its children."""

    def __init__(self, text: str):
        robot = ET.fromstring(text)
        self.links = {link.get("name"): link for link in robot.findall("link")}
        self.children: dict[str, list[ET.Element]] = {}
        for j in robot.findall("joint"):
            self.children.setdefault(j.find("parent").get("link"), []).append(j)
        child_links = {j.find("child").get("link") for js in self.children.values() for j in js}
        (self.root,) = [n for n in self.links if n not in child_links]


def _add_link(parent: ET.Element, urdf: _Urdf, name: str, frame: dict[str, str], joint: dict[str, str] | None,
              joint_of: Any, collide: bool) -> None:
    """Adds URDF link `name` and its subtree under `parent`; `joint_of(urdf_joint)` gives the
    MJCF joint attributes of each child's joint (None: welded)."""
    link = urdf.links[name]
    body = ET.SubElement(parent, "body", name=name, **frame)
    if joint is not None:
        ET.SubElement(body, "joint", **joint)
    inertial = link.find("inertial")
    i = inertial.find("inertia")
    full = [float(i.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
    ET.SubElement(body, "inertial", mass=inertial.find("mass").get("value"), fullinertia=_vec(full),
                  **_origin(inertial.find("origin")))
    for c in link.findall("collision") if collide else []:
        (shape,) = list(c.find("geometry"))
        attrs = {"name": f"{name}/{c.get('name')}", "contype": "0", "conaffinity": "1", **_origin(c.find("origin"))}
        if shape.tag == "box":
            attrs.update(type="box", size=_vec(float(v) / 2 for v in shape.get("size").split()))
        elif shape.tag == "sphere":
            attrs.update(type="sphere", size=shape.get("radius"))
        else:  # a cylinder becomes a capsule of the same length, as in exorl's world
            r, half = float(shape.get("radius")), float(shape.get("length")) / 2
            attrs.update(type="capsule", size=_vec([r, max(half - r, 0.0)]))
        ET.SubElement(body, "geom", **attrs)
    for j in urdf.children.get(name, []):
        _add_link(body, urdf, j.find("child").get("link"), _origin(j.find("origin")), joint_of(j), joint_of, collide)


def _hinge(j: ET.Element, **extra: str) -> dict[str, str] | None:
    """MJCF attributes of a URDF revolute (hinge), spherical (ball) or fixed (None) joint."""
    kind = j.get("type")
    if kind == "fixed":
        return None
    if kind == "spherical":
        return {"name": j.get("name"), "type": "ball", **extra}
    limit = j.find("limit")
    return {"name": j.get("name"), "type": "hinge", "axis": j.find("axis").get("xyz"), "limited": "true",
            "range": f"{limit.get('lower')} {limit.get('upper')}", **extra}


def _strap_anchors(depth: float, radius: float) -> list[tuple[float, float, float]]:
    """exo_core::human::strap_anchors: front, left, back, right at `depth` below the joint."""
    return [(radius, 0.0, -depth), (0.0, radius, -depth), (-radius, 0.0, -depth), (0.0, -radius, -depth)]


def mjcf(config: str = "case1", **overrides: Any) -> str:
    """The MJCF text of a preset's world: the exoskeleton (and the human with its springs, where
    the preset has one) from the URDFs exorl loads, on a ground plane, with one PD actuator per
    actuated joint in `exorl._core.JOINTS` order."""
    cfg = exorl.resolve_config(config, **overrides)
    info = exorl.model_info(config, **overrides)
    sim, pd, human = cfg["sim"], cfg["pd"], cfg["human"]
    root = ET.Element("mujoco", model=f"exorl_{config}")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(root, "option", timestep=f"{1.0 / sim['physics_hz']:.12g}", gravity=_vec([0, 0, -sim["gravity"]]),
                  integrator="implicitfast", cone="elliptic")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", condim="3", friction=_vec([sim["friction"], 0, 0]),
                  solref=_vec([2.0 / sim["physics_hz"], 1.0]), solimp=_vec([CONTACT_IMPEDANCE, CONTACT_IMPEDANCE, 0.001]))
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "geom", name="ground", type="plane", size="0 0 1", contype="1", conaffinity="0")

    actuated = set(_core.JOINTS)
    exo = _Urdf(info["urdf"])
    _add_link(world, exo, exo.root, {}, {"name": "root", "type": "free"},
              lambda j: _hinge(j, **({"armature": str(cfg["model"]["armature"])} if j.get("name") in actuated else {})),
              collide=True)
    if human["enabled"]:
        person = _Urdf(info["human_urdf"])

        def passive(j: ET.Element) -> dict[str, str] | None:
            name = j.get("name")
            k = human["hip_stiffness"] if "hip" in name else human["knee_stiffness"] if "knee" in name else human["ankle_stiffness"]
            return _hinge(j, stiffness=str(k), damping=str(human["joint_damping"]))

        slide = {"name": "pelvis_slide", "type": "slide", "axis": "0 0 1", "range": "-0.15 0.15",
                 "stiffness": str(human["k_pelvis"]), "damping": str(human["c_pelvis"])}
        _add_link(world.find(f"body[@name='{exo.root}']"), person, person.root, {}, slide, passive, collide=False)
        tendons = ET.SubElement(root, "tendon")
        femur = _strap_anchors(human["femur_strap"], human["strap_radius"])
        tibia = _strap_anchors(human["tibia_strap"], human["strap_radius"])
        springs = [(a, b, femur if "thigh" in a else tibia, human["k_strap"], human["c_strap"]) for a, b in STRAPPED]
        springs += [(a, b, FOOT_CLAMP, human["k_weld"], human["c_weld"]) for a, b in CLAMPED]
        for a, b, anchors, k, c in springs:
            for s, p in enumerate(anchors):
                for link in (a, b):
                    ET.SubElement(root.find(f".//body[@name='{link}']"), "site", name=f"{link}/{s}", pos=_vec(p))
                spring = ET.SubElement(tendons, "spatial", name=f"{b}/{s}", stiffness=str(k), damping=str(c), springlength="0")
                ET.SubElement(spring, "site", site=f"{a}/{s}")
                ET.SubElement(spring, "site", site=f"{b}/{s}")

    actuators = ET.SubElement(root, "actuator")
    kp, kv = pd["kp"], pd["kv"]
    for name, effort in zip(_core.JOINTS, info["effort_limits"]):
        limit = effort * pd["torque_scale"]
        ET.SubElement(actuators, "general", name=name, joint=name, dyntype="integrator", actearly="true",
                      gainprm=str(kp), biastype="affine", biasprm=_vec([0, -kp, -kv]), forcerange=_vec([-limit, limit]))
    return ET.tostring(root, encoding="unicode")


def load(config: str = "case1", **overrides: Any) -> Any:
    """The compiled `mujoco.MjModel` of :func:`mjcf`."""
    return require_mujoco().MjModel.from_xml_string(mjcf(config, **overrides))


def exorl_targets(config: str, steps: int, **overrides: Any) -> dict[str, np.ndarray]:
    """The PD targets of `steps` env-steps of zero residual actions from the motion's start, rad,
    (steps + 1, 8) with the start pose first, the reference joint angles at each step and the start
    state (pelvis position, quaternion w-x-y-z, joint angles). They depend on the motion and the
    action filter only, so the exoskeleton alone runs them (no human to fall)."""
    env = exorl.make_vec(config, num_envs=1, seed=0, action_mode="residual", randomization="none", rsi=False,
                         num_threads=1, episode_cycles=steps, **{**overrides, "human.enabled": False})  # no truncation
    _, info = env.reset(seed=0)
    start = {"pelvis_pos": info["pelvis_pos"][0].astype(float), "pelvis_quat": np.roll(info["pelvis_quat"][0], 1).astype(float),
             "joint_pos": info["joint_pos"][0].astype(float)}
    targets, ref = [info["joint_pos"][0].astype(float)], [info["ref_pos"][0].astype(float)]
    zeros = np.zeros((1, _core.ACTION_DIM), np.float32)
    for _ in range(steps):
        _, _, _, _, info = env.step(zeros)
        targets.append(info["target"][0].astype(float))
        ref.append(info["ref_pos"][0].astype(float))
    env.close()
    return {"targets": np.array(targets), "ref_pos": np.array(ref), **start}


class MujocoSquat:
    """MuJoCo worlds of one preset stepped with exorl's PD targets, one `MjData` per env."""

    def __init__(self, config: str, targets: dict[str, np.ndarray], **overrides: Any):
        self.mujoco = require_mujoco()
        self.model = load(config, **overrides)
        self.targets = targets
        cfg = exorl.resolve_config(config, **overrides)
        self.control_hz = cfg["sim"]["control_hz"]
        self.substeps = round(1.0 / (self.model.opt.timestep * self.control_hz))
        mj, m = self.mujoco, self.model
        human = ET.fromstring(exorl.model_info(config, **overrides)["human_urdf"]).findall("joint") if cfg["human"]["enabled"] else []
        self.ball_axes = {j.get("name"): np.array(j.find("axis").get("xyz").split(), float) for j in human if j.get("type") == "spherical"}
        start = mj.MjData(m)
        self._pose(start, targets["pelvis_pos"], targets["pelvis_quat"], targets["joint_pos"])
        self.state = mj.mjtState.mjSTATE_INTEGRATION
        self.start_state = np.empty(mj.mj_stateSize(m, self.state))
        mj.mj_getState(m, start, self.start_state, self.state)
        self.weight = float(m.body_mass.sum() * -m.opt.gravity[2])
        self.sensor_geoms = {i for i in range(m.ngeom) if "/sensor_" in (m.geom(i).name or "")}
        self.ground = m.geom("ground").id

    def _pose(self, d: Any, pos: np.ndarray, quat: np.ndarray, q: np.ndarray) -> None:
        """Puts `d` at a pelvis pose and exoskeleton joint angles, the human following them."""
        m = self.model
        d.qpos[:7] = np.concatenate([pos, quat])
        for name, angle in zip(_core.JOINTS, q):
            d.qpos[m.joint(name).qposadr[0]] = angle
            human = f"human_{name}"
            if self.mujoco.mj_name2id(m, self.mujoco.mjtObj.mjOBJ_JOINT, human) < 0:
                continue
            adr = m.joint(human).qposadr[0]
            if human in self.ball_axes:  # turned about its URDF axis
                d.qpos[adr:adr + 4] = [math.cos(angle / 2), *(math.sin(angle / 2) * self.ball_axes[human])]
            else:
                d.qpos[adr] = angle
        d.act[:] = q

    def data(self) -> Any:
        """A fresh `MjData` at the start state."""
        d = self.mujoco.MjData(self.model)
        self.reset(d)
        self.mujoco.mj_forward(self.model, d)
        return d

    def reset(self, d: Any) -> None:
        """Puts `d` back at the start state."""
        self.mujoco.mj_setState(self.model, d, self.start_state, self.state)

    def ramp(self, d: Any, k: int) -> None:
        """Sets the PD targets of env-step `k` (from 0): a linear ramp from target k to target k + 1
        over its physics steps."""
        a, b = self.targets["targets"][k], self.targets["targets"][k + 1]
        d.act[:] = a
        d.ctrl[:] = (b - a) * self.control_hz

    def step(self, d: Any, k: int) -> None:
        """Env-step `k`: its 30 physics steps."""
        self.ramp(d, k)
        self.mujoco.mj_step(self.model, d, self.substeps)

    def ground_force(self, d: Any) -> tuple[float, bool]:
        """The ground's total vertical force on the model, N, and whether a body other than the
        foot sensors touches the ground."""
        f6, total, body = np.zeros(6), 0.0, False
        for i in range(d.ncon):
            c = d.contact[i]
            if self.ground not in (c.geom1, c.geom2):
                continue
            self.mujoco.mj_contactForce(self.model, d, i, f6)
            total += f6[0] * c.frame[2]
            body |= (c.geom2 if c.geom1 == self.ground else c.geom1) not in self.sensor_geoms
        return total, body

    def reference_root(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """Pelvis height (m) and rotation matrix that put the soles flat on the ground for the
        joint angles `q` (exo_core::kinematics::grounded_root)."""
        mj, m = self.mujoco, self.model
        d = mj.MjData(m)
        self._pose(d, np.zeros(3), np.array([1.0, 0, 0, 0]), q)
        mj.mj_kinematics(m, d)
        level = d.body("foot_l").xmat.reshape(3, 3).T
        soles = [d.body(f).xpos + d.body(f).xmat.reshape(3, 3) @ self._sole(f) for f in ("foot_l", "foot_r")]
        return float(-(level @ np.mean(soles, axis=0))[2]), level

    def _sole(self, foot: str) -> np.ndarray:
        """The foot's sole centre in its frame: the mean of its sensors' lowest points."""
        m = self.model
        geoms = [g for g in self.sensor_geoms if m.geom_bodyid[g] == m.body(foot).id]
        return np.mean([m.geom_pos[g] - [0, 0, m.geom_size[g][0]] for g in geoms], axis=0)

    def soles(self, d: Any) -> np.ndarray:
        """World positions of both sole centres, (2, 3), m."""
        return np.array([d.body(f).xpos + d.body(f).xmat.reshape(3, 3) @ self._sole(f) for f in ("foot_l", "foot_r")])


def check_mujoco(sim: MujocoSquat, steps: int, episode: dict[str, float]) -> dict[str, Any]:
    """One PD-tracked squat of `steps` env-steps: the vertical ground force over the weight in
    the env-step ending the standing phase (0.5 s), the pelvis height at the bottom (2 s), and
    the first fall by exorl's criteria (`[env.episode]`: pelvis height or tilt off the reference,
    a foot lifted or slid, another body on the ground) with its time, s."""
    d = sim.data()
    start = sim.soles(d)
    out: dict[str, Any] = {"fell_at": None, "reason": None}
    for k in range(steps):
        sim.ramp(d, k)
        forces = []
        for _ in range(sim.substeps):
            sim.mujoco.mj_step(sim.model, d)
            forces.append(sim.ground_force(d))
        if k + 1 == round(0.5 * sim.control_hz):
            out["standing_grf_over_weight"] = float(np.mean([f for f, _ in forces])) / sim.weight
        if k + 1 == round(2.0 * sim.control_hz):
            out["bottom_pelvis_z"] = float(d.qpos[2])
        height, level = sim.reference_root(sim.targets["ref_pos"][k + 1])
        pelvis = d.body("pelvis").xmat.reshape(3, 3)
        tilt = math.degrees(math.acos(np.clip((np.trace(pelvis.T @ level) - 1) / 2, -1, 1)))
        soles = sim.soles(d)
        checks = [("height", abs(d.qpos[2] - height) > episode["max_height_error"]),
                  ("tilt", tilt > episode["max_tilt_deg"]),
                  ("foot_lift", (soles[:, 2] - start[:, 2]).max() > episode["foot_lift"]),
                  ("foot_slide", np.linalg.norm(soles[:, :2] - start[:, :2], axis=1).max() > episode["foot_slide"]),
                  ("body_contact", any(body for _, body in forces))]
        reason = next((name for name, fell in checks if fell), None)
        if reason and out["fell_at"] is None:
            out.update(fell_at=(k + 1) / sim.control_hz, reason=reason)
    return out


def check_exorl(config: str, steps: int, **overrides: Any) -> dict[str, Any]:
    """exorl's counterpart of :func:`check_mujoco` on the same squat (one env, no randomization;
    after a fall the env restarts the squat, so the bottom height is that of a fallen run's
    restart only if it fell before 2 s)."""
    env = exorl.make_vec(config, num_envs=1, seed=0, action_mode="residual", randomization="none", rsi=False,
                         num_threads=1, **overrides)
    env.reset(seed=0)
    sim = exorl.resolve_config(config, **overrides)["sim"]
    hz = sim["control_hz"]
    out: dict[str, Any] = {"fell_at": None, "reason": None}
    zeros = np.zeros((1, _core.ACTION_DIM), np.float32)
    for k in range(steps):
        _, _, terminated, _, info = env.step(zeros)
        if k + 1 == round(0.5 * hz):
            weight = info["total_mass"][0] * sim["gravity"]
            out["standing_grf_over_weight"] = float(info["sensor_forces"][0][..., 2].sum() / weight)
        if k + 1 == round(2.0 * hz):
            out["bottom_pelvis_z"] = float(info["pelvis_pos"][0][2])
        if terminated[0] and out["fell_at"] is None:
            out.update(fell_at=(k + 1) / hz, reason=_core.FALL_REASONS[int(info["fall_reason"][0])])
    env.close()
    return out


def squat_steps(config: str, **overrides: Any) -> int:
    """Env-steps in one period of a preset's motion."""
    env = exorl.make_vec(config, num_envs=1, seed=0, randomization="none", rsi=False, num_threads=1, **overrides)
    steps = env.episode_steps // exorl.resolve_config(config, **overrides)["episode"]["cycles"]
    env.close()
    return steps


class ExorlBatch:
    """`num_envs` exorl envs on `threads` threads, timed over squats of zero residual actions."""

    def __init__(self, config: str, num_envs: int, threads: int, steps: int, **overrides: Any):
        self.env = exorl.make_vec(config, num_envs=num_envs, seed=0, action_mode="residual", randomization="none",
                                  rsi=False, num_threads=threads, copy=False, **overrides)
        self.steps = steps
        self.zeros = np.zeros((num_envs, _core.ACTION_DIM), np.float32)
        self.env.reset(seed=0)
        for _ in range(10):
            self.env.step(self.zeros)

    def squat(self) -> float:
        """Seconds for `steps` env-steps from the motion's start."""
        self.env.reset(seed=0)
        start = time.perf_counter()
        for _ in range(self.steps):
            self.env.step(self.zeros)
        return time.perf_counter() - start

    def close(self) -> None:
        """Closes the envs."""
        self.env.close()


class MujocoBatch:
    """`num_envs` MuJoCo worlds (one `MjData` each) split over `threads` threads that each step
    their share in turn (`mj_step` releases the GIL) and meet after every env-step."""

    def __init__(self, sim: MujocoSquat, num_envs: int, threads: int, steps: int):
        self.sim, self.steps = sim, steps
        self.datas = [sim.data() for _ in range(num_envs)]
        self.shares = [self.datas[i::threads] for i in range(threads)]
        self.pool = ThreadPoolExecutor(threads) if threads > 1 else None
        for k in range(10):
            self._advance(self.datas, k)

    def _advance(self, share: list, k: int) -> None:
        for d in share:
            self.sim.step(d, k)

    def squat(self) -> float:
        """Seconds for `steps` env-steps from the start state."""
        for d in self.datas:
            self.sim.reset(d)
        start = time.perf_counter()
        for k in range(self.steps):
            if self.pool is None:
                self._advance(self.datas, k)
            else:
                list(self.pool.map(self._advance, self.shares, [k] * len(self.shares)))
        return time.perf_counter() - start

    def close(self) -> None:
        """Stops the threads."""
        if self.pool is not None:
            self.pool.shutdown()


def compare(configs: list[str], num_envs: list[int], threads: list[int], seconds: float,
            overrides: dict[str, Any] | None = None) -> dict[str, list[dict[str, Any]]]:
    """exorl and MuJoCo on the same squats: for every preset, thread count (0 = one per core) and
    batch size, the env-steps/s of each over the same whole squats, the engines taking turns squat
    by squat (so that both see the same load on a shared machine) until each has run `seconds`;
    and each engine's physical check of one PD-tracked squat (:func:`check_exorl`,
    :func:`check_mujoco`)."""
    require_mujoco()
    overrides = overrides or {}
    rows, checks = [], []
    for config in configs:
        steps = squat_steps(config, **overrides)
        sim = MujocoSquat(config, exorl_targets(config, steps, **overrides), **overrides)
        episode = exorl.resolve_config(config, **overrides)["episode"]
        checks.append({"engine": "exorl", "config": config, **check_exorl(config, steps, **overrides)})
        checks.append({"engine": "mujoco", "config": config, **check_mujoco(sim, steps, episode)})
        for t in threads:
            t = t or os.cpu_count() or 1
            for n in num_envs:
                batches = {"exorl": ExorlBatch(config, n, t, steps, **overrides), "mujoco": MujocoBatch(sim, n, t, steps)}
                elapsed, squats = dict.fromkeys(batches, 0.0), 0
                while min(elapsed.values()) < seconds:
                    for engine, batch in batches.items():
                        elapsed[engine] += batch.squat()
                    squats += 1
                for engine, batch in batches.items():
                    batch.close()
                    rate = squats * steps * n / elapsed[engine]
                    rows.append({"engine": engine, "config": config, "threads": t, "num_envs": n, "env_steps": squats * steps * n,
                                 "env_steps_per_s": rate, "physics_steps_per_s": rate * sim.substeps})
    return {"results": rows, "checks": checks}


def markdown(result: dict[str, list[dict[str, Any]]]) -> str:
    """The timings and the physical checks of :func:`compare` as two markdown tables."""
    lines = ["| engine | preset | threads | envs | env-steps/s | physics steps/s |", "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['engine']} | {r['config']} | {r['threads']} | {r['num_envs']} | {r['env_steps_per_s']:,.0f} | "
              f"{r['physics_steps_per_s']:,.0f} |" for r in result["results"]]
    lines += ["", "| engine | preset | vertical ground force / weight at 0.5 s | pelvis height at 2 s (m) | PD-tracked squat |",
              "| --- | --- | --- | --- | --- |"]
    for c in result["checks"]:
        fall = "stands and squats" if c["fell_at"] is None else f"falls at {c['fell_at']:.2f} s ({c['reason']})"
        lines.append(f"| {c['engine']} | {c['config']} | {c['standing_grf_over_weight']:.4f} | {c['bottom_pelvis_z']:.4f} | {fall} |")
    return "\n".join(lines)
