"""``gma.fit`` with its starts on a Dask cluster: one task per seeded start of the multi-start,
the best start's result kept, the same result as the local fit bit for bit.

The data files and the configuration are read once, on the caller's side, and travel with
every task, so workers need neither the files nor a shared file system; each task is one
``_fit_start`` call (one start's iteration; the best start's again with the analysis of where
it ends), which releases the GIL while Rust computes.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import _gma


def _text(path: str | os.PathLike[str]) -> tuple[str, str]:
    p = Path(os.fspath(path))
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    return p.stem, p.read_text(encoding="utf-8")


def _config_text(config: Any) -> Any:
    if config is None or (isinstance(config, str) and "\n" in config):
        return config
    if isinstance(config, (str, os.PathLike)):
        p = Path(os.fspath(config))
        if not p.is_file():
            raise FileNotFoundError(f"{p}: no such file")
        return p.read_text(encoding="utf-8")
    return config  # the Rust side names what is wrong with it


def fit(
    data: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    config: Any = None,
    client: Any = None,
) -> dict[str, object]:
    """Fits the model to measured tests as ``gma fit`` does (see ``gma._gma.fit`` for ``data``,
    ``config`` and what the dict holds).

    ``client``: a ``distributed.Client`` sends each seeded start of the multi-start to a
    worker as one task, then the best start once more with the analysis of its optimum
    (standard errors, profiles); every start is in ``starts``, ``n_simulations`` is summed over
    the tasks and ``wall_s`` is the caller's wall time. The parameters, RMS and analysis are
    those of the local fit, bit for bit. None runs the fit in this process (the starts on its
    threads).
    """
    if client is None:
        return _gma.fit(data, config)
    if not hasattr(client, "map") or not hasattr(client, "gather"):
        raise ValueError(
            f"client = {client!r}: expected a distributed.Client (or None to fit locally)"
        )
    single = not isinstance(data, (list, tuple))
    items = [data] if single else list(data)
    for i, d in enumerate(items):
        if not isinstance(d, (str, os.PathLike)):
            raise ValueError(
                f"data[{i}] = {d!r}: expected a measured test's CSV file (str or os.PathLike)"
            )
    tests = [_text(d) for d in items]
    text = _config_text(config)
    clock = time.perf_counter()
    n = _gma._fit_starts(tests, text, single)
    # Every start as one task, without the analysis of its optimum; then the best start once
    # more with the analysis (the iteration is deterministic: the same optimum, the same bits).
    parts = client.gather(
        client.map(
            _gma._fit_start,
            [tests] * n,
            [text] * n,
            [single] * n,
            range(n),
            [False] * n,
            pure=False,
        )
    )
    starts = [p["starts"][0] for p in parts]
    ran = [s for s in starts if s["cost"] is not None]
    if not ran:
        raise _gma.RunError("no start could be simulated at its first point")
    best = min(ran, key=lambda s: s["cost"])  # the first of equal costs, as the local fit
    out = dict(client.submit(_gma._fit_start, tests, text, single, best["index"], True).result())
    out["starts"] = starts
    out["n_simulations"] = out["n_simulations"] + sum(p["n_simulations"] for p in parts)
    out["wall_s"] = time.perf_counter() - clock
    return out
