//! Random perturbation forces (Case 2) on the hip (pelvis), femurs (thighs) and tibias (shanks),
//! varying in time.
//!
//! Every `resample_s` seconds each body draws a new target force, held for the first `pulse_s`
//! seconds of the interval and zero for the rest (`pulse_s = resample_s`: always on): the hip a
//! magnitude in (0, scale·hip_max) N within `hip_cone_deg` of the downward vertical (an upward
//! 350 N force would lift the 20.4 kg exoskeleton off the ground, so "vertical" is read as pressing
//! down), femurs and tibias a magnitude in (0, scale·limb_max) N in a uniformly random direction.
//! The applied force follows the target through a first-order lag of time constant `smoothing_s`.
//!
//! Two schedules are preset: `case2`, sharp pushes at the paper's full magnitudes (25 ms every
//! 0.5 s, rising and falling in 20 ms), and `case2_smooth`, the authors' schedule (targets every
//! 0.3 s, always on, through a moving average). Why pushes, why 25 ms and what the smooth schedule
//! amounts to: docs/physics.md ("The model in brief") and docs/research/2026-12-16-case2-push-length.md.

use crate::names::NUM_FORCE_BODIES;
use crate::config::PerturbationConfig;
use rand::Rng;
use rapier3d::na::Vector3;


/// Perturbation state of one environment.
#[derive(Clone, Debug)]
pub struct Perturbation {
    cfg: PerturbationConfig,
    /// Forces applied now, N, world frame.
    pub forces: [Vector3<f64>; NUM_FORCE_BODIES],
    targets: [Vector3<f64>; NUM_FORCE_BODIES],
    since_resample: f64,
}

fn unit_sphere(rng: &mut impl Rng) -> Vector3<f64> {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

impl Perturbation {
    /// Starts with zero force; the first targets are drawn on the first step.
    pub fn new(cfg: &PerturbationConfig) -> Self {
        Self { cfg: cfg.clone(), forces: [Vector3::zeros(); NUM_FORCE_BODIES], targets: [Vector3::zeros(); NUM_FORCE_BODIES], since_resample: f64::INFINITY }
    }

    /// Whether any force can be non-zero.
    pub fn active(&self) -> bool {
        self.cfg.scale > 0.0
    }

    fn draw(&mut self, rng: &mut impl Rng) {
        let s = self.cfg.scale;
        let cone = self.cfg.hip_cone_deg.to_radians();
        // Uniform direction within the cone around -z (the cone is convex, so the smoothed force stays in it).
        let cos_t = rng.random_range(cone.cos()..=1.0);
        let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let sin_t = (1.0 - cos_t * cos_t).sqrt();
        let dir = Vector3::new(sin_t * phi.cos(), sin_t * phi.sin(), -cos_t);
        self.targets[0] = dir * rng.random_range(0.0..=s * self.cfg.hip_max);
        for k in 1..NUM_FORCE_BODIES {
            self.targets[k] = unit_sphere(rng) * rng.random_range(0.0..=s * self.cfg.limb_max);
        }
    }

    /// Advances by `dt` seconds and returns the forces to apply during the step.
    pub fn step(&mut self, dt: f64, rng: &mut impl Rng) -> &[Vector3<f64>; NUM_FORCE_BODIES] {
        if !self.active() {
            return &self.forces;
        }
        if self.since_resample >= self.cfg.resample_s {
            self.draw(rng);
            self.since_resample = 0.0;
        }
        if self.since_resample >= self.cfg.pulse_s {
            self.targets = [Vector3::zeros(); NUM_FORCE_BODIES];
        }
        self.since_resample += dt;
        let a = if self.cfg.smoothing_s > 0.0 { 1.0 - (-dt / self.cfg.smoothing_s).exp() } else { 1.0 };
        for k in 0..NUM_FORCE_BODIES {
            self.forces[k] += (self.targets[k] - self.forces[k]) * a;
        }
        &self.forces
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EnvConfig;
    use rand::SeedableRng;

    #[test]
    fn magnitudes_and_hip_cone_respect_the_paper() {
        let mut cfg = EnvConfig::resolve("case2", "").unwrap().perturbation;
        cfg.scale = 1.75;
        cfg.pulse_s = cfg.resample_s;
        cfg.smoothing_s = 0.0;
        let mut p = Perturbation::new(&cfg);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (mut hip_max, mut limb_max, mut cone_max) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..900 * 60 {
            let f = *p.step(1.0 / 900.0, &mut rng);
            hip_max = hip_max.max(f[0].norm());
            if f[0].norm() > 1.0 {
                cone_max = cone_max.max((-f[0].z / f[0].norm()).acos().to_degrees());
            }
            limb_max = limb_max.max(f[1..].iter().map(|v| v.norm()).fold(0.0, f64::max));
        }
        assert!(hip_max <= 350.0 + 1e-9 && hip_max > 250.0, "hip peak {hip_max}");
        assert!(limb_max <= 175.0 + 1e-9 && limb_max > 120.0, "limb peak {limb_max}");
        assert!(cone_max <= 20.0 + 1e-6, "hip force {cone_max} deg off vertical");
    }

    #[test]
    fn smoothed_forces_have_the_first_order_lag_statistics() {
        // Targets held for T = 0.3 s through a lag of tau: at the resampling instants the force is
        // an AR(1) sequence with a = exp(-T / tau), so its mean is the targets' mean and its
        // variance (1 - a) / (1 + a) times theirs.
        let cfg = EnvConfig::resolve("case2_smooth", "").unwrap().perturbation;
        assert_eq!(cfg.pulse_s, cfg.resample_s);
        let a = (-cfg.resample_s / cfg.smoothing_s).exp();
        let mut p = Perturbation::new(&cfg);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let dt = 1.0 / 900.0;
        let per_draw = (cfg.resample_s / dt).round() as usize; // steps between resampling instants
        let (mut n, mut hip_down, mut limb_sq) = (0usize, 0.0, 0.0);
        for k in 0..(4000.0 / dt) as usize {
            let f = *p.step(dt, &mut rng);
            if k as f64 * dt > 30.0 && k % per_draw == 0 {
                n += 1;
                hip_down -= f[0].z;
                limb_sq += f[1..].iter().map(|v| v.norm_squared()).sum::<f64>() / 4.0;
            }
        }
        let cone = cfg.hip_cone_deg.to_radians();
        let mean_cos = (1.0 + cone.cos()) / 2.0; // cos of an angle uniform in solid angle
        let hip_want = cfg.hip_max / 2.0 * mean_cos;
        let limb_want = ((1.0 - a) / (1.0 + a) * cfg.limb_max.powi(2) / 3.0).sqrt();
        let (hip, limb) = (hip_down / n as f64, (limb_sq / n as f64).sqrt());
        assert!((hip / hip_want - 1.0).abs() < 0.03, "hip mean {hip} N, theory {hip_want} N");
        assert!((limb / limb_want - 1.0).abs() < 0.1, "limb RMS {limb} N, theory {limb_want} N");
        assert!(limb < 0.25 * cfg.limb_max, "smoothing shrinks the limb forces: {limb} N");
    }
}
