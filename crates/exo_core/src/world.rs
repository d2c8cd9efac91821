//! The Rapier world of one exoskeleton: a reduced-coordinate multibody with a floating pelvis on
//! flat ground, driven by the PD law with implicit damping, read out through its foot sensors.

use crate::control::{PdGains, StablePd};
use crate::cop::{cop, Cop};
use crate::config::ContactConfig;
use crate::contact::Pad;
pub use crate::coupling::HumanParams;
use crate::coupling::HumanCoupling;
use crate::multibody::{mass_props, na_vec, pose, refresh_link_velocities, to_iso, vec3, urdf_joint, weld_to_root};
use crate::error::{ExoError, Result};
use crate::human::SpringLoad;
use crate::kinematics::{link_poses, origin_iso};
use crate::model::{Model, Shape, Solid};
use crate::names::{NUM_FEET, NUM_JOINTS, SENSORS_PER_FOOT};
use rapier3d::na::{DMatrix, DVector, Isometry3, Point3, Vector3};
use rapier3d::prelude::*;
use std::sync::Arc;

/// Collision group of the ground.
const GROUND: Group = Group::GROUP_1;
/// Collision group of the robot's bodies (they touch the ground only).
const ROBOT: Group = Group::GROUP_2;

/// Below this total normal force (N) a foot counts as unloaded and its CoP is its centre.
pub const MIN_FOOT_FORCE: f64 = 1.0;

/// Everything needed to build one world besides the model. Defaults are the paper's values.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldParams {
    /// Physics time step, s (paper: 1/900).
    pub dt: f64,
    /// Rapier solver iterations per step. Rapier's iterations are substeps, so 1 keeps the true
    /// integration rate at 1/dt.
    pub solver_iterations: usize,
    /// Gravitational acceleration, m/s² (pointing down, -z).
    pub gravity: f64,
    /// Coulomb friction coefficient between sensors and ground.
    pub friction: f64,
    /// PD gains.
    pub gains: PdGains,
    /// Motor strength per actuated joint: scales the URDF effort limit.
    pub strength: [f64; NUM_JOINTS],
    /// Reflected rotor inertia added to each actuated joint, kg·m². 0.01 is the order of the
    /// drives' value and keeps explicit PD stiffness stable on the light ankle links.
    pub armature: f64,
    /// Per-link mass scale ([`Model::links`] order); empty means 1.
    pub mass_scale: Vec<f64>,
    /// Per-link inertia scale; empty means 1.
    pub inertia_scale: Vec<f64>,
    /// Per-link scale of the centre-of-mass offset from the link origin; empty means 1.
    pub com_scale: Vec<f64>,
    /// Hold the pelvis fixed in space (a test rig) instead of floating.
    pub fixed_root: bool,
    /// The passive human strapped in (Case 3), if any.
    pub human: Option<HumanParams>,
    /// Physics steps the sensor forces are averaged over (the env uses one control step).
    pub sensor_window: usize,
    /// Elastic sensor pads on the ground ([`crate::contact`]); `None`: Rapier's rigid contacts.
    pub pads: Option<ContactConfig>,
}

impl Default for WorldParams {
    fn default() -> Self {
        Self {
            dt: 1.0 / 900.0,
            solver_iterations: 1,
            gravity: 9.81,
            friction: 1.0,
            gains: PdGains { kp: 900.0, kv: 40.0 },
            strength: [1.0; NUM_JOINTS],
            armature: 0.01,
            mass_scale: Vec::new(),
            inertia_scale: Vec::new(),
            com_scale: Vec::new(),
            fixed_root: false,
            human: None,
            sensor_window: 30,
            pads: None,
        }
    }
}

/// An actuated joint as the world sees it.
#[derive(Clone, Copy, Debug)]
struct Actuator {
    /// Multibody link index of the joint's child.
    link: usize,
    /// Index of its DoF in the generalized coordinates.
    dof: usize,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
    /// Joint axis in the child link frame.
    axis: Vector,
    /// Torque limit, N·m.
    limit: f64,
}

/// One simulated exoskeleton on flat ground.
pub struct ExoWorld {
    world: PhysicsWorld,
    model: Arc<Model>,
    bodies: Vec<RigidBodyHandle>,
    masses: Vec<f64>,
    multibody: MultibodyJointHandle,
    actuators: [Actuator; NUM_JOINTS],
    ground: ColliderHandle,
    sensors: [[ColliderHandle; SENSORS_PER_FOOT]; NUM_FEET],
    body_colliders: Vec<ColliderHandle>,
    gains: PdGains,
    splits: [StablePd; NUM_JOINTS],
    torque: [f64; NUM_JOINTS],
    time: f64,
    human: Option<HumanCoupling>,
    force_window: Vec<[[Vector3<f64>; SENSORS_PER_FOOT]; NUM_FEET]>,
    force_window_len: usize,
    force_slot: usize,
    /// The elastic pads' parameters and Coulomb coefficient, when the sensors stand on pads.
    pads: Option<(ContactConfig, f64)>,
    pad_state: [[Pad; SENSORS_PER_FOOT]; NUM_FEET],
    /// Ground force on each pad over the last step, world frame, N.
    pad_forces: [[Vector3<f64>; SENSORS_PER_FOOT]; NUM_FEET],
}

fn collider(solid: &Solid) -> ColliderBuilder {
    let b = match solid.shape {
        Shape::Cuboid { half } => ColliderBuilder::cuboid(half[0] as Real, half[1] as Real, half[2] as Real),
        Shape::Cylinder { radius, half_length } => ColliderBuilder::capsule_z((half_length - radius).max(0.0) as Real, radius as Real),
        Shape::Ball { radius } => ColliderBuilder::ball(radius as Real),
    };
    b.position(pose(&origin_iso(&solid.origin))).density(0.0)
}

/// The whole-step friction impulse of a contact in world coordinates.
///
/// Rapier keeps the step's total friction impulse `total` in the contact's tangent basis
/// `(t1, n x t1)`, which it does not store; it stores the last substep's impulse both in that
/// basis (`last`) and in world coordinates (`last_world`). Since `last_world` is `last` expressed
/// in the basis, the basis follows: `t1` is `last_world` rotated by `-atan2(last.y, last.x)` about `n`.
fn friction_world(n: Vector, last_world: Vector, last: TangentImpulse<Real>, total: TangentImpulse<Real>) -> Vector {
    let norm = (last.x * last.x + last.y * last.y).sqrt();
    if norm <= Real::EPSILON {
        return Vector::ZERO;
    }
    let (cos, sin) = (last.x / norm, last.y / norm);
    let t1 = (last_world * cos - n.cross(last_world) * sin) / norm;
    t1 * total.x + n.cross(t1) * total.y
}

fn scale(v: &[f64], i: usize) -> f64 {
    v.get(i).copied().unwrap_or(1.0)
}

impl ExoWorld {
    /// Builds the world with the robot at `root` (pelvis pose, world frame) and joint angles `q`.
    pub fn new(model: Arc<Model>, params: &WorldParams, root: &Isometry3<f64>, q: &[f64; NUM_JOINTS]) -> Result<Self> {
        let n = model.links.len();
        for (name, v) in [("mass_scale", &params.mass_scale), ("inertia_scale", &params.inertia_scale), ("com_scale", &params.com_scale)] {
            if !v.is_empty() && v.len() != n {
                return Err(ExoError::Config(format!("{name} has {} entries for {n} links", v.len())));
            }
            if v.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                return Err(ExoError::Config(format!("{name} entries must be positive and finite")));
            }
        }
        if !(params.dt > 0.0 && params.dt.is_finite()) || params.solver_iterations == 0 {
            return Err(ExoError::Config("dt must be positive and solver_iterations at least 1".into()));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -params.gravity as Real);
        world.integration_parameters.dt = params.dt as Real;
        world.integration_parameters.num_solver_iterations = params.solver_iterations;
        world.integration_parameters.friction_model = FrictionModel::Coulomb;
        // Rapier's extra position-stabilization pass pushes the feet apart (about 30 N of lateral
        // thrust per foot when standing, shifting each CoP 1.2 cm outward); the contacts' own soft
        // bias keeps penetration at the sub-millimetre level without it.
        world.integration_parameters.num_internal_stabilization_iterations = 0;

        let ground_body = world.insert_body(RigidBodyBuilder::fixed());
        let ground = world.insert_collider(
            ColliderBuilder::cuboid(50.0, 50.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(params.friction as Real)
                .collision_groups(InteractionGroups::new(GROUND, ROBOT, InteractionTestMode::And)),
            Some(ground_body),
        );

        // Bodies at their zero-angle poses; the multibody places them at `q` below.
        let zero = link_poses(&model, root, &[0.0; NUM_JOINTS]);
        let mut bodies = Vec::with_capacity(n);
        let mut masses = Vec::with_capacity(n);
        let mut body_colliders = Vec::new();
        let robot_groups = InteractionGroups::new(ROBOT, GROUND, InteractionTestMode::And);
        for (i, link) in model.links.iter().enumerate() {
            let mass = link.mass * scale(&params.mass_scale, i);
            let rb = RigidBodyBuilder::dynamic()
                .pose(pose(&zero[i]))
                .additional_mass_properties(mass_props(link, scale(&params.mass_scale, i), scale(&params.inertia_scale, i), scale(&params.com_scale, i)))
                .can_sleep(false)
                .ccd_enabled(false);
            let h = world.insert_body(rb);
            for solid in &link.collisions {
                body_colliders.push(world.insert_collider(collider(solid).collision_groups(robot_groups), Some(h)));
            }
            bodies.push(h);
            masses.push(mass);
        }
        let mut sensors = [[ground; SENSORS_PER_FOOT]; NUM_FEET];
        // On pads the sensors' own forces stand the feet on the ground; their colliders stay out of it.
        let sensor_groups = if params.pads.is_some() { InteractionGroups::none() } else { robot_groups };
        for (f, &foot) in model.feet.iter().enumerate() {
            for (s, sensor) in model.sensors[f].iter().enumerate() {
                let c = ColliderBuilder::ball(sensor.radius as Real)
                    .translation(Vector::new(sensor.centre[0] as Real, sensor.centre[1] as Real, sensor.centre[2] as Real))
                    .density(0.0)
                    .friction(params.friction as Real)
                    .collision_groups(sensor_groups);
                sensors[f][s] = world.insert_collider(c, Some(bodies[foot]));
            }
        }

        let mut multibody = weld_to_root(&mut world, root, params.fixed_root, bodies[0]);
        for j in &model.joints {
            let h = world
                .insert_multibody_joint(bodies[j.parent], bodies[j.child], urdf_joint(j))
                .ok_or_else(|| ExoError::UrdfModel { path: model.source.clone(), reason: format!("joint `{}` closes a loop", j.name) })?;
            multibody.get_or_insert(h);
        }
        let multibody = multibody.ok_or_else(|| ExoError::UrdfModel { path: model.source.clone(), reason: "no joints".into() })?;

        let mut actuators = [Actuator { link: 0, dof: 0, parent: ground_body, child: ground_body, axis: Vector::X, limit: 0.0 }; NUM_JOINTS];
        {
            let (mb, _) = world.multibody_joints.get_mut_internal(multibody).expect("multibody just built");
            mb.set_self_contacts_enabled(false);
            // Settles the root type (a fixed root has no root DoFs) before DoF indices are read.
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
            for (k, &ji) in model.actuated.iter().enumerate() {
                let j = &model.joints[ji];
                let link = mb.links().position(|l| l.rigid_body_handle() == bodies[j.child]).expect("actuated link in multibody");
                let dof = mb.link(link).expect("link").assembly_id();
                mb.armature_mut()[dof] = params.armature as Real;
                actuators[k] = Actuator {
                    link,
                    dof,
                    parent: bodies[j.parent],
                    child: bodies[j.child],
                    axis: Vector::new(j.axis[0] as Real, j.axis[1] as Real, j.axis[2] as Real),
                    limit: j.effort * params.strength[k],
                };
            }
            let mut disp = vec![0.0; mb.ndofs()];
            for (k, a) in actuators.iter().enumerate() {
                disp[a.dof] = q[k] as Real;
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&world.bodies, true);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }
        let human = match &params.human {
            Some(hp) => Some(HumanCoupling::insert(&mut world, &model, &bodies, root, q, hp)?),
            None => None,
        };
        Ok(Self {
            world,
            model,
            bodies,
            masses,
            multibody,
            actuators,
            ground,
            sensors,
            body_colliders,
            gains: params.gains,
            splits: [StablePd { explicit: 0.0, damping: 0.0 }; NUM_JOINTS],
            torque: [0.0; NUM_JOINTS],
            time: 0.0,
            human,
            force_window: Vec::with_capacity(params.sensor_window.max(1)),
            force_window_len: params.sensor_window.max(1),
            force_slot: 0,
            pads: params.pads.clone().map(|c| (c, params.friction)),
            pad_state: [[Pad::default(); SENSORS_PER_FOOT]; NUM_FEET],
            pad_forces: [[Vector3::zeros(); SENSORS_PER_FOOT]; NUM_FEET],
        })
    }

    /// Forces the human exerts on the exoskeleton at its straps (pelvis, femur l/r, tibia l/r),
    /// world frame, N, over the last step; zeros without a human.
    pub fn strap_forces(&self) -> [Vector3<f64>; 5] {
        self.human.as_ref().map_or([Vector3::zeros(); 5], |h| h.forces)
    }

    /// Each coupling spring's pull on the human over the last step (the pelvis spring, then the
    /// four springs of each femur and tibia strap and of each foot clamp): the human link, its
    /// anchor and the force there, world frame; empty without a human, before the first step, or
    /// for a detached one.
    pub fn human_spring_loads(&self) -> &[SpringLoad] {
        self.human.as_ref().map_or(&[], |h| h.loads.as_slice())
    }

    /// World pose of human link `i` (None without a human).
    pub fn human_link_pose(&self, i: usize) -> Option<Isometry3<f64>> {
        self.human.as_ref().map(|h| to_iso(self.world.bodies[h.bodies[i]].position()))
    }

    /// Linear and angular velocity of human link `i`'s centre of mass, world frame (m/s, rad/s),
    /// as Rapier's rigid body holds them (None without a human).
    pub fn human_link_velocity(&self, i: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.human.as_ref().map(|h| {
            let rb = &self.world.bodies[h.bodies[i]];
            (na_vec(rb.linvel()), na_vec(rb.angvel()))
        })
    }

    /// The human's joint coordinates, rad, one entry per joint of [`crate::human::HumanModel::joints`]: none for
    /// a fixed joint, the angle about the URDF axis for a revolute one, and for a spherical one the
    /// three rotation coordinates about the parent's joint-frame x, y, z (the integrated relative
    /// angular velocity, on which the passive springs act). None without a human.
    pub fn human_joint_coords(&self) -> Option<Vec<Vec<f64>>> {
        let h = self.human.as_ref()?;
        let mb = self.world.multibody_joints.get(h.multibody).expect("human multibody").0;
        Some(
            h.joint_links
                .iter()
                .map(|l| l.map_or(Vec::new(), |l| {
                    let joint = mb.link(l).expect("human link").joint();
                    joint.coords()[3..3 + joint.ndofs()].iter().map(|x| *x as f64).collect()
                }))
                .collect(),
        )
    }

    /// The pelvis slide: the human pelvis origin's displacement from the exoskeleton pelvis origin
    /// along the waist's vertical axis (m, 0 where the frames coincide at build, positive up) and
    /// its rate (m/s); `(0, 0)` for a fixed or detached human pelvis; None without a human.
    pub fn pelvis_slide(&self) -> Option<(f64, f64)> {
        self.human.as_ref().map(|h| h.pelvis_slide(&self.world.bodies))
    }

    /// The exoskeleton's own centre of mass (without the human), world frame, m.
    pub fn exo_centre_of_mass(&self) -> Vector3<f64> {
        let mut sum = Vector3::zeros();
        for (h, m) in self.bodies.iter().zip(&self.masses) {
            sum += *m * na_vec(self.world.bodies[*h].center_of_mass());
        }
        sum / self.masses.iter().sum::<f64>()
    }

    /// The model this world was built from.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Simulated time since the world was built, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Physics time step, s.
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt as f64
    }

    /// Link masses actually simulated (after randomization), kg.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Total simulated mass (with the human, if any), kg.
    pub fn total_mass(&self) -> f64 {
        self.masses.iter().sum::<f64>() + self.human.as_ref().map_or(0.0, |h| h.masses.iter().sum())
    }

    fn multibody(&self) -> &Multibody {
        self.world.multibody_joints.get(self.multibody).expect("multibody").0
    }

    /// Actuated joint angles, rad, [`crate::names::JOINTS`] order.
    pub fn joint_positions(&self) -> [f64; NUM_JOINTS] {
        let mb = self.multibody();
        self.actuators.map(|a| mb.link(a.link).expect("link").joint().coords()[3] as f64)
    }

    /// Actuated joint velocities, rad/s.
    pub fn joint_velocities(&self) -> [f64; NUM_JOINTS] {
        let v = self.multibody().generalized_velocity();
        self.actuators.map(|a| v[a.dof] as f64)
    }

    /// Each motor's torque limit, N·m: the URDF effort limit times the motor strength.
    pub fn motor_limits(&self) -> [f64; NUM_JOINTS] {
        self.actuators.map(|a| a.limit)
    }

    /// Torques applied during the last physics step, N·m.
    pub fn torques(&self) -> [f64; NUM_JOINTS] {
        self.torque
    }

    /// World pose of link `i` ([`Model::links`] order).
    pub fn link_pose(&self, i: usize) -> Isometry3<f64> {
        to_iso(self.world.bodies[self.bodies[i]].position())
    }

    /// Linear and angular velocity of link `i`'s centre of mass, world frame (m/s, rad/s).
    pub fn link_velocity(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        let rb = &self.world.bodies[self.bodies[i]];
        let (l, a) = (rb.linvel(), rb.angvel());
        (Vector3::new(l.x as f64, l.y as f64, l.z as f64), Vector3::new(a.x as f64, a.y as f64, a.z as f64))
    }

    /// Whole-system centre of mass (with the human, if any), world frame, m.
    pub fn centre_of_mass(&self) -> Vector3<f64> {
        let mut sum = Vector3::zeros();
        let human = self.human.as_ref().map(|h| (h.bodies.as_slice(), h.masses.as_slice())).unwrap_or((&[], &[]));
        for (h, m) in self.bodies.iter().zip(&self.masses).chain(human.0.iter().zip(human.1)) {
            sum += *m * na_vec(self.world.bodies[*h].center_of_mass());
        }
        sum / self.total_mass()
    }

    /// Adds a force (N, world frame) at the centre of mass of link `i` for the next physics step.
    pub fn add_force(&mut self, i: usize, force: &Vector3<f64>) {
        self.world.bodies[self.bodies[i]].add_force(vec3(force), false);
    }

    /// Advances one physics step with PD targets `targets` (rad). Forces added with
    /// [`Self::add_force`] act during this step and are then cleared.
    pub fn step(&mut self, targets: &[f64; NUM_JOINTS]) {
        let q = self.joint_positions();
        let v = self.joint_velocities();
        {
            let (mb, _) = self.world.multibody_joints.get_mut_internal(self.multibody).expect("multibody");
            for (k, a) in self.actuators.iter().enumerate() {
                self.splits[k] = StablePd::split(self.gains, targets[k], q[k], v[k], a.limit);
                mb.damping_mut()[a.dof] = self.splits[k].damping as Real;
            }
        }
        for (k, a) in self.actuators.iter().enumerate() {
            let child = &mut self.world.bodies[a.child];
            let axis = child.position().rotation * a.axis;
            let torque = axis * self.splits[k].explicit as Real;
            child.add_torque(torque, false);
            self.world.bodies[a.parent].add_torque(-torque, false);
        }
        if let Some(h) = &mut self.human {
            h.apply(&mut self.world.bodies);
        }
        self.press_pads();
        self.world.step();
        self.hold_motor_limits();
        refresh_link_velocities(&mut self.world, self.multibody);
        if let Some(h) = &self.human {
            refresh_link_velocities(&mut self.world, h.multibody);
        }
        self.record_sensor_forces();
        let human = self.human.as_ref().map_or(&[][..], |h| h.bodies.as_slice());
        for h in self.bodies.iter().chain(human) {
            let rb = &mut self.world.bodies[*h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        let v_after = self.joint_velocities();
        for k in 0..NUM_JOINTS {
            self.torque[k] = self.splits[k].applied(v_after[k]);
        }
        self.time += self.dt();
    }

    /// Re-solves the step just taken for the joints whose applied torque `explicit - kv v⁺`
    /// came out beyond their limit (see [`StablePd`]): each such joint is made saturated for the
    /// step, applying exactly its clipped torque with its implicit damping off, and the
    /// multibody's velocity is corrected to match.
    ///
    /// Rapier's step solves `A (v⁺ - v) = dt (f - D v) + Jᵀλ` with `A = M + dt D` (its augmented
    /// mass, `D` the implicit damping). Turning off the damping of a set S of joints and applying
    /// their clipped torques instead changes the end-of-step velocity by `x` with
    /// `(A - dt D_S) x = dt Σ_{k∈S} (clip_k - applied_k) e_k`, the constraint impulses λ held.
    /// With `Z = A⁻¹ U` (U the columns `e_k` of S) and `C = dt D_S`, Woodbury's identity gives
    /// `x = Z γ`, `(I - C Uᵀ Z) γ = β`. A joint that the correction pushes beyond its own limit
    /// joins S and the step is re-solved; the correction is exact for one solver iteration per
    /// step (the default) and first-order for more.
    fn hold_motor_limits(&mut self) {
        let exceeds = |s: &StablePd, limit: f64, vel: f64| s.applied(vel).abs() > limit * (1.0 + 1e-9);
        let v_after = self.joint_velocities();
        let mut set: Vec<usize> = (0..NUM_JOINTS).filter(|&k| exceeds(&self.splits[k], self.actuators[k].limit, v_after[k])).collect();
        if set.is_empty() {
            return;
        }
        let dt = self.dt() / self.world.integration_parameters.num_solver_iterations as f64;
        let (mb, _) = self.world.multibody_joints.get_mut_internal(self.multibody).expect("multibody");
        let ndofs = mb.ndofs();
        if mb.links().any(|l| l.joint().kinematic) {
            return; // kinematic DoFs leave and reorder the factorisation; the exoskeleton has none
        }
        let v_plus: DVector<Real> = mb.generalized_velocity().into_owned();
        let clipped = |s: &StablePd, limit: f64, vel: f64| s.applied(vel).clamp(-limit, limit);
        loop {
            let z: Vec<DVector<Real>> = set
                .iter()
                .map(|&k| {
                    let mut e = DVector::zeros(ndofs);
                    e[self.actuators[k].dof] = 1.0;
                    mb.inv_augmented_mass().solve_mut(&mut e);
                    e
                })
                .collect();
            let m = set.len();
            let mut a = DMatrix::<f64>::identity(m, m);
            let mut beta = DVector::<f64>::zeros(m);
            for (i, &k) in set.iter().enumerate() {
                let (s, act) = (&self.splits[k], &self.actuators[k]);
                let c = dt * s.damping;
                for (j, zj) in z.iter().enumerate() {
                    a[(i, j)] -= c * zj[act.dof] as f64;
                }
                let vel = v_plus[act.dof] as f64;
                beta[i] = dt * (clipped(s, act.limit, vel) - s.applied(vel));
            }
            let Some(gamma) = a.lu().solve(&beta) else { return };
            let mut v_new = v_plus.clone();
            for (zj, g) in z.iter().zip(gamma.iter()) {
                v_new.axpy(*g as Real, zj, 1.0);
            }
            let more: Vec<usize> = (0..NUM_JOINTS)
                .filter(|k| !set.contains(k) && exceeds(&self.splits[*k], self.actuators[*k].limit, v_new[self.actuators[*k].dof] as f64))
                .collect();
            if more.is_empty() {
                for &k in &set {
                    let (s, act) = (&self.splits[k], &self.actuators[k]);
                    self.splits[k] = StablePd { explicit: clipped(s, act.limit, v_plus[act.dof] as f64), damping: 0.0 };
                }
                mb.generalized_velocity_mut().copy_from(&v_new);
                return;
            }
            set.extend(more);
        }
    }

    /// On pads: adds each pad's ground force, from the state at the start of the step, at its
    /// sensor sphere's lowest point.
    fn press_pads(&mut self) {
        let Some((cfg, mu)) = &self.pads else { return };
        for (f, &foot) in self.model.feet.iter().enumerate() {
            let rb = &mut self.world.bodies[self.bodies[foot]];
            let pose = to_iso(rb.position());
            for (s, sensor) in self.model.sensors[f].iter().enumerate() {
                let centre = pose * Point3::new(sensor.centre[0], sensor.centre[1], sensor.centre[2]);
                let low = centre.coords - Vector3::z() * sensor.radius;
                let v = na_vec(rb.velocity_at_point(vec3(&low)));
                let force = self.pad_state[f][s].force(cfg, *mu, &low, &v);
                rb.add_force_at_point(vec3(&force), vec3(&low), false);
                self.pad_forces[f][s] = force;
            }
        }
    }

    /// Force (N, world frame) the ground exerted on collider `c` over the last step:
    /// the contact impulses of the step divided by `dt`.
    fn ground_force(&self, c: ColliderHandle) -> Vector3<f64> {
        let Some(pair) = self.world.narrow_phase.contact_pair(self.ground, c) else {
            return Vector3::zeros();
        };
        // The normal points from collider1 to collider2 and its impulse pushes collider2 along it;
        // the friction impulse is the one applied to collider1.
        let sign: Real = if pair.collider1 == c { -1.0 } else { 1.0 };
        let mut impulse = Vector::ZERO;
        for m in pair.solver_manifolds() {
            let n = m.data.normal;
            for p in &m.points {
                impulse += sign * (n * p.data.impulse - friction_world(n, p.data.warmstart_tangent_world, p.data.warmstart_tangent_impulse, p.data.tangent_impulse));
            }
        }
        let f = impulse / self.world.integration_parameters.dt;
        Vector3::new(f.x as f64, f.y as f64, f.z as f64)
    }

    /// Each sensor's force in its foot's frame, N, `[foot][sensor][xyz]`: the mean over the last
    /// `sensor_window` physics steps (a force sensor read at the control rate averages its signal;
    /// single physics steps alternate by a few percent around the mean).
    pub fn sensor_forces(&self) -> [[[f64; 3]; SENSORS_PER_FOOT]; NUM_FEET] {
        let mut out = [[[0.0; 3]; SENSORS_PER_FOOT]; NUM_FEET];
        let n = self.force_window.len().max(1) as f64;
        for f in 0..NUM_FEET {
            let rot = self.link_pose(self.model.feet[f]).rotation;
            for s in 0..SENSORS_PER_FOOT {
                let mean = self.force_window.iter().fold(Vector3::zeros(), |sum, w| sum + w[f][s]) / n;
                let local = rot.inverse() * mean;
                out[f][s] = [local.x, local.y, local.z];
            }
        }
        out
    }

    /// Records this step's ground force on every sensor (world frame) into the averaging window.
    fn record_sensor_forces(&mut self) {
        let step: [[Vector3<f64>; SENSORS_PER_FOOT]; NUM_FEET] = match self.pads {
            Some(_) => self.pad_forces,
            None => std::array::from_fn(|f| std::array::from_fn(|s| self.ground_force(self.sensors[f][s]))),
        };
        if self.force_window.len() < self.force_window_len {
            self.force_window.push(step);
        } else {
            self.force_window[self.force_slot] = step;
        }
        self.force_slot = (self.force_slot + 1) % self.force_window_len;
    }

    /// Per-foot CoP from the sensor forces, foot frame (the sole plane of the sensors).
    /// An unloaded foot reports its geometric centre with `loaded = false`.
    pub fn cops(&self) -> [Cop; NUM_FEET] {
        self.cops_of(&self.sensor_forces())
    }

    /// Each foot's CoP from sensor forces `forces` as [`Self::sensor_forces`] gives them.
    pub fn cops_of(&self, forces: &[[[f64; 3]; SENSORS_PER_FOOT]; NUM_FEET]) -> [Cop; NUM_FEET] {
        std::array::from_fn(|f| {
            let points: [[f64; 3]; SENSORS_PER_FOOT] = self.model.sensors[f].map(|s| s.sole_point());
            let centre = self.model.foot_centre(f);
            cop(&points, &forces[f], centre[2], MIN_FOOT_FORCE, centre)
        })
    }

    /// Whole-system CoP from the feet's CoPs `cops` (as [`Self::cops`] gives them): the loaded
    /// ones weighted by their normal forces, world frame; `None` when neither foot bears load.
    pub fn net_cop(&self, cops: &[Cop; NUM_FEET]) -> Option<Vector3<f64>> {
        let (mut sum, mut load) = (Vector3::zeros(), 0.0);
        for (f, c) in cops.iter().enumerate().filter(|(_, c)| c.loaded) {
            sum += (self.link_pose(self.model.feet[f]) * Point3::from(c.point)).coords * c.normal_force;
            load += c.normal_force;
        }
        (load > 0.0).then(|| sum / load)
    }

    /// Where the ground point `p` lies on the support of both feet: its (lateral, forward) offset
    /// from the centre of the rectangle the two feet's sensors span when flat at the feet's current
    /// places (between the sole centres, plus each sole's sensor half-width and half-length), as
    /// fractions of the rectangle's half-width and half-length (±1 on its edges), in the feet's
    /// mean heading.
    pub fn support_offset(&self, p: &Vector3<f64>) -> [f64; 2] {
        let poses = self.model.feet.map(|f| self.link_pose(f));
        let heading = poses.iter().fold(Vector3::zeros(), |h, pose| h + pose.rotation * Vector3::x());
        let forward = Vector3::new(heading.x, heading.y, 0.0).normalize();
        let left = Vector3::z().cross(&forward);
        let soles: [Vector3<f64>; NUM_FEET] = std::array::from_fn(|f| (poses[f] * Point3::from(self.model.foot_centre(f))).coords);
        let (mut half_width, mut half_length) = (0.0f64, 0.0f64);
        for f in 0..NUM_FEET {
            let c = self.model.foot_centre(f);
            for s in &self.model.sensors[f] {
                let q = s.sole_point();
                half_width = half_width.max((q[1] - c[1]).abs());
                half_length = half_length.max((q[0] - c[0]).abs());
            }
        }
        half_width += (soles[0] - soles[1]).dot(&left).abs() / 2.0;
        let d = p - (soles[0] + soles[1]) / 2.0;
        [d.dot(&left) / half_width, d.dot(&forward) / half_length]
    }

    /// Whether any robot collider other than the foot sensors touches the ground.
    pub fn body_touches_ground(&self) -> bool {
        self.body_colliders.iter().any(|c| {
            self.world.narrow_phase.contact_pair(self.ground, *c).is_some_and(|p| p.has_any_active_contact())
        })
    }
}
