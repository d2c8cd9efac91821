"""`exorl bench`: env-steps per second of the batched environment, as a table and as JSON."""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np

import exorl
from exorl.config import parse_assignments


@dataclass
class BenchOptions:
    """Steps the batched env with zero residual actions (PD tracking of the squat) and times it."""

    configs: list[str] = field(default_factory=lambda: ["case1", "case3"], metadata={"help": "presets to time"})
    num_envs: list[int] = field(default_factory=lambda: [1, 4, 16, 64], metadata={"help": "batch sizes"})
    threads: list[int] = field(default_factory=lambda: [1, 0], metadata={"help": "rayon threads (0 = one per core)"})
    seconds: float = field(default=2.0, metadata={"help": "minimum timed seconds per measurement"})
    env: list[str] = field(default_factory=list, metadata={"help": "env overrides KEY=VALUE, e.g. contact.model=rigid"})
    json: bool = field(default=False, metadata={"help": "print JSON instead of a table"})
    mujoco: bool = field(default=False, metadata={"help": "time MuJoCo on the same model and squats next to exorl, "
                                                          "with a physical check of each (needs pip install 'exorl[mujoco]')"})


def measure(config: str, num_envs: int, threads: int, seconds: float, overrides: dict | None = None) -> dict:
    """Env-steps/s (each env-step is 30 physics steps) of one configuration."""
    env = exorl.make_vec(config, num_envs=num_envs, seed=0, action_mode="residual", randomization="none",
                         rsi=False, num_threads=threads, copy=False, **(overrides or {}))
    env.reset(seed=0)
    zeros = np.zeros((num_envs, 8), np.float32)
    for _ in range(10):
        env.step(zeros)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(10):
            env.step(zeros)
        steps += 10
    elapsed = time.perf_counter() - start
    used = env._core.num_threads
    env.close()
    rate = steps * num_envs / elapsed
    return {"config": config, "num_envs": num_envs, "threads": used, "env_steps_per_s": rate,
            "physics_steps_per_s": rate * 30}


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    try:
        with open("/proc/cpuinfo") as f:
            names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
    except OSError:
        names = []
    return names[0] if names else platform.processor() or platform.machine()


def run(opts: BenchOptions) -> int:
    """Runs every combination and prints the results (with `mujoco`: both engines side by side)."""
    overrides = parse_assignments(opts.env, "env")
    machine = {"cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version()}
    if opts.mujoco:
        from exorl import bench_mujoco

        result = bench_mujoco.compare(opts.configs, opts.num_envs, opts.threads, opts.seconds, overrides)
        print(json.dumps({"machine": machine, **result}, indent=2) if opts.json else
              f"machine: {machine['cpu']}, {machine['cores']} cores\n\n{bench_mujoco.markdown(result)}")
        return 0
    rows = [measure(c, n, t, opts.seconds, overrides) for c in opts.configs for t in opts.threads for n in opts.num_envs]
    if opts.json:
        print(json.dumps({"machine": machine, "results": rows}, indent=2))
        return 0
    print(f"machine: {machine['cpu']}, {machine['cores']} cores")
    print(f"{'config':>7} {'threads':>7} {'num_envs':>8} {'env-steps/s':>12} {'physics steps/s':>16}")
    for r in rows:
        print(f"{r['config']:>7} {r['threads']:>7} {r['num_envs']:>8} {r['env_steps_per_s']:12.0f} {r['physics_steps_per_s']:16.0f}")
    return 0
