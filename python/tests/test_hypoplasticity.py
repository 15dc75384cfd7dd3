"""The hypoplastic reference of python/benchmarks/hypoplasticity.py against what the equations
of docs/hypoplasticity.md imply in closed form: isotropic compression from e_i stays on Bauer's
line e_i(p); the critical state (f_d = 1, ‖T̂*‖ = F/a, D ∝ −T̂*) has a zero stress rate, and in
triaxial compression it is Mohr–Coulomb's φc; the integration converges with its tolerance."""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "hypoplasticity", ROOT / "python" / "benchmarks" / "hypoplasticity.py"
)
hypo = importlib.util.module_from_spec(_spec)
sys.modules["hypoplasticity"] = hypo  # dataclasses look their module up by name
_spec.loader.exec_module(hypo)

MODEL = hypo.Hypoplastic()


def test_isotropic_compression_from_the_maximum_void_ratio_stays_on_bauers_line():
    p0 = 10.0
    e0 = MODEL.void_ratios(p0)[0]
    h = hypo.isotropic(MODEL, p0, e0, 2000.0, rtol=1e-10)
    e_i = np.array([MODEL.void_ratios(p)[0] for p in h["p_kpa"]])
    assert h["p_kpa"][-1] == pytest.approx(2000.0, rel=1e-6)
    # f_b is the consistency condition of e_i(p): the state cannot leave the line.
    assert np.max(np.abs(h["void_ratio"] - e_i)) < 1e-8


def _critical_triaxial_stress(p_kpa):
    """The triaxial-compression stress (t1 < t2 = t3 < 0) at which ‖T̂*‖ = F(T̂*)/a."""

    def g(ratio):  # ratio = σ1/σ3 ≥ 1, compression
        s3 = 3.0 * p_kpa / (ratio + 2.0)
        t = -np.array([ratio * s3, s3, s3])
        ths = t / t.sum() - 1.0 / 3.0
        return math.sqrt(float(ths @ ths)) - MODEL.F(ths) / MODEL.a

    from scipy.optimize import brentq

    ratio = brentq(g, 1.0 + 1e-9, 20.0, xtol=1e-15, rtol=1e-15)
    s3 = 3.0 * p_kpa / (ratio + 2.0)
    return -np.array([ratio * s3, s3, s3])


def test_the_critical_state_has_a_zero_stress_rate_and_is_mohr_coulombs_phi_c():
    p = 300.0
    t = _critical_triaxial_stress(p)
    ths = t / t.sum() - 1.0 / 3.0
    d = -ths / math.sqrt(float(ths @ ths))
    e_c = MODEL.void_ratios(p)[1]  # f_d = 1, f_e = 1
    rate = MODEL.rate(t, e_c, d)
    scale = np.max(np.abs(MODEL.rate(t, e_c, np.array([-1.0, 0.0, 0.0]))))
    assert np.max(np.abs(rate)) < 1e-12 * scale
    # In triaxial compression the critical stress ratio is q/p = 6 sin φc / (3 − sin φc).
    s = math.sin(math.radians(MODEL.phi_c_deg))
    q = t[1] - t[0]
    assert q / p == pytest.approx(6.0 * s / (3.0 - s), rel=1e-10)


def test_the_drained_triaxial_integration_converges_with_its_tolerance():
    at = np.array([0.5, 2.0, 10.0, 25.0])
    coarse = hypo.drained_triaxial(MODEL, 200.0, 0.86, 25.0, rtol=1e-5, at=at)
    fine = hypo.drained_triaxial(MODEL, 200.0, 0.86, 25.0, rtol=1e-10, at=at)
    assert np.max(np.abs(coarse["q_kpa"] - fine["q_kpa"])) < 1e-3 * np.max(fine["q_kpa"])
    assert np.max(np.abs(coarse["epsv_percent"] - fine["epsv_percent"])) < 1e-2
    # The lateral stress is held: p − q/3 = σ3 at every output.
    s3 = fine["p_kpa"] - fine["q_kpa"] / 3.0
    assert np.max(np.abs(s3 - 200.0)) < 1e-9 * 200.0


def test_a_state_in_tension_is_refused():
    with pytest.raises(ValueError, match="not compressive"):
        MODEL.rate(np.array([1.0, -1.0, -1.0]), 0.8, np.array([-1.0, 0.0, 0.0]))
