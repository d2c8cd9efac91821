//! Feet in the air (pelvis held in a rig) under noisy PD targets: the stable PD must not chatter.

mod common;

use common::both_contacts;
use exo_core::kinematics::grounded_root;
use exo_core::names::NUM_JOINTS;
use exo_core::world::{ExoWorld, WorldParams};
use exo_core::Model;
use rand::{Rng, SeedableRng};
use std::sync::Arc;

/// Bound on joint speed under 0.03 rad target noise with the feet unloaded, rad/s.
const SPEED_BOUND: f64 = 3.0;

#[test]
fn unloaded_feet_under_target_noise_stay_calm() {
    let model = Arc::new(Model::bundled_exo().unwrap());
    let q = [0.0; NUM_JOINTS];
    let mut root = grounded_root(&model, &q);
    root.translation.z += 0.3; // feet 30 cm above the ground
    let params = WorldParams { fixed_root: true, ..WorldParams::default() };
    let mut w = ExoWorld::new(model, &params, &root, &q).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut max_speed, mut saturated, mut total) = (0.0f64, 0usize, 0usize);
    let mut target = [0.0; NUM_JOINTS];
    for t in 0..1800 {
        if t % 30 == 0 {
            for x in target.iter_mut() {
                *x = rng.random_range(-0.03..0.03);
            }
        }
        w.step(&target);
        let v = w.joint_velocities();
        max_speed = max_speed.max(v.iter().fold(0.0f64, |m, x| m.max(x.abs())));
        saturated += w.torques().iter().filter(|t| t.abs() >= 99.9).count();
        total += NUM_JOINTS;
        assert!(w.sensor_forces().iter().flatten().all(|f| f.iter().all(|x| *x == 0.0)), "a foot in the air reports force");
    }
    println!("held up: max joint speed {max_speed:.3} rad/s, saturated {saturated}/{total}");
    assert!(max_speed < SPEED_BOUND, "joint speed {max_speed} rad/s");
    assert_eq!(saturated, 0, "torque chattered at the limit");
    let cops = w.cops();
    assert!(cops.iter().all(|c| !c.loaded && c.point.iter().all(|x| x.is_finite())));
}

#[test]
fn same_inputs_same_trajectory() {
    let run = || {
        let model = Arc::new(Model::bundled_exo().unwrap());
        let q = [0.05, 0.1, 0.05, 0.0, 0.05, 0.1, 0.05, 0.0];
        let root = grounded_root(&model, &q);
        let mut w = ExoWorld::new(model, &WorldParams::default(), &root, &q).unwrap();
        let mut out = Vec::new();
        for t in 0..600 {
            let a = (t as f64 * 0.01).sin() * 0.2;
            w.step(&[a, 2.0 * a, a, 0.0, a, 2.0 * a, a, 0.0]);
            out.extend(w.joint_positions().map(f64::to_bits));
            out.extend(w.sensor_forces().iter().flatten().flatten().map(|x| x.to_bits()));
        }
        out
    };
    assert_eq!(run(), run());
}

#[test]
fn friction_balances_a_horizontal_push() {
    for (name, params) in both_contacts() {
        friction_balances(name, &params);
    }
}

fn friction_balances(name: &str, params: &WorldParams) {
    let model = Arc::new(Model::bundled_exo().unwrap());
    let q = [0.0; NUM_JOINTS];
    let root = grounded_root(&model, &q);
    let mut w = ExoWorld::new(model, params, &root, &q).unwrap();
    let push = rapier3d::na::Vector3::new(10.0, 0.0, 0.0);
    let mut fx = 0.0;
    for t in 0..1800 {
        w.add_force(0, &push);
        w.step(&q);
        if t >= 1500 {
            // Feet flat and level: foot frame x is world x.
            fx += w.sensor_forces().iter().flatten().map(|f| f[0]).sum::<f64>() / 300.0;
        }
    }
    assert!((fx + 10.0).abs() < 0.2, "{name}: ground friction {fx} N against a 10 N push");
}

#[test]
fn friction_limits_slip() {
    // 10 N forward on the pelvis: held by mu = 1 (up to 200 N), not by mu = 0.02 (4 N).
    for (name, base) in both_contacts() {
        let slide = |mu: f64| {
            let model = Arc::new(Model::bundled_exo().unwrap());
            let q = [0.0; NUM_JOINTS];
            let root = grounded_root(&model, &q);
            let params = WorldParams { friction: mu, ..base.clone() };
            let mut w = ExoWorld::new(model, &params, &root, &q).unwrap();
            let foot = w.model().feet[0];
            let x0 = w.link_pose(foot).translation.x;
            for _ in 0..900 {
                w.add_force(0, &rapier3d::na::Vector3::new(10.0, 0.0, 0.0));
                w.step(&q);
            }
            w.link_pose(foot).translation.x - x0
        };
        let (grippy, slippery) = (slide(1.0), slide(0.02));
        assert!(grippy.abs() < 0.002, "{name}: feet moved {grippy} m on mu = 1");
        // Net 10 - 4 N on 20.4 kg for 1 s: about 0.15 m.
        assert!(slippery > 0.08, "{name}: feet slid only {slippery} m on mu = 0.02");
    }
}
