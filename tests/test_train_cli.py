"""`exorl train` on the real env with tiny settings: run folder contents, Ctrl-C, kill and resume."""

import csv
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import exorl
from exorl.cli import main
from exorl.ppo.checkpoint import latest_checkpoint
from exorl.config import parse_assignments
from exorl.policy_io import load_for_env
from exorl.train import TrainOptions, plan_run

ENVS, ROLLOUT, MINIBATCH, EPOCHS = 4, 64, 32, 2
TINY = ["--num-envs", str(ENVS), "--env", "episode_cycles=1", "--no-progress",
        "--ppo", f"rollout_size={ROLLOUT}", f"minibatch_size={MINIBATCH}", f"num_epochs={EPOCHS}",
        "actor_hidden=[32, 32]", "critic_hidden=[32, 32]", "--env-threads", "1"]


POLICIES = Path(__file__).resolve().parents[1] / "policies"


def train(*args):
    return main(["train", *TINY, *map(str, args)])


def curve(out):
    with open(out / "curve.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_smoke_run_writes_config_events_curve_and_checkpoints(tmp_path):
    out = tmp_path / "run"
    assert train("--total-steps", 4 * ROLLOUT, "--out", out, "--save-every", 2, "--curve-every", 1,
                 "--env", "reward.sigma_p=3", "--seed", 7) == 0
    saved = tomllib.loads((out / "config.toml").read_text())
    assert saved["run"] == saved["run"] | {"config": "case1", "preset": "fast", "seed": 7}
    assert saved["ppo"]["num_envs"] == ENVS and saved["ppo"]["rollout_size"] == ROLLOUT
    assert saved["ppo"]["env"]["episode_cycles"] == 1 and saved["ppo"]["env"]["reward.sigma_p"] == 3
    fast = exorl.ppo_preset("fast")
    assert saved["ppo"]["env"] == fast.get("env", {}) | {"episode_cycles": 1, "reward.sigma_p": 3}
    assert saved["env"] == exorl.resolve_config("case1", num_threads=1, **saved["ppo"]["env"])
    assert saved["env"]["reward"]["sigma_p"] == 3.0 and saved["env"]["episode"]["cycles"] == 1
    assert saved["env"]["contact"]["model"] == "compliant"  # the foot contact model is on record

    assert sorted(p.name for p in out.glob("model_*.pt")) == ["model_000002.pt", "model_000004.pt"]
    data = torch.load(out / "model_000004.pt", weights_only=True)
    assert (data["global_step"], data["num_updates"]) == (4 * ROLLOUT, 4)
    assert data["run"]["config"] == "case1" and "[action]" in data["run"]["env_toml"]
    assert data["config"]["env"] == saved["ppo"]["env"] and data["timings"]["wall_s"] > 0

    acc = EventAccumulator(str(out))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    # (no episode ends within this tiny run: episode stats are checked in tests/test_ppo_runner.py)
    assert {"losses/policy", "policy/approx_kl", "reward/cop", "time/sample_fraction"} <= tags
    assert [e.step for e in acc.Scalars("losses/value")] == [ROLLOUT * k for k in (1, 2, 3, 4)]

    rows = curve(out)
    assert [int(r["update"]) for r in rows] == [1, 2, 3, 4]
    assert [int(r["samples"]) for r in rows] == [ROLLOUT * k for k in (1, 2, 3, 4)]
    assert 0 < float(rows[-1]["sample_fraction"]) < 1


def test_new_run_refuses_a_used_folder_and_resume_needs_one(tmp_path, capsys):
    out = tmp_path / "run"
    assert train("--total-steps", ROLLOUT, "--out", out) == 0
    assert train("--total-steps", ROLLOUT, "--out", out) == 2
    assert "--resume" in capsys.readouterr().err
    assert train("--out", tmp_path / "empty", "--resume") == 2
    assert "no checkpoint" in capsys.readouterr().err


def _start(out, total_steps):
    cmd = [sys.executable, "-m", "exorl.cli", "train", *TINY, "--total-steps", str(total_steps),
           "--out", str(out), "--save-every", "1", "--curve-every", "1"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path, proc, timeout=60.0):
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, f"no {path} after {timeout} s"
        time.sleep(0.05)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill"])
def test_stop_and_resume_reaches_the_same_step_count_with_continuing_counters(tmp_path, sig):
    out, total = tmp_path / "run", 12 * ROLLOUT
    proc = _start(out, 1000 * ROLLOUT)
    _wait_for(out / "model_000002.pt", proc)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    if sig == signal.SIGINT:  # Ctrl-C: saved, clean exit with the interrupt status and the time split
        assert proc.returncode == 130, stderr
        assert "interrupted" in stdout and "wall time: sampling" in stdout
    else:
        assert proc.returncode == -signal.SIGKILL
    stopped = torch.load(latest_checkpoint(out), weights_only=True)
    k = stopped["num_updates"]
    assert k >= 2 and stopped["global_step"] == k * ROLLOUT and k < 12

    # resume: options not given come from the run's config.toml; the total is raised to 12 updates
    assert main(["train", "--out", str(out), "--resume", "--total-steps", str(total), "--no-progress",
                 "--curve-every", "1"]) == 0
    final = torch.load(latest_checkpoint(out), weights_only=True)
    assert latest_checkpoint(out).name == "model_000012.pt"
    assert (final["global_step"], final["num_updates"]) == (total, 12)
    assert final["config"]["num_envs"] == ENVS and final["config"]["actor_hidden"] == [32, 32]
    # Adam's step counter went on from the stopped run's: one step per minibatch of every update
    steps = [s["step"].item() for s in final["optimizer"]["state"].values()]
    assert set(steps) == {12 * EPOCHS * ROLLOUT // MINIBATCH}
    # the normaliser kept the stopped run's samples: its own plus one reset per run
    count = final["obs_normalizer"]["count"].item()  # Ctrl-C may add a part-rollout's observations
    assert count == total + 2 * ENVS if sig == signal.SIGKILL else count >= total + 2 * ENVS
    assert final["timings"]["sample_s"] > stopped["timings"]["sample_s"]
    assert final["timings"]["wall_s"] > stopped["timings"]["wall_s"]
    # the learning curve has every update once, none from updates lost with the killed process
    rows = curve(out)
    assert [int(r["update"]) for r in rows] == list(range(1, 13))
    assert [float(r["wall_s"]) for r in rows] == sorted(float(r["wall_s"]) for r in rows)


def test_resume_refuses_changed_action_settings_and_networks(tmp_path, capsys):
    out = tmp_path / "run"
    assert train("--total-steps", ROLLOUT, "--out", out, "--env", "action_mode=residual") == 0
    assert train("--total-steps", 2 * ROLLOUT, "--out", out, "--resume", "--env", "action_mode=absolute") == 2
    assert "action.mode" in capsys.readouterr().err
    assert train("--total-steps", 2 * ROLLOUT, "--out", out, "--resume", "--ppo", "actor_hidden=[16]") == 2
    assert "does not fit" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--config", "case2"]) == 2
    assert "trained with --config 'case1'" in capsys.readouterr().err


def test_init_from_a_shipped_policy_fine_tunes_it_with_fresh_counters(tmp_path):
    shipped = POLICIES / "case1" / "policy.pt"
    out = tmp_path / "tune"
    assert main(["train", "--init-from", str(shipped), "--out", str(out), "--total-steps", "64",
                 "--num-envs", "4", "--env-threads", "1", "--no-progress", "--env", "episode_cycles=1",
                 "--ppo", "rollout_size=64", "minibatch_size=32", "num_epochs=1"]) == 0
    saved = tomllib.loads((out / "config.toml").read_text())
    assert saved["run"]["init_from"] == str(shipped) and saved["run"]["config"] == "case1"
    tuned = torch.load(out / "model_000001.pt", weights_only=True)
    assert (tuned["global_step"], tuned["num_updates"]) == (64, 1)
    # the shipped policy's residuals (about 0.01 per unit action), moved by one small update: nearer
    # to them than a fresh network's exact zero output is
    obs = exorl.make_vec("case1", num_envs=8, seed=3, randomization="train").reset(seed=3)[0]
    ship, new = (load_for_env(p, obs.shape[1], 8).act(obs) for p in (shipped, out / "model_000001.pt"))
    assert np.abs(ship).max() > 1e-3
    assert np.abs(new - ship).max() < 0.5 * np.abs(ship).max()


def test_init_from_refuses_resume_a_missing_file_and_another_action_interface(tmp_path, capsys):
    src = tmp_path / "src"
    assert train("--total-steps", ROLLOUT, "--out", src) == 0
    ckpt = src / "model_000001.pt"
    assert train("--total-steps", ROLLOUT, "--out", src, "--resume", "--init-from", ckpt) == 2
    assert "--init-from starts a new run" in capsys.readouterr().err
    assert train("--total-steps", ROLLOUT, "--out", tmp_path / "a", "--init-from", tmp_path / "none.pt") == 2
    assert "no checkpoint at" in capsys.readouterr().err
    assert train("--total-steps", ROLLOUT, "--out", tmp_path / "b", "--init-from", ckpt,
                 "--env", "action_mode=absolute") == 2
    assert "action.mode" in capsys.readouterr().err
    # a named interface key may change (a faster action filter), and only an interface key
    assert train("--total-steps", ROLLOUT, "--out", tmp_path / "f", "--init-from", ckpt,
                 "--env", "action.filter_cutoff_hz=10", "--allow-interface-change", "action.filter_cutoff_hz") == 0
    assert tomllib.loads((tmp_path / "f" / "config.toml").read_text())["env"]["action"]["filter_cutoff_hz"] == 10
    assert train("--total-steps", ROLLOUT, "--out", tmp_path / "g", "--init-from", ckpt,
                 "--allow-interface-change", "reward.w_cop") == 2
    assert "not an interface key: reward.w_cop" in capsys.readouterr().err
    assert train("--total-steps", ROLLOUT, "--out", tmp_path / "c", "--init-from", ckpt,
                 "--ppo", "actor_hidden=[16]") == 2
    assert "does not fit" in capsys.readouterr().err


def test_options_parse_json_values_and_name_the_default_folder():
    assert parse_assignments(["a=1", "b=0.5", "c=true", "d=residual", "e=[1, 2]", "f={\"x\": 1}"], "env") == {
        "a": 1, "b": 0.5, "c": True, "d": "residual", "e": [1, 2], "f": {"x": 1}}
    with pytest.raises(exorl.ConfigError, match="KEY=VALUE"):
        parse_assignments(["novalue"], "ppo")
    plan = plan_run(TrainOptions(seed=3, ppo=["learning_rate=3e-4"]))
    assert plan.out.parent.name == "runs" and plan.out.name.startswith("case1_fast_s3_")
    assert plan.cfg.learning_rate == 3e-4 and plan.cfg.seed == 3
    with pytest.raises(exorl.ConfigError, match="unknown PPO config key 'learning_rat'"):
        plan_run(TrainOptions(ppo=["learning_rat=3e-4"]))


def test_validate_picks_a_checkpoint_and_ship_writes_a_policy_folder(tmp_path):
    # A tiny run's two checkpoints on a tiny validation protocol; the pick is one of them, and
    # shipping it gives a slim, weights-only checkpoint with its config, ONNX and evaluation.
    import json

    out = tmp_path / "run"
    assert train("--total-steps", 2 * ROLLOUT, "--out", out, "--save-every", 1) == 0
    assert main(["validate", str(out), "--envs", "2", "--cycles", "1", "--no-baseline"]) == 0
    picked = json.loads((out / "validation" / "validation.json").read_text())
    assert picked["protocol"] == "validation"
    assert [r["name"] for r in picked["rows"]] == ["model_000001", "model_000002"]
    assert picked["pick"] in ("model_000001", "model_000002")
    summary = json.loads((out / "validation" / picked["pick"] / "summary.json").read_text())
    assert (summary["seed"], summary["randomization"], summary["protocol"]) == (7, "train", "validation")

    dest = tmp_path / "policies"
    ckpt = out / f"{picked['pick']}.pt"
    assert main(["ship", "tiny", str(ckpt), "--dest", str(dest), "--envs", "2", "--cycles", "1"]) == 0
    shipped = torch.load(dest / "tiny" / "policy.pt", weights_only=True)
    original = torch.load(ckpt, weights_only=True)
    assert "optimizer" not in shipped and "optimizer" in original
    assert all(torch.equal(v, original["model"][k]) for k, v in shipped["model"].items())
    assert (dest / "tiny" / "config.toml").read_text() == (out / "config.toml").read_text()
    assert (dest / "tiny" / "policy.onnx").is_file()
    summary = json.loads((dest / "tiny" / "summary.json").read_text())
    assert (summary["seed"], summary["randomization"], summary["protocol"]) == (2024, "test", "success")
    assert summary == json.loads((dest / "tiny" / "eval" / "summary.json").read_text())


def test_the_tracking_rule_picks_the_closest_tracker_no_worse_than_pd_tracking(capsys):
    # Case 1's rule: a checkpoint must match PD tracking on falls, CoP, torques and tracking, and
    # the closest tracker among those wins, even over one that tracks closer with a higher peak.
    from exorl.validate import pick

    pd = dict(name="pd-reference", fall_rate=0.0, cop_left=1.0, cop_right=1.0, cop_both=1.0, reward_mean=3.0,
              largest_torque_Nm=25.0, median_peak_Nm=21.0, rms_tracking_error=0.0446)
    rows = [pd | dict(name="a", rms_tracking_error=0.0445),
            pd | dict(name="b", rms_tracking_error=0.0440, median_peak_Nm=21.2),
            pd | dict(name="c", rms_tracking_error=0.0444, cop_left=0.999, reward_mean=3.1),
            pd | dict(name="d", rms_tracking_error=0.0447)]
    assert pick(rows, "tracking", pd)["name"] == "a"
    assert pick(rows[1:], "tracking", pd) is None
    assert pick(rows)["name"] == "c"  # the balance rule: the same falls and CoP, then reward
    assert main(["validate", "no-run-needed", "--rule", "tracking", "--no-baseline"]) == 2
    assert "--rule tracking compares with PD tracking" in capsys.readouterr().err
