//! The batched environment standing and tracking the reference: physics facts through the env API.

use exo_core::batch::BatchEnv;
use exo_core::config::EnvConfig;
use exo_core::env::OBS_DIM;

fn batch(overrides: &str, n: usize, seed: u64) -> BatchEnv {
    BatchEnv::new(EnvConfig::resolve("case1", overrides).unwrap(), n, seed).unwrap()
}

fn field(b: &BatchEnv, name: &str, per: usize) -> Vec<f32> {
    let mut v = vec![0.0; b.num_envs() * per];
    b.write_info(name, &mut v);
    v
}

#[test]
fn standing_env_balances_weight_and_never_falls() {
    let mut b = batch(r#"{"motion": "stand", "randomization": "none", "action_mode": "absolute", "rsi": false}"#, 2, 3);
    let hold: Vec<f32> = field(&b, "joint_pos", 8);
    let steps = 360;
    let mass = field(&b, "total_mass", 1)[0] as f64;
    let (mut fz, mut err, mut n) = (0.0, 0.0f64, 0);
    let mut term = vec![false; 2];
    let mut trunc = vec![false; 2];
    let mut rew = vec![0.0; 2];
    for t in 0..steps {
        b.step(&hold).unwrap();
        b.write_step(&mut rew, &mut term, &mut trunc);
        assert!(!term.iter().any(|x| *x), "fell at step {t}");
        if t == steps - 1 {
            assert!(trunc.iter().all(|x| *x), "episode not truncated after {steps} steps");
        }
        if t < 30 || t == steps - 1 {
            continue;
        }
        let f = field(&b, "sensor_forces", 24);
        let cw = field(&b, "cop_world", 6);
        let com = field(&b, "com", 3);
        for e in 0..2 {
            let fl: f64 = (0..4).map(|s| f[e * 24 + s * 3 + 2] as f64).sum();
            let fr: f64 = (0..4).map(|s| f[e * 24 + 12 + s * 3 + 2] as f64).sum();
            fz += (fl + fr) / (mass * 9.81);
            n += 1;
            let cx = (cw[e * 6] as f64 * fl + cw[e * 6 + 3] as f64 * fr) / (fl + fr);
            let cy = (cw[e * 6 + 1] as f64 * fl + cw[e * 6 + 4] as f64 * fr) / (fl + fr);
            err = err.max(((cx - com[e * 3] as f64).powi(2) + (cy - com[e * 3 + 1] as f64).powi(2)).sqrt());
        }
    }
    let rel = (fz / n as f64 - 1.0).abs();
    println!("env stand: |F/mg - 1| {rel:.4}, max |CoP - CoM| {:.2} mm", err * 1e3);
    assert!(rel < 0.01 && err < 0.003);
}

#[test]
fn pd_tracking_of_the_squat_stays_up_without_randomization() {
    let mut b = batch(r#"{"randomization": "none", "action_mode": "residual", "rsi": false}"#, 1, 1);
    let zero = vec![0.0f32; 8];
    let (mut rew, mut term, mut trunc) = (vec![0.0; 1], vec![false; 1], vec![false; 1]);
    let mut total = 0.0;
    let mut min_height = f64::INFINITY;
    for t in 0..360 {
        b.step(&zero).unwrap();
        b.write_step(&mut rew, &mut term, &mut trunc);
        total += rew[0] as f64;
        min_height = min_height.min(field(&b, "pelvis_pos", 3)[2] as f64);
        assert!(!term[0], "PD tracking of the reference fell at step {t}");
    }
    let mut obs = vec![0.0f32; OBS_DIM];
    b.write_obs(&mut obs);
    assert!(obs.iter().all(|x| x.is_finite()));
    println!("pd-reference squat: return {total:.1} over 360 steps, lowest pelvis {min_height:.3} m");
    assert!(min_height < 0.75, "the squat did not go down");
}
