//! The damage-elasto-plastic grain-pair law [`GmaLaw`] and its per-direction update
//! (paper Eqns. 16–23, 31–57; docs/model.md §2–3).
//!
//! # The update
//! Given the last converged state and the new pair displacements `(u_η, u_τ²)`, the update
//! finds the new `D_η`, `λ_t`, `λ_c`, `D_τ` satisfying the four rows of the KKT table
//! ([`crate::residuals`]) against the converged state:
//!
//! 1. *The trial state* — the converged variables at the new displacement — says which
//!    thresholds are exceeded; if none is, the step is elastic.
//! 2. *Damage and plasticity together.* If damage grows already at the trial state, damage
//!    and the plastic variable the trial state activates are solved at once by the coupled
//!    Newton iteration ([`crate::coupled`]).
//! 3. *Otherwise, or if that iteration gives up*, plasticity is solved at the old damage
//!    ([`crate::plastic`]); if the damage threshold is then exceeded, damage is solved with
//!    plasticity re-solved at each damage ([`crate::damage`]).
//! 4. *Tangential damage* has the closed form `κ = max(κ_old, u_τ / B_τ(u_el))`,
//!    `1 − D_τ = exp(−κ)`, and does not feed back into the normal problem.
//!
//! `k_η(u_el)`, `k_ηη`, `B_η`, `B_τ` are frozen coefficients in the force and the energy (as
//! the paper's Eqns. 27–30 and 47 use them) but the residuals are functions of `u_el` through
//! them, so the Newton derivatives include their variation ([`crate::coefficients`]).

use std::marker::PhantomData;

use crate::coefficients::{Frozen, SwitchTable, madd};
use crate::isa::{self, KernelPath, PairResult, kernel_path};
use crate::plastic::PlasticBranch;
use crate::residuals::{NormalPoint, PlasticThresholds, tangential_damage_history};
use crate::roots::{Root, RootFailure, Settings, decreasing_root, decreasing_root_from};
use crate::step::{Step, TOL};
use crate::{Effects, Full, LawError, PairLaw, PairResponse, PairState, Params};

/// A residual that cannot be reduced further (its bracket is two adjacent floats) is
/// accepted up to this fraction of its scale: the 1e-10 of docs/model.md §3.
const ACCEPT: f64 = 1e-10;
/// The default iteration cap of one scalar solve.
pub const DEFAULT_MAX_ITERATIONS: usize = 100;

/// The grain-pair law with the effects `E` (all of them by default).
#[derive(Debug, Clone)]
pub struct GmaLaw<E: Effects = Full> {
    /// The validated parameters.
    pub(crate) p: Params,
    /// `k_nn / L²`, or zero without Duffing stiffening.
    pub(crate) knn_over_l2: f64,
    /// `1/α` (m⁻¹).
    pub(crate) inv_alpha: f64,
    /// `k_c L`, the scale of forces.
    pub(crate) force_scale: f64,
    /// `k_c L²`, the scale of energies.
    pub(crate) energy_scale: f64,
    /// The iteration cap of one scalar solve.
    pub(crate) max_iterations: usize,
    /// The compiled copy of the update this law runs (docs/performance.md).
    path: KernelPath,
    effects: PhantomData<E>,
}

impl<E: Effects> GmaLaw<E> {
    /// The law with validated parameters.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] from [`Params::validate`].
    pub fn new(p: Params) -> Result<Self, LawError> {
        p.validate()?;
        // Built here, once per process, rather than inside the first update.
        SwitchTable::get();
        Ok(Self {
            p,
            knn_over_l2: if E::DUFFING { p.k_nn / (p.l * p.l) } else { 0.0 },
            inv_alpha: 1.0 / p.alpha,
            force_scale: p.k_c * p.l,
            energy_scale: p.k_c * p.l * p.l,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            path: kernel_path(),
            effects: PhantomData,
        })
    }

    /// The same law with another iteration cap per scalar solve (at least 1). A small cap is
    /// how the failure path of the solvers is tested.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations.max(1);
        self
    }

    /// The same law running the compiled copy `path` of the update, or the portable one if
    /// this processor cannot run `path` ([`KernelPath::is_available`]). A law takes
    /// [`crate::kernel_path`] when it is built; this fixes the copy for one law whatever the
    /// environment (the tests run both side by side, the bit digests the portable one).
    pub fn with_kernel_path(mut self, path: KernelPath) -> Self {
        self.path = if path.is_available() { path } else { KernelPath::Portable };
        self
    }

    /// The compiled copy of the update this law runs.
    pub fn kernel_path(&self) -> KernelPath {
        self.path
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }

    fn settings(&self, scale: f64) -> Settings {
        Settings { tol: TOL * scale, accept: ACCEPT * scale, max_iterations: self.max_iterations }
    }

    fn not_converged(
        &self,
        variable: &'static str,
        fail: RootFailure,
        scale: f64,
        step: &Step,
    ) -> LawError {
        LawError::KktNotConverged {
            variable,
            reason: fail.reason,
            iterations: fail.iterations,
            residual: fail.residual / scale,
            u_eta: step.u_eta,
            u_tau: step.u_tau_sq.sqrt(),
            state: *step.old,
        }
    }

    /// Runs the bracketed Newton iteration from 0, where the residual and its derivative
    /// are `start`, and turns a failure into a [`LawError`].
    pub(crate) fn root_from<F>(
        &self,
        g: F,
        start: (f64, f64),
        hi: f64,
        scale: f64,
        variable: &'static str,
        step: &Step,
    ) -> Result<Root, LawError>
    where
        F: FnMut(f64) -> Result<(f64, f64), LawError>,
    {
        decreasing_root_from(g, 0.0, start, hi, self.settings(scale))?
            .map_err(|fail| self.not_converged(variable, fail, scale, step))
    }

    /// Runs the bracketed iteration from `lo`, where the residual is `g_lo > 0`, and turns a
    /// failure into a [`LawError`].
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn root<F>(
        &self,
        g: F,
        lo: f64,
        g_lo: f64,
        hi: f64,
        scale: f64,
        variable: &'static str,
        step: &Step,
    ) -> Result<Root, LawError>
    where
        F: FnMut(f64) -> Result<(f64, f64), LawError>,
    {
        decreasing_root(g, lo, g_lo, hi, self.settings(scale))?
            .map_err(|fail| self.not_converged(variable, fail, scale, step))
    }

    /// The response of a direction in state `st` at elastic normal displacement `u`.
    #[inline(always)]
    fn respond<const FAST: bool>(
        &self,
        st: &PairState,
        c: &Frozen,
        u: f64,
        u_tau_sq: f64,
    ) -> PairResponse {
        let tangential_stiffness = st.one_minus_d_tau * self.p.k_tau;
        PairResponse {
            normal_force: st.one_minus_d_eta * c.force::<FAST>(u),
            tangential_stiffness,
            energy: madd::<FAST>(
                st.one_minus_d_eta,
                c.psi::<FAST>(u),
                0.5 * tangential_stiffness * u_tau_sq,
            ),
            u_el: u,
        }
    }
}

/// Writes the state of lane `lane`'s result `r` into `out`, returning its response (a
/// function, not a closure: the compiler keeps a closure called three times out of line, and
/// in the AVX2 + FMA copy that would be compiled for the baseline).
#[inline(always)]
fn write_lane(
    lane: usize,
    out: &mut PairState,
    r: Result<(PairState, PairResponse), LawError>,
) -> Result<PairResponse, (usize, Box<LawError>)> {
    let (state, response) = r.map_err(|e| (lane, Box::new(e)))?;
    *out = state;
    Ok(response)
}

/// The trial state of an update: the converged variables at the new displacement.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Trial {
    /// No threshold is exceeded: the step is elastic (the state stays), with this response.
    Elastic(PairResponse),
    /// Something moves.
    Moving(Moving),
}

/// A trial state at which something moves, with what the solves need of it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Moving {
    /// The trial point, with its coefficients' slopes.
    trial: NormalPoint,
    /// `φ_c` exceeds the tolerance at the trial point.
    c: bool,
    /// `φ_t` exceeds the tolerance at the trial point.
    t: bool,
    /// The damage residual at the trial point, if it exceeds the tolerance.
    damage: Option<f64>,
}

impl Moving {
    /// `Some(branch)` if damage grows already at the trial state and the coupled iteration
    /// is tried first, with the plastic variable the trial state activates (if any).
    #[inline]
    fn coupled_branch(&self) -> Option<Option<PlasticBranch>> {
        match self.damage {
            Some(_) if !(self.c && self.t) => Some(if self.c {
                Some(PlasticBranch::Compression)
            } else if self.t {
                Some(PlasticBranch::Tension)
            } else {
                None
            }),
            _ => None,
        }
    }

    /// The damage residual at the trial point (zero if it is not exceeded).
    #[inline]
    fn residual(&self) -> f64 {
        self.damage.unwrap_or(0.0)
    }
}

impl<E: Effects> GmaLaw<E> {
    /// `u_η` finite and `u_τ²` finite and non-negative.
    #[inline(always)]
    fn check_input(u_eta: f64, u_tau_sq: f64) -> Result<(), LawError> {
        if !u_eta.is_finite() {
            return Err(LawError::NonFiniteInput { name: "u_eta", value: u_eta });
        }
        if !(0.0..f64::INFINITY).contains(&u_tau_sq) {
            return Err(LawError::NonFiniteInput { name: "u_tau^2", value: u_tau_sq });
        }
        Ok(())
    }

    /// The trial state of `step` (with checked input), first without the coefficients'
    /// slopes, which only a solve needs.
    #[inline(always)]
    fn trial<const FAST: bool>(&self, step: &Step) -> Trial {
        let (old, u_eta, u_tau_sq) = (step.old, step.u_eta, step.u_tau_sq);
        let u_el = u_eta - old.lambda_t + old.lambda_c;
        let values = self.frozen_values_fast::<FAST>(u_el);
        let trial = NormalPoint {
            u_el,
            lambda_t: old.lambda_t,
            lambda_c: old.lambda_c,
            coef: values,
            active_t: false,
            active_c: false,
        };
        let a0 = old.one_minus_d_eta;
        let tol = TOL * self.force_scale;
        let at_trial = if E::PLASTICITY {
            self.plastic_thresholds::<FAST>(a0, &trial)
        } else {
            PlasticThresholds::NEVER
        };
        let damage =
            if E::NORMAL_DAMAGE { self.damage_exceeded_in::<FAST>(old, &trial) } else { None };
        let (c, t) = (at_trial.c > tol, at_trial.t > tol);
        let reach = old.kappa_tau * values.b_tau;
        let tau = E::TANGENTIAL_DAMAGE && u_tau_sq > reach * reach * (1.0 - 1e-12);
        if !c && !t && damage.is_none() && !tau {
            // No threshold is exceeded: the step is elastic.
            return Trial::Elastic(self.respond::<FAST>(old, &values, u_el, u_tau_sq));
        }
        let trial = NormalPoint { coef: self.with_slopes::<FAST>(values, u_el), ..trial };
        Trial::Moving(Moving { trial, c, t, damage })
    }

    /// The update of `step` from its trial state `m`, on its own (the portable copy).
    #[inline(never)]
    pub(crate) fn solve_alone(
        &self,
        step: &Step,
        m: &Moving,
    ) -> Result<(PairState, PairResponse), LawError> {
        self.solve_alone_in::<false>(step, m)
    }

    /// [`Self::solve_alone`] inlined, in the copy `FAST` (the AVX2 + FMA one: [`crate::isa`]).
    #[inline(always)]
    pub(crate) fn solve_alone_in<const FAST: bool>(
        &self,
        step: &Step,
        m: &Moving,
    ) -> Result<(PairState, PairResponse), LawError> {
        // Damage grows already at the trial state: damage and the plastic variable the trial
        // state activates are solved together at once, with the general path below as the
        // fallback.
        let direct = match m.coupled_branch() {
            Some(branch) => self.damage_coupled_in::<FAST>(
                step.old,
                step.u_eta,
                &m.trial,
                branch,
                0.0,
                m.residual(),
            ),
            None => None,
        };
        self.complete::<FAST>(step, m, direct, None)
    }

    /// The update of `step` from its trial state, on its own. In the fast copy the solve is
    /// inlined where `INLINE` (the single update: one copy of it) and out of line otherwise (the
    /// update of a pair, whose lanes may each need it: [`isa::solve_alone`]).
    #[inline(always)]
    fn finish<const FAST: bool, const INLINE: bool>(
        &self,
        step: &Step,
        trial: &Trial,
    ) -> Result<(PairState, PairResponse), LawError> {
        match trial {
            Trial::Elastic(response) => Ok((*step.old, *response)),
            Trial::Moving(m) if FAST && INLINE => self.solve_alone_in::<true>(step, m),
            Trial::Moving(m) if FAST => isa::solve_alone(self, step, m),
            Trial::Moving(m) => self.solve_alone(step, m),
        }
    }

    /// Two updates from their trial states `m0`, `m1`, both moving: in lockstep where both
    /// take the same path ([`PairLaw::update_pair`]; the portable copy).
    #[inline(never)]
    pub(crate) fn solve_pair(
        &self,
        lane0: (&Step, &Moving),
        lane1: (&Step, &Moving),
    ) -> [Result<(PairState, PairResponse), LawError>; 2] {
        self.solve_pair_in::<false>(lane0, lane1)
    }

    /// [`Self::solve_pair`] inlined, in the copy `FAST`.
    #[inline(always)]
    pub(crate) fn solve_pair_in<const FAST: bool>(
        &self,
        (step0, m0): (&Step, &Moving),
        (step1, m1): (&Step, &Moving),
    ) -> [Result<(PairState, PairResponse), LawError>; 2] {
        if let (Some(Some(b0)), Some(Some(b1))) = (m0.coupled_branch(), m1.coupled_branch()) {
            if b0 == b1 {
                let s0 =
                    self.newton_from_start::<FAST>(step0.old, &m0.trial, b0, 0.0, m0.residual());
                let s1 =
                    self.newton_from_start::<FAST>(step1.old, &m1.trial, b1, 0.0, m1.residual());
                let [f0, f1] = match (s0, s1) {
                    (Some(s0), Some(s1)) => {
                        let lanes = [
                            (step0.old, step0.u_eta, &m0.trial.coef),
                            (step1.old, step1.u_eta, &m1.trial.coef),
                        ];
                        match b0 {
                            PlasticBranch::Compression => {
                                self.coupled_one_pair::<false, FAST>(lanes, [s0, s1])
                            }
                            PlasticBranch::Tension => {
                                self.coupled_one_pair::<true, FAST>(lanes, [s0, s1])
                            }
                        }
                    }
                    (s0, s1) => [
                        self.coupled_one_for::<FAST>(
                            b0,
                            step0.old,
                            step0.u_eta,
                            &m0.trial.coef,
                            s0,
                        ),
                        self.coupled_one_for::<FAST>(
                            b1,
                            step1.old,
                            step1.u_eta,
                            &m1.trial.coef,
                            s1,
                        ),
                    ],
                };
                let after = |step: &Step, m: &Moving, b, fast| {
                    let (old, u_eta) = (step.old, step.u_eta);
                    let residual = m.residual();
                    if FAST {
                        self.damage_coupled_after_in::<true>(
                            old,
                            u_eta,
                            &m.trial,
                            Some(b),
                            0.0,
                            residual,
                            fast,
                        )
                    } else {
                        self.damage_coupled_after(
                            old,
                            u_eta,
                            &m.trial,
                            Some(b),
                            0.0,
                            residual,
                            fast,
                        )
                    }
                };
                let (d0, d1) = (after(step0, m0, b0, f0), after(step1, m1, b1, f1));
                return [
                    self.complete::<FAST>(step0, m0, d0, None),
                    self.complete::<FAST>(step1, m1, d1, None),
                ];
            }
        }
        // Plasticity alone at the trial state (no damage yet): the plastic solves in lockstep.
        let plastic_only = |m: &Moving| m.damage.is_none() && (m.c || m.t);
        if E::PLASTICITY && plastic_only(m0) && plastic_only(m1) {
            let a = [step0.old.one_minus_d_eta, step1.old.one_minus_d_eta];
            let [n0, n1] = self.plastic_pair::<FAST>(a, [&m0.trial, &m1.trial], [step0, step1]);
            return [
                self.complete::<FAST>(step0, m0, None, Some(n0)),
                self.complete::<FAST>(step1, m1, None, Some(n1)),
            ];
        }
        if FAST {
            [isa::solve_alone(self, step0, m0), isa::solve_alone(self, step1, m1)]
        } else {
            [self.solve_alone(step0, m0), self.solve_alone(step1, m1)]
        }
    }

    /// The update of `step` once the coupled iteration from its trial state gave `direct`
    /// (`None`: not tried, or not accepted): the general path, with the plastic solution at
    /// the old damage `plastic` if it is known already, then tangential damage and the
    /// response.
    #[inline(always)]
    fn complete<const FAST: bool>(
        &self,
        step: &Step,
        m: &Moving,
        direct: Option<(f64, f64, NormalPoint)>,
        plastic: Option<Result<NormalPoint, LawError>>,
    ) -> Result<(PairState, PairResponse), LawError> {
        let (old, u_tau_sq) = (step.old, step.u_tau_sq);
        let (trial, c, t, damage) = (&m.trial, m.c, m.t, m.damage);
        let a0 = old.one_minus_d_eta;
        let mut new = *old;
        let general;
        let n = if !c && !t && damage.is_none() {
            // The normal problem is elastic; only tangential damage grows.
            trial
        } else if let Some((y, a, solved)) = &direct {
            new.tan_d_eta = *y;
            new.one_minus_d_eta = *a;
            solved
        } else {
            // The general path: plasticity at the old damage decides whether damage grows.
            let mut n = match plastic {
                Some(solved) => solved?,
                None if c || t => self.plastic_from_in::<FAST>(a0, trial, step)?,
                None => *trial,
            };
            let residual = if E::NORMAL_DAMAGE && (c || t) {
                self.damage_exceeded_in::<FAST>(old, &n)
            } else {
                damage
            };
            if let Some(residual) = residual {
                let (y, a, solved) = self.damage(step, trial, n, residual)?;
                new.tan_d_eta = y;
                new.one_minus_d_eta = a;
                n = solved;
            }
            general = n;
            &general
        };
        new.lambda_t = n.lambda_t;
        new.lambda_c = n.lambda_c;
        // κ can grow only if u_τ² exceeds (κ_old B_τ)² (up to rounding, hence the margin):
        // the square root and the division are skipped otherwise.
        let b_tau = n.coef.b_tau;
        let reach = old.kappa_tau * b_tau;
        if E::TANGENTIAL_DAMAGE && u_tau_sq > reach * reach * (1.0 - 1e-12) {
            let kappa = tangential_damage_history(u_tau_sq, b_tau);
            if kappa > old.kappa_tau {
                new.kappa_tau = kappa;
                new.one_minus_d_tau = (-kappa).exp();
            }
        }
        Ok((new, self.respond::<FAST>(&new, &n.coef, n.u_el, u_tau_sq)))
    }
}

impl<E: Effects> PairLaw for GmaLaw<E> {
    type State = PairState;
    type Error = LawError;

    fn pair_length(&self) -> f64 {
        self.p.l
    }

    fn update(
        &self,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> Result<(PairState, PairResponse), LawError> {
        isa::update(self, old, u_eta, u_tau_sq)
    }

    /// Two updates with their iterations in lockstep where both take the same path (the
    /// coupled damage–plasticity iteration for one plastic variable, or the plastic Newton
    /// iteration): the same bits as two calls of [`PairLaw::update`] (tested), in less time,
    /// because the processor overlaps the two lanes' chains of divisions
    /// (docs/performance.md).
    fn update_pair(
        &self,
        old: [&PairState; 2],
        u_eta: [f64; 2],
        u_tau_sq: [f64; 2],
        new: [&mut PairState; 2],
    ) -> Result<[PairResponse; 2], (usize, Box<LawError>)> {
        isa::update_pair(self, old, u_eta, u_tau_sq, new)
    }

    fn response(&self, st: &PairState, u_eta: f64, u_tau_sq: f64) -> PairResponse {
        let n = self.normal_at(u_eta, st.lambda_t, st.lambda_c);
        self.respond::<false>(st, &n.coef, n.u_el, u_tau_sq)
    }

    fn dissipation(&self, old: &PairState, new: &PairState, u_eta: f64, u_tau_sq: f64) -> f64 {
        self.step_dissipation(old, new, u_eta, u_tau_sq)
    }

    fn hardening_energy(&self, state: &PairState) -> f64 {
        self.stored_hardening(state)
    }
}

impl<E: Effects> GmaLaw<E> {
    /// [`PairLaw::update`] in the copy `FAST` ([`crate::isa`]), inlined into its caller.
    #[inline(always)]
    pub(crate) fn update_in<const FAST: bool>(
        &self,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> Result<(PairState, PairResponse), LawError> {
        Self::check_input(u_eta, u_tau_sq)?;
        let step = Step { old, u_eta, u_tau_sq };
        self.finish::<FAST, true>(&step, &self.trial::<FAST>(&step))
    }

    /// [`PairLaw::update_pair`] in the copy `FAST`, inlined into its caller.
    #[inline(always)]
    pub(crate) fn update_pair_in<const FAST: bool>(
        &self,
        old: [&PairState; 2],
        u_eta: [f64; 2],
        u_tau_sq: [f64; 2],
        new: [&mut PairState; 2],
    ) -> PairResult {
        let [new0, new1] = new;
        let write = write_lane;
        Self::check_input(u_eta[0], u_tau_sq[0]).map_err(|e| (0, Box::new(e)))?;
        if let Err(e) = Self::check_input(u_eta[1], u_tau_sq[1]) {
            // The lane before the failing one is written, as the contract says.
            write(0, new0, self.update_in::<FAST>(old[0], u_eta[0], u_tau_sq[0]))?;
            return Err((1, Box::new(e)));
        }
        let step0 = Step { old: old[0], u_eta: u_eta[0], u_tau_sq: u_tau_sq[0] };
        let step1 = Step { old: old[1], u_eta: u_eta[1], u_tau_sq: u_tau_sq[1] };
        match (self.trial::<FAST>(&step0), self.trial::<FAST>(&step1)) {
            (Trial::Elastic(r0), Trial::Elastic(r1)) => {
                *new0 = *old[0];
                *new1 = *old[1];
                Ok([r0, r1])
            }
            (Trial::Moving(m0), Trial::Moving(m1)) => {
                let [r0, r1] = if FAST {
                    self.solve_pair_in::<true>((&step0, &m0), (&step1, &m1))
                } else {
                    self.solve_pair((&step0, &m0), (&step1, &m1))
                };
                Ok([write(0, new0, r0)?, write(1, new1, r1)?])
            }
            (t0, t1) => {
                let r0 = write(0, new0, self.finish::<FAST, false>(&step0, &t0))?;
                Ok([r0, write(1, new1, self.finish::<FAST, false>(&step1, &t1))?])
            }
        }
    }
}
