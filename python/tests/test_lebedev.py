"""The committed Lebedev tables (crates/gma-homogenizer/data/lebedev/) equal SciPy's rules.

`python/tools/lebedev.py` wrote them from `scipy.integrate.lebedev_rule`; this checks every file
against SciPy's output and that the offered set is exactly SciPy's rules with positive weights.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy import integrate  # the test extra pins SciPy >= 1.15, which has lebedev_rule

DATA = Path(__file__).resolve().parents[2] / "crates" / "gma-homogenizer" / "data" / "lebedev"

#: SciPy's orders (the degree each rule integrates exactly), from its docstring.
ORDERS = (
    *(3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31, 35),
    *(41, 47, 53, 59, 65, 71, 77, 83, 89, 95, 101, 107, 113, 119, 125, 131),
)


def read_table(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Nodes `(3, m)` and weights `(m,)` of a committed table."""
    rows = [
        [float(v) for v in line.split()]
        for line in path.read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    table = np.array(rows)
    assert table.shape[1] == 4, path.name
    return table[:, :3].T, table[:, 3]


def test_the_offered_tables_are_scipys_positive_rules():
    positive = {}
    for order in ORDERS:
        _, w = integrate.lebedev_rule(order)
        if (w > 0).all():
            positive[len(w)] = order
    committed = sorted(int(p.stem.split("_")[1]) for p in DATA.glob("lebedev_*.txt"))
    assert committed == sorted(positive)
    # The three SciPy rules with negative weights are the ones left out.
    assert len(ORDERS) - len(positive) == 3
    assert {74, 230, 266}.isdisjoint(committed)


@pytest.mark.parametrize("order", ORDERS)
def test_each_table_equals_scipys_rule(order):
    x, w = integrate.lebedev_rule(order)
    path = DATA / f"lebedev_{len(w):04}.txt"
    if not (w > 0).all():
        assert not path.exists(), f"{path.name} has negative weights and must not be offered"
        return
    header = path.read_text().splitlines()[0]
    assert f"{len(w)} points, degree {order}" in header
    nodes, weights = read_table(path)
    assert nodes.shape == x.shape
    np.testing.assert_allclose(nodes, x, rtol=1e-15, atol=0)
    np.testing.assert_allclose(weights, w, rtol=1e-15, atol=0)
    # The weights sum to 4π (dΩ, no 1/4π), as gma's convention needs.
    assert abs(np.sum(weights) - 4 * np.pi) <= 1e-14 * 4 * np.pi
