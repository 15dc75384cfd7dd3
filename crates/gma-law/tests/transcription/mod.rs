//! An independent transcription of the KKT table of docs/model.md §3 and the formulas of §2,
//! written here from the document, and an audit of one update of the law against it.
//!
//! Nothing here calls the law's residuals, thresholds or coefficients (nor `GmaLaw::kkt`,
//! which evaluates them): `f`, `ψ`, `Φ`, `k_η`, `k_ηη`, `B_η`, `B_τ` are written again below,
//! so a sign error in the law's thresholds is seen here even though every solve drives the
//! law's own residuals to zero. Only the update's public outputs are used.
//!
//! One file serves three test suites: `tests/kkt.rs` of `gma-law` (`mod transcription`),
//! the audit of `gma-hardcases` and the homogenizer's property test (both by `#[path]`), so the
//! document is transcribed once. It names only `gma_law` items.

// Each of the three suites uses its own part of the transcription.
#![allow(dead_code)]

use std::f64::consts::{FRAC_2_PI, PI};

use gma_law::{Effects, PairResponse, PairState, Params};

/// The tolerance of docs/model.md §3: 1e-10 of the scales `k_c L` (forces) and `k_c L²`
/// (energies); plastic increments are compared over `L`, damage as is.
pub const TOL: f64 = 1e-10;

/// docs/model.md §2–3 for one set of parameters and the two effects that change its formulas
/// when switched off (`Effects::TENSION_COMPRESSION`: the compression values everywhere;
/// `Effects::DUFFING`: `k_ηη = 0`).
#[derive(Debug, Clone, Copy)]
pub struct Model {
    /// The parameters.
    pub p: Params,
    duffing: bool,
    switch: bool,
}

impl Model {
    /// The model of the effect set `E` with the parameters `p`.
    pub fn new<E: Effects>(p: Params) -> Self {
        let flags = E::flags();
        Self { p, duffing: flags.duffing, switch: flags.tension_compression }
    }

    /// `H(u) = ½ + (1/π) arctan(u/α)`; zero (compression) without the switch.
    pub fn h(&self, u: f64) -> f64 {
        if self.switch { 0.5 + (u / self.p.alpha).atan() / PI } else { 0.0 }
    }

    /// Eqn. 21.
    pub fn k_eta(&self, u: f64) -> f64 {
        self.p.k_c + (self.p.k_t - self.p.k_c) * self.h(u)
    }

    /// Eqn. 22.
    pub fn k_eta_eta(&self, u: f64) -> f64 {
        if self.duffing { self.p.k_nn * self.k_eta(u) / (self.p.l * self.p.l) } else { 0.0 }
    }

    /// Eqn. 35.
    pub fn b_eta(&self, u: f64) -> f64 {
        self.p.b_c + (self.p.b_t - self.p.b_c) * self.h(u)
    }

    /// Eqn. 36.
    pub fn b_tau(&self, u: f64) -> f64 {
        self.p.b_tau0 * (self.p.alpha1 + (1.0 - self.p.alpha1) * self.h(u))
    }

    /// `f(u) = k_η u + k_ηη u³` with the coefficients frozen at `u`.
    pub fn f(&self, u: f64) -> f64 {
        self.k_eta(u) * u + self.k_eta_eta(u) * u.powi(3)
    }

    /// `ψ(u) = ½ k_η u² + ¼ k_ηη u⁴`.
    pub fn psi(&self, u: f64) -> f64 {
        0.5 * self.k_eta(u) * u * u + 0.25 * self.k_eta_eta(u) * u.powi(4)
    }

    /// `Φ = σ_t λ_t + σ_c λ_c + σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c`.
    pub fn phi_potential(&self, lt: f64, lc: f64) -> f64 {
        let p = &self.p;
        p.sigma_t * lt
            + p.sigma_c * lc
            + p.sigma_tt * lt * lt
            + p.sigma_cc * lc * lc
            + p.sigma_tc * lt * lc
    }

    /// The row `λ_c` (Eqn. 52).
    pub fn phi_c(&self, u_el: f64, one_minus_d: f64, lt: f64, lc: f64) -> f64 {
        let p = &self.p;
        -self.f(u_el) - one_minus_d * (p.sigma_c + 2.0 * p.sigma_cc * lc + p.sigma_tc * lt)
    }

    /// The row `λ_t` (Eqn. 51).
    pub fn phi_t(&self, u_el: f64, one_minus_d: f64, lt: f64, lc: f64) -> f64 {
        let p = &self.p;
        self.f(u_el) - one_minus_d * (p.sigma_t + 2.0 * p.sigma_tt * lt + p.sigma_tc * lc)
    }

    /// The row `D_η` (Eqn. 49), with `y = tan(πD_η/2)`.
    pub fn phi_d(&self, u_el: f64, one_minus_d: f64, y: f64, lt: f64, lc: f64) -> f64 {
        let b = self.b_eta(u_el);
        self.psi(u_el) + 2.0 * one_minus_d * self.phi_potential(lt, lc)
            - 0.5 * self.k_eta(u_el) * b * b * y * y
    }
}

/// `D_η` and `1 − D_η` from the stored `y = tan(πD_η/2)`.
pub fn d_eta(y: f64) -> (f64, f64) {
    let d = FRAC_2_PI * y.atan();
    (d, 1.0 - d)
}

/// Which variables grew over a step.
#[derive(Debug, Clone, Copy, Default)]
pub struct Grew {
    /// `λ_c`.
    pub lambda_c: bool,
    /// `λ_t`.
    pub lambda_t: bool,
    /// `D_η`.
    pub d_eta: bool,
    /// `D_τ`.
    pub d_tau: bool,
}

impl Grew {
    /// Nothing grew: an elastic step.
    pub fn none(&self) -> bool {
        !(self.lambda_c || self.lambda_t || self.d_eta || self.d_tau)
    }
}

/// `Err(message)` unless `ok`.
fn ensure(ok: bool, message: impl FnOnce() -> String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(message()) }
}

/// Checks one complementarity triple `φ ≤ 0, Δ ≥ 0, φ·Δ = 0` in its strong form: a variable
/// that moved has `φ = 0` (to the tolerance), one that did not has `φ ≤ 0`.
/// `at` describes the step, for the message (formatted only on a failure).
fn complementarity(
    what: &str,
    phi: f64,
    delta: f64,
    at: &dyn Fn() -> String,
) -> Result<(), String> {
    ensure(delta >= 0.0, || format!("{what}: Δ = {delta:e} < 0 at {}", at()))?;
    ensure(phi <= TOL, || format!("{what}: φ = {phi:e} > 0 at {}", at()))?;
    if delta > 0.0 {
        ensure(phi.abs() <= TOL, || {
            format!("{what}: moved by {delta:e} with φ = {phi:e} ≠ 0 at {}", at())
        })?;
    }
    ensure((phi * delta).abs() <= TOL, || format!("{what}: φ·Δ = {:e} at {}", phi * delta, at()))
}

/// Audits the update `old → new` at `(u_η, u_τ²)` with response `r` against the transcribed
/// table, and returns which variables grew; the error names the broken condition, its
/// numbers and the step.
///
/// # Errors
/// The first condition of the table (or of the response, Eqn. 20) that the update breaks.
pub fn audit<E: Effects>(
    m: &Model,
    old: &PairState,
    new: &PairState,
    r: &PairResponse,
    u_eta: f64,
    u_tau_sq: f64,
) -> Result<Grew, String> {
    audit_with::<E>(m, old, new, r, u_eta, u_tau_sq, u_tau_sq)
}

/// [`audit`] with the energy of the tangential spring `½(1 − D_τ)k_τ · elastic_sq`, the
/// squared *elastic* tangential displacement (`u_τ²` without slip; docs/model.md §11.5).
pub fn audit_with<E: Effects>(
    m: &Model,
    old: &PairState,
    new: &PairState,
    r: &PairResponse,
    u_eta: f64,
    u_tau_sq: f64,
    elastic_sq: f64,
) -> Result<Grew, String> {
    let p = &m.p;
    let (force, energy) = (p.k_c * p.l, p.k_c * p.l * p.l);
    let at = || format!("u_eta = {u_eta:e}, u_tau^2 = {u_tau_sq:e}, {old:?} -> {new:?}");
    let (lt, lc) = (new.lambda_t, new.lambda_c);
    let u_el = u_eta - (lt - lc);
    let y = new.tan_d_eta;
    let (d_new, a) = d_eta(y);
    let (d_old, _) = d_eta(old.tan_d_eta);
    ensure((new.one_minus_d_eta - a).abs() <= 1e-15, || format!("stored 1 − D_η at {}", at()))?;

    let delta_c = (lc - old.lambda_c) / p.l;
    let delta_t = (lt - old.lambda_t) / p.l;
    if E::PLASTICITY {
        complementarity("lambda_c", m.phi_c(u_el, a, lt, lc) / force, delta_c, &at)?;
        complementarity("lambda_t", m.phi_t(u_el, a, lt, lc) / force, delta_t, &at)?;
    } else {
        ensure((lt, lc) == (0.0, 0.0), || format!("plasticity is off at {}", at()))?;
    }
    let delta_d = d_new - d_old;
    if E::NORMAL_DAMAGE {
        // cos²(πD/2) φ_D: the equivalent threshold of §3 (same sign, same zero), bounded as
        // D → 1; cos²(πD/2) = 1/(1 + tan²(πD/2)).
        let weighted = m.phi_d(u_el, a, y, lt, lc) / (1.0 + y * y) / energy;
        complementarity("d_eta", weighted, delta_d, &at)?;
    } else {
        ensure(y == 0.0, || format!("normal damage is off at {}", at()))?;
    }
    // D_τ = max(D_τ,old, 1 − exp(−u_τ / B_τ(u_el))), stored as κ with D_τ = 1 − exp(−κ).
    let d_tau = |kappa: f64| -(-kappa).exp_m1();
    let (d_tau_old, d_tau_new) = (d_tau(old.kappa_tau), d_tau(new.kappa_tau));
    if E::TANGENTIAL_DAMAGE {
        let expected = d_tau_old.max(1.0 - (-u_tau_sq.sqrt() / m.b_tau(u_el)).exp());
        ensure((d_tau_new - expected).abs() <= TOL, || {
            format!("d_tau {d_tau_new} vs {expected} at {}", at())
        })?;
        let stored = new.one_minus_d_tau;
        ensure((stored - (-new.kappa_tau).exp()).abs() <= 1e-15 * stored, || {
            format!("1 − D_τ at {}", at())
        })?;
    } else {
        ensure(new.kappa_tau == 0.0, || format!("tangential damage is off at {}", at()))?;
    }

    // The response: N = (1 − D_η) f(u_el), (1 − D_τ) k_τ and U of Eqn. 20.
    let kt = (1.0 - d_tau_new) * p.k_tau;
    let u = a * m.psi(u_el) + 0.5 * kt * elastic_sq;
    ensure((r.u_el - u_el).abs() <= 1e-15 * p.l, || format!("u_el at {}", at()))?;
    // Relative to the larger of the scale and the value: two evaluations of a stiff Duffing
    // force (|N| of hundreds of k_c L) differ by round-off of |N|, not of k_c L.
    let n_expected = a * m.f(u_el);
    ensure((r.normal_force - n_expected).abs() <= 1e-12 * force.max(n_expected.abs()), || {
        format!("N = {:e}, (1 − D_η) f = {:e} at {}", r.normal_force, a * m.f(u_el), at())
    })?;
    ensure((r.tangential_stiffness - kt).abs() <= 1e-12 * p.k_tau, || {
        format!("k_tau at {}", at())
    })?;
    ensure((r.energy - u).abs() <= 1e-12 * energy.max(u.abs()), || {
        format!("U = {:e}, transcribed {u:e} at {}", r.energy, at())
    })?;

    Ok(Grew {
        lambda_c: delta_c > 0.0,
        lambda_t: delta_t > 0.0,
        d_eta: delta_d > 0.0,
        d_tau: d_tau_new > d_tau_old,
    })
}

/// What a sliding update did (docs/model.md §11), besides the normal variables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Slid {
    /// The normal variables and the damage.
    pub normal: Grew,
    /// The slip grew (`Δγ > 0`).
    pub slipped: bool,
    /// The slip increment points against the previous slip (`Δu_τᵖ · u_τᵖ_old < 0`).
    pub reversed: bool,
}

/// Audits one update of the sliding law (`gma_law::Sliding`) against §11 as written: the
/// normal table of §3 at the shifted displacement `u_η − tan ψ γ`, the tangential force
/// `T = (1 − D_τ)k_τ(u_τ − u_τᵖ)`, the Coulomb triple `f = |T| − (μ N_c + c) ≤ 0`,
/// `Δγ ≥ 0`, `f Δγ = 0`, the flow rule `Δu_τᵖ = Δγ T/|T|`, and the energy with the elastic
/// tangential displacement. `t_force` is the law's `T` for the step (its public output).
#[allow(clippy::too_many_arguments)]
pub fn audit_sliding<E: Effects>(
    m: &Model,
    old: &gma_law::SlidingState,
    new: &gma_law::SlidingState,
    r: &PairResponse,
    t_force: [f64; 2],
    u_eta: f64,
    u_tau_sq: f64,
    u_tau: [f64; 2],
) -> Result<Slid, String> {
    let p = &m.p;
    let force = p.k_c * p.l;
    let at = || format!("u_eta = {u_eta:e}, u_tau = {u_tau:?}, {old:?} -> {new:?}");
    let shifted = u_eta - p.psi * new.slip_length;
    let e = [u_tau[0] - new.slip[0], u_tau[1] - new.slip[1]];
    let elastic_sq = e[0] * e[0] + e[1] * e[1];
    let normal = audit_with::<E>(m, &old.pair, &new.pair, r, shifted, u_tau_sq, elastic_sq)?;
    // T = (1 − D_τ) k_τ (u_τ − u_τᵖ), with D_τ from κ.
    let kt = (-new.pair.kappa_tau).exp() * p.k_tau;
    let t = [kt * e[0], kt * e[1]];
    for a in 0..2 {
        ensure((t_force[a] - t[a]).abs() <= 1e-12 * force.max(t[a].abs()), || {
            format!("T_{a} = {:e}, transcribed {:e} at {}", t_force[a], t[a], at())
        })?;
    }
    let norm = t[0].hypot(t[1]);
    let u_el = shifted - new.pair.lambda_t + new.pair.lambda_c;
    let (d, _) = d_eta(new.pair.tan_d_eta);
    let n = (1.0 - d) * m.f(u_el);
    let bound = p.mu * (-n).max(0.0) + p.c_tau;
    // The bound relative to the larger of k_c L and itself, as the forces above.
    let scale = force.max(bound);
    let dgamma = (new.slip_length - old.slip_length) / p.l;
    complementarity("slip", (norm - bound) / scale, dgamma, &at)?;
    let ds = [new.slip[0] - old.slip[0], new.slip[1] - old.slip[1]];
    if dgamma > 0.0 && norm > TOL * force {
        let g = new.slip_length - old.slip_length;
        let off = (ds[0] - g * t[0] / norm).hypot(ds[1] - g * t[1] / norm) / p.l;
        ensure(off <= TOL, || format!("slip not along T by {off:e} at {}", at()))?;
    } else if dgamma > 0.0 {
        // T = 0 (a bound of zero): any direction is along T; the length must be Δγ.
        let off = (ds[0].hypot(ds[1]) - (new.slip_length - old.slip_length)).abs() / p.l;
        ensure(off <= TOL, || format!("slip length off by {off:e} at {}", at()))?;
    } else {
        ensure(ds == [0.0; 2], || format!("slip moved without Δγ at {}", at()))?;
    }
    let reversed = dgamma > 0.0 && ds[0] * old.slip[0] + ds[1] * old.slip[1] < 0.0;
    Ok(Slid { normal, slipped: dgamma > 0.0, reversed })
}
