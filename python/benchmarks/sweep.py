"""The wall time of a parameter sweep on a Dask LocalCluster against the same sweep run
sequentially in this process, and a check that both give the same results.

Usage: ``target/venv/bin/python python/benchmarks/sweep.py [--workers 2] [--n-theta 3600]``

The scene is the paper's Fig. 11 protocol (two cycles to G = 0.1, unloading to S22 = 0) at
the given N_θ; the grid is 4 values of k_c × 4 of b_c. The cluster's start and stop are timed
apart from the sweep itself.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster

import gma

SCENE = Path(__file__).resolve().parents[2] / "fixtures/scenes/fig11-two-cycles-s22-zero.toml"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--n-theta", type=int, default=3600, help="N_theta (default 3600)")
    a = p.parse_args()
    text = SCENE.read_text().replace("[[stage]]", f"[grid]\nn_theta = {a.n_theta}\n\n[[stage]]", 1)
    grid = {"k_c": list(np.linspace(2.5e8, 3.5e8, 4)), "b_c": [0.05, 0.0608, 0.07, 0.08]}
    start = time.perf_counter()
    sequential = gma.sweep(text, grid)
    t_seq = time.perf_counter() - start
    start = time.perf_counter()
    with (
        LocalCluster(n_workers=a.workers, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        ready = time.perf_counter()
        parallel = gma.sweep(text, grid, client=client)
        t_par = time.perf_counter() - ready
    t_all = time.perf_counter() - start
    n = len(sequential)
    print(f"{n} runs at N_theta = {a.n_theta}: sequential {t_seq:.2f} s ({t_seq / n:.3f} s/run)")
    print(
        f"LocalCluster({a.workers} workers): sweep {t_par:.2f} s, speed-up {t_seq / t_par:.2f}; "
        f"with the cluster's start and stop {t_all:.2f} s"
    )
    print(f"identical results: {parallel == sequential}")


if __name__ == "__main__":
    main()
