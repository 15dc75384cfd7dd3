"""Parameter sweeps of a scene on Dask's distributed scheduler (or locally, without one).

The scene's text is read once, on the caller's side, and travels with every task, so workers
need neither the file nor a shared file system; each task is one ``run_scene`` call, which
releases the GIL while Rust computes.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._gma import check_scene, run_scene


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The run of one combination of a sweep.

    ``overrides``: the parameter values of this run (name → value).
    ``history``: ``run_scene``'s columns (name → numpy array), or None if the run failed.
    ``error``: the failure's message when ``on_error="store"`` kept it, else None.
    """

    overrides: dict[str, float]
    history: dict[str, np.ndarray] | None
    error: str | None = None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SweepResult):
            return NotImplemented
        if self.overrides != other.overrides or self.error != other.error:
            return False
        if self.history is None or other.history is None:
            return self.history is other.history
        return list(self.history) == list(other.history) and all(
            np.array_equal(self.history[k], other.history[k], equal_nan=True) for k in self.history
        )


def combinations(
    grid: Mapping[str, Iterable[float]] | Sequence[Mapping[str, float]],
) -> list[dict[str, float]]:
    """The parameter combinations of a sweep, in the order its results come back.

    A mapping ``{"k_c": [a, b], "b_c": [x, y]}`` gives every combination (the Cartesian
    product, the last name varying fastest); a sequence of mappings (e.g. Latin-hypercube
    samples for uncertainty quantification) gives exactly those.
    """
    if isinstance(grid, Mapping):
        names = list(grid)
        values = []
        for name in names:
            v = grid[name]
            if isinstance(v, (str, bytes)) or not isinstance(v, Iterable):
                raise ValueError(
                    f"grid[{name!r}] = {v!r}: expected a sequence of values for {name}"
                )
            v = [float(x) for x in v]
            if not v:
                raise ValueError(f"grid[{name!r}] = []: expected at least one value for {name}")
            values.append(v)
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]
    combos = []
    for i, c in enumerate(grid):
        if not isinstance(c, Mapping):
            raise ValueError(f"grid[{i}] = {c!r}: expected a mapping of parameter name → value")
        combos.append({str(k): float(v) for k, v in c.items()})
    return combos


def _scene_text(scene: str | os.PathLike[str]) -> str:
    if isinstance(scene, str) and "\n" in scene:
        return scene
    with open(os.fspath(scene), encoding="utf-8") as f:
        return f.read()


def _run_one(scene_text: str, overrides: dict[str, float], store_errors: bool) -> SweepResult:
    """One task of a sweep (a module-level function, so workers import it by name)."""
    try:
        history = run_scene(scene_text, overrides)
    except Exception as e:
        if not store_errors:
            raise
        return SweepResult(dict(overrides), None, f"{type(e).__name__}: {e}")
    return SweepResult(dict(overrides), history)


def sweep(
    scene: str | os.PathLike[str],
    grid: Mapping[str, Iterable[float]] | Sequence[Mapping[str, float]],
    client: Any = None,
    *,
    on_error: str = "raise",
) -> list[SweepResult]:
    """Runs ``scene`` once per parameter combination of ``grid``; one result per combination.

    ``scene``: a scene file's path or its TOML text. ``grid``: see ``combinations``.
    ``client``: a ``distributed.Client`` (of a ``LocalCluster``, a dask-jobqueue cluster on
    Slurm/PBS/…, or any other Dask cluster): one task per combination on its workers. None
    runs the combinations one after the other in this process. Results are the same either
    way, bit for bit.

    ``on_error``: ``"raise"`` (the first failed run's exception propagates) or ``"store"``
    (a failed run gives a result with ``history=None`` and its ``error`` message).

    Every combination is validated here before any task is sent: an unknown parameter or an
    out-of-range value raises ValueError naming it.
    """
    if on_error not in ("raise", "store"):
        raise ValueError(f'on_error = {on_error!r}: expected "raise" or "store"')
    text = _scene_text(scene)
    combos = combinations(grid)
    for c in combos:
        check_scene(text, c)
    store = on_error == "store"
    if client is None:
        return [_run_one(text, c, store) for c in combos]
    if not hasattr(client, "map") or not hasattr(client, "gather"):
        raise ValueError(
            f"client = {client!r}: expected a distributed.Client (or None to run locally)"
        )
    n = len(combos)
    futures = client.map(_run_one, [text] * n, combos, [store] * n, pure=False)
    return list(client.gather(futures))
