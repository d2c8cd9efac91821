//! exo_core: simulation of a lower-extremity exoskeleton squatting, for reinforcement learning.
//!
//! A URDF model becomes a Rapier multibody world driven by the paper's PD law; four force sensors
//! per foot, on elastic pads or rigid contacts, give the centre of pressure; the env and the batch
//! turn it into a reinforcement-learning task.
#![warn(missing_docs)]

// The model: names, URDF, kinematics, reference motion.
pub mod names;
pub mod model;
pub mod kinematics;
pub mod motion;

// The physics: the Rapier world, its multibodies, control, foot contacts and CoP, the human.
pub mod world;
mod multibody;
pub mod control;
pub mod contact;
pub mod cop;
pub mod human;
mod coupling;

// The task: configuration, randomization, perturbation, reward, one env, the batch.
pub mod config;
pub mod randomize;
pub mod perturb;
pub mod reward;
pub mod env;
pub mod batch;

// The recording: an episode as an MCAP file for Foxglove.
pub mod record;

pub mod error;

pub use error::{ExoError, Result};
pub use model::Model;

#[cfg(test)]
pub(crate) fn test_model() -> Model {
    Model::bundled_exo().expect("urdf/exo.urdf loads")
}
