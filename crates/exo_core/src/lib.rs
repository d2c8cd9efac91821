//! exo_core: simulation of a lower-extremity exoskeleton squatting, for reinforcement learning.
//!
//! A URDF model ([`model`]) becomes a Rapier multibody world ([`world`]) driven by the paper's
//! PD law ([`control`]); four force sensors per foot, on rigid or elastic contacts ([`contact`]), give the centre of
//! pressure ([`cop`]).
#![warn(missing_docs)]

pub mod control;
mod coupling;
pub mod batch;
pub mod config;
pub mod contact;
pub mod cop;
pub mod env;
pub mod error;
pub mod model;
pub mod names;
pub mod perturb;
pub mod randomize;
pub mod reward;

pub use error::{ExoError, Result};
pub use model::Model;
pub mod human;
pub mod kinematics;
pub mod motion;
pub mod world;

#[cfg(test)]
pub(crate) fn test_model() -> Model {
    Model::bundled_exo().expect("urdf/exo.urdf loads")
}
