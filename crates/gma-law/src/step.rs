//! What every solve of one update shares: the step being solved ([`Step`]), the tolerance its
//! residuals are iterated to ([`TOL`]), and what one iterate of a written-out Newton iteration
//! did ([`Iterate`]).
//!
//! The update (`law`), the plastic solves (`plastic`), the damage solves (`damage`) and the
//! coupled iteration (`coupled`) all import these from here, so the four import from each
//! other in one direction only: `law` from `plastic`, `damage` from `plastic`, `coupled` from
//! `damage` and `plastic`, and all of them from this module. (The solves are `impl GmaLaw`
//! blocks: they name the law's type, which the crate root re-exports.)

use crate::PairState;

/// Residuals are iterated down to this fraction of their scale (`k_c L` for forces,
/// `k_c L²` for energies; docs/model.md §3, "Tolerance").
pub(crate) const TOL: f64 = 1e-13;

/// What every solve of one update needs to know about the step, for its iteration and for the
/// error it may report: the converged state it starts from and the new displacements.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step<'a> {
    /// The converged state.
    pub(crate) old: &'a PairState,
    /// The new normal displacement `u_η` (m).
    pub(crate) u_eta: f64,
    /// The new squared tangential displacement `u_τ²` (m²).
    pub(crate) u_tau_sq: f64,
}

/// What one iterate of a Newton iteration written out for its unknowns did.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Iterate<T, S = (f64, f64)> {
    /// The residuals are within tolerance: the solution.
    Converged(T),
    /// What the next iterate starts from.
    Next(S),
    /// The iteration has a decision to make that it leaves to the general one.
    GiveUp,
}
