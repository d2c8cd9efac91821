#!/usr/bin/env bash
# Ships a trained run as a policy folder: policies/<name>/ with the checkpoint slimmed of its
# optimiser state (policy.pt), the run's resolved config (config.toml), the ONNX export and the
# evaluation of the paper's success test (summary.json and figures).
# usage: scripts/ship_policy.sh NAME CHECKPOINT [evaluate options...]
set -euo pipefail
cd "$(dirname "$0")/.."
name=$1; ckpt=$2; shift 2
dest=policies/$name
mkdir -p "$dest"
cp "$(dirname "$ckpt")/config.toml" "$dest/config.toml"
.venv/bin/python - "$ckpt" "$dest/policy.pt" <<'PY'
import sys, torch
from exorl.ppo.checkpoint import save_checkpoint
data = torch.load(sys.argv[1], weights_only=True)
data.pop("optimizer", None)
save_checkpoint(sys.argv[2], data)
PY
.venv/bin/exorl export --checkpoint "$dest/policy.pt" --onnx "$dest/policy.onnx"
.venv/bin/exorl evaluate --checkpoint "$dest/policy.pt" --out "$dest/eval" --envs 200 --randomization test --cycles 3 --seed 2024 --no-progress "$@"
cp "$dest/eval/summary.json" "$dest/summary.json"
