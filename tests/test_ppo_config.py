"""PPOConfig: strict construction from TOML tables."""

import tomllib

import pytest

from exorl.ppo.config import PPOConfig

TABLE = """
[ppo.paper]
total_steps = 20_000_000
rollout_size = 2048
minibatch_size = 128
num_epochs = 10
gamma = 0.99
clip_range = 0.2
learning_rate = 1e-4
lr_schedule = "linear"
actor_hidden = [256, 256, 128]
value_coef = 1
"""


def test_from_toml_table_and_back():
    cfg = PPOConfig.from_dict(tomllib.loads(TABLE)["ppo"]["paper"])
    assert cfg.learning_rate == 1e-4 and cfg.actor_hidden == (256, 256, 128)
    assert isinstance(cfg.value_coef, float) and cfg.value_coef == 1.0
    assert (cfg.num_steps, cfg.num_minibatches) == (2048 // 8, 16)
    assert PPOConfig.from_dict(cfg.to_dict()) == cfg


@pytest.mark.parametrize("d, match", [
    ({"learning_rat": 1e-4}, "unknown PPO config key 'learning_rat'"),
    ({"num_epochs": 2.5}, "'num_epochs': expected int"),
    ({"clip_value_loss": 1}, "'clip_value_loss': expected bool"),
    ({"actor_hidden": [256, 0]}, "'actor_hidden'"),
    ({"lr_schedule": "cosine"}, "lr_schedule 'cosine'"),
    ({"num_envs": 3}, "not a multiple of num_envs 3"),
    ({"minibatch_size": 100}, "minibatch_size 100 does not divide"),
    ({"noise_correlation": 1.0}, r"noise_correlation must be in \[0, 1\)"),
])
def test_rejects_bad_tables_naming_the_key(d, match):
    with pytest.raises(ValueError, match=match):
        PPOConfig.from_dict(d)


def test_env_overrides_and_output_gain_round_trip():
    cfg = PPOConfig.from_dict({"env": {"action_mode": "residual", "reward.sigma_p": 3}, "actor_output_gain": 0.01})
    assert cfg.env == {"action_mode": "residual", "reward.sigma_p": 3} and cfg.actor_output_gain == 0.01
    assert PPOConfig.from_dict(cfg.to_dict()) == cfg and PPOConfig().env == {}
    with pytest.raises(ValueError, match="'env': expected dict"):
        PPOConfig.from_dict({"env": "residual"})


def test_presets_file_tables_build_configs():
    import exorl

    paper = PPOConfig.from_dict(exorl.ppo_preset("paper"))
    assert (paper.learning_rate, paper.lr_schedule, paper.num_epochs, paper.clip_range) == (1e-4, "linear", 10, 0.2)
    assert (paper.minibatch_size, paper.rollout_size, paper.gamma) == (128, 2048, 0.99)
    fast = PPOConfig.from_dict(exorl.ppo_preset("fast"))
    assert fast.env["action_mode"] == "residual" and fast.rollout_size % fast.num_envs == 0
