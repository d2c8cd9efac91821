//! The paper's seven reward terms and a foot-slip term of ours (weight 0 in the presets), one
//! function each, `exp(-sigma * squared error)`, weighted by the scales of [`RewardConfig`].
//! Terms are reported in [`crate::names::REWARD_TERMS`] order.

use crate::config::{RewardConfig, StableRegion};
use crate::names::{NUM_JOINTS, NUM_REWARD_TERMS};
use rapier3d::na::{Isometry3, Vector3};

/// The squared errors each term is computed from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Errors {
    /// Sum over joints of (q̂ - q)², rad².
    pub pose: f64,
    /// Sum over joints of (q̂̇ - q̇)², (rad/s)².
    pub velocity: f64,
    /// Sum over feet of |x̂ - x|², feet in the pelvis frame, m².
    pub end_effector: f64,
    /// |x̂_root - x_root|², m².
    pub root_pos: f64,
    /// Squared rotation angle between the pelvis and its reference, rad².
    pub root_rot: f64,
    /// |ĉom - com|², m².
    pub com: f64,
    /// Sum over joints of τ², (N·m)².
    pub torque: f64,
    /// Sum over feet of the sole centre's horizontal speed² over the control step, (m/s)².
    pub slip: f64,
}

/// Sum of squared differences.
pub fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Pose term.
pub fn reward_p(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_p * e.pose).exp()
}

/// Velocity term.
pub fn reward_v(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_v * e.velocity).exp()
}

/// End-effector term.
pub fn reward_e(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_e * e.end_effector).exp()
}

/// Root position and rotation term.
pub fn reward_root(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_root_pos * e.root_pos - c.sigma_root_rot * e.root_rot).exp()
}

/// Centre-of-mass term.
pub fn reward_com(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_com * e.com).exp()
}

/// CoP term: per foot 0 outside S, else `exp(-sigma_cop |c - centre(S)|²)`; the mean of both feet.
/// `cops` are offsets `(lateral, forward)` from each foot's centre, m; unloaded feet score 0.
pub fn reward_cop(c: &RewardConfig, region: &StableRegion, cops: &[[f64; 2]; 2], loaded: &[bool; 2]) -> f64 {
    let per_foot = |f: usize| {
        let [lat, fwd] = cops[f];
        if loaded[f] && region.contains(lat, fwd) {
            (-c.sigma_cop * (lat * lat + fwd * fwd)).exp()
        } else {
            0.0
        }
    };
    0.5 * (per_foot(0) + per_foot(1))
}

/// Torque term.
pub fn reward_torque(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_torque * e.torque).exp()
}

/// Foot-slip term: 1 while the feet hold their place on the ground.
pub fn reward_slip(c: &RewardConfig, e: &Errors) -> f64 {
    (-c.sigma_slip * e.slip).exp()
}

/// All terms, unweighted, in [`crate::names::REWARD_TERMS`] order.
pub fn terms(c: &RewardConfig, region: &StableRegion, e: &Errors, cops: &[[f64; 2]; 2], loaded: &[bool; 2]) -> [f64; NUM_REWARD_TERMS] {
    [
        reward_p(c, e),
        reward_v(c, e),
        reward_e(c, e),
        reward_root(c, e),
        reward_com(c, e),
        reward_cop(c, region, cops, loaded),
        reward_torque(c, e),
        reward_slip(c, e),
    ]
}

/// The weighted sum `r = sum w_i r_i`.
pub fn total(c: &RewardConfig, terms: &[f64; NUM_REWARD_TERMS]) -> f64 {
    let w = [c.w_p, c.w_v, c.w_e, c.w_root, c.w_com, c.w_cop, c.w_torque, c.w_slip];
    w.iter().zip(terms).map(|(w, r)| w * r).sum()
}

/// Root errors between a pelvis pose and its reference: (position², rotation angle²).
pub fn root_errors(actual: &Isometry3<f64>, reference: &Isometry3<f64>) -> (f64, f64) {
    let dp = (actual.translation.vector - reference.translation.vector).norm_squared();
    let angle = actual.rotation.angle_to(&reference.rotation);
    (dp, angle * angle)
}

/// Foot positions in the pelvis frame for the end-effector term.
pub fn feet_in_pelvis(pelvis: &Isometry3<f64>, feet_world: &[Vector3<f64>; 2]) -> [Vector3<f64>; 2] {
    feet_world.map(|p| pelvis.inverse_transform_vector(&(p - pelvis.translation.vector)))
}

/// The slip error: both feet's horizontal speed² between sole centres `before` and `after` one
/// control step of `dt` seconds, (m/s)².
pub fn slip_error(before: &[Vector3<f64>; 2], after: &[Vector3<f64>; 2], dt: f64) -> f64 {
    before.iter().zip(after).map(|(p0, p)| ((p.xy() - p0.xy()) / dt).norm_squared()).sum()
}

/// Convenience for the torque error.
pub fn torque_error(tau: &[f64; NUM_JOINTS]) -> f64 {
    tau.iter().map(|t| t * t).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EnvConfig;

    #[test]
    fn hand_computed_terms() {
        let cfg = EnvConfig::resolve("case1", "").unwrap();
        let (c, s) = (&cfg.reward, &cfg.stable_region);
        let mut c = c.clone();
        c.w_slip = 0.3;
        let c = &c;
        let e = Errors { pose: 0.1, velocity: 2.0, end_effector: 0.001, root_pos: 0.002, root_rot: 0.01, com: 0.0005, torque: 5000.0, slip: 0.0004 };
        let cops = [[0.01, -0.02], [0.05, 0.0]]; // the right foot is 5 cm lateral: outside S (3.5 cm)
        let t = terms(c, s, &e, &cops, &[true, true]);
        let want = [
            (-2.0f64 * 0.1).exp(),
            (-0.1f64 * 2.0).exp(),
            (-40.0f64 * 0.001).exp(),
            (-10.0f64 * 0.002 - 2.0 * 0.01).exp(),
            (-40.0f64 * 0.0005).exp(),
            0.5 * (-200.0f64 * (0.0001 + 0.0004)).exp(),
            (-2.0e-5f64 * 5000.0).exp(),
            (-1000.0f64 * 0.0004).exp(),
        ];
        for k in 0..NUM_REWARD_TERMS {
            assert!((t[k] - want[k]).abs() < 1e-12, "term {k}: {} vs {}", t[k], want[k]);
        }
        let w = [0.8, 0.1, 0.7, 0.7, 0.4, 0.8, 0.1, 0.3];
        let r: f64 = w.iter().zip(&want).map(|(a, b)| a * b).sum();
        assert!((total(c, &t) - r).abs() < 1e-12);
    }

    #[test]
    fn unloaded_foot_earns_no_cop_reward() {
        let cfg = EnvConfig::resolve("case1", "").unwrap();
        let r = reward_cop(&cfg.reward, &cfg.stable_region, &[[0.0, 0.0], [0.0, 0.0]], &[true, false]);
        assert!((r - 0.5).abs() < 1e-12);
    }
}
