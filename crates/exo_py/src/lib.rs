//! `exorl._core`: the batched exoskeleton environment and model queries for Python.
//!
//! Thin by design: arrays cross as numpy buffers allocated once and written in place, the GIL
//! is released while the batch steps or a recording is written, and every core error becomes an
//! `exorl` exception.

mod errors;

use errors::{shape_error, to_pyerr, whole_number, ConfigError};
use exo_core::batch::{load_model, BatchEnv};
use exo_core::config::{EnvConfig, PRESETS_TOML};
use exo_core::env::{info_fields, observation_mirror, Cadence, FallReason, InfoField, OBS_DIM, OBS_LAYOUT};
use exo_core::human::HumanModel;
use exo_core::names::{FEET, FOOT_SIDES, FORCE_BODIES, HUMAN_LINKS, JOINTS, MIRRORED_JOINT, NUM_JOINTS, REWARD_TERMS};
use exo_core::record::{self, Recorder, Step};
use numpy::ndarray::IxDyn;
use numpy::prelude::*;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayDyn, PyArrayLikeDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A batch of squat environments with preallocated output arrays.
#[pyclass(module = "exorl._core", name = "BatchEnv")]
struct PyBatchEnv {
    inner: BatchEnv,
    obs: Py<PyArray2<f32>>,
    final_obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    info: Vec<(InfoField, Py<PyArrayDyn<f32>>)>,
}

impl PyBatchEnv {
    /// Writes observations and infos of the batch's current state into the buffers (after a
    /// step, the per-episode infos only of the envs whose episode values changed).
    fn write_outputs(&self, py: Python<'_>, with_step: bool) -> PyResult<()> {
        self.inner.write_obs(self.obs.bind(py).try_readwrite()?.as_slice_mut()?);
        for (field, buf) in &self.info {
            self.inner.write_info(field, buf.bind(py).try_readwrite()?.as_slice_mut()?, !with_step);
        }
        if with_step {
            self.inner.write_final_obs(self.final_obs.bind(py).try_readwrite()?.as_slice_mut()?);
            self.inner.write_step(
                self.reward.bind(py).try_readwrite()?.as_slice_mut()?,
                self.terminated.bind(py).try_readwrite()?.as_slice_mut()?,
                self.truncated.bind(py).try_readwrite()?.as_slice_mut()?,
            );
        }
        Ok(())
    }

    /// `actions` copied, in index (row-major) order whatever their memory layout, after checking
    /// that they are a float32 array of shape (num_envs, 8).
    fn read_actions(&self, actions: &Bound<'_, PyAny>) -> PyResult<Vec<f32>> {
        let want = [self.inner.num_envs(), NUM_JOINTS];
        match actions.cast::<PyArray2<f32>>() {
            Ok(a) if a.shape() == want => Ok(a.try_readonly()?.as_array().iter().copied().collect()),
            _ => {
                let got = match actions.cast::<numpy::PyUntypedArray>() {
                    Ok(a) => format!("a {} array of shape {}", a.dtype(), a.getattr("shape")?),
                    Err(_) => format!("a {}", actions.get_type().name()?),
                };
                Err(shape_error(format!("actions: expected a float32 array of shape ({}, {NUM_JOINTS}), got {got}", want[0])))
            }
        }
    }
}

#[pymethods]
impl PyBatchEnv {
    /// Builds `num_envs` environments of preset `preset` with `overrides` (a JSON object). They are
    /// environments `first_env ..` of a batch seeded from `seed` (environment `j` here is seeded
    /// with `env_seed(seed, first_env + j)`), so a batch split into parts steps the same episodes.
    #[new]
    #[pyo3(signature = (preset, num_envs, seed, overrides = "{}", first_env = 0))]
    fn new(py: Python<'_>, preset: &str, num_envs: &Bound<'_, PyAny>, seed: &Bound<'_, PyAny>, overrides: &str, first_env: usize) -> PyResult<Self> {
        let num_envs = whole_number(num_envs, "num_envs").map_err(ConfigError::new_err)? as usize;
        let seed = whole_number(seed, "seed").map_err(ConfigError::new_err)?;
        let cfg = EnvConfig::resolve(preset, overrides).map_err(to_pyerr)?;
        let inner = py.detach(|| BatchEnv::with_first_index(cfg, num_envs, seed, first_env)).map_err(to_pyerr)?;
        let info = inner
            .info_fields()
            .into_iter()
            .map(|field| {
                let full: Vec<usize> = std::iter::once(num_envs).chain(field.shape.iter().copied()).collect();
                (field, PyArrayDyn::<f32>::zeros(py, IxDyn(&full), false).unbind())
            })
            .collect();
        let env = Self {
            inner,
            obs: PyArray2::zeros(py, [num_envs, OBS_DIM], false).unbind(),
            final_obs: PyArray2::zeros(py, [num_envs, OBS_DIM], false).unbind(),
            reward: PyArray1::zeros(py, num_envs, false).unbind(),
            terminated: PyArray1::zeros(py, num_envs, false).unbind(),
            truncated: PyArray1::zeros(py, num_envs, false).unbind(),
            info,
        };
        env.write_outputs(py, false)?;
        Ok(env)
    }

    /// Resets every environment (reseeding from `seed` if given) and refreshes the buffers.
    #[pyo3(signature = (seed = None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = seed.map(|s| whole_number(s, "seed")).transpose().map_err(ConfigError::new_err)?;
        let inner = &mut self.inner;
        py.detach(|| inner.reset(seed)).map_err(to_pyerr)?;
        self.write_outputs(py, false)
    }

    /// Steps all environments with `actions` (float32, shape (num_envs, 8), any memory layout),
    /// GIL released. The actions are copied first, so they may be a view of this batch's own arrays.
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let a = self.read_actions(actions)?;
        let inner = &mut self.inner;
        py.detach(|| inner.step(&a)).map_err(to_pyerr)?;
        self.write_outputs(py, true)
    }

    /// Closes the batch; later calls raise `SimulationError`.
    fn close(&mut self) {
        self.inner.close();
    }

    /// Observations (num_envs, obs_dim); the same array is rewritten by every step.
    #[getter]
    fn obs(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.obs.clone_ref(py)
    }

    /// Final observations of the episodes the last step ended (rows of other envs are stale).
    #[getter]
    fn final_obs(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.final_obs.clone_ref(py)
    }

    /// Rewards of the last step.
    #[getter]
    fn reward(&self, py: Python<'_>) -> Py<PyArray1<f32>> {
        self.reward.clone_ref(py)
    }

    /// Terminated (fell) flags of the last step.
    #[getter]
    fn terminated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.terminated.clone_ref(py)
    }

    /// Truncated (time limit) flags of the last step.
    #[getter]
    fn truncated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.truncated.clone_ref(py)
    }

    /// Info arrays by name, each (num_envs, ...); for an env reset by the last step they describe its final step.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (field, buf) in &self.info {
            d.set_item(field.name, buf.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Names of the info fields that hold 0/1 flags.
    #[getter]
    fn flag_fields(&self) -> Vec<&'static str> {
        self.inner.info_fields().into_iter().filter(InfoField::is_flag).map(|f| f.name).collect()
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// Threads stepping the batch.
    #[getter]
    fn num_threads(&self) -> usize {
        self.inner.num_threads()
    }

    /// Per-joint lower and upper action bounds.
    #[getter]
    fn action_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let (lo, hi) = self.inner.action_bounds();
        (lo.to_vec(), hi.to_vec())
    }

    /// The resolved configuration as TOML.
    #[getter]
    fn config_toml(&self) -> String {
        self.inner.config().to_toml()
    }

    /// Control steps per episode.
    #[getter]
    fn episode_steps(&self) -> usize {
        self.inner.env(0).episode_steps()
    }

    /// World poses of environment `i`'s links, (links, 7): position (m) then quaternion (x, y, z, w).
    fn link_poses<'py>(&self, py: Python<'py>, i: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let i = whole_number(i, "environment index").map_err(shape_error)? as usize;
        if i >= self.inner.num_envs() {
            return Err(shape_error(format!("environment index {i} out of range 0..{}", self.inner.num_envs())));
        }
        let rows: Vec<Vec<f64>> = self.inner.env(i).link_poses().iter().map(|p| {
            let q = p.rotation.quaternion();
            vec![p.translation.x, p.translation.y, p.translation.z, q.i, q.j, q.k, q.w]
        }).collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }
}

/// Model facts of a preset: total mass, DoF, joint names and limits, link names and masses, both
/// URDFs as text, and the human links in the order of the `human_link_pos`/`human_link_quat` info.
#[pyfunction]
#[pyo3(signature = (preset, overrides = "{}"))]
fn model_info<'py>(py: Python<'py>, preset: &str, overrides: &str) -> PyResult<Bound<'py, PyDict>> {
    let cfg = EnvConfig::resolve(preset, overrides).map_err(to_pyerr)?;
    let m = load_model(&cfg).map_err(to_pyerr)?;
    let human = if cfg.human.enabled { Some(HumanModel::load(&cfg.human).map_err(to_pyerr)?) } else { None };
    let d = PyDict::new(py);
    d.set_item("total_mass", m.total_mass() + human.as_ref().map_or(0.0, |h| h.total_mass()))?;
    d.set_item("exo_mass", m.total_mass())?;
    d.set_item("dof", m.dof())?;
    d.set_item("joint_names", JOINTS.to_vec())?;
    d.set_item("joint_limits", m.joint_limits().to_vec())?;
    d.set_item("effort_limits", m.effort_limits().to_vec())?;
    let masses = PyDict::new(py);
    for l in m.links.iter().chain(human.iter().flat_map(|h| h.links.iter())) {
        masses.set_item(&l.name, l.mass)?;
    }
    d.set_item("body_masses", masses)?;
    d.set_item("link_names", m.links.iter().map(|l| l.name.clone()).collect::<Vec<_>>())?;
    d.set_item("obs_dim", OBS_DIM)?;
    d.set_item("action_dim", NUM_JOINTS)?;
    d.set_item("urdf", exo_core::model::EXO_URDF)?;
    d.set_item("human_urdf", exo_core::human::HUMAN_URDF)?;
    d.set_item("human_link_names", HUMAN_LINKS.to_vec())?;
    Ok(d)
}

/// One recorded field of an episode: its values, `width` per step, in index order.
struct Column {
    values: Vec<f64>,
    width: usize,
}

impl Column {
    /// The values of step `k`.
    fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }
}

/// `episode[name]` (any real or bool dtype) as f64, after checking that its shape is
/// (`steps`, *the field's shape in a step of a model of `links` links*).
fn column(episode: &Bound<'_, PyDict>, name: &str, steps: Option<usize>, links: usize) -> PyResult<Column> {
    let shape = record::step_shape(name, links).ok_or_else(|| shape_error(format!("episode: `{name}` is no recorded field")))?;
    let value = episode.get_item(name)?.ok_or_else(|| shape_error(format!("episode: no `{name}` array")))?;
    let a = value
        .extract::<PyArrayLikeDyn<'_, f64, AllowTypeChange>>()
        .map_err(|e| shape_error(format!("episode `{name}`: expected an array of real numbers ({e})")))?;
    let got = a.shape();
    if got.len() != 1 + shape.len() || got[1..] != shape[..] || steps.is_some_and(|s| got[0] != s) {
        let rows = steps.map_or("steps".to_string(), |s| s.to_string());
        let want: Vec<String> = std::iter::once(rows).chain(shape.iter().map(|d| d.to_string())).collect();
        let got: Vec<String> = got.iter().map(|d| d.to_string()).collect();
        return Err(shape_error(format!("episode `{name}`: expected shape {}, got {}", tuple(&want), tuple(&got))));
    }
    Ok(Column { values: a.as_array().iter().copied().collect(), width: shape.iter().product() })
}

/// `dims` as Python writes a shape tuple.
fn tuple(dims: &[String]) -> String {
    if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) }
}

/// Writes one environment's episode to the MCAP file `path` for Foxglove (atomically; the
/// messages with the GIL released): `episode` maps the fields of a recorded step (`time`,
/// `reward`, `action`, `link_poses` and the info fields the recording shows) to arrays
/// (steps, ...), as `Rollout.env0` holds them; `preset` with `overrides` gives the models;
/// `metadata` (name -> text) becomes the file's `exorl.evaluation` record.
#[pyfunction]
fn write_mcap(py: Python<'_>, path: PathBuf, preset: &str, overrides: &str, episode: &Bound<'_, PyDict>, metadata: BTreeMap<String, String>) -> PyResult<()> {
    let cfg = EnvConfig::resolve(preset, overrides).map_err(to_pyerr)?;
    let mut rec = Recorder::create(&path, &cfg, &metadata).map_err(to_pyerr)?;
    let links = rec.links();
    let time = column(episode, "time", None, links)?;
    let steps = time.values.len();
    let f = |name| column(episode, name, Some(steps), links);
    let (reward, action, joint_pos, joint_vel, ref_pos, target, torque) =
        (f("reward")?, f("action")?, f("joint_pos")?, f("joint_vel")?, f("ref_pos")?, f("target")?, f("torque")?);
    let (sensor_forces, cop, cop_world, cop_loaded, cop_in_region, com) =
        (f("sensor_forces")?, f("cop")?, f("cop_world")?, f("cop_loaded")?, f("cop_in_region")?, f("com")?);
    let (reward_terms, perturbation_forces, strap_forces, human_link_pos, human_link_quat, link_poses) =
        (f("reward_terms")?, f("perturbation_forces")?, f("strap_forces")?, f("human_link_pos")?, f("human_link_quat")?, f("link_poses")?);
    py.detach(move || {
        for k in 0..steps {
            rec.write_step(&Step {
                time: time.values[k],
                reward: reward.values[k],
                action: action.row(k),
                joint_pos: joint_pos.row(k),
                joint_vel: joint_vel.row(k),
                ref_pos: ref_pos.row(k),
                target: target.row(k),
                torque: torque.row(k),
                sensor_forces: sensor_forces.row(k),
                cop: cop.row(k),
                cop_world: cop_world.row(k),
                cop_loaded: cop_loaded.row(k),
                cop_in_region: cop_in_region.row(k),
                com: com.row(k),
                reward_terms: reward_terms.row(k),
                perturbation_forces: perturbation_forces.row(k),
                strap_forces: strap_forces.row(k),
                human_link_pos: human_link_pos.row(k),
                human_link_quat: human_link_quat.row(k),
                link_poses: link_poses.row(k),
            })?;
        }
        rec.finish()
    })
    .map_err(to_pyerr)?;
    Ok(())
}

/// The info fields of `preset`'s env: name, shape (per env), unit, frame, cadence ("step" or
/// "episode") and what the values are, in the order of the env's `info`.
#[pyfunction]
#[pyo3(signature = (preset = "case1", overrides = "{}"))]
fn info_table<'py>(py: Python<'py>, preset: &str, overrides: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let cfg = EnvConfig::resolve(preset, overrides).map_err(to_pyerr)?;
    let links = load_model(&cfg).map_err(to_pyerr)?.links.len();
    info_fields(links).iter().map(|f| {
        let d = PyDict::new(py);
        let cadence = if f.cadence == Cadence::Step { "step" } else { "episode" };
        for (k, v) in [("name", f.name), ("unit", f.unit), ("frame", f.frame), ("cadence", cadence), ("doc", f.doc)] {
            d.set_item(k, v)?;
        }
        d.set_item("shape", f.shape.clone())?;
        Ok(d)
    }).collect()
}

/// The observation's blocks: name, start, stop, values per frame, frames and what they hold.
fn obs_layout(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    OBS_LAYOUT.iter().map(|b| {
        let d = PyDict::new(py);
        d.set_item("name", b.name)?;
        d.set_item("start", b.start)?;
        d.set_item("stop", b.stop())?;
        d.set_item("per_frame", b.per_frame)?;
        d.set_item("frames", b.frames)?;
        d.set_item("doc", b.doc)?;
        Ok(d)
    }).collect()
}

/// The presets file (TOML text) every number comes from.
#[pyfunction]
fn presets_toml() -> &'static str {
    PRESETS_TOML
}

/// The resolved configuration of `preset` with `overrides`, as TOML.
#[pyfunction]
#[pyo3(signature = (preset, overrides = "{}"))]
fn resolve_config(preset: &str, overrides: &str) -> PyResult<String> {
    Ok(EnvConfig::resolve(preset, overrides).map_err(to_pyerr)?.to_toml())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyBatchEnv>()?;
    m.add_function(wrap_pyfunction!(model_info, m)?)?;
    m.add_function(wrap_pyfunction!(presets_toml, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_config, m)?)?;
    m.add_function(wrap_pyfunction!(info_table, m)?)?;
    m.add_function(wrap_pyfunction!(write_mcap, m)?)?;
    errors::register(m)?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("FALL_REASONS", FallReason::NAMES.to_vec())?;
    let (index, sign) = observation_mirror();
    m.add("OBS_MIRROR_INDEX", index.to_vec())?;
    m.add("OBS_MIRROR_SIGN", sign.to_vec())?;
    m.add("MIRRORED_JOINT", MIRRORED_JOINT.to_vec())?;
    m.add("OBS_LAYOUT", obs_layout(m.py())?)?;
    m.add("ACTION_DIM", NUM_JOINTS)?;
    m.add("JOINTS", JOINTS.to_vec())?;
    m.add("REWARD_TERMS", REWARD_TERMS.to_vec())?;
    m.add("FORCE_BODIES", FORCE_BODIES.to_vec())?;
    m.add("FOOT_SIDES", FOOT_SIDES.to_vec())?;
    m.add("FOOT_LINKS", FEET.to_vec())?;
    m.add("HUMAN_LINKS", HUMAN_LINKS.to_vec())?;
    let topics = PyDict::new(m.py());
    for (topic, schema) in record::TOPICS {
        topics.set_item(topic, schema)?;
    }
    m.add("MCAP_TOPICS", topics)?;
    m.add("MCAP_ONCE", record::ONCE.to_vec())?;
    Ok(())
}
