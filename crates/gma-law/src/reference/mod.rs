//! The update of the law as committed before the speed work (`a1dbff5`): a test-only frozen
//! copy of `coefficients.rs`, `residuals.rs`, `roots.rs`, `plastic.rs`, `damage.rs`,
//! `coupled.rs`, `law.rs` and `state.rs` with their tests removed, `crate::` spelled
//! `super::` and errors reporting the state as the crate's [`crate::PairState`].
//!
//! `tests.rs` compares the law with it on the seeded histories of `tests/bits.rs`: where the
//! algorithm changed, the two must agree to the solver tolerance, step by step.
#![allow(dead_code)]

mod coefficients;
mod coupled;
mod damage;
mod law;
mod plastic;
mod residuals;
mod roots;
mod state;
mod tests;

pub(crate) use crate::{Effects, Full, LawError, PairLaw, PairResponse, Params};
pub(crate) use law::GmaLaw;
pub(crate) use state::PairState;

impl PairState {
    /// The same variables as the crate's state.
    pub(crate) fn to_current(self) -> crate::PairState {
        crate::PairState {
            tan_d_eta: self.tan_d_eta,
            one_minus_d_eta: self.one_minus_d_eta,
            kappa_tau: self.kappa_tau,
            one_minus_d_tau: self.one_minus_d_tau,
            lambda_t: self.lambda_t,
            lambda_c: self.lambda_c,
        }
    }
}
