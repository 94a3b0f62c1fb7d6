"""Time scipy.optimize.linear_sum_assignment on the matrices that
`cargo bench --bench scale` wrote to target/scale/, and print the ratio to
the Rust solver's time on the same matrix (run benches/compare_scipy.sh)."""

import json
import pathlib
import sys
import time

import numpy as np
from scipy.optimize import linear_sum_assignment

root = pathlib.Path(__file__).resolve().parent.parent / "target" / "scale"
rust = json.loads((root / "rust_times.json").read_text())
for name, rust_s in rust.items():
    raw = (root / f"{name}.bin").read_bytes()
    rows, cols = np.frombuffer(raw[:16], dtype="<u8")
    cost = np.frombuffer(raw[16:], dtype="<f8").reshape(int(rows), int(cols))
    scipy_s = float("inf")
    for _ in range(3):  # best of three, as the Rust bench does
        t = time.perf_counter()
        linear_sum_assignment(cost)
        scipy_s = min(scipy_s, time.perf_counter() - t)
    print(f"{name}: scipy {scipy_s:.3f} s, firewatch {rust_s:.3f} s (best of 3 each), scipy/firewatch = {scipy_s / rust_s:.2f}")
sys.exit(0)
