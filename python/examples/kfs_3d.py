"""Karlsruhe fine sand in 3D: the model in space against an oedometer and a triaxial test.

Runs the scenes ``fixtures/scenes/kfs-oe9-3d.toml`` (the oedometer test OE9) and
``fixtures/scenes/kfs-tmd14-3d.toml`` (the drained triaxial test TMD14) with the parameters the
plane model fitted to OE9, carried over to space unchanged, and draws them against the
measurements (``fixtures/kfs/OE9.csv``, ``fixtures/kfs-triaxial/TMD14.csv``): the void ratio
against the vertical stress, and q and εv against the axial strain of the shearing. A
prediction of the 3D model, not a fit.

    python python/examples/kfs_3d.py --out target/kfs_3d
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import gma

ROOT = Path(__file__).resolve().parents[2]


def measured(path: Path) -> dict[str, list[float]]:
    """The columns of a measured CSV, by name."""
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("target/kfs_3d"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    oed = gma.run_scene(ROOT / "fixtures/scenes/kfs-oe9-3d.toml")
    tri = gma.run_scene(ROOT / "fixtures/scenes/kfs-tmd14-3d.toml")
    oe9 = measured(ROOT / "fixtures/kfs/OE9.csv")
    tmd = measured(ROOT / "fixtures/kfs-triaxial/TMD14.csv")

    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.5))
    a.plot(oe9["sigma_kpa"], oe9["void_ratio"], "k.", label="OE9, measured")
    a.plot(oed["sigma11_kPa"], oed["void_ratio"], "C0-", label="model in space (OE9 fit, 2D)")
    a.set_xlabel("vertical stress σ11 (kPa)")
    a.set_ylabel("void ratio e")
    a.set_title("Oedometer OE9")
    a.legend()

    shear = tri["stage"] == 1
    eps1 = tri["eps1"][shear]
    eps1 = 100.0 * (eps1 - eps1[0])
    epsv = tri["epsv"][shear]
    epsv = 100.0 * (epsv - epsv[0])
    b.plot(tmd["eps1_percent"], tmd["q_kpa"], "k.", label="TMD14, measured")
    b.plot(eps1, tri["q_kPa"][shear], "C1-", label="model in space")
    b.set_xlabel("axial strain of the shearing ε1 (%)")
    b.set_ylabel("q (kPa)")
    b.set_title("Drained triaxial TMD14, σ3 = 300 kPa")
    b.legend()
    c.plot(tmd["eps1_percent"], tmd["epsv_percent"], "k.", label="TMD14, measured")
    c.plot(eps1, epsv, "C1-", label="model in space")
    c.set_xlabel("axial strain of the shearing ε1 (%)")
    c.set_ylabel("volumetric strain εv (%, contraction positive)")
    c.invert_yaxis()
    c.legend()
    fig.tight_layout()
    path = args.out / "kfs_3d.png"
    fig.savefig(path, dpi=120)
    q_end = tri["q_kPa"][shear][-1]
    print(f"wrote {path}; model q at the end {q_end:.1f} kPa, measured {tmd['q_kpa'][-1]:.1f} kPa")


if __name__ == "__main__":
    main()
