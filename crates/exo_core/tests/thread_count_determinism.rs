//! Same seed, same result, whatever the thread count; another seed, another result.

use exo_core::batch::BatchEnv;
use exo_core::config::EnvConfig;
use exo_core::env::OBS_DIM;
use rand::{Rng, SeedableRng};

fn rollout(seed: u64, threads: usize, contact: &str) -> Vec<u32> {
    let cfg = EnvConfig::resolve("case2", &format!(r#"{{"randomization": "train", "num_threads": {threads}, "contact.model": "{contact}"}}"#)).unwrap();
    let n = 4;
    let mut b = BatchEnv::new(cfg, n, seed).unwrap();
    let (lo, hi) = b.action_bounds();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut out = Vec::new();
    let mut obs = vec![0.0f32; n * OBS_DIM];
    let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    for _ in 0..300 {
        let a: Vec<f32> = (0..n * 8).map(|k| rng.random_range(lo[k % 8]..hi[k % 8]) as f32 * 0.2).collect();
        b.step(&a).unwrap();
        b.write_obs(&mut obs);
        b.write_step(&mut r, &mut te, &mut tr);
        out.extend(obs.iter().chain(&r).map(|x| x.to_bits()));
    }
    out
}

#[test]
fn bit_identical_across_runs_and_thread_counts() {
    for contact in ["rigid", "compliant"] {
        let one = rollout(5, 1, contact);
        assert_eq!(one, rollout(5, 1, contact), "{contact}");
        assert_eq!(one, rollout(5, 2, contact), "{contact}");
        assert_ne!(one, rollout(6, 1, contact), "{contact}");
    }
}
