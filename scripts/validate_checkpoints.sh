#!/usr/bin/env bash
# Picks a run's checkpoint on validation episodes: every EVERY-th model_*.pt of RUN (default all;
# and the pd-reference baseline) through `exorl evaluate` on the *training* randomization ranges
# with validation seed 7 (never the test seed 2024 of the success test), 100 envs, 3 cycles; later
# evaluate options override these. Prints one row per controller: fall rate, the CoP-in-S fraction
# of both feet, the mean reward and the largest joint torque over all envs; the validation folders
# land in RUN/validation/ (or $VALIDATION_OUT).
# usage: [VALIDATION_OUT=DIR] scripts/validate_checkpoints.sh RUN [EVERY [evaluate options...]]
set -euo pipefail
cd "$(dirname "$0")/.."
run=$1; every=${2:-1}; shift $(( $# < 2 ? $# : 2 ))
out=${VALIDATION_OUT:-$run/validation}
mkdir -p "$out"
common=(--envs 100 --randomization train --cycles 3 --seed 7 --no-figures --no-mcap --no-progress "$@")
row() {
  .venv/bin/python -c "import json,sys; d=json.load(open(sys.argv[1])); c=d['cop_in_region_fraction']; \
print(f\"{sys.argv[2]:<24} falls {d['fall_rate']:.3f}  CoP in S {c['left']:.3f} / {c['right']:.3f} / {c['both']:.3f}  reward {d['reward_mean']:.3f}  peak torque {max(d['peak_abs_torque']['overall']['max'].values()):.0f} N m\")" \
    "$1/summary.json" "$2"
}
config=$(.venv/bin/python -c "import sys,tomllib; print(tomllib.load(open(sys.argv[1],'rb'))['run']['config'])" "$run/config.toml")
.venv/bin/exorl evaluate --controller pd-reference --config "$config" --out "$out/pd-reference" "${common[@]}" > /dev/null
row "$out/pd-reference" pd-reference
i=0
for ckpt in "$run"/model_*.pt; do
  i=$((i + 1)); (( i % every == 0 )) || continue
  name=$(basename "$ckpt" .pt)
  .venv/bin/exorl evaluate --checkpoint "$ckpt" --out "$out/$name" "${common[@]}" > /dev/null
  row "$out/$name" "$name"
done
