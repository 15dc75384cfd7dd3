"""The die-compaction run: arguments, the initial void ratio, Newton's method with the contact
set, step cutting, the load program (loading, then unloading to zero punch force) and its
record."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .assembly import GEOMETRIES, _Die
from .common import _VOID_A, PSEUDO_THICKNESS, WALLS, BatchLike, _count, _positive
from .friction import _wall_terms, _Walls
from .mesh import die_mesh
from .result import DieCompactionResult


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


def _initial_void_ratio(mat: Any, e0: float | None) -> float:
    """e₀ given, or the material's (an ``e0`` or ``initial_void_ratio`` attribute, else Eqn. 61
    of its k_c, k_tau and l)."""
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
    geometry: str = "plane",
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
        The material of every integration point (a :class:`gma.Material`; a 3D one,
        ``dimension=3``, for the cylindrical die).
    width, height
        The column's initial size (m): in the cylindrical die ``width`` is the radius.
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
    geometry
        ``"plane"``: the paper's plane model in a die of parallel walls (the default);
        ``"plane-strain"``: the same die in plane strain with the 3D material (ε33 = 0; forces
        per unit thickness, stresses in Pa); ``"axisymmetric"``: a cylindrical die of radius
        ``width`` with the 3D material (``docs/fe.md``, "The cylindrical die"): the mesh is
        the half section r ∈ [0, width], the axis r = 0 holds u_r = 0, the wall at r = width
        takes the wall condition, and the hoop strain comes from the radial displacement.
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
        The initial void ratio; by default the material's ``initial_void_ratio`` (a scene's
        or a fit's e₀, else Eqn. 61 of its parameters, ``docs/model.md`` §6).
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
    if geometry not in GEOMETRIES:
        raise ValueError(
            f"geometry = {geometry!r}: expected one of {', '.join(map(repr, GEOMETRIES))}"
        )
    dimension = getattr(mat, "dimension", 2)
    if batch_factory is None and dimension != (2 if geometry == "plane" else 3):
        raise ValueError(
            f"mat = a material of dimension {dimension}: expected "
            + (
                f"a 3D material (gma.Material(..., dimension=3)) for geometry={geometry!r}"
                if geometry != "plane"
                else "the plane model's (dimension 2) for the plane die, or "
                'geometry="plane-strain" or "axisymmetric" with a 3D material'
            )
        )
    if wall != "coulomb":
        mu = 0.0
    e0_value = _initial_void_ratio(mat, e0)
    die = _Die(
        die_mesh(width, height, nx, ny, element=element, distortion=distortion),
        width,
        height,
        geometry=geometry,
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
        # No friction at the walls: rollers, or a Coulomb wall with μ = 0 (the same predictor
        # at a load reversal, so the two are the same die to the bit)
        self.frictionless = wall == "frictionless" or (wall == "coulomb" and mu == 0.0)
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
        if die.axisymmetric:  # the axis: u_r = 0
            dofs.append(die.xdof[die.axis])
            vals.append(np.zeros(die.axis.size))
        if self.wall == "sticking":
            yd = die.ydof[die.wall[die.slide[(cl & walls.stuck)[die.slide]]]]
            dofs.append(yd)
            vals.append(u_ref[yd])
        if self.punch == "rough":
            dofs.append(die.xdof[die.top])
            vals.append(u_ref[die.xdof[die.top]])
        elif not cl.any() and not die.axisymmetric:  # nothing holds the column sideways: pin
            # the bottom's middle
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
                    "r": ev["r"],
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
        if self.last_du is not None and (self.last_dubar * dub > 0.0 or self.frictionless):
            # the last increment, scaled (and reversed at a reversal without friction)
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
        """The punch force, the bottom's and the walls' (N) of a solved step.

        The punch's and the bottom's are the reactions r = f_int − T on their prescribed y
        dofs: the friction at the top corners (which move with the punch) is the punch's.
        """
        die = self.die
        fint, r = sol["fint"], sol["r"]
        p_force = -float(np.sum(r[die.ydof[die.top]]))
        b_force = float(np.sum(r[die.ydof[die.bottom]]))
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
        m = die.n_stress
        picked = {"plane": slice(None), "plane-strain": [0, 1, 3], "axisymmetric": slice(0, 4)}
        s = sol["s"][:, picked[die.geometry]].reshape(ne, nq, m)
        out: dict[str, np.ndarray] = {
            "u": np.column_stack([uu[die.xdof], uu[die.ydof]]),
            "void_ratio": die.element_average((1.0 + self.e0) * det - 1.0),
            "S": np.column_stack([die.element_average(s[:, :, i]) for i in range(m)]),
        }
        # The plane model's S (N/m) over the pseudo-thickness; the 3D material's is in Pa.
        out["sigma_mpa"] = -out["S"] / (1.0 if die.solid else PSEUDO_THICKNESS) / 1e6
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
            geometry=die.geometry,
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
            punch_pressure_mpa=pf / _punch_area(die) / 1e6,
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


def _punch_area(die: _Die) -> float:
    """The punch's area (m²): π R² in the cylindrical die, width × t in the plane (t the
    pseudo-thickness, ``docs/model.md`` §6), width × 1 m in plane strain (forces per metre)."""
    if die.axisymmetric:
        return math.pi * die.width**2
    return die.width * (1.0 if die.solid else PSEUDO_THICKNESS)


#: What a run records per committed step.
_RECORD = ("ubar", "P", "B", "W", "newton", "iterations", "unloading", "step_time", "contact")
