//! Prints squat keyframes whose centre of mass stays over the feet: for each knee angle, the ankle
//! dorsiflexion that puts the whole-body CoM above the foot centres, with the pelvis leaning
//! forward by `LEAN_PER_KNEE` of the knee angle. The output is the `keyframes` table of
//! `motions/squat.toml`.
//!
//! Run: `cargo run --release -p exo_core --example design_squat`

use exo_core::kinematics::{centre_of_mass, grounded_root, link_poses};
use exo_core::Model;

const LEAN_PER_KNEE: f64 = 0.40;

fn pose(hip: f64, knee: f64, ankle: f64) -> [f64; 8] {
    [hip, knee, ankle, 0.0, hip, knee, ankle, 0.0]
}

/// CoM fore-aft offset from the foot centres (m) and pelvis forward lean (rad) of a pose.
fn com_and_lean(m: &Model, q: &[f64; 8]) -> (f64, f64) {
    let root = grounded_root(m, q);
    let poses = link_poses(m, &root, q);
    let com = centre_of_mass(m, &poses);
    let (_, pitch, _) = root.rotation.euler_angles();
    (com.x, -pitch)
}

fn main() {
    let m = Model::bundled_exo().expect("model");
    for (t, knee) in [(0.0, 0.0), (0.5, 0.0), (1.0, 0.35), (1.5, 1.05), (2.0, 1.5708), (2.5, 1.05), (3.0, 0.35), (3.5, 0.0)] {
        let lean = LEAN_PER_KNEE * knee;
        // Pelvis lean = hip - knee + ankle for level feet; solve ankle for CoM over the feet by bisection.
        let mut lo = -0.3;
        let mut hi = 0.75;
        let mut q = pose(0.0, knee, 0.0);
        for _ in 0..60 {
            let ankle = 0.5 * (lo + hi);
            q = pose(lean + knee - ankle, knee, ankle);
            let (x, _) = com_and_lean(&m, &q);
            if x > 0.0 { hi = ankle } else { lo = ankle }
        }
        let (x, l) = com_and_lean(&m, &q);
        println!("    [{t:.2}, {:.4}, {:.4}, {:.4}, 0.0],  # CoM {:+.4} m, lean {:.1} deg", q[0], q[1], q[2], x, l.to_degrees());
    }
}
