"""gma from Python: granular micromechanics material points, scenes and parameter sweeps.

Every grain-pair direction carries a damage-elasto-plastic spring; springs are summed over
directions into the second Piola–Kirchhoff stress of a plane material point. The Rust core
does the work (with the GIL released); this package gives it numpy arrays:

- ``Material``: parameters (a preset of Table 1 with overrides), effects, ``n_theta``.
- ``Batch``: many material points of one material; ``integrate(strain) -> (S, K)`` with the
  consistent tangent, ``update()``, ``revert()``, ``energy()``, ``field(name)``,
  ``save_state()`` / ``load_state()``; picklable.
- ``run_scene(scene, overrides)``: a scene file's run as the columns of ``gma run``'s
  ``history.csv``.
- ``sweep(scene, grid, client=None)``: one run per parameter combination, on a Dask cluster
  or locally.
- ``fit(data, config, client=None)``: calibration on measured tests (one oedometer test, or
  several oedometer and triaxial tests jointly), as ``gma fit``, its starts on a Dask cluster
  when a client is given; ``FitProblem`` is the one-test fit's residual function, for
  comparing other optimisers on it.
- ``presets()``, ``parameters()``, ``kernel_path()`` (the compiled copy of the update the
  processor runs), ``IntegrationError``, ``RunError``.

Conventions: strains in Voigt order ``(ε11, ε22, γ12)`` with ``γ12 = 2 G12`` (Green–St-Venant
G), stresses ``(S11, S22, S12)`` in N/m, tangents ``K[p, i, j] = ∂S_i/∂ε_j``; compression is
negative. See docs/python.md.
"""

from ._fit import fit
from ._gma import (
    HISTORY_COLUMNS,
    Batch,
    FitProblem,
    IntegrationError,
    Material,
    RunError,
    __version__,
    check_scene,
    kernel_path,
    parameters,
    presets,
    run_scene,
)
from ._sweep import SweepResult, combinations, sweep

__all__ = [
    "HISTORY_COLUMNS",
    "Batch",
    "FitProblem",
    "IntegrationError",
    "Material",
    "RunError",
    "SweepResult",
    "__version__",
    "check_scene",
    "combinations",
    "fit",
    "kernel_path",
    "parameters",
    "presets",
    "run_scene",
    "sweep",
]
