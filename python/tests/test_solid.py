"""The 3D material and batch (docs/model.md §10) against independent expectations: the
isotropic constants of linear springs (§10.3), central differences of the stress, pickling
bit for bit, the errors; and the dissipated energy in both dimensions against the scene
runner's history."""

import pickle

import numpy as np
import pytest
from conftest import SCENES

import gma

OFF = dict.fromkeys(
    ["duffing", "tension_compression", "normal_damage", "tangential_damage", "plasticity"], False
)
LEBEDEV = {"kind": "lebedev", "points": 302}


def general(f):
    """A compression with every Voigt component non-zero, scaled by f."""
    return np.array([-0.004, -0.012, -0.007, 0.003, -0.002, 0.0015]) * f


def test_linear_springs_give_the_bulk_and_shear_moduli_of_the_sphere():
    m = gma.Material("toyoura", dimension=3, grid=LEBEDEV, effects=OFF)
    p = m.params
    rho = m.grid["density"]
    bulk = 4 * np.pi / 9 * rho * p["l"] ** 2 * p["k_c"]
    mu = 4 * np.pi / 15 * rho * p["l"] ** 2 * (p["k_c"] + 6 * p["k_tau"])
    b = gma.Batch(m, 2)
    e, g = -1e-3, 2e-3
    s, k = b.integrate(np.array([[e, e, e, 0, 0, 0], [0, 0, 0, g, 0, 0]], dtype=float))
    assert s.shape == (2, 6) and k.shape == (2, 6, 6)
    np.testing.assert_allclose(s[0, :3] / (3 * e), bulk, rtol=1e-10)
    np.testing.assert_allclose(s[1, 3] / g, mu, rtol=1e-10)
    np.testing.assert_allclose(np.diag(k[0])[3:], mu, rtol=1e-10)
    np.testing.assert_allclose(k[0][:3, :3].sum(axis=1) / 3, bulk, rtol=1e-10)


def central_differences(b, e, h=1e-7):
    """dS/dε by central differences from the batch's committed state."""
    fd = np.empty((6, 6))
    for j in range(6):
        d = np.zeros(6)
        d[j] = h
        sp, _ = b.integrate((e + d)[None, :], tangent=False)
        sm, _ = b.integrate((e - d)[None, :], tangent=False)
        fd[:, j] = (sp[0] - sm[0]) / (2 * h)
    b.revert()
    return fd


@pytest.mark.parametrize("damaged", [False, True])
def test_the_tangent_is_the_derivative_of_the_stress(damaged):
    effects = None if damaged else {"normal_damage": False, "tangential_damage": False}
    effects = effects if damaged else {**effects, "plasticity": False}
    m = gma.Material(
        "toyoura", dimension=3, grid={"kind": "lebedev", "points": 110}, effects=effects
    )
    b = gma.Batch(m, 1)
    if damaged:
        for t in np.linspace(0.125, 1.0, 8):
            b.integrate(general(t)[None, :], tangent=False)
            b.update()
        assert b.field("D_eta").max() > 1e-3
    e = general(1.04 if damaged else 1.0)
    _, k = b.integrate(e[None, :])
    b.revert()
    fd = central_differences(b, e)
    assert np.abs(fd - k[0]).max() <= 1e-5 * np.abs(k[0]).max()


def test_pickling_a_3d_batch_keeps_every_bit():
    m = gma.Material("masado", dimension=3, grid={"kind": "product", "polar": 6, "azimuth": 12})
    b = gma.Batch(m, 3)
    for t in (0.3, 0.6, 0.9):
        b.integrate(np.stack([general(t), general(0.5 * t), general(-0.1 * t)]))
        b.update()
    c = pickle.loads(pickle.dumps(b))
    assert c.material == m and c.dimension == 3
    for name in ("D_eta", "D_tau", "lambda_c", "U"):
        assert c.field(name).tobytes() == b.field(name).tobytes()
    assert c.dissipated().tobytes() == b.dissipated().tobytes()
    assert c.stress().tobytes() == b.stress().tobytes()
    nxt = np.stack([general(1.0), general(0.6), general(-0.2)])
    s1, k1 = b.integrate(nxt)
    s2, k2 = c.integrate(nxt)
    assert s1.tobytes() == s2.tobytes() and k1.tobytes() == k2.tobytes()
    assert pickle.loads(pickle.dumps(m)) == m
    d = gma.Batch.from_state(b.save_state())
    assert d.dimension == 3 and d.material == m


def test_the_wrong_number_of_columns_and_bad_grids_are_value_errors():
    b3 = gma.Batch(gma.Material("toyoura", dimension=3, grid=LEBEDEV), 2)
    b2 = gma.Batch(gma.Material("toyoura", n_theta=16), 2)
    with pytest.raises(ValueError, match="3D batch wants 6 columns, not 3"):
        b3.integrate(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="2D batch wants 3 columns, not 6"):
        b2.integrate(np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"grid\.points.*nearest 194 below and 302 above"):
        gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "points": 300})
    with pytest.raises(
        ValueError, match=r"unknown key `grid\.pionts`.*did you mean `grid\.points`"
    ):
        gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "pionts": 302})
    with pytest.raises(ValueError, match=r"grid\.kind.*did you mean \"lebedev\""):
        gma.Material("toyoura", dimension=3, grid={"kind": "lebedeb", "points": 302})
    with pytest.raises(ValueError, match=r"grid\.reduction"):
        gma.Material("toyoura", dimension=3, grid={**LEBEDEV, "reduction": "quadrant"})
    with pytest.raises(ValueError, match=r"grid\[\"points\"\]"):
        gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "points": [302]})
    with pytest.raises(ValueError, match="n_theta"):
        gma.Material("toyoura", n_theta=64, dimension=3, grid=LEBEDEV)
    with pytest.raises(ValueError, match="grid"):
        gma.Material("toyoura", grid=LEBEDEV)
    with pytest.raises(ValueError, match="dimension = 4"):
        gma.Material("toyoura", dimension=4, grid=LEBEDEV)
    with pytest.raises(ValueError, match="strain"):
        b3.integrate(np.array([[0, 0, -0.6, 0, 0, 0], [0.0] * 6]))


def test_a_3d_scene_gives_its_material(tmp_path):
    w = 2 * np.pi / 3
    rows = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    (tmp_path / "six.txt").write_text("".join(f"{a} {b} {c} {w}\n" for a, b, c in rows))
    text = (
        'name = "s"\ndimension = 3\n[material]\npreset = "toyoura"\n'
        '[grid]\nkind = "file"\npath = "six.txt"\nreduction = "full"\n'
    )
    (tmp_path / "s.toml").write_text(text)
    m = gma.Material.from_scene(tmp_path / "s.toml")
    assert m.dimension == 3 and m.n_directions == 6 and m.n_theta is None
    assert m.directions.shape == (6, 3)
    assert m.grid == {
        "kind": "given",
        "points": 6,
        "reduction": "full",
        "density": m.grid["density"],
    }
    assert pickle.loads(pickle.dumps(m)) == m, "the nodes travel with the pickle"
    m = gma.Material.from_scene(text.replace('"file"\npath = "six.txt"', '"lebedev"\npoints = 50'))
    assert m.grid["points"] == 50 and m.n_directions == 50, 'reduction = "full"'
    assert "dimension=3" in repr(m)


def voigt(h, i):
    return np.array([h["G11"][i], h["G22"][i], 2.0 * h["G12"][i]])


def test_the_dissipated_energy_is_the_scene_runners_and_never_decreases():
    path = SCENES / "fig11-two-cycles-s22-zero.toml"
    h = gma.run_scene(path)
    b = gma.Batch(gma.Material.from_scene(path), 2)
    last = 0.0
    for i in range(1, len(h["G"])):
        e = np.tile(voigt(h, i), (2, 1))
        b.integrate(1.1 * e, tangent=False)
        assert b.dissipated()[0] == last, "a trial adds nothing"
        b.integrate(e, tangent=False)
        b.update()
        d = b.dissipated()
        assert d[0] >= last and d[1] == d[0]
        ref = h["dissipated_J_per_m2"][i]
        assert abs(d[0] - ref) <= 1e-10 * max(ref, 1e-300), f"row {i}: {d[0]} against {ref}"
        last = d[0]
    assert last > 0.0


def test_the_3d_dissipated_energy_is_non_negative_and_non_decreasing():
    b = gma.Batch(gma.Material("toyoura", dimension=3, grid={"kind": "lebedev", "points": 50}), 2)
    last = np.zeros(2)
    path = [*np.linspace(0.1, 1.0, 10), *np.linspace(0.9, 0.2, 8), *np.linspace(0.3, 1.4, 12)]
    for t in path:
        b.integrate(np.stack([general(t), -0.5 * general(t)]), tangent=False)
        b.update()
        d = b.dissipated()
        assert (d >= last).all() and (d >= 0).all()
        last = d
    assert last[0] > 0


def test_a_3d_material_without_a_grid_uses_the_scenes_default_rule():
    m = gma.Material("toyoura", dimension=3)
    assert m.grid["kind"] == "lebedev" and m.grid["points"] == 590
    assert m.grid["reduction"] == "antipodal"
    assert m.directions.shape == (295, 3)
    with pytest.raises(ValueError, match="n_theta"):
        gma.Material("toyoura", dimension=3, n_theta=64)


def test_run_scene_runs_a_scene_in_space_to_its_stop():
    text = """
name = "triaxial"
dimension = 3
[material]
preset = "toyoura"
[grid]
kind = "lebedev"
points = 110
reduction = "octant"
[[stage]]
kind = "isotropic"
p_kpa = 500
[[stage]]
kind = "drained_triaxial"
eps1 = 0.2
until = { q_kpa = 400 }
"""
    h = gma.run_scene(text)
    assert h["q_kPa"][-1] == pytest.approx(400.0, rel=1e-10)
    shear = h["stage"] == 1
    # The cell pressure is held: sigma22 = sigma33 = 500 kPa at every step of the shearing.
    np.testing.assert_allclose(h["sigma22_kPa"][shear], 500.0, rtol=1e-10)
    np.testing.assert_allclose(h["sigma33_kPa"][shear], 500.0, rtol=1e-10)
    # p = sigma3 + q/3 on a drained triaxial path.
    np.testing.assert_allclose(h["p_kPa"][shear], 500.0 + h["q_kPa"][shear] / 3.0, rtol=1e-10)
    with pytest.raises(ValueError, match="stage"):
        gma.run_scene(text.replace('kind = "isotropic"', 'kind = "load"'))
