"""exorl on a real Ray cluster started by the tests (head node on loopback, 2 worker processes):
the update of 2 workers equals the single-process one, a killed worker is restarted and training
goes on, a sharded evaluation gives the unsharded summary, and `exorl train --ray` runs and resumes."""

import json
import os
import signal
import threading

import numpy as np
import pytest
import torch

ray = pytest.importorskip("ray")

import exorl  # noqa: E402
from exorl.cli import main  # noqa: E402
from exorl.distributed import LOCAL  # noqa: E402
from exorl.distributed.training import RaySampling  # noqa: E402
from exorl.ppo import OnPolicyRunner, PPOConfig  # noqa: E402
from exorl.ppo.checkpoint import latest_checkpoint  # noqa: E402

SETTING = dict(motion="stand", episode_cycles=1, randomization="train", perturbation_scale=1.0,
               action_mode="residual")
WORKERS, ENVS_PER_WORKER, STEPS = 2, 4, 32


@pytest.fixture(scope="module", autouse=True)
def cluster():
    """A Ray head node on loopback with 2 CPUs: room for 2 single-CPU workers."""
    ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False)
    yield
    ray.shutdown()


def config(updates: int, steps: int = STEPS) -> PPOConfig:
    n = WORKERS * ENVS_PER_WORKER
    return PPOConfig(num_envs=n, total_steps=updates * n * steps, rollout_size=n * steps, minibatch_size=64,
                     num_epochs=2, actor_hidden=(32, 32), critic_hidden=(32, 32), init_log_std=-1.0,
                     learning_rate=1e-3, seed=5, env=SETTING)


def spaces_env(cfg: PPOConfig):
    return exorl.make_vec("case1", num_envs=1, seed=cfg.seed, **cfg.env)


def test_two_workers_train_the_same_update_as_one_process_with_all_envs(tmp_path):
    cfg = config(2)
    local = OnPolicyRunner(exorl.make_vec("case1", num_envs=cfg.num_envs, seed=cfg.seed, num_threads=1, **cfg.env),
                           cfg, tmp_path / "local", progress=False)
    one = local.learn()
    sampling = RaySampling(LOCAL, "case1", cfg, WORKERS)
    try:
        remote = OnPolicyRunner(spaces_env(cfg), cfg, tmp_path / "ray", progress=False, sampling=sampling)
        two = remote.learn()
    finally:
        sampling.close()
    assert two["num_updates"] == one["num_updates"] == 2
    for (name, a), b in zip(local.model.named_parameters(), remote.model.parameters()):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6, msg=name)
    assert local.normalizer.count.item() == remote.normalizer.count.item() == 2 * cfg.rollout_size + cfg.num_envs
    torch.testing.assert_close(local.normalizer.mean, remote.normalizer.mean, rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(local.normalizer.var, remote.normalizer.var, rtol=1e-12, atol=1e-12)
    for name in ("obs", "actions", "rewards", "terminated", "truncated", "advantages"):
        torch.testing.assert_close(getattr(local.storage, name), getattr(remote.storage, name), msg=name)
    np.testing.assert_allclose(np.array(local.episodes.finished), np.array(remote.episodes.finished), rtol=1e-5)
    assert local.storage.terminated.any(), "some episodes end, so autoreset seeds are compared too"
    for key in ("policy_loss", "value_loss", "approx_kl", "return", "fall_rate"):
        assert two[key] == pytest.approx(one[key], rel=1e-5), key


def test_a_killed_worker_is_restarted_and_training_goes_on(tmp_path):
    cfg = config(3, steps=96)
    messages: list[str] = []
    sampling = RaySampling(LOCAL, "case1", cfg, WORKERS, log=messages.append)
    pids = sampling.worker_pids()
    killed = threading.Event()

    def kill_before_the_next_rollout(runner, scalars):
        if runner.num_updates == 1:  # the second rollout starts as soon as this returns
            os.kill(pids[1], signal.SIGKILL)
            killed.set()

    try:
        runner = OnPolicyRunner(spaces_env(cfg), cfg, tmp_path, progress=False, sampling=sampling,
                                on_update=kill_before_the_next_rollout)
        out = runner.learn()
        new_pids = sampling.worker_pids()
    finally:
        sampling.close()
    assert killed.is_set()
    assert out["num_updates"] == 3 and out["global_step"] == cfg.total_steps and not out["interrupted"]
    assert sampling.restarts == 1 and new_pids[0] == pids[0] and new_pids[1] != pids[1]
    assert len(messages) == 1 and "worker 1 (envs 4..7) was restarted during update 2" in messages[0]
    assert torch.isfinite(torch.cat([p.flatten() for p in runner.model.parameters()])).all()


def test_sharded_evaluation_gives_the_unsharded_summary(tmp_path):
    args = ["evaluate", "--controller", "pd-reference", "--config", "case2", "--envs", "64", "--cycles", "1",
            "--perturbation-scale", "3", "--no-figures", "--no-progress", "--threads", "2"]
    assert main([*args, "--out", str(tmp_path / "one"), "--no-mcap"]) == 0
    assert main([*args, "--out", str(tmp_path / "sharded"), "--ray", "--workers", "2"]) == 0
    one, sharded = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "sharded"))
    one.pop("rollout_wall_s"), sharded.pop("rollout_wall_s")
    assert 0 < one["falls"] < 64, "some episodes fall and some do not"
    assert sharded == one
    assert (tmp_path / "sharded" / "rollout.mcap").stat().st_size > 0  # environment 0's log, from shard 0


def test_train_cli_on_ray_writes_the_run_folder_and_resumes(tmp_path, capsys):
    out = tmp_path / "run"
    tiny = ["--no-progress", "--env", "episode_cycles=1", "--ppo", "rollout_size=256", "minibatch_size=128",
            "num_epochs=1", "actor_hidden=[32, 32]", "critic_hidden=[32, 32]", "--curve-every", "1"]
    assert main(["train", *tiny, "--ray", "--workers", "2", "--envs-per-worker", "4", "--total-steps", "512",
                 "--out", str(out)]) == 0
    assert latest_checkpoint(out).name == "model_000002.pt"
    assert {"config.toml", "curve.csv"} <= {p.name for p in out.iterdir()}
    assert main(["train", "--out", str(out), "--resume", "--ray", "--workers", "2", "--total-steps", "768",
                 "--no-progress"]) == 0
    final = torch.load(latest_checkpoint(out), weights_only=True)
    assert (final["num_updates"], final["global_step"], final["config"]["num_envs"]) == (3, 768, 8)
    err = capsys.readouterr().err
    assert "sampling on 2 Ray workers x 4 envs" in err and "resuming" in err
    rows = (out / "curve.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == [1, 2, 3]
    assert np.isfinite(final["obs_normalizer"]["var"].numpy()).all()
