"""The dies with the 3D material (``gma.fe.die_compaction(..., geometry="axisymmetric")``, the
cylindrical die of docs/fe.md "The cylindrical die", and ``geometry="plane-strain"``): with
frictionless walls each is the homogeneous material point to 1e-9 (punch force) on a regular
and a distorted mesh, its walls let go where the point's lateral stress would pull; the
discrete tangent with the hoop terms is the central difference of the internal forces; with
Coulomb walls the cylinder's density falls with depth, is lowest at the bottom centre, and
with a rough punch highest at the top by the wall."""

import math

import numpy as np
import pytest

import gma
from gma import fe

R, H = 0.02, 0.04


@pytest.fixture(scope="module")
def mat3() -> gma.Material:
    """The 3D material on a small Lebedev rule (fast; the die's checks hold on any rule)."""
    return gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "points": 26})


def material_point(
    mat: gma.Material, punch: np.ndarray, geometry: str = "axisymmetric"
) -> tuple[np.ndarray, np.ndarray]:
    """The homogeneous die at the punch displacements: per step the punch force −F_zz S_zz A
    (the first Piola traction on the reference section A: π R², or R × 1 m in plane strain)
    and F_rr. Each step is one integrate from the committed state with the lateral strains
    zero; where that leaves S_rr > 0 (the wall would pull), the lateral strain g is solved for
    S_rr = 0 by Newton's method: G_rr = G_θθ = g in the cylinder (a homogeneous radial
    expansion u_r = a r; the Lebedev rule's symmetry under swapping axes 1 and 3 keeps
    S_θθ = S_rr), G11 = g in plane strain (G33 = 0)."""
    axi = geometry == "axisymmetric"
    area = math.pi * R**2 if axi else R
    point = gma.Batch(mat, 1)
    forces, f_rr = [], []
    scale = 0.0
    for ub in punch:
        f_zz = 1.0 - ub / H
        e = np.array([[0.0, 0.5 * (f_zz * f_zz - 1.0), 0.0, 0.0, 0.0, 0.0]])
        s, k = point.integrate(e)
        scale = max(scale, abs(s[0, 1]))
        g = 0.0
        if s[0, 0] > 0.0:
            for _ in range(50):
                e[0, 0] = g
                if axi:
                    e[0, 2] = g
                s, k = point.integrate(e)
                if abs(s[0, 0]) <= 1e-13 * scale:
                    break
                g -= s[0, 0] / (k[0, 0, 0] + (k[0, 0, 2] if axi else 0.0))
            else:
                raise AssertionError("the lateral Newton iteration did not converge")
        point.update()
        forces.append(-f_zz * s[0, 1] * area)
        f_rr.append(math.sqrt(1.0 + 2.0 * g))
    return np.array(forces), np.array(f_rr)


@pytest.mark.parametrize("geometry", ["axisymmetric", "plane-strain"])
@pytest.mark.parametrize(("nx", "ny", "distortion"), [(1, 1, 0.0), (3, 5, 0.25)])
def test_the_frictionless_3d_dies_are_the_material_point(
    mat3: gma.Material, nx: int, ny: int, distortion: float, geometry: str
) -> None:
    res = fe.die_compaction(
        mat3,
        R,
        H,
        nx,
        ny,
        wall="frictionless",
        punch_strain=0.08,
        steps=12,
        geometry=geometry,
        distortion=distortion,
    )
    assert res.geometry == geometry and res.unloaded_to_zero
    expected, f_rr = material_point(mat3, res.punch_displacement, geometry)
    peak = np.max(expected)
    big = np.abs(expected) >= 1e-6 * peak  # every step but the landing on P = 0
    rel = np.abs(res.punch_force - expected)[big] / np.abs(expected[big])
    assert big.sum() >= res.n_steps - 1
    assert np.max(rel) <= 1e-9, np.max(rel)
    assert np.max(np.abs(res.punch_force - expected)) <= 1e-8 * peak
    # the walls let go exactly where the point's lateral stress would pull
    np.testing.assert_array_equal(res.wall_contact == 0, f_rr != 1.0)
    # one void ratio everywhere: e = (1 + e₀) det F − 1 with det F = F_zz (F_rr = F_θθ = 1)
    k = int(np.flatnonzero(~res.unloading)[-1])
    f_zz = 1.0 - res.punch_displacement[k] / H
    np.testing.assert_allclose(res.void_ratio, (1.0 + res.e0) * f_zz - 1.0, rtol=1e-9)
    # the punch pressure is the force over the section
    area = math.pi * R**2 if geometry == "axisymmetric" else R
    np.testing.assert_allclose(res.punch_pressure_mpa, res.punch_force / area / 1e6)
    s = res.peak["S"]
    if geometry == "axisymmetric":  # the peak's stress state: S_rr = S_θθ, no shear
        np.testing.assert_allclose(s[:, 0], s[:, 2], rtol=1e-9)
    assert np.abs(s[:, -1]).max() <= 1e-9 * np.abs(s[:, 1]).max()


def test_the_axisymmetric_tangent_is_the_central_difference_of_the_forces(
    mat3: gma.Material,
) -> None:
    die = fe._Die(fe.die_mesh(R, H, 2, 3, distortion=0.2), R, H, geometry="axisymmetric")
    batch = gma.Batch(mat3, die.n_points)
    rng = np.random.default_rng(3)
    # a compressed, sheared, radially moving state (u_r ≠ 0 off the axis: hoop strains)
    p = die.mesh.p
    u = np.zeros(die.n_dofs)
    u[die.ydof] = -0.03 * p[1] + 1e-3 * H * rng.standard_normal(p.shape[1])
    u[die.xdof] = 0.01 * p[0] * (1.0 + p[1] / H) + 1e-4 * R * rng.standard_normal(p.shape[1])
    u[die.xdof[die.axis]] = 0.0

    def forces(v: np.ndarray, with_k: bool = False):
        f, strain, _ = die.deformation(v)
        s, c = batch.integrate(strain)
        fint = die.internal_force(f, s)
        k = die.stiffness(f, s, c) if with_k else None
        return fint, k

    _, k = forces(u, True)
    direction = rng.standard_normal(die.n_dofs) * 1e-7
    h = 1e-3
    fd = (forces(u + h * direction)[0] - forces(u - h * direction)[0]) / (2 * h)
    err = np.linalg.norm(k @ direction - fd) / np.linalg.norm(fd)
    assert err <= 1e-6, err


def _grid(res: fe.DieCompactionResult, nx: int, ny: int) -> np.ndarray:
    """Element values on an (ny, nx) grid, row 0 at the bottom, column 0 at the axis."""
    centres = res.mesh.p[:, res.mesh.t].mean(axis=1)
    i = np.floor(centres[0] / (res.width / nx)).astype(int)
    j = np.floor(centres[1] / (res.height / ny)).astype(int)
    out = np.full((ny, nx), np.nan)
    out[j, i] = res.void_ratio
    return out


@pytest.mark.parametrize("punch", ["smooth", "rough"])
def test_the_coulomb_cylinder_has_the_density_pattern_of_single_action_pressing(
    mat3: gma.Material, punch: str
) -> None:
    nx, ny = 4, 8
    res = fe.die_compaction(
        mat3,
        R,
        H,
        nx,
        ny,
        wall="coulomb",
        mu=0.2,
        punch=punch,
        punch_strain=0.08,
        steps=10,
        unload=False,
        geometry="axisymmetric",
    )
    e = _grid(res, nx, ny)
    # denser towards the punch: the layer means' void ratio falls from the bottom (row 0) up
    assert np.all(np.diff(e.mean(axis=1)) < 0.0)
    assert np.unravel_index(np.argmax(e), e.shape) == (0, 0)  # loosest: bottom centre
    densest = np.unravel_index(np.argmin(e), e.shape)
    assert densest[0] == ny - 1  # under the punch
    if punch == "rough":  # the top corners cannot flow inwards: densest by the wall
        assert densest == (ny - 1, nx - 1)
    # the wall takes a share of the punch force by friction, the bottom the rest
    k = ~res.unloading
    np.testing.assert_allclose(
        res.punch_force[k][-1], res.bottom_force[k][-1] + res.wall_force[k][-1], rtol=1e-8
    )
    assert 0.05 < res.wall_force[k][-1] / res.punch_force[k][-1] < 0.5


def test_the_cylinder_wants_a_3d_material_and_a_known_geometry(mat3: gma.Material) -> None:
    with pytest.raises(ValueError, match="expected a 3D material"):
        fe.die_compaction(gma.Material("toyoura", n_theta=16), geometry="axisymmetric")
    with pytest.raises(ValueError, match="geometry = 'cylinder': expected one of"):
        fe.die_compaction(mat3, geometry="cylinder")
    with pytest.raises(ValueError, match="plane model's"):
        fe.die_compaction(mat3)
