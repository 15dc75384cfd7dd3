//! The grain-pair law of gma: a damage-elasto-plastic spring per grain-pair direction
//! (paper §2–3; docs/model.md §2–3).
//!
//! A direction carries a normal spring with Duffing (quartic) stiffening, a regularised
//! switch between tension and compression values, normal and tangential damage, and coupled
//! tension/compression plasticity. [`GmaLaw`] holds validated [`Params`] (Table 1, SI units,
//! with the three specimen presets of [`Specimen`]); [`PairState`] is the per-direction
//! state; [`PairLaw::update`] solves the four KKT conditions of a step exactly (to 1e-10 of
//! their scale, by bracketed root-finding) against the last converged state and returns the
//! normal force, the damaged tangential stiffness and the direction's elastic energy.
//!
//! The [`PairLaw`] trait is the interface the homogenizer is generic over. This crate knows
//! nothing of orientation grids, threads, loading programs or files.
//!
//! The law is split by what it computes: the frozen coefficients and the tension/compression
//! switch (`coefficients`), one residual per row of the KKT table (`residuals`), the plastic
//! solves at fixed damage (`plastic`), the damage solves (`damage`, and the coupled Newton
//! iteration of damage and plasticity in `coupled`), the update that drives them (`law`), the
//! KKT audit (`kkt`), the consistent tangent (`tangent`) and the dissipation of a step
//! (`dissipation`); the step and the tolerance the solves share are in `step`. The update is
//! compiled twice, for the baseline and for AVX2 + FMA, and a law runs the copy chosen at run
//! time ([`KernelPath`], `isa`: the crate's one module with `unsafe` code).
//!
//! Naming: mathematical symbols are spelled as in docs/model.md — `u_eta`, `u_tau`, `u_el`,
//! `d_eta`, `d_tau`, `lambda_t`, `lambda_c`, `k_c`, `k_t`, `k_tau`, `b_c`, `sigma_cc`, … —
//! and `one_minus_d_*` is `1 − D` computed without cancellation.
#![deny(missing_docs)]

mod coefficients;
mod coupled;
mod damage;
mod dissipation;
mod effects;
#[allow(unsafe_code)]
mod isa;
mod kkt;
mod law;
mod params;
mod plastic;
mod residuals;
mod roots;
mod sliding;
mod sliding_tangent;
mod state;
mod step;
mod tangent;

pub use effects::{EffectFlags, EffectSet, Effects, Elastic, Full};
pub use isa::{KernelPath, kernel_path};
pub use kkt::{KktReport, KktTriple};
pub use law::{DEFAULT_MAX_ITERATIONS, GmaLaw};
pub use params::{GLASS_MU, Param, Params, QUARTZ_MU, Specimen, TOYOURA_K_C};
pub use sliding::{Sliding, SlidingState, SlipKkt};
pub use state::PairState;
pub use tangent::{ConsistentTangent, PairTangent, TangentialTangent};

/// What one direction contributes to the homogenised response (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairResponse {
    /// The normal force `N = (1 − D_η)(k_η u_el + k_ηη u_el³)` (frozen coefficients).
    pub normal_force: f64,
    /// The damaged tangential stiffness `(1 − D_τ) k_τ`.
    pub tangential_stiffness: f64,
    /// The elastic energy `U` of the direction (Eqn. 20).
    pub energy: f64,
    /// The elastic normal displacement `u_el = u_η − λ_t + λ_c` (m).
    pub u_el: f64,
}

/// A per-direction constitutive law, as the homogenizer sees it.
///
/// An implementation maps a converged state and new pair displacements to a new state and a
/// [`PairResponse`]; it must be rate-independent (the result depends on the old state and the
/// new displacements only) and deterministic (same inputs, same bits), which is what makes
/// the homogenizer's parallel and sequential sums identical.
pub trait PairLaw: Sync {
    /// The per-direction internal state (its `Default` is the virgin state).
    type State: Copy + Default + Send + Sync + std::fmt::Debug;
    /// The error of a failed update.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The grain-pair distance `L` (m) that turns strains into pair displacements.
    fn pair_length(&self) -> f64;

    /// One step from the converged `old` to the pair displacements `(u_η, u_τ²)`.
    ///
    /// # Errors
    /// When the step cannot be solved to tolerance.
    fn update(
        &self,
        old: &Self::State,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> Result<(Self::State, PairResponse), Self::Error>;

    /// Two independent updates, as two calls of [`Self::update`] (the default), writing the
    /// new states into `new` and returning the two responses. A law may override it to
    /// interleave the two, with the same bits: the homogenizer updates its directions in
    /// pairs.
    ///
    /// # Errors
    /// The first lane (0 or 1) whose update failed, with its error (boxed: the failure is
    /// rare and the error large, and the homogenizer boxes it anyway); the lanes before it
    /// are written, the others are not.
    #[inline]
    fn update_pair(
        &self,
        old: [&Self::State; 2],
        u_eta: [f64; 2],
        u_tau_sq: [f64; 2],
        new: [&mut Self::State; 2],
    ) -> Result<[PairResponse; 2], (usize, Box<Self::Error>)> {
        let [new0, new1] = new;
        let (s0, r0) = self.update(old[0], u_eta[0], u_tau_sq[0]).map_err(|e| (0, Box::new(e)))?;
        *new0 = s0;
        let (s1, r1) = self.update(old[1], u_eta[1], u_tau_sq[1]).map_err(|e| (1, Box::new(e)))?;
        *new1 = s1;
        Ok([r0, r1])
    }

    /// The response of a state at given displacements, without any update.
    fn response(&self, state: &Self::State, u_eta: f64, u_tau_sq: f64) -> PairResponse;

    /// The energy the update `old → new` at `(u_η, u_τ²)` dissipated, in the units of
    /// [`PairResponse::energy`], and `≥ 0`: each internal variable's increment times its
    /// thermodynamic force at the end of the step (backward Euler; docs/model.md §3,
    /// "Dissipation per step"). Zero on an elastic step; an effect that is off contributes
    /// nothing. `old` must be the state the update started from and `new` its result.
    fn dissipation(&self, old: &Self::State, new: &Self::State, u_eta: f64, u_tau_sq: f64) -> f64;

    /// The energy stored in the internal variables of `state` besides the elastic energy
    /// [`PairResponse::energy`], in the same units: for [`GmaLaw`] the quadratic (hardening)
    /// part of the plastic potential, `(1 − D_η)² (σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c)`. The
    /// energy balance of a step is work = Δ(energy + hardening energy) + dissipation, up to the
    /// formulation's defect (docs/model.md §3).
    fn hardening_energy(&self, state: &Self::State) -> f64;

    /// Whether the law has tangential plasticity ([`Sliding`]; docs/model.md §11): it then
    /// needs the tangential displacement's components in the direction's tangent basis, and
    /// the homogenizer calls the `*_tangential` methods below instead of [`Self::update`],
    /// [`Self::response`] and [`Self::dissipation`]. A law without it (every [`GmaLaw`]) never
    /// sees those components, and its callers' code for them is compiled out.
    const SLIDING: bool = false;

    /// One step from `old` to the normal displacement `u_η`, the squared tangential
    /// displacement `u_τ²` (as for [`Self::update`]) and its components `u_tau` in the
    /// direction's tangent basis (`u_τ² = |u_tau|²` up to rounding). The default ignores the
    /// components: [`Self::update`].
    ///
    /// # Errors
    /// When the step cannot be solved to tolerance.
    #[inline(always)]
    fn update_tangential(
        &self,
        old: &Self::State,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> Result<(Self::State, PairResponse), Self::Error> {
        let _ = u_tau;
        self.update(old, u_eta, u_tau_sq)
    }

    /// The tangential force `T` of `state` (components in the tangent basis) at the
    /// tangential displacement `u_tau`, `response` being its response there. The default is
    /// the spring without slip, `(1 − D_τ) k_τ u_tau`.
    #[inline(always)]
    fn tangential_force(
        &self,
        state: &Self::State,
        response: &PairResponse,
        u_tau: [f64; 2],
    ) -> [f64; 2] {
        let _ = state;
        let k = response.tangential_stiffness;
        [k * u_tau[0], k * u_tau[1]]
    }

    /// [`Self::response`] given the tangential components too (default: without them).
    fn response_tangential(
        &self,
        state: &Self::State,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> PairResponse {
        let _ = u_tau;
        self.response(state, u_eta, u_tau_sq)
    }

    /// [`Self::dissipation`] given the tangential components too (default: without them).
    fn dissipation_tangential(
        &self,
        old: &Self::State,
        new: &Self::State,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> f64 {
        let _ = u_tau;
        self.dissipation(old, new, u_eta, u_tau_sq)
    }
}

/// Errors of the grain-pair law.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
    /// A parameter outside its physical range.
    #[error("parameter {name} = {value:e}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name as in [`Params`].
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A NaN or infinite displacement was passed in.
    #[error("{name} = {value} is not a finite number")]
    NonFiniteInput {
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A KKT condition could not be solved to tolerance.
    #[error(
        "KKT solve for {variable} did not converge ({reason}) after {iterations} iterations, \
         residual {residual:e} (non-dimensional), at u_eta = {u_eta:e} m, u_tau = {u_tau:e} m \
         from state {state:?}"
    )]
    KktNotConverged {
        /// The variable being solved for (`lambda_c`, `lambda_t`, `d_eta`).
        variable: &'static str,
        /// Why the iteration stopped.
        reason: &'static str,
        /// Iterations spent.
        iterations: usize,
        /// The smallest residual reached, over its scale (`k_c L` or `k_c L²`).
        residual: f64,
        /// The normal displacement of the step (m).
        u_eta: f64,
        /// The tangential displacement of the step (m).
        u_tau: f64,
        /// The converged state the step started from.
        state: PairState,
    },
}
