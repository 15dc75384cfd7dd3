"""Type stubs of gma's Rust extension module (re-exported by ``gma``)."""

import os
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

#: The columns ``run_scene`` returns, in the order of ``gma run``'s ``history.csv``.
HISTORY_COLUMNS: tuple[str, ...]

_Scene = str | os.PathLike[str]
_F64 = npt.NDArray[np.float64]

class IntegrationError(RuntimeError):
    """Some points of a batch could not be integrated; no committed state changed.

    ``points``: the failed points' indices (ascending). ``failures``: one dict per failed
    point with ``point``, ``direction`` (index of the computed direction or None),
    ``theta_deg`` (2D; None in 3D), ``n`` (the direction's unit vector, a list of 3 floats),
    ``residual`` (non-dimensional KKT residual or None) and ``message``.
    """

    points: list[int]
    failures: list[dict[str, int | float | str | list[float] | None]]

class RunError(RuntimeError):
    """A scene's run failed in the solver."""

class Material:
    """A material: parameters, effects and the orientation grid (2D: N_θ directions, a batch
    computes the N_θ/2 of ``[0, π)``; 3D, ``dimension=3``: the grid of the sphere ``grid``,
    a dict with the keys of a 3D scene's ``[grid]`` such as ``{"kind": "lebedev",
    "points": 302}``, ``{"kind": "product", "polar": 8, "azimuth": 16}`` or
    ``{"kind": "file", "path": ...}``, and optional ``"reduction"`` (``"antipodal"``
    by default) and ``"density"`` (1/m); without ``grid``, Lebedev 590 antipodal, the
    default of ``docs/accuracy-3d.md``). Immutable and picklable.

    ``effects`` overrides the defaults by name (``duffing``, ``tension_compression``,
    ``normal_damage``, ``tangential_damage``, ``plasticity``: on; ``tangential_plasticity``,
    sliding at the contacts of docs/model.md §11, beyond the paper: off); ``params`` and keyword
    ``overrides`` override the preset's parameters (SI units, see ``gma.parameters()``).
    Without a preset every parameter of Table 1 must be given (``mu``, ``c_tau`` and ``psi``,
    the parameters of tangential plasticity, default to tan 26°, 0 and 0).
    ``initial_void_ratio`` is the specimen's e₀ (≥ 0; by default Eqn. 61 of the parameters).
    ``scale_with_k_c=True`` scales the preset's k_c-tied parameters (k_t, k_tau, sigma_t,
    sigma_c, sigma_tt, sigma_cc, sigma_tc) with a given ``k_c``, as the fit's k_c scaling does;
    explicit values still override.
    Raises ValueError for unknown names (with the nearest valid one) and out-of-range values.
    """

    def __init__(
        self,
        preset: str | None = "toyoura",
        n_theta: int | None = 360,
        effects: Mapping[str, bool] | None = None,
        max_iterations: int | None = 100,
        params: Mapping[str, float] | None = None,
        initial_void_ratio: float | None = None,
        *,
        dimension: int | None = 2,
        grid: Mapping[str, str | int | float] | None = None,
        scale_with_k_c: bool = False,
        **overrides: float,
    ) -> None: ...
    @classmethod
    def from_scene(cls, scene: _Scene, overrides: Mapping[str, float] | None = None) -> Material:
        """The material of a scene file or TOML text (parameters, effects, n_theta or the 3D
        grid, solver.max_iterations, and the scene's initial void ratio, else Eqn. 61's)."""
    @property
    def dimension(self) -> int:
        """2 (the plane) or 3 (space)."""
    @property
    def grid(self) -> dict[str, str | int | float] | None:
        """The 3D grid (``kind``, ``points`` or ``polar``/``azimuth``, ``reduction``,
        ``density``; a node file's grid is ``kind = "given"``); None in 2D."""
    @property
    def initial_void_ratio(self) -> float:
        """The specimen's initial void ratio e₀ (the scene's or the given one, else Eqn. 61)."""
    @property
    def params(self) -> dict[str, float]:
        """Parameter name → value (SI units)."""
    @property
    def effects(self) -> dict[str, bool]:
        """Effect name → on."""
    @property
    def preset(self) -> str | None:
        """The preset the material started from."""
    @property
    def n_theta(self) -> int | None:
        """Directions over the full circle (None in 3D)."""
    @property
    def n_directions(self) -> int:
        """Computed directions per point (n_theta // 2 in 2D)."""
    @property
    def max_iterations(self) -> int:
        """Iteration cap of each KKT solve."""
    @property
    def directions(self) -> _F64:
        """2D: angles θ (rad, in [0, π)) of the computed directions, shape (n_directions,);
        3D: their unit vectors, shape (n_directions, 3)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class Batch:
    """``n_points`` material points of one material, integrated together.

    Strains in Voigt order (ε11, ε22, γ12) with γ12 = 2 G12; stresses (S11, S22, S12) in
    N/m; tangents K[p, i, j] = ∂S_i/∂ε_j. Compression is negative. On a 3D material:
    (ε11, ε22, ε33, γ12, γ13, γ23) with γij = 2 Gij (Abaqus/MFront), stresses in Pa,
    K of shape (n_points, 6, 6).
    """

    def __init__(self, material: Material, n_points: int, parallel: bool = True) -> None: ...
    def integrate(self, strain: _F64, tangent: bool = True) -> tuple[_F64, _F64 | None]:
        """From the committed states to trial states at ``strain`` (shape (n_points, 3), or
        (n_points, 6) in 3D): the stresses (n_points, 3|6) and the consistent tangents
        (n_points, 3|6, 3|6), or None with ``tangent=False``. Raises ValueError for bad
        strains (the wrong number of columns named), IntegrationError for failed points; no
        committed state changes either way."""
    def update(self) -> None:
        """Commits the trial states and adds each point's dissipated energy (RuntimeError if
        none is pending)."""
    def revert(self) -> None:
        """Discards the trial states."""
    @property
    def pending(self) -> bool:
        """Whether a successful integrate waits for update() or revert()."""
    @property
    def n_points(self) -> int: ...
    @property
    def n_directions(self) -> int: ...
    @property
    def dimension(self) -> int:
        """2 or 3, the material's."""
    @property
    def material(self) -> Material: ...
    @property
    def parallel(self) -> bool:
        """Points on rayon's thread pool (same bits either way)."""
    @parallel.setter
    def parallel(self, value: bool) -> None: ...
    def energy(self) -> _F64:
        """Stored elastic energy density (J/m², J/m³ in 3D) of each committed point, shape
        (n_points,)."""
    def dissipated(self) -> _F64:
        """Energy density dissipated so far by each point (J/m², J/m³ in 3D), summed over
        committed steps (never a trial), non-decreasing; shape (n_points,)."""
    def strain(self) -> _F64:
        """Committed strains (Voigt), shape (n_points, 3|6)."""
    def stress(self) -> _F64:
        """Committed stresses (N/m; Pa in 3D), shape (n_points, 3|6)."""
    def field(self, name: str) -> _F64:
        """``"U"``, ``"D_eta"``, ``"D_tau"``, ``"lambda_c"`` or ``"lambda_t"`` of the
        committed states, shape (n_points, n_directions)."""
    def save_state(self) -> bytes:
        """The committed state as bytes (bit-exact; a pending trial is not saved)."""
    def load_state(self, state: bytes) -> None:
        """Restores ``save_state()`` bytes of a batch of the same material and size."""
    @classmethod
    def from_state(cls, state: bytes, parallel: bool = True) -> Batch:
        """A new batch from ``save_state()`` bytes."""
    def __len__(self) -> int: ...

def run_scene(scene: _Scene, overrides: Mapping[str, float] | None = None) -> dict[str, _F64]:
    """Runs a scene (a path, or TOML text with a newline) with material overrides; the
    columns of ``gma run``'s ``history.csv`` as numpy arrays."""

def check_scene(scene: _Scene, overrides: Mapping[str, float] | None = None) -> str:
    """Validates a scene with overrides without running it; its name."""

def presets() -> dict[str, dict[str, float]]:
    """Preset name → parameter name → value (Table 1, SI units)."""

def parameters() -> dict[str, str]:
    """Parameter name → SI unit."""

def kernel_path() -> str:
    """The compiled copy of the update this process runs: "avx2+fma" or "portable"."""

def _rust_integrate_times(
    batch: Batch, strain: _F64, repeats: int, tangent: bool = True
) -> list[float]: ...
def fit(
    data: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    config: _Scene | None = None,
) -> dict[str, object]:
    """Fits the model to a measured oedometer test as ``gma fit`` does; returns what
    ``fit.json`` holds (``rms_void_ratio``, ``parameters``, ``correlation``,
    ``singular_values``, ``not_identifiable``, ``outliers``, ``n_simulations``, ``wall_s``, …)
    plus ``fitted_scene`` (TOML text that ``run_scene`` reproduces the fit with).

    ``data`` a list of files (oedometer and drained triaxial tests), or one triaxial test:
    the joint fit with one parameter set; the dict is then its ``fit.json`` (``tests``, each
    with ``rms_void_ratio``, ``rms_q_kpa``, ``rms_epsv_percent`` where they apply, the same
    three overall, ``parameters``, …) plus ``fitted_scenes``, one TOML text per test. A
    triaxial test needs ``dimension = 3`` in the configuration.

    ``config``: None (preset toyoura, the default free set), a FIT.toml path or its TOML text.
    Raises FileNotFoundError, ValueError (bad data or configuration) or RunError.
    """

def _fit_starts(tests: list[tuple[str, str]], config: _Scene | None, single: bool) -> int:
    """The number of starts of the fit of ``tests`` ((name, CSV text) pairs), after checking
    that it can be set up."""

def _fit_start(
    tests: list[tuple[str, str]], config: _Scene | None, single: bool, start: int, analyse: bool
) -> dict[str, object]:
    """The fit from the seeded start ``start`` alone: with ``analyse`` the report of where it
    ends, without only ``{"starts": [...], "n_simulations": n}``."""

class FitProblem:
    """One test's least-squares problem as ``fit`` solves it: the residual function
    ``e_model(σᵢ) − eᵢ`` of the free parameters, their coordinates and the fit's start
    points, for driving the same problem with another optimiser."""

    def __init__(self, data: str | os.PathLike[str], config: _Scene | None = None) -> None: ...
    @property
    def free(self) -> list[str]:
        """The free parameters' names, in the order of every vector."""
    @property
    def n_residuals(self) -> int:
        """The number of fitted measured points."""
    @property
    def simulations(self) -> int:
        """Simulations run so far (one per residual evaluation)."""
    @property
    def loss(self) -> tuple[str, float]:
        """The loss name and its ``f_scale``."""
    def coordinates(self) -> list[dict[str, str | float]]:
        """Per free parameter: ``name``, ``space`` (``log`` or ``linear``), ``scale``,
        ``lower``, ``upper``, ``start`` (SI)."""
    def start_points(self) -> list[_F64]:
        """The fit's seeded start points in the coordinates (the first: the start values)."""
    def residuals(self, values: _F64) -> _F64:
        """The residuals at the free parameters' values (SI): one simulation."""
    def cost(self, residuals: _F64) -> float:
        """``½ f² Σ ρ((rᵢ/f)²)`` under the problem's loss."""
