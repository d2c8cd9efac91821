#!/usr/bin/env bash
# Sets everything up: a virtual environment (.venv, or $EXORL_VENV) with exorl built from source
# (the Rust core in release mode, through maturin) and every Python dependency, test tools included.
# The dependencies are about 3 GB of wheels (torch's CUDA libraries among them), so an interrupted
# download is retried: pip resumes it a few times, and the whole install, which starts it afresh, is
# tried up to four times.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${EXORL_VENV:-.venv}
python3 -m venv "$venv"
pip=("$venv/bin/python" -m pip install -q --retries 10 --timeout 60)
"${pip[@]}" --upgrade pip
for attempt in 1 2 3 4; do
    "${pip[@]}" --resume-retries 5 -e '.[test]' && exit 0
    echo "setup: pip install failed (attempt $attempt of 4)" >&2
    sleep 10
done
exit 1
