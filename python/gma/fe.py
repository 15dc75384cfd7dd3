"""Die compaction as a finite-element problem, with the GMA law at every integration point.

A rectangular powder column (width × height, plane model) sits in a rigid die: the bottom on
rollers, a rigid punch pressing the top down by a prescribed displacement, and rigid side walls
that the powder cannot cross, with Coulomb friction (regularised), without friction, or
sticking. The problem is solved in the total Lagrangian form that matches the law (the
Green–St-Venant strain G in, the second Piola–Kirchhoff stress S and ∂S/∂G out) with
scikit-fem's bilinear quadrilaterals (or linear triangles) and Newton's method on the
consistent tangent, its geometric part included. Every integration point is one point of a
single :class:`gma.Batch`; each load step starts from the committed states, and a step that
does not converge (or whose batch reports failed points) is reverted and cut.

The entry point is :func:`die_compaction`; :func:`plot_force_displacement`,
:func:`plot_fields` and :meth:`DieCompactionResult.write_vtk` draw and write what it returns.
The method, its checks and its pictures are described in ``docs/fe.md``.

Units are SI; the plane model's stresses are N/m and its forces N (per unit of the plane's
thickness, the model's convention), and the equivalent 3D pressure divides by the
pseudo-thickness t = √(π r²), r = 25.7 mm (``docs/model.md`` §6).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import skfem
from skfem import BilinearForm, LinearForm

__all__ = [
    "DEFAULT_N_THETA",
    "PSEUDO_THICKNESS",
    "WALLS",
    "BatchLike",
    "ConvergenceError",
    "DieCompactionResult",
    "die_compaction",
    "die_mesh",
    "plot_fields",
    "plot_force_displacement",
]

#: The pseudo-thickness t = √(π r²) with r = 25.7 mm (m), ``docs/model.md`` §6.
PSEUDO_THICKNESS: float = math.sqrt(math.pi * 0.0257**2)

#: The N_θ recommended for finite-element runs: the cheapest grid of ``docs/accuracy.md``
#: whose largest relative error over every quantity of the study is below 1e-3 (2.6e-4),
#: well below the discretisation error of the meshes a die is solved on (``docs/fe.md``).
DEFAULT_N_THETA: int = 64

#: The wall conditions :func:`die_compaction` knows.
WALLS: tuple[str, ...] = ("coulomb", "frictionless", "sticking")

#: The constant A of the initial void ratio (J/m², Eqns. 60–61 of the paper).
_VOID_A = 985.0


class BatchLike(Protocol):
    """What :func:`die_compaction` needs of a batch of material points (:class:`gma.Batch`)."""

    def integrate(self, strain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stress (n, 3) and tangent (n, 3, 3) at Voigt strains (n, 3), from committed states."""
        ...

    def update(self) -> None:
        """Commit the trial states of the last successful :meth:`integrate`."""
        ...

    def revert(self) -> None:
        """Discard the trial states."""
        ...

    def field(self, name: str) -> np.ndarray:
        """A per-direction field (n, n_directions) of the committed states."""
        ...


class ConvergenceError(RuntimeError):
    """A load step failed even after the allowed number of cuts.

    Attributes
    ----------
    result
        The converged part of the run (every step before the failure), so that nothing
        computed is lost; it holds no value of the failed step.
    """

    def __init__(self, message: str, result: DieCompactionResult) -> None:
        super().__init__(message)
        self.result = result


# --------------------------------------------------------------------------------------------
# Validation


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a positive number") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} = {value!r}: expected a positive finite number")
    return v


def _count(name: str, value: Any, lowest: int = 1, highest: int = 100_000) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} = {value!r}: expected an integer in [{lowest}, {highest}]")
    if not lowest <= int(value) <= highest:
        raise ValueError(f"{name} = {value!r}: expected an integer in [{lowest}, {highest}]")
    return int(value)


# --------------------------------------------------------------------------------------------
# Mesh


def die_mesh(
    width: float,
    height: float,
    nx: int,
    ny: int,
    *,
    element: str = "quad",
    distortion: float = 0.0,
    seed: int = 0,
) -> skfem.Mesh:
    """The die's powder column [0, width] × [0, height] as a scikit-fem mesh.

    Parameters
    ----------
    width, height
        The column's size (m).
    nx, ny
        Elements across the width and along the height.
    element
        ``"quad"`` (bilinear quadrilaterals) or ``"tri"`` (each rectangle cut in two
        triangles).
    distortion
        Moves every node by a reproducible random amount of up to this fraction of the element
        size in each direction (nodes on an edge only along it; corners stay). 0 gives the
        regular grid; at most 0.3, which keeps every element convex.
    seed
        The seed of the distortion.

    Returns
    -------
    skfem.MeshQuad or skfem.MeshTri

    Raises
    ------
    ValueError
        Naming the argument, the value and what was expected.
    """
    width = _positive("width", width)
    height = _positive("height", height)
    nx = _count("nx", nx)
    ny = _count("ny", ny)
    if element not in ("quad", "tri"):
        raise ValueError(f'element = {element!r}: expected "quad" or "tri"')
    d = float(distortion)
    if not (math.isfinite(d) and 0.0 <= d <= 0.3):
        raise ValueError(f"distortion = {distortion!r}: expected a fraction in [0, 0.3]")
    xs = np.linspace(0.0, width, nx + 1)
    ys = np.linspace(0.0, height, ny + 1)
    cls = skfem.MeshQuad if element == "quad" else skfem.MeshTri
    mesh = cls.init_tensor(xs, ys)
    if d > 0.0:
        p = mesh.p.copy()
        rng = np.random.default_rng(seed)
        shift = rng.uniform(-d, d, size=p.shape) * np.array([[width / nx], [height / ny]])
        tol = 1e-9 * max(width, height)
        on_x = (np.abs(p[0]) < tol) | (np.abs(p[0] - width) < tol)
        on_y = (np.abs(p[1]) < tol) | (np.abs(p[1] - height) < tol)
        shift[0, on_x] = 0.0
        shift[1, on_y] = 0.0
        mesh = cls(p + shift, mesh.t)
    return mesh


# --------------------------------------------------------------------------------------------
# Kinematics and the weak forms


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


# --------------------------------------------------------------------------------------------
# The discrete problem


class _Die:
    """The discretised die: mesh, basis, boundary dofs and the state-independent data."""

    def __init__(self, mesh: skfem.Mesh, width: float, height: float) -> None:
        self.mesh = mesh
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
        # Wall nodes, each with its outward normal component (−1 left, +1 right).
        self.wall = np.flatnonzero(left | right)
        self.wall_side = np.where(left[self.wall], -1.0, 1.0)
        # Wall nodes whose vertical motion is free of the bottom and the punch: friction acts
        # on these (the corner nodes' vertical displacement is the bottom's or the punch's).
        interior = (p[1, self.wall] > tol) & (p[1, self.wall] < height - tol)
        self.slide = np.flatnonzero(interior)  # indices into self.wall
        centre = self.bottom[np.argmin(np.abs(p[0, self.bottom] - 0.5 * width))]
        self.pin = int(self.xdof[centre])
        self.y_over_h = p[1] / height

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
        return f, strain.reshape(-1, 3), det

    def _fields(self, f: np.ndarray, s: np.ndarray, c: np.ndarray | None) -> dict[str, Any]:
        ne, nq = self.n_elements, self.n_qp
        w: dict[str, Any] = {
            "F": skfem.element.DiscreteField(f),
            "S": skfem.element.DiscreteField(np.moveaxis(s.reshape(ne, nq, 3), -1, 0)),
        }
        if c is not None:
            w["C"] = skfem.element.DiscreteField(
                np.moveaxis(c.reshape(ne, nq, 3, 3), (-2, -1), (0, 1))
            )
        return w

    def internal_force(self, f: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The internal force vector ∫ δGᵀ S dA (N), every dof."""
        return _internal_form.assemble(self.basis, **self._fields(f, s, None))

    def stiffness(
        self, f: np.ndarray, s: np.ndarray, c: np.ndarray, geometric: bool = True
    ) -> sp.csr_matrix:
        """The consistent tangent of the internal forces (N/m), every dof."""
        w = self._fields(f, s, c)
        if not geometric:
            w["S"] = skfem.element.DiscreteField(np.zeros_like(np.asarray(w["S"])))
        return _tangent_form.assemble(self.basis, **w)

    def element_average(self, q: np.ndarray) -> np.ndarray:
        """The area average over each element (reference area) of a (ne, nq) field."""
        dx = self.basis.dx
        return np.sum(q * dx, axis=1) / np.sum(dx, axis=1)


@dataclass
class _Walls:
    """The state of the side walls during a step: contact, friction and slip reference."""

    kind: str
    mu: float
    closed: np.ndarray  # bool per wall node: in contact (no normal motion)
    stuck: np.ndarray  # bool per wall node: no slip either (sticking walls only)
    u_ref: np.ndarray  # the committed displacement (slip is measured from it)
    delta: float  # the slip regularisation length of this step (m)


def _wall_terms(
    die: _Die, walls: _Walls, u: np.ndarray, fint: np.ndarray, k: sp.csr_matrix | None
) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix | None]:
    """The friction forces on the sliding wall nodes, added to the residual and tangent.

    A closed wall node's normal reaction is p = −side · f_int,x ≥ 0 (the wall pushes the powder
    inwards); the friction force on the powder is T = −μ p φ(s) with the slip s = u_y − u_y,ref
    of the step and φ(s) = s / √(s² + δ²), the regularised sign. Returns the residual
    r = f_int − T (on the y dofs of the sliding nodes), the friction forces T per wall node
    (0 where none acts) and the tangent ∂r/∂u (when k is given).
    """
    r = fint.copy()
    t_wall = np.zeros(die.wall.size)
    if walls.kind != "coulomb" or walls.mu == 0.0:
        return r, t_wall, k
    idx = die.slide[walls.closed[die.slide]]
    if idx.size == 0:
        return r, t_wall, k
    nodes = die.wall[idx]
    side = die.wall_side[idx]
    xd = die.xdof[nodes]
    yd = die.ydof[nodes]
    p = -side * fint[xd]
    s = u[yd] - walls.u_ref[yd]
    q = np.sqrt(s * s + walls.delta**2)
    phi = s / q
    dphi = walls.delta**2 / q**3
    t = -walls.mu * p * phi
    t_wall[idx] = t
    r[yd] -= t
    if k is None:
        return r, t_wall, None
    # ∂(−T)/∂u = μ φ ∂p/∂u + μ p φ' ∂s/∂u, with ∂p/∂u = −side · K[x row]
    k = k.tocsr()
    rows_x = k[xd]
    coef = sp.diags(walls.mu * phi * (-side))
    add = sp.csr_matrix((walls.mu * p * dphi, (yd, yd)), shape=k.shape)
    sel = sp.csr_matrix((np.ones(yd.size), (yd, np.arange(yd.size))), shape=(k.shape[0], yd.size))
    return r, t_wall, (k + sel @ (coef @ rows_x) + add).tocsr()


# --------------------------------------------------------------------------------------------
# Results


@dataclass
class DieCompactionResult:
    """What :func:`die_compaction` computed: the punch curve, the fields, the solver's record.

    Every per-step array has one value per converged (sub)step, in order; loading first, then
    unloading. Forces are those of the plane model (N; its stresses are N/m), compression
    positive.

    Attributes
    ----------
    punch_displacement
        The punch's displacement ū (m, compression positive).
    punch_force
        The punch's reaction P (N).
    punch_pressure_mpa
        The equivalent 3D pressure P / (width · t) in MPa, t the pseudo-thickness.
    bottom_force
        The die bottom's reaction (N).
    wall_force
        The force the side walls take by friction (N, both walls); P = bottom + wall.
    void_ratio
        (n_elements,) the element-averaged void ratio e = (1 + e₀) det F − 1 at the end of
        loading.
    void_ratio_final
        (n_elements,) the same after unloading (equal to ``void_ratio`` without unloading).
    newton
        Per step, the residual norms (N, Euclidean over the free dofs) of its Newton
        iterations in the last contact round, the predictor's first.
    iterations
        Per step, the Newton iterations (linear solves) of the step, every contact round.
    unloading
        Per step, whether it belongs to the unloading.
    wall_contact
        Per step, how many of the ``n_wall_nodes`` wall nodes touch the walls.
    step_time
        Per step, its wall-clock time (s), every attempt and cut included.
    peak
        The fields at the end of loading, per element (area averages of the integration
        points): ``"S"`` (ne, 3) N/m, ``"sigma_mpa"`` (ne, 3) = −S/t in MPa, ``"void_ratio"``,
        ``"D_eta_max"``/``"D_eta_mean"`` (largest and mean over the directions),
        ``"lambda_c_max"``/``"lambda_c_mean"`` (m), and ``"u"`` (n_nodes, 2) m.
    final
        The same at the end of the run.
    """

    width: float
    height: float
    wall: str
    mu: float
    punch: str
    e0: float
    mesh: skfem.Mesh
    cell_type: str
    punch_displacement: np.ndarray
    punch_force: np.ndarray
    punch_pressure_mpa: np.ndarray
    bottom_force: np.ndarray
    wall_force: np.ndarray
    void_ratio: np.ndarray
    void_ratio_final: np.ndarray
    newton: list[np.ndarray]
    iterations: np.ndarray
    unloading: np.ndarray
    wall_contact: np.ndarray
    n_wall_nodes: int
    step_time: np.ndarray
    peak: dict[str, np.ndarray]
    final: dict[str, np.ndarray]
    cuts: int
    unloaded_to_zero: bool
    n_points: int
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """The number of converged steps."""
        return int(self.punch_displacement.size)

    @property
    def mean_iterations(self) -> float:
        """The mean number of Newton iterations per converged step."""
        return float(np.mean(self.iterations)) if self.iterations.size else 0.0

    def write_vtk(self, path: str | Path, state: str = "peak") -> Path:
        """Write the mesh with the fields of ``state`` (``"peak"`` or ``"final"``) for ParaView.

        Point data: ``displacement`` (m). Cell data: ``S`` (N/m, S11 S22 S12), ``sigma_mpa``
        (−S/t, MPa), ``void_ratio``, ``D_eta_max``, ``D_eta_mean``, ``lambda_c_max``,
        ``lambda_c_mean`` (m). The format follows the file name's extension (meshio).

        Returns
        -------
        pathlib.Path
            The path written.
        """
        import meshio

        if state not in ("peak", "final"):
            raise ValueError(f'state = {state!r}: expected "peak" or "final"')
        f = self.peak if state == "peak" else self.final
        points = np.column_stack([self.mesh.p.T, np.zeros(self.mesh.p.shape[1])])
        u = f["u"]
        cell_data = {k: [np.asarray(v)] for k, v in f.items() if k != "u" and np.ndim(v) in (1, 2)}
        out = meshio.Mesh(
            points,
            [(self.cell_type, self.mesh.t.T.astype(np.int64))],
            point_data={"displacement": np.column_stack([u, np.zeros(u.shape[0])])},
            cell_data=cell_data,
        )
        path = Path(path)
        out.write(path)
        return path


# --------------------------------------------------------------------------------------------
# The solver


def _initial_void_ratio(mat: Any, e0: float | None) -> float:
    """e₀ given, or from the material (an ``e0`` attribute, or its k_c, k_tau and l)."""
    if e0 is not None:
        v = float(e0)
        if not (math.isfinite(v) and v > -1.0):
            raise ValueError(f"e0 = {e0!r}: expected a void ratio > −1")
        return v
    for name in ("e0", "initial_void_ratio"):
        v = getattr(mat, name, None)
        if v is not None:
            return float(v() if callable(v) else v)
    params = getattr(mat, "params", None)
    if callable(params):
        params = params()
    get: Callable[[str], Any]
    if isinstance(params, dict):
        get = params.get
    else:

        def get(k: str) -> Any:
            return getattr(mat, k, None)

    k_c, k_tau, length = get("k_c"), get("k_tau"), get("l")
    if k_c is None or k_tau is None or length is None:
        raise ValueError(
            "e0 = None: expected a number, since the material tells neither its initial void "
            "ratio nor k_c, k_tau and l"
        )
    g2d = length**2 / 8.0 * (k_c + 4.0 * k_tau)
    return 0.2 + (_VOID_A / g2d) ** (1.0 / 1.8)


def _default_batch(mat: Any, n_points: int) -> BatchLike:
    import gma

    return gma.Batch(mat, n_points=n_points)


def _failure_types() -> tuple[type[BaseException], ...]:
    try:
        import gma
    except ImportError:  # pragma: no cover - the stand-in's own exceptions
        return ()
    err = getattr(gma, "IntegrationError", None)
    return (err,) if isinstance(err, type) else ()


class _StepFailed(Exception):
    """A step attempt failed (no convergence, failed points or non-finite values)."""


def die_compaction(
    mat: Any,
    width: float = 0.05,
    height: float = 0.1,
    nx: int = 8,
    ny: int = 16,
    wall: str = "coulomb",
    mu: float = 0.2,
    punch_strain: float = 0.1,
    steps: int = 100,
    unload: bool = True,
    *,
    punch: str = "smooth",
    element: str = "quad",
    distortion: float = 0.0,
    e0: float | None = None,
    regularisation: float = 1e-2,
    tol: float = 1e-10,
    max_iterations: int = 25,
    max_cuts: int = 12,
    batch_factory: Callable[[Any, int], BatchLike] | None = None,
    progress: Callable[[str], None] | None = None,
) -> DieCompactionResult:
    """Press a powder column in a rigid die with a punch, and unload it to zero punch force.

    Parameters
    ----------
    mat
        The material of every integration point (a :class:`gma.Material`).
    width, height
        The column's initial size (m).
    nx, ny
        Elements across the width and along the height.
    wall
        ``"coulomb"`` (Coulomb friction of coefficient ``mu``), ``"frictionless"`` (rollers)
        or ``"sticking"`` (no slip at the walls). ``mu`` is used by ``"coulomb"`` only.
    mu
        The powder–wall friction coefficient (≥ 0).
    punch_strain
        The punch's travel at the peak over the initial height, ū/H, in (0, 1).
    steps
        Load steps to the peak (equal increments of ū); unloading uses the same increment.
    unload
        Whether to unload to zero punch force after the peak.
    punch
        ``"smooth"``: the powder slides freely along the punch face (and along the die's
        bottom, always); ``"rough"``: the powder under the punch does not slide (no horizontal
        displacement of the top surface during pressing).
    element
        ``"quad"`` (bilinear quadrilaterals, 2×2 Gauss points) or ``"tri"`` (linear triangles,
        one point).
    distortion
        Random node displacement of up to this fraction of the element size (see
        :func:`die_mesh`).
    e0
        The initial void ratio; by default the material's own (``docs/model.md`` §6).
    regularisation
        The friction's slip length δ as a fraction of the step's punch increment: a wall node
        slipping by s in a step carries the friction μ p s/√(s² + δ²).
    tol
        Newton stops when the free dofs' residual (max norm) is below ``tol`` times the largest
        internal nodal force.
    max_iterations
        Newton iterations per attempt of a step before it is cut.
    max_cuts
        How many times a step may be halved.
    batch_factory
        Makes the batch of material points, ``batch_factory(mat, n_points)``; by default
        ``gma.Batch(mat, n_points=n_points)``.
    progress
        Called with a line of text after every converged step (for a command line).

    Returns
    -------
    DieCompactionResult

    Raises
    ------
    ValueError
        A bad argument, naming it, its value and what was expected.
    ConvergenceError
        A step failed after ``max_cuts`` halvings; its ``result`` holds the converged steps.
    """
    width = _positive("width", width)
    height = _positive("height", height)
    nx = _count("nx", nx)
    ny = _count("ny", ny)
    if wall not in WALLS:
        raise ValueError(f"wall = {wall!r}: expected one of {', '.join(map(repr, WALLS))}")
    try:
        mu = float(mu)
    except (TypeError, ValueError):
        raise ValueError(f"mu = {mu!r}: expected a friction coefficient ≥ 0") from None
    if not (math.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"mu = {mu!r}: expected a finite friction coefficient ≥ 0")
    try:
        punch_strain = float(punch_strain)
    except (TypeError, ValueError):
        raise ValueError(f"punch_strain = {punch_strain!r}: expected a number in (0, 1)") from None
    if not (0.0 < punch_strain < 1.0):
        raise ValueError(
            f"punch_strain = {punch_strain!r}: expected a number in (0, 1) (the punch's travel "
            "over the initial height)"
        )
    steps = _count("steps", steps, 1, 1_000_000)
    regularisation = _positive("regularisation", regularisation)
    tol = _positive("tol", tol)
    max_iterations = _count("max_iterations", max_iterations, 1, 1000)
    max_cuts = _count("max_cuts", max_cuts, 0, 40)
    if punch not in ("smooth", "rough"):
        raise ValueError(f'punch = {punch!r}: expected "smooth" or "rough"')
    if wall != "coulomb":
        mu = 0.0
    e0_value = _initial_void_ratio(mat, e0)
    die = _Die(
        die_mesh(width, height, nx, ny, element=element, distortion=distortion), width, height
    )
    run = _Run(
        die=die,
        batch=(batch_factory or _default_batch)(mat, die.n_points),
        wall=wall,
        mu=mu,
        punch=punch,
        e0=e0_value,
        regularisation=regularisation,
        tol=tol,
        max_iterations=max_iterations,
        max_cuts=max_cuts,
        progress=progress,
    )
    return run.program(punch_strain * height, steps, unload)


class _Run:
    """One die-compaction run: the committed state, the step solver and the load program."""

    def __init__(
        self,
        die: _Die,
        batch: BatchLike,
        wall: str,
        mu: float,
        punch: str,
        e0: float,
        regularisation: float,
        tol: float,
        max_iterations: int,
        max_cuts: int,
        progress: Callable[[str], None] | None,
    ) -> None:
        self.die = die
        self.batch = batch
        self.wall = wall
        self.mu = mu
        self.punch = punch
        self.e0 = e0
        self.regularisation = regularisation
        self.tol = tol
        self.max_iterations = max_iterations
        self.max_cuts = max_cuts
        self.progress = progress
        self.failures = _failure_types()
        self.clock = {"integrate": 0.0, "assemble": 0.0, "solve": 0.0}
        self.t_start = time.perf_counter()
        # the committed state
        self.u = np.zeros(die.n_dofs)
        self.closed = np.ones(die.wall.size, dtype=bool)
        self.ubar = 0.0
        self.last_du: np.ndarray | None = None
        self.last_dubar = 0.0
        self.last_sol: dict[str, Any] | None = None
        # The largest internal nodal force of the committed steps: Newton's tolerance is
        # relative to it, so that steps where every force is small (the end of an unloading)
        # still converge to the run's accuracy.
        self.force_scale = 0.0
        self.increment = 0.0
        self.cuts = 0
        self.record: dict[str, list[Any]] = {k: [] for k in _RECORD}
        self.fields: dict[str, dict[str, np.ndarray]] = {}

    # -- one state ------------------------------------------------------------------------
    def dirichlet(self, ubar: float, walls: _Walls) -> tuple[np.ndarray, np.ndarray]:
        """The constrained dofs and their values for punch displacement ū and contact set."""
        die = self.die
        cl, u_ref = walls.closed, walls.u_ref
        dofs = [die.ydof[die.bottom], die.ydof[die.top], die.xdof[die.wall[cl]]]
        vals = [np.zeros(die.bottom.size), np.full(die.top.size, -ubar), np.zeros(int(cl.sum()))]
        if self.wall == "sticking":
            yd = die.ydof[die.wall[die.slide[(cl & walls.stuck)[die.slide]]]]
            dofs.append(yd)
            vals.append(u_ref[yd])
        if self.punch == "rough":
            dofs.append(die.xdof[die.top])
            vals.append(u_ref[die.xdof[die.top]])
        elif not cl.any():  # nothing holds the column sideways: pin the bottom's middle
            dofs.append(np.array([die.pin]))
            vals.append(np.array([u_ref[die.pin]]))
        d, first = np.unique(np.concatenate(dofs), return_index=True)
        return d, np.concatenate(vals)[first]

    def evaluate(self, uu: np.ndarray, walls: _Walls) -> dict[str, Any]:
        """Integrate the batch at u (its trial states) and form the residual."""
        f, strain, det = self.die.deformation(uu)
        if not np.all(np.isfinite(strain)) or np.any(det <= 0.0):
            raise _StepFailed("an element inverted (det F ≤ 0)")
        t0 = time.perf_counter()
        try:
            s, c = self.batch.integrate(strain)
        except self.failures as exc:
            raise _StepFailed(f"the batch failed: {exc}") from exc
        finally:
            self.clock["integrate"] += time.perf_counter() - t0
        s = np.asarray(s, dtype=float)
        c = np.asarray(c, dtype=float)
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(c))):
            raise _StepFailed("the batch returned non-finite stresses or tangents")
        t0 = time.perf_counter()
        fint = self.die.internal_force(f, s)
        r, t_wall, _ = _wall_terms(self.die, walls, uu, fint, None)
        self.clock["assemble"] += time.perf_counter() - t0
        return {"u": uu, "f": f, "s": s, "c": c, "fint": fint, "r": r, "t_wall": t_wall}

    def tangent(self, ev: dict[str, Any], walls: _Walls) -> sp.csr_matrix:
        """The tangent ∂r/∂u at an evaluated state."""
        t0 = time.perf_counter()
        k = self.die.stiffness(ev["f"], ev["s"], ev["c"])
        _, _, kt = _wall_terms(self.die, walls, ev["u"], ev["fint"], k)
        self.clock["assemble"] += time.perf_counter() - t0
        assert kt is not None
        return kt

    # -- one step -------------------------------------------------------------------------
    def newton(
        self, ubar: float, u0: np.ndarray, walls: _Walls
    ) -> tuple[dict[str, Any], list[float], int]:
        """Newton's method with backtracking on the residual norm, for one contact set.

        The batch's last integration is always at the returned state, so that update()
        commits exactly it.
        """
        d, vals = self.dirichlet(ubar, walls)
        free = np.setdiff1d(np.arange(self.die.n_dofs), d)
        uu = u0.copy()
        uu[d] = vals
        ev = self.evaluate(uu, walls)
        norms: list[float] = []
        for it in range(self.max_iterations + 1):
            rf = ev["r"][free]
            norm = float(np.linalg.norm(rf))
            norms.append(norm)
            if not math.isfinite(norm):
                raise _StepFailed("non-finite residual")
            scale = max(float(np.max(np.abs(ev["fint"]), initial=0.0)), self.force_scale)
            if np.max(np.abs(rf), initial=0.0) <= self.tol * scale:
                return ev, norms, it
            if it == self.max_iterations:
                break
            kt = self.tangent(ev, walls)
            t0 = time.perf_counter()
            try:
                du = spla.spsolve(kt[free][:, free].tocsc(), -rf)
            except RuntimeError as exc:  # a singular factor
                raise _StepFailed(f"singular tangent: {exc}") from exc
            finally:
                self.clock["solve"] += time.perf_counter() - t0
            if not np.all(np.isfinite(du)):
                raise _StepFailed("singular tangent")
            alpha = 1.0
            cand: dict[str, Any] | None = None
            for _ in range(8):
                trial = ev["u"].copy()
                trial[free] += alpha * du
                try:
                    cand = self.evaluate(trial, walls)
                except _StepFailed:
                    cand = None
                if (
                    cand is not None
                    and np.linalg.norm(cand["r"][free]) < (1.0 - 1e-4 * alpha) * norm
                ):
                    break
                alpha *= 0.5
            if cand is None:
                raise _StepFailed("every line-search point failed")
            ev = cand
        raise _StepFailed(
            f"no convergence in {self.max_iterations} iterations (residual {norms[-1]:.3e} N)"
        )

    def solve_step(self, ubar: float, u_guess: np.ndarray, delta: float) -> dict[str, Any]:
        """Equilibrium at ū from the committed states, with the contact set iterated."""
        die = self.die
        cl = self.closed.copy()
        st = self.closed.copy()  # every node in contact starts the step stuck (sticking)
        uu = u_guess.copy()
        its = 0
        for _round in range(20):
            walls = _Walls(self.wall, self.mu, cl, st, self.u, delta)
            ev, norms, n_it = self.newton(ubar, uu, walls)
            uu, fint = ev["u"], ev["fint"]
            its += n_it
            side = die.wall_side
            p = -side * fint[die.xdof[die.wall]]
            gap = -side * uu[die.xdof[die.wall]]  # ≥ 0: inside the die
            scale = max(float(np.max(np.abs(fint), initial=0.0)), self.force_scale, 1e-300)
            pulled = cl & (p < -1e-9 * scale)
            touch = ~cl & (gap < -1e-12 * die.height)
            if not pulled.any() and not touch.any():
                return {
                    "u": uu,
                    "closed": cl,
                    "stuck": cl & st,
                    "norms": norms,
                    "iterations": its,
                    "fint": fint,
                    "t_wall": ev["t_wall"],
                    "s": ev["s"],
                }
            if self.wall == "sticking":
                # A stuck node the wall would have to pull first slides (at zero normal force
                # no friction holds it), and only a sliding one the wall pulls leaves the wall.
                release = pulled & ~st
                st = st & ~pulled
            else:
                release = pulled
            cl = (cl & ~release) | touch
            uu = uu.copy()
            uu[die.xdof[die.wall[touch]]] = 0.0
        raise _StepFailed("the wall contact set does not settle")

    def attempt(self, target: float) -> dict[str, Any]:
        """One step from the committed state to ū = target; the batch is reverted on failure.

        Raises
        ------
        _StepFailed
        """
        die = self.die
        dub = target - self.ubar
        if self.last_du is not None and (
            self.last_dubar * dub > 0.0 or self.wall == "frictionless"
        ):
            # the last increment, scaled (and reversed at a frictionless reversal)
            guess = self.u + (dub / self.last_dubar) * self.last_du
        elif self.last_du is None:  # the first step: the homogeneous (frictionless) solution
            guess = self.u.copy()
            guess[die.ydof] -= dub * die.y_over_h
        else:  # a load reversal with friction: from the committed state, no slip at the walls
            guess = self.u.copy()
        delta = self.regularisation * (abs(dub) if dub != 0.0 else self.increment)
        try:
            return self.solve_step(target, guess, delta)
        except _StepFailed:
            self.batch.revert()  # harmless when a failed integrate left nothing pending
            raise

    def punch_forces(self, sol: dict[str, Any]) -> tuple[float, float, float]:
        """The punch force, the bottom's and the walls' (N) of a solved step."""
        die = self.die
        fint = sol["fint"]
        p_force = -float(np.sum(fint[die.ydof[die.top]]))
        b_force = float(np.sum(fint[die.ydof[die.bottom]]))
        if self.wall == "sticking":
            idx = die.slide[sol["stuck"][die.slide]]
            w_force = float(np.sum(fint[die.ydof[die.wall[idx]]]))
        else:
            w_force = float(np.sum(sol["t_wall"]))
        return p_force, b_force, w_force

    def commit(self, sol: dict[str, Any], target: float, unloading: bool, t0: float) -> None:
        """Commit a solved step: the batch's states, the displacements and the record."""
        self.batch.update()
        self.last_du = sol["u"] - self.u
        self.last_dubar = target - self.ubar
        self.u = sol["u"]
        self.closed = sol["closed"]
        self.ubar = target
        self.last_sol = sol
        self.force_scale = max(self.force_scale, float(np.max(np.abs(sol["fint"]), initial=0.0)))
        p_force, b_force, w_force = self.punch_forces(sol)
        rec = self.record
        rec["ubar"].append(target)
        rec["P"].append(p_force)
        rec["B"].append(b_force)
        rec["W"].append(w_force)
        rec["newton"].append(np.array(sol["norms"]))
        rec["iterations"].append(sol["iterations"])
        rec["unloading"].append(unloading)
        rec["step_time"].append(time.perf_counter() - t0)
        rec["contact"].append(int(np.sum(sol["closed"])))
        if self.progress is not None:
            self.progress(
                f"{'unload' if unloading else 'load'} ū = {target:.6e} m  P = {p_force:.6e} N  "
                f"iterations {sol['iterations']}"
            )

    def cut(self, goal: float, level: int, exc: _StepFailed) -> None:
        """Count a cut; past ``max_cuts`` raise :class:`ConvergenceError`."""
        self.cuts += 1
        if level > self.max_cuts:
            raise ConvergenceError(
                f"the step to ū = {goal:.6e} m failed after {self.max_cuts} cuts: {exc}",
                self.result(False),
            ) from exc

    def advance(self, target: float) -> None:
        """Load to ū = target from the committed state, halving the step on failure."""
        pending = [target]
        level = 0
        while pending:
            goal = pending[-1]
            t0 = time.perf_counter()
            try:
                sol = self.attempt(goal)
            except _StepFailed as exc:
                level += 1
                self.cut(goal, level, exc)
                pending.append(self.ubar + 0.5 * (goal - self.ubar))
                continue
            self.commit(sol, goal, False, t0)
            pending.pop()

    def unload(self, peak_force: float) -> bool:
        """Unload in steps of the loading's increment until the punch force is zero.

        The step whose end would pull the punch (P < 0) is discarded and its zero crossing found
        by regula falsi (Illinois) on ū, each evaluation a step from the committed state, to
        1e-9 of the peak force. Returns whether P = 0 was reached (else ū reached 0 first).
        """
        floor = 1e-9 * abs(peak_force)
        inc = self.increment
        level = 0
        while self.ubar > 0.0:
            target = max(self.ubar - inc, 0.0)
            t0 = time.perf_counter()
            try:
                sol = self.attempt(target)
            except _StepFailed as exc:
                level += 1
                self.cut(target, level, exc)
                inc *= 0.5
                continue
            level = 0
            p_force = self.punch_forces(sol)[0]
            if p_force > 0.0 or (target == 0.0 and p_force >= -floor):
                self.commit(sol, target, True, t0)
                inc = min(self.increment, 2.0 * inc)
                if target == 0.0:  # the punch is back at its start
                    return abs(p_force) <= floor
                continue
            self.batch.revert()
            lo, p_lo = target, p_force
            hi, p_hi = self.ubar, self.record["P"][-1]
            mid = hi - p_hi * (hi - lo) / (p_hi - p_lo)
            for _ in range(60):
                try:
                    sol = self.attempt(mid)
                except _StepFailed as exc:  # retry nearer the committed end
                    level += 1
                    self.cut(mid, level, exc)
                    mid = 0.5 * (mid + hi)
                    continue
                p_mid = self.punch_forces(sol)[0]
                if abs(p_mid) <= floor or hi - lo <= 1e-13 * self.die.height:
                    break
                self.batch.revert()
                if p_mid > 0.0:
                    hi, p_hi = mid, p_mid
                    p_lo *= 0.5
                else:
                    lo, p_lo = mid, p_mid
                    p_hi *= 0.5
                mid = hi - p_hi * (hi - lo) / (p_hi - p_lo)
                if not (lo < mid < hi):
                    mid = 0.5 * (lo + hi)
            self.commit(sol, mid, True, t0)
            return True
        return False

    # -- the program and its result ---------------------------------------------------------
    def program(self, ubar_peak: float, steps: int, unload: bool) -> DieCompactionResult:
        """Load to ū = ubar_peak in ``steps`` equal increments, then unload if asked."""
        self.increment = ubar_peak / steps
        for k in range(1, steps + 1):
            self.advance(ubar_peak if k == steps else k * self.increment)
        assert self.last_sol is not None
        self.fields["peak"] = self.snapshot(self.last_sol)
        unloaded = False
        if unload:
            unloaded = self.unload(self.record["P"][-1])
            self.fields["final"] = self.snapshot(self.last_sol)
        return self.result(unloaded)

    def snapshot(self, sol: dict[str, Any]) -> dict[str, np.ndarray]:
        """The element fields of a committed step (the batch's committed states)."""
        die = self.die
        uu = sol["u"]
        _, _, det = die.deformation(uu)
        ne, nq = die.n_elements, die.n_qp
        s = sol["s"].reshape(ne, nq, 3)
        out: dict[str, np.ndarray] = {
            "u": np.column_stack([uu[die.xdof], uu[die.ydof]]),
            "void_ratio": die.element_average((1.0 + self.e0) * det - 1.0),
            "S": np.column_stack([die.element_average(s[:, :, i]) for i in range(3)]),
        }
        out["sigma_mpa"] = -out["S"] / PSEUDO_THICKNESS / 1e6
        for name in ("D_eta", "lambda_c"):
            try:
                v = np.asarray(self.batch.field(name), dtype=float).reshape(die.n_points, -1)
            except (AttributeError, KeyError, ValueError, NotImplementedError):
                continue
            out[f"{name}_max"] = die.element_average(v.max(axis=1).reshape(ne, nq))
            out[f"{name}_mean"] = die.element_average(v.mean(axis=1).reshape(ne, nq))
        return out

    def result(self, unloaded: bool) -> DieCompactionResult:
        """The result of the steps committed so far."""
        die, rec = self.die, self.record
        ub = np.array(rec["ubar"], dtype=float)
        pf = np.array(rec["P"], dtype=float)
        peak = self.fields.get("peak", {"u": np.zeros((die.mesh.p.shape[1], 2))})
        final = self.fields.get("final", peak)
        total = time.perf_counter() - self.t_start
        n = max(len(ub), 1)
        timings = {"total": total, "per_step": total / n}
        for k, v in self.clock.items():
            timings[k] = v
            timings[f"{k}_per_step"] = v / n
        return DieCompactionResult(
            width=die.width,
            height=die.height,
            wall=self.wall,
            mu=self.mu,
            punch=self.punch,
            e0=self.e0,
            mesh=die.mesh,
            cell_type=die.cell_type,
            punch_displacement=ub,
            punch_force=pf,
            punch_pressure_mpa=pf / (die.width * PSEUDO_THICKNESS) / 1e6,
            bottom_force=np.array(rec["B"], dtype=float),
            wall_force=np.array(rec["W"], dtype=float),
            void_ratio=peak.get("void_ratio", np.full(die.n_elements, self.e0)),
            void_ratio_final=final.get("void_ratio", np.full(die.n_elements, self.e0)),
            newton=rec["newton"],
            iterations=np.array(rec["iterations"], dtype=int),
            unloading=np.array(rec["unloading"], dtype=bool),
            wall_contact=np.array(rec["contact"], dtype=int),
            n_wall_nodes=int(die.wall.size),
            step_time=np.array(rec["step_time"], dtype=float),
            peak=peak,
            final=final,
            cuts=self.cuts,
            unloaded_to_zero=unloaded,
            n_points=die.n_points,
            timings=timings,
        )


#: What a run records per committed step.
_RECORD = ("ubar", "P", "B", "W", "newton", "iterations", "unloading", "step_time", "contact")


# --------------------------------------------------------------------------------------------
# Pictures


def plot_force_displacement(
    results: Sequence[DieCompactionResult],
    path: str | Path,
    labels: Sequence[str] | None = None,
    title: str = "Die compaction: punch force against punch displacement",
) -> Path:
    """Draw the punch pressure (MPa) and force against the punch displacement, one curve each.

    Parameters
    ----------
    results
        The runs to draw.
    path
        The PNG to write.
    labels
        One label per run (by default its wall condition).
    title
        The figure's title.

    Returns
    -------
    pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.8), dpi=120)
    styles = ["-", "--", ":", "-.", (0, (5, 1, 1, 1))]
    for i, res in enumerate(results):
        label = labels[i] if labels else _wall_label(res)
        x = np.concatenate([[0.0], res.punch_displacement]) * 1e3
        y = np.concatenate([[0.0], res.punch_pressure_mpa])
        ax.plot(x, y, label=label, lw=1.6, ls=styles[i % len(styles)])
        if i == 0 and res.unloading.any():
            k = int(np.argmax(res.unloading))  # the first unloading step
            j = max(k // 2, 1)
            ax.annotate(
                "loading",
                (x[j], y[j]),
                (x[j] - 0.25 * x[k], y[j] + 0.25 * y[k]),
                arrowprops={"arrowstyle": "->"},
                fontsize=9,
            )
            m = k + (res.n_steps - k) // 2
            ax.annotate(
                "unloading",
                (x[m], y[m]),
                (x[m] + 0.02 * x[k], y[m] - 0.05 * y[k]),
                arrowprops={"arrowstyle": "->"},
                fontsize=9,
            )
    ax.set_xlabel("punch displacement ū (mm)")
    ax.set_ylabel("punch pressure P / (width · t) (MPa)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend()
    if results:
        res = results[0]
        area = res.width * PSEUDO_THICKNESS  # m²: MPa · m² = MN
        sec = ax.secondary_yaxis(
            "right", functions=(lambda p: p * area * 1e3, lambda f: f / (area * 1e3))
        )
        sec.set_ylabel("punch force P of the plane model (kN)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _wall_label(res: DieCompactionResult) -> str:
    label = f"Coulomb wall, μ = {res.mu:g}" if res.wall == "coulomb" else f"{res.wall} wall"
    return label + (", rough punch" if res.punch == "rough" else "")


def plot_fields(
    res: DieCompactionResult,
    path: str | Path,
    state: str = "peak",
    names: Sequence[str] = ("void_ratio", "D_eta_max", "lambda_c_max"),
    deformed: bool = True,
) -> Path:
    """Draw element fields of one run side by side on the (deformed) mesh.

    Parameters
    ----------
    res
        The run.
    path
        The PNG to write.
    state
        ``"peak"`` (end of loading) or ``"final"`` (after unloading).
    names
        The fields, keys of ``res.peak``.
    deformed
        Draw on the deformed configuration (true scale).

    Returns
    -------
    pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    if state not in ("peak", "final"):
        raise ValueError(f'state = {state!r}: expected "peak" or "final"')
    f = res.peak if state == "peak" else res.final
    names = [n for n in names if n in f]
    titles = {
        "void_ratio": "void ratio e (dark: dense)",
        "D_eta_max": "D_η, largest over θ",
        "D_eta_mean": "D_η, mean over θ",
        "lambda_c_max": "λ_c (mm), largest over θ",
        "lambda_c_mean": "λ_c (mm), mean over θ",
    }
    scale = {"lambda_c_max": 1e3, "lambda_c_mean": 1e3}
    xy = res.mesh.p.T + (f["u"] if deformed else 0.0)
    polys = xy[res.mesh.t.T] * 1e3
    fig, axes = plt.subplots(1, len(names), figsize=(3.0 * len(names), 4.6), dpi=120)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names, strict=True):
        vals = np.asarray(f[name]) * scale.get(name, 1.0)
        coll = PolyCollection(polys, array=vals, cmap="viridis", edgecolors="face")
        ax.add_collection(coll)
        title = titles.get(name, name)
        mid = float(np.mean(vals))
        if np.ptp(vals) <= 1e-9 * max(abs(mid), 1e-300):  # uniform to round-off
            half = max(abs(mid), 1e-300) * 1e-3
            coll.set_clim(mid - half, mid + half)
            title += f"\nuniform: {mid:.5g}"
        ax.set_xlim(-0.05 * res.width * 1e3, 1.05 * res.width * 1e3)
        ax.set_ylim(-0.02 * res.height * 1e3, 1.02 * res.height * 1e3)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x (mm)")
        bar = fig.colorbar(coll, ax=ax, shrink=0.8)
        bar.formatter.set_useOffset(False)
        bar.update_ticks()
    axes[0].set_ylabel("height (mm)")
    where = "at the peak" if state == "peak" else "after unloading"
    fig.suptitle(f"{_wall_label(res)}, {where} (ū = {_state_ubar(res, state) * 1e3:.2f} mm)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _state_ubar(res: DieCompactionResult, state: str) -> float:
    if res.n_steps == 0:
        return 0.0
    if state == "final":
        return float(res.punch_displacement[-1])
    loading = ~res.unloading
    return float(res.punch_displacement[loading][-1]) if loading.any() else 0.0
