"""The batch against independent expectations: the scene runner's history (quadrant grid)
reproduced by a batch (antipodal grid), the tangent against central differences, the
commit/revert protocol, failure isolation and pickling."""

import copy
import pickle

import numpy as np
import pytest
from conftest import SCENES

import gma


def voigt(h, i):
    """The Voigt strain (ε11, ε22, γ12 = 2 G12) of history row i."""
    return np.array([h["G11"][i], h["G22"][i], 2.0 * h["G12"][i]])


@pytest.mark.parametrize("name", ["fig3-toyoura.toml", "fig11-two-cycles-s22-zero.toml"])
def test_identical_points_reproduce_the_oedometric_run_at_every_step(name):
    path = SCENES / name
    h = gma.run_scene(path)
    material = gma.Material.from_scene(path)
    assert material.n_directions == material.n_theta // 2
    n = 5
    b = gma.Batch(material, n)
    worst = 0.0
    rows = len(h["G"])
    assert rows > 1000
    for i in range(1, rows):
        s, _ = b.integrate(np.tile(voigt(h, i), (n, 1)), tangent=False)
        b.update()
        ref = np.array([h["S11_N_per_m"][i], h["S22_N_per_m"][i], h["S12_N_per_m"][i]])
        scale = np.abs(ref).max()
        rel = np.abs(s - ref).max() / scale
        assert rel <= 1e-12, f"row {i} (G = {h['G'][i]}): {s[0]} against {ref}"
        worst = max(worst, rel)
        e = b.energy()
        ref_e = h["elastic_energy_J_per_m2"][i]
        assert np.all(np.abs(e - ref_e) <= 1e-12 * ref_e), f"energy at row {i}"
    # The points are identical, bit for bit.
    d = b.field("D_eta")
    assert np.array_equal(d, np.tile(d[0], (n, 1)))
    assert worst < 1e-13


def lateral(g):
    """A nearly oedometric strain with a little lateral compression (no direction then sits
    exactly at u_η = 0, where σ_t = 0 makes the stress kinked)."""
    return np.array([-0.1 * g, -g, 0.0])


def drive(b, end, steps):
    start = b.strain()[0]
    for k in range(1, steps + 1):
        e = start + (np.asarray(end) - start) * k / steps
        b.integrate(e[None, :])
        b.update()


def central_difference(b, e, h=1e-7):
    cols = []
    for j in range(3):
        ep, em = e.copy(), e.copy()
        ep[j] += h
        em[j] -= h
        sp, _ = b.integrate(ep[None, :], tangent=False)
        sm, _ = b.integrate(em[None, :], tangent=False)
        cols.append((sp[0] - sm[0]) / (2 * h))
    b.revert()
    return np.array(cols).T


def state(material, path):
    b = gma.Batch(material, 1)
    for end, steps in path:
        drive(b, end, steps)
    return b


TOYOURA = dict(preset="toyoura", n_theta=64)
ELASTIC = {"normal_damage": False, "tangential_damage": False, "plasticity": False}
SLIDING = {"tangential_plasticity": True}


@pytest.mark.parametrize(
    ("regime", "effects", "path", "trial"),
    [
        ("elastic", ELASTIC, [], [-0.004, -0.01, 0.006]),
        ("damage", None, [(lateral(0.012), 6)], lateral(0.0125)),
        ("plastic", None, [(lateral(0.05), 25)], lateral(0.0505)),
        ("unloading", None, [(lateral(0.05), 25)], lateral(0.046)),
        (
            "shear",
            None,
            [(lateral(0.03), 15), ([-0.003, -0.03, 0.02], 10)],
            [-0.0032, -0.031, 0.0215],
        ),
        (
            "shear reversal",
            None,
            [(lateral(0.03), 15), ([-0.003, -0.03, 0.02], 10)],
            [-0.0025, -0.0295, 0.018],
        ),
        # Lateral extension with shear: the directions near the tensile axis slide.
        ("sliding", SLIDING, [([0.002, -0.01, 0.006], 6)], [0.0021, -0.0105, 0.0064]),
    ],
)
def test_the_tangent_is_the_central_difference_of_integrate(regime, effects, path, trial):
    material = gma.Material(**TOYOURA, effects=effects)
    b = state(material, path)
    trial = np.asarray(trial, dtype=float)
    _, k = b.integrate(trial[None, :])
    b.revert()
    fd = central_difference(b, trial)
    scale = np.abs(k[0]).max()
    assert np.abs(fd - k[0]).max() <= 1e-5 * scale, f"{regime}: K = {k[0]}, FD = {fd}"
    if regime == "damage":
        assert b.field("D_eta").max() > 1e-3 and b.field("lambda_c").max() == 0.0
    if regime == "plastic":
        assert b.field("lambda_c").max() > 0.0
    if regime == "sliding":
        plain = state(gma.Material(**TOYOURA), path)
        assert b.dissipated()[0] > plain.dissipated()[0], "friction dissipates"


def test_a_sliding_batch_pickles_and_restores_its_slip():
    material = gma.Material(**TOYOURA, effects=SLIDING)
    assert material.effects["tangential_plasticity"] is True
    assert "tangential_plasticity" in repr(material)
    b = state(material, [([0.002, -0.01, 0.006], 6)])
    c = pickle.loads(pickle.dumps(b))
    nxt = np.array([[0.0022, -0.011, 0.0066]])
    s1, k1 = b.integrate(nxt)
    s2, k2 = c.integrate(nxt)
    assert np.array_equal(s1, s2) and np.array_equal(k1, k2), "the slip travels with the state"


def test_the_shear_column_is_in_engineering_shear():
    # From the virgin state S12 = K[2, 2] γ12 to first order when K's last column is ∂S/∂γ12;
    # were it ∂S/∂G12 (the tensor component), S12 would be K[2, 2] γ12 / 2.
    b = gma.Batch(gma.Material(**TOYOURA), 1)
    g = 1e-6
    s, k = b.integrate(np.array([[0.0, 0.0, g]]))
    assert s[0, 2] == pytest.approx(k[0, 2, 2] * g, rel=1e-4)


def test_revert_leaves_the_state_bit_identical_and_integrate_restarts_from_it():
    b = gma.Batch(gma.Material(**TOYOURA), 7)
    e = np.array([lateral(0.02 + 0.005 * i) for i in range(7)])
    b.integrate(e)
    b.update()
    before = b.save_state()
    fields = {f: b.field(f) for f in ("U", "D_eta", "D_tau", "lambda_c", "lambda_t")}
    s1, k1 = b.integrate(1.3 * e)
    assert b.pending
    b.revert()
    assert not b.pending
    assert b.save_state() == before
    for f, v in fields.items():
        assert np.array_equal(b.field(f), v), f
    b.integrate(0.9 * e)  # another trial, not committed
    s2, k2 = b.integrate(1.3 * e)
    assert np.array_equal(s1, s2) and np.array_equal(k1, k2)
    b.revert()
    with pytest.raises(RuntimeError, match="no trial state to commit"):
        b.update()
    assert b.save_state() == before


def test_a_failed_point_leaves_every_committed_state_unchanged():
    material = gma.Material(**TOYOURA, max_iterations=1)
    b = gma.Batch(material, 6)
    strain = np.zeros((6, 3))
    b.integrate(strain)
    b.update()
    before = b.save_state()
    strain[[1, 4], 1] = -0.05
    with pytest.raises(gma.IntegrationError) as info:
        b.integrate(strain)
    err = info.value
    assert err.points == [1, 4]
    assert [f["point"] for f in err.failures] == [1, 4]
    for f in err.failures:
        assert isinstance(f["direction"], int) and 0 <= f["direction"] < 32
        assert f["residual"] > 0 and "did not converge" in f["message"]
    assert "2 of 6 points (1, 4)" in str(err)
    assert not b.pending
    assert b.save_state() == before
    # Still usable: the finite-element code cuts its step.
    s, _ = b.integrate(np.zeros((6, 3)))
    assert np.array_equal(s, np.zeros((6, 3)))
    b.update()
    # The exception travels (e.g. back from a Dask worker) with its attributes.
    again = pickle.loads(pickle.dumps(err))
    assert again.points == [1, 4] and str(again) == str(err)


def test_material_and_batch_pickle_and_checkpoints_restore_bit_for_bit():
    m = gma.Material("masado", n_theta=32, effects={"duffing": False}, k_c=2e8, b_c=0.05)
    for other in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m)):
        assert other == m
        assert other.params == m.params and other.effects == m.effects
        assert other.preset == "masado" and repr(other) == repr(m)
    b = gma.Batch(m, 4, parallel=False)
    e = np.array([[-0.001, -0.03, 0.01], [0, -0.02, 0], [-0.01, -0.01, 0], [0.001, -0.04, -0.02]])
    b.integrate(e)
    b.update()
    b.integrate(1.1 * e)  # a pending trial does not travel
    c = pickle.loads(pickle.dumps(b))
    assert not c.pending and c.n_points == 4 and not c.parallel
    assert c.material == m
    assert c.save_state() == b.save_state()
    b.revert()
    assert np.array_equal(c.integrate(1.2 * e)[0], b.integrate(1.2 * e)[0])
    d = gma.Batch.from_state(b.save_state())
    assert d.material == m and np.array_equal(d.energy(), b.energy())
    assert np.array_equal(d.strain(), e) and np.array_equal(d.stress(), c.stress())
    fresh = gma.Batch(m, 4)
    fresh.load_state(b.save_state())
    assert np.array_equal(fresh.field("D_tau"), b.field("D_tau"))


def test_sequential_and_parallel_batches_give_the_same_bits():
    m = gma.Material(**TOYOURA)
    rng = np.random.default_rng(7)
    e = np.column_stack(
        [
            rng.uniform(-0.01, 0.002, 200),
            rng.uniform(-0.05, -0.001, 200),
            rng.uniform(-0.02, 0.02, 200),
        ]
    )
    out = []
    for parallel in (False, True):
        b = gma.Batch(m, 200, parallel=parallel)
        b.integrate(0.5 * e)
        b.update()
        out.append(b.integrate(e))
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def test_fields_are_per_point_and_direction_and_energy_is_their_weighted_sum():
    m = gma.Material(**TOYOURA)
    b = gma.Batch(m, 3)
    b.integrate(np.array([lateral(0.01), lateral(0.03), [-0.002, -0.02, 0.01]]))
    b.update()
    u = b.field("U")
    assert u.shape == (3, m.n_directions) == (3, 32)
    w = 2 * np.pi / m.n_theta * 2  # each computed direction stands for θ and θ + π
    assert np.allclose(w * u.sum(axis=1), b.energy(), rtol=1e-12, atol=0)
    assert m.directions.shape == (32,) and m.directions[1] == pytest.approx(np.pi / 32)
    d = b.field("D_eta")
    assert np.all((d >= 0) & (d < 1)) and d[1].max() > d[0].max()


def test_the_gil_is_released_while_rust_integrates():
    # A Python thread keeps running while another one integrates: were the GIL held, the
    # main thread would stall for the whole integration.
    import threading
    import time

    b = gma.Batch(gma.Material("toyoura", n_theta=360), 2000, parallel=False)
    e = np.tile(lateral(0.03), (2000, 1))
    durations = []

    def work():
        for _ in range(3):
            start = time.perf_counter()
            b.integrate(e)
            durations.append(time.perf_counter() - start)

    t = threading.Thread(target=work)
    stamps = [time.perf_counter()]
    t.start()
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    gap = max(np.diff(stamps))
    assert min(durations) > 0.02, "the integration must be long enough to tell"
    assert gap < 0.5 * min(durations), f"main thread stalled {gap:.3f} s of {min(durations):.3f} s"


def test_the_initial_void_ratio_belongs_to_the_material(short_scene):
    t = gma.presets()["masado"]

    def eqn61(k_c):  # e₀ = 0.2 + (A/G_2D)^(1/1.8), G_2D = l²/8 (k_c + 4 k_τ), A = 985 J/m²
        return 0.2 + (985.0 / (t["l"] ** 2 / 8.0 * (k_c + 4.0 * t["k_tau"]))) ** (1.0 / 1.8)

    assert gma.Material("masado").initial_void_ratio == pytest.approx(eqn61(t["k_c"]), rel=1e-15)
    assert gma.Material("masado", k_c=2e8).initial_void_ratio == pytest.approx(
        eqn61(2e8), rel=1e-15
    )
    m = gma.Material("masado", initial_void_ratio=0.81)
    assert m.initial_void_ratio == 0.81 and m != gma.Material("masado")
    back = pickle.loads(pickle.dumps(m))
    assert back == m and back.initial_void_ratio == 0.81 and "initial_void_ratio=8.1e-1" in repr(m)
    # a scene's value, else Eqn. 61 of its parameters: the e₀ its run starts from
    given = short_scene.replace(
        'preset = "toyoura"', 'preset = "toyoura"\ninitial_void_ratio = 0.75'
    )
    for scene, e0 in ((given, 0.75), (short_scene, gma.run_scene(short_scene)["void_ratio"][0])):
        assert gma.Material.from_scene(scene).initial_void_ratio == e0
    assert gma.Material.from_scene(short_scene, {"k_c": 2e8}).initial_void_ratio == pytest.approx(
        0.2 + (985.0 / (0.01**2 / 8.0 * (2e8 + 4.0 * 2.93e7))) ** (1.0 / 1.8), rel=1e-15
    )
    for bad in (-0.1, float("nan"), "0.8"):
        with pytest.raises(ValueError, match="initial_void_ratio") as info:
            gma.Material(initial_void_ratio=bad)
        assert "≥ 0" in str(info.value)
