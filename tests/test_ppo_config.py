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
])
def test_rejects_bad_tables_naming_the_key(d, match):
    with pytest.raises(ValueError, match=match):
        PPOConfig.from_dict(d)
