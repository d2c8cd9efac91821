"""Headline figures of the success test's episodes under a set of physics conditions, as a table.

Runs `exorl evaluate` (200 envs, testing ranges, 3 cycles, seed 2024; no figures, no MCAP) for
each row of a study and prints one Markdown table; each evaluation's summary.json lands in
OUT/<study>/<row>/.

Studies:
- ``motor``: how often and by how much any joint applied more than its motor's limit, for the
  Case 2 success test at 1.0x, 1.75x and 2.0x pushes and the Case 3 test, with PD tracking and the
  shipped policies, on the contact model each shipped policy was trained on (``--contact``).
- ``pads``: PD tracking's headline figures (Case 1; Case 2 at 1.0x and 1.75x; Case 3) with the
  elastic pads' stiffnesses at 0.5x, 1x and 2x their presets (dampings scaled by the square root,
  keeping each pad's damping ratio).
- ``success``: the shipped policies against PD tracking on every condition of their success test
  (docs/reproduction.md): Case 1; Case 2 at 1.0x, 1.75x and 2.0x pushes of 25 ms, of 50 ms and of
  the authors' smoothed schedule (``case2_smooth``); Case 3 with the human's masses at 1.0x, 0.8x
  and 1.2x. ``--cases`` keeps the rows of some cases, in any study.

usage: python scripts/physics_table.py {motor,pads,success} OUT [--contact rigid|compliant] [--cases case1 ...]
                                        [--envs N] [--reuse]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import exorl
from exorl.evaluate import EvaluateOptions, summary_of
from exorl.validate import row

#: The success protocol of presets.toml, without figures or MCAP.
SUCCESS = dict(protocol="success", figures=False, mcap=False, progress=False)
CONTACT_KEYS = ("normal_stiffness", "normal_damping", "shear_stiffness", "shear_damping")


def evaluate(out: Path, **kw) -> dict:
    """One evaluation into ``out`` (quiet); its summary."""
    return summary_of(EvaluateOptions(out=str(out), **(SUCCESS | kw)))


def motor_rows(contact: str) -> list[tuple[str, dict]]:
    """(row name, evaluate options) of the motor-limit study."""
    env = [f"contact.model={contact}"]
    rows = []
    for scale in (1.0, 1.75, 2.0):
        rows.append((f"case2 {scale}x pd-reference", dict(controller="pd-reference", config="case2",
                                                          perturbation_scale=scale, env=env)))
        rows.append((f"case2 {scale}x policy", dict(checkpoint="policies/case2/policy.pt",
                                                    perturbation_scale=scale, env=env)))
    rows.append(("case3 pd-reference", dict(controller="pd-reference", config="case3", env=env)))
    rows.append(("case3 policy", dict(checkpoint="policies/case3/policy.pt", env=env)))
    return rows


def pad_rows() -> list[tuple[str, dict]]:
    """(row name, evaluate options) of the pad-stiffness study."""
    base = exorl.resolve_config("case1")["contact"]
    rows = []
    for k in (0.5, 1.0, 2.0):
        env = ["contact.model=compliant"] + [
            f"contact.{key}={base[key] * (k if 'stiffness' in key else k ** 0.5)}" for key in CONTACT_KEYS]
        for name, kw in (("case1", {}), ("case2 1.0x", dict(perturbation_scale=1.0)),
                         ("case2 1.75x", dict(perturbation_scale=1.75)), ("case3", {})):
            rows.append((f"{k}x {name}", dict(controller="pd-reference", config=name.split()[0], env=env, **kw)))
    return rows


def success_rows() -> list[tuple[str, dict]]:
    """(row name, evaluate options) of the success study, PD tracking first in each pair."""
    conditions = [("case1", "case1", {})]
    for schedule, config, env in (("25 ms", "case2", []), ("50 ms", "case2", ["perturbation.pulse_s=0.05"]),
                                  ("smooth", "case2_smooth", [])):
        for scale in (1.0, 1.75, 2.0):
            conditions.append((f"case2 {schedule} {scale}x", config, dict(perturbation_scale=scale, env=env)))
    for mass in (1.0, 0.8, 1.2):
        conditions.append((f"case3 human {mass}x", "case3", dict(env=[f"human.mass_scale={mass}"])))
    rows = []
    for name, config, kw in conditions:
        case = name.split()[0]
        rows.append((f"{name} pd-reference", dict(controller="pd-reference", config=config, **kw)))
        rows.append((f"{name} policy", dict(checkpoint=f"policies/{case}/policy.pt", config=config, **kw)))
    return rows


def motor_cells(s: dict) -> str:
    m = s["motor_limit"]
    over = round(m["steps_over_fraction"] * sum(s["episode_length_steps"]))
    return (f"{over} | {m['envs_over']} | {m['largest_excess_Nm']:.1f} | "
            f"{m['largest_ratio']:.2f} | {s['fall_rate']:.3f}")


def pad_cells(s: dict) -> str:
    cop = s["cop_in_region_fraction"]
    peaks = s["peak_abs_torque"]["first_cycle"]["median_env"]
    return (f"{s['fall_rate']:.3f} | {cop['left']:.3f} / {cop['right']:.3f} | "
            f"{max(peaks.values()):.0f} | {s['foot_squeeze']['median_abs_N']:.1f}")


def success_cells(s: dict) -> str:
    r = row("", s)
    first = s["peak_abs_torque"]["first_cycle"]["median_env"]
    return (f"{r['fall_rate']:.3f} | {r['cop_left']:.3f} / {r['cop_right']:.3f} | {r['largest_torque_Nm']:.2f} | "
            f"{r['median_peak_Nm']:.2f} | {first['knee_l']:.1f} / {first['knee_r']:.1f} | "
            f"{r['rms_tracking_error']:.4f}")


HEADERS = {
    "motor": "| run | env-control-steps over the limit (of ~72,000) | envs over | largest excess (N·m) | largest torque / limit | falls |",
    "pads": "| pad stiffness, case | falls | CoP in S (left / right) | largest median peak torque (N·m) | median squeeze (N) |",
    "success": "| condition, controller | falls | CoP in S (left / right) | largest torque, any env (N·m) "
               "| largest median peak, first cycle (N·m) | median knee peak, first cycle, left / right (N·m) "
               "| RMS tracking error, mean over joints (rad) |",
}
ROWS = {"motor": lambda a: motor_rows(a.contact), "pads": lambda a: pad_rows(), "success": lambda a: success_rows()}
CELLS = {"motor": motor_cells, "pads": pad_cells, "success": success_cells}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("study", choices=sorted(HEADERS))
    p.add_argument("out")
    p.add_argument("--contact", default="rigid", help="motor study: contact model of every row")
    p.add_argument("--cases", nargs="*", default=None, help="only the rows of these cases (any study)")
    p.add_argument("--envs", type=int, default=None, help="environments (default: the protocol's 200)")
    p.add_argument("--reuse", action="store_true", help="read a row's summary.json when OUT already holds it")
    a = p.parse_args()
    rows = [r for r in ROWS[a.study](a) if a.cases is None or r[0].split()[0] in a.cases]
    cells = CELLS[a.study]
    print(HEADERS[a.study])
    print("|" + " --- |" * (HEADERS[a.study].count("|") - 1))
    for name, kw in rows:
        folder = Path(a.out) / a.study / name.replace(" ", "_")
        done = a.reuse and (folder / "summary.json").is_file()
        s = json.loads((folder / "summary.json").read_text()) if done else evaluate(folder, envs=a.envs, **kw)
        print(f"| {name} | {cells(s)} |", flush=True)


if __name__ == "__main__":
    main()
