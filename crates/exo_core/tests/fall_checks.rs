//! The episode's fall checks against what the info reports of the same step.

use exo_core::batch::BatchEnv;
use exo_core::config::EnvConfig;
use exo_core::env::FallReason;

#[test]
fn an_episode_ends_by_foot_slide_on_the_step_a_foot_travels_past_the_limit() {
    // Pushes at twice the preset's magnitudes and a 1-cm limit: feet slide that far within seconds.
    let (n, limit, lift) = (4, 0.01f32, 0.03f32);
    let overrides = format!(
        r#"{{"randomization": "none", "action_mode": "residual", "rsi": false, "perturbation.scale": 2.0,
            "episode.foot_slide": {limit}, "episode.foot_lift": {lift}}}"#
    );
    let mut b = BatchEnv::new(EnvConfig::resolve("case2", &overrides).unwrap(), n, 11).unwrap();
    let zero = vec![0.0f32; n * 8];
    let (mut rew, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut ended = vec![false; n];
    let mut slid = 0;
    for t in 0..360 {
        b.step(&zero).unwrap();
        b.write_step(&mut rew, &mut term, &mut trunc);
        let travel = b.info("foot_travel").unwrap(); // (n, feet, [slide, rise])
        let reason = b.info("fall_reason").unwrap();
        for e in 0..n {
            if ended[e] {
                continue;
            }
            let slide = travel[e * 4].max(travel[e * 4 + 2]);
            let rise = travel[e * 4 + 1].max(travel[e * 4 + 3]);
            if term[e] && reason[e] == FallReason::FootSlide as u8 as f32 {
                assert!(slide >= limit, "env {e} ended by foot_slide at step {t} with its feet {slide} m from their start");
                slid += 1;
            } else if !term[e] {
                assert!(slide <= limit && rise <= lift, "env {e} went on at step {t} with a foot {slide} m away and {rise} m up");
            }
            ended[e] = term[e] || trunc[e];
        }
    }
    println!("{slid} of {n} episodes ended by a foot sliding {} cm", limit * 100.0);
    assert!(slid > 0, "no foot slid 1 cm under pushes at 2.0x");
}

#[test]
fn the_slip_term_scores_the_feet_horizontal_speed_that_the_info_reports() {
    // Pushes at twice the preset's magnitudes make the feet slip; each step's slip term must be
    // exp(-sigma_slip * sum of squared sole speeds), the speeds taken from `foot_pos` of two steps.
    let n = 4;
    let overrides = r#"{"randomization": "none", "action_mode": "residual", "rsi": false, "perturbation.scale": 2.0}"#;
    let cfg = EnvConfig::resolve("case2", overrides).unwrap();
    let (sigma, dt) = (cfg.reward.sigma_slip, 1.0 / cfg.sim.control_hz);
    let slip = exo_core::names::REWARD_TERMS.iter().position(|&t| t == "slip").unwrap();
    let terms = exo_core::names::NUM_REWARD_TERMS;
    let mut b = BatchEnv::new(cfg, n, 11).unwrap();
    let zero = vec![0.0f32; n * 8];
    let (mut rew, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut before = b.info("foot_pos").unwrap(); // (n, feet, xyz)
    let (mut ended, mut lowest) = (vec![false; n], 1.0f64);
    for t in 0..360 {
        b.step(&zero).unwrap();
        b.write_step(&mut rew, &mut term, &mut trunc);
        let (after, r) = (b.info("foot_pos").unwrap(), b.info("reward_terms").unwrap());
        for e in 0..n {
            if ended[e] {
                continue;
            }
            let speed2: f64 = (0..2)
                .map(|f| (0..2).map(|k| ((after[e * 6 + f * 3 + k] - before[e * 6 + f * 3 + k]) as f64 / dt).powi(2)).sum::<f64>())
                .sum();
            let want = (-sigma * speed2).exp();
            let got = r[e * terms + slip] as f64;
            assert!((got - want).abs() < 1e-3, "env {e} step {t}: slip term {got}, feet's speed gives {want}");
            lowest = lowest.min(got);
            ended[e] = term[e] || trunc[e];
        }
        before = after;
    }
    assert!(lowest < 0.5, "no push made a foot slip: the lowest slip term was {lowest}");
}
