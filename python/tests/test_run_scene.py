"""run_scene returns exactly what `gma run` writes to history.csv (same columns, same
values), and overrides act as an edited scene file would."""

import csv
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, SCENES

import gma


def gma_binary() -> Path:
    """The `gma` command: $GMA_BIN (set by `cargo xtask test`), else the release build."""
    env = os.environ.get("GMA_BIN")
    if env:
        path = Path(env)
        assert path.is_file(), f"GMA_BIN = {env} does not exist"
        return path
    path = REPO / "target" / "release" / "gma"
    # The comparison with the command line is part of the suite: without the binary it fails.
    assert path.is_file(), (
        f"no gma binary at {path}: run `cargo build --release -p gma-cli`, or `cargo xtask test`"
    )
    return path


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {
        name: np.array([float(r[k]) if r[k] else np.nan for r in body])
        for k, name in enumerate(header)
    }


@pytest.mark.parametrize("scene", ["fig3-toyoura.toml", "simple-shear.toml"])
def test_run_scene_is_the_history_csv_of_gma_run(tmp_path, scene):
    out = tmp_path / "out"
    subprocess.run(
        [gma_binary(), "run", SCENES / scene, "--out", out],
        check=True,
        capture_output=True,
    )
    csv_columns = read_csv(out / "history.csv")
    h = gma.run_scene(SCENES / scene)
    assert list(h) == list(csv_columns) == list(gma.HISTORY_COLUMNS)
    for name, values in csv_columns.items():
        # The CSV writes the shortest text that parses back to the same bits.
        assert np.array_equal(h[name], values, equal_nan=True), name
    shutil.rmtree(out)


def test_overrides_are_the_scene_file_edited(tmp_path, short_scene):
    edited = short_scene.replace(
        'preset = "toyoura"', 'preset = "toyoura"\nk_c = 4.0e8\nb_c = 0.05'
    )
    a = gma.run_scene(short_scene, {"k_c": 4.0e8, "b_c": 0.05})
    b = gma.run_scene(edited)
    path = tmp_path / "edited.toml"
    path.write_text(edited)
    c = gma.run_scene(str(path))
    base = gma.run_scene(short_scene)
    for name in gma.HISTORY_COLUMNS:
        assert np.array_equal(a[name], b[name], equal_nan=True), name
        assert np.array_equal(a[name], c[name], equal_nan=True), name
    # e₀ follows k_c: Eqn. 61, e₀ = 0.2 + (A/G_2D)^(1/1.8), G_2D = l²/8 (k_c + 4 k_τ), A = 985
    t = gma.presets()["toyoura"]
    g2d = t["l"] ** 2 / 8.0 * (4.0e8 + 4.0 * t["k_tau"])
    assert a["void_ratio"][0] == pytest.approx(0.2 + (985.0 / g2d) ** (1.0 / 1.8), rel=1e-14)
    assert base["void_ratio"][0] == pytest.approx(gma.Material().initial_void_ratio, rel=1e-15)
    # Each stage met its own stop: the loading at 10 MPa, the unloading at S22 = 0 (to the
    # stop tolerance, 1e-12 of the stress it started from) and the reloading at G = 0.09.
    stage = a["stage"]
    first, second = np.flatnonzero(stage == 0)[-1], np.flatnonzero(stage == 1)[-1]
    assert a["sigma22_MPa"][first] == pytest.approx(10.0, rel=1e-12)
    assert abs(a["S22_N_per_m"][second]) <= 1e-12 * abs(a["S22_N_per_m"][first])
    assert stage[-1] == 2 and a["G"][-1] == 0.09


def test_presets_and_parameters_are_table_1():
    p = gma.presets()
    assert list(p) == ["glass_beads", "toyoura", "masado"]
    t = p["toyoura"]
    assert t["k_c"] == 2.93e8 and t["l"] == 0.01
    assert p["glass_beads"]["k_c"] == 1.6 * 2.93e8 and p["masado"]["k_c"] == 0.6 * 2.93e8
    assert t["sigma_c"] == 0.34 * 2.93e8 * 0.01
    assert list(gma.parameters()) == list(t)
    assert gma.parameters()["b_c"] == "m" and gma.parameters()["k_nn"] == "1"
    m = gma.Material("toyoura")
    paper = {k: v for k, v in m.effects.items() if k != "tangential_plasticity"}
    assert m.params == t and all(paper.values()) and len(paper) == 5
    assert m.effects["tangential_plasticity"] is False, "sliding is beyond the paper: off"


#: The parameters Table 1 makes proportional to k_c (docs/model.md §5), besides k_c.
K_C_TIED = ["k_t", "k_tau", "sigma_t", "sigma_c", "sigma_tt", "sigma_cc", "sigma_tc"]


def test_scaling_with_k_c_scales_the_tied_parameters_in_scenes_and_materials(short_scene):
    t = gma.presets()["toyoura"]
    r = 4.0e8 / t["k_c"]
    expected = {k: (r * v if k in K_C_TIED else v) for k, v in t.items()} | {"k_c": 4.0e8}
    scaled = gma.Material("toyoura", k_c=4.0e8, scale_with_k_c=True)
    assert scaled.params == expected
    scene = short_scene.replace('preset = "toyoura"', 'preset = "toyoura"\nscale_with_k_c = true')
    assert gma.Material.from_scene(scene, {"k_c": 4.0e8}).params == expected
    # Without the switch only k_c changes; an explicit value still overrides a scaled one.
    assert gma.Material("toyoura", k_c=4.0e8).params == t | {"k_c": 4.0e8}
    assert gma.Material("toyoura", k_c=4.0e8, k_t=1e7, scale_with_k_c=True).params["k_t"] == 1e7
    with pytest.raises(ValueError, match="scale_with_k_c = True: expected a preset"):
        gma.Material(None, params=t, scale_with_k_c=True)
