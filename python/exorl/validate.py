"""`exorl validate`: picks a run's checkpoint on validation episodes, never on the test seed.

Every ``--every``-th ``model_<updates>.pt`` of the run (the last one always) and, with
``--baseline``, plain PD tracking are evaluated on the ``validation`` protocol of presets.toml
(training ranges, seed 7) or another one; each evaluation lands in ``<out>/<name>/summary.json``
and one row each is printed and kept in ``<out>/validation.json``: fall rate, each foot's CoP-in-S
fraction, mean reward, the largest joint torque, the largest median first-cycle peak and the RMS
tracking error. The pick follows ``--rule`` (``RULES``): ``balance`` takes the checkpoint with the
fewest falls, among those the highest CoP-in-S fraction of both feet, then the highest mean
reward; ``tracking`` (Case 1) takes, among the checkpoints no worse than PD tracking on falls, each
foot's CoP in S, tracking error, largest torque and median peak, the lowest tracking error.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from exorl.atomic import write_atomic
from exorl.evaluate import EvaluateOptions, EvaluationError, summary_of
from exorl.policy_io import find_training_env
from exorl.ppo.checkpoint import checkpoints


#: The pick rules of ``--rule``, each with what it asks.
RULES = {
    "balance": "the fewest falls, then the highest CoP in S of both feet, then the highest reward",
    "tracking": "no worse than PD tracking on falls, each foot's CoP in S, RMS tracking error, largest "
                "torque and median peak, then the lowest tracking error (needs the baseline)",
}


@dataclass
class ValidateOptions:
    """Pick a run's checkpoint on validation episodes: evaluate its checkpoints (and PD tracking)
    on a protocol and print one row each with the pick."""

    run: str = field(metadata={"help": "run folder with model_<updates>.pt checkpoints", "positional": True})
    every: int = field(default=1, metadata={"help": "evaluate every N-th checkpoint (the last one always)"})
    protocol: str = field(default="validation", metadata={"help": "evaluation protocol of presets.toml"})
    out: str | None = field(default=None, metadata={"help": "folder of the evaluations (default RUN/validation)"})
    perturbation_scale: float | None = field(default=None, metadata={"help": "scale of the pushes; default: the preset's"})
    env: list[str] = field(default_factory=list, metadata={"help": "further env overrides KEY=VALUE"})
    envs: int | None = field(default=None, metadata={"help": "environments, over the protocol's"})
    cycles: int | None = field(default=None, metadata={"help": "squat cycles per episode, over the protocol's"})
    baseline: bool = field(default=True, metadata={"help": "also evaluate plain PD tracking (pd-reference)"})
    rule: str = field(default="balance", metadata={"help": "how to pick: " + "; ".join(f"{k}: {v}" for k, v in RULES.items())})


def row(name: str, s: dict[str, Any]) -> dict[str, Any]:
    """The validation row of one evaluation's summary ``s``."""
    cop, rms = s["cop_in_region_fraction"], s["rms_tracking_error"]
    return {"name": name, "fall_rate": s["fall_rate"], "cop_left": cop["left"], "cop_right": cop["right"],
            "cop_both": cop["both"], "reward_mean": s["reward_mean"],
            "largest_torque_Nm": max(s["peak_abs_torque"]["overall"]["max"].values()),
            "median_peak_Nm": max(s["peak_abs_torque"]["first_cycle"]["median_env"].values()),
            "rms_tracking_error": sum(rms.values()) / len(rms)}


def pick(rows: list[dict[str, Any]], rule: str = "balance", baseline: dict[str, Any] | None = None) -> dict[str, Any] | None:
    """The row of ``rows`` that ``rule`` picks (``RULES``), or None when no row meets it; the
    ``tracking`` rule compares each row with ``baseline``, PD tracking's row (required there)."""
    if rule == "balance":
        return min(rows, key=lambda r: (r["fall_rate"], -r["cop_both"], -r["reward_mean"]))
    lower = ("fall_rate", "rms_tracking_error", "largest_torque_Nm", "median_peak_Nm")
    fit = [r for r in rows if all(r[k] <= baseline[k] for k in lower)
           and all(r[k] >= baseline[k] for k in ("cop_left", "cop_right"))]
    return min(fit, key=lambda r: r["rms_tracking_error"], default=None)


def run(opts: ValidateOptions) -> int:
    """Evaluate, print the rows and the pick, and write ``validation.json``."""
    if opts.every < 1:
        raise EvaluationError("--every must be >= 1")
    if opts.rule not in RULES:
        raise EvaluationError(f"unknown --rule {opts.rule!r}: one of {', '.join(RULES)}")
    if opts.rule != "balance" and not opts.baseline:
        raise EvaluationError(f"--rule {opts.rule} compares with PD tracking: drop --no-baseline")
    found = checkpoints(opts.run)
    if not found:
        raise EvaluationError(f"no model_<updates>.pt checkpoints in {opts.run}")
    chosen = found[opts.every - 1::opts.every]
    if chosen[-1:] != found[-1:]:
        chosen.append(found[-1])
    out = Path(opts.out or Path(opts.run) / "validation")
    common = dict(protocol=opts.protocol, perturbation_scale=opts.perturbation_scale, env=list(opts.env),
                  envs=opts.envs, cycles=opts.cycles, figures=False, mcap=False, progress=False)
    runs = [(p.stem, dict(checkpoint=str(p))) for p in chosen]
    if opts.baseline:
        preset = find_training_env(chosen[-1]).config
        runs.insert(0, ("pd-reference", dict(controller="pd-reference", config=preset)))
    rows = []
    print(f"{'controller':<20} {'falls':>6} {'CoP in S l / r / both':>24} {'reward':>7} {'max |tau|':>9}"
          f" {'median peak':>11} {'RMS error':>9}")
    for name, kw in runs:
        r = row(name, summary_of(EvaluateOptions(out=str(out / name), **common, **kw)))
        rows.append(r)
        print(f"{name:<20} {r['fall_rate']:>6.3f} {r['cop_left']:>8.3f} {r['cop_right']:>6.3f} {r['cop_both']:>6.3f}"
              f" {r['reward_mean']:>7.3f} {r['largest_torque_Nm']:>9.2f} {r['median_peak_Nm']:>11.2f}"
              f" {r['rms_tracking_error']:>9.6f}", flush=True)
    base = rows[0] if opts.baseline else None
    best = pick([r for r in rows if r is not base], opts.rule, base)
    write_atomic(out / "validation.json", lambda f: f.write(json.dumps(
        {"protocol": opts.protocol, "rule": opts.rule, "rows": rows, "pick": best and best["name"]},
        indent=2).encode() + b"\n"))
    if best is None:
        print(f"pick: none; no checkpoint meets the {opts.rule} rule ({RULES[opts.rule]})")
        return 1
    print(f"pick: {best['name']} ({RULES[opts.rule]})")
    return 0

