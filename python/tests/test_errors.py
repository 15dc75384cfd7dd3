"""Every bad input raises the documented exception with a message that names the argument,
the value and what was expected (and the nearest valid name for a typo)."""

import numpy as np
import pytest

import gma


@pytest.fixture
def batch():
    return gma.Batch(gma.Material(n_theta=16), 4)


@pytest.mark.parametrize(
    ("strain", "message"),
    [
        (
            np.zeros((4, 2)),
            r"strain = an array of shape \[4, 2\]: "
            r"expected a numpy float64 array of shape \(4, 3\)",
        ),
        (np.zeros((3, 3)), r"shape \[3, 3\]"),
        (np.zeros(12), r"shape \[12\]"),
        (np.zeros((4, 3), dtype=np.float32), r"dtype float32 .*numpy.asarray"),
        (np.zeros((4, 3), dtype=np.int64), r"dtype int64"),
        (
            [[0.0, 0.0, 0.0]] * 4,
            r"strain = \[\[0.0, 0.0, 0.0\].* \(list\): expected a numpy float64 array",
        ),
    ],
)
def test_a_strain_of_the_wrong_type_dtype_or_shape_is_a_value_error(batch, strain, message):
    with pytest.raises(ValueError, match=message):
        batch.integrate(strain)
    assert not batch.pending


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ([np.nan, 0, 0], r"strain\[2\] = \(NaN, 0e0, 0e0\): expected finite numbers"),
        ([0, np.inf, 0], r"strain\[2\] = \(0e0, inf, 0e0\): expected finite numbers"),
        ([0, -0.5, 0], r"strain\[2\] = .*not|strain\[2\].*1 \+ 2 ε22 = 0e0 ≤ 0"),
        ([0.2, 0.2, 1.5], r"strain\[2\].*det\(I \+ 2G\).*≤ 0"),
    ],
)
def test_a_strain_that_is_not_a_deformation_is_a_value_error(batch, value, message):
    before = batch.save_state()
    e = np.zeros((4, 3))
    e[2] = value
    with pytest.raises(ValueError, match=message):
        batch.integrate(e)
    assert batch.save_state() == before and not batch.pending


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"k_cc": 1e8}, r'parameter = "k_cc": expected one of k_c, .* \(did you mean `k_c`\?\)'),
        (
            {"preset": "toyora"},
            r'preset = "toyora": expected one of glass_beads, toyoura, masado '
            r"\(did you mean `toyoura`\?\)",
        ),
        ({"effects": {"plastcity": False}}, r'effect = "plastcity": .*did you mean `plasticity`'),
        (
            {"effects": {"plasticity": "no"}},
            r'effects\["plasticity"\] = .no. \(str\): expected True or False',
        ),
        ({"alpha": -1.0}, r"^alpha = -1: expected a value > 0$"),
        ({"k_c": float("nan")}, r"k_c = NaN: expected a finite number"),
        ({"k_c": "stiff"}, r"k_c = 'stiff' \(str\): expected a number in J/m\^4"),
        ({"sigma_tc": -1e12}, r"sigma_tc = .*strictly convex"),
        # The parameters of tangential plasticity (docs/model.md §11).
        ({"mu": -0.1}, r"^mu = -0.1: expected a value ≥ 0$"),
        ({"mu": float("nan")}, r"mu = NaN: expected a finite number"),
        ({"c_tau": -1.0}, r"^c_tau = -1: expected a value ≥ 0$"),
        ({"mu": 0.2, "psi": 0.3}, r"^psi = 0.3: expected psi <= mu"),
        ({"n_theta": 63}, r"n_theta = 63: expected an even number of directions ≥ 4"),
        ({"n_theta": -4}, r"n_theta = -4: expected an even number"),
        ({"n_theta": 64.0}, r"n_theta = 64.0 \(float\): expected an even number"),
        ({"max_iterations": 0}, r"max_iterations = 0: expected at least 1"),
        (
            {"preset": None, "k_c": 1e8},
            r"k_t = missing: expected a value in J/m\^4 \(without a preset",
        ),
    ],
)
def test_bad_material_arguments_are_value_errors_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gma.Material(**kwargs)


def test_bad_batch_arguments_are_value_errors(batch):
    with pytest.raises(ValueError, match=r"n_points = 0: expected a number of points ≥ 1"):
        gma.Batch(gma.Material(n_theta=16), 0)
    with pytest.raises(ValueError, match=r"material = 'toyoura' \(str\): expected a gma.Material"):
        gma.Batch("toyoura", 3)
    with pytest.raises(
        ValueError, match=r'field = "D_et": expected one of U, D_eta, .*did you mean "D_eta"'
    ):
        batch.field("D_et")
    with pytest.raises(
        ValueError, match=r"state = the bytes given: expected bytes written by Batch.save_state"
    ):
        batch.load_state(b"nonsense")
    other = gma.Batch(gma.Material(n_theta=16), 5)
    with pytest.raises(
        ValueError, match=r"the state of 4 points, as this batch has \(it holds 5\)"
    ):
        batch.load_state(other.save_state())
    with pytest.raises(RuntimeError, match="update\\(\\) without a successful integrate\\(\\)"):
        batch.update()


def test_bad_scenes_and_overrides_name_the_key(tmp_path, short_scene):
    with pytest.raises(FileNotFoundError, match=r"cannot read .*no-such-scene\.toml"):
        gma.run_scene(tmp_path / "no-such-scene.toml")
    with pytest.raises(ValueError, match=r'override = "k_cc": .*did you mean `k_c`'):
        gma.run_scene(short_scene, {"k_cc": 1e8})
    with pytest.raises(ValueError, match=r"`material.k_c` = -1: expected a value > 0"):
        gma.run_scene(short_scene, {"k_c": -1.0})
    with pytest.raises(ValueError, match=r'overrides\["k_c"\] = .*expected a number in J/m\^4'):
        gma.run_scene(short_scene, {"k_c": "stiff"})
    with pytest.raises(
        ValueError, match=r"unknown key `grid.n_thetta` \(did you mean `grid.n_theta`\?\)"
    ):
        gma.run_scene(short_scene.replace("n_theta", "n_thetta"))
    with pytest.raises(ValueError, match=r"scene = 3 \(int\): expected a scene file's path"):
        gma.run_scene(3)


def test_a_failed_run_is_a_run_error(short_scene):
    failing = short_scene.replace("[grid]", "[solver]\nmax_iterations = 1\nmax_cuts = 0\n[grid]")
    with pytest.raises(gma.RunError, match="did not converge"):
        gma.run_scene(failing)
