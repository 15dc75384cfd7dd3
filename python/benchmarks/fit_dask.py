"""Wall time of a joint fit locally and with its starts on a Dask LocalCluster.

The fit of ``fixtures/kfs/OE9.csv`` and ``fixtures/kfs-triaxial/TMD14.csv`` with
``fixtures/kfs/fit-3d.toml`` (four starts, Lebedev 590 with the octant reduction), run locally
(the starts on this process's threads) and with one task per start on a LocalCluster of
``--workers`` single-threaded worker processes; checks that both give the same parameters.

    target/venv/bin/python python/benchmarks/fit_dask.py [--workers 2] [--repeats 1]
"""

import argparse
import statistics
import time
from pathlib import Path

import distributed

import gma

ROOT = Path(__file__).resolve().parents[2]
DATA = [ROOT / "fixtures" / "kfs" / "OE9.csv", ROOT / "fixtures" / "kfs-triaxial" / "TMD14.csv"]
CONFIG = ROOT / "fixtures" / "kfs" / "fit-3d.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    local, remote = [], []
    with (
        distributed.LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        for _ in range(args.repeats):
            t = time.perf_counter()
            a = gma.fit(DATA, CONFIG)
            local.append(time.perf_counter() - t)
            t = time.perf_counter()
            b = gma.fit(DATA, CONFIG, client=client)
            remote.append(time.perf_counter() - t)
            same = [p["value"] for p in a["parameters"]] == [p["value"] for p in b["parameters"]]
            print(
                f"local {local[-1]:.1f} s ({a['n_simulations']} simulations), "
                f"dask {remote[-1]:.1f} s ({b['n_simulations']} simulations), same: {same}"
            )
    print(
        f"median: local {statistics.median(local):.1f} s, "
        f"dask ({args.workers} workers) {statistics.median(remote):.1f} s"
    )


if __name__ == "__main__":
    main()
