"""Checkpoint files: atomic write, weights-only round trip, clear errors."""

import pytest
import torch

from exorl.ppo.checkpoint import (CheckpointError, checkpoint_name, latest_checkpoint, load_checkpoint,
                                  load_policy, save_checkpoint)
from exorl.ppo.config import PPOConfig
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import ObsNormalizer


def trained_parts(seed=0):
    """A model, normaliser and Adam optimiser that have all seen data (non-trivial state)."""
    torch.manual_seed(seed)
    cfg = PPOConfig(actor_hidden=(16, 8), critic_hidden=(8,), init_log_std=-1.0)
    model = ActorCritic(5, 2, cfg.actor_hidden, cfg.critic_hidden, cfg.init_log_std)
    norm = ObsNormalizer(5)
    norm.update(torch.randn(32, 5) * 3)
    opt = torch.optim.Adam(model.parameters(), lr=3e-4)
    for _ in range(3):
        obs = norm(torch.randn(32, 5))
        logp, ent, v, _ = model.evaluate(obs, torch.randn(32, 2))
        opt.zero_grad()
        (logp.mean() + v.square().mean() - ent.mean()).backward()
        opt.step()
    return cfg, model, norm, opt


def as_dict(cfg, model, norm, opt):
    return {"model": model.state_dict(), "obs_normalizer": norm.state_dict(), "optimizer": opt.state_dict(),
            "global_step": 4096, "num_updates": 2, "timings": {"sample_s": 1.5, "env_s": 1.0, "update_s": 0.5},
            "config": cfg.to_dict(), "obs_dim": 5, "action_dim": 2}


def test_round_trip_is_bitwise(tmp_path):
    cfg, model, norm, opt = trained_parts()
    path = save_checkpoint(tmp_path / "run" / checkpoint_name(2), as_dict(cfg, model, norm, opt))
    assert path.name == "model_000002.pt" and [p.name for p in path.parent.iterdir()] == [path.name]

    data = load_checkpoint(path, obs_dim=5, action_dim=2)
    _, model2, norm2, opt2 = trained_parts(seed=1)
    model2.load_state_dict(data["model"])
    norm2.load_state_dict(data["obs_normalizer"])
    opt2.load_state_dict(data["optimizer"])
    for (k, a), b in zip(model.state_dict().items(), model2.state_dict().values()):
        assert torch.equal(a, b), k
    for k in ("mean", "var", "count"):
        assert torch.equal(getattr(norm, k), getattr(norm2, k))
    s1, s2 = opt.state_dict(), opt2.state_dict()
    assert s1["param_groups"] == s2["param_groups"]
    for i, st in s1["state"].items():
        for k, t in st.items():
            assert torch.equal(t, s2["state"][i][k]), (i, k)
    assert data["global_step"] == 4096 and data["num_updates"] == 2 and data["timings"]["env_s"] == 1.0
    assert PPOConfig.from_dict(data["config"]) == cfg


def test_load_policy_gives_frozen_eval_networks(tmp_path):
    cfg, model, norm, opt = trained_parts()
    path = save_checkpoint(tmp_path / "m.pt", as_dict(cfg, model, norm, opt))
    model2, norm2, cfg2 = load_policy(path)
    assert cfg2 == cfg and norm2.frozen and not model2.training
    obs = torch.randn(6, 5)
    assert torch.equal(model2.act_deterministic(norm2(obs)), model.act_deterministic(norm(obs)))


def test_errors_name_the_problem(tmp_path):
    cfg, model, norm, opt = trained_parts()
    path = save_checkpoint(tmp_path / "m.pt", as_dict(cfg, model, norm, opt))
    with pytest.raises(CheckpointError, match="obs_dim 5, the environment has 7"):
        load_checkpoint(path, obs_dim=7, action_dim=2)
    with pytest.raises(CheckpointError, match="action_dim 2, the environment has 3"):
        load_checkpoint(path, obs_dim=5, action_dim=3)
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read"):
        load_checkpoint(tmp_path / "junk.pt")
    save_checkpoint(tmp_path / "obj.pt", {"model": torch.nn.Linear(2, 2)})  # a module, not a state_dict
    with pytest.raises(CheckpointError, match="cannot read"):
        load_checkpoint(tmp_path / "obj.pt")
    save_checkpoint(tmp_path / "part.pt", {"model": {}})
    with pytest.raises(CheckpointError, match="lacks obs_normalizer"):
        load_checkpoint(tmp_path / "part.pt")


def test_latest_checkpoint_orders_by_update_count(tmp_path):
    assert latest_checkpoint(tmp_path) is None
    for name in ("model_000002.pt", "model_000010.pt", "model_000009.pt", "model_best.pt", "other.pt"):
        (tmp_path / name).touch()
    assert latest_checkpoint(tmp_path).name == "model_000010.pt"
