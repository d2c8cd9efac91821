#!/usr/bin/env bash
# The whole test suite: the Rust core's physics and CoP tests, then the Python system tests.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test -p exo_core
.venv/bin/python -m pytest -q
