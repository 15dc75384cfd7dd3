"""The discretised die: the total Lagrangian kinematics, the weak forms of the internal forces
and of their consistent tangent (material and geometric parts), and the mesh's boundary
dofs; in the plane (the paper's model), in plane strain with the 3D material (ε33 = 0), or
axisymmetric (the cylindrical die with the 3D material, ``docs/fe.md`` "The cylindrical die":
the hoop stretch F_θθ = 1 + u_r/r)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
import skfem
from skfem import BilinearForm, LinearForm


def _variation(f: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Voigt (δG11, δG22, 2δG12) of δG = sym(Fᵀ ∇δu), for F and ∇δu of shape (2, 2, ...)."""
    return np.array(
        [
            f[0, 0] * d[0, 0] + f[1, 0] * d[1, 0],
            f[0, 1] * d[0, 1] + f[1, 1] * d[1, 1],
            f[0, 0] * d[0, 1] + f[1, 0] * d[1, 1] + f[0, 1] * d[0, 0] + f[1, 1] * d[1, 0],
        ]
    )


@LinearForm
def _internal_form(v: Any, w: Any) -> np.ndarray:
    """The internal virtual work S : δG of the test function v."""
    e = _variation(np.asarray(w["F"]), v.grad)
    s = np.asarray(w["S"])
    return e[0] * s[0] + e[1] * s[1] + e[2] * s[2]


@BilinearForm
def _tangent_form(u: Any, v: Any, w: Any) -> np.ndarray:
    """The consistent tangent: δG(v) : ∂S/∂G : δG(u) plus the geometric ∇v S ∇uᵀ."""
    f = np.asarray(w["F"])
    c = np.asarray(w["C"])
    s = np.asarray(w["S"])
    eu = _variation(f, u.grad)
    ev = _variation(f, v.grad)
    material = np.einsum("i...,ij...,j...->...", ev, c, eu)
    gu = u.grad
    gv = v.grad
    # ∇v_kK S_KL ∇u_kL with S = [[S11, S12], [S12, S22]]
    geometric = (
        (gv[0, 0] * gu[0, 0] + gv[1, 0] * gu[1, 0]) * s[0]
        + (gv[0, 1] * gu[0, 1] + gv[1, 1] * gu[1, 1]) * s[1]
        + (gv[0, 0] * gu[0, 1] + gv[1, 0] * gu[1, 1] + gv[0, 1] * gu[0, 0] + gv[1, 1] * gu[1, 0])
        * s[2]
    )
    return material + geometric


def _variation_axi(f: np.ndarray, d: np.ndarray, hoop: np.ndarray) -> np.ndarray:
    """Voigt (δG_rr, δG_zz, δG_θθ, 2δG_rz) of δG = sym(Fᵀ ∇δu) in axisymmetry: the plane's
    three and δG_θθ = F_θθ δu_r / r (``hoop`` = δu_r / r)."""
    e = _variation(f, d)
    return np.array([e[0], e[1], f[2, 2] * hoop, e[2]])


@LinearForm
def _internal_form_axi(v: Any, w: Any) -> np.ndarray:
    """The internal virtual work S : δG of v over the ring of radius r: times 2πr."""
    r = w.x[0]
    f = np.asarray(w["F"])
    e = _variation_axi(f, v.grad, np.asarray(v)[0] / r)
    s = np.asarray(w["S"])
    return (e[0] * s[0] + e[1] * s[1] + e[2] * s[2] + e[3] * s[3]) * (2.0 * np.pi * r)


@BilinearForm
def _tangent_form_axi(u: Any, v: Any, w: Any) -> np.ndarray:
    """The axisymmetric consistent tangent: δG(v) : ∂S/∂G : δG(u) and the geometric part, the
    plane's with (v_r/r) S_θθ (u_r/r) added, over the ring (times 2πr)."""
    r = w.x[0]
    f = np.asarray(w["F"])
    c = np.asarray(w["C"])
    s = np.asarray(w["S"])
    hu, hv = np.asarray(u)[0] / r, np.asarray(v)[0] / r
    eu = _variation_axi(f, u.grad, hu)
    ev = _variation_axi(f, v.grad, hv)
    material = np.einsum("i...,ij...,j...->...", ev, c, eu)
    gu = u.grad
    gv = v.grad
    # S = [[S_rr, S_rz, 0], [S_rz, S_zz, 0], [0, 0, S_θθ]] in (r, z, θ)
    geometric = (
        (gv[0, 0] * gu[0, 0] + gv[1, 0] * gu[1, 0]) * s[0]
        + (gv[0, 1] * gu[0, 1] + gv[1, 1] * gu[1, 1]) * s[1]
        + (gv[0, 0] * gu[0, 1] + gv[1, 0] * gu[1, 1] + gv[0, 1] * gu[0, 0] + gv[1, 1] * gu[1, 0])
        * s[3]
        + hv * hu * s[2]
    )
    return (material + geometric) * (2.0 * np.pi * r)


#: The 3D batch's Voigt components the forms use: in axisymmetry (ε_rr, ε_zz, ε_θθ, γ_rz) are
#: its (ε11, ε22, ε33, γ12) with 1 = r, 2 = z, 3 = θ (γ13 = γ23 = 0: no torsion); in plane
#: strain (ε11, ε22, γ12) (ε33 = γ13 = γ23 = 0; S33 does no work).
_COMPONENTS = {"axisymmetric": [0, 1, 2, 3], "plane-strain": [0, 1, 3]}

#: The die's geometries: the plane model, plane strain and axisymmetry with the 3D material.
GEOMETRIES = ("plane", "plane-strain", "axisymmetric")


# --------------------------------------------------------------------------------------------
# The discrete problem


class _Die:
    """The discretised die: mesh, basis, boundary dofs and the state-independent data."""

    def __init__(
        self, mesh: skfem.Mesh, width: float, height: float, geometry: str = "plane"
    ) -> None:
        self.mesh = mesh
        self.geometry = geometry
        self.axisymmetric = axisymmetric = geometry == "axisymmetric"
        # Whether the points are the 3D material's (six Voigt components, stresses in Pa).
        self.solid = geometry != "plane"
        # Stress components per point in the forms: (S11, S22, S12) in the plane and in plane
        # strain, (S_rr, S_zz, S_θθ, S_rz) in axisymmetry (of the 3D batch's six).
        self.n_stress = 4 if axisymmetric else 3
        self.width = width
        self.height = height
        if isinstance(mesh, skfem.MeshQuad):
            elem = skfem.ElementVector(skfem.ElementQuad1())
            self.basis = skfem.Basis(mesh, elem, intorder=2)  # 2 × 2 Gauss points
            self.cell_type = "quad"
        else:
            elem = skfem.ElementVector(skfem.ElementTriP1())
            # the centroid: P1 strains are constant in an element
            centroid = (np.array([[1.0 / 3.0], [1.0 / 3.0]]), np.array([0.5]))
            self.basis = skfem.Basis(mesh, elem, quadrature=centroid)
            self.cell_type = "triangle"
        if np.any(self.basis.dx <= 0.0):
            raise ValueError("mesh: an element has a non-positive Jacobian; expected a valid mesh")
        self.n_elements = mesh.t.shape[1]
        self.n_qp = self.basis.dx.shape[1]
        self.n_points = self.n_elements * self.n_qp
        self.n_dofs = self.basis.N
        p = mesh.p
        tol = 1e-9 * max(width, height)
        self.xdof = self.basis.nodal_dofs[0]
        self.ydof = self.basis.nodal_dofs[1]
        self.bottom = np.flatnonzero(np.abs(p[1]) < tol)
        self.top = np.flatnonzero(np.abs(p[1] - height) < tol)
        left = np.abs(p[0]) < tol
        right = np.abs(p[0] - width) < tol
        # In axisymmetry the left edge is the axis (u_r = 0 there, no wall) and the die's wall
        # is the right edge, r = width (the radius).
        self.axis = np.flatnonzero(left) if axisymmetric else np.zeros(0, dtype=int)
        if axisymmetric:
            left = np.zeros_like(left)
        # Wall nodes, each with its outward normal component (−1 left, +1 right).
        self.wall = np.flatnonzero(left | right)
        self.wall_side = np.where(left[self.wall], -1.0, 1.0)
        # Wall nodes whose vertical motion is free of the bottom and the punch (indices into
        # self.wall): a sticking wall holds these.
        interior = (p[1, self.wall] > tol) & (p[1, self.wall] < height - tol)
        self.slide = np.flatnonzero(interior)
        # Wall nodes that rub on a Coulomb wall: every one above the bottom. The top corners
        # move with the punch (their vertical dof is the punch's), so they slide by the punch's
        # travel and their friction is part of the punch's reaction; the bottom corners stay
        # on the rollers' level and never slip.
        self.rub = np.flatnonzero(p[1, self.wall] > tol)
        centre = self.bottom[np.argmin(np.abs(p[0, self.bottom] - 0.5 * width))]
        self.pin = int(self.xdof[centre])
        self.y_over_h = p[1] / height
        # The radius of every integration point (axisymmetry; > 0 at Gauss points).
        self.radius = np.asarray(self.basis.global_coordinates())[0]

    # -- kinematics -----------------------------------------------------------------------
    def deformation(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """F (2, 2, ne, nq), the Voigt strains (n_points, 3) and det F (ne, nq) of u."""
        h = self.basis.interpolate(u).grad
        f = h + np.eye(2)[:, :, None, None]
        # G = ½(H + Hᵀ + HᵀH): no cancellation at small displacement gradients H
        hh = np.einsum("kI...,kJ...->IJ...", h, h)
        strain = np.stack(
            [
                h[0, 0] + 0.5 * hh[0, 0],
                h[1, 1] + 0.5 * hh[1, 1],
                h[0, 1] + h[1, 0] + hh[0, 1],
            ],
            axis=-1,
        )
        det = f[0, 0] * f[1, 1] - f[0, 1] * f[1, 0]
        if self.geometry == "plane":
            return f, strain.reshape(-1, 3), det
        zero = np.zeros(strain.shape[:-1])
        if self.geometry == "plane-strain":
            g6 = np.stack(
                [strain[..., 0], strain[..., 1], zero, strain[..., 2], zero, zero], axis=-1
            )
            return f, g6.reshape(-1, 6), det
        # The hoop stretch F_θθ = 1 + u_r/r and G_θθ = u_r/r + ½ (u_r/r)²; F is returned 3×3.
        hoop = np.asarray(self.basis.interpolate(u))[0] / self.radius
        f3 = np.zeros((3, 3, *f.shape[2:]))
        f3[:2, :2] = f
        f3[2, 2] = 1.0 + hoop
        g6 = np.stack(
            [strain[..., 0], strain[..., 1], hoop + 0.5 * hoop * hoop, strain[..., 2], zero, zero],
            axis=-1,
        )
        return f3, g6.reshape(-1, 6), det * f3[2, 2]

    def _fields(self, f: np.ndarray, s: np.ndarray, c: np.ndarray | None) -> dict[str, Any]:
        ne, nq, m = self.n_elements, self.n_qp, self.n_stress
        if self.solid:
            k = _COMPONENTS[self.geometry]
            s = s[:, k]
            c = None if c is None else c[:, k][:, :, k]
        w: dict[str, Any] = {
            "F": skfem.element.DiscreteField(f),
            "S": skfem.element.DiscreteField(np.moveaxis(s.reshape(ne, nq, m), -1, 0)),
        }
        if c is not None:
            w["C"] = skfem.element.DiscreteField(
                np.moveaxis(c.reshape(ne, nq, m, m), (-2, -1), (0, 1))
            )
        return w

    def internal_force(self, f: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The internal force vector ∫ δGᵀ S dA (N), every dof (∫ δGᵀ S 2πr dA in axisymmetry:
        the forces of whole rings)."""
        form = _internal_form_axi if self.axisymmetric else _internal_form
        return form.assemble(self.basis, **self._fields(f, s, None))

    def stiffness(
        self, f: np.ndarray, s: np.ndarray, c: np.ndarray, geometric: bool = True
    ) -> sp.csr_matrix:
        """The consistent tangent of the internal forces (N/m), every dof."""
        w = self._fields(f, s, c)
        if not geometric:
            w["S"] = skfem.element.DiscreteField(np.zeros_like(np.asarray(w["S"])))
        form = _tangent_form_axi if self.axisymmetric else _tangent_form
        return form.assemble(self.basis, **w)

    def element_average(self, q: np.ndarray) -> np.ndarray:
        """The average over each element (reference area, or reference volume 2πr dA in
        axisymmetry) of a (ne, nq) field."""
        dx = self.basis.dx * self.radius if self.axisymmetric else self.basis.dx
        return np.sum(q * dx, axis=1) / np.sum(dx, axis=1)
