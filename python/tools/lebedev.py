"""Writes gma's Lebedev tables (crates/gma-homogenizer/data/lebedev/) from SciPy.

Each rule of `scipy.integrate.lebedev_rule` (SciPy >= 1.15) whose weights are all positive is
written to `lebedev_NNNN.txt` (NNNN = number of points), one node a line as `n1 n2 n3 weight`
in the shortest text that reads back to the same float64 (`repr`), after a `#` header naming
the SciPy version and call. This is the node file format of `docs/sphere.md`. Rules with a
negative weight are reported and not written. SciPy's weights sum to 4π (dΩ, no 1/4π); the
script checks this and stops if they do not.

Run from the repository root, in a venv with SciPy (never the system Python):

    python python/tools/lebedev.py            # writes the tables
    python python/tools/lebedev.py --check    # compares the committed tables, writes nothing
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import scipy
from scipy.integrate import lebedev_rule

#: SciPy's orders (the polynomial degree each rule integrates exactly), see its docstring.
ORDERS = (
    *(3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31, 35),
    *(41, 47, 53, 59, 65, 71, 77, 83, 89, 95, 101, 107, 113, 119, 125, 131),
)
OUT = Path(__file__).resolve().parents[2] / "crates" / "gma-homogenizer" / "data" / "lebedev"


def table(order: int) -> tuple[str, int, int]:
    """The text of one rule, its number of points and its number of non-positive weights."""
    x, w = lebedev_rule(order)
    points = len(w)
    total = math.fsum(float(v) for v in w)
    if abs(total - 4 * math.pi) > 1e-14 * 4 * math.pi:
        sys.exit(f"order {order}: weights sum to {total!r}, expected 4π; scale them first")
    norms = np.abs(np.sqrt((x * x).sum(axis=0)) - 1.0).max()
    if norms > 1e-15:
        sys.exit(f"order {order}: a direction's norm differs from 1 by {norms:e}")
    lines = [
        f"# Lebedev rule: {points} points, degree {order}, weights sum to 4π.",
        f"# scipy.integrate.lebedev_rule({order}), SciPy {scipy.__version__};"
        " written by python/tools/lebedev.py.",
        "# n1 n2 n3 weight",
    ]
    lines += [
        f"{float(a)!r} {float(b)!r} {float(c)!r} {float(v)!r}"
        for a, b, c, v in zip(x[0], x[1], x[2], w, strict=True)
    ]
    return "\n".join(lines) + "\n", points, int((w <= 0).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    stale = []
    for order in ORDERS:
        text, points, negative = table(order)
        path = OUT / f"lebedev_{points:04}.txt"
        if negative:
            print(f"refused: {points} points (degree {order}), {negative} non-positive weights")
            continue
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(path.name)
        else:
            path.write_text(text)
        print(f"{'checked' if args.check else 'wrote'} {path.name}: degree {order}")
    if stale:
        sys.exit(f"stale or missing: {', '.join(stale)}")


if __name__ == "__main__":
    main()
