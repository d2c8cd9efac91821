"""`exorl export`: ONNX parity with torch, deployment metadata, latency and errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch

import exorl
from exorl import cli
from exorl.export import PARITY_TOLERANCE, one_core_session
from exorl.policy_io import load_for_env
from exorl.ppo import PPOConfig, save_checkpoint
from exorl.ppo.models import ActorCritic
from exorl.ppo.normalizer import ObsNormalizer

ENV = {"action_mode": "residual"}


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A freshly initialised paper-size policy in the runner's checkpoint format, with normaliser
    statistics from real observations and the run metadata `exorl train` stores."""
    torch.manual_seed(0)
    env = exorl.make_vec("case1", num_envs=4, seed=0, **ENV)
    obs, _ = env.reset(seed=0)
    normalizer = ObsNormalizer(obs.shape[1])
    normalizer.update(torch.as_tensor(obs))
    for _ in range(20):
        obs, *_ = env.step(np.zeros((4, 8), np.float32))
        normalizer.update(torch.as_tensor(obs))
    env_toml = env.config_toml
    env.close()
    cfg = PPOConfig(num_envs=4, rollout_size=256, minibatch_size=64)
    model = ActorCritic(obs.shape[1], 8, cfg.actor_hidden, cfg.critic_hidden)
    path = tmp_path_factory.mktemp("run") / "model_000001.pt"
    save_checkpoint(path, {"model": model.state_dict(), "obs_normalizer": normalizer.state_dict(),
                           "config": cfg.to_dict(), "obs_dim": obs.shape[1], "action_dim": 8,
                           "global_step": 0, "num_updates": 1,
                           "run": {"config": "case1", "preset": "test", "seed": 0, "env_toml": env_toml}})
    return path


@pytest.fixture(scope="module")
def exported(checkpoint: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("onnx") / "policy.onnx"
    assert cli.main(["export", "--checkpoint", str(checkpoint), "--onnx", str(out), "--latency-runs", "200"]) == 0
    return out


def test_onnx_matches_torch_on_1000_random_observations(checkpoint: Path, exported: Path) -> None:
    policy = load_for_env(checkpoint, 150, 8)
    session = one_core_session(exported)
    rng = np.random.default_rng(1)
    mean, std = policy.normalizer.mean.numpy(), policy.normalizer.var.sqrt().numpy()
    obs = (mean + 2.0 * std * rng.standard_normal((1000, 150))).astype(np.float32)
    want = policy.act(obs)
    got = session.run(["action_mean"], {"obs": obs})[0]
    assert np.abs(want).max() > 1e-3  # a real comparison, not of zeros
    assert np.abs(want - got).max() < PARITY_TOLERANCE
    env = exorl.make_vec("case1", num_envs=1, seed=0, **ENV)
    low, high = env.single_action_space.low, env.single_action_space.high
    env.close()
    clipped = session.run(["action"], {"obs": obs})[0]
    assert np.abs(np.clip(want, low, high) - clipped).max() < PARITY_TOLERANCE
    report = json.loads(Path(f"{exported}.json").read_text())
    assert report["parity_samples"] == 1000 and report["parity_max_abs_diff"] < PARITY_TOLERANCE
    assert report["latency_one_obs_one_core"]["median_us"] > 0


def test_metadata_holds_the_deployment_contract(exported: Path) -> None:
    props = {p.key: p.value for p in onnx.load(str(exported)).metadata_props}
    info = exorl.model_info("case1")
    assert json.loads(props["joint_names"]) == info["joint_names"]
    assert props["action_mode"] == "residual"
    assert float(props["control_hz"]) == 30.0 and float(props["physics_hz"]) == 900.0
    assert float(props["pd_kp"]) == 900.0 and float(props["pd_kv"]) == 40.0
    assert json.loads(props["action_filter"])["cutoff_hz"] == 6.0
    layout = json.loads(props["observation_layout"])
    assert layout[0]["start"] == 0 and layout[-1]["stop"] == int(props["observation_dim"]) == 150
    assert all(a["stop"] == b["start"] for a, b in zip(layout, layout[1:]))
    assert set(json.loads(props["observation_history"])) == {"p", "v", "c", "a", "p_ref"}
    assert len(json.loads(props["action_low"])) == 8


def test_export_of_an_incompatible_checkpoint_fails_cleanly(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    cfg = PPOConfig(num_envs=1, rollout_size=8, minibatch_size=8, actor_hidden=(8,), critic_hidden=(8,))
    path = save_checkpoint(tmp_path / "model_000001.pt", {
        "model": ActorCritic(120, 8, (8,), (8,)).state_dict(), "obs_normalizer": ObsNormalizer(120).state_dict(),
        "config": cfg.to_dict(), "obs_dim": 120, "action_dim": 8})
    assert cli.main(["export", "--checkpoint", str(path), "--onnx", str(tmp_path / "p.onnx")]) == 2
    err = capsys.readouterr().err
    assert "120 observations" in err and "150" in err


def test_metadata_holds_the_training_motion(checkpoint: Path, tmp_path: Path) -> None:
    # A policy trained on `stand` under case1 (whose preset squats): the exported env config is the
    # training's, not the preset's.
    env = exorl.make_vec("case1", num_envs=1, seed=0, motion="stand", **ENV)
    env_toml = env.config_toml
    env.close()
    data = torch.load(checkpoint, weights_only=True)
    data["run"] = data["run"] | {"env_toml": env_toml}
    path = save_checkpoint(tmp_path / "model_000001.pt", data)
    out = tmp_path / "policy.onnx"
    assert cli.main(["export", "--checkpoint", str(path), "--onnx", str(out), "--latency-runs", "10"]) == 0
    props = {p.key: p.value for p in onnx.load(str(out)).metadata_props}
    assert json.loads(props["env_config"])["motion"]["name"] == "stand"
    assert exorl.resolve_config("case1")["motion"]["name"] == "squat"
