//! One squat environment at the control rate: actions through the low-pass filter and linear
//! interpolation to PD targets over the physics sub-steps, delayed observations, the reward
//! terms, termination on a fall and truncation at the episode's end.
//!
//! ## Observation
//! [`OBS_LAYOUT`] lists its blocks (150 values, `f32`; docs/environment.md shows them as a table).
//!
//! p, v and c are sensed `latency` seconds before the control step (rounded to physics steps).
//! [`observation_mirror`] maps an observation to that of the left-right mirror image.

use crate::config::{ActionMode, ContactModel, EnvConfig, MAX_LATENCY_STEPS};
use crate::control::{interpolate, LowPass, PdGains};
use crate::cop::Cop;
use crate::error::Result;
use crate::model::{JointKind, Model};
use crate::motion::RefTable;
use crate::names::{FORCE_BODIES, HUMAN_FOLLOWS, HUMAN_LINKS, MIRRORED_JOINT, NUM_FEET, NUM_FORCE_BODIES, NUM_JOINTS, NUM_REWARD_TERMS, SENSORS_PER_FOOT};
use crate::perturb::Perturbation;
use crate::randomize::Sample;
use crate::reward::{self, Errors};
use crate::human::HumanModel;
use crate::world::{ExoWorld, HumanParams, WorldParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::na::{Isometry3, Point3, Vector3};
use std::sync::Arc;

/// Values sensed per frame: 11 pose + 11 velocity + 4 CoP.
const FRAME: usize = 26;

/// One block of the observation: `count` frames of `per_frame` values each, from `start`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsBlock {
    /// Short name (the paper's symbol).
    pub name: &'static str,
    /// First index.
    pub start: usize,
    /// Values per frame.
    pub per_frame: usize,
    /// Number of frames.
    pub count: usize,
    /// The frames, in order.
    pub frames: &'static str,
    /// What each frame holds, with units and frames.
    pub doc: &'static str,
}

impl ObsBlock {
    /// One past the last index.
    pub const fn stop(&self) -> usize {
        self.start + self.count * self.per_frame
    }
}

/// The observation's blocks, in order (150 values, `f32`).
pub const OBS_LAYOUT: [ObsBlock; 5] = [
    ObsBlock { name: "p", start: 0, per_frame: 11, count: 3, frames: "t-2, t-1, t",
               doc: "the 8 joint angles (rad, joint order), then the gravity direction in the pelvis frame (3)" },
    ObsBlock { name: "v", start: 33, per_frame: 11, count: 3, frames: "t-2, t-1, t",
               doc: "the 8 joint velocities (rad/s), then the pelvis angular velocity in its frame (3, rad/s)" },
    ObsBlock { name: "c", start: 66, per_frame: 4, count: 3, frames: "t-2, t-1, t",
               doc: "CoP (lateral, forward) of the left then the right foot from its sole centre (m, foot frame)" },
    ObsBlock { name: "a", start: 78, per_frame: NUM_JOINTS, count: 3, frames: "t-3, t-2, t-1",
               doc: "the previous actions, as given" },
    ObsBlock { name: "p_ref", start: 102, per_frame: NUM_JOINTS, count: 6, frames: "t+1 .. t+6",
               doc: "reference joint angles at the next six control steps (rad)" },
];

/// Observation size: the end of its last block.
pub const OBS_DIM: usize = OBS_LAYOUT[OBS_LAYOUT.len() - 1].stop();
/// The observation of the left-right mirror image (reflection in the pelvis's sagittal x-z plane)
/// as `mirrored[i] = sign[i] * obs[index[i]]`: the legs' joints swap (angles, velocities, actions
/// and reference angles keep their sign, see [`MIRRORED_JOINT`]); the lateral gravity component
/// and the roll and yaw rates (a pseudovector's) change sign; the feet's CoPs swap, lateral offset negated.
pub fn observation_mirror() -> ([usize; OBS_DIM], [f32; OBS_DIM]) {
    let mut index = [0; OBS_DIM];
    let mut sign = [1.0; OBS_DIM];
    let joints = |index: &mut [usize; OBS_DIM], start: usize| {
        for (j, &m) in MIRRORED_JOINT.iter().enumerate() {
            index[start + j] = start + m;
        }
    };
    let [pb, vb, cb, ab, _] = OBS_LAYOUT;
    for k in 0..3 {
        let (p, v, c) = (pb.start + pb.per_frame * k, vb.start + vb.per_frame * k, cb.start + cb.per_frame * k);
        joints(&mut index, p);
        joints(&mut index, v);
        for i in 0..3 {
            index[p + 8 + i] = p + 8 + i;
            index[v + 8 + i] = v + 8 + i;
        }
        sign[p + 9] = -1.0; // gravity's lateral (y) component
        sign[v + 8] = -1.0; // roll rate
        sign[v + 10] = -1.0; // yaw rate
        for (f, m) in [(0, 1), (1, 0)] {
            index[c + 2 * f] = c + 2 * m;
            index[c + 2 * f + 1] = c + 2 * m + 1;
            sign[c + 2 * f] = -1.0;
        }
    }
    for start in (ab.start..OBS_DIM).step_by(NUM_JOINTS) {
        joints(&mut index, start);
    }
    (index, sign)
}

/// Frames kept for delayed observations: the three observed, those sensed up to
/// [`MAX_LATENCY_STEPS`] control steps ahead of the last of them, and one spare.
const RING: usize = MAX_LATENCY_STEPS + 4;

/// Why an episode ended in a fall: 0 none, 1 NaN/inf state, 2 pelvis height off the reference,
/// 3 pelvis tilted off the reference, 4 a foot lifted, 5 a foot slid, 6 another body touched the ground.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum FallReason {
    /// No fall.
    #[default]
    None = 0,
    /// The state became NaN or infinite.
    NonFinite = 1,
    /// The pelvis height left the band around the reference.
    Height = 2,
    /// The pelvis orientation left the cone around the reference.
    Tilt = 3,
    /// A foot rose off the ground.
    FootLift = 4,
    /// A foot slid on the ground.
    FootSlide = 5,
    /// A body other than the feet touched the ground.
    BodyContact = 6,
}

impl FallReason {
    /// Snake-case names indexed by the reason's code (the `fall_reason` info field).
    pub const NAMES: [&'static str; 7] = ["none", "non_finite", "height", "tilt", "foot_lift", "foot_slide", "body_contact"];
}

/// Everything one control step reports besides the observation.
#[derive(Clone, Debug, Default)]
pub struct StepInfo {
    /// CoP (lateral, forward) of each foot from its centre, foot frame, m.
    pub cop: [[f64; 2]; NUM_FEET],
    /// CoP of each foot in the world, m.
    pub cop_world: [[f64; 3]; NUM_FEET],
    /// Whether each foot bears load.
    pub cop_loaded: [bool; NUM_FEET],
    /// Whether each foot bears load and its CoP lies in the stable region S.
    pub cop_in_region: [bool; NUM_FEET],
    /// Simulated total mass of this episode's world, kg.
    pub total_mass: f64,
    /// Whole-system CoP on the support of both feet: (lateral, forward) from the centre of the
    /// rectangle their sensors span, in fractions of its half-width and half-length (±1 on its
    /// edges; see [`ExoWorld::support_offset`]); (0, 0) when neither foot bears load.
    pub support_cop: [f64; 2],
    /// Sensor forces, foot frame, N.
    pub sensor_forces: [[[f64; 3]; SENSORS_PER_FOOT]; NUM_FEET],
    /// Sole centre of each foot in the world, m.
    pub foot_pos: [[f64; 3]; NUM_FEET],
    /// Each foot's sole-centre travel since the episode's start, m: horizontal distance and rise.
    pub foot_travel: [[f64; 2]; NUM_FEET],
    /// Whole-system centre of mass, m.
    pub com: [f64; 3],
    /// Pelvis position, m.
    pub pelvis_pos: [f64; 3],
    /// Pelvis orientation quaternion (x, y, z, w).
    pub pelvis_quat: [f64; 4],
    /// Joint angles, rad.
    pub joint_pos: [f64; NUM_JOINTS],
    /// Joint velocities, rad/s.
    pub joint_vel: [f64; NUM_JOINTS],
    /// Applied joint torques, mean over the control interval's physics steps, N·m (the same
    /// window as the sensor forces, so the moment balance closes at the control rate).
    pub torque: [f64; NUM_JOINTS],
    /// The applied torque of largest magnitude within the control interval, signed, N·m.
    pub torque_peak: [f64; NUM_JOINTS],
    /// Filtered PD targets at the end of the step, rad.
    pub target: [f64; NUM_JOINTS],
    /// Reference joint angles at this step, rad.
    pub ref_pos: [f64; NUM_JOINTS],
    /// Unweighted reward terms, in [`crate::names::REWARD_TERMS`] order.
    pub reward_terms: [f64; NUM_REWARD_TERMS],
    /// Perturbation forces (hip, femur l/r, tibia l/r), world frame, N.
    pub perturbation_forces: [[f64; 3]; NUM_FORCE_BODIES],
    /// Strap forces (pelvis, femur l/r, tibia l/r) on the exoskeleton, N; zero without the human.
    pub strap_forces: [[f64; 3]; 5],
    /// Position of each human link of [`HUMAN_LINKS`] (its frame origin), world frame, m; zero
    /// without the human.
    pub human_link_pos: [[f64; 3]; HUMAN_LINKS.len()],
    /// Orientation quaternion (x, y, z, w) of each human link of [`HUMAN_LINKS`], world frame;
    /// all zero without the human.
    pub human_link_quat: [[f64; 4]; HUMAN_LINKS.len()],
    /// Pelvis slide: the human pelvis's displacement (m, positive up) and rate (m/s) along the
    /// waist's vertical axis, from where it was strapped in; zero without the human.
    pub pelvis_slide: [f64; 2],
    /// Human joint angles, rad, in [`HUMAN_FOLLOWS`] order (that is, [`crate::names::JOINTS`]
    /// order, comparable with `joint_pos`): each about its URDF axis (for a spherical hip, its
    /// rotation coordinate along that axis, flexion); zero without the human.
    pub human_joint_pos: [f64; NUM_JOINTS],
    /// Each human hip's three rotation coordinates about the pelvis frame's x, y, z, rad, left then
    /// right (zero for a revolute hip, and without the human).
    pub human_hip_rot: [[f64; 3]; NUM_FEET],
    /// Whether the episode ended in a fall.
    pub fell: bool,
    /// Why it ended in a fall.
    pub fall_reason: FallReason,
    /// Time since the episode start, s.
    pub time: f64,
}

/// How often an info field's values change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cadence {
    /// Every control step.
    Step,
    /// Once per episode (drawn or fixed at the reset): the randomization and its consequences.
    Episode,
}

/// One field of the env's `info`, declared once: the bindings build its buffer from it, Python
/// reads it, and `docs/environment.md` is generated from it.
#[derive(Clone, Debug, PartialEq)]
pub struct InfoField {
    /// The key in `info`.
    pub name: &'static str,
    /// Per-environment shape.
    pub shape: Vec<usize>,
    /// Unit of the values ("1" for dimensionless, "flag" for 0/1, "code" for an index).
    pub unit: &'static str,
    /// Frame or axes the values are expressed in ("" where none applies).
    pub frame: &'static str,
    /// Whether the values change per step or per episode.
    pub cadence: Cadence,
    /// What the values are.
    pub doc: &'static str,
}

impl InfoField {
    /// Whether the values are 0/1 flags.
    pub fn is_flag(&self) -> bool {
        self.unit == "flag"
    }

    /// Values per environment.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
}

/// The env's info fields, for a model of `links` links (the randomization's per-link fields).
pub fn info_fields(links: usize) -> Vec<InfoField> {
    use Cadence::{Episode, Step};
    let f = |name, shape: &[usize], unit, frame, cadence, doc| InfoField { name, shape: shape.to_vec(), unit, frame, cadence, doc };
    let (feet, joints, bodies, humans) = (NUM_FEET, NUM_JOINTS, NUM_FORCE_BODIES, HUMAN_LINKS.len());
    vec![
        f("cop", &[feet, 2], "m", "foot (lateral, forward)", Step, "each foot's CoP from its sole centre; the centre when the foot bears no load"),
        f("cop_world", &[feet, 3], "m", "world", Step, "each foot's CoP"),
        f("cop_loaded", &[feet], "flag", "", Step, "whether each foot bears load (normal force above 1 N)"),
        f("cop_in_region", &[feet], "flag", "", Step, "whether each foot bears load and its CoP lies in the stable region S"),
        f("support_cop", &[2], "1", "support of both feet (lateral, forward)", Step,
          "the whole-system CoP on the rectangle both feet's sensors span, in fractions of its half-width and half-length (±1 on its edges)"),
        f("sensor_forces", &[feet, SENSORS_PER_FOOT, 3], "N", "foot", Step, "each sensor's ground force, mean over the control interval"),
        f("foot_pos", &[feet, 3], "m", "world", Step, "each foot's sole centre"),
        f("foot_travel", &[feet, 2], "m", "world", Step,
          "each foot's sole-centre travel since the episode's start: horizontal distance and rise (what episode.foot_slide and episode.foot_lift bound)"),
        f("com", &[3], "m", "world", Step, "whole-system centre of mass (with the human)"),
        f("pelvis_pos", &[3], "m", "world", Step, "pelvis frame origin"),
        f("pelvis_quat", &[4], "1", "world (x, y, z, w)", Step, "pelvis orientation"),
        f("joint_pos", &[joints], "rad", "joint axes", Step, "actuated joint angles"),
        f("joint_vel", &[joints], "rad/s", "joint axes", Step, "actuated joint velocities"),
        f("torque", &[joints], "N·m", "joint axes", Step, "applied joint torque, mean over the control interval"),
        f("torque_peak", &[joints], "N·m", "joint axes", Step, "applied joint torque of largest magnitude within the control interval"),
        f("target", &[joints], "rad", "joint axes", Step, "filtered PD targets at the end of the step"),
        f("ref_pos", &[joints], "rad", "joint axes", Step, "reference joint angles at this step"),
        f("reward_terms", &[NUM_REWARD_TERMS], "1", "", Step, "unweighted reward terms (REWARD_TERMS order)"),
        f("perturbation_forces", &[bodies, 3], "N", "world", Step, "pushes on the FORCE_BODIES (at their centres of mass)"),
        f("strap_forces", &[bodies, 3], "N", "world", Step, "the human's forces on the FORCE_BODIES at the pelvis spring and the straps (zero without the human)"),
        f("human_link_pos", &[humans, 3], "m", "world", Step, "HUMAN_LINKS frame origins (zero without the human)"),
        f("human_link_quat", &[humans, 4], "1", "world (x, y, z, w)", Step, "HUMAN_LINKS orientations (zero without the human)"),
        f("pelvis_slide", &[2], "m, m/s", "waist vertical axis", Step, "the human pelvis's displacement and rate along the waist's prismatic joint"),
        f("human_joint_pos", &[joints], "rad", "joint axes", Step, "the human's joint angles about their URDF axes, in the exoskeleton's joint order"),
        f("human_hip_rot", &[feet, 3], "rad", "pelvis axes", Step, "each human hip's three rotation coordinates"),
        f("fell", &[], "flag", "", Step, "whether the episode ended in a fall"),
        f("fall_reason", &[], "code", "", Step, "why it fell (FALL_REASONS index; 0 = did not fall)"),
        f("time", &[], "s", "", Step, "time since the episode's start"),
        f("friction", &[], "1", "", Episode, "sensor-ground Coulomb coefficient"),
        f("latency", &[], "s", "", Episode, "observation latency"),
        f("strength", &[joints], "1", "", Episode, "motor strength per joint (scales the effort limit)"),
        f("motor_limit", &[joints], "N·m", "joint axes", Episode, "each motor's torque limit: the URDF effort limit times pd.torque_scale times the strength"),
        f("mass_scale", &[links], "1", "model links", Episode, "link mass scale"),
        f("inertia_scale", &[links], "1", "model links", Episode, "link inertia scale"),
        f("com_scale", &[links], "1", "model links", Episode, "link centre-of-mass offset scale"),
        f("link_masses", &[links], "kg", "model links", Episode, "simulated link masses"),
        f("total_mass", &[], "kg", "", Episode, "simulated total mass (with the human)"),
    ]
}

/// One environment.
pub struct ExoEnv {
    cfg: Arc<EnvConfig>,
    model: Arc<Model>,
    table: Arc<RefTable>,
    human: Option<Arc<HumanModel>>,
    world: ExoWorld,
    rng: ChaCha8Rng,
    filter: LowPass,
    sample: Sample,
    latency_steps: usize,
    perturbation: Perturbation,
    prev_target: [f64; NUM_JOINTS],
    target: [f64; NUM_JOINTS],
    actions: [[f64; NUM_JOINTS]; 3],
    frames: [[f64; FRAME]; RING],
    phase0: usize,
    step: usize,
    physics_step: usize,
    foot_start: [Vector3<f64>; NUM_FEET],
    info: StepInfo,
}

/// Builds the world parameters for a drawn sample.
fn world_params(cfg: &EnvConfig, s: &Sample, human: &Option<Arc<HumanModel>>) -> WorldParams {
    WorldParams {
        human: human.as_ref().map(|m| HumanParams {
            model: m.clone(),
            cfg: cfg.human.clone(),
            mass_scale: cfg.human.mass_scale * if cfg.human.randomize_mass { s.human_mass } else { 1.0 },
            fixed_pelvis: false,
            detached: false,
        }),
        dt: 1.0 / cfg.sim.physics_hz,
        solver_iterations: cfg.sim.solver_iterations,
        gravity: cfg.sim.gravity,
        friction: cfg.sim.friction * s.friction,
        gains: PdGains { kp: cfg.pd.kp, kv: cfg.pd.kv },
        strength: s.strength.map(|k| k * cfg.pd.torque_scale),
        armature: cfg.model.armature,
        mass_scale: s.mass.clone(),
        inertia_scale: s.inertia.clone(),
        com_scale: s.com.clone(),
        fixed_root: false,
        sensor_window: cfg.substeps(),
        pads: (cfg.contact.model == ContactModel::Compliant).then(|| cfg.contact.clone()),
    }
}

impl ExoEnv {
    /// Creates an environment (already reset) with its own random generator seeded by `seed`;
    /// `human` is the strapped-in human of Case 3, if any.
    pub fn new(cfg: Arc<EnvConfig>, model: Arc<Model>, table: Arc<RefTable>, human: Option<Arc<HumanModel>>, seed: u64) -> Result<Self> {
        let sample = Sample::nominal(model.links.len());
        let q = table.at(0).q;
        let world = ExoWorld::new(model.clone(), &world_params(&cfg, &sample, &human), &table.at(0).root, &q)?;
        let mut env = Self {
            filter: LowPass::new(NUM_JOINTS, cfg.action.filter_cutoff_hz, cfg.sim.control_hz),
            perturbation: Perturbation::new(&cfg.perturbation),
            cfg,
            model,
            table,
            human,
            world,
            rng: ChaCha8Rng::seed_from_u64(seed),
            sample,
            latency_steps: 0,
            prev_target: q,
            target: q,
            actions: [[0.0; NUM_JOINTS]; 3],
            frames: [[0.0; FRAME]; RING],
            phase0: 0,
            step: 0,
            physics_step: 0,
            foot_start: [Vector3::zeros(); NUM_FEET],
            info: StepInfo::default(),
        };
        env.reset(Some(seed))?;
        Ok(env)
    }

    /// The randomization drawn for the current episode.
    pub fn sample(&self) -> &Sample {
        &self.sample
    }

    /// The simulated world.
    pub fn world(&self) -> &ExoWorld {
        &self.world
    }

    /// What the last step (or the reset) reported.
    pub fn info(&self) -> &StepInfo {
        &self.info
    }

    /// Control steps per episode.
    pub fn episode_steps(&self) -> usize {
        self.cfg.episode.cycles * self.table.len()
    }

    /// Starts a new episode: draws the randomization, the start phase and rebuilds the world.
    /// `seed` reseeds the environment's generator first.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let links = self.model.links.len();
        self.sample = match self.cfg.randomization.ranges() {
            Some(r) => Sample::draw(r, links, &mut self.rng),
            None => Sample::nominal(links),
        };
        self.latency_steps = (self.sample.latency * self.cfg.sim.physics_hz).round() as usize;
        self.phase0 = if self.cfg.episode.rsi {
            let span = ((self.table.len() as f64) * self.cfg.episode.rsi_fraction).floor() as usize;
            if span > 0 { self.rng.random_range(0..span) } else { 0 }
        } else {
            0
        };
        let start = self.table.at(self.phase0);
        self.world = ExoWorld::new(self.model.clone(), &world_params(&self.cfg, &self.sample, &self.human), &start.root, &start.q)?;
        self.perturbation = Perturbation::new(&self.cfg.perturbation);
        self.filter.reset(&start.q);
        self.prev_target = start.q;
        self.target = start.q;
        let a0 = match self.cfg.action.mode {
            ActionMode::Absolute => start.q,
            ActionMode::Residual => [0.0; NUM_JOINTS],
        };
        self.actions = [a0; 3];
        self.step = 0;
        self.physics_step = 0;
        self.foot_start = self.soles();
        let frame = self.sense();
        self.frames = [frame; RING];
        self.info = StepInfo::default();
        let start = self.foot_start;
        self.fill_info(FallReason::None, &start);
        Ok(())
    }

    fn sole_centre(&self, foot: usize) -> Vector3<f64> {
        let f = self.model.feet.iter().position(|&x| x == foot).expect("foot");
        let c = self.model.foot_centre(f);
        (self.world.link_pose(foot) * Point3::new(c[0], c[1], c[2])).coords
    }

    /// Both feet's sole centres in the world, m.
    fn soles(&self) -> [Vector3<f64>; NUM_FEET] {
        self.model.feet.map(|f| self.sole_centre(f))
    }

    /// Each foot's travel from its sole centre at the episode's start to `soles`, m: horizontal
    /// distance and rise (what `episode.foot_slide` and `episode.foot_lift` bound).
    fn foot_travel(&self, soles: &[Vector3<f64>; NUM_FEET]) -> [[f64; 2]; NUM_FEET] {
        std::array::from_fn(|i| {
            let (p, start) = (soles[i], self.foot_start[i]);
            [(p.xy() - start.xy()).norm(), p.z - start.z]
        })
    }

    /// The state the policy sees at this instant (before latency).
    fn sense(&self) -> [f64; FRAME] {
        let mut f = [0.0; FRAME];
        f[..NUM_JOINTS].copy_from_slice(&self.world.joint_positions());
        let pelvis = self.world.link_pose(0);
        let g = pelvis.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
        f[8..11].copy_from_slice(g.as_slice());
        f[11..19].copy_from_slice(&self.world.joint_velocities());
        let w = pelvis.inverse_transform_vector(&self.world.link_velocity(0).1);
        f[19..22].copy_from_slice(w.as_slice());
        for (i, c) in self.cops().iter().enumerate() {
            f[22 + 2 * i] = c[0];
            f[23 + 2 * i] = c[1];
        }
        f
    }

    /// Each foot's CoP offset (lateral, forward) from the foot centre, m.
    fn cops(&self) -> [[f64; 2]; NUM_FEET] {
        self.cop_offsets(&self.world.cops())
    }

    /// The offsets (lateral, forward) of CoPs `cops` from the foot centres, m.
    fn cop_offsets(&self, cops: &[Cop; NUM_FEET]) -> [[f64; 2]; NUM_FEET] {
        std::array::from_fn(|f| {
            let c = self.model.foot_centre(f);
            [cops[f].point[1] - c[1], cops[f].point[0] - c[0]]
        })
    }

    /// Writes the observation into `out` (length [`OBS_DIM`]).
    pub fn observe(&self, out: &mut [f32]) {
        let t = self.step as i64;
        let frame = |s: i64| &self.frames[s.rem_euclid(RING as i64) as usize];
        let mut i = 0;
        let mut put = |vals: &[f64], out: &mut [f32]| {
            for v in vals {
                out[i] = *v as f32;
                i += 1;
            }
        };
        for s in [t - 2, t - 1, t] {
            put(&frame(s)[0..11], out);
        }
        for s in [t - 2, t - 1, t] {
            put(&frame(s)[11..22], out);
        }
        for s in [t - 2, t - 1, t] {
            put(&frame(s)[22..26], out);
        }
        for a in &self.actions {
            put(a, out);
        }
        let k = self.phase0 + self.step;
        for d in 1..=6 {
            put(&self.table.at(k + d).q, out);
        }
    }

    /// Bounds of each action value: the joint limits (absolute) or ±1 (residual, scaled by `residual_range`).
    pub fn action_bounds(cfg: &EnvConfig, model: &Model) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS]) {
        match cfg.action.mode {
            ActionMode::Absolute => {
                let l = model.joint_limits();
                (l.map(|x| x[0]), l.map(|x| x[1]))
            }
            ActionMode::Residual => ([-1.0; NUM_JOINTS], [1.0; NUM_JOINTS]),
        }
    }

    /// Advances one control step with `action` (within the bounds of [`Self::action_bounds`];
    /// values beyond them are limited to them, as a PD target beyond a joint's stop is).
    /// Returns (reward, terminated, truncated).
    pub fn step(&mut self, action: &[f32]) -> Result<(f64, bool, bool)> {
        crate::error::check_finite("action", action, NUM_JOINTS)?;
        let (lo, hi) = Self::action_bounds(&self.cfg, &self.model);
        let a: [f64; NUM_JOINTS] = std::array::from_fn(|j| (action[j] as f64).clamp(lo[j], hi[j]));
        let next_ref = &self.table.at(self.phase0 + self.step + 1).q;
        let mut raw: [f64; NUM_JOINTS] = match self.cfg.action.mode {
            ActionMode::Absolute => a,
            ActionMode::Residual => std::array::from_fn(|j| next_ref[j] + a[j] * self.cfg.action.residual_range[j % 4]),
        };
        self.filter.apply(&mut raw);
        self.prev_target = self.target;
        self.target = raw;
        self.actions = [self.actions[1], self.actions[2], a];
        let soles_before = self.soles();

        let n = self.cfg.substeps();
        let dt = self.world.dt();
        let perturbed = FORCE_BODIES.map(|name| self.model.link_index(name).expect("perturbed link"));
        let (mut torque_sum, mut torque_peak) = ([0.0; NUM_JOINTS], [0.0f64; NUM_JOINTS]);
        for k in 1..=n {
            let targets: [f64; NUM_JOINTS] = std::array::from_fn(|j| interpolate(self.prev_target[j], self.target[j], k, n));
            if self.perturbation.active() {
                let forces = *self.perturbation.step(dt, &mut self.rng);
                for (b, f) in perturbed.iter().zip(&forces) {
                    self.world.add_force(*b, f);
                }
            }
            self.world.step(&targets);
            for (j, tau) in self.world.torques().iter().enumerate() {
                torque_sum[j] += tau;
                if tau.abs() > torque_peak[j].abs() {
                    torque_peak[j] = *tau;
                }
            }
            self.physics_step += 1;
            let due = self.physics_step + self.latency_steps;
            if due % n == 0 {
                self.frames[(due / n) % RING] = self.sense();
            }
        }
        self.step += 1;

        let reason = self.check_fall();
        let terminated = reason != FallReason::None;
        self.info.torque = torque_sum.map(|t| t / n as f64);
        self.info.torque_peak = torque_peak;
        self.fill_info(reason, &soles_before);
        let r = if terminated { 0.0 } else { reward::total(&self.cfg.reward, &self.info.reward_terms) };
        let truncated = !terminated && self.step >= self.episode_steps();
        Ok((r, terminated, truncated))
    }

    /// Why the episode ended in a fall, if it did (see [`FallReason`]).
    fn check_fall(&self) -> FallReason {
        let pelvis = self.world.link_pose(0);
        let q = self.world.joint_positions();
        let v = self.world.joint_velocities();
        if !(pelvis.translation.vector.iter().all(|x| x.is_finite()) && q.iter().chain(&v).all(|x| x.is_finite())) {
            return FallReason::NonFinite;
        }
        let r = self.table.at(self.phase0 + self.step);
        let e = &self.cfg.episode;
        if (pelvis.translation.z - r.root.translation.z).abs() > e.max_height_error {
            return FallReason::Height;
        }
        if pelvis.rotation.angle_to(&r.root.rotation).to_degrees() > e.max_tilt_deg {
            return FallReason::Tilt;
        }
        for [slide, rise] in self.foot_travel(&self.soles()) {
            if rise > e.foot_lift {
                return FallReason::FootLift;
            }
            if slide > e.foot_slide {
                return FallReason::FootSlide;
            }
        }
        if self.world.body_touches_ground() {
            return FallReason::BodyContact;
        }
        FallReason::None
    }

    /// Fills `self.info` at this instant; `soles_before` are the sole centres a control step
    /// earlier (the slip term's), at a reset the soles themselves.
    fn fill_info(&mut self, reason: FallReason, soles_before: &[Vector3<f64>; NUM_FEET]) {
        let w = &self.world;
        let r = self.table.at(self.phase0 + self.step);
        let pelvis = w.link_pose(0);
        let sensor_forces = w.sensor_forces();
        let cops = w.cops_of(&sensor_forces);
        let offsets = self.cop_offsets(&cops);
        let q = w.joint_positions();
        let v = w.joint_velocities();
        let tau = self.info.torque;
        let com = w.centre_of_mass();
        let exo_com = w.exo_centre_of_mass();
        let feet_world = self.model.feet.map(|f| w.link_pose(f).translation.vector);
        let feet = reward::feet_in_pelvis(&pelvis, &feet_world);
        let (root_pos, root_rot) = reward::root_errors(&pelvis, &r.root);
        let soles = self.soles();
        let errors = Errors {
            pose: reward::sq_dist(&q, &r.q),
            velocity: reward::sq_dist(&v, &r.qdot),
            end_effector: (feet[0] - r.feet[0]).norm_squared() + (feet[1] - r.feet[1]).norm_squared(),
            root_pos,
            root_rot,
            com: (exo_com - r.com).norm_squared(),
            torque: reward::torque_error(&tau),
            slip: reward::slip_error(soles_before, &soles, 1.0 / self.cfg.sim.control_hz),
        };
        let loaded = cops.map(|c| c.loaded);
        let travel = self.foot_travel(&soles);
        let info = &mut self.info;
        info.reward_terms = reward::terms(&self.cfg.reward, &self.cfg.stable_region, &errors, &offsets, &loaded);
        info.cop = offsets;
        info.cop_loaded = loaded;
        info.cop_in_region = std::array::from_fn(|f| loaded[f] && self.cfg.stable_region.contains(offsets[f][0], offsets[f][1]));
        info.total_mass = w.total_mass();
        info.support_cop = w.net_cop(&cops).map_or([0.0; 2], |c| w.support_offset(&c));
        for f in 0..NUM_FEET {
            let p = w.link_pose(self.model.feet[f]) * Point3::from(cops[f].point);
            info.cop_world[f] = [p.x, p.y, p.z];
        }
        info.sensor_forces = sensor_forces;
        info.foot_pos = soles.map(|p| [p.x, p.y, p.z]);
        info.foot_travel = travel;
        info.com = [com.x, com.y, com.z];
        info.pelvis_pos = [pelvis.translation.x, pelvis.translation.y, pelvis.translation.z];
        let pq = pelvis.rotation.quaternion();
        info.pelvis_quat = [pq.i, pq.j, pq.k, pq.w];
        info.joint_pos = q;
        info.joint_vel = v;
        info.target = self.target;
        info.ref_pos = r.q;
        info.perturbation_forces = self.perturbation.forces.map(|f| [f.x, f.y, f.z]);
        info.strap_forces = w.strap_forces().map(|f| [f.x, f.y, f.z]);
        info.fell = reason != FallReason::None;
        info.fall_reason = reason;
        info.time = self.step as f64 / self.cfg.sim.control_hz;
        self.fill_human_info();
    }

    /// The human's poses, pelvis slide and joint angles into the info (left at zero without one).
    fn fill_human_info(&mut self) {
        let (Some(h), Some(coords), Some(slide)) = (&self.human, self.world.human_joint_coords(), self.world.pelvis_slide()) else { return };
        let info = &mut self.info;
        for (k, name) in HUMAN_LINKS.iter().enumerate() {
            let p = self.world.human_link_pose(h.link_index(name).expect("human link")).expect("human");
            let q = p.rotation.quaternion();
            info.human_link_pos[k] = [p.translation.x, p.translation.y, p.translation.z];
            info.human_link_quat[k] = [q.i, q.j, q.k, q.w];
        }
        info.pelvis_slide = [slide.0, slide.1];
        for (k, (name, _)) in HUMAN_FOLLOWS.iter().enumerate() {
            let j = h.joints.iter().position(|j| j.name == *name).expect("human joint");
            let c = &coords[j];
            info.human_joint_pos[k] = match h.joints[j].kind {
                JointKind::Spherical => (0..3).map(|a| c[a] * h.joints[j].axis[a]).sum(),
                _ => c[0],
            };
            if h.joints[j].kind == JointKind::Spherical && name.contains("hip") {
                info.human_hip_rot[k / (NUM_JOINTS / NUM_FEET)] = [c[0], c[1], c[2]];
            }
        }
    }

    /// Writes info field `name` (see [`info_fields`]) of the last step into `out`.
    pub fn write_field(&self, info: &StepInfo, sample: &Sample, name: &str, out: &mut [f32]) {
        let mut i = 0;
        let mut put = |v: f64| {
            out[i] = v as f32;
            i += 1;
        };
        match name {
            "cop" => info.cop.iter().flatten().for_each(|v| put(*v)),
            "cop_world" => info.cop_world.iter().flatten().for_each(|v| put(*v)),
            "cop_loaded" => info.cop_loaded.iter().for_each(|v| put(*v as u8 as f64)),
            "cop_in_region" => info.cop_in_region.iter().for_each(|v| put(*v as u8 as f64)),
            "support_cop" => info.support_cop.iter().for_each(|v| put(*v)),
            "sensor_forces" => info.sensor_forces.iter().flatten().flatten().for_each(|v| put(*v)),
            "foot_pos" => info.foot_pos.iter().flatten().for_each(|v| put(*v)),
            "foot_travel" => info.foot_travel.iter().flatten().for_each(|v| put(*v)),
            "com" => info.com.iter().for_each(|v| put(*v)),
            "pelvis_pos" => info.pelvis_pos.iter().for_each(|v| put(*v)),
            "pelvis_quat" => info.pelvis_quat.iter().for_each(|v| put(*v)),
            "joint_pos" => info.joint_pos.iter().for_each(|v| put(*v)),
            "joint_vel" => info.joint_vel.iter().for_each(|v| put(*v)),
            "torque" => info.torque.iter().for_each(|v| put(*v)),
            "torque_peak" => info.torque_peak.iter().for_each(|v| put(*v)),
            "target" => info.target.iter().for_each(|v| put(*v)),
            "ref_pos" => info.ref_pos.iter().for_each(|v| put(*v)),
            "reward_terms" => info.reward_terms.iter().for_each(|v| put(*v)),
            "perturbation_forces" => info.perturbation_forces.iter().flatten().for_each(|v| put(*v)),
            "strap_forces" => info.strap_forces.iter().flatten().for_each(|v| put(*v)),
            "human_link_pos" => info.human_link_pos.iter().flatten().for_each(|v| put(*v)),
            "human_link_quat" => info.human_link_quat.iter().flatten().for_each(|v| put(*v)),
            "pelvis_slide" => info.pelvis_slide.iter().for_each(|v| put(*v)),
            "human_joint_pos" => info.human_joint_pos.iter().for_each(|v| put(*v)),
            "human_hip_rot" => info.human_hip_rot.iter().flatten().for_each(|v| put(*v)),
            "fell" => put(info.fell as u8 as f64),
            "fall_reason" => put(info.fall_reason as u8 as f64),
            "time" => put(info.time),
            "friction" => put(sample.friction * self.cfg.sim.friction),
            "latency" => put(sample.latency),
            "strength" => sample.strength.iter().for_each(|v| put(*v)),
            "motor_limit" => self.world.motor_limits().iter().for_each(|v| put(*v)),
            "mass_scale" => sample.mass.iter().for_each(|v| put(*v)),
            "inertia_scale" => sample.inertia.iter().for_each(|v| put(*v)),
            "com_scale" => sample.com.iter().for_each(|v| put(*v)),
            "link_masses" => self.model.links.iter().zip(&sample.mass).for_each(|(l, k)| put(l.mass * k)),
            "total_mass" => put(info.total_mass),
            other => unreachable!("unknown info field {other}"),
        }
    }

    /// World poses of every link (for logging and drawing).
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        (0..self.model.links.len()).map(|i| self.world.link_pose(i)).collect()
    }
}
