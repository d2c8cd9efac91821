//! Configuration: the presets file (`presets.toml`, compiled in) resolved with overrides into a
//! typed [`EnvConfig`]. Unknown keys and bad values are errors that name them.

use crate::error::{ExoError, Result};
use serde::{Deserialize, Serialize};

/// The presets file: every paper number and every default.
pub const PRESETS_TOML: &str = include_str!("../presets.toml");

/// Short override names accepted besides dotted paths, and the path each stands for.
pub const ALIASES: [(&str, &str); 8] = [
    ("randomization", "randomization.mode"),
    ("perturbation_scale", "perturbation.scale"),
    ("human", "human.enabled"),
    ("motion", "motion.name"),
    ("action_mode", "action.mode"),
    ("episode_cycles", "episode.cycles"),
    ("rsi", "episode.rsi"),
    ("num_threads", "batch.num_threads"),
];

/// Simulation settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Physics rate, Hz.
    pub physics_hz: f64,
    /// Policy rate, Hz; `physics_hz / control_hz` must be a whole number of physics steps.
    pub control_hz: f64,
    /// Rapier solver iterations (substeps) per physics step.
    pub solver_iterations: usize,
    /// Gravity, m/s².
    pub gravity: f64,
    /// Default sensor-ground friction coefficient.
    pub friction: f64,
}

/// Model settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// URDF path; empty for the bundled model.
    pub urdf: String,
    /// Reflected rotor inertia per actuated joint, kg·m².
    pub armature: f64,
}

/// PD gains.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PdConfig {
    /// Proportional gain, N·m/rad.
    pub kp: f64,
    /// Derivative gain, N·m·s/rad.
    pub kv: f64,
    /// Multiplier on the URDF effort limits.
    pub torque_scale: f64,
}

/// How actions become PD targets.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ActionMode {
    /// Actions are the PD targets (the paper).
    Absolute,
    /// PD targets are the reference pose plus the action.
    Residual,
}

/// Action processing.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ActionConfig {
    /// Absolute or residual targets.
    pub mode: ActionMode,
    /// Residual mode: offset from the reference per unit action (actions in [-1, 1]) for hip,
    /// knee, ankle_dp and ankle_ie (both legs alike), rad.
    pub residual_range: [f64; 4],
    /// Cut-off of the second-order low-pass on actions, Hz.
    pub filter_cutoff_hz: f64,
}

/// Reward weights and kernel widths (`exp(-sigma * squared error)`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RewardConfig {
    pub w_p: f64,
    pub w_v: f64,
    pub w_e: f64,
    pub w_root: f64,
    pub w_com: f64,
    pub w_cop: f64,
    pub w_torque: f64,
    #[serde(default)]
    pub w_slip: f64,
    pub sigma_p: f64,
    pub sigma_v: f64,
    pub sigma_e: f64,
    pub sigma_root_pos: f64,
    pub sigma_root_rot: f64,
    pub sigma_com: f64,
    pub sigma_cop: f64,
    pub sigma_torque: f64,
    #[serde(default)]
    pub sigma_slip: f64,
}

/// The stable region S around each foot's centre.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StableRegion {
    /// Full lateral width, m.
    pub lateral: f64,
    /// Full forward length, m.
    pub forward: f64,
}

impl StableRegion {
    /// Whether a CoP offset `(lateral, forward)` from the foot centre lies inside S.
    pub fn contains(&self, lateral: f64, forward: f64) -> bool {
        lateral.abs() <= 0.5 * self.lateral && forward.abs() <= 0.5 * self.forward
    }
}

/// Which randomization ranges apply.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum RandomizationMode {
    /// Nominal dynamics.
    None,
    /// The paper's training ranges.
    Train,
    /// The paper's (wider) testing ranges.
    Test,
}

/// Uniform sampling ranges `[low, high]` of the randomized parameters (scales, except latency in s).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct Ranges {
    pub friction: [f64; 2],
    pub mass: [f64; 2],
    pub strength: [f64; 2],
    pub latency: [f64; 2],
    pub inertia: [f64; 2],
    pub com: [f64; 2],
}

/// Dynamics randomization.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RandomizationConfig {
    /// Which ranges apply.
    pub mode: RandomizationMode,
    /// Training ranges.
    pub train: Ranges,
    /// Testing ranges.
    pub test: Ranges,
}

impl RandomizationConfig {
    /// The ranges in force, `None` without randomization.
    pub fn ranges(&self) -> Option<&Ranges> {
        match self.mode {
            RandomizationMode::None => None,
            RandomizationMode::Train => Some(&self.train),
            RandomizationMode::Test => Some(&self.test),
        }
    }
}

/// Push perturbations (Case 2).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PerturbationConfig {
    /// Multiplier on the magnitudes (0 = off).
    pub scale: f64,
    /// Largest hip force, N.
    pub hip_max: f64,
    /// Hip force direction within this angle of vertical, deg.
    pub hip_cone_deg: f64,
    /// Largest femur / tibia force, N.
    pub limb_max: f64,
    /// Interval between new random targets, s.
    pub resample_s: f64,
    /// Duration of each push within the interval, s.
    pub pulse_s: f64,
    /// First-order time constant towards each new target, s.
    pub smoothing_s: f64,
}

/// How the foot sensors meet the ground.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Rapier's rigid contacts with Coulomb friction.
    Rigid,
    /// Elastic pads ([`crate::contact`]).
    Compliant,
}

/// Foot-ground contact; the stiffnesses and dampings are per sensor pad and used by `compliant` only.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Contact model.
    pub model: ContactModel,
    /// Pad stiffness against compression, N/m.
    pub normal_stiffness: f64,
    /// Pad damping against compression, N·s/m.
    pub normal_damping: f64,
    /// Pad stiffness against shear, N/m.
    pub shear_stiffness: f64,
    /// Pad damping against shear, N·s/m.
    pub shear_damping: f64,
}

/// Human coupling (Case 3): springs, straps and the human's passive joints.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HumanConfig {
    /// Whether the passive human is strapped in.
    pub enabled: bool,
    /// Human URDF path; empty for the bundled model.
    pub urdf: String,
    /// Pelvis-waist vertical spring stiffness, N/m.
    pub k_pelvis: f64,
    /// Pelvis-waist damping, N·s/m.
    pub c_pelvis: f64,
    /// Stiffness of each strap spring, N/m.
    pub k_strap: f64,
    /// Damping of each strap spring, N·s/m.
    pub c_strap: f64,
    /// Radius of the strap springs' anchors around the segment axis, m.
    pub strap_radius: f64,
    /// Thigh strap centre below the hip, m.
    pub femur_strap: f64,
    /// Shank strap centre below the knee, m.
    pub tibia_strap: f64,
    /// Stiffness of each of the four springs clamping a human foot to its exoskeleton foot, N/m.
    pub k_weld: f64,
    /// Their damping, N·s/m.
    pub c_weld: f64,
    /// Passive stiffness per hip DoF, N·m/rad.
    pub hip_stiffness: f64,
    /// Passive knee stiffness, N·m/rad.
    pub knee_stiffness: f64,
    /// Passive stiffness per ankle DoF, N·m/rad.
    pub ankle_stiffness: f64,
    /// Passive damping of every human DoF, N·m·s/rad.
    pub joint_damping: f64,
    /// Whether randomization also scales the human's masses.
    pub randomize_mass: bool,
    /// Fixed factor on every human link's mass (times the randomization's draw with
    /// `randomize_mass`): a lighter or heavier user than the model's 61 kg.
    pub mass_scale: f64,
}

/// Reference motion.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Built-in name or path to a motion table.
    pub name: String,
}

/// Episode length, initialisation and termination.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Motion periods per episode.
    pub cycles: usize,
    /// Reference-state initialisation at a random phase.
    pub rsi: bool,
    /// RSI draws the phase from the first `rsi_fraction` of the cycle.
    pub rsi_fraction: f64,
    /// Largest pelvis height error before a fall, m.
    pub max_height_error: f64,
    /// Largest pelvis orientation error before a fall, deg.
    pub max_tilt_deg: f64,
    /// A foot rising this far off the ground ends the episode, m.
    pub foot_lift: f64,
    /// A foot sliding this far from its start ends the episode, m.
    pub foot_slide: f64,
}

/// Batch stepping.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BatchConfig {
    /// Rayon threads; 0 = one per core.
    pub num_threads: usize,
}

/// A fully resolved environment configuration.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct EnvConfig {
    pub sim: SimConfig,
    pub contact: ContactConfig,
    pub model: ModelConfig,
    pub pd: PdConfig,
    pub action: ActionConfig,
    pub reward: RewardConfig,
    pub stable_region: StableRegion,
    pub randomization: RandomizationConfig,
    pub perturbation: PerturbationConfig,
    pub human: HumanConfig,
    pub motion: MotionConfig,
    pub episode: EpisodeConfig,
    pub batch: BatchConfig,
}

fn presets_table() -> toml::Table {
    PRESETS_TOML.parse().expect("presets.toml is valid TOML")
}

/// Names of the environment presets.
pub fn preset_names() -> Vec<String> {
    presets_table()["presets"].as_table().expect("[presets]").keys().cloned().collect()
}

/// Sets `path` (dotted) in `root` to `value`; the key must exist already.
fn set_path(root: &mut toml::Table, path: &str, value: toml::Value) -> Result<()> {
    let full = ALIASES.iter().find(|(a, _)| *a == path).map_or(path, |(_, p)| *p);
    let mut parts: Vec<&str> = full.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    let mut table = root;
    for (i, p) in parts.iter().enumerate() {
        table = table.get_mut(*p).and_then(|v| v.as_table_mut()).ok_or_else(|| {
            ExoError::Config(format!("unknown config key `{full}`: no section `{}`", parts[..=i].join(".")))
        })?;
    }
    if !table.contains_key(last) {
        let known: Vec<&String> = table.keys().collect();
        return Err(ExoError::Config(format!("unknown config key `{full}` (known here: {known:?})")));
    }
    let slot = table.get_mut(last).expect("checked above");
    let value = match (&*slot, value) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (toml::Value::Integer(_), toml::Value::Float(x)) if x.fract() == 0.0 && x.abs() < 9.0e15 => toml::Value::Integer(x as i64),
        (old, new) if old.type_str() != new.type_str() => {
            return Err(ExoError::Config(format!("config key `{full}` must be a {}, got a {}", old.type_str(), new.type_str())))
        }
        (_, new) => new,
    };
    *slot = value;
    Ok(())
}

fn json_to_toml(key: &str, v: &serde_json::Value) -> Result<toml::Value> {
    Ok(match v {
        serde_json::Value::Bool(b) => toml::Value::Boolean(*b),
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        serde_json::Value::String(s) => toml::Value::String(s.clone()),
        serde_json::Value::Array(a) => toml::Value::Array(a.iter().map(|x| json_to_toml(key, x)).collect::<Result<_>>()?),
        other => return Err(ExoError::Config(format!("config key `{key}`: unsupported value {other}"))),
    })
}

impl EnvConfig {
    /// Resolves preset `preset` with `overrides` (JSON object of dotted keys or [`ALIASES`]).
    pub fn resolve(preset: &str, overrides_json: &str) -> Result<Self> {
        let all = presets_table();
        let presets = all["presets"].as_table().expect("[presets]");
        let changes = presets.get(preset).and_then(|p| p.as_table()).ok_or_else(|| {
            ExoError::Config(format!("unknown preset `{preset}` (known: {})", presets.keys().cloned().collect::<Vec<_>>().join(", ")))
        })?;
        let mut env = all["env"].as_table().expect("[env]").clone();
        for (k, v) in changes {
            set_path(&mut env, k, v.clone())?;
        }
        let overrides: serde_json::Map<String, serde_json::Value> = if overrides_json.trim().is_empty() {
            Default::default()
        } else {
            serde_json::from_str(overrides_json).map_err(|e| ExoError::Config(format!("overrides must be a JSON object: {e}")))?
        };
        for (k, v) in &overrides {
            set_path(&mut env, k, json_to_toml(k, v)?)?;
        }
        let cfg: EnvConfig = serde_path_to_error::deserialize(toml::Value::Table(env))
            .map_err(|e| ExoError::Config(format!("config key `{}`: {}", e.path(), e.inner().message())))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Physics steps per control step.
    pub fn substeps(&self) -> usize {
        (self.sim.physics_hz / self.sim.control_hz).round() as usize
    }

    /// The configuration as TOML text (what a run folder keeps).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serializes")
    }

    /// Checks every value (what [`EnvConfig::resolve`] does before returning, and
    /// [`crate::batch::BatchEnv::new`] before building): every number finite and non-negative (each
    /// is a rate, gain, stiffness, damping, weight, width, length, force, mass or time), those that
    /// divide or bound something positive, angles and fractions within their range, and the sizes
    /// that set memory or loop lengths within the `MAX_*` bounds. The error names the dotted key
    /// and the value.
    pub fn validate(&self) -> Result<()> {
        let table = toml::Value::try_from(self).map_err(|e| ExoError::Config(format!("config does not serialize: {e}")))?;
        check_numbers("", &table)?;
        let s = &self.sim;
        for (key, v) in [("sim.physics_hz", s.physics_hz), ("sim.control_hz", s.control_hz), ("pd.torque_scale", self.pd.torque_scale),
            ("stable_region.lateral", self.stable_region.lateral), ("stable_region.forward", self.stable_region.forward),
            ("perturbation.resample_s", self.perturbation.resample_s), ("episode.max_height_error", self.episode.max_height_error),
            ("episode.max_tilt_deg", self.episode.max_tilt_deg), ("episode.foot_lift", self.episode.foot_lift), ("episode.foot_slide", self.episode.foot_slide),
            ("human.mass_scale", self.human.mass_scale)]
        {
            need(v > 0.0, key, "> 0", v)?;
        }
        need(s.control_hz <= MAX_CONTROL_HZ, "sim.control_hz", &format!("at most {MAX_CONTROL_HZ}"), s.control_hz)?;
        let ratio = s.physics_hz / s.control_hz;
        if (ratio - ratio.round()).abs() > 1e-9 || !(1.0..=MAX_SUBSTEPS as f64).contains(&ratio) {
            return Err(ExoError::Config(format!("sim.physics_hz / sim.control_hz must be a whole number in [1, {MAX_SUBSTEPS}], got {ratio}")));
        }
        let iters = s.solver_iterations;
        need((1..=MAX_SOLVER_ITERATIONS).contains(&iters), "sim.solver_iterations", &format!("in [1, {MAX_SOLVER_ITERATIONS}]"), iters)?;
        let c = &self.contact;
        for (key, v) in [("contact.normal_stiffness", c.normal_stiffness), ("contact.shear_stiffness", c.shear_stiffness)] {
            need(v > 0.0, key, "> 0", v)?;
        }
        let cycles = self.episode.cycles;
        need((1..=MAX_EPISODE_CYCLES).contains(&cycles), "episode.cycles", &format!("in [1, {MAX_EPISODE_CYCLES}]"), cycles)?;
        need(self.episode.rsi_fraction <= 1.0, "episode.rsi_fraction", "in [0, 1]", self.episode.rsi_fraction)?;
        need(self.episode.max_tilt_deg <= 180.0, "episode.max_tilt_deg", "in (0, 180]", self.episode.max_tilt_deg)?;
        let p = &self.perturbation;
        need(p.scale <= MAX_PERTURBATION_SCALE, "perturbation.scale", &format!("in [0, {MAX_PERTURBATION_SCALE}]"), p.scale)?;
        need(p.hip_cone_deg <= 180.0, "perturbation.hip_cone_deg", "in [0, 180]", p.hip_cone_deg)?;
        for (key, v) in [("perturbation.hip_max", p.hip_max), ("perturbation.limb_max", p.limb_max)] {
            need((p.scale * v).is_finite(), key, "small enough that perturbation.scale times it is finite", v)?;
        }
        let cutoff = self.action.filter_cutoff_hz;
        need(cutoff > 0.0 && cutoff < 0.5 * s.control_hz, "action.filter_cutoff_hz", "in (0, sim.control_hz / 2)", cutoff)?;
        let threads = self.batch.num_threads;
        need(threads <= MAX_THREADS, "batch.num_threads", &format!("at most {MAX_THREADS} (0 = one per core)"), threads)?;
        let max_latency = MAX_LATENCY_STEPS as f64 / s.control_hz;
        for (name, r) in [("train", &self.randomization.train), ("test", &self.randomization.test)] {
            for (p, [lo, hi]) in [("friction", r.friction), ("mass", r.mass), ("strength", r.strength), ("latency", r.latency), ("inertia", r.inertia), ("com", r.com)] {
                if lo > hi {
                    return Err(ExoError::Config(format!("randomization.{name}.{p} must be [low, high] with low <= high, got [{lo}, {hi}]")));
                }
            }
            let key = format!("randomization.{name}.latency");
            need(r.latency[1] <= max_latency, &key, &format!("at most {MAX_LATENCY_STEPS} control steps ({max_latency} s)"), r.latency[1])?;
        }
        Ok(())
    }
}

/// Largest `sim.control_hz`, Hz: the reference table holds one state per control step of a period.
pub const MAX_CONTROL_HZ: f64 = 1000.0;
/// Most physics steps per control step (`sim.physics_hz / sim.control_hz`).
pub const MAX_SUBSTEPS: usize = 10_000;
/// Most Rapier solver iterations per physics step (`sim.solver_iterations`).
pub const MAX_SOLVER_ITERATIONS: usize = 1000;
/// Most motion periods per episode (`episode.cycles`): with [`crate::motion::MAX_PERIOD_S`] and
/// [`MAX_CONTROL_HZ`], an episode's step count stays far from overflowing.
pub const MAX_EPISODE_CYCLES: usize = 1_000_000;
/// Most control steps of observation latency (the high end of `randomization.*.latency` times
/// `sim.control_hz`): the env keeps this many frames beyond the three it observes.
pub const MAX_LATENCY_STEPS: usize = 4;
/// Largest `perturbation.scale`: a hundred times the paper's pushes.
pub const MAX_PERTURBATION_SCALE: f64 = 100.0;
/// Most rayon threads (`batch.num_threads`).
pub const MAX_THREADS: usize = 1024;

/// `Ok` when `ok`, else the error "`key` must be `rule`, got `value`".
fn need(ok: bool, key: &str, rule: &str, value: impl std::fmt::Display) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(ExoError::Config(format!("{key} must be {rule}, got {value}")))
    }
}

/// Checks that every number under `value` (the config as a TOML tree, at dotted key `key`) is
/// finite and non-negative.
fn check_numbers(key: &str, value: &toml::Value) -> Result<()> {
    match value {
        toml::Value::Float(x) => need(x.is_finite() && *x >= 0.0, key, "finite and >= 0", x),
        toml::Value::Integer(i) => need(*i >= 0, key, ">= 0", i),
        toml::Value::Array(items) => items.iter().try_for_each(|v| check_numbers(key, v)),
        toml::Value::Table(t) => t.iter().try_for_each(|(k, v)| check_numbers(&if key.is_empty() { k.clone() } else { format!("{key}.{k}") }, v)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_resolve() {
        for name in preset_names() {
            EnvConfig::resolve(&name, "").unwrap();
        }
        let c2 = EnvConfig::resolve("case2", "").unwrap();
        assert_eq!(c2.perturbation.scale, 1.0);
        assert!(EnvConfig::resolve("case3", "").unwrap().human.enabled);
        assert_eq!(c2.substeps(), 30);
    }

    #[test]
    fn overrides_apply_and_bad_ones_are_named() {
        let c = EnvConfig::resolve("case1", r#"{"perturbation_scale": 2, "randomization": "test", "reward.sigma_p": 3.5}"#).unwrap();
        assert_eq!(c.perturbation.scale, 2.0);
        assert_eq!(c.randomization.mode, RandomizationMode::Test);
        assert_eq!(c.reward.sigma_p, 3.5);
        let e = EnvConfig::resolve("case1", r#"{"perturbaton_scale": 1}"#).unwrap_err().to_string();
        assert!(e.contains("perturbaton_scale"), "{e}");
        let e = EnvConfig::resolve("case1", r#"{"randomization": "sometimes"}"#).unwrap_err().to_string();
        assert!(e.contains("sometimes"), "{e}");
        assert_eq!(EnvConfig::resolve("case1", r#"{"episode_cycles": 2.0}"#).unwrap().episode.cycles, 2);
        assert!(EnvConfig::resolve("case1", r#"{"episode_cycles": 2.5}"#).is_err());
        let e = EnvConfig::resolve("case1", r#"{"rsi": 3}"#).unwrap_err().to_string();
        assert!(e.contains("episode.rsi"), "{e}");
        assert!(EnvConfig::resolve("case9", "").unwrap_err().to_string().contains("case1"));
        let e = EnvConfig::resolve("case1", r#"{"contact.model": "spongy"}"#).unwrap_err().to_string();
        assert!(e.contains("spongy"), "{e}");
        let e = EnvConfig::resolve("case1", r#"{"contact.shear_stiffness": 0}"#).unwrap_err().to_string();
        assert!(e.contains("contact.shear_stiffness"), "{e}");
        assert_eq!(EnvConfig::resolve("case1", r#"{"contact.model": "compliant"}"#).unwrap().contact.model, ContactModel::Compliant);
    }

    /// Each override is rejected with an error that names its key.
    #[test]
    fn out_of_range_values_are_named() {
        for (overrides, key) in [
            (r#"{"perturbation.hip_max": -1}"#, "perturbation.hip_max"),
            (r#"{"perturbation.limb_max": -1}"#, "perturbation.limb_max"),
            (r#"{"perturbation_scale": 1e308}"#, "perturbation.scale"),
            (r#"{"perturbation_scale": 2, "perturbation.hip_max": 1.7e308}"#, "perturbation.hip_max"),
            (r#"{"perturbation.hip_cone_deg": 181}"#, "perturbation.hip_cone_deg"),
            (r#"{"perturbation.resample_s": 0}"#, "perturbation.resample_s"),
            (r#"{"pd.torque_scale": -1}"#, "pd.torque_scale"),
            (r#"{"pd.torque_scale": 0}"#, "pd.torque_scale"),
            (r#"{"pd.kp": -900}"#, "pd.kp"),
            (r#"{"pd.kv": -1}"#, "pd.kv"),
            (r#"{"sim.friction": -0.5}"#, "sim.friction"),
            (r#"{"sim.gravity": -9.81}"#, "sim.gravity"),
            (r#"{"sim.control_hz": 1e6, "sim.physics_hz": 1e6}"#, "sim.control_hz"),
            (r#"{"sim.physics_hz": 9e7}"#, "sim.physics_hz"),
            (r#"{"sim.solver_iterations": 1000000}"#, "sim.solver_iterations"),
            (r#"{"contact.normal_damping": -1}"#, "contact.normal_damping"),
            (r#"{"model.armature": -0.01}"#, "model.armature"),
            (r#"{"human.k_strap": -1}"#, "human.k_strap"),
            (r#"{"human.joint_damping": -1}"#, "human.joint_damping"),
            (r#"{"reward.sigma_cop": -200}"#, "reward.sigma_cop"),
            (r#"{"reward.w_p": -0.8}"#, "reward.w_p"),
            (r#"{"stable_region.lateral": 0}"#, "stable_region.lateral"),
            (r#"{"stable_region.forward": -0.11}"#, "stable_region.forward"),
            (r#"{"episode.max_height_error": -0.15}"#, "episode.max_height_error"),
            (r#"{"episode.max_tilt_deg": 0}"#, "episode.max_tilt_deg"),
            (r#"{"episode.max_tilt_deg": 270}"#, "episode.max_tilt_deg"),
            (r#"{"episode.foot_lift": -0.03}"#, "episode.foot_lift"),
            (r#"{"episode.foot_slide": 0}"#, "episode.foot_slide"),
            (r#"{"episode_cycles": 4611686018427387904}"#, "episode.cycles"),
            (r#"{"episode_cycles": -1}"#, "episode.cycles"),
            (r#"{"episode_cycles": 0}"#, "episode.cycles"),
            (r#"{"episode.rsi_fraction": 1.5}"#, "episode.rsi_fraction"),
            (r#"{"randomization.train.latency": [0.0, 0.3]}"#, "randomization.train.latency"),
            (r#"{"randomization.test.friction": [2.0, 1.0]}"#, "randomization.test.friction"),
            (r#"{"randomization.test.mass": [-1.0, 1.0]}"#, "randomization.test.mass"),
            (r#"{"action.residual_range": [0.2, 0.2]}"#, "action.residual_range"),
            (r#"{"action.residual_range": [0.2, 0.2, -0.2, 0.02]}"#, "action.residual_range"),
            (r#"{"action.filter_cutoff_hz": 15}"#, "action.filter_cutoff_hz"),
            (r#"{"num_threads": 1000000}"#, "batch.num_threads"),
            (r#"{"num_threads": -1}"#, "batch.num_threads"),
            (r#"{"randomization": 3}"#, "randomization.mode"),
            (r#"{"action_mode": "relative"}"#, "action.mode"),
        ] {
            let e = EnvConfig::resolve("case1", overrides).unwrap_err().to_string();
            assert!(e.contains(key), "{overrides}: {e}");
        }
        // The bounds themselves are accepted.
        let c = EnvConfig::resolve("case1", r#"{"perturbation_scale": 100, "perturbation.hip_cone_deg": 180, "randomization.test.latency": [0.0, 0.1333]}"#).unwrap();
        assert_eq!(c.perturbation.scale, MAX_PERTURBATION_SCALE);
    }

    /// A non-finite value set in Rust (JSON overrides cannot spell one) is rejected by `validate`.
    #[test]
    fn non_finite_values_are_named() {
        let mut c = EnvConfig::resolve("case1", "").unwrap();
        c.reward.sigma_p = f64::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("reward.sigma_p"));
        c.reward.sigma_p = 2.0;
        c.randomization.train.com[1] = f64::INFINITY;
        assert!(c.validate().unwrap_err().to_string().contains("randomization.train.com"));
        let e = EnvConfig::resolve("case1", r#"{"reward.sigma_p": NaN}"#).unwrap_err().to_string();
        assert!(e.contains("JSON"), "{e}");
    }
}
