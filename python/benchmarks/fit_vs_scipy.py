"""The anchor of ``gma fit``: SciPy's ``least_squares`` on the same problem.

For each KFS test of ``fixtures/kfs/``: ``gma.fit`` with the default configuration
(``fixtures/kfs/fit.toml``: six free parameters, six seeded starts, N_θ = 360, max_step 2e-4),
and SciPy's trust-region reflective ``least_squares`` driving exactly the same residual
function (``gma.FitProblem.residuals``), in the same coordinates (log for positive
parameters), with the same bounds, the same loss and the same six start points. Prints, per
test, both RMS values, both simulation counts and both wall times; ``--json`` writes them.

    target/venv/bin/python python/benchmarks/fit_vs_scipy.py [--tests OE6 OE9] [--json out.json]
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

import gma

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "fixtures" / "kfs" / "fit.toml"


def scipy_fit(data: Path) -> dict:
    problem = gma.FitProblem(data, CONFIG)
    coords = problem.coordinates()
    loss, f_scale = problem.loss

    def values(x: np.ndarray) -> np.ndarray:
        return np.array(
            [
                np.exp(xi) if c["space"] == "log" else xi * c["scale"]
                for xi, c in zip(x, coords, strict=True)
            ]
        )

    def bound(v: float, c: dict) -> float:
        if c["space"] == "log":
            return np.log(v) if v > 0 else -np.inf
        return v / c["scale"]

    lower = [bound(c["lower"], c) for c in coords]
    upper = [bound(c["upper"], c) for c in coords]

    def residuals(x: np.ndarray) -> np.ndarray:
        try:
            return problem.residuals(values(x))
        except (ValueError, gma.RunError):
            # A failed simulation: a large residual, as a rejected step.
            return np.full(problem.n_residuals, 1.0)

    best = None
    start = time.perf_counter()
    for x0 in problem.start_points():
        x0 = np.clip(x0, lower, upper)
        r = least_squares(
            residuals,
            x0,
            bounds=(lower, upper),
            method="trf",
            loss=loss,
            f_scale=f_scale,
            x_scale="jac",
        )
        if best is None or r.cost < best.cost:
            best = r
    wall = time.perf_counter() - start
    rms = float(np.sqrt(np.mean(residuals(best.x) ** 2)))
    return {"rms_void_ratio": rms, "n_simulations": problem.simulations, "wall_s": wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tests", nargs="*", default=["OE1", "OE4", "OE6", "OE9", "OE12"])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = []
    print(
        f"{'test':6} {'rms gma':>10} {'rms scipy':>10} {'sims gma':>9} {'sims scipy':>10} "
        f"{'wall gma (s)':>12} {'wall scipy (s)':>14}"
    )
    for test in args.tests:
        data = ROOT / "fixtures" / "kfs" / f"{test}.csv"
        start = time.perf_counter()
        ours = gma.fit(data, CONFIG)
        ours_wall = time.perf_counter() - start
        theirs = scipy_fit(data)
        row = {
            "test": test,
            "gma": {
                "rms_void_ratio": ours["rms_void_ratio"],
                "n_simulations": ours["n_simulations"],
                "wall_s": ours_wall,
            },
            "scipy": theirs,
        }
        rows.append(row)
        print(
            f"{test:6} {ours['rms_void_ratio']:10.5f} {theirs['rms_void_ratio']:10.5f} "
            f"{ours['n_simulations']:9d} {theirs['n_simulations']:10d} "
            f"{ours_wall:12.2f} {theirs['wall_s']:14.2f}",
            flush=True,
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
