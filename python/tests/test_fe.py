"""Tests of gma.fe, the die-compaction finite-element problem with the GMA law.

Every check compares with an independent expectation: the closed-form St-Venant–Kirchhoff
die (the stand-in of ``standin.py``), one gma material point driven along the homogeneous
die's history, central differences of the discrete internal forces, Newton's quadratic rate,
the force balance of the die and the ordering that friction must produce. Meshes and N_θ are
small where the point is the algorithm; docs/fe.md has the larger runs.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

# gma.fe needs the fe extra (scikit-fem, meshio, matplotlib), which the test extra installs: a
# missing one fails the suite at collection, it does not skip it.
from fe_helpers import FlakyBatch, RecordingBatch, material_point_die, observed_order
from standin import StVKBatch, StVKMaterial, stvk_factory

import gma
from gma import fe

W, H = 0.05, 0.1


@pytest.fixture(scope="module")
def mat16() -> gma.Material:
    """Toyoura (mid-dense) on a coarse grid: the algorithm's tests do not need accuracy in θ."""
    return gma.Material(preset="toyoura", n_theta=16)


FRICTION_RUN = dict(width=W, height=H, nx=4, ny=8, punch_strain=0.06, steps=12, unload=False)


@pytest.fixture(scope="module")
def friction_data(
    mat16: gma.Material,
) -> tuple[dict[str, fe.DieCompactionResult], dict[str, np.ndarray]]:
    """The same die loaded to ū/H = 0.06 with every wall condition (4 × 8 quads, 12 steps),
    and the stresses of every run's last (committed) state."""
    runs, stresses = {}, {}
    for name, kw in [(f"mu={mu}", {"wall": "coulomb", "mu": mu}) for mu in (0.0, 0.1, 0.2, 0.4)] + [
        ("frictionless", {"wall": "frictionless"}),
        ("sticking", {"wall": "sticking"}),
    ]:
        box: list[RecordingBatch] = []

        def factory(m: gma.Material, n: int, box: list[RecordingBatch] = box) -> RecordingBatch:
            box.append(RecordingBatch(gma.Batch(m, n_points=n)))
            return box[-1]

        runs[name] = fe.die_compaction(mat16, **kw, **FRICTION_RUN, batch_factory=factory)
        stresses[name] = box[0].last_stress
    return runs, stresses


@pytest.fixture(scope="module")
def friction_runs(
    friction_data: tuple[dict[str, fe.DieCompactionResult], dict[str, np.ndarray]],
) -> dict[str, fe.DieCompactionResult]:
    """The runs of :func:`friction_data`."""
    return friction_data[0]


def nodal_vector(die: fe._Die, u: np.ndarray) -> np.ndarray:
    """The dof vector of nodal displacements (n_nodes, 2)."""
    vec = np.zeros(die.n_dofs)
    vec[die.xdof], vec[die.ydof] = u[:, 0], u[:, 1]
    return vec


def internal_forces(res: fe.DieCompactionResult, stress: np.ndarray) -> tuple[fe._Die, np.ndarray]:
    """The nodal internal forces of a run's last state, rebuilt from its displacements and its
    points' stresses by the assembly alone (no wall or friction code)."""
    die = fe._Die(res.mesh, res.width, res.height)
    f, _, _ = die.deformation(nodal_vector(die, res.peak["u"]))
    return die, die.internal_force(f, stress)


def wall_nodes(
    res: fe.DieCompactionResult,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The wall nodes from the mesh's coordinates: their indices, outward normal component
    (−1 left, +1 right), and masks of the top corners and of the nodes between the corners."""
    x, y = res.mesh.p
    tol = 1e-9 * res.height
    nodes = np.flatnonzero((np.abs(x) < tol) | (np.abs(x - res.width) < tol))
    side = np.where(x[nodes] < 0.5 * res.width, -1.0, 1.0)
    top = np.abs(y[nodes] - res.height) < tol
    between = (y[nodes] > tol) & ~top
    return nodes, side, top, between


def point_void_ratios(res: fe.DieCompactionResult, state: str = "peak") -> np.ndarray:
    """The void ratio at every integration point of a run's state, from its displacements."""
    die = fe._Die(res.mesh, res.width, res.height)
    u = (res.peak if state == "peak" else res.final)["u"]
    vec = np.zeros(die.n_dofs)
    vec[die.xdof], vec[die.ydof] = u[:, 0], u[:, 1]
    _, _, det = die.deformation(vec)
    return (1.0 + res.e0) * det - 1.0


# --------------------------------------------------------------------------------------------
# Patch-type checks


@pytest.mark.parametrize("element", ["quad", "tri"])
def test_zero_displacement_and_rigid_motions_give_zero_strain_stress_and_force(
    mat16: gma.Material, element: str
) -> None:
    die = fe._Die(fe.die_mesh(W, H, 3, 4, element=element, distortion=0.2), W, H)
    batch = gma.Batch(mat16, n_points=die.n_points)
    p = die.mesh.p
    zero = np.zeros(die.n_dofs)
    translation = zero.copy()
    translation[die.xdof], translation[die.ydof] = 0.013, -0.021
    angle = 0.3  # a finite rotation: G = ½(RᵀR − I) = 0
    c, s = math.cos(angle), math.sin(angle)
    rotation = zero.copy()
    rotation[die.xdof] = (c - 1.0) * p[0] - s * p[1]
    rotation[die.ydof] = s * p[0] + (c - 1.0) * p[1]
    k_scale = None
    for name, u in (("zero", zero), ("translation", translation), ("rotation", rotation)):
        f, strain, _ = die.deformation(u)
        stress, tangent = batch.integrate(strain)
        fint = die.internal_force(f, stress)
        batch.revert()
        if k_scale is None:
            k_scale = float(np.max(np.abs(tangent)))  # the virgin stiffness, N/m
        if name == "zero":  # exactly
            assert np.all(strain == 0.0) and np.all(stress == 0.0) and np.all(fint == 0.0)
        else:  # to the round-off of Σ ∇N_a = 0 and cos² + sin² = 1
            assert np.max(np.abs(strain)) <= 1e-15, name
            assert np.max(np.abs(stress)) <= 1e-14 * k_scale, name
            assert np.max(np.abs(fint)) <= 1e-14 * k_scale * W, name


# --------------------------------------------------------------------------------------------
# The homogeneous die


def test_frictionless_stvk_die_matches_the_closed_form_on_a_distorted_mesh() -> None:
    m = StVKMaterial()
    res = fe.die_compaction(
        m,
        nx=3,
        ny=5,
        wall="frictionless",
        punch_strain=0.2,
        steps=5,
        unload=False,
        distortion=0.25,
        batch_factory=stvk_factory,
    )
    f22 = 1.0 - res.punch_displacement / H
    g22 = 0.5 * (f22**2 - 1.0)
    expected = -f22 * (m.lam + 2.0 * m.mu) * g22 * W
    np.testing.assert_allclose(res.punch_force, expected, rtol=1e-12)


@pytest.mark.parametrize(("nx", "ny", "distortion"), [(1, 1, 0.0), (3, 5, 0.25)])
def test_frictionless_gma_die_is_the_material_point(
    mat16: gma.Material, nx: int, ny: int, distortion: float
) -> None:
    res = fe.die_compaction(
        mat16, nx=nx, ny=ny, wall="frictionless", punch_strain=0.1, steps=20, distortion=distortion
    )
    assert res.unloaded_to_zero and res.unloading.any()
    expected, _, f11 = material_point_die(mat16, res.punch_displacement, H, W)
    peak = np.max(expected)
    big = np.abs(expected) >= 1e-6 * peak  # every step but the landing on P = 0
    assert big.sum() >= res.n_steps - 1
    rel = np.abs(res.punch_force - expected)[big] / np.abs(expected[big])
    assert np.max(rel) <= 1e-9
    assert np.max(np.abs(res.punch_force - expected)) <= 1e-12 * peak
    # the unloading's tail leaves the walls (S11 > 0 under G11 = 0), in the die and the point
    separated = res.wall_contact == 0
    np.testing.assert_array_equal(separated, f11 != 1.0)
    # and it does leave them, in the last steps of the unloading only (docs/fe.md)
    first = int(np.argmax(separated))
    assert separated.any() and separated[first:].all() and res.unloading[first]
    for state in ("peak", "final"):
        e = point_void_ratios(res, state)
        assert np.ptp(e) <= 1e-12, state


# --------------------------------------------------------------------------------------------
# Newton and the tangent


def _quadratic_ratios(res: fe.DieCompactionResult) -> list[float]:
    """ρ_{k+1}/ρ_k² of every step's Newton residuals ρ = r/P_peak, inside the region of
    convergence (ρ_k < 1e-2) and above round-off (ρ_{k+1} > 1e-13)."""
    scale = float(np.max(res.punch_force))
    out = []
    for norms in res.newton:
        rho = np.asarray(norms) / scale
        out += [b / a**2 for a, b in itertools.pairwise(rho) if a < 1e-2 and b > 1e-13]
    return out


def test_newton_converges_quadratically_on_the_sticking_die(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    mat = gma.Material(preset="toyoura", n_theta=32)
    kwargs = dict(nx=4, ny=8, wall="sticking", punch_strain=0.08, steps=8)
    res = fe.die_compaction(mat, **kwargs)
    ratios = _quadratic_ratios(res)
    assert len(ratios) >= res.n_steps
    # measured: 0.3 to 2e2; linear convergence at rate c would give c/ρ_k, 1e4 and more here
    assert max(ratios) <= 1e3, sorted(ratios)[-5:]
    assert res.mean_iterations <= 6.0  # measured 4.6, contact rounds included
    scale = float(np.max(res.punch_force))
    assert all(n[-1] / scale <= 1e-10 for n in res.newton)

    # The same criterion sees a tangent without its geometric part. Newton still converges
    # on it, linearly, given the iterations (measured: every step, 14.9 iterations a step,
    # ratios up to 2.7e10), so the criterion is applied to as many steps as above.
    stiffness = fe._Die.stiffness
    monkeypatch.setattr(
        fe._Die, "stiffness", lambda self, f, s, c, geometric=True: stiffness(self, f, s, c, False)
    )
    broken = fe.die_compaction(mat, **kwargs, max_iterations=60)
    assert broken.n_steps >= res.n_steps and broken.cuts == 0
    assert max(_quadratic_ratios(broken)) > 1e4
    assert broken.mean_iterations > 2.0 * res.mean_iterations


def _loaded_state(
    mat: gma.Material, wall: str
) -> tuple[fe._Die, gma.Batch, np.ndarray, np.ndarray]:
    """A die loaded into damage and plasticity, its batch (committed at the peak) and a
    displacement a little further along the loading, where every point keeps loading."""
    box: dict[str, gma.Batch] = {}

    def factory(m: gma.Material, n: int) -> gma.Batch:
        box["b"] = gma.Batch(m, n_points=n)
        return box["b"]

    res = fe.die_compaction(
        mat,
        nx=3,
        ny=4,
        wall=wall,
        mu=0.3,
        punch_strain=0.08,
        steps=4,
        unload=False,
        batch_factory=factory,
    )
    die = fe._Die(res.mesh, W, H)
    u = np.zeros(die.n_dofs)
    u[die.xdof], u[die.ydof] = res.peak["u"][:, 0], res.peak["u"][:, 1]
    # A compressive increment in both directions (ΔG negative definite) loads every direction
    # further; a direction with no increment would sit on the kink of its KKT conditions.
    ahead = u.copy()
    ahead[die.xdof] -= 6e-4 * res.mesh.p[0]
    ahead[die.ydof] -= 1e-3 * res.mesh.p[1]
    damage = box["b"].field("D_eta")
    plastic = box["b"].field("lambda_c")
    assert damage.max() > 0.05 and plastic.max() > 0.0
    return die, box["b"], u, ahead


@pytest.mark.parametrize("wall", ["frictionless", "coulomb"])
def test_discrete_tangent_matches_central_differences_in_a_damaged_plastic_state(
    mat16: gma.Material, wall: str
) -> None:
    die, batch, u_ref, u = _loaded_state(mat16, wall)
    walls = fe._Walls(
        wall,
        0.3 if wall == "coulomb" else 0.0,
        np.ones(die.wall.size, bool),
        np.ones(die.wall.size, bool),
        u_ref,
        1e-6,
    )

    def residual(
        v: np.ndarray, with_k: bool = False
    ) -> tuple[np.ndarray, sp.csr_matrix | None, sp.csr_matrix | None]:
        f, strain, _ = die.deformation(v)
        s, c = batch.integrate(strain)
        fint = die.internal_force(f, s)
        k = die.stiffness(f, s, c) if with_k else None
        knog = die.stiffness(f, s, c, geometric=False) if with_k else None
        r, _, kt = fe._wall_terms(die, walls, v, fint, k)
        return r, kt, knog

    _, kt, knog = residual(u, True)
    rng = np.random.default_rng(7)
    direction = rng.standard_normal(die.n_dofs) * 1e-6  # m: 1 % of the step's increment
    h = 1e-3
    fd = (residual(u + h * direction)[0] - residual(u - h * direction)[0]) / (2 * h)
    err = np.linalg.norm(kt @ direction - fd) / np.linalg.norm(fd)
    err_no_geometry = np.linalg.norm(knog @ direction - fd) / np.linalg.norm(fd)
    batch.revert()
    assert err <= 1e-6
    assert err_no_geometry >= 1e3 * err  # the geometric part is there and is checked


# --------------------------------------------------------------------------------------------
# Step cutting


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_a_failed_integration_is_reverted_and_the_step_cut(mode: str) -> None:
    m = StVKMaterial()
    run = dict(nx=2, ny=3, wall="coulomb", mu=0.2, punch_strain=0.05, steps=4, unload=False)
    clean = fe.die_compaction(m, batch_factory=stvk_factory, **run)

    flaky: list[FlakyBatch] = []

    def factory(mat: StVKMaterial, n: int) -> FlakyBatch:
        flaky.append(FlakyBatch(StVKBatch(mat, n), fail_calls={1, 2, 9}, mode=mode))
        return flaky[0]

    res = fe.die_compaction(m, batch_factory=factory, **run)
    assert flaky[0].failed == 3 and res.cuts >= 2
    assert np.all(np.isfinite(res.punch_force)) and np.all(np.isfinite(res.void_ratio))
    # the cut steps reach the same load levels; the elastic stand-in's path barely matters
    np.testing.assert_allclose(
        res.punch_displacement[-1], clean.punch_displacement[-1], rtol=0, atol=1e-15
    )
    np.testing.assert_allclose(res.punch_force[-1], clean.punch_force[-1], rtol=2e-3)


def test_a_step_that_cannot_converge_raises_with_the_converged_part(mat16: gma.Material) -> None:
    with pytest.raises(fe.ConvergenceError) as info:
        fe.die_compaction(
            mat16,
            nx=2,
            ny=3,
            punch_strain=0.05,
            steps=2,
            max_iterations=1,
            max_cuts=1,
            wall="sticking",
        )
    part = info.value.result
    assert np.all(np.isfinite(part.punch_force))
    assert part.n_steps < 2


# --------------------------------------------------------------------------------------------
# Friction


def test_zero_friction_through_the_coulomb_path_is_the_frictionless_die(
    mat16: gma.Material,
) -> None:
    # The Coulomb wall at μ = 0 computes its friction forces (all zero) and their tangent rows
    # and takes the frictionless wall's predictor at the load reversal: the same bits as the
    # frictionless wall, loading and unloading (to the landing on P = 0).
    run = dict(nx=3, ny=6, punch_strain=0.06, steps=12, unload=True)
    a = fe.die_compaction(mat16, wall="coulomb", mu=0.0, **run)
    b = fe.die_compaction(mat16, wall="frictionless", **run)
    assert a.unloading.any() and a.unloaded_to_zero and a.n_steps == b.n_steps
    np.testing.assert_array_equal(a.punch_force, b.punch_force)
    np.testing.assert_array_equal(a.punch_displacement, b.punch_displacement)
    np.testing.assert_array_equal(a.void_ratio, b.void_ratio)
    np.testing.assert_array_equal(a.void_ratio_final, b.void_ratio_final)
    np.testing.assert_array_equal(a.wall_force, 0.0)
    assert np.ptp(b.void_ratio) <= 1e-12


def test_the_one_element_coulomb_die_has_the_closed_form_corner_friction() -> None:
    # One element: every dof is prescribed (rollers, punch, walls), the state is the
    # homogeneous oedometric one, F = diag(1, 1 − ū/H), and the only wall nodes that slide
    # are the two top corners, which move with the punch: slip Δū per step, so each carries
    # μ p/√(1 + r²) (r the regularisation), p = −S11 H/2 its share of the lateral stress.
    m = StVKMaterial()
    mu, reg = 0.2, 1e-2
    res = fe.die_compaction(
        m,
        nx=1,
        ny=1,
        wall="coulomb",
        mu=mu,
        punch_strain=0.1,
        steps=4,
        unload=False,
        regularisation=reg,
        batch_factory=stvk_factory,
    )
    f22 = 1.0 - res.punch_displacement / H
    g22 = 0.5 * (f22**2 - 1.0)
    s11, s22 = m.lam * g22, (m.lam + 2.0 * m.mu) * g22
    bottom = -f22 * s22 * W
    wall = 2.0 * mu * (-s11 * H / 2.0) / math.sqrt(1.0 + reg**2)
    np.testing.assert_allclose(res.bottom_force, bottom, rtol=1e-12)
    np.testing.assert_allclose(res.wall_force, wall, rtol=1e-12)
    np.testing.assert_allclose(res.punch_force, bottom + wall, rtol=1e-12)


@pytest.mark.parametrize("in_contact", ["none", "one", "some", "all"])
def test_wall_terms_are_the_regularised_coulomb_force_at_every_node_in_contact(
    in_contact: str,
) -> None:
    # The wall terms alone, on given internal forces and displacements (no material): at every
    # rubbing wall node in contact T = −μ p s/√(s² + δ²), p = −side · f_x, s = u_y − u_y,ref,
    # written out here node by node; r = f_int − T on those y dofs and f_int elsewhere. The
    # tangent is K + ∂(−T)/∂u, checked against central differences of r(u) for f_int = K u.
    die = fe._Die(fe.die_mesh(W, H, 3, 4), W, H)
    rng = np.random.default_rng(11)
    n = die.n_dofs
    a = sp.random(n, n, density=0.2, random_state=12, format="csr")
    k = (a @ a.T + sp.identity(n)).tocsr()
    u_ref = 1e-4 * rng.standard_normal(n)
    u = u_ref + 1e-5 * rng.standard_normal(n)
    fint = k @ u
    rubbing = die.rub
    closed = np.zeros(die.wall.size, bool)
    chosen = {"none": [], "one": rubbing[2:3], "some": rubbing[::2], "all": rubbing}[in_contact]
    closed[chosen] = True
    mu, delta = 0.3, 2e-5
    walls = fe._Walls("coulomb", mu, closed, np.zeros(die.wall.size, bool), u_ref, delta)
    r, t_wall, kt = fe._wall_terms(die, walls, u, fint, k)

    want_t = np.zeros(die.wall.size)
    want_r = fint.copy()
    for i in range(die.wall.size):
        if not closed[i]:
            continue
        node = die.wall[i]
        xd, yd = die.xdof[node], die.ydof[node]
        p = -die.wall_side[i] * fint[xd]
        s = u[yd] - u_ref[yd]
        want_t[i] = -mu * p * s / math.sqrt(s * s + delta * delta)
        want_r[yd] = fint[yd] - want_t[i]
    assert np.count_nonzero(want_t) == len(chosen)
    np.testing.assert_allclose(t_wall, want_t, rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(r, want_r, rtol=1e-14, atol=1e-14 * np.abs(fint).max())

    def residual(v: np.ndarray) -> np.ndarray:
        return fe._wall_terms(die, walls, v, k @ v, None)[0]

    # A step of 1e-9 m, far below δ: the central difference's error (h/δ)² is 2.5e-9 of the
    # slope; measured ≤ 6.1e-10.
    direction = 1e-9 * rng.standard_normal(n)
    fd = (residual(u + direction) - residual(u - direction)) / 2.0
    assert np.linalg.norm(kt @ direction - fd) <= 1e-6 * np.linalg.norm(fd)
    # A frictionless or sticking wall adds nothing here (its conditions are dof constraints).
    for kind in ("frictionless", "sticking"):
        other = fe._Walls(kind, 0.0, closed, closed, u_ref, delta)
        r_other, t_other, k_other = fe._wall_terms(die, other, u, fint, k)
        np.testing.assert_array_equal(r_other, fint)
        assert not t_other.any() and k_other is k


def test_sliding_wall_nodes_carry_mu_times_their_normal_force(mat16: gma.Material) -> None:
    # The regularised Coulomb law at every wall node between the corners, with the forces
    # rebuilt by the assembly alone: the node's vertical internal force is the wall's friction
    # (equilibrium of a free dof), its lateral one the normal force p, and the slip of the
    # last step comes from a second run that stops one step earlier.
    mu, reg = 0.2, 1e-2
    run = dict(nx=4, ny=8, wall="coulomb", mu=mu, unload=False, regularisation=reg)
    box: list[RecordingBatch] = []

    def factory(m: gma.Material, n: int) -> RecordingBatch:
        box.append(RecordingBatch(gma.Batch(m, n_points=n)))
        return box[-1]

    res = fe.die_compaction(mat16, punch_strain=0.06, steps=12, batch_factory=factory, **run)
    before = fe.die_compaction(mat16, punch_strain=0.055, steps=11, **run)
    die, fint = internal_forces(res, box[0].last_stress)
    nodes, side, _, between = wall_nodes(res)
    p = -side * fint[die.xdof[nodes]]
    t = fint[die.ydof[nodes]]
    slip = (res.peak["u"] - before.peak["u"])[nodes, 1]
    delta = reg * (res.punch_displacement[-1] - before.punch_displacement[-1])
    assert np.all(p[between] > 0.0)  # every wall node presses on the wall at the peak
    expected = -mu * p * slip / np.sqrt(slip**2 + delta**2)
    assert np.max(np.abs(t - expected)[between]) <= 1e-9 * mu * np.max(p)  # measured 1.3e-13
    # they slide down the wall (the powder follows the punch), so |T| = μ p to within the
    # regularisation's 1 − |s|/√(s² + δ²)
    assert np.all(slip[between] < -10.0 * delta)
    np.testing.assert_allclose(np.abs(t[between]) / p[between], mu, rtol=5e-3)


def test_the_punch_force_grows_with_friction_towards_the_sticking_die(
    friction_runs: dict[str, fe.DieCompactionResult],
) -> None:
    forces = [friction_runs[f"mu={mu}"].punch_force[-1] for mu in (0.0, 0.1, 0.2, 0.4)]
    stick = friction_runs["sticking"].punch_force[-1]
    assert np.all(np.diff(forces) > 1e-3 * forces[0]), forces
    assert forces[-1] < stick
    gaps = stick - np.array(forces)
    assert np.all(np.diff(gaps) < 0.0)
    # at every step, not only the last
    for lo, hi in ((0.0, 0.1), (0.1, 0.2), (0.2, 0.4)):
        assert np.all(friction_runs[f"mu={hi}"].punch_force > friction_runs[f"mu={lo}"].punch_force)


def test_a_large_friction_coefficient_approaches_the_sticking_die(
    mat16: gma.Material, friction_runs: dict[str, fe.DieCompactionResult]
) -> None:
    common = dict(width=W, height=H, nx=4, ny=8, punch_strain=0.06, steps=12, unload=False)
    high = fe.die_compaction(mat16, wall="coulomb", mu=5.0, **common)
    stick = friction_runs["sticking"]
    # Between the corners a large μ holds the powder as the sticking wall does: what reaches
    # the bottom is the same (measured: 100.5 %). The punch force is not: the top corners
    # slide with the punch whatever μ, and their friction 2μp (which the sticking wall, holding
    # the nodes between the corners only, leaves out) grows with μ (measured: 116 %).
    assert abs(high.bottom_force[-1] / stick.bottom_force[-1] - 1.0) < 0.02
    assert high.punch_force[-1] > stick.punch_force[-1]
    # measured: μ = 0.4 reaches 36 % of the sticking die's punch force
    assert friction_runs["mu=0.4"].punch_force[-1] / stick.punch_force[-1] < 0.5


def test_friction_makes_the_density_non_uniform(
    friction_runs: dict[str, fe.DieCompactionResult],
) -> None:
    spreads = [np.ptp(friction_runs[f"mu={mu}"].void_ratio) for mu in (0.1, 0.2, 0.4)]
    assert spreads[0] > 1e-4
    assert np.all(np.diff(spreads) > 0.0)


@pytest.mark.parametrize("name", ["mu=0.1", "mu=0.4", "sticking", "frictionless"])
def test_punch_bottom_and_wall_forces_are_the_sums_of_their_nodal_forces(
    friction_data: tuple[dict[str, fe.DieCompactionResult], dict[str, np.ndarray]], name: str
) -> None:
    # Each force from the rebuilt internal forces of the last state, by its own sum: the
    # bottom's over the bottom nodes, the wall's over the wall nodes between the corners (what
    # the wall holds there) plus, for Coulomb walls, the top corners' friction, closed form:
    # they slide with the punch (slip Δū ≫ δ), μ p/√(1 + r²); the punch's the top nodes' plus
    # that friction, which the punch pushes through.
    res = friction_data[0][name]
    die, fint = internal_forces(res, friction_data[1][name])
    nodes, side, top, between = wall_nodes(res)
    mu = {"mu=0.1": 0.1, "mu=0.4": 0.4}.get(name, 0.0)
    p = -side * fint[die.xdof[nodes]]
    corner = mu * p[top] / math.sqrt(1.0 + 1e-2**2)
    assert top.sum() == 2 and np.all(p[top] > 0.0)
    bottom = np.sum(fint[die.ydof[die.bottom]])
    wall = np.sum(fint[die.ydof[nodes[between]]]) + np.sum(corner)
    punch = -np.sum(fint[die.ydof[die.top]]) + np.sum(corner)
    scale = res.punch_force[-1]
    assert abs(res.bottom_force[-1] - bottom) <= 1e-9 * scale
    assert abs(res.wall_force[-1] - wall) <= 1e-9 * scale
    assert abs(res.punch_force[-1] - punch) <= 1e-9 * scale
    if name == "frictionless":
        assert abs(wall) <= 1e-9 * scale  # the rollers hold nothing vertically
    else:
        assert np.all(res.wall_force > 0.0) and np.all(res.bottom_force < res.punch_force)


def test_the_density_pattern_of_single_action_pressing(
    mat16: gma.Material, friction_runs: dict[str, fe.DieCompactionResult]
) -> None:
    nx, ny = 4, 8
    rough = fe.die_compaction(
        mat16,
        nx=nx,
        ny=ny,
        wall="coulomb",
        mu=0.4,
        punch="rough",
        punch_strain=0.06,
        steps=12,
        unload=False,
    )
    for res in (rough, friction_runs["mu=0.4"]):
        e = _grid(res, nx, ny)
        # the density falls with depth, and the loosest element sits on the die's bottom
        assert np.all(np.diff(e.mean(axis=1)) < 0.0)  # layer averages, bottom to top
        assert np.unravel_index(np.argmax(e), e.shape)[0] == 0
    # a rough punch: the densest element is under the punch at the wall (as in the literature)
    e = _grid(rough, nx, ny)
    assert np.unravel_index(np.argmin(e), e.shape) in ((ny - 1, 0), (ny - 1, nx - 1))
    # a smooth punch lets the top corner flow away from the wall: looser there than inside
    e = _grid(friction_runs["mu=0.4"], nx, ny)
    assert e[-1, 0] > e[-1, nx // 2 - 1]


def _grid(res: fe.DieCompactionResult, nx: int, ny: int) -> np.ndarray:
    """Element values on an (ny, nx) grid, row 0 at the bottom, column 0 at the left wall."""
    centres = res.mesh.p[:, res.mesh.t].mean(axis=1)
    i = np.floor(centres[0] / (res.width / nx)).astype(int)
    j = np.floor(centres[1] / (res.height / ny)).astype(int)
    out = np.full((ny, nx), np.nan)
    out[j, i] = res.void_ratio
    return out


def test_mesh_refinement_converges_the_punch_force(mat16: gma.Material) -> None:
    forces = []
    for n in (2, 4, 8):
        res = fe.die_compaction(
            mat16, nx=n, ny=2 * n, wall="coulomb", mu=0.2, punch_strain=0.05, steps=5, unload=False
        )
        forces.append(res.punch_force[-1])
    d1, d2 = abs(forces[0] - forces[1]), abs(forces[1] - forces[2])
    assert d2 < d1
    p = observed_order(*forces)
    assert p > 0.5, (forces, p)
    assert d2 / forces[2] < 1e-2


# --------------------------------------------------------------------------------------------
# Arguments and outputs


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"nx": 0}, ["nx", "0", "integer"]),
        ({"ny": 2.5}, ["ny", "2.5", "integer"]),
        ({"mu": -0.1}, ["mu", "-0.1", "≥ 0"]),
        ({"wall": "glued"}, ["wall", "glued", "coulomb"]),
        ({"punch_strain": 1.0}, ["punch_strain", "1.0", "(0, 1)"]),
        ({"punch_strain": 0.0}, ["punch_strain", "0.0", "(0, 1)"]),
        ({"width": -1.0}, ["width", "-1.0", "positive"]),
        ({"steps": 0}, ["steps", "0", "integer"]),
        ({"distortion": 0.5}, ["distortion", "0.5", "[0, 0.3]"]),
        ({"element": "hex"}, ["element", "hex", "quad"]),
    ],
)
def test_bad_arguments_raise_value_errors_naming_them(
    kwargs: dict[str, object], words: list[str]
) -> None:
    with pytest.raises(ValueError, match=words[0]) as info:
        fe.die_compaction(StVKMaterial(), batch_factory=stvk_factory, **kwargs)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_outputs_vtk_and_pictures(
    tmp_path: Path, friction_runs: dict[str, fe.DieCompactionResult]
) -> None:
    import meshio

    res = friction_runs["mu=0.2"]
    path = res.write_vtk(tmp_path / "die.vtu")
    back = meshio.read(path)
    assert back.points.shape == (res.mesh.p.shape[1], 3)
    for name in (
        "void_ratio",
        "D_eta_max",
        "D_eta_mean",
        "lambda_c_max",
        "lambda_c_mean",
        "S",
        "sigma_mpa",
    ):
        np.testing.assert_allclose(back.cell_data[name][0], res.peak[name], rtol=1e-15)
    np.testing.assert_allclose(back.point_data["displacement"][:, :2], res.peak["u"], rtol=1e-15)
    np.testing.assert_allclose(
        res.punch_pressure_mpa, res.punch_force / (W * fe.PSEUDO_THICKNESS) / 1e6
    )
    curve = fe.plot_force_displacement([res, friction_runs["frictionless"]], tmp_path / "curve.png")
    fields = fe.plot_fields(res, tmp_path / "fields.png")
    for p in (curve, fields):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
