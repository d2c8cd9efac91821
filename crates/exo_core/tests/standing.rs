//! Standing under PD: the sensors carry the weight, the CoP sits under the CoM, nothing drifts.

use exo_core::kinematics::grounded_root;
use exo_core::names::NUM_JOINTS;
use exo_core::world::{ExoWorld, WorldParams};
use exo_core::Model;
use std::sync::Arc;

fn standing_world(params: &WorldParams) -> ExoWorld {
    let model = Arc::new(Model::bundled_exo().unwrap());
    let q = [0.0; NUM_JOINTS];
    let root = grounded_root(&model, &q);
    ExoWorld::new(model, params, &root, &q).unwrap()
}

#[test]
fn standing_two_seconds_balances_weight_and_cop() {
    let mut w = standing_world(&WorldParams::default());
    let q = [0.0; NUM_JOINTS];
    let z0 = w.link_pose(0).translation.z;
    let steps = 1800;
    let (mut fz_sum, mut n, mut max_cop_err, mut max_drift) = (0.0, 0, 0.0f64, 0.0f64);
    for t in 0..steps {
        w.step(&q);
        max_drift = max_drift.max((w.link_pose(0).translation.z - z0).abs());
        if t < 900 {
            continue; // let the contacts settle for 1 s
        }
        let forces = w.sensor_forces();
        let fz: f64 = forces.iter().flatten().map(|f| f[2]).sum();
        fz_sum += fz;
        n += 1;
        // Force-weighted CoP of both feet in the world vs CoM projection.
        let cops = w.cops();
        let (mut cx, mut cy, mut ftot) = (0.0, 0.0, 0.0);
        for (f, c) in cops.iter().enumerate() {
            assert!(c.loaded, "foot {f} unloaded while standing");
            let foot = w.link_pose(w.model().feet[f]);
            let p = foot * rapier3d::na::Point3::from(c.point);
            cx += p.x * c.normal_force;
            cy += p.y * c.normal_force;
            ftot += c.normal_force;
            let centre = w.model().foot_centre(f);
            assert!((c.point[1] - centre[1]).abs() < 0.035 && (c.point[0] - centre[0]).abs() < 0.055, "CoP {f} outside S: {:?}", c.point);
        }
        let com = w.centre_of_mass();
        max_cop_err = max_cop_err.max(((cx / ftot - com.x).powi(2) + (cy / ftot - com.y).powi(2)).sqrt());
    }
    let weight = w.total_mass() * 9.81;
    let rel = (fz_sum / n as f64 / weight - 1.0).abs();
    println!("standing: |F/mg - 1| = {rel:.4}, max |CoP - CoM| = {:.2} mm, pelvis drift {:.2} mm", max_cop_err * 1e3, max_drift * 1e3);
    assert!(rel < 0.01, "vertical sensor force off weight by {rel}");
    assert!(max_cop_err < 0.003, "CoP off CoM projection by {max_cop_err} m");
    assert!(max_drift < 0.002, "pelvis drifted {max_drift} m");
}

#[test]
fn zero_torque_collapses() {
    let mut params = WorldParams::default();
    params.strength = [0.0; NUM_JOINTS];
    let mut w = standing_world(&params);
    let z0 = w.link_pose(0).translation.z;
    for _ in 0..900 {
        w.step(&[0.0; NUM_JOINTS]);
    }
    let drop = z0 - w.link_pose(0).translation.z;
    assert!(drop > 0.15, "limp exoskeleton only dropped {drop} m");
}
