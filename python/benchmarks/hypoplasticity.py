"""The peer users would pick instead of the GMA: von Wolffersdorff's hypoplasticity, a reference.

The equations are those of von Wolffersdorff (1996, Mech. Cohes.-Frict. Mater. 1:251), as
written in ``docs/hypoplasticity.md``; the parameters of Karlsruhe fine sand are those of
Wichtmann & Triantafyllidis (2016). This module integrates the element tests of the KFS
database (isotropic compression, drained triaxial compression, oedometric compression) with
an adaptive explicit Runge–Kutta scheme (SciPy's ``solve_ivp``, Dormand–Prince 5(4)) whose
tolerance is the convergence check (``docs/hypoplasticity.md``, "Integration").

Run as a script it puts the model beside the five drained triaxial tests of
``fixtures/kfs-triaxial/``: the RMS of q (kPa) and of εv (%) per test, and optionally a JSON
file and a figure per test.

    target/venv/bin/python python/benchmarks/hypoplasticity.py [--json out.json] [--figures DIR]

``docs/hypoplasticity/results.json`` (the RMS, peaks and the model's curves of every test,
which ``cargo xtask triaxial`` draws beside the GMA) is written by
``--json docs/hypoplasticity/results.json``.

Sign convention here: stresses and stretchings tension positive (as in the equations); the
element tests take and return compression positive, in kPa and percent, as the data files.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Hypoplastic:
    """The eight material constants; the defaults are those of KFS."""

    phi_c_deg: float = 33.1  # critical friction angle (degrees)
    h_s_kpa: float = 4.0e6  # granular hardness (kPa): 4000 MPa
    n: float = 0.27  # exponent of the compression law
    e_d0: float = 0.677  # minimum void ratio at p = 0
    e_c0: float = 1.054  # critical void ratio at p = 0
    e_i0: float = 1.212  # maximum void ratio at p = 0
    alpha: float = 0.14  # exponent of the pycnotropy factor f_d
    beta: float = 2.5  # exponent of the stiffness factor f_e

    @property
    def a(self) -> float:
        """a = √3 (3 − sin φc) / (2√2 sin φc)."""
        s = math.sin(math.radians(self.phi_c_deg))
        return math.sqrt(3.0) * (3.0 - s) / (2.0 * math.sqrt(2.0) * s)

    def void_ratios(self, p_kpa: float) -> tuple[float, float, float]:
        """(e_i, e_c, e_d) at the mean pressure p (kPa, compression positive), Bauer's law
        e = e_0 exp(−(3p/h_s)^n)."""
        f = math.exp(-((3.0 * p_kpa / self.h_s_kpa) ** self.n))
        return self.e_i0 * f, self.e_c0 * f, self.e_d0 * f

    def rate(self, t: np.ndarray, e: float, d: np.ndarray) -> np.ndarray:
        """The objective stress rate of principal stresses ``t`` (kPa, tension positive) and
        principal stretchings ``d`` (tension positive) at void ratio ``e``:
        T̊ = f_b f_e / tr(T̂²) [F² D + a² T̂ tr(T̂ D) + f_d a F (T̂ + T̂*) ‖D‖]."""
        if not np.all(t < 0.0):
            raise ValueError(f"the stress {t} (kPa) is not compressive: sand holds no tension")
        tr = t.sum()
        th = t / tr
        ths = th - 1.0 / 3.0
        a = self.a
        f = self.F(ths)
        p = -tr / 3.0
        e_i, e_c, e_d = self.void_ratios(p)
        f_d = max((e - e_d) / (e_c - e_d), 0.0) ** self.alpha
        f_e = (e_c / e) ** self.beta
        ratio = (self.e_i0 - self.e_d0) / (self.e_c0 - self.e_d0)
        f_b = (
            (self.h_s_kpa / self.n)
            * (self.e_i0 / self.e_c0) ** self.beta
            * (1.0 + e_i)
            / e_i
            * (3.0 * p / self.h_s_kpa) ** (1.0 - self.n)
            / (3.0 + a * a - a * math.sqrt(3.0) * ratio**self.alpha)
        )
        norm_d = math.sqrt(float(np.dot(d, d)))
        linear = f * f * d + a * a * th * float(np.dot(th, d))
        return f_b * f_e / float(np.dot(th, th)) * (linear + f_d * a * f * (th + ths) * norm_d)

    @staticmethod
    def F(ths: np.ndarray) -> float:
        """F = √(⅛ tan²ψ + (2 − tan²ψ)/(2 + √2 tanψ cos 3θ)) − tanψ/(2√2), with
        tan ψ = √3 ‖T̂*‖ and cos 3θ = −√6 tr(T̂*³) / [tr(T̂*²)]^{3/2}."""
        n2 = float(np.dot(ths, ths))
        tan_psi = math.sqrt(3.0 * n2)
        if n2 == 0.0:
            cos3 = 0.0
        else:
            cos3 = max(-1.0, min(1.0, -math.sqrt(6.0) * float(np.sum(ths**3)) / n2**1.5))
        tp2 = tan_psi * tan_psi
        inner = tp2 / 8.0 + (2.0 - tp2) / (2.0 + math.sqrt(2.0) * tan_psi * cos3)
        return math.sqrt(inner) - tan_psi / (2.0 * math.sqrt(2.0))


#: A test's history: compression positive, kPa and percent.
History = dict[str, np.ndarray]


def _integrate(rhs, y0, s_end, rtol, events=None):
    sol = solve_ivp(
        rhs,
        (0.0, s_end),
        y0,
        method="RK45",
        rtol=rtol,
        atol=rtol * 1e-3,
        dense_output=True,
        events=events,
    )
    if sol.status < 0:
        raise RuntimeError(f"the integration failed: {sol.message}")
    return sol


def isotropic(
    model: Hypoplastic, p0_kpa: float, e0: float, p1_kpa: float, rtol: float = 1e-8
) -> History:
    """Isotropic compression from p0 to p1 (kPa) at D = −(1, 1, 1)/√3 per unit of log
    volumetric strain."""
    d = -np.ones(3) / math.sqrt(3.0)

    def rhs(_s, y):
        t, e = y[:3], y[3]
        return np.concatenate([model.rate(t, e, d), [(1.0 + e) * d.sum()]])

    def reached(_s, y):
        return -y[:3].sum() / 3.0 - p1_kpa

    reached.terminal = True
    y0 = np.array([-p0_kpa, -p0_kpa, -p0_kpa, e0])
    sol = _integrate(rhs, y0, 10.0, rtol, events=reached)
    s = np.linspace(0.0, sol.t[-1], 200)
    y = sol.sol(s)
    return {"p_kpa": -y[:3].sum(axis=0) / 3.0, "void_ratio": y[3]}


def drained_triaxial(
    model: Hypoplastic,
    sigma3_kpa: float,
    e0: float,
    eps1_end_percent: float,
    rtol: float = 1e-8,
    at=None,
) -> History:
    """Drained triaxial compression from the isotropic state σ3 (kPa) at void ratio e0: the
    axial stretching D1 = −1 per unit of log axial strain, the lateral D2 = D3 found at every
    evaluation so that the lateral stress stays constant (T̊2 = 0, by Brent's method). Returns
    ε1 = Δh/h0 and εv = −ΔV/V0 (%), q and p (kPa) and e, at the engineering axial strains
    ``at`` (%) or on a uniform grid."""

    def lateral(t, e):
        def g(d2):
            return model.rate(t, e, np.array([-1.0, d2, d2]))[1]

        lo, hi = -2.0, 2.0
        while g(lo) * g(hi) > 0.0:
            lo, hi = 2.0 * lo, 2.0 * hi
            if hi > 1e6:
                raise RuntimeError(f"no lateral stretching keeps σ3 at {t}")
        return brentq(g, lo, hi, xtol=1e-14, rtol=1e-14)

    def rhs(_s, y):
        t = np.array([y[0], y[1], y[1]])
        e = y[2]
        d2 = lateral(t, e)
        d = np.array([-1.0, d2, d2])
        rate = model.rate(t, e, d)
        return np.array([rate[0], 0.0, (1.0 + e) * d.sum()])

    s_end = -math.log(1.0 - eps1_end_percent / 100.0)
    y0 = np.array([-sigma3_kpa, -sigma3_kpa, e0])
    sol = _integrate(rhs, y0, s_end, rtol)
    eps1 = (
        np.asarray(at, dtype=float) if at is not None else np.linspace(0.0, eps1_end_percent, 200)
    )
    s = -np.log(1.0 - eps1 / 100.0)
    y = sol.sol(np.clip(s, 0.0, s_end))
    s1, s3, e = -y[0], -y[1], y[2]
    # εv from the void ratio: V/V0 = (1 + e)/(1 + e0).
    return {
        "eps1_percent": eps1,
        "q_kpa": s1 - s3,
        "p_kpa": (s1 + 2.0 * s3) / 3.0,
        "epsv_percent": 100.0 * (1.0 - (1.0 + e) / (1.0 + e0)),
        "void_ratio": e,
    }


def read_triaxial(path: Path) -> dict[str, np.ndarray]:
    """A triaxial data file of ``fixtures/kfs-triaxial/`` as columns."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: np.asarray(data[name]) for name in data.dtype.names}


def compare(path: Path, model: Hypoplastic, rtol: float = 1e-8) -> dict:
    """The model beside one measured drained triaxial test: RMS q and εv over the rows after
    the first (the start of shearing), as ``gma fit`` reports them."""
    d = read_triaxial(path)
    sigma3 = d["p_kpa"][0] - d["q_kpa"][0] / 3.0
    e0 = d["void_ratio"][0]
    h = drained_triaxial(model, sigma3, e0, d["eps1_percent"][-1], rtol, at=d["eps1_percent"])
    dq = h["q_kpa"][1:] - d["q_kpa"][1:]
    dv = h["epsv_percent"][1:] - d["epsv_percent"][1:]
    k = int(np.argmax(d["q_kpa"]))
    km = int(np.argmax(h["q_kpa"]))
    return {
        "test": path.stem,
        "e0": float(e0),
        "sigma3_kpa": float(sigma3),
        "rms_q_kpa": float(np.sqrt(np.mean(dq**2))),
        "rms_epsv_percent": float(np.sqrt(np.mean(dv**2))),
        "peak_q_kpa": float(d["q_kpa"][k]),
        "eps1_at_peak_percent": float(d["eps1_percent"][k]),
        "model_peak_q_kpa": float(h["q_kpa"][km]),
        "model_eps1_at_peak_percent": float(h["eps1_percent"][km]),
        "data": {k2: d[k2].tolist() for k2 in ("eps1_percent", "q_kpa", "epsv_percent")},
        "model": {k2: h[k2].tolist() for k2 in ("eps1_percent", "q_kpa", "epsv_percent")},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the comparison as JSON")
    parser.add_argument("--figures", type=Path, help="write one PNG per test into this folder")
    parser.add_argument("--rtol", type=float, default=1e-8, help="the integration's tolerance")
    args = parser.parse_args()
    model = Hypoplastic()
    rows = [
        compare(p, model, args.rtol)
        for p in sorted((ROOT / "fixtures" / "kfs-triaxial").glob("TMD*.csv"))
    ]
    print(
        f"{'test':6} {'e0':>7} {'σ3 kPa':>7} {'RMS q kPa':>10} {'RMS εv %':>9} "
        f"{'peak q':>8} {'model':>8}"
    )
    for r in rows:
        print(
            f"{r['test']:6} {r['e0']:7.4f} {r['sigma3_kpa']:7.1f} {r['rms_q_kpa']:10.1f} "
            f"{r['rms_epsv_percent']:9.2f} {r['peak_q_kpa']:8.1f} {r['model_peak_q_kpa']:8.1f}"
        )
    if args.json:
        # The model's curves every 4th measured row (and the last): enough to draw them.
        def thin(curve: dict) -> dict:
            n = len(curve["eps1_percent"])
            keep = sorted(set(range(0, n, 4)) | {n - 1})
            return {k: [v[i] for i in keep] for k, v in curve.items()}

        out = [
            {k: (thin(v) if k == "model" else v) for k, v in r.items() if k != "data"} for r in rows
        ]
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    if args.figures:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        args.figures.mkdir(parents=True, exist_ok=True)
        for r in rows:
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
            ax1.plot(r["data"]["eps1_percent"], r["data"]["q_kpa"], ".", ms=2, label="data")
            ax1.plot(r["model"]["eps1_percent"], r["model"]["q_kpa"], "-", label="hypoplasticity")
            ax1.set_xlabel("ε1 (%)")
            ax1.set_ylabel("q (kPa)")
            ax1.legend()
            ax2.plot(r["data"]["eps1_percent"], r["data"]["epsv_percent"], ".", ms=2, label="data")
            ax2.plot(
                r["model"]["eps1_percent"], r["model"]["epsv_percent"], "-", label="hypoplasticity"
            )
            ax2.set_xlabel("ε1 (%)")
            ax2.set_ylabel("εv (%, contraction positive)")
            fig.suptitle(f"{r['test']}: e0 = {r['e0']:.3f}, σ3 = {r['sigma3_kpa']:.0f} kPa")
            fig.tight_layout()
            fig.savefig(args.figures / f"{r['test']}.png", dpi=90)
            plt.close(fig)


if __name__ == "__main__":
    main()
