"""Helpers of the finite-element tests: independent references and small material factories.

- :func:`material_point_die`: one :class:`gma.Batch` point driven along the history of a
  homogeneous die (oedometric F = diag(1, 1 − ū/H) while the walls hold the powder, S11 = 0
  by a scalar Newton iteration once they would have to pull it), the reference the
  frictionless finite-element die must reproduce.
- :class:`FlakyBatch`: a batch that fails (raises :class:`gma.IntegrationError` or returns
  NaN) on chosen calls, to exercise the step cutting.
- :class:`RecordingBatch`: a batch that keeps the stresses of its last ``integrate``, so that
  a test can rebuild the nodal internal forces of a converged state by the assembly alone.
- :func:`observed_order`: the convergence order of three results on meshes refined by 2.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def material_point_die(
    mat: Any, punch: np.ndarray, height: float, width: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The homogeneous die at the punch displacements ``punch`` (m, compression positive).

    Returns the punch force −F22 S22 · width (N, the first Piola traction on the reference
    width), S (n, 3) and F11 at every step. Each step
    is one ``integrate`` from the committed state with G11 = 0; if that leaves S11 > 0 (the
    walls would pull), G11 is solved for S11 = 0 by Newton's method on the point's tangent, to
    1e-13 of the largest |S22| so far (the stress scale of the run: near the landing on P = 0,
    |S22| itself falls to round-off, and a tolerance relative to it would ask for S11 below the
    KKT solves' own tolerance).
    """
    import gma

    point = gma.Batch(mat, n_points=1)
    forces, stresses, f11s = [], [], []
    f11 = 1.0
    scale = 0.0
    for ub in punch:
        f22 = 1.0 - ub / height
        g22 = 0.5 * (f22 * f22 - 1.0)
        e = np.array([[0.0, g22, 0.0]])
        s, k = point.integrate(e)
        scale = max(scale, abs(s[0, 1]))
        f11 = 1.0
        if s[0, 0] > 0.0:
            g11 = 0.0
            for _ in range(50):
                e[0, 0] = g11
                s, k = point.integrate(e)
                if abs(s[0, 0]) <= 1e-13 * scale:
                    break
                g11 -= s[0, 0] / k[0, 0, 0]
            else:
                raise AssertionError("the point's lateral Newton iteration did not converge")
            f11 = math.sqrt(1.0 + 2.0 * g11)
        point.update()
        forces.append(-f22 * s[0, 1] * width)  # the first Piola traction F22 S22 on width
        stresses.append(s[0].copy())
        f11s.append(f11)
    return np.array(forces), np.array(stresses), np.array(f11s)


class FlakyBatch:
    """Wraps a batch and makes chosen ``integrate`` calls fail.

    ``fail_calls`` are 1-based call numbers; ``mode`` is ``"raise"`` (a
    :class:`gma.IntegrationError`-like failure naming point 0) or ``"nan"`` (a NaN stress).
    """

    def __init__(self, inner: Any, fail_calls: set[int], mode: str = "raise") -> None:
        self.inner = inner
        self.fail_calls = fail_calls
        self.mode = mode
        self.calls = 0
        self.failed = 0

    def integrate(self, strain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inner batch's integrate, except on the chosen calls."""
        import gma

        self.calls += 1
        if self.calls in self.fail_calls:
            self.failed += 1
            if self.mode == "raise":
                raise gma.IntegrationError("FlakyBatch: point 0 failed on purpose")
            s, k = self.inner.integrate(strain)
            s = np.array(s)
            s[0, 1] = np.nan
            return s, k
        return self.inner.integrate(strain)

    def update(self) -> None:
        """Commit."""
        self.inner.update()

    def revert(self) -> None:
        """Discard."""
        self.inner.revert()

    def field(self, name: str) -> np.ndarray:
        """The inner batch's field."""
        return self.inner.field(name)


class RecordingBatch:
    """Wraps a batch and keeps the stresses of its last ``integrate`` (``last_stress``).

    The die's solver integrates last at the state it commits, so after a run ``last_stress``
    is the committed state's stress at every integration point.
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.last_stress: np.ndarray | None = None

    def integrate(self, strain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inner batch's integrate, its stresses kept."""
        s, k = self.inner.integrate(strain)
        self.last_stress = np.array(s, dtype=float)
        return s, k

    def update(self) -> None:
        """Commit."""
        self.inner.update()

    def revert(self) -> None:
        """Discard."""
        self.inner.revert()

    def field(self, name: str) -> np.ndarray:
        """The inner batch's field."""
        return self.inner.field(name)


def observed_order(coarse: float, medium: float, fine: float, ratio: float = 2.0) -> float:
    """p in |q_h − q| ∝ h^p from three values on meshes refined by ``ratio``."""
    return math.log(abs(coarse - medium) / abs(medium - fine)) / math.log(ratio)
