//! Forward kinematics of a [`Model`] in double precision (nalgebra), independent of the simulator:
//! link poses and the whole-body centre of mass for a given root pose and joint angles.

use crate::model::{JointKind, Model, Origin};
use crate::names::NUM_JOINTS;
use rapier3d::na::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// The rigid transform of a URDF origin.
pub fn origin_iso(o: &Origin) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
        UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
    )
}

/// World pose of every link (in [`Model::links`] order) with the root at `root` and the actuated
/// joints at `q` (rad, [`crate::names::JOINTS`] order); other revolute joints stay at zero.
pub fn link_poses(model: &Model, root: &Isometry3<f64>, q: &[f64; NUM_JOINTS]) -> Vec<Isometry3<f64>> {
    let mut poses = vec![Isometry3::identity(); model.links.len()];
    poses[0] = *root;
    for (ji, j) in model.joints.iter().enumerate() {
        let angle = match j.kind {
            JointKind::Revolute => model.actuated.iter().position(|&a| a == ji).map_or(0.0, |k| q[k]),
            JointKind::Fixed | JointKind::Spherical => 0.0,
        };
        let axis = Unit::new_normalize(Vector3::new(j.axis[0], j.axis[1], j.axis[2]));
        poses[j.child] = poses[j.parent] * origin_iso(&j.origin) * UnitQuaternion::from_axis_angle(&axis, angle);
    }
    poses
}

/// Whole-body centre of mass for the given link poses, world frame, m.
pub fn centre_of_mass(model: &Model, poses: &[Isometry3<f64>]) -> Vector3<f64> {
    let mut sum = Vector3::zeros();
    for (l, p) in model.links.iter().zip(poses) {
        sum += l.mass * (p * Point3::new(l.com[0], l.com[1], l.com[2])).coords;
    }
    sum / model.total_mass()
}

/// The root pose that puts both soles flat on the ground (z = 0) with the feet's centres
/// symmetric about the world origin, for joint angles `q` and pelvis pitch implied by them.
///
/// The root orientation is chosen so that the left foot is level (for a symmetric pose both are).
pub fn grounded_root(model: &Model, q: &[f64; NUM_JOINTS]) -> Isometry3<f64> {
    let poses = link_poses(model, &Isometry3::identity(), q);
    let foot = &poses[model.feet[0]];
    // Rotate the whole body so that the left foot becomes level, then translate it to the ground.
    let level = foot.rotation.inverse();
    let rotated: Vec<Isometry3<f64>> = poses.iter().map(|p| Isometry3::from_parts(Translation3::identity(), level) * p).collect();
    let mut centre = Vector3::zeros();
    for f in 0..2 {
        let c = model.foot_centre(f);
        centre += (rotated[model.feet[f]] * Point3::new(c[0], c[1], c[2])).coords / 2.0;
    }
    Isometry3::from_parts(Translation3::new(-centre.x, -centre.y, -centre.z), level)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_model;

    #[test]
    fn standing_pose_geometry() {
        let m = test_model();
        let root = grounded_root(&m, &[0.0; NUM_JOINTS]);
        // Hip height: thigh 0.42 + shank 0.42 + ankle-to-sole 0.09.
        assert!((root.translation.z - 0.93).abs() < 1e-9, "{}", root.translation.z);
        let poses = link_poses(&m, &root, &[0.0; NUM_JOINTS]);
        let com = centre_of_mass(&m, &poses);
        assert!(com.x.abs() < 0.02 && com.y.abs() < 1e-9, "{com:?}");
    }

    #[test]
    fn positive_knee_is_flexion() {
        let m = test_model();
        let mut q = [0.0; NUM_JOINTS];
        q[1] = 0.5;
        let poses = link_poses(&m, &Isometry3::identity(), &q);
        // A flexed knee moves the left foot backwards (-x).
        assert!(poses[m.feet[0]].translation.x < -0.1);
    }
}
