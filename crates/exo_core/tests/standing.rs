//! Standing under PD: the sensors carry the weight, the CoP sits under the CoM, nothing drifts.

mod common;

use common::both_contacts;
use exo_core::kinematics::grounded_root;
use exo_core::names::NUM_JOINTS;
use exo_core::world::{ExoWorld, WorldParams};
use exo_core::Model;
use rapier3d::na::{Point3, Vector3};
use std::sync::Arc;

fn standing_world(params: &WorldParams) -> ExoWorld {
    let model = Arc::new(Model::bundled_exo().unwrap());
    let q = [0.0; NUM_JOINTS];
    let root = grounded_root(&model, &q);
    ExoWorld::new(model, params, &root, &q).unwrap()
}

#[test]
fn standing_two_seconds_balances_weight_and_cop() {
    for (name, params) in both_contacts() {
        standing_balances_weight_and_cop(name, &params);
    }
}

fn standing_balances_weight_and_cop(name: &str, params: &WorldParams) {
    let mut w = standing_world(params);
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
        let cops = w.cops();
        for (f, c) in cops.iter().enumerate() {
            assert!(c.loaded, "foot {f} unloaded while standing");
            let centre = w.model().foot_centre(f);
            assert!((c.point[1] - centre[1]).abs() < 0.035 && (c.point[0] - centre[0]).abs() < 0.055, "CoP {f} outside S: {:?}", c.point);
        }
        // Whole-system CoP vs CoM projection.
        let c = w.net_cop(&cops).expect("standing on no foot");
        max_cop_err = max_cop_err.max((c - w.centre_of_mass()).xy().norm());
    }
    let weight = w.total_mass() * 9.81;
    let rel = (fz_sum / n as f64 / weight - 1.0).abs();
    println!("standing on {name}: |F/mg - 1| = {rel:.4}, max |CoP - CoM| = {:.2} mm, pelvis drift {:.2} mm", max_cop_err * 1e3, max_drift * 1e3);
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

#[test]
fn sideways_push_moves_the_system_cop_by_its_moment() {
    // A steady sideways force F at the pelvis's centre of mass, height h above the sole, held by
    // the standing exoskeleton: moment balance about the CoP puts the CoP F·h/(m g) beyond the CoM
    // projection, towards the push. The support rectangle of the bundled feet is 0.29 m wide
    // (outer sensors 0.10 + 0.045 m from the midline) and 0.20 m long.
    let mut w = standing_world(&WorldParams::default());
    let push = Vector3::new(0.0, 15.0, 0.0);
    let com_local = Point3::from(w.model().links[0].com);
    let weight = w.total_mass() * 9.81;
    let (mut err, mut n) = (0.0f64, 0);
    for t in 0..2700 {
        w.add_force(0, &push);
        w.step(&[0.0; NUM_JOINTS]);
        if t < 1800 {
            continue; // 1 s to settle, 1 s for the push to settle
        }
        let h = (w.link_pose(0) * com_local).z;
        let expected = w.centre_of_mass().y + push.y * h / weight;
        let c = w.net_cop(&w.cops()).expect("standing on no foot");
        err = err.max((c.y - expected).abs());
        let [lateral, forward] = w.support_offset(&c);
        assert!((lateral - c.y / 0.145).abs() < 0.02, "lateral support offset {lateral} for CoP y {}", c.y);
        let mid_x = (0..2).map(|f| (w.link_pose(w.model().feet[f]) * Point3::from(w.model().foot_centre(f))).x).sum::<f64>() / 2.0;
        assert!((forward - (c.x - mid_x) / 0.10).abs() < 0.02, "forward support offset {forward} for CoP x {}", c.x);
        n += 1;
    }
    let c = w.net_cop(&w.cops()).unwrap();
    println!("sideways push {} N: CoP y {:.1} mm, |CoP - F h/(m g) - CoM| <= {:.2} mm over {n} steps", push.y, c.y * 1e3, err * 1e3);
    assert!(c.y > 0.05, "CoP moved only {} m", c.y);
    assert!(err < 0.003, "CoP off the moment balance by {err} m");
}

#[test]
fn on_pads_an_inversion_torque_on_both_ankles_moves_both_cops() {
    // Both ankles inverted 0.004 rad against flat feet. Each foot balances the torque about its
    // inversion axis by its normal load (N c_lat) and by the lateral force at its sole 5 cm below
    // (the squeeze). On pads the foot rolls (compression, k_n y^2 per pad) far more readily than
    // its sole shears (k_t h^2, 10x softer and at a similar arm), so the CoPs move; on rigid contacts
    // the split is the solver's (printed, not asserted).
    for (name, params) in both_contacts() {
        let mut w = standing_world(&params);
        let mut target = [0.0; NUM_JOINTS];
        target[3] = 0.004;
        target[7] = 0.004;
        for _ in 0..1800 {
            w.step(&target);
        }
        let (forces, cops, tau) = (w.sensor_forces(), w.cops(), w.torques());
        for (f, joint) in [(0, 3), (1, 7)] {
            let normal: f64 = forces[f].iter().map(|s| s[2]).sum();
            let shift = normal * (cops[f].point[1] - w.model().foot_centre(f)[1]);
            let squeeze: f64 = forces[f].iter().map(|s| s[1]).sum();
            println!("{name}, foot {f}: torque {:.2} N m, N c_lat {shift:.2} N m, lateral force {squeeze:.1} N", tau[joint]);
            if name == "pads" {
                assert!(tau[joint].abs() > 1.0, "no inversion torque: {}", tau[joint]);
                assert!((shift.abs() / tau[joint].abs()) > 0.8, "CoP moved by {shift} N m of a {} N m torque", tau[joint]);
                assert!(squeeze.abs() < 10.0, "squeeze {squeeze} N on pads");
            }
        }
    }
}
