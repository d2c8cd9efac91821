//! Prints squat keyframes whose centre of mass stays over the feet: for each knee angle, the ankle
//! dorsiflexion that puts the CoM above the foot centres, with the pelvis leaning forward by a
//! fixed fraction of the knee angle. The output is the `keyframes` table of a motion file.
//!
//! Run: `cargo run --release -p exo_core --example design_squat -- [LEAN_PER_KNEE] [--smooth] [--human]`
//! - `0.40` alone gives `motions/squat.toml`: keyframes at fixed knee angles, 0.5 s apart;
//! - `0.60 --smooth` gives `motions/squat_carry.toml`: keyframes every 0.125 s with the pelvis
//!   height on a half cosine over the 1.5 s descent and the 1.5 s rise;
//! - `--human` balances the exoskeleton and the bundled human together instead of the exoskeleton alone.
//!
//! Each row's comment gives the pelvis height and the static joint torques per leg that hold the
//! pose with the human strapped in (Case 3's load), the CoP under the whole CoM.

use exo_core::human::{followed_angle, HumanModel};
use exo_core::kinematics::{grounded_root, link_poses, origin_iso};
use exo_core::model::Link;
use exo_core::Model;
use rapier3d::na::{Isometry3, Point3, UnitQuaternion, Unit, Vector3};

const G: f64 = 9.81;
/// Knee angle at the bottom of the squat, rad (90 deg).
const BOTTOM_KNEE: f64 = 1.5708;

fn pose(hip: f64, knee: f64, ankle: f64) -> [f64; 8] {
    [hip, knee, ankle, 0.0, hip, knee, ankle, 0.0]
}

/// World poses of the human's links when its joints follow the exoskeleton's at `q`.
fn human_poses(h: &HumanModel, root: &Isometry3<f64>, q: &[f64; 8]) -> Vec<Isometry3<f64>> {
    let mut poses = vec![*root; h.links.len()];
    for j in &h.joints {
        let axis = Unit::new_normalize(Vector3::new(j.axis[0], j.axis[1], j.axis[2]));
        poses[j.child] = poses[j.parent] * origin_iso(&j.origin) * UnitQuaternion::from_axis_angle(&axis, followed_angle(&j.name, q));
    }
    poses
}

/// Point masses (kg, world position) of every link of the pose, exoskeleton then human.
fn masses<'a>(m: &'a Model, h: Option<&'a HumanModel>, q: &[f64; 8]) -> (Vec<(f64, Vector3<f64>)>, Vec<&'a str>, Vec<Isometry3<f64>>) {
    let root = grounded_root(m, q);
    let poses = link_poses(m, &root, q);
    let point = |l: &Link, p: &Isometry3<f64>| (l.mass, (p * Point3::from(l.com)).coords);
    let mut out: Vec<_> = m.links.iter().zip(&poses).map(|(l, p)| point(l, p)).collect();
    let mut names: Vec<&str> = m.links.iter().map(|l| l.name.as_str()).collect();
    if let Some(h) = h {
        out.extend(h.links.iter().zip(&human_poses(h, &root, q)).map(|(l, p)| point(l, p)));
        names.extend(h.links.iter().map(|l| l.name.as_str()));
    }
    (out, names, poses)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let lean_per_knee: f64 = args.iter().find_map(|a| a.parse().ok()).unwrap_or(0.40);
    let smooth = args.iter().any(|a| a == "--smooth");
    let balance_human = args.iter().any(|a| a == "--human");
    let human = HumanModel::from_xml(exo_core::human::HUMAN_URDF, "urdf/human.urdf").expect("human");
    let m = Model::bundled_exo().expect("model");
    let com_x = |pts: &[(f64, Vector3<f64>)]| pts.iter().map(|(w, p)| w * p.x).sum::<f64>() / pts.iter().map(|(w, _)| w).sum::<f64>();
    // The pose for a knee angle: pelvis lean = hip - knee + ankle for level feet; the ankle that
    // puts the CoM over the feet, by bisection.
    let pose_at = |knee: f64| {
        let lean = lean_per_knee * knee;
        let (mut lo, mut hi) = (-0.3, 0.75);
        let mut q = pose(0.0, knee, 0.0);
        for _ in 0..60 {
            let ankle = 0.5 * (lo + hi);
            q = pose(lean + knee - ankle, knee, ankle);
            if com_x(&masses(&m, balance_human.then_some(&human), &q).0) > 0.0 { hi = ankle } else { lo = ankle }
        }
        q
    };
    let height = |knee: f64| grounded_root(&m, &pose_at(knee)).translation.z;
    let rows: Vec<(f64, f64)> = if smooth {
        // Pelvis height on a half cosine over the 1.5 s descent and the 1.5 s rise; the knee angle
        // that gives each height, by bisection (height falls monotonically with the knee angle).
        let (top, bottom) = (height(0.0), height(BOTTOM_KNEE));
        let knee_for = |z: f64| {
            let (mut lo, mut hi) = (0.0, BOTTOM_KNEE);
            for _ in 0..60 {
                let k = 0.5 * (lo + hi);
                if height(k) > z { lo = k } else { hi = k }
            }
            0.5 * (lo + hi)
        };
        let mut rows = vec![(0.0, 0.0)];
        for i in 0..=24 {
            let t = 0.5 + 0.125 * i as f64;
            let phase = if t <= 2.0 { (t - 0.5) / 1.5 } else { (3.5 - t) / 1.5 };
            let z = top - (top - bottom) * 0.5 * (1.0 - (std::f64::consts::PI * phase).cos());
            rows.push((t, if phase <= 0.0 { 0.0 } else if phase >= 1.0 { BOTTOM_KNEE } else { knee_for(z) }));
        }
        rows
    } else {
        vec![(0.0, 0.0), (0.5, 0.0), (1.0, 0.35), (1.5, 1.05), (2.0, BOTTOM_KNEE), (2.5, 1.05), (3.0, 0.35), (3.5, 0.0)]
    };
    for (t, knee) in rows {
        let q = pose_at(knee);
        let (pts, names, poses) = masses(&m, Some(&human), &q);
        let (weight, cop): (f64, f64) = (pts.iter().map(|(w, _)| w * G).sum(), com_x(&pts));
        // Static torque per leg: the left foot's half of the weight at the CoP less the weights of
        // the links below the joint, about the joint.
        let torque = |joint: &str, below: &[&str]| {
            let x = poses[m.link_index(joint).unwrap()].translation.x;
            let lower: f64 = pts.iter().zip(&names).filter(|(_, n)| below.iter().any(|b| n.ends_with(b))).map(|((w, p), _)| w * G * (p.x - x)).sum();
            0.5 * weight * (cop - x) - lower
        };
        let hip = torque("thigh_l", &["thigh_l", "shank_l", "ankle_l", "foot_l"]);
        let knee_tau = torque("shank_l", &["shank_l", "ankle_l", "foot_l"]);
        let ankle = torque("ankle_l", &["ankle_l", "foot_l"]);
        println!(
            "    [{t:.3}, {:.4}, {:.4}, {:.4}, 0.0],  # pelvis z {:.3} m; with the human: CoM {:+.3} m, hip {hip:+.1}, knee {knee_tau:+.1}, ankle {ankle:+.1} N m",
            q[0], q[1], q[2], poses[0].translation.z, cop
        );
    }
}
