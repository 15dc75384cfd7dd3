"""gma.fit and gma.FitProblem: the fit from Python is the fit of ``gma fit``, its reported RMS
is the RMS of the residual function at the reported parameters, the fitted scene reproduces
the fit, and bad input raises the documented exceptions."""

from pathlib import Path

import numpy as np
import pytest

import gma

ROOT = Path(__file__).resolve().parents[2]
OE6 = ROOT / "fixtures" / "kfs" / "OE6.csv"

# A small, fast problem: two free parameters on a coarse grid.
CONFIG = """
[material]
preset = "toyoura"
[grid]
n_theta = 36
[fit]
free = ["k_c", "sigma_cc"]
starts = 2
max_step = 1e-3
"""


@pytest.fixture(scope="module")
def fitted():
    return gma.fit(OE6, CONFIG)


def test_the_reported_rms_is_the_residual_functions_rms_at_the_reported_values(fitted):
    problem = gma.FitProblem(OE6, CONFIG)
    assert problem.free == ["k_c", "sigma_cc"]
    by_name = {p["name"]: p for p in fitted["parameters"]}
    values = np.array([by_name[n]["value"] for n in problem.free])
    assert all(by_name[n]["fitted"] for n in problem.free)
    r = problem.residuals(values)
    assert r.shape == (problem.n_residuals,) == (fitted["n_points"],)
    rms = float(np.sqrt(np.mean(r**2)))
    assert rms == pytest.approx(fitted["rms_void_ratio"], rel=1e-12)
    assert problem.simulations == 1
    # The fit improved on its start: the residuals at the start values are larger.
    start = np.array([c["start"] for c in problem.coordinates()])
    assert np.sqrt(np.mean(problem.residuals(start) ** 2)) > rms
    assert fitted["n_simulations"] > 2
    assert len(problem.start_points()) == 2
    np.testing.assert_array_equal(
        problem.start_points()[0], [np.log(c["start"]) for c in problem.coordinates()]
    )


def test_the_fitted_scene_reproduces_the_fit(fitted):
    history = gma.run_scene(fitted["fitted_scene"])
    e = history["void_ratio"]
    assert np.all(np.isfinite(e))
    assert e[0] == pytest.approx(fitted["initial_void_ratio"], rel=1e-15)
    # The test's own program: its loading stops exactly at the measured peak stress.
    peak_kpa = np.loadtxt(OE6, delimiter=",", skiprows=1, usecols=0).max()
    assert history["sigma22_MPa"].max() == pytest.approx(peak_kpa / 1e3, rel=1e-9)


def test_bad_input_raises_the_documented_exceptions(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("sigma_kPa,strain_percent\n0,0\n1,0.1\n0,0.05\n")
    with pytest.raises(ValueError, match="sigma_kpa"):
        gma.fit(bad, CONFIG)
    with pytest.raises(FileNotFoundError):
        gma.fit(tmp_path / "missing.csv", CONFIG)
    with pytest.raises(ValueError, match="unknown"):
        gma.fit(OE6, CONFIG.replace("starts = 2", "starts = 2\nstart = 3"))
    problem = gma.FitProblem(OE6, CONFIG)
    with pytest.raises(ValueError, match="one value per free parameter"):
        problem.residuals(np.array([1.0]))
    with pytest.raises(ValueError, match="finite"):
        problem.residuals(np.array([np.nan, 1.0]))


def test_the_fitted_material_carries_the_tests_void_ratio_into_the_die(fitted):
    # The test's e₀ is its first row's void ratio; the fitted scene carries it, its material
    # keeps it, and the frictionless die (homogeneous, F = diag(1, 1 − ū/H)) starts from it:
    # e = (1 + e₀)(1 − ū/H) − 1 in every element.
    from gma import fe

    e0 = float(np.loadtxt(OE6, delimiter=",", skiprows=1, usecols=2)[0])
    assert fitted["initial_void_ratio"] == e0
    mat = gma.Material.from_scene(fitted["fitted_scene"])
    assert mat.initial_void_ratio == e0
    # Eqn. 61 of the fitted parameters is another number: the die would not find e₀ by it.
    assert abs(gma.Material(params=mat.params, preset=None).initial_void_ratio - e0) > 0.05
    res = fe.die_compaction(
        mat, nx=1, ny=2, wall="frictionless", punch_strain=0.005, steps=1, unload=False
    )
    assert res.e0 == e0
    expected = (1.0 + e0) * (1.0 - 0.005) - 1.0
    np.testing.assert_allclose(res.void_ratio, expected, rtol=0, atol=1e-14)


CONFIG_3D = """
dimension = 3
[material]
preset = "toyoura"
k_c = 5.74e7
[grid]
kind = "lebedev"
points = 50
reduction = "octant"
[fit]
free = ["k_c", "k_tau"]
starts = 1
max_step = 4e-3
"""
TMD14 = ROOT / "fixtures" / "kfs-triaxial" / "TMD14.csv"
OE9 = ROOT / "fixtures" / "kfs" / "OE9.csv"


def test_a_list_of_tests_is_fitted_jointly_and_each_fitted_scene_reproduces_its_test():
    r = gma.fit([OE9, TMD14], CONFIG_3D)
    assert [t["name"] for t in r["tests"]] == ["OE9", "TMD14"]
    oe, tri = r["tests"]
    assert oe["rms_q_kpa"] is None and tri["rms_void_ratio"] is None
    # The overall RMS of a quantity over one test of its kind is that test's own.
    assert r["rms_q_kpa"] == tri["rms_q_kpa"] and r["rms_void_ratio"] == oe["rms_void_ratio"]
    # The reported RMS q is the RMS of the reported points' misfits.
    pts = tri["triaxial_points"][1:]
    dq = np.array([p["model_q_kpa"] - p["q_kpa"] for p in pts])
    assert np.sqrt(np.mean(dq**2)) == pytest.approx(tri["rms_q_kpa"], rel=1e-12)
    assert tri["cell_pressure_kpa"] == pytest.approx(298.97 - 1.6 / 3, rel=1e-12)
    # The fitted triaxial scene ends at the model's last deviator.
    run = gma.run_scene(r["fitted_scenes"][1])
    assert run["q_kPa"][-1] == pytest.approx(tri["triaxial_points"][-1]["model_q_kpa"], rel=1e-9)


def test_a_triaxial_test_in_a_plane_configuration_raises_value_error():
    with pytest.raises(ValueError, match="dimension = 3"):
        gma.fit(TMD14, CONFIG)
    with pytest.raises(ValueError, match="list of them"):
        gma.fit([OE9, 3], CONFIG)


def test_a_fit_on_a_dask_cluster_gives_the_local_fit_bit_for_bit():
    import distributed

    config = CONFIG_3D.replace("starts = 1", "starts = 2")
    local = gma.fit([OE9, TMD14], config)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = gma.fit([OE9, TMD14], config, client=client)
        with pytest.raises(ValueError, match=r"distributed\.Client"):
            gma.fit(OE9, CONFIG, client=object())
    assert [p["value"] for p in remote["parameters"]] == [p["value"] for p in local["parameters"]]
    assert remote["rms_q_kpa"] == local["rms_q_kpa"]
    assert remote["best_start"] == local["best_start"]
    assert [s["to"] for s in remote["starts"]] == [s["to"] for s in local["starts"]]
    assert remote["fitted_scenes"] == local["fitted_scenes"]
