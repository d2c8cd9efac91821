"""The shipped policies (`policies/case*`): each loads without running code, still fits the env
its preset builds today, its ONNX export acts as the checkpoint does on real observations, and its
`summary.json` is the issue's success-test evaluation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import exorl
from exorl.export import PARITY_TOLERANCE, one_core_session
from exorl.policy_io import check_interface, interface_overrides, load_for_env

POLICIES = Path(__file__).resolve().parents[1] / "policies"
CASES = ["case1", "case2", "case3"]


@pytest.mark.parametrize("case", CASES)
def test_shipped_policy_fits_todays_env_and_its_onnx_acts_alike(case: str) -> None:
    folder = POLICIES / case
    info = exorl.model_info(case)
    policy = load_for_env(folder / "policy.pt", int(info["obs_dim"]), int(info["action_dim"]))
    assert policy.training.config == case
    # The env the preset and the policy's PPO settings build today is the one it was trained on.
    check_interface(folder / "policy.pt", policy.training, exorl.resolve_config(case, **policy.ppo.env))
    overrides = interface_overrides(policy.training)
    env = exorl.make_vec(case, num_envs=2, seed=3, **overrides)
    obs, _ = env.reset(seed=3)
    session = one_core_session(folder / "policy.onnx")
    for _ in range(10):
        want = policy.act(obs)
        got = session.run(["action_mean"], {"obs": obs.astype(np.float32)})[0]
        assert np.abs(want - got).max() < PARITY_TOLERANCE
        obs, *_ = env.step(np.clip(want, env.single_action_space.low, env.single_action_space.high))
    env.close()
    assert np.abs(want).max() > 1e-4  # the trained residual acts: not a zero policy


@pytest.mark.parametrize("case", CASES)
def test_shipped_summary_is_the_success_test_evaluation(case: str) -> None:
    summary = json.loads((POLICIES / case / "summary.json").read_text())
    assert summary["config"] == case and summary["controller"] == "policy"
    assert (summary["episodes"], summary["cycles"], summary["seed"]) == (200, 3, 2024)
    assert summary["randomization"] == "test"
    assert summary == json.loads((POLICIES / case / "eval" / "summary.json").read_text())


def test_a_policy_evaluates_on_the_contact_model_it_was_trained_on(tmp_path: Path) -> None:
    # A policy whose run config predates the elastic pads (no `contact` table) was trained on rigid
    # contacts and evaluates on them although the default is now the pads; one trained on the pads
    # (the shipped Case 1) evaluates on the pads.
    import tomllib

    from exorl import cli
    from exorl.policy_io import find_training_env, training_contact_model
    from exorl.ppo.checkpoint import load_checkpoint, save_checkpoint
    from exorl.train import to_toml

    assert exorl.resolve_config("case1")["contact"]["model"] == "compliant"
    shipped = POLICIES / "case1" / "policy.pt"
    assert training_contact_model(find_training_env(shipped)) == "compliant"
    data = load_checkpoint(shipped)
    env = tomllib.loads(data["run"]["env_toml"])
    del env["contact"]
    data["run"]["env_toml"] = to_toml(env)
    legacy = tmp_path / "legacy" / "policy.pt"
    save_checkpoint(legacy, data)
    assert training_contact_model(find_training_env(legacy, data)) == "rigid"
    for checkpoint, extra, want in ((legacy, [], "rigid"), (legacy, ["--env", "contact.model=compliant"], "compliant"),
                                    (shipped, [], "compliant")):
        out = tmp_path / f"{checkpoint.parent.name}_{want}"
        argv = ["evaluate", "--checkpoint", str(checkpoint), "--envs", "1", "--cycles", "1",
                "--out", str(out), "--no-progress", "--no-mcap", "--no-figures", *extra]
        assert cli.main(argv) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["contact_model"] == want
        assert summary["overrides"]["contact.model"] == want
