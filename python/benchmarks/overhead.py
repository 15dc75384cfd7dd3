"""The Python call overhead of ``Batch.integrate`` against the same batch driven from Rust.

Usage: ``target/venv/bin/python python/benchmarks/overhead.py [--n 10000] [--n-theta 360]``

A batch of Toyoura sand points is loaded along the paper's oedometric path (point i to
G_i = 0.002 (1 + i mod 50)); the measured call integrates every point one loading step of
1e-3 further, with the tangent, and is reverted. ``gma._gma._rust_integrate_times`` times
the same call in Rust (strain already converted, no numpy arrays made), ``Batch.integrate``
from Python (argument checks, the copy in and out, the arrays). Both alternate in rounds so
that a busy machine slows both alike; medians are reported.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import gma
from gma._gma import _rust_integrate_times


def loaded_batch(n: int, n_theta: int, parallel: bool) -> tuple[gma.Batch, np.ndarray]:
    b = gma.Batch(gma.Material("toyoura", n_theta=n_theta), n, parallel=parallel)
    g = 0.002 * (1 + np.arange(n) % 50)
    for k in range(1, 11):
        e = np.zeros((n, 3))
        e[:, 1] = -g * k / 10
        b.integrate(e, tangent=False)
        b.update()
    e = np.zeros((n, 3))
    e[:, 1] = -(g + 1e-3)
    return b, e


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=10_000, help="points (default 10000)")
    p.add_argument("--n-theta", type=int, default=360, help="N_theta (default 360)")
    p.add_argument("--rounds", type=int, default=7, help="alternating rounds (default 7)")
    p.add_argument("--repeats", type=int, default=5, help="calls per round (default 5)")
    p.add_argument("--sequential", action="store_true", help="points on one thread")
    a = p.parse_args()
    b, e = loaded_batch(a.n, a.n_theta, not a.sequential)
    rust: list[float] = []
    python: list[float] = []
    for _ in range(a.rounds):
        rust += _rust_integrate_times(b, e, a.repeats)
        for _ in range(a.repeats):
            start = time.perf_counter()
            b.integrate(e)
            python.append(time.perf_counter() - start)
            b.revert()
    r, py = statistics.median(rust), statistics.median(python)
    updates = a.n * b.n_directions
    mode = "sequential" if a.sequential else "parallel"
    print(f"n = {a.n}, N_theta = {a.n_theta}, {mode}, {len(rust)} calls each")
    print(f"rust   median {r * 1e3:9.3f} ms  ({updates / r:.3e} direction updates/s)")
    print(f"python median {py * 1e3:9.3f} ms  ({updates / py:.3e} direction updates/s)")
    print(f"python overhead {100 * (py / r - 1):+.2f} %")


if __name__ == "__main__":
    main()
