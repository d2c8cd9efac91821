//! Env-steps per second of the batched environment (each env-step = 30 physics steps), for
//! the exoskeleton alone (case1) and with the human (case3), 1 thread and all threads.
//!
//! Run: `cargo bench -p exo_core --bench env`

use exo_core::batch::BatchEnv;
use exo_core::config::EnvConfig;
use std::time::Instant;

fn rate(preset: &str, num_envs: usize, threads: usize) -> f64 {
    let o = format!(r#"{{"action_mode": "residual", "randomization": "none", "rsi": false, "num_threads": {threads}}}"#);
    let mut b = BatchEnv::new(EnvConfig::resolve(preset, &o).expect("config"), num_envs, 0).expect("batch");
    let zeros = vec![0.0f32; num_envs * 8];
    for _ in 0..10 {
        b.step(&zeros).expect("step");
    }
    let (start, mut steps) = (Instant::now(), 0);
    while start.elapsed().as_secs_f64() < 3.0 {
        b.step(&zeros).expect("step");
        steps += num_envs;
    }
    steps as f64 / start.elapsed().as_secs_f64()
}

fn main() {
    println!("{:>6} {:>8} {:>7} {:>12}", "preset", "num_envs", "threads", "env-steps/s");
    for preset in ["case1", "case3"] {
        for threads in [1, 2] {
            let n = 16;
            println!("{preset:>6} {n:>8} {threads:>7} {:>12.0}", rate(preset, n, threads));
        }
    }
    println!("command: cargo bench -p exo_core --bench env");
}
