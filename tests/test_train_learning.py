"""PPO learns on the real env: standing under random pushes with randomized dynamics, in about 2 minutes.

The untrained policy (the paper's plain Xavier init) sends large random residuals (up to the +-1 bound,
0.2 rad on hip, knee and ankle) to the PD targets and falls within a second; training must learn to
cancel them. The returns compared are those of deterministic (mean-action) episodes on envs seeded
apart from the training ones, with the same (trained) observation normaliser before and after, so only
the network weights differ. Measured: 89 -> 213 (of at most 432), falls 1.00 -> 0.81.
"""

import copy

import numpy as np

import exorl
from exorl.ppo import OnPolicyRunner, PPOConfig, evaluate_policy

SETTING = dict(motion="stand", episode_cycles=1, perturbation_scale=1.0, randomization="train",
               action_mode="residual", num_threads=0)
NUM_ENVS = 16
TOTAL_STEPS = 40 * 2048


def test_training_lifts_the_deterministic_return_far_above_the_untrained_policy(tmp_path):
    cfg = PPOConfig(num_envs=NUM_ENVS, total_steps=TOTAL_STEPS, rollout_size=2048, minibatch_size=512,
                    num_epochs=5, learning_rate=1e-3, lr_schedule="adaptive", desired_kl=0.01,
                    clip_value_loss=False, value_coef=1.0, max_grad_norm=1.0, init_log_std=-0.7,
                    actor_output_gain=1.0, seed=0)
    env = exorl.make_vec("case1", num_envs=NUM_ENVS, seed=0, **SETTING)
    eval_env = exorl.make_vec("case1", num_envs=2 * NUM_ENVS, seed=1000, **SETTING)
    runner = OnPolicyRunner(env, cfg, tmp_path, progress=False, save_every=10**6)
    untrained = copy.deepcopy(runner.model)

    out = runner.learn()
    before = evaluate_policy(eval_env, untrained, runner.normalizer, seed=1000)
    after = evaluate_policy(eval_env, runner.model, runner.normalizer, seed=1000)
    print(f"deterministic return {before['return'].mean():.1f} -> {after['return'].mean():.1f} "
          f"(of at most {3.6 * eval_env.episode_steps:.0f}), falls {before['fell'].mean():.2f} -> "
          f"{after['fell'].mean():.2f}, length {before['length'].mean():.1f} -> {after['length'].mean():.1f}; "
          f"{out['global_step']} samples, sampling {out['sample_fraction']:.0%} of the time")

    assert out["global_step"] == TOTAL_STEPS
    gain = after["return"].mean() - before["return"].mean()
    # 32 episodes each; the margin is many times the spread of the untrained policy's mean return
    spread = before["return"].std() / np.sqrt(len(before["return"]))
    assert gain > max(50.0, 10 * spread) and after["return"].mean() > 1.6 * before["return"].mean()
    assert after["length"].mean() > 1.5 * before["length"].mean()
