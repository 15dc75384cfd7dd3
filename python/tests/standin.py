"""A stand-in for :class:`gma.Batch` with a closed form: the plane St-Venant–Kirchhoff material.

S = λ tr(G) I + 2μ G in Voigt form (G11, G22, γ12 = 2 G12) with its exact tangent. It lets the
finite-element driver be checked against exact solutions (and run where the Rust extension is
not built); the GMA checks use the real :class:`gma.Batch`.
"""

from __future__ import annotations

import numpy as np


class StVKMaterial:
    """A plane St-Venant–Kirchhoff material (Lamé constants in N/m) with an initial void ratio."""

    def __init__(self, lam: float = 2.0e7, mu: float = 1.5e7, e0: float = 0.6) -> None:
        self.lam = lam
        self.mu = mu
        self.e0 = e0

    def tangent(self) -> np.ndarray:
        """The constant tangent ∂S/∂ε (3, 3) in the Voigt convention of :class:`gma.Batch`."""
        lam, mu = self.lam, self.mu
        return np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


class StVKBatch:
    """n points of :class:`StVKMaterial` behind the interface of :class:`gma.Batch`."""

    def __init__(self, mat: StVKMaterial, n_points: int) -> None:
        self.mat = mat
        self.n_points = n_points
        self.committed = np.zeros((n_points, 3))
        self.trial: np.ndarray | None = None
        self.calls = 0

    def integrate(self, strain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stress and tangent at the Voigt strains (n, 3)."""
        strain = np.asarray(strain, dtype=float)
        assert strain.shape == (self.n_points, 3)
        self.calls += 1
        k = self.mat.tangent()
        self.trial = strain.copy()
        return strain @ k.T, np.broadcast_to(k, (self.n_points, 3, 3)).copy()

    def update(self) -> None:
        """Commit the trial strains."""
        assert self.trial is not None, "update() without integrate()"
        self.committed = self.trial
        self.trial = None

    def revert(self) -> None:
        """Discard the trial strains."""
        self.trial = None

    def field(self, name: str) -> np.ndarray:
        """Zero internal variables (4 directions)."""
        return np.zeros((self.n_points, 4))

    def energy(self) -> np.ndarray:
        """The stored energy ½ ε·Kε per point (J/m²)."""
        k = self.mat.tangent()
        return 0.5 * np.einsum("ni,ij,nj->n", self.committed, k, self.committed)


def stvk_factory(mat: StVKMaterial, n_points: int) -> StVKBatch:
    """The ``batch_factory`` of :func:`gma.fe.die_compaction` for the stand-in."""
    return StVKBatch(mat, n_points)
