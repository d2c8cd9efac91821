//! MCAP recording of one environment's episode, for replay and plotting in Foxglove.
//!
//! A [`Recorder`] takes one [`Step`] per control step (the env's info with its action, reward and
//! link poses) and writes one JSON message on each of [`TOPICS`] (JSON Schema schemas, zstd
//! chunks), log and publish time the episode time in ns; the topics of [`ONCE`] get one message
//! in all, at the first step:
//!
//! - `/joint_states` (exorl.JointStates): position, velocity, reference, PD target (filtered) and
//!   torque, each an object keyed by joint name (rad, rad/s, N·m);
//! - `/action` (exorl.Action): the action sent, keyed by joint name (rad; absolute or residual);
//! - `/sensor_forces` (exorl.SensorForces): each foot's four 3-axis sensor forces (foot frame, N)
//!   and the total vertical force;
//! - `/cop` (exorl.CoP): each foot's CoP from its centre (lateral, forward, m), loaded, inside S;
//! - `/reward` (exorl.Reward): the total and the unweighted [`REWARD_TERMS`];
//! - `/perturbation_forces`, `/strap_forces` (exorl.BodyForces): world-frame force and norm on
//!   each of the [`FORCE_BODIES`] (N);
//! - `/tf` (foxglove.FrameTransforms): world -> every link, and with the human world -> each of
//!   the [`HUMAN_LINKS`];
//! - `/scene/model` (foxglove.SceneUpdate): the links' visual shapes from the core's model
//!   (boxes, cylinders along z, spheres), the sensors, each foot's stable region S, the ground and
//!   the human's segments, each entity locked to its link's frame so that `/tf` moves it;
//! - `/scene/forces` (foxglove.SceneUpdate): arrows for the sensor, perturbation and strap forces
//!   ([`ARROW_M_PER_N`], tail at the point of application) and spheres at each loaded foot's CoP
//!   (green in S, red outside) and at the centre of mass.
//!
//! The file appears whole or not at all: it is written under a temporary name in its folder and
//! renamed onto its path by [`Recorder::finish`].

use crate::batch::load_model;
use crate::config::{EnvConfig, StableRegion};
use crate::env::info_fields;
use crate::error::{ExoError, Result};
use crate::human::HumanModel;
use crate::kinematics::origin_iso;
use crate::model::{Link, Model, Shape};
use crate::names::{FOOT_SIDES, FORCE_BODIES, HUMAN_LINKS, JOINTS, NUM_FEET, NUM_FORCE_BODIES, NUM_JOINTS, REWARD_TERMS, SENSORS, SENSORS_PER_FOOT};
use mcap::records::{MessageHeader, Metadata};
use rapier3d::na::{Quaternion, UnitQuaternion, Vector3};
use serde::{Serialize, Serializer};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Every topic with its schema's name, in the order the channels are added.
pub const TOPICS: [(&str, &str); 10] = [
    ("/joint_states", "exorl.JointStates"),
    ("/action", "exorl.Action"),
    ("/sensor_forces", "exorl.SensorForces"),
    ("/cop", "exorl.CoP"),
    ("/reward", "exorl.Reward"),
    ("/perturbation_forces", "exorl.BodyForces"),
    ("/strap_forces", "exorl.BodyForces"),
    ("/tf", "foxglove.FrameTransforms"),
    ("/scene/model", "foxglove.SceneUpdate"),
    ("/scene/forces", "foxglove.SceneUpdate"),
];

/// Topics with one message in all (the others have one per step).
pub const ONCE: [&str; 1] = ["/scene/model"];

/// Name of the metadata record that holds [`Recorder::create`]'s `metadata`.
pub const METADATA: &str = "exorl.evaluation";

/// Arrow length per newton of force, m (a 100 N force is a 20 cm arrow).
pub const ARROW_M_PER_N: f64 = 0.002;

/// The fixed frame every pose is given in.
const WORLD: &str = "world";

/// [`TOPICS`] by name, as indices into it.
#[derive(Clone, Copy)]
enum Topic {
    JointStates,
    Action,
    SensorForces,
    Cop,
    Reward,
    PerturbationForces,
    StrapForces,
    Tf,
    SceneModel,
    SceneForces,
}

/// One control step of one environment. The slices hold the info fields of their names (values
/// in index order of the field's [`step_shape`], flags nonzero for true).
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    /// Time since the episode's start, s.
    pub time: f64,
    /// The step's reward.
    pub reward: f64,
    /// The action sent, [`JOINTS`] order.
    pub action: &'a [f64],
    /// Joint angles, rad.
    pub joint_pos: &'a [f64],
    /// Joint velocities, rad/s.
    pub joint_vel: &'a [f64],
    /// Reference joint angles, rad.
    pub ref_pos: &'a [f64],
    /// Filtered PD targets, rad.
    pub target: &'a [f64],
    /// Applied joint torques, N·m.
    pub torque: &'a [f64],
    /// Each sensor's ground force, its foot's frame, N.
    pub sensor_forces: &'a [f64],
    /// Each foot's CoP (lateral, forward) from its sole centre, m.
    pub cop: &'a [f64],
    /// Each foot's CoP, world frame, m.
    pub cop_world: &'a [f64],
    /// Whether each foot bears load.
    pub cop_loaded: &'a [f64],
    /// Whether each foot bears load with its CoP in S.
    pub cop_in_region: &'a [f64],
    /// Whole-system centre of mass, world frame, m.
    pub com: &'a [f64],
    /// Unweighted reward terms, [`REWARD_TERMS`] order.
    pub reward_terms: &'a [f64],
    /// Pushes on the [`FORCE_BODIES`], world frame, N.
    pub perturbation_forces: &'a [f64],
    /// The human's forces on the [`FORCE_BODIES`], world frame, N.
    pub strap_forces: &'a [f64],
    /// [`HUMAN_LINKS`] frame origins, world frame, m (read only with the human).
    pub human_link_pos: &'a [f64],
    /// [`HUMAN_LINKS`] orientations (x, y, z, w; read only with the human).
    pub human_link_quat: &'a [f64],
    /// World pose of every model link: position (m) then quaternion (x, y, z, w).
    pub link_poses: &'a [f64],
}

impl<'a> Step<'a> {
    /// Names of the slice fields, in the order of [`Step::arrays`].
    const ARRAYS: [&'static str; 18] = [
        "action", "joint_pos", "joint_vel", "ref_pos", "target", "torque", "sensor_forces", "cop", "cop_world",
        "cop_loaded", "cop_in_region", "com", "reward_terms", "perturbation_forces", "strap_forces", "human_link_pos",
        "human_link_quat", "link_poses",
    ];

    /// The slice fields, in the order of [`Step::ARRAYS`].
    fn arrays(&self) -> [&'a [f64]; 18] {
        [
            self.action, self.joint_pos, self.joint_vel, self.ref_pos, self.target, self.torque, self.sensor_forces,
            self.cop, self.cop_world, self.cop_loaded, self.cop_in_region, self.com, self.reward_terms,
            self.perturbation_forces, self.strap_forces, self.human_link_pos, self.human_link_quat, self.link_poses,
        ]
    }
}

/// The shape of field `name` of a [`Step`] in a model of `links` links: the info table's for an
/// info field (`time` among them), `[8]` for `action`, `[]` for `reward`, `[links, 7]` for
/// `link_poses`; `None` for any other name.
pub fn step_shape(name: &str, links: usize) -> Option<Vec<usize>> {
    match name {
        "action" => Some(vec![NUM_JOINTS]),
        "reward" => Some(vec![]),
        "link_poses" => Some(vec![links, 7]),
        _ => info_fields(links).into_iter().find(|f| f.name == name).map(|f| f.shape),
    }
}

/// Writes one environment's episode to an MCAP file: [`Recorder::create`], one
/// [`Recorder::write_step`] per control step, [`Recorder::finish`]. Dropped unfinished, it
/// leaves no file.
pub struct Recorder {
    out: Output,
    /// Values per step of each of [`Step::ARRAYS`].
    widths: [usize; 18],
    /// The `/scene/model` message, until it is written.
    scene: Option<Vec<u8>>,
    link_names: Vec<String>,
    /// Each link's centre of mass, its frame.
    coms: Vec<Vector3<f64>>,
    /// Link index of each foot.
    feet: [usize; NUM_FEET],
    /// Each foot's sensors' sole points, its frame.
    soles: [[Vector3<f64>; SENSORS_PER_FOOT]; NUM_FEET],
    /// Link index of each of the [`FORCE_BODIES`].
    bodies: [usize; NUM_FORCE_BODIES],
    human: bool,
}

impl Recorder {
    /// Starts the recording at `path` of an environment configured by `cfg` (its models give the
    /// links, their shapes and the human); `metadata`, unless empty, becomes the [`METADATA`]
    /// record. The folder must exist.
    pub fn create(path: impl AsRef<Path>, cfg: &EnvConfig, metadata: &BTreeMap<String, String>) -> Result<Self> {
        let model = load_model(cfg)?;
        let human = if cfg.human.enabled { Some(HumanModel::load(&cfg.human)?) } else { None };
        let missing = |name: &str| ExoError::UrdfModel { path: model.source.clone(), reason: format!("required link `{name}` is missing") };
        let mut bodies = [0; NUM_FORCE_BODIES];
        for (b, name) in bodies.iter_mut().zip(FORCE_BODIES) {
            *b = model.link_index(name).ok_or_else(|| missing(name))?;
        }
        let (file, f) = Pending::create(path.as_ref())?;
        let fail = |e: mcap::McapError| file.error(e);
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library("exorl")
            .create(BufWriter::new(f))
            .map_err(fail)?;
        let mut channels = [0; TOPICS.len()];
        for (channel, (topic, name)) in channels.iter_mut().zip(TOPICS) {
            let schema = schema(name).ok_or_else(|| ExoError::State(format!("no schema {name}")))?;
            let id = writer.add_schema(name, "jsonschema", schema.to_string().as_bytes()).map_err(fail)?;
            *channel = writer.add_channel(id, topic, "json", &BTreeMap::new()).map_err(fail)?;
        }
        if !metadata.is_empty() {
            writer.write_metadata(&Metadata { name: METADATA.into(), metadata: metadata.clone() }).map_err(fail)?;
        }
        let links = model.links.len();
        let scene = serde_json::to_vec(&model_scene(&model, human.as_ref(), &cfg.stable_region)).map_err(|e| file.error(e))?;
        Ok(Self {
            out: Output { writer, file, channels, sequences: [0; TOPICS.len()] },
            widths: Step::ARRAYS.map(|name| step_shape(name, links).map_or(0, |s| s.iter().product())),
            scene: Some(scene),
            link_names: model.links.iter().map(|l| l.name.clone()).collect(),
            coms: model.links.iter().map(|l| Vector3::from(l.com)).collect(),
            feet: model.feet,
            soles: model.sensors.map(|foot| foot.map(|s| Vector3::from(s.sole_point()))),
            bodies,
            human: human.is_some(),
        })
    }

    /// Links of the recorded model, in the order of [`Step::link_poses`].
    pub fn links(&self) -> usize {
        self.link_names.len()
    }

    /// Writes one message per topic for `step`; a slice of the wrong length is a
    /// [`ExoError::Shape`] naming its field.
    pub fn write_step(&mut self, step: &Step<'_>) -> Result<()> {
        for ((what, &expected), values) in Step::ARRAYS.iter().zip(&self.widths).zip(step.arrays()) {
            if values.len() != expected {
                return Err(ExoError::Shape { what, expected, got: values.len() });
            }
        }
        let t = step.time;
        // Saturating: a negative time is 0.
        let ns = (t * 1e9).round() as u64;
        if let Some(scene) = self.scene.take() {
            self.out.put(Topic::SceneModel, ns, &scene)?;
        }
        let joints = |v: &[f64]| keyed(&JOINTS, v.iter().copied());
        self.out.json(Topic::JointStates, ns, &JointStates {
            time: t,
            position: joints(step.joint_pos),
            velocity: joints(step.joint_vel),
            reference: joints(step.ref_pos),
            target: joints(step.target),
            torque: joints(step.torque),
        })?;
        self.out.json(Topic::Action, ns, &Action { time: t, values: joints(step.action) })?;
        let sensors = SENSORS.map(|s| s.trim_start_matches("sensor_"));
        let per_foot = step.sensor_forces.chunks_exact(3 * SENSORS_PER_FOOT);
        self.out.json(Topic::SensorForces, ns, &SensorForces {
            time: t,
            total_z: step.sensor_forces.chunks_exact(3).map(|f| f[2]).sum(),
            feet: keyed(&FOOT_SIDES, per_foot.map(|foot| keyed(&sensors, foot.chunks_exact(3).map(V3::from_slice)))),
        })?;
        let inside: Vec<bool> = step.cop_in_region.iter().map(|&v| v != 0.0).collect();
        let cops = step.cop.chunks_exact(2).zip(step.cop_loaded).zip(&inside);
        self.out.json(Topic::Cop, ns, &Cop {
            time: t,
            both_in_region: inside.iter().all(|&v| v),
            feet: keyed(&FOOT_SIDES, cops.map(|((c, &loaded), &in_region)| FootCop { lateral: c[0], forward: c[1], loaded: loaded != 0.0, in_region })),
        })?;
        self.out.json(Topic::Reward, ns, &Reward { time: t, total: step.reward, terms: keyed(&REWARD_TERMS, step.reward_terms.iter().copied()) })?;
        for (topic, forces) in [(Topic::PerturbationForces, step.perturbation_forces), (Topic::StrapForces, step.strap_forces)] {
            let bodies = forces.chunks_exact(3).map(|f| BodyForce { x: f[0], y: f[1], z: f[2], norm: vec3(f).norm() });
            self.out.json(topic, ns, &BodyForces { time: t, bodies: keyed(&FORCE_BODIES, bodies) })?;
        }

        let stamp = Stamp::of(ns);
        let poses: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = step.link_poses.chunks_exact(7).map(|p| (vec3(p), quat(&p[3..]))).collect();
        let links = self.link_names.iter().zip(step.link_poses.chunks_exact(7));
        let mut transforms: Vec<FrameTransform> = links.map(|(n, p)| FrameTransform::new(stamp, n, p, &p[3..])).collect();
        if self.human {
            let human = HUMAN_LINKS.iter().zip(step.human_link_pos.chunks_exact(3)).zip(step.human_link_quat.chunks_exact(4));
            transforms.extend(human.map(|((n, p), q)| FrameTransform::new(stamp, n, p, q)));
        }
        self.out.json(Topic::Tf, ns, &FrameTransforms { transforms })?;

        let com_world = |li: usize| poses[li].0 + poses[li].1 * self.coms[li];
        let mut sensor_arrows = Vec::new();
        for ((&li, soles), forces) in self.feet.iter().zip(&self.soles).zip(step.sensor_forces.chunks_exact(3 * SENSORS_PER_FOOT)) {
            let (p, q) = poses[li];
            let arrows = soles.iter().zip(forces.chunks_exact(3)).filter_map(|(s, f)| arrow(p + q * s, q * vec3(f), SENSOR_FORCE));
            sensor_arrows.extend(arrows);
        }
        let body_arrows = |forces: &[f64], color| -> Vec<Arrow> {
            self.bodies.iter().zip(forces.chunks_exact(3)).filter_map(|(&li, f)| arrow(com_world(li), vec3(f), color)).collect()
        };
        let cop_spheres = step.cop_world.chunks_exact(3).zip(step.cop_loaded).zip(&inside).filter(|((_, &loaded), _)| loaded != 0.0);
        let scene = SceneUpdate {
            deletions: [],
            entities: vec![
                Entity { arrows: sensor_arrows, ..Entity::new(ns, WORLD, "sensor_forces", false) },
                Entity { arrows: body_arrows(step.perturbation_forces, PUSH), ..Entity::new(ns, WORLD, "perturbation_forces", false) },
                Entity { arrows: body_arrows(step.strap_forces, STRAP), ..Entity::new(ns, WORLD, "strap_forces", false) },
                Entity {
                    spheres: cop_spheres
                        .map(|((c, _), &in_s)| Solid { pose: Pose::at(V3::from_slice(c)), size: V3::splat(0.025), color: if in_s { IN_S } else { OUTSIDE_S } })
                        .collect(),
                    ..Entity::new(ns, WORLD, "cop", false)
                },
                Entity {
                    spheres: vec![Solid { pose: Pose::at(V3::from_slice(step.com)), size: V3::splat(0.04), color: COM }],
                    ..Entity::new(ns, WORLD, "com", false)
                },
            ],
        };
        self.out.json(Topic::SceneForces, ns, &scene)
    }

    /// Ends the recording and moves the file onto its path; returns the path.
    pub fn finish(mut self) -> Result<PathBuf> {
        if let Some(scene) = self.scene.take() {
            self.out.put(Topic::SceneModel, 0, &scene)?;
        }
        let Output { mut writer, file, .. } = self.out;
        writer.finish().map_err(|e| file.error(e))?;
        let f = writer.into_inner().into_inner().map_err(|e| file.error(e.error()))?;
        f.sync_all().map_err(|e| file.error(e))?;
        file.persist()
    }
}

/// The MCAP writer with its file and channels.
struct Output {
    writer: mcap::Writer<BufWriter<File>>,
    file: Pending,
    channels: [u16; TOPICS.len()],
    sequences: [u32; TOPICS.len()],
}

impl Output {
    /// Writes `msg` as JSON on `topic` at `ns`.
    fn json(&mut self, topic: Topic, ns: u64, msg: &impl Serialize) -> Result<()> {
        let data = serde_json::to_vec(msg).map_err(|e| self.file.error(e))?;
        self.put(topic, ns, &data)
    }

    /// Writes the message `data` on `topic` at `ns`.
    fn put(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<()> {
        let i = topic as usize;
        let header = MessageHeader { channel_id: self.channels[i], sequence: self.sequences[i], log_time: ns, publish_time: ns };
        self.sequences[i] += 1;
        self.writer.write_to_known_channel(&header, data).map_err(|e| self.file.error(e))
    }
}

/// A file written under a temporary name in its destination's folder, removed unless persisted.
struct Pending {
    tmp: PathBuf,
    path: PathBuf,
    persisted: bool,
}

impl Pending {
    /// Creates the temporary file for `path`.
    fn create(path: &Path) -> Result<(Self, File)> {
        static COUNT: AtomicU64 = AtomicU64::new(0);
        let fail = |reason: String| ExoError::Write { path: path.to_path_buf(), reason };
        let name = path.file_name().ok_or_else(|| fail("not a file name".into()))?;
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let tmp = path.with_file_name(format!(".{}.{}-{n}.tmp", name.to_string_lossy(), std::process::id()));
        let f = OpenOptions::new().write(true).create_new(true).open(&tmp).map_err(|e| fail(e.to_string()))?;
        Ok((Self { tmp, path: path.to_path_buf(), persisted: false }, f))
    }

    /// A [`ExoError::Write`] of this file for `reason`.
    fn error(&self, reason: impl std::fmt::Display) -> ExoError {
        ExoError::Write { path: self.path.clone(), reason: reason.to_string() }
    }

    /// Renames the temporary file onto the path and makes the rename durable.
    fn persist(mut self) -> Result<PathBuf> {
        std::fs::rename(&self.tmp, &self.path).map_err(|e| self.error(e))?;
        self.persisted = true;
        let folder = self.path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        File::open(folder).and_then(|d| d.sync_all()).map_err(|e| self.error(e))?;
        Ok(std::mem::take(&mut self.path))
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.persisted {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

fn vec3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The rotation of the quaternion (x, y, z, w) `q`, taken as given (unit).
fn quat(q: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[3], q[0], q[1], q[2]))
}

// ## Messages: Foxglove's schemas and exorl's, field for field those of `schema`.

/// A JSON object of named values, in their order.
struct Keyed<V>(Vec<(&'static str, V)>);

impl<V: Serialize> Serialize for Keyed<V> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

fn keyed<V>(names: &[&'static str], values: impl IntoIterator<Item = V>) -> Keyed<V> {
    Keyed(names.iter().copied().zip(values).collect())
}

#[derive(Serialize, Clone, Copy)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}

impl V3 {
    fn from_slice(v: &[f64]) -> Self {
        Self { x: v[0], y: v[1], z: v[2] }
    }

    fn of(v: &Vector3<f64>) -> Self {
        Self { x: v.x, y: v.y, z: v.z }
    }

    fn splat(v: f64) -> Self {
        Self { x: v, y: v, z: v }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Q {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Q {
    const IDENTITY: Q = Q { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

    /// The rotation taking +x to the unit direction `d`.
    fn x_to(d: &Vector3<f64>) -> Self {
        let c = 1.0 + d.x;
        if c < 1e-9 {
            return Q { x: 0.0, y: 0.0, z: 1.0, w: 0.0 };
        }
        let n = (d.z * d.z + d.y * d.y + c * c).sqrt();
        Q { x: 0.0, y: -d.z / n, z: d.y / n, w: c / n }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Pose {
    position: V3,
    orientation: Q,
}

impl Pose {
    fn at(position: V3) -> Self {
        Self { position, orientation: Q::IDENTITY }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const LINK: Color = rgba(0.55, 0.6, 0.7, 0.9);
const BATTERY: Color = rgba(0.9, 0.7, 0.2, 0.9);
const HUMAN: Color = rgba(0.95, 0.75, 0.6, 0.5);
const SENSOR: Color = rgba(0.2, 0.2, 0.2, 1.0);
const REGION: Color = rgba(0.1, 0.8, 0.2, 0.35);
const GROUND: Color = rgba(0.85, 0.85, 0.85, 0.6);
const SENSOR_FORCE: Color = rgba(0.1, 0.4, 1.0, 1.0);
const PUSH: Color = rgba(1.0, 0.2, 0.1, 1.0);
const STRAP: Color = rgba(0.7, 0.2, 0.9, 1.0);
const IN_S: Color = rgba(0.1, 0.8, 0.2, 1.0);
const OUTSIDE_S: Color = rgba(1.0, 0.1, 0.1, 1.0);
const COM: Color = rgba(0.0, 0.0, 0.0, 0.8);

/// A time or duration (`sec`, `nsec`).
#[derive(Serialize, Clone, Copy)]
struct Stamp {
    sec: u64,
    nsec: u64,
}

impl Stamp {
    fn of(ns: u64) -> Self {
        Self { sec: ns / 1_000_000_000, nsec: ns % 1_000_000_000 }
    }
}

#[derive(Serialize)]
struct JointStates {
    time: f64,
    position: Keyed<f64>,
    velocity: Keyed<f64>,
    reference: Keyed<f64>,
    target: Keyed<f64>,
    torque: Keyed<f64>,
}

#[derive(Serialize)]
struct Action {
    time: f64,
    values: Keyed<f64>,
}

#[derive(Serialize)]
struct SensorForces {
    time: f64,
    total_z: f64,
    #[serde(flatten)]
    feet: Keyed<Keyed<V3>>,
}

#[derive(Serialize)]
struct FootCop {
    lateral: f64,
    forward: f64,
    loaded: bool,
    in_region: bool,
}

#[derive(Serialize)]
struct Cop {
    time: f64,
    both_in_region: bool,
    #[serde(flatten)]
    feet: Keyed<FootCop>,
}

#[derive(Serialize)]
struct Reward {
    time: f64,
    total: f64,
    #[serde(flatten)]
    terms: Keyed<f64>,
}

#[derive(Serialize)]
struct BodyForce {
    x: f64,
    y: f64,
    z: f64,
    norm: f64,
}

#[derive(Serialize)]
struct BodyForces {
    time: f64,
    #[serde(flatten)]
    bodies: Keyed<BodyForce>,
}

#[derive(Serialize)]
struct FrameTransform<'a> {
    timestamp: Stamp,
    parent_frame_id: &'static str,
    child_frame_id: &'a str,
    translation: V3,
    rotation: Q,
}

impl<'a> FrameTransform<'a> {
    /// World -> `child` at position `p` (3 values) and quaternion `q` (x, y, z, w).
    fn new(timestamp: Stamp, child: &'a str, p: &[f64], q: &[f64]) -> Self {
        let rotation = Q { x: q[0], y: q[1], z: q[2], w: q[3] };
        Self { timestamp, parent_frame_id: WORLD, child_frame_id: child, translation: V3::from_slice(p), rotation }
    }
}

#[derive(Serialize)]
struct FrameTransforms<'a> {
    transforms: Vec<FrameTransform<'a>>,
}

#[derive(Serialize)]
struct Arrow {
    pose: Pose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Color,
}

/// A cube or a sphere.
#[derive(Serialize)]
struct Solid {
    pose: Pose,
    size: V3,
    color: Color,
}

#[derive(Serialize)]
struct Cylinder {
    pose: Pose,
    size: V3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

/// A scene entity; the primitive kinds this file never draws stay empty.
#[derive(Serialize)]
struct Entity {
    timestamp: Stamp,
    frame_id: String,
    id: String,
    lifetime: Stamp,
    frame_locked: bool,
    metadata: [(); 0],
    arrows: Vec<Arrow>,
    cubes: Vec<Solid>,
    spheres: Vec<Solid>,
    cylinders: Vec<Cylinder>,
    lines: [(); 0],
    triangles: [(); 0],
    texts: [(); 0],
    models: [(); 0],
}

impl Entity {
    /// An entity without primitives.
    fn new(ns: u64, frame: &str, id: &str, frame_locked: bool) -> Self {
        Self {
            timestamp: Stamp::of(ns),
            frame_id: frame.into(),
            id: id.into(),
            lifetime: Stamp::of(0),
            frame_locked,
            metadata: [],
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: [],
            triangles: [],
            texts: [],
            models: [],
        }
    }
}

#[derive(Serialize)]
struct SceneUpdate {
    deletions: [(); 0],
    entities: Vec<Entity>,
}

/// The arrow of `force` (N) with its tail at `tail`, or none for a zero force.
fn arrow(tail: Vector3<f64>, force: Vector3<f64>, color: Color) -> Option<Arrow> {
    let norm = force.norm();
    if norm < 1e-6 {
        return None;
    }
    let length = norm * ARROW_M_PER_N;
    let head = (0.4 * length).min(0.04);
    Some(Arrow {
        pose: Pose { position: V3::of(&tail), orientation: Q::x_to(&(force / norm)) },
        shaft_length: length - head,
        shaft_diameter: 0.012,
        head_length: head,
        head_diameter: 0.03,
        color,
    })
}

/// The entity `link/<name>` of a link's visual shapes, locked to its frame.
fn link_entity(link: &Link, color: Color) -> Entity {
    let mut e = Entity::new(0, &link.name, &format!("link/{}", link.name), true);
    for v in &link.visuals {
        let q = origin_iso(&v.origin).rotation;
        let pose = Pose { position: V3::from_slice(&v.origin.xyz), orientation: Q { x: q.i, y: q.j, z: q.k, w: q.w } };
        match v.shape {
            Shape::Cuboid { half } => e.cubes.push(Solid { pose, size: V3::from_slice(&half.map(|h| 2.0 * h)), color }),
            Shape::Cylinder { radius, half_length } => {
                let size = V3 { x: 2.0 * radius, y: 2.0 * radius, z: 2.0 * half_length };
                e.cylinders.push(Cylinder { pose, size, bottom_scale: 1.0, top_scale: 1.0, color });
            }
            Shape::Ball { radius } => e.spheres.push(Solid { pose, size: V3::splat(2.0 * radius), color }),
        }
    }
    e
}

/// The `/scene/model` message: every link's shapes (the feet's with their sensors and the region
/// S about their centres), the human's links, the ground.
fn model_scene(model: &Model, human: Option<&HumanModel>, region: &StableRegion) -> SceneUpdate {
    let mut entities = Vec::new();
    for (i, link) in model.links.iter().enumerate() {
        let mut e = link_entity(link, if link.name == "battery" { BATTERY } else { LINK });
        if let Some(f) = model.feet.iter().position(|&l| l == i) {
            for s in &model.sensors[f] {
                e.spheres.push(Solid { pose: Pose::at(V3::from_slice(&s.sole_point())), size: V3::splat(0.015), color: SENSOR });
            }
            let c = model.foot_centre(f);
            let size = V3 { x: region.forward, y: region.lateral, z: 0.002 };
            e.cubes.push(Solid { pose: Pose::at(V3 { x: c[0], y: c[1], z: c[2] + 0.001 }), size, color: REGION });
        }
        entities.push(e);
    }
    if let Some(h) = human {
        let links = HUMAN_LINKS.iter().filter_map(|n| h.link_index(n)).map(|i| &h.links[i]);
        entities.extend(links.map(|l| link_entity(l, HUMAN)));
    }
    let ground = Solid { pose: Pose::at(V3 { x: 0.0, y: 0.0, z: -0.005 }), size: V3 { x: 3.0, y: 3.0, z: 0.01 }, color: GROUND };
    entities.push(Entity { cubes: vec![ground], ..Entity::new(0, WORLD, "ground", false) });
    SceneUpdate { deletions: [], entities }
}

// ## Schemas

/// An object schema requiring every one of `props`, titled `title` if given.
fn object(title: Option<&str>, props: Vec<(&str, Value)>) -> Value {
    let required: Vec<&str> = props.iter().map(|(k, _)| *k).collect();
    let properties: serde_json::Map<String, Value> = props.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
    let mut s = json!({"type": "object", "properties": properties, "required": required});
    if let Some(t) = title {
        s["title"] = t.into();
    }
    s
}

/// An object schema of one `item` per name.
fn keyed_schema(names: &[&str], item: &Value) -> Value {
    object(None, names.iter().map(|n| (*n, item.clone())).collect())
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

/// The JSON Schema of the schema called `name` (a [`TOPICS`] schema name).
fn schema(name: &str) -> Option<Value> {
    let num = json!({"type": "number"});
    let string = json!({"type": "string"});
    let boolean = json!({"type": "boolean"});
    let object_item = json!({"type": "object"});
    let nsec = json!({"type": "integer", "minimum": 0, "maximum": 999_999_999});
    let time = object(Some("time"), vec![("sec", json!({"type": "integer", "minimum": 0})), ("nsec", nsec.clone())]);
    let duration = object(Some("duration"), vec![("sec", json!({"type": "integer"})), ("nsec", nsec)]);
    let xyz = |title| object(title, ["x", "y", "z"].map(|k| (k, num.clone())).to_vec());
    let vec3 = xyz(Some("foxglove.Vector3"));
    let quat = object(Some("foxglove.Quaternion"), ["x", "y", "z", "w"].map(|k| (k, num.clone())).to_vec());
    let pose = object(Some("foxglove.Pose"), vec![("position", vec3.clone()), ("orientation", quat.clone())]);
    let color = object(Some("foxglove.Color"), ["r", "g", "b", "a"].map(|k| (k, num.clone())).to_vec());
    let solid = |title| object(Some(title), vec![("pose", pose.clone()), ("size", vec3.clone()), ("color", color.clone())]);
    let per_joint = keyed_schema(&JOINTS, &num);
    let foot_cop = object(None, vec![("lateral", num.clone()), ("forward", num.clone()), ("loaded", boolean.clone()), ("in_region", boolean.clone())]);
    let force = object(None, ["x", "y", "z", "norm"].map(|k| (k, num.clone())).to_vec());
    let sensors = SENSORS.map(|s| s.trim_start_matches("sensor_"));
    let with_time = |mut props: Vec<(&'static str, Value)>| {
        props.insert(0, ("time", num.clone()));
        props
    };
    Some(match name {
        "exorl.JointStates" => {
            object(Some(name), with_time(["position", "velocity", "reference", "target", "torque"].map(|k| (k, per_joint.clone())).to_vec()))
        }
        "exorl.Action" => object(Some(name), with_time(vec![("values", per_joint)])),
        "exorl.SensorForces" => {
            let foot = keyed_schema(&sensors, &xyz(None));
            let mut props = vec![("total_z", num.clone())];
            props.extend(FOOT_SIDES.map(|f| (f, foot.clone())));
            object(Some(name), with_time(props))
        }
        "exorl.CoP" => {
            let mut props: Vec<_> = FOOT_SIDES.map(|f| (f, foot_cop.clone())).to_vec();
            props.push(("both_in_region", boolean));
            object(Some(name), with_time(props))
        }
        "exorl.Reward" => {
            let mut props = vec![("total", num.clone())];
            props.extend(REWARD_TERMS.map(|t| (t, num.clone())));
            object(Some(name), with_time(props))
        }
        "exorl.BodyForces" => object(Some(name), with_time(FORCE_BODIES.map(|b| (b, force.clone())).to_vec())),
        "foxglove.FrameTransforms" => {
            let transform = object(Some("foxglove.FrameTransform"), vec![
                ("timestamp", time),
                ("parent_frame_id", string.clone()),
                ("child_frame_id", string),
                ("translation", vec3),
                ("rotation", quat),
            ]);
            object(Some(name), vec![("transforms", array(transform))])
        }
        "foxglove.SceneUpdate" => {
            let arrow = object(Some("foxglove.ArrowPrimitive"), vec![
                ("pose", pose.clone()),
                ("shaft_length", num.clone()),
                ("shaft_diameter", num.clone()),
                ("head_length", num.clone()),
                ("head_diameter", num.clone()),
                ("color", color.clone()),
            ]);
            let cylinder = object(Some("foxglove.CylinderPrimitive"), vec![
                ("pose", pose.clone()),
                ("size", vec3.clone()),
                ("bottom_scale", num.clone()),
                ("top_scale", num.clone()),
                ("color", color.clone()),
            ]);
            let key_value = object(Some("foxglove.KeyValuePair"), vec![("key", string.clone()), ("value", string.clone())]);
            let entity = object(Some("foxglove.SceneEntity"), vec![
                ("timestamp", time.clone()),
                ("frame_id", string.clone()),
                ("id", string.clone()),
                ("lifetime", duration),
                ("frame_locked", boolean),
                ("metadata", array(key_value)),
                ("arrows", array(arrow)),
                ("cubes", array(solid("foxglove.CubePrimitive"))),
                ("spheres", array(solid("foxglove.SpherePrimitive"))),
                ("cylinders", array(cylinder)),
                ("lines", array(object_item.clone())),
                ("triangles", array(object_item.clone())),
                ("texts", array(object_item.clone())),
                ("models", array(object_item)),
            ]);
            let deletion = object(Some("foxglove.SceneEntityDeletion"), vec![
                ("timestamp", time),
                ("type", json!({"type": "integer"})),
                ("id", string),
            ]);
            object(Some(name), vec![("deletions", array(deletion)), ("entities", array(entity))])
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::BatchEnv;
    use crate::names::NUM_REWARD_TERMS;
    use mcap::read::{MessageStream, Summary};

    /// A `steps`-step recording of `preset`'s environment 0 stepped with zero actions (residual).
    fn record(preset: &str, steps: usize, path: &Path) -> PathBuf {
        let cfg = EnvConfig::resolve(preset, r#"{"action_mode": "residual", "randomization": "none"}"#).unwrap();
        let mut env = BatchEnv::new(cfg.clone(), 1, 0).unwrap();
        let meta = BTreeMap::from([("controller".to_string(), "\"pd-reference\"".to_string())]);
        let mut rec = Recorder::create(path, &cfg, &meta).unwrap();
        let action = [0.0f32; NUM_JOINTS];
        for _ in 0..steps {
            env.step(&action).unwrap();
            let fields: BTreeMap<&str, Vec<f64>> =
                Step::ARRAYS.iter().filter_map(|&n| Some((n, env.info(n)?.iter().map(|&v| v as f64).collect()))).collect();
            let f = |name: &str| fields[name].as_slice();
            let poses: Vec<f64> = env.env(0).link_poses().iter().flat_map(|p| {
                let q = p.rotation.quaternion();
                [p.translation.x, p.translation.y, p.translation.z, q.i, q.j, q.k, q.w]
            }).collect();
            rec.write_step(&Step {
                time: env.info("time").unwrap()[0] as f64,
                reward: 0.5,
                action: &[0.0; NUM_JOINTS],
                joint_pos: f("joint_pos"),
                joint_vel: f("joint_vel"),
                ref_pos: f("ref_pos"),
                target: f("target"),
                torque: f("torque"),
                sensor_forces: f("sensor_forces"),
                cop: f("cop"),
                cop_world: f("cop_world"),
                cop_loaded: f("cop_loaded"),
                cop_in_region: f("cop_in_region"),
                com: f("com"),
                reward_terms: f("reward_terms"),
                perturbation_forces: f("perturbation_forces"),
                strap_forces: f("strap_forces"),
                human_link_pos: f("human_link_pos"),
                human_link_quat: f("human_link_quat"),
                link_poses: &poses,
            })
            .unwrap();
        }
        rec.finish().unwrap()
    }

    #[test]
    fn a_recording_reads_back_with_its_topics_schemas_and_counts() {
        let dir = std::env::temp_dir().join(format!("exo_record_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = record("case3", 5, &dir.join("rollout.mcap"));
        let bytes = std::fs::read(&path).unwrap();
        let summary = Summary::read(&bytes).unwrap().expect("a summary");
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(summary.channels.len(), TOPICS.len());
        for (topic, name) in TOPICS {
            let ch = summary.channels.values().find(|c| c.topic == topic).expect(topic);
            let schema = ch.schema.as_ref().unwrap();
            assert_eq!((schema.name.as_str(), schema.encoding.as_str(), ch.message_encoding.as_str()), (name, "jsonschema", "json"));
            let parsed: Value = serde_json::from_slice(&schema.data).unwrap();
            assert_eq!(parsed["title"], name);
            let want = if ONCE.contains(&topic) { 1 } else { 5 };
            assert_eq!(stats.channel_message_counts[&ch.id], want, "{topic}");
        }
        assert_eq!(summary.metadata_indexes.len(), 1);
        let mut first: BTreeMap<String, Value> = BTreeMap::new();
        for m in MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            first.entry(m.channel.topic.clone()).or_insert_with(|| serde_json::from_slice(&m.data).unwrap());
        }
        let frames: Vec<&str> = first["/tf"]["transforms"].as_array().unwrap().iter().map(|t| t["child_frame_id"].as_str().unwrap()).collect();
        let model = Model::bundled_exo().unwrap();
        let links: Vec<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(frames, [links.as_slice(), &HUMAN_LINKS].concat());
        let entities = first["/scene/model"]["entities"].as_array().unwrap();
        assert_eq!(entities.len(), links.len() + HUMAN_LINKS.len() + 1);
        assert!(first["/scene/forces"]["entities"][0]["arrows"].as_array().unwrap().len() > 0, "sensor force arrows");
        assert_eq!(first["/joint_states"]["torque"].as_object().unwrap().len(), NUM_JOINTS);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_bad_step_or_path_is_an_error_and_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("exo_record_bad_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cfg = EnvConfig::resolve("case1", "").unwrap();
        let path = dir.join("bad.mcap");
        let mut rec = Recorder::create(&path, &cfg, &BTreeMap::new()).unwrap();
        let zeros = vec![0.0; 100];
        let mut step = Step {
            time: 0.0, reward: 0.0, action: &zeros[..NUM_JOINTS], joint_pos: &zeros[..8], joint_vel: &zeros[..8],
            ref_pos: &zeros[..8], target: &zeros[..8], torque: &zeros[..8], sensor_forces: &zeros[..24], cop: &zeros[..4],
            cop_world: &zeros[..6], cop_loaded: &zeros[..2], cop_in_region: &zeros[..2], com: &zeros[..3],
            reward_terms: &zeros[..NUM_REWARD_TERMS], perturbation_forces: &zeros[..15], strap_forces: &zeros[..15],
            human_link_pos: &zeros[..21], human_link_quat: &zeros[..28], link_poses: &zeros[..7 * rec.links()],
        };
        rec.write_step(&step).unwrap();
        step.cop = &zeros[..3];
        let e = rec.write_step(&step).unwrap_err();
        assert!(matches!(e, ExoError::Shape { what: "cop", expected: 4, got: 3 }), "{e}");
        drop(rec);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "an unfinished recording leaves nothing");
        let e = Recorder::create(dir.join("no/such/folder.mcap"), &cfg, &BTreeMap::new()).err().unwrap();
        assert!(matches!(e, ExoError::Write { .. }) && e.to_string().contains("no/such/folder.mcap"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
