//! The invariant checker of gma's hard-case suite: runs a history through the grain-pair law
//! or the homogenizer and checks, at every step and every direction, what must always hold.
//!
//! The invariants (`docs/model.md` §2–3) are: every state and response is finite; every KKT
//! residual ([`GmaLaw::kkt`]) is at most [`KKT_LIMIT`] in non-dimensional form; the update
//! satisfies the KKT table and the response formulas as [`transcription`] writes them out
//! independently of the law (`GmaLaw::kkt` evaluates the law's own residuals, so it shows that
//! the solves converged, not that the residuals are the document's); damage and
//! plastic variables never decrease; `0 ≤ D < 1` for both damages, with the stored `1 − D`
//! positive and equal to its cancellation-free definition (`(2/π) atan2(1, y)` for normal
//! damage, `exp(−κ)` for tangential damage) and consistent with `D`; the normal force has the
//! sign of `u_el` (the secant stiffness is never negative); the energy is non-negative; and
//! the response of the new state equals the one the update returned. A broken invariant comes
//! back as a [`Violation`] naming the step, the direction, the invariant, the numbers and both
//! states, so that a failing case says exactly what failed.
//!
//! [`LawAudit`] drives one direction through a path of pair displacements, [`PointAudit`]
//! drives every direction of a grid through a path of strains (and can replay a
//! [`gma_solver::History`] step by step), and [`iterations_needed`] measures the work of one
//! update as the smallest iteration cap under which it converges. [`PointAudit`] is written
//! once over the dimension ([`Grid`]): the plane's [`OrientationGrid`] and the sphere's
//! [`gma_homogenizer::SolidGrid`] (`docs/model.md` §10, beyond the paper), whose histories
//! ([`gma_solver::MaterialPoint`]'s and [`gma_solver::SolidPoint`]'s) it replays alike. This
//! crate tests; it is not used by the simulator.
#![deny(missing_docs)]

use std::f64::consts::FRAC_2_PI;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

use gma_homogenizer::{
    Direction, Grid, Homogenized, Homogenizer, OrientationGrid, StepError, Tensor, TensorOf,
};
use gma_kinematics::{Sym2, Sym3, UnitDirection, UnitVector};
use gma_law::{
    DEFAULT_MAX_ITERATIONS, Effects, GmaLaw, KktReport, LawError, PairLaw, PairResponse, PairState,
};
use gma_solver::{History, HistoryPoint, SolidHistoryPoint};

/// The independent transcription of the KKT table of `docs/model.md` §3 (and of the formulas
/// of §2) and its audit of one update: the file `crates/gma-law/tests/transcription/mod.rs`,
/// shared with the law's `tests/kkt.rs` so that the document is transcribed once. It calls
/// none of the law's residuals, thresholds or coefficients.
#[path = "../../gma-law/tests/transcription/mod.rs"]
pub mod transcription;

/// The largest non-dimensional KKT residual accepted (`docs/model.md` §3).
pub const KKT_LIMIT: f64 = 1e-10;

/// A direction of a grid as a violation names it: its angle in the plane, its unit vector in
/// space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum At {
    /// The angle θ of a direction of the plane, in degrees.
    Theta(f64),
    /// The unit vector `n` of a direction of space.
    Vector([f64; 3]),
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Theta(theta) => write!(f, "θ = {theta:.6}°"),
            At::Vector([a, b, c]) => write!(f, "n = ({a:.6}, {b:.6}, {c:.6})"),
        }
    }
}

/// A direction type that can say where it points, for [`Site`].
pub trait Located: Direction {
    /// Where the direction points.
    fn at(&self) -> At;
}

impl Located for UnitDirection {
    fn at(&self) -> At {
        At::Theta(self.theta.to_degrees())
    }
}

impl Located for UnitVector {
    fn at(&self) -> At {
        At::Vector(self.vector())
    }
}

/// Where a check was made: the step (1-based) and, for a grid, the direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// The step number along the path (1-based).
    pub step: usize,
    /// The index of the computed node and where it points, for a grid.
    pub direction: Option<(usize, At)>,
}

impl fmt::Display for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.direction {
            Some((i, at)) => write!(f, "step {}, direction {i} ({at})", self.step),
            None => write!(f, "step {}", self.step),
        }
    }
}

/// The invariant that a [`Violation`] broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Invariant {
    /// A state variable, a response or a KKT residual is NaN or infinite.
    Finite,
    /// A KKT residual above [`KKT_LIMIT`].
    Kkt,
    /// A condition of the KKT table or of the response as [`transcription`] writes them out.
    Transcription,
    /// A damage or plastic variable decreased.
    Irreversible,
    /// A damage outside `[0, 1)`, or `1 − D ≤ 0`.
    DamageRange,
    /// The stored `1 − D` differs from its definition or from `1 − D` computed from `D`.
    OneMinusD,
    /// A negative secant stiffness (force against `u_el`), a negative tangential stiffness or
    /// a negative energy.
    Sign,
    /// The response recomputed from the new state differs from the one the update returned.
    Response,
}

impl fmt::Display for Invariant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Invariant::Finite => "non-finite value",
            Invariant::Kkt => "KKT residual above 1e-10",
            Invariant::Transcription => "the independent transcription of the KKT table fails",
            Invariant::Irreversible => "an internal variable decreased",
            Invariant::DamageRange => "damage outside [0, 1)",
            Invariant::OneMinusD => "1 - D inaccurate",
            Invariant::Sign => "negative stiffness or energy",
            Invariant::Response => "response not reproducible from the state",
        };
        f.write_str(s)
    }
}

/// A broken per-direction invariant, with the step's input and both states.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{site}: {invariant}: {detail}; u_eta = {u_eta:e} m, u_tau^2 = {u_tau_sq:e} m^2, \
     old state {old:?}, new state {new:?}"
)]
pub struct DirectionViolation {
    /// Where.
    pub site: Site,
    /// Which invariant.
    pub invariant: Invariant,
    /// The numbers that broke it.
    pub detail: String,
    /// The converged state before the step.
    pub old: PairState,
    /// The state after the step.
    pub new: PairState,
    /// The normal displacement of the step (m).
    pub u_eta: f64,
    /// The squared tangential displacement of the step (m²).
    pub u_tau_sq: f64,
}

/// A broken invariant or a failed step, with everything needed to reproduce it (boxed where
/// large, so that the `Ok` path stays cheap).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Violation {
    /// A per-direction invariant.
    #[error("{0}")]
    Direction(Box<DirectionViolation>),
    /// A homogenised stress or energy that is not finite, or a negative energy.
    #[error("step {step} at G = {strain:?}: {detail}")]
    Homogenized {
        /// The step number.
        step: usize,
        /// The strain of the step, its independent components in the order of
        /// [`Tensor::components`] (`(11, 22, 12)` or `(11, 22, 33, 12, 13, 23)`).
        strain: Vec<f64>,
        /// What is wrong.
        detail: String,
    },
    /// A replayed history does not reproduce the recorded stress.
    #[error("replay of step {step} at G = {strain:?}: {detail}")]
    Replay {
        /// The step number.
        step: usize,
        /// The strain of the step, its independent components in the order of
        /// [`Tensor::components`] (`(11, 22, 12)` or `(11, 22, 33, 12, 13, 23)`).
        strain: Vec<f64>,
        /// What differs.
        detail: String,
    },
    /// The law failed on one direction.
    #[error("step {step}: the law failed: {source}")]
    LawFailed {
        /// The step number.
        step: usize,
        /// The law's error.
        source: Box<LawError>,
    },
    /// The homogenizer failed.
    #[error("step {step} at G = {strain:?}: the step failed: {source}")]
    StepFailed {
        /// The step number.
        step: usize,
        /// The strain of the step, its independent components in the order of
        /// [`Tensor::components`] (`(11, 22, 12)` or `(11, 22, 33, 12, 13, 23)`).
        strain: Vec<f64>,
        /// The homogenizer's error.
        source: Box<StepError<LawError>>,
    },
}

/// What an audit has checked so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Steps taken.
    pub steps: usize,
    /// Direction-steps checked.
    pub checks: usize,
    /// The largest KKT residual seen (non-dimensional).
    pub worst_kkt: f64,
}

impl Stats {
    fn record(&mut self, kkt: f64) {
        self.checks += 1;
        self.worst_kkt = self.worst_kkt.max(kkt);
    }

    /// Adds another audit's counts.
    pub fn merge(&mut self, other: &Stats) {
        self.steps += other.steps;
        self.checks += other.checks;
        self.worst_kkt = self.worst_kkt.max(other.worst_kkt);
    }
}

/// The largest KKT residual over every check of this process, as `f64` bits (non-negative
/// floats order like their bits).
static SUITE_WORST_KKT: AtomicU64 = AtomicU64::new(0);
/// Direction-steps checked by this process.
static SUITE_CHECKS: AtomicU64 = AtomicU64::new(0);

/// The largest KKT residual over every check made so far by this process, and the number of
/// direction-steps checked.
pub fn suite_totals() -> (f64, u64) {
    (f64::from_bits(SUITE_WORST_KKT.load(Ordering::Relaxed)), SUITE_CHECKS.load(Ordering::Relaxed))
}

fn record_suite(stats: &Stats) {
    SUITE_WORST_KKT.fetch_max(stats.worst_kkt.to_bits(), Ordering::Relaxed);
    SUITE_CHECKS.fetch_add(stats.checks as u64, Ordering::Relaxed);
}

/// Prints one line about a case to stderr (visible with `--nocapture`) and adds its counts to
/// the process totals of [`suite_totals`].
pub fn log_case(case: &str, stats: &Stats, extra: &str) {
    record_suite(stats);
    eprintln!(
        "[hardcase] {case}: {} steps, {} direction-steps, worst KKT {:.3e}{}{extra}",
        stats.steps,
        stats.checks,
        stats.worst_kkt,
        if extra.is_empty() { "" } else { "; " }
    );
}

/// `|a − b|` over the larger magnitude (0 when both are 0).
pub fn rel(a: f64, b: f64) -> f64 {
    let scale = a.abs().max(b.abs());
    if scale == 0.0 { 0.0 } else { (a - b).abs() / scale }
}

/// Checks one update of one direction from `old` to `new` at `(u_η, u_τ²)` with the
/// `response` the update returned; returns the worst KKT residual.
///
/// # Errors
/// The first broken invariant, as a [`Violation::Direction`] (never another variant).
pub fn check_direction<E: Effects>(
    law: &GmaLaw<E>,
    site: Site,
    old: &PairState,
    new: &PairState,
    u_eta: f64,
    u_tau_sq: f64,
    response: &PairResponse,
) -> Result<f64, Violation> {
    let fail = |invariant: Invariant, detail: String| {
        Violation::Direction(Box::new(DirectionViolation {
            site,
            invariant,
            detail,
            old: *old,
            new: *new,
            u_eta,
            u_tau_sq,
        }))
    };
    if !new.is_finite() {
        return Err(fail(Invariant::Finite, "the new state".into()));
    }
    let r = response;
    for (name, v) in [
        ("normal_force", r.normal_force),
        ("tangential_stiffness", r.tangential_stiffness),
        ("energy", r.energy),
        ("u_el", r.u_el),
    ] {
        if !v.is_finite() {
            return Err(fail(Invariant::Finite, format!("response {name} = {v}")));
        }
    }

    let kkt = law.kkt(old, new, u_eta, u_tau_sq);
    let worst = kkt_worst_checked(&kkt).map_err(|d| fail(Invariant::Finite, d))?;
    if worst > KKT_LIMIT {
        return Err(fail(Invariant::Kkt, format!("worst {worst:e}, report {kkt:?}")));
    }

    for (name, o, n) in [
        ("tan_d_eta", old.tan_d_eta, new.tan_d_eta),
        ("kappa_tau", old.kappa_tau, new.kappa_tau),
        ("lambda_t", old.lambda_t, new.lambda_t),
        ("lambda_c", old.lambda_c, new.lambda_c),
        ("d_eta", old.d_eta(), new.d_eta()),
        ("d_tau", old.d_tau(), new.d_tau()),
        // 1 − D may only fall.
        ("-(1 - d_eta)", -old.one_minus_d_eta, -new.one_minus_d_eta),
        ("-(1 - d_tau)", -old.one_minus_d_tau, -new.one_minus_d_tau),
    ] {
        if n < o {
            return Err(fail(Invariant::Irreversible, format!("{name}: {o:e} -> {n:e}")));
        }
    }

    for (name, d, one_minus) in
        [("d_eta", new.d_eta(), new.one_minus_d_eta), ("d_tau", new.d_tau(), new.one_minus_d_tau)]
    {
        // D < 1 as a float wherever 1 − D is representable next to 1; below ε/2 the float D
        // rounds to 1 and the stored 1 − D is what carries the information.
        let d_ok = (0.0..1.0).contains(&d) || (d == 1.0 && one_minus < f64::EPSILON);
        if !d_ok || one_minus <= 0.0 || one_minus > 1.0 {
            return Err(fail(
                Invariant::DamageRange,
                format!("{name} = {d:e}, 1 - D = {one_minus:e}"),
            ));
        }
        // D and 1 − D are both in [0, 1], so their sum is 1 up to one rounding of each.
        if (d + one_minus - 1.0).abs() > 2.0 * f64::EPSILON {
            return Err(fail(
                Invariant::OneMinusD,
                format!("{name}: D + (1 - D) - 1 = {:e}", d + one_minus - 1.0),
            ));
        }
    }
    if new.tan_d_eta < 0.0 || new.kappa_tau < 0.0 || new.lambda_t < 0.0 || new.lambda_c < 0.0 {
        return Err(fail(Invariant::DamageRange, "a negative internal variable".into()));
    }
    // The stored 1 − D against its cancellation-free definition, to a few ulps (relative, so
    // that the digits near D = 1 are checked too).
    let exact_eta = FRAC_2_PI * 1f64.atan2(new.tan_d_eta);
    if rel(new.one_minus_d_eta, exact_eta) > 4.0 * f64::EPSILON {
        return Err(fail(
            Invariant::OneMinusD,
            format!("1 - d_eta = {:e}, (2/pi) atan2(1, y) = {exact_eta:e}", new.one_minus_d_eta),
        ));
    }
    let exact_tau = (-new.kappa_tau).exp();
    if rel(new.one_minus_d_tau, exact_tau) > 4.0 * f64::EPSILON {
        return Err(fail(
            Invariant::OneMinusD,
            format!("1 - d_tau = {:e}, exp(-kappa) = {exact_tau:e}", new.one_minus_d_tau),
        ));
    }

    // f is strictly increasing with f(0) = 0 and 1 − D > 0: N has the sign of u_el.
    if r.normal_force * r.u_el < 0.0 || r.tangential_stiffness < 0.0 || r.energy < 0.0 {
        return Err(fail(
            Invariant::Sign,
            format!(
                "N = {:e} at u_el = {:e}, (1 - D_tau) k_tau = {:e}, U = {:e}",
                r.normal_force, r.u_el, r.tangential_stiffness, r.energy
            ),
        ));
    }
    let again = law.response(new, u_eta, u_tau_sq);
    // To round-off: the update may evaluate the same expressions in another order.
    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale.max(a.abs());
    let force_scale = law.params().k_c * law.params().l;
    if !(close(again.normal_force, r.normal_force, 1e-300)
        && close(again.u_el, r.u_el, 1e-4 * law.params().l)
        && close(again.energy, r.energy, 1e-300)
        && close(again.tangential_stiffness, r.tangential_stiffness, 1e-300))
    {
        return Err(fail(
            Invariant::Response,
            format!("update gave {r:?}, response() gives {again:?} (force scale {force_scale:e})"),
        ));
    }
    // Last, the KKT table and the response against the document's own formulas.
    let model = transcription::Model::new::<E>(*law.params());
    transcription::audit::<E>(&model, old, new, response, u_eta, u_tau_sq)
        .map_err(|detail| fail(Invariant::Transcription, detail))?;
    Ok(worst)
}

/// The worst violation of a report, refusing NaN residuals (which `f64::max` would hide).
fn kkt_worst_checked(kkt: &KktReport) -> Result<f64, String> {
    for (name, t) in [
        ("lambda_c", kkt.lambda_c),
        ("lambda_t", kkt.lambda_t),
        ("d_eta", kkt.d_eta),
        ("d_tau", kkt.d_tau),
    ] {
        if let Some(t) = t
            && !(t.phi.is_finite() && t.delta.is_finite())
        {
            return Err(format!("KKT triple {name} = {t:?}"));
        }
    }
    Ok(kkt.worst())
}

/// The smallest iteration cap (per scalar solve) under which the update converges, in
/// `1..=DEFAULT_MAX_ITERATIONS`, or `None` if it does not converge even then. This is the
/// largest number of Newton/bisection iterations any scalar solve of the update needs, a
/// measure of work that does not depend on the machine.
pub fn iterations_needed<E: Effects>(
    law: &GmaLaw<E>,
    old: &PairState,
    u_eta: f64,
    u_tau_sq: f64,
) -> Option<usize> {
    let ok = |cap: usize| law.clone().with_max_iterations(cap).update(old, u_eta, u_tau_sq).is_ok();
    if !ok(DEFAULT_MAX_ITERATIONS) {
        return None;
    }
    // Success is monotone in the cap: a cap only truncates a deterministic iteration.
    let (mut lo, mut hi) = (0, DEFAULT_MAX_ITERATIONS);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if ok(mid) { hi = mid } else { lo = mid }
    }
    Some(hi)
}

/// One direction driven through a path of pair displacements, checked at every step.
#[derive(Debug, Clone)]
pub struct LawAudit<'a, E: Effects> {
    law: &'a GmaLaw<E>,
    state: PairState,
    stats: Stats,
    /// Largest [`iterations_needed`] over the steps, when counting.
    count_iterations: bool,
    iterations: Vec<usize>,
}

impl<'a, E: Effects> LawAudit<'a, E> {
    /// An audit from the virgin state.
    pub fn new(law: &'a GmaLaw<E>) -> Self {
        Self::from_state(law, PairState::VIRGIN)
    }

    /// An audit from a given converged state.
    pub fn from_state(law: &'a GmaLaw<E>, state: PairState) -> Self {
        Self {
            law,
            state,
            stats: Stats::default(),
            count_iterations: false,
            iterations: Vec::new(),
        }
    }

    /// The same audit, also recording [`iterations_needed`] of every step.
    pub fn counting_iterations(mut self) -> Self {
        self.count_iterations = true;
        self
    }

    /// One checked step to `(u_η, u_τ²)`.
    ///
    /// # Errors
    /// A failed update or a broken invariant.
    pub fn step(&mut self, u_eta: f64, u_tau_sq: f64) -> Result<PairResponse, Violation> {
        self.stats.steps += 1;
        let step = self.stats.steps;
        let old = self.state;
        let (new, r) = self
            .law
            .update(&old, u_eta, u_tau_sq)
            .map_err(|source| Violation::LawFailed { step, source: Box::new(source) })?;
        let site = Site { step, direction: None };
        let kkt = check_direction(self.law, site, &old, &new, u_eta, u_tau_sq, &r)?;
        self.stats.record(kkt);
        if self.count_iterations {
            let n = iterations_needed(self.law, &old, u_eta, u_tau_sq)
                .expect("the update just converged with the default cap");
            self.iterations.push(n);
        }
        self.state = new;
        Ok(r)
    }

    /// Checked steps along a path; returns the state and response after each step.
    ///
    /// # Errors
    /// As [`LawAudit::step`].
    pub fn run(
        &mut self,
        path: &[(f64, f64)],
    ) -> Result<Vec<(PairState, PairResponse)>, Violation> {
        path.iter().map(|&(u, t)| self.step(u, t).map(|r| (self.state, r))).collect()
    }

    /// The current converged state.
    pub fn state(&self) -> &PairState {
        &self.state
    }

    /// What was checked.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// [`iterations_needed`] of every step, if counting.
    pub fn iterations(&self) -> &[usize] {
        &self.iterations
    }
}

/// A recorded point of a history that [`PointAudit::replay`] re-runs: the strain of the step
/// and the stress and energy density the point recorded for it.
pub trait Recorded {
    /// The tensor of the dimension.
    type Tensor;
    /// The strain of the step.
    fn strain(&self) -> Self::Tensor;
    /// The recorded homogenised stress.
    fn stress(&self) -> Self::Tensor;
    /// The recorded elastic energy density.
    fn elastic_energy(&self) -> f64;
}

/// The recorded points of the plane and of space, whose fields have the same names.
macro_rules! recorded {
    ($($point:ty => $tensor:ty),*) => {$(
        impl Recorded for $point {
            type Tensor = $tensor;
            fn strain(&self) -> $tensor {
                self.strain
            }
            fn stress(&self) -> $tensor {
                self.stress
            }
            fn elastic_energy(&self) -> f64 {
                self.elastic_energy
            }
        }
    )*};
}

recorded!(HistoryPoint => Sym2, SolidHistoryPoint => Sym3);

/// The independent components of a strain, for a [`Violation`].
fn components<T: Tensor>(g: &T) -> Vec<f64> {
    g.components().as_ref().to_vec()
}

/// Every direction of a grid driven through a path of strains, checked at every step: in the
/// plane ([`OrientationGrid`], the default) or in space ([`gma_homogenizer::SolidGrid`]).
#[derive(Debug)]
pub struct PointAudit<'a, E: Effects, G: Grid = OrientationGrid> {
    homogenizer: Homogenizer<'a, GmaLaw<E>, G>,
    states: Vec<PairState>,
    trial: Vec<PairState>,
    strain: TensorOf<G>,
    stats: Stats,
}

impl<'a, E: Effects, G: Grid> PointAudit<'a, E, G>
where
    G::Direction: Located,
{
    /// An audit of a virgin material on the homogenizer's grid.
    pub fn new(homogenizer: Homogenizer<'a, GmaLaw<E>, G>) -> Self {
        Self::from_states(homogenizer, homogenizer.virgin_states(), TensorOf::<G>::default())
    }

    /// An audit from converged `states` (one per computed node) at the strain `strain`.
    ///
    /// # Panics
    /// If `states` does not have one entry per computed node.
    #[track_caller]
    pub fn from_states(
        homogenizer: Homogenizer<'a, GmaLaw<E>, G>,
        states: Vec<PairState>,
        strain: TensorOf<G>,
    ) -> Self {
        assert_eq!(states.len(), homogenizer.grid().len(), "one state per computed node");
        Self { homogenizer, trial: states.clone(), states, strain, stats: Stats::default() }
    }

    /// One checked step of every direction to the strain `g`.
    ///
    /// # Errors
    /// A failed step, a broken per-direction invariant or a non-finite stress.
    pub fn step_to(&mut self, g: &TensorOf<G>) -> Result<Homogenized<TensorOf<G>>, Violation> {
        self.stats.steps += 1;
        let step = self.stats.steps;
        let h = self.homogenizer.step(g, &self.states, &mut self.trial).map_err(|source| {
            Violation::StepFailed { step, strain: components(g), source: Box::new(source) }
        })?;
        let law = self.homogenizer.law();
        let grid = self.homogenizer.grid();
        let l = law.pair_length();
        for (i, ((node, old), new)) in
            grid.nodes().iter().zip(&self.states).zip(&self.trial).enumerate()
        {
            let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
            let r = law.response(new, u_eta, u_tau_sq);
            let site = Site { step, direction: Some((i, node.direction.at())) };
            let kkt = check_direction(law, site, old, new, u_eta, u_tau_sq, &r)?;
            self.stats.record(kkt);
        }
        let bad = |detail: String| Violation::Homogenized { step, strain: components(g), detail };
        if !h.stress.finite() || !h.energy.is_finite() {
            return Err(bad(format!("stress {:?}, energy {}", h.stress, h.energy)));
        }
        if h.energy < 0.0 {
            return Err(bad(format!("negative energy density {}", h.energy)));
        }
        // The components a reduction cancels exactly (S12 on a quadrant grid, the shear
        // stresses on an octant grid) are exactly zero.
        if grid.symmetrize(h) != h {
            return Err(bad(format!("stress {:?} not symmetric under the reduction", h.stress)));
        }
        std::mem::swap(&mut self.states, &mut self.trial);
        self.strain = *g;
        Ok(h)
    }

    /// Checked steps through every strain of `path`; returns the stress after each.
    ///
    /// # Errors
    /// As [`PointAudit::step_to`].
    pub fn path(
        &mut self,
        path: &[TensorOf<G>],
    ) -> Result<Vec<Homogenized<TensorOf<G>>>, Violation> {
        path.iter().map(|g| self.step_to(g)).collect()
    }

    /// Replays a history recorded by a material point on the same grid and law (a
    /// [`gma_solver::MaterialPoint`] in the plane, a [`gma_solver::SolidPoint`] in space),
    /// checking every direction of every recorded step and that the replayed stress and
    /// energy equal the recorded ones bit for bit (the point commits exactly the states a
    /// step from the last converged state gives, so a replay must reproduce them).
    ///
    /// # Errors
    /// As [`PointAudit::step_to`], or [`Violation::Replay`] for a mismatch.
    pub fn replay<P: Recorded<Tensor = TensorOf<G>>>(
        &mut self,
        history: &History<P, G::Direction>,
    ) -> Result<(), Violation> {
        self.replay_observed(history, |_, _| {})
    }

    /// [`PointAudit::replay`], calling `observer` with the audit and the old states after
    /// every replayed step (the new states are [`PointAudit::states`]).
    ///
    /// # Errors
    /// As [`PointAudit::replay`].
    pub fn replay_observed<P: Recorded<Tensor = TensorOf<G>>>(
        &mut self,
        history: &History<P, G::Direction>,
        mut observer: impl FnMut(&Self, &[PairState]),
    ) -> Result<(), Violation> {
        for p in &history.points[1..] {
            let h = self.step_to(&p.strain())?;
            observer(self, &self.trial);
            if h.stress != p.stress() || h.energy != p.elastic_energy() {
                return Err(Violation::Replay {
                    step: self.stats.steps,
                    strain: components(&p.strain()),
                    detail: format!(
                        "replayed S = {:?}, U = {:e}; recorded S = {:?}, U = {:e}",
                        h.stress,
                        h.energy,
                        p.stress(),
                        p.elastic_energy()
                    ),
                });
            }
        }
        Ok(())
    }

    /// The converged state of every computed direction.
    pub fn states(&self) -> &[PairState] {
        &self.states
    }

    /// The strain of the last converged step.
    pub fn strain(&self) -> &TensorOf<G> {
        &self.strain
    }

    /// The homogenizer.
    pub fn homogenizer(&self) -> &Homogenizer<'a, GmaLaw<E>, G> {
        &self.homogenizer
    }

    /// What was checked.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The total and the largest [`iterations_needed`] over the directions of a step from the
    /// current converged states to `g`, without taking the step.
    pub fn iterations_to(&self, g: &TensorOf<G>) -> (usize, usize) {
        let law = self.homogenizer.law();
        let l = law.pair_length();
        let mut total = 0;
        let mut max = 0;
        for (node, old) in self.homogenizer.grid().nodes().iter().zip(&self.states) {
            let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
            let n = iterations_needed(law, old, u_eta, u_tau_sq).unwrap_or(usize::MAX);
            total += n;
            max = max.max(n);
        }
        (total, max)
    }
}

impl<E: Effects> PointAudit<'_, E> {
    /// One checked step to the oedometric state of vertical strain `g` (`G22 = −g`).
    ///
    /// # Errors
    /// As [`PointAudit::step_to`].
    pub fn vertical(&mut self, g: f64) -> Result<Homogenized, Violation> {
        self.step_to(&Sym2::new(0.0, -g, 0.0))
    }

    /// Checked steps through every vertical strain of `path`; returns the stress after each.
    ///
    /// # Errors
    /// As [`PointAudit::step_to`].
    pub fn vertical_path(&mut self, path: &[f64]) -> Result<Vec<Homogenized>, Violation> {
        path.iter().map(|&g| self.vertical(g)).collect()
    }
}

/// `n + 1` equally spaced values from `a` to `b` (both included).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| if i == n { b } else { a + (b - a) * i as f64 / n as f64 }).collect()
}

/// A list of numbers in scientific notation with three significant digits, for messages.
pub fn sci(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:.2e}")).collect();
    format!("[{}]", items.join(", "))
}
