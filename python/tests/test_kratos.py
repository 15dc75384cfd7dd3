"""gma's UMAT inside Kratos Multiphysics (docs/umat.md, "Kratos"): an oedometer of 2×2×2
hexahedra with SmallStrainUMAT3DLaw, and one of 2×2 quadrilaterals in plane strain with
SmallStrainUMAT2DPlaneStrainLaw, loaded, unloaded and reloaded; at every integration point and
step the stress Kratos gets from the library is gma.Batch's at the strain Kratos computed, to
1e-10; Kratos' Newton iteration converges in a few iterations (the consistent tangent); a
run on 2 threads (the UMAT called from both at once) gives the results of a run on 1; and a
non-homogeneous problem, a die in plane strain with sticking walls, solved by Kratos (small
strain) and by gma.fe (total Lagrangian) agrees to the small-strain difference."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO
from kratos_oedometer import run, sticking_die
from test_run_scene import gma_binary

import gma
from gma import fe

POINTS = 110
#: The top's displacement over the height at each step: load to 2 %, unload to 1 %, reload
#: to 3 % (damage, plasticity and their unloading branches).
PATH = list(
    np.r_[
        np.linspace(-0.0025, -0.02, 8),
        np.linspace(-0.0175, -0.01, 4),
        np.linspace(-0.0125, -0.03, 8),
    ]
)
#: Kratos' shear order (12 23 13) against gma's (12 13 23): the same permutation both ways.
KRATOS = [0, 1, 2, 3, 5, 4]


def library() -> Path:
    """The UMAT library: $GMA_UMAT_LIB (set by `cargo xtask test`), else the release build."""
    path = Path(os.environ.get("GMA_UMAT_LIB", REPO / "target" / "release" / "libgma_umat.so"))
    assert path.is_file(), f"no UMAT library at {path}: run `cargo build --release -p gma-umat`"
    return path


def write_material(folder: Path, dimension: int) -> tuple[str, dict]:
    """The Kratos material file `gma umat props --format kratos` writes, for the dimension."""
    law = "3d" if dimension == 3 else "plane-strain"
    text = subprocess.run(
        [
            gma_binary(),
            "umat",
            "props",
            "--preset",
            "toyoura",
            "--points",
            str(POINTS),
            "--format",
            "kratos",
            "--kratos-law",
            law,
            "--library",
            str(library()),
        ],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    path = folder / f"MaterialParameters-{law}.json"
    path.write_text(text)
    return str(path), json.loads(text)


@pytest.fixture(scope="module", params=[3, 2], ids=["3d", "plane-strain"])
def material_file(request, tmp_path_factory):
    """The dimension, the path of its Kratos material file and the file's contents."""
    path, material = write_material(tmp_path_factory.mktemp("kratos"), request.param)
    return request.param, path, material


def gma_stresses(strains):
    """gma.Batch along the integration points' strains (3D, gma's order), step by step."""
    m = gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "points": POINTS})
    b = gma.Batch(m, len(strains[0]))
    out = []
    for e in strains:
        s, _ = b.integrate(np.ascontiguousarray(e))
        b.update()
        out.append(s)
    return out


def to_gma(kratos_vectors, dimension):
    """Kratos' per-point vectors in gma's 3D order."""
    v = np.asarray(kratos_vectors)
    if dimension == 3:
        return v[:, KRATOS]
    g = np.zeros((len(v), 6))
    g[:, :4] = v[:, :4]  # plane strain: 11 22 33 12, the other shears zero
    return g


def test_kratos_with_the_umat_is_the_batch_at_every_integration_point(material_file):
    dimension, path, material = material_file
    assert material["properties"][0]["Material"]["Variables"]["UMAT_PARAMETERS"][5] == 1.0
    r = run(path, dimension, PATH)
    strains = [to_gma(g, dimension) for g in r["strain"]]
    want = gma_stresses(strains)
    worst = 0.0
    for step, (k, w) in enumerate(zip(r["stress"], want, strict=True)):
        got = to_gma(k, dimension)
        scale = np.abs(w).max()
        worst = max(worst, np.abs(got - w).max() / scale)
        assert np.abs(got - w).max() <= 1e-10 * scale, f"step {step + 1}"
        # The strain is the oedometer's: the vertical one prescribed, the others zero.
        vertical = dimension - 1
        assert np.abs(strains[step][:, vertical] - PATH[step]).max() <= 1e-12
        others = np.delete(strains[step], vertical, axis=1)
        assert np.abs(others).max() <= 1e-15
    # A quadratically converging Newton iteration: a few iterations per step.
    assert max(r["iterations"]) <= 6, r["iterations"]
    print(
        f"{dimension}D: {len(PATH)} steps, {len(strains[0])} integration points, largest "
        f"relative difference {worst:.1e}, iterations {r['iterations']}, "
        f"Kratos {r['seconds']:.2f} s"
    )


def test_two_threads_give_the_results_of_one(material_file):
    dimension, path, _ = material_file
    one = run(path, dimension, PATH[:10], threads=1)
    two = run(path, dimension, PATH[:10], threads=2)
    worst = 0.0
    for a, b in zip(one["stress"], two["stress"], strict=True):
        # The same UMAT results; Kratos' parallel assembly may add in another order, which
        # changes the solution at round-off at most.
        worst = max(worst, np.abs(a - b).max() / np.abs(a).max())
    assert worst <= 1e-12, worst
    assert one["iterations"] == two["iterations"]
    print(f"{dimension}D: 1 and 2 threads differ by {worst:.1e} (relative)")


def test_a_sticking_die_in_kratos_and_in_gma_fe_differ_by_the_small_strain_difference(
    tmp_path,
):
    """Kratos' small-strain elements give the stress of the linearised strain sym ∇u, gma.fe
    that of G = ½(FᵀF − I) with the equilibrium of the deformed body: their punch forces
    differ at first order in the strain ε = ū/H and agree as ε → 0. In the homogeneous
    (frictionless) die the difference is the material point's (P_small − P)/P = 1.5 ε (from
    the batch, below); the sticking walls shear the column and rotate it near the walls, whose
    ½ HᵀH terms the law's narrow tension/compression switch (α/L = 2.5e-3) feels, so the
    difference per unit strain is larger there and grows with ε."""
    path, _ = write_material(tmp_path, 3)  # plane strain by hexahedra with u_z = 0
    width, height, nx, ny = 0.05, 0.1, 4, 8
    m = gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "points": POINTS})
    ratios = []
    for steps, peak in [(1, 2e-4), (2, 1e-3)]:
        strains = [peak * (k + 1) / steps for k in range(steps)]
        k = sticking_die(path, width, height, nx, ny, strains)
        g = fe.die_compaction(
            m,
            width,
            height,
            nx,
            ny,
            wall="sticking",
            punch_strain=peak,
            steps=steps,
            unload=False,
            geometry="plane-strain",
        )
        # the same problem: the same wall nodes let go (the smooth punch's top corners)
        assert list(g.wall_contact) == k["contact"]
        d = (np.array(k["force"]) - g.punch_force) / g.punch_force
        ratios += list(d / np.array(strains))
        print(
            f"ε = {strains}: Kratos {k['force']} N/m, gma.fe {list(g.punch_force)} N/m, "
            f"(P_Kratos − P_gma)/P_gma = {list(d)}"
        )
    # the homogeneous die's first-order difference, from the material point
    b = gma.Batch(m, 2)
    e = 1e-4
    s, _ = b.integrate(np.array([[0, -e, 0, 0, 0, 0], [0, -e + e * e / 2, 0, 0, 0, 0.0]]))
    homogeneous = (s[0, 1] - (1 - e) * s[1, 1]) / ((1 - e) * s[1, 1]) / e
    assert 1.0 < homogeneous < 2.0
    # first order in ε, of the homogeneous die's size as ε → 0, and growing with ε
    assert 0.0 < ratios[0] < 1.5 * homogeneous, ratios
    assert all(0.0 < r < 10.0 for r in ratios), ratios
    assert ratios == sorted(ratios), ratios
