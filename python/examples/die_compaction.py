"""Die compaction of the mid-dense specimen (Toyoura sand) with the GMA law, by finite elements.

Presses a 50 mm × 100 mm powder column in a rigid die to ū/H = 0.1 and unloads it to zero punch
force, once with frictionless walls and once with Coulomb friction (μ = 0.2), and writes what a
person looks at: the punch force–displacement curves, the void ratio, D_η and λ_c at the peak
(PNG), and a VTK file per run for ParaView. ``docs/fe.md`` shows and explains the pictures.

    python python/examples/die_compaction.py --out target/die_compaction
    python python/examples/die_compaction.py --study timing --out target/die_compaction
    python python/examples/die_compaction.py --study convergence --out target/die_compaction

``--study timing`` measures the time per load step (material integration, assembly, linear
solve) on the 8 × 16 and 32 × 64 meshes; ``--study convergence`` refines the mesh from 2 × 4 to
32 × 64 and prints the observed order of the peak punch force; ``--study friction`` draws the
punch force for μ = 0, 0.1, 0.2, 0.4 and the sticking die (``friction-curves.png``, the one
picture the default run does not make); ``--study cylinder`` presses the cylindrical die of
the same height and a 25 mm radius with the 3D material (``geometry="axisymmetric"``,
frictionless and Coulomb μ = 0.2 with a smooth and a rough punch) and draws its fields beside
the plane die's (``cylinder-*.png``). Each prints a Markdown table or a summary.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import gma
from gma import fe

WIDTH, HEIGHT = 0.05, 0.1


def material(n_theta: int) -> gma.Material:
    """The mid-dense specimen (preset "toyoura"), every effect on."""
    return gma.Material(preset="toyoura", n_theta=n_theta)


def pictures(out: Path, n_theta: int, nx: int, steps: int) -> None:
    """The two wall conditions: curves, fields at the peak, VTK files and a summary."""
    mat = material(n_theta)
    runs = {}
    for name, kwargs in {
        "frictionless": {"wall": "frictionless"},
        "coulomb": {"wall": "coulomb", "mu": 0.2},
        "coulomb-rough-punch": {"wall": "coulomb", "mu": 0.2, "punch": "rough"},
    }.items():
        t0 = time.perf_counter()
        res = fe.die_compaction(
            mat, WIDTH, HEIGHT, nx, 2 * nx, punch_strain=0.1, steps=steps, unload=True, **kwargs
        )
        runs[name] = res
        res.write_vtk(out / f"{name}-peak.vtu", "peak")
        res.write_vtk(out / f"{name}-final.vtu", "final")
        fe.plot_fields(res, out / f"{name}-peak-fields.png")
        print(
            f"{name}: {res.n_steps} steps in {time.perf_counter() - t0:.1f} s, peak "
            f"{res.punch_pressure_mpa[~res.unloading][-1]:.3f} MPa, residual travel "
            f"{res.punch_displacement[-1] * 1e3:.3f} mm, e {res.void_ratio.min():.4f}–"
            f"{res.void_ratio.max():.4f}, mean Newton iterations {res.mean_iterations:.2f}"
        )
    fe.plot_force_displacement(
        [runs["frictionless"], runs["coulomb"], runs["coulomb-rough-punch"]],
        out / "punch-curve.png",
        labels=[
            "frictionless walls",
            "Coulomb walls, μ = 0.2",
            "Coulomb walls, μ = 0.2, rough punch",
        ],
        title=f"Toyoura (mid-dense), {nx} × {2 * nx} elements, N_θ = {n_theta}",
    )
    fe.plot_fields(
        runs["coulomb"],
        out / "coulomb-final-fields.png",
        state="final",
        names=("void_ratio", "D_eta_max", "lambda_c_max"),
    )
    summary = {
        name: {
            "peak_pressure_mpa": float(r.punch_pressure_mpa[~r.unloading][-1]),
            "peak_force_n": float(r.punch_force[~r.unloading][-1]),
            "bottom_force_at_peak_n": float(r.bottom_force[~r.unloading][-1]),
            "wall_force_at_peak_n": float(r.wall_force[~r.unloading][-1]),
            "residual_travel_mm": float(r.punch_displacement[-1] * 1e3),
            "void_ratio_min": float(r.void_ratio.min()),
            "void_ratio_max": float(r.void_ratio.max()),
            "steps": r.n_steps,
            "cuts": r.cuts,
            "mean_iterations": r.mean_iterations,
            "seconds": r.timings["total"],
        }
        for name, r in runs.items()
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))


def timing(n_theta: int) -> None:
    """Wall time per load step, split, on the 8 × 16 and 32 × 64 meshes (Coulomb, μ = 0.2).

    Both meshes take the same steps (ΔūH = 1e-3, the first 25 of the example's loading), so
    the iterations per step are comparable.
    """
    mat = material(n_theta)
    print(
        "| mesh | points | N_θ | steps | iterations/step | integrate (s/step) "
        "| assemble (s/step) | solve (s/step) | total (s/step) |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for nx in (8, 32):
        res = fe.die_compaction(
            mat,
            WIDTH,
            HEIGHT,
            nx,
            2 * nx,
            wall="coulomb",
            mu=0.2,
            punch_strain=0.025,
            steps=25,
            unload=False,
        )
        t = res.timings
        print(
            f"| {nx} × {2 * nx} | {res.n_points} | {n_theta} | {res.n_steps} | "
            f"{res.mean_iterations:.2f} | {t['integrate_per_step']:.3f} | "
            f"{t['assemble_per_step']:.3f} | {t['solve_per_step']:.4f} | {t['per_step']:.3f} |"
        )


def convergence(n_theta: int, steps: int) -> None:
    """The peak punch force on five meshes refined by 2, and the observed orders."""
    mat = material(n_theta)
    forces = []
    print("| mesh | peak punch force (N) | peak pressure (MPa) | wall force (N) | e min | e max |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for nx in (2, 4, 8, 16, 32):
        res = fe.die_compaction(
            mat,
            WIDTH,
            HEIGHT,
            nx,
            2 * nx,
            wall="coulomb",
            mu=0.2,
            punch_strain=0.1,
            steps=steps,
            unload=False,
        )
        forces.append(res.punch_force[-1])
        print(
            f"| {nx} × {2 * nx} | {res.punch_force[-1]:.2f} | {res.punch_pressure_mpa[-1]:.5f} | "
            f"{res.wall_force[-1]:.2f} | {res.void_ratio.min():.5f} | {res.void_ratio.max():.5f} |",
            flush=True,
        )
    print()
    for i in range(len(forces) - 2):
        a, b, c = forces[i : i + 3]
        p = math.log(abs(a - b) / abs(b - c)) / math.log(2.0)
        richardson = c + (c - b) / (2**p - 1)
        print(
            f"meshes {i}–{i + 2}: observed order p = {p:.2f}; "
            f"Richardson estimate {richardson:.2f} N"
        )


def friction(out: Path, n_theta: int, nx: int) -> None:
    """The punch force for μ = 0, 0.1, 0.2, 0.4 and sticking walls, to ū/H = 0.05."""
    mat = material(n_theta)
    runs, labels = [], []
    print("| wall | punch force (N) | bottom force (N) | wall force (N) | void-ratio range |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for label, kw in (
        ("μ = 0", {"wall": "coulomb", "mu": 0.0}),
        ("μ = 0.1", {"wall": "coulomb", "mu": 0.1}),
        ("μ = 0.2", {"wall": "coulomb", "mu": 0.2}),
        ("μ = 0.4", {"wall": "coulomb", "mu": 0.4}),
        ("sticking", {"wall": "sticking"}),
    ):
        res = fe.die_compaction(
            mat, WIDTH, HEIGHT, nx, 2 * nx, punch_strain=0.05, steps=50, unload=False, **kw
        )
        runs.append(res)
        labels.append(label)
        print(
            f"| {label} | {res.punch_force[-1]:.6e} | {res.bottom_force[-1]:.6e} | "
            f"{res.wall_force[-1]:.6e} | {res.void_ratio.max() - res.void_ratio.min():.5f} |"
        )
    fe.plot_force_displacement(
        runs,
        out / "friction-curves.png",
        labels=labels,
        title=f"Wall friction, {nx} × {2 * nx} elements, N_θ = {n_theta}",
    )


def cylinder(out: Path, nx: int, steps: int) -> None:
    """The cylindrical die (radius WIDTH/2, the plane die's half-width, height HEIGHT) with the
    3D material (Lebedev 590, the 3D default), beside the plane die: fields at the peak."""
    mat3 = gma.Material(preset="toyoura", dimension=3)
    plane = material(fe.DEFAULT_N_THETA)
    print("| die | peak pressure (MPa) | wall force / punch force | e min–max | steps | s |")
    print("| --- | ---: | ---: | --- | ---: | ---: |")
    for name, kwargs in {
        "frictionless": {"wall": "frictionless"},
        "coulomb": {"wall": "coulomb", "mu": 0.2},
        "coulomb-rough-punch": {"wall": "coulomb", "mu": 0.2, "punch": "rough"},
    }.items():
        t0 = time.perf_counter()
        res = fe.die_compaction(
            mat3,
            WIDTH / 2,
            HEIGHT,
            nx // 2,
            2 * nx,
            punch_strain=0.1,
            steps=steps,
            unload=False,
            geometry="axisymmetric",
            **kwargs,
        )
        fe.plot_fields(res, out / f"cylinder-{name}-peak-fields.png")
        k = ~res.unloading
        print(
            f"| cylinder, {name} | {res.punch_pressure_mpa[k][-1]:.3f} | "
            f"{res.wall_force[k][-1] / res.punch_force[k][-1]:.3f} | "
            f"{res.void_ratio.min():.4f}–{res.void_ratio.max():.4f} | {res.n_steps} | "
            f"{time.perf_counter() - t0:.1f} |"
        )
        if name == "coulomb":
            flat = fe.die_compaction(
                plane,
                WIDTH,
                HEIGHT,
                nx,
                2 * nx,
                punch_strain=0.1,
                steps=steps,
                unload=False,
                **kwargs,
            )
            k = ~flat.unloading
            print(
                f"| plane, {name} | {flat.punch_pressure_mpa[k][-1]:.3f} | "
                f"{flat.wall_force[k][-1] / flat.punch_force[k][-1]:.3f} | "
                f"{flat.void_ratio.min():.4f}–{flat.void_ratio.max():.4f} | {flat.n_steps} | |"
            )


def main() -> None:
    """Parse the command line and run."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", type=Path, default=Path("target/die_compaction"), help="output folder")
    ap.add_argument("--n-theta", type=int, default=fe.DEFAULT_N_THETA, help="directions N_θ")
    ap.add_argument("--nx", type=int, default=8, help="elements across the width (height: 2 nx)")
    ap.add_argument("--steps", type=int, default=100, help="load steps to the peak")
    ap.add_argument(
        "--study",
        choices=("pictures", "timing", "convergence", "friction", "cylinder"),
        default="pictures",
    )
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.study == "pictures":
        pictures(args.out, args.n_theta, args.nx, args.steps)
    elif args.study == "timing":
        timing(args.n_theta)
    elif args.study == "convergence":
        convergence(args.n_theta, args.steps)
    elif args.study == "cylinder":
        cylinder(args.out, args.nx, args.steps)
    else:
        friction(args.out, args.n_theta, args.nx)


if __name__ == "__main__":
    main()
