"""The pictures of a die-compaction run (matplotlib, PNG): the punch curves and the element
fields on the deformed mesh."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .common import PSEUDO_THICKNESS
from .result import DieCompactionResult


def plot_force_displacement(
    results: Sequence[DieCompactionResult],
    path: str | Path,
    labels: Sequence[str] | None = None,
    title: str = "Die compaction: punch force against punch displacement",
) -> Path:
    """Draw the punch pressure (MPa) and force against the punch displacement, one curve each.

    Parameters
    ----------
    results
        The runs to draw.
    path
        The PNG to write.
    labels
        One label per run (by default its wall condition).
    title
        The figure's title.

    Returns
    -------
    pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.8), dpi=120)
    styles = ["-", "--", ":", "-.", (0, (5, 1, 1, 1))]
    for i, res in enumerate(results):
        label = labels[i] if labels else _wall_label(res)
        x = np.concatenate([[0.0], res.punch_displacement]) * 1e3
        y = np.concatenate([[0.0], res.punch_pressure_mpa])
        ax.plot(x, y, label=label, lw=1.6, ls=styles[i % len(styles)])
        if i == 0 and res.unloading.any():
            k = int(np.argmax(res.unloading))  # the first unloading step
            j = max(k // 2, 1)
            ax.annotate(
                "loading",
                (x[j], y[j]),
                (x[j] - 0.25 * x[k], y[j] + 0.25 * y[k]),
                arrowprops={"arrowstyle": "->"},
                fontsize=9,
            )
            m = k + (res.n_steps - k) // 2
            ax.annotate(
                "unloading",
                (x[m], y[m]),
                (x[m] + 0.02 * x[k], y[m] - 0.05 * y[k]),
                arrowprops={"arrowstyle": "->"},
                fontsize=9,
            )
    ax.set_xlabel("punch displacement ū (mm)")
    ax.set_ylabel("punch pressure P / (width · t) (MPa)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend()
    if results:
        res = results[0]
        area = res.width * PSEUDO_THICKNESS  # m²: MPa · m² = MN
        sec = ax.secondary_yaxis(
            "right", functions=(lambda p: p * area * 1e3, lambda f: f / (area * 1e3))
        )
        sec.set_ylabel("punch force P of the plane model (kN)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _wall_label(res: DieCompactionResult) -> str:
    label = f"Coulomb wall, μ = {res.mu:g}" if res.wall == "coulomb" else f"{res.wall} wall"
    return label + (", rough punch" if res.punch == "rough" else "")


def plot_fields(
    res: DieCompactionResult,
    path: str | Path,
    state: str = "peak",
    names: Sequence[str] = ("void_ratio", "D_eta_max", "lambda_c_max"),
    deformed: bool = True,
) -> Path:
    """Draw element fields of one run side by side on the (deformed) mesh.

    Parameters
    ----------
    res
        The run.
    path
        The PNG to write.
    state
        ``"peak"`` (end of loading) or ``"final"`` (after unloading).
    names
        The fields, keys of ``res.peak``.
    deformed
        Draw on the deformed configuration (true scale).

    Returns
    -------
    pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    if state not in ("peak", "final"):
        raise ValueError(f'state = {state!r}: expected "peak" or "final"')
    f = res.peak if state == "peak" else res.final
    names = [n for n in names if n in f]
    titles = {
        "void_ratio": "void ratio e (dark: dense)",
        "D_eta_max": "D_η, largest over θ",
        "D_eta_mean": "D_η, mean over θ",
        "lambda_c_max": "λ_c (mm), largest over θ",
        "lambda_c_mean": "λ_c (mm), mean over θ",
    }
    scale = {"lambda_c_max": 1e3, "lambda_c_mean": 1e3}
    xy = res.mesh.p.T + (f["u"] if deformed else 0.0)
    polys = xy[res.mesh.t.T] * 1e3
    fig, axes = plt.subplots(1, len(names), figsize=(3.0 * len(names), 4.6), dpi=120)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names, strict=True):
        vals = np.asarray(f[name]) * scale.get(name, 1.0)
        coll = PolyCollection(polys, array=vals, cmap="viridis", edgecolors="face")
        ax.add_collection(coll)
        title = titles.get(name, name)
        mid = float(np.mean(vals))
        if np.ptp(vals) <= 1e-9 * max(abs(mid), 1e-300):  # uniform to round-off
            half = max(abs(mid), 1e-300) * 1e-3
            coll.set_clim(mid - half, mid + half)
            title += f"\nuniform: {mid:.5g}"
        ax.set_xlim(-0.05 * res.width * 1e3, 1.05 * res.width * 1e3)
        ax.set_ylim(-0.02 * res.height * 1e3, 1.02 * res.height * 1e3)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("r (mm)" if res.geometry == "axisymmetric" else "x (mm)")
        bar = fig.colorbar(coll, ax=ax, shrink=0.8)
        bar.formatter.set_useOffset(False)
        bar.update_ticks()
    axes[0].set_ylabel("height (mm)")
    where = "at the peak" if state == "peak" else "after unloading"
    die = "cylindrical die (3D law), " if res.geometry == "axisymmetric" else ""
    fig.suptitle(f"{die}{_wall_label(res)}, {where} (ū = {_state_ubar(res, state) * 1e3:.2f} mm)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _state_ubar(res: DieCompactionResult, state: str) -> float:
    if res.n_steps == 0:
        return 0.0
    if state == "final":
        return float(res.punch_displacement[-1])
    loading = ~res.unloading
    return float(res.punch_displacement[loading][-1]) if loading.any() else 0.0
