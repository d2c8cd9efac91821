//! Compliant foot contact: each foot sensor as an elastic pad on the ground.
//!
//! With rigid contacts the exoskeleton on both feet is statically indeterminate in the frontal
//! plane: without hip ab/adduction the pelvis and legs are one rigid frame pinned to the feet at the
//! inversion axes, so an equal and opposite pair of lateral forces at the soles (the foot squeeze)
//! is in equilibrium at any size, and the contact solver picks it. Rapier's warm-started friction
//! carries such a pair from step to step: pushes leave ~100 N locked between the feet, and an
//! inversion torque on both ankles goes into that pair instead of moving either CoP. Pads make the
//! split determinate, as the compliance of a real foot (its sensors and sole) does: a pad presses
//! back in proportion to its compression and to its shear from where it first touched, so a squeeze
//! needs the soles to shear apart and a CoP shift needs the foot to roll.
//!
//! Each pad is a spring-damper at the lowest point of its sensor sphere: normal force
//! `k_n d - c_n v_n` (d the depth below the ground plane z = 0, never pulling), and a tangential
//! spring-damper from an anchor on the ground where the pad touched down, capped at `mu` times
//! the normal force (Coulomb); while it slides the anchor is dragged along. The forces are
//! explicit at 900 Hz, so the stiffnesses must stay below what the step resolves (see the
//! `contact` section of presets.toml).

use crate::config::ContactConfig;
use rapier3d::na::Vector3;

/// The state of one pad: where it stuck to the ground, if it touches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pad {
    anchor: Option<Vector3<f64>>,
}

impl Pad {
    /// The ground's force on the pad whose lowest point is at `point` (world, m) moving at
    /// `velocity` (m/s); advances the pad's stick-slip state.
    pub fn force(&mut self, cfg: &ContactConfig, mu: f64, point: &Vector3<f64>, velocity: &Vector3<f64>) -> Vector3<f64> {
        let depth = -point.z;
        if depth <= 0.0 {
            self.anchor = None;
            return Vector3::zeros();
        }
        let normal = (cfg.normal_stiffness * depth - cfg.normal_damping * velocity.z).max(0.0);
        let on_ground = Vector3::new(point.x, point.y, 0.0);
        let anchor = *self.anchor.get_or_insert(on_ground);
        let slip_velocity = Vector3::new(velocity.x, velocity.y, 0.0);
        let mut tangent = -cfg.shear_stiffness * (on_ground - anchor) - cfg.shear_damping * slip_velocity;
        let limit = mu * normal;
        if tangent.norm() > limit {
            tangent *= limit / tangent.norm();
            // Sliding: the anchor follows so that the spring alone holds the friction limit.
            self.anchor = Some(on_ground + tangent / cfg.shear_stiffness);
        }
        Vector3::new(tangent.x, tangent.y, normal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ContactModel;

    fn cfg() -> ContactConfig {
        ContactConfig { model: ContactModel::Compliant, normal_stiffness: 2e5, normal_damping: 400.0, shear_stiffness: 2e4, shear_damping: 40.0 }
    }

    #[test]
    fn a_pad_at_rest_pushes_back_in_proportion_to_its_depth_and_never_pulls() {
        let mut pad = Pad::default();
        let f = pad.force(&cfg(), 1.0, &Vector3::new(0.3, 0.1, -0.0005), &Vector3::zeros());
        assert!((f.z - 100.0).abs() < 1e-9 && f.x == 0.0 && f.y == 0.0, "{f}");
        // Rising fast out of a shallow press: damping would pull; the pad does not.
        let f = pad.force(&cfg(), 1.0, &Vector3::new(0.3, 0.1, -0.0001), &Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(f.z, 0.0);
        assert_eq!(pad.force(&cfg(), 1.0, &Vector3::new(0.3, 0.1, 0.001), &Vector3::zeros()), Vector3::zeros());
        assert_eq!(pad, Pad::default(), "lifting off forgets the anchor");
    }

    #[test]
    fn a_sticking_pad_shears_like_a_spring_from_where_it_touched() {
        let mut pad = Pad::default();
        pad.force(&cfg(), 1.0, &Vector3::new(0.0, 0.0, -0.0005), &Vector3::zeros());
        let f = pad.force(&cfg(), 1.0, &Vector3::new(0.001, -0.002, -0.0005), &Vector3::zeros());
        assert!((f.x + 20.0).abs() < 1e-9 && (f.y - 40.0).abs() < 1e-9, "{f}");
    }

    #[test]
    fn a_sliding_pad_holds_the_friction_limit_and_drags_its_anchor() {
        let mut pad = Pad::default();
        pad.force(&cfg(), 0.8, &Vector3::new(0.0, 0.0, -0.0005), &Vector3::zeros());
        // 1 cm of shear would take 200 N; friction holds 0.8 x 100 N.
        let f = pad.force(&cfg(), 0.8, &Vector3::new(0.01, 0.0, -0.0005), &Vector3::zeros());
        assert!((f.x + 80.0).abs() < 1e-9 && f.y.abs() < 1e-12, "{f}");
        // Back 1 mm: the anchor, dragged to 4 mm behind the 1 cm point, is 3 mm behind: 60 N.
        let f = pad.force(&cfg(), 0.8, &Vector3::new(0.009, 0.0, -0.0005), &Vector3::zeros());
        assert!((f.x + 60.0).abs() < 1e-9, "{f}");
    }
}
