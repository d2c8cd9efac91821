"""Env-steps/s of two exorl builds, thread counts or process counts, timed in alternating slices.

On a shared, noisy machine two benchmarks run one after the other see different machines; here two
worker processes, each holding a built batch, step in turns of ``--slice-s`` seconds (0.05 unless
told: the host's share of the second core changes within half a second), so both see the same
noise. Each worker imports exorl from its own ``PYTHONPATH`` (an empty one is this checkout's
build) and steps ``--envs`` envs (16 unless told) of zero residual actions on the elastic pads, the
loop of docs/research/2026-12-21-speed-after-0004.md, which any build since bf7fde9 accepts.

usage: python scripts/paired_bench.py A B [--configs case1 case3] [--envs 16] [--slices 400] [--slice-s 0.05]
  A, B: [Nx]PYTHONPATH:THREADS, e.g. ../old/python:1 :1 (the old build against this one on one thread),
  :1 :2 (this build, one thread against two) or :1 2x:1 (one process against two processes of one
  thread each stepping at once, their env-steps summed: the machine's ceiling for two threads)
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time


def worker(config: str, threads: int, num_envs: int) -> None:
    """Steps a batch for the seconds given on each stdin line; prints env-steps and seconds."""
    import numpy as np

    import exorl

    env = exorl.make_vec(config, num_envs=num_envs, seed=0, num_threads=threads, action_mode="residual",
                         **{"contact.model": "compliant"})
    env.reset(seed=0)
    zeros = np.zeros((num_envs, 8), np.float32)
    for _ in range(5):
        env.step(zeros)
    print("ready", flush=True)
    for line in sys.stdin:
        steps, start = 0, time.perf_counter()
        while time.perf_counter() - start < float(line):
            env.step(zeros)
            steps += num_envs
        print(steps, time.perf_counter() - start, flush=True)


def start(spec: str, config: str, num_envs: int) -> list[subprocess.Popen]:
    """The workers for ``[Nx]PYTHONPATH:THREADS``, ready to step."""
    count, spec = re.fullmatch(r"(?:(\d+)x)?(.*)", spec).groups()
    path, threads = spec.rsplit(":", 1)
    env = dict(os.environ, PYTHONPATH=os.path.abspath(path)) if path else dict(os.environ)
    procs = [subprocess.Popen([sys.executable, __file__, "--worker", config, threads, str(num_envs)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
             for _ in range(int(count or 1))]
    for p in procs:
        if p.stdout.readline().strip() != "ready":
            raise SystemExit(f"worker {spec} for {config} did not start")
    return procs


def turn(procs: list[subprocess.Popen], slice_s: float) -> tuple[int, float]:
    """One turn of ``procs`` stepping at once: their env-steps summed and their mean seconds."""
    for p in procs:
        p.stdin.write(f"{slice_s}\n")
        p.stdin.flush()
    results = [p.stdout.readline().split() for p in procs]
    return sum(int(steps) for steps, _ in results), sum(float(s) for _, s in results) / len(procs)


def compare(a: str, b: str, config: str, num_envs: int, slices: int, slice_s: float) -> str:
    """One table row: both rates over all slices, their ratio and the spread of the slices' ratios."""
    groups = [start(a, config, num_envs), start(b, config, num_envs)]
    totals = [[0, 0.0], [0, 0.0]]
    ratios = []
    for i in range(slices):
        rate = [0.0, 0.0]
        for k in (0, 1) if i % 2 == 0 else (1, 0):
            steps, seconds = turn(groups[k], slice_s)
            totals[k][0] += steps
            totals[k][1] += seconds
            rate[k] = steps / seconds
        ratios.append(rate[1] / rate[0])
    for p in groups[0] + groups[1]:
        p.stdin.close()
        p.wait()
    ra, rb = (steps / seconds for steps, seconds in totals)
    ratios.sort()
    q = len(ratios) // 4
    return (f"| {config} | {a} | {ra:,.0f} | {b} | {rb:,.0f} | {rb / ra:.2f}x | "
            f"{ratios[q]:.2f}-{ratios[len(ratios) - 1 - q]:.2f} |")


def main() -> int:
    if sys.argv[1:2] == ["--worker"]:
        worker(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
        return 0
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a", help="[Nx]PYTHONPATH:THREADS of the first build")
    p.add_argument("b", help="[Nx]PYTHONPATH:THREADS of the second build")
    p.add_argument("--configs", nargs="+", default=["case1", "case3"])
    p.add_argument("--envs", type=int, default=16, help="envs of each batch")
    p.add_argument("--slices", type=int, default=400, help="turns each")
    p.add_argument("--slice-s", type=float, default=0.05, help="seconds per turn")
    args = p.parse_args()
    print(f"{args.envs} envs, elastic pads, {args.slices} turns of {args.slice_s} s each")
    print("| preset | A | A env-steps/s | B | B env-steps/s | B / A | slices' B / A, quartiles |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for config in args.configs:
        print(compare(args.a, args.b, config, args.envs, args.slices, args.slice_s), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
