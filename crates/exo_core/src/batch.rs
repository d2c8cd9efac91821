//! Many environments stepped in parallel with rayon, with same-step autoreset.
//!
//! Each environment owns its world and random generator, so results do not depend on the
//! thread count or scheduling: a batch is reproducible bit for bit for a given seed.
//!
//! Each environment is its own rayon task ([`ENVS_PER_TASK`]), so a thread that runs out of
//! work takes the next environment from the other's share instead of waiting at the end of the
//! batch step for a whole chunk to finish.

use crate::config::EnvConfig;
use crate::env::{info_fields, Cadence, ExoEnv, InfoField, StepInfo, OBS_DIM};
use crate::error::{ExoError, Result};
use crate::human::HumanModel;
use crate::model::Model;
use crate::motion::{Motion, RefTable};
use crate::names::NUM_JOINTS;
use crate::randomize::Sample;
use rayon::prelude::*;
use std::sync::Arc;

/// Most environments in one batch: each holds its own world (about 80 kB).
pub const MAX_NUM_ENVS: usize = 65_536;

/// Environments per rayon task: one, so that no thread waits while another still holds several
/// environments it has not started (rayon's adaptive split leaves runs of up to a quarter of the
/// batch that only the thread holding them steps).
const ENVS_PER_TASK: usize = 1;

/// One environment with what its last step produced.
struct Slot {
    env: ExoEnv,
    reward: f64,
    terminated: bool,
    truncated: bool,
    /// Observation at the end of the last episode, when the last step ended it.
    final_obs: Vec<f32>,
    /// Info and randomization of the episode the last step ended (kept across its autoreset).
    final_info: Option<Box<(StepInfo, Sample)>>,
    /// Whether the per-episode info fields changed with the last call (a reset, an episode's
    /// end, or the first step of the episode after it).
    episode_changed: bool,
    error: Option<String>,
}

/// A batch of environments.
pub struct BatchEnv {
    slots: Vec<Slot>,
    pool: rayon::ThreadPool,
    cfg: Arc<EnvConfig>,
    model: Arc<Model>,
    /// Index of the first environment in the whole batch this one is a part of (see [`BatchEnv::with_first_index`]).
    first: usize,
    closed: bool,
}

/// The seed of environment `i` of a batch seeded with `seed` (SplitMix64 of both).
pub fn env_seed(seed: u64, i: usize) -> u64 {
    let mut z = seed.wrapping_add((i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Loads the model named by a config (bundled when `model.urdf` is empty).
pub fn load_model(cfg: &EnvConfig) -> Result<Model> {
    if cfg.model.urdf.is_empty() {
        Model::bundled_exo()
    } else {
        Model::from_file(&cfg.model.urdf)
    }
}

/// Loads the motion named by a config: a built-in name or a path to a table.
pub fn load_motion(cfg: &EnvConfig) -> Result<Motion> {
    let name = &cfg.motion.name;
    if name.ends_with(".toml") {
        let text = std::fs::read_to_string(name).map_err(|e| ExoError::Config(format!("motion file {name}: {e}")))?;
        Motion::from_toml(&text)
    } else {
        Motion::builtin(name)
    }
}

impl BatchEnv {
    /// Builds `num_envs` environments from `cfg`, seeded from `seed`.
    pub fn new(cfg: EnvConfig, num_envs: usize, seed: u64) -> Result<Self> {
        Self::with_first_index(cfg, num_envs, seed, 0)
    }

    /// Builds environments `first .. first + num_envs` of a batch seeded from `seed`: environment
    /// `j` of this one is seeded (at construction and on every seeded reset) with
    /// `env_seed(seed, first + j)`, so the parts of a batch split over machines step the same
    /// episodes as the whole batch would.
    pub fn with_first_index(cfg: EnvConfig, num_envs: usize, seed: u64, first: usize) -> Result<Self> {
        if !(1..=MAX_NUM_ENVS).contains(&num_envs) {
            return Err(ExoError::Config(format!("num_envs must be in [1, {MAX_NUM_ENVS}], got {num_envs}")));
        }
        cfg.validate()?;
        let model = Arc::new(load_model(&cfg)?);
        let table = Arc::new(RefTable::new(&model, &load_motion(&cfg)?, cfg.sim.control_hz));
        let human = if cfg.human.enabled { Some(Arc::new(HumanModel::load(&cfg.human)?)) } else { None };
        let threads = if cfg.batch.num_threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { cfg.batch.num_threads };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| ExoError::Config(format!("thread pool: {e}")))?;
        let cfg = Arc::new(cfg);
        let slots = (0..num_envs)
            .map(|i| {
                let env = ExoEnv::new(cfg.clone(), model.clone(), table.clone(), human.clone(), env_seed(seed, first + i))?;
                Ok(Slot { env, reward: 0.0, terminated: false, truncated: false, final_obs: vec![0.0; OBS_DIM], final_info: None, episode_changed: true, error: None })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { slots, pool, cfg, model, first, closed: false })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Threads stepping the batch.
    pub fn num_threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The resolved configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The info fields this batch reports.
    pub fn info_fields(&self) -> Vec<InfoField> {
        info_fields(self.model.links.len())
    }

    /// Per-joint action bounds (low, high).
    pub fn action_bounds(&self) -> ([f64; NUM_JOINTS], [f64; NUM_JOINTS]) {
        ExoEnv::action_bounds(&self.cfg, &self.model)
    }

    fn check_open(&self) -> Result<()> {
        if self.closed {
            return Err(ExoError::State("the environment is closed".into()));
        }
        Ok(())
    }

    /// Ends use of the batch: later calls fail with an error.
    pub fn close(&mut self) {
        self.closed = true;
    }

    /// Resets every environment; with `seed`, environment `i` is reseeded with [`env_seed`] of
    /// `first + i` (`first` = 0 unless built by [`BatchEnv::with_first_index`]).
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        self.check_open()?;
        let first = self.first;
        self.pool.install(|| {
            self.slots.par_iter_mut().with_max_len(ENVS_PER_TASK).enumerate().try_for_each(|(i, s)| {
                s.env.reset(seed.map(|x| env_seed(x, first + i)))?;
                s.final_info = None;
                s.episode_changed = true;
                s.reward = 0.0;
                s.terminated = false;
                s.truncated = false;
                Ok(())
            })
        })
    }

    /// Steps every environment with its row of `actions` (`num_envs x 8`, row-major). An
    /// environment whose episode ends is reset at once (same-step autoreset): its observation is
    /// then the new episode's first, and its final observation and info are kept.
    pub fn step(&mut self, actions: &[f32]) -> Result<()> {
        self.check_open()?;
        let n = self.slots.len();
        if actions.len() != n * NUM_JOINTS {
            return Err(ExoError::Shape { what: "actions (num_envs x 8)", expected: n * NUM_JOINTS, got: actions.len() });
        }
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(ExoError::NonFinite { what: "actions", index: i, value: actions[i] as f64 });
        }
        self.pool.install(|| {
            self.slots.par_iter_mut().zip(actions.par_chunks(NUM_JOINTS)).with_max_len(ENVS_PER_TASK).for_each(|(s, a)| {
                s.error = None;
                // The step after an autoreset shows the new episode's per-episode values.
                s.episode_changed = s.final_info.take().is_some();
                match s.env.step(a) {
                    Ok((r, term, trunc)) => {
                        s.reward = r;
                        s.terminated = term;
                        s.truncated = trunc;
                        if term || trunc {
                            s.final_info = Some(Box::new((s.env.info().clone(), s.env.sample().clone())));
                            s.episode_changed = true;
                            s.env.observe(&mut s.final_obs);
                            if let Err(e) = s.env.reset(None) {
                                s.error = Some(e.to_string());
                            }
                        }
                    }
                    Err(e) => s.error = Some(e.to_string()),
                }
            })
        });
        match self.slots.iter().enumerate().find_map(|(i, s)| s.error.as_ref().map(|e| (i, e))) {
            Some((i, e)) => Err(ExoError::State(format!("environment {i}: {e}"))),
            None => Ok(()),
        }
    }

    /// Writes the current observations (`num_envs x OBS_DIM`).
    pub fn write_obs(&self, out: &mut [f32]) {
        for (s, o) in self.slots.iter().zip(out.chunks_mut(OBS_DIM)) {
            s.env.observe(o);
        }
    }

    /// Writes the final observations of the episodes the last step ended (others untouched).
    pub fn write_final_obs(&self, out: &mut [f32]) {
        for (s, o) in self.slots.iter().zip(out.chunks_mut(OBS_DIM)) {
            if s.terminated || s.truncated {
                o.copy_from_slice(&s.final_obs);
            }
        }
    }

    /// Writes rewards, terminated and truncated flags (0/1) of the last step.
    pub fn write_step(&self, reward: &mut [f32], terminated: &mut [bool], truncated: &mut [bool]) {
        for (i, s) in self.slots.iter().enumerate() {
            reward[i] = s.reward as f32;
            terminated[i] = s.terminated;
            truncated[i] = s.truncated;
        }
    }

    /// Writes info field `field` of the last step into `out` (`num_envs x field.len()`): for an
    /// env the last step reset, its final step's. A per-episode field is written only for the envs
    /// whose episode values changed with the last call (`all` writes every env's).
    pub fn write_info(&self, field: &InfoField, out: &mut [f32], all: bool) {
        let per = field.len().max(1);
        for (s, o) in self.slots.iter().zip(out.chunks_mut(per)) {
            if all || field.cadence == Cadence::Step || s.episode_changed {
                let (info, sample) = s.final_info.as_deref().map_or((s.env.info(), s.env.sample()), |(i, d)| (i, d));
                s.env.write_field(info, sample, field.name, o);
            }
        }
    }

    /// Info field `name` of the last step for all environments (a fresh vector), for tests and tools.
    pub fn info(&self, name: &str) -> Option<Vec<f32>> {
        let field = self.info_fields().into_iter().find(|f| f.name == name)?;
        let mut out = vec![0.0; self.num_envs() * field.len()];
        self.write_info(&field, &mut out, true);
        Some(out)
    }

    /// The environments (read-only), for logging.
    pub fn env(&self, i: usize) -> &ExoEnv {
        &self.slots[i].env
    }
}
