"""Shared fixtures of the gma Python tests: the repository's paths and small scenes."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "fixtures" / "scenes"

#: A short oedometric load/unload/reload at N_θ = 64: a few hundred steps, a second to run.
SHORT_SCENE = """
name = "short-cycle"
[material]
preset = "toyoura"
[grid]
n_theta = 64
[[stage]]
kind = "load"
until = { sigma22_mpa = 10.0 }
max_step = 2e-3
[[stage]]
kind = "unload"
until = { s22 = 0.0 }
max_step = 2e-3
[[stage]]
kind = "load"
until = { strain = 0.09 }
max_step = 2e-3
"""


@pytest.fixture
def short_scene() -> str:
    return SHORT_SCENE


@pytest.fixture
def repo() -> Path:
    return REPO
