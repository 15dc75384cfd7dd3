"""What every part of :mod:`gma.fe` shares: its constants, the batch protocol and the checks of
arguments (each error names the argument, its value and what was expected)."""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

#: The pseudo-thickness t = √(π r²) with r = 25.7 mm (m), ``docs/model.md`` §6.
PSEUDO_THICKNESS: float = math.sqrt(math.pi * 0.0257**2)

#: The N_θ recommended for finite-element runs: the cheapest grid of ``docs/accuracy.md``
#: whose largest relative error over every quantity of the study is below 1e-3 (2.6e-4),
#: well below the discretisation error of the meshes a die is solved on (``docs/fe.md``).
DEFAULT_N_THETA: int = 64

#: The wall conditions :func:`die_compaction` knows.
WALLS: tuple[str, ...] = ("coulomb", "frictionless", "sticking")

#: The constant A of the initial void ratio (J/m², Eqns. 60–61 of the paper).
_VOID_A = 985.0


class BatchLike(Protocol):
    """What :func:`die_compaction` needs of a batch of material points (:class:`gma.Batch`)."""

    def integrate(self, strain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stress (n, 3) and tangent (n, 3, 3) at Voigt strains (n, 3), from committed states."""
        ...

    def update(self) -> None:
        """Commit the trial states of the last successful :meth:`integrate`."""
        ...

    def revert(self) -> None:
        """Discard the trial states."""
        ...

    def field(self, name: str) -> np.ndarray:
        """A per-direction field (n, n_directions) of the committed states."""
        ...


# --------------------------------------------------------------------------------------------
# Validation


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a positive number") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} = {value!r}: expected a positive finite number")
    return v


def _count(name: str, value: Any, lowest: int = 1, highest: int = 100_000) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} = {value!r}: expected an integer in [{lowest}, {highest}]")
    if not lowest <= int(value) <= highest:
        raise ValueError(f"{name} = {value!r}: expected an integer in [{lowest}, {highest}]")
    return int(value)
