//! Env-steps and physics steps per second of the batched environment (each env-step = 30
//! physics steps), for the exoskeleton alone (case1) and with the human (case3), 1 and 2 threads.
//!
//! A preset's thread counts step in alternating turns of 50 ms, so that both see the same moments
//! of a shared, noisy machine; `vs 1 thread` is each row's rate over the one-thread row's.
//!
//! Run: `cargo bench -p exo_core --bench env` (all), `cargo bench -p exo_core --bench env -- case1/1`
//! (the rows whose `preset/threads` label contains an argument). With `EXO_BENCH_STEPS=N` each row
//! runs exactly N batch steps after its warm-up instead of 3 s, for instruction counts, e.g.
//! `EXO_BENCH_STEPS=20 valgrind --tool=callgrind target/release/deps/env-<hash> case1/1`.

use exo_core::batch::BatchEnv;
use exo_core::config::EnvConfig;
use std::time::Instant;

/// Envs per batch.
const NUM_ENVS: usize = 16;

/// A warmed-up batch of `NUM_ENVS` envs of `preset` on `threads` threads, and its physics steps
/// per env-step.
fn batch(preset: &str, threads: usize) -> (BatchEnv, usize) {
    let o = format!(r#"{{"action_mode": "residual", "randomization": "none", "rsi": false, "num_threads": {threads}}}"#);
    let cfg = EnvConfig::resolve(preset, &o).expect("config");
    let substeps = cfg.substeps();
    let mut b = BatchEnv::new(cfg, NUM_ENVS, 0).expect("batch");
    let zeros = vec![0.0f32; NUM_ENVS * 8];
    for _ in 0..10 {
        b.step(&zeros).expect("step");
    }
    (b, substeps)
}

/// Seconds of one turn: short enough that the turns see the same machine, long enough that the
/// idle batch's pool threads (which spin for a while after a batch step) have gone to sleep.
const TURN_S: f64 = 0.05;

/// Steps `batches` in turns of [`TURN_S`] each for 3 s in all, or, with `fixed_steps`, in one
/// turn of that many batch steps each; returns each batch's seconds per batch step.
fn alternate(batches: &mut [BatchEnv], fixed_steps: Option<usize>) -> Vec<f64> {
    let zeros = vec![0.0f32; NUM_ENVS * 8];
    let mut spent = vec![(0usize, 0.0f64); batches.len()];
    let start = Instant::now();
    loop {
        for (b, (steps, seconds)) in batches.iter_mut().zip(&mut spent) {
            let (turn, mut turn_steps) = (Instant::now(), 0);
            while fixed_steps.map_or(turn.elapsed().as_secs_f64() < TURN_S, |n| turn_steps < n) {
                b.step(&zeros).expect("step");
                turn_steps += 1;
            }
            *steps += turn_steps;
            *seconds += turn.elapsed().as_secs_f64();
        }
        if fixed_steps.is_some() || start.elapsed().as_secs_f64() >= 3.0 {
            break;
        }
    }
    spent.iter().map(|&(steps, seconds)| seconds / steps as f64).collect()
}

fn main() {
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let fixed_steps = std::env::var("EXO_BENCH_STEPS").ok().map(|s| s.parse().expect("EXO_BENCH_STEPS: a number"));
    println!("{:>6} {:>8} {:>7} {:>12} {:>16} {:>11}", "preset", "num_envs", "threads", "env-steps/s", "physics steps/s", "vs 1 thread");
    for preset in ["case1", "case3"] {
        let threads: Vec<usize> =
            [1, 2].into_iter().filter(|t| filters.is_empty() || filters.iter().any(|f| format!("{preset}/{t}").contains(f.as_str()))).collect();
        if threads.is_empty() {
            continue;
        }
        let (mut batches, substeps): (Vec<_>, Vec<_>) = threads.iter().map(|&t| batch(preset, t)).unzip();
        let seconds = alternate(&mut batches, fixed_steps);
        for ((t, s), n) in threads.iter().zip(&seconds).zip(&substeps) {
            let env_rate = NUM_ENVS as f64 / s;
            let ratio = if threads[0] == 1 { format!("{:.2}x", seconds[0] / s) } else { "-".into() };
            println!("{preset:>6} {NUM_ENVS:>8} {t:>7} {env_rate:>12.0} {:>16.0} {ratio:>11}", env_rate * *n as f64);
        }
    }
    println!("command: cargo bench -p exo_core --bench env");
}
