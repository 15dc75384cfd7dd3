"""The compiled copy of the update the wheel runs: the one the processor's features select, the
portable one when ``GMA_PORTABLE`` is set, and both copies within the solver tolerance of each
other on a loading-unloading-reloading path (docs/performance.md, "Round two")."""

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

import gma

#: A batch of points along a cycle with damage and plasticity, printed as JSON: the stresses
#: and tangents at every step, and the kernel path that computed them. The reloading steps
#: miss the earlier maximum (0.04): a step that lands on it leaves every threshold zero to
#: rounding, where the tangent is one-sided by nature (a variable moved by an ulp in one copy and
#: not at all in the other gives the loading or the unloading tangent).
SCRIPT = """
import json, numpy as np, gma
m = gma.Material("toyoura", n_theta=64)
b = gma.Batch(m, 3)
out = {"path": gma.kernel_path(), "S": [], "K": []}
for g in list(np.linspace(0, 0.04, 41)[1:]) + list(np.linspace(0.04, 0.01, 16)[1:]) + list(
    np.linspace(0.01, 0.061, 51)[1:]
):
    e = np.array([[-0.1 * g, -g, 0.0], [-0.3 * g, -g, 0.2 * g], [0.05 * g, -g, -0.1 * g]])
    s, k = b.integrate(e)
    b.update()
    out["S"].append(s.tolist())
    out["K"].append(k.tolist())
print(json.dumps(out))
"""


def cpu_flags():
    """The processor's feature flags (Linux), or None where /proc/cpuinfo is not there."""
    info = Path("/proc/cpuinfo")
    if not info.exists():
        return None
    for line in info.read_text().splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def run(portable):
    env = {k: v for k, v in os.environ.items() if k != "GMA_PORTABLE"}
    if portable:
        env["GMA_PORTABLE"] = "1"
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def test_the_path_is_the_one_the_processor_selects():
    flags = cpu_flags()
    path = gma.kernel_path()
    assert path in ("avx2+fma", "portable")
    if os.environ.get("GMA_PORTABLE", "") not in ("", "0"):
        assert path == "portable"
    elif platform.machine() in ("x86_64", "AMD64") and flags is not None:
        want = "avx2+fma" if {"avx2", "fma"} <= flags else "portable"
        assert path == want, f"flags say {want}"


def test_both_copies_agree_to_the_solver_tolerance():
    fast, portable = run(False), run(True)
    assert portable["path"] == "portable"
    for name in ("S", "K"):
        a, b = np.asarray(fast[name]), np.asarray(portable[name])
        assert a.shape == b.shape and len(a) == 105
        # Per step, the largest difference relative to the step's largest entry.
        flat_a, flat_b = a.reshape(len(a), -1), b.reshape(len(b), -1)
        scale = np.abs(flat_b).max(axis=1)
        worst = float((np.abs(flat_a - flat_b).max(axis=1) / scale).max())
        # The solver tolerance is 1e-10 relative per direction; sums over directions keep it.
        assert worst <= 1e-10, f"{name}: {worst:e}"
        if fast["path"] == "portable":
            assert worst == 0.0
