#!/usr/bin/env bash
# Scale benchmark, then scipy's linear_sum_assignment on the same matrices.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo bench --bench scale
python3 -m venv target/bench-venv
target/bench-venv/bin/pip install --quiet numpy scipy
target/bench-venv/bin/python benches/scipy_lsap.py
