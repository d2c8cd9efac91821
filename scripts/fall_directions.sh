#!/usr/bin/env bash
# Where falls tip, controller by controller: the success test's episodes (200 envs, testing ranges,
# 3 cycles, seed 2024) of CONFIG at perturbation SCALE for PD tracking at the paper's gains, at
# twice and at half of them, and for the shipped Case 1 and Case 2 policies. One row each: fall
# rate, then the falls over a side edge of the support of both feet (left + right), over a front
# or back edge, over a corner, and airborne (`falls_by_direction` of summary.json). Folders land
# in OUT/<controller>.
# usage: scripts/fall_directions.sh CONFIG SCALE OUT
set -euo pipefail
cd "$(dirname "$0")/.."
config=$1; scale=$2; out=$3
common=(--config "$config" --perturbation-scale "$scale" --envs 200 --randomization test --cycles 3 --seed 2024
        --no-figures --no-mcap --no-progress)
row() {
  .venv/bin/python -c "import json,sys; d=json.load(open(sys.argv[1])); b=d['falls_by_direction']; \
side=b['left']+b['right']; sag=b['forward']+b['backward']; corner=sum(v for k,v in b.items() if '-' in k); \
print(f\"{sys.argv[2]:<26} falls {d['fall_rate']:.3f}  sideways {side:3d}  forward/backward {sag:3d}  corner {corner:3d}  airborne {b['airborne']}\")" \
    "$1/summary.json" "$2"
}
run() {  # name, evaluate options
  local name=$1; shift
  .venv/bin/exorl evaluate --out "$out/$name" "${common[@]}" "$@" > /dev/null
  row "$out/$name" "$name"
}
run pd-reference --controller pd-reference
run pd-reference_kp1800_kv80 --controller pd-reference --env pd.kp=1800 pd.kv=80
run pd-reference_kp450_kv20 --controller pd-reference --env pd.kp=450 pd.kv=20
run case1 --checkpoint policies/case1/policy.pt
run case2 --checkpoint policies/case2/policy.pt
