//! Dynamics randomization: the six parameters of the paper's table, drawn uniformly per episode.

use crate::config::Ranges;
use crate::names::NUM_JOINTS;
use rand::Rng;

/// The values drawn for one episode. Nominal values (all scales 1, no latency) without randomization.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Friction coefficient scale.
    pub friction: f64,
    /// Per-link mass scale.
    pub mass: Vec<f64>,
    /// Per-joint motor strength (torque-limit) scale.
    pub strength: [f64; NUM_JOINTS],
    /// Observation latency, s.
    pub latency: f64,
    /// Per-link inertia scale.
    pub inertia: Vec<f64>,
    /// Per-link centre-of-mass offset scale.
    pub com: Vec<f64>,
    /// Scale of the human's masses (used only where the config randomizes them).
    pub human_mass: f64,
}

impl Sample {
    /// The nominal dynamics for `links` links.
    pub fn nominal(links: usize) -> Self {
        Self { friction: 1.0, mass: vec![1.0; links], strength: [1.0; NUM_JOINTS], latency: 0.0, inertia: vec![1.0; links], com: vec![1.0; links], human_mass: 1.0 }
    }

    /// Draws every parameter independently and uniformly from `ranges` (per link / per joint
    /// where the parameter has one value per link or joint).
    pub fn draw(ranges: &Ranges, links: usize, rng: &mut impl Rng) -> Self {
        let mut u = |r: [f64; 2]| if r[1] > r[0] { rng.random_range(r[0]..=r[1]) } else { r[0] };
        let friction = u(ranges.friction);
        let mass = (0..links).map(|_| u(ranges.mass)).collect();
        let strength = std::array::from_fn(|_| u(ranges.strength));
        let latency = u(ranges.latency);
        let inertia = (0..links).map(|_| u(ranges.inertia)).collect();
        let com = (0..links).map(|_| u(ranges.com)).collect();
        let human_mass = u(ranges.mass);
        Self { friction, mass, strength, latency, inertia, com, human_mass }
    }
}
