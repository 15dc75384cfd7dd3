//! The update of the law as committed before the speed work (`a1dbff5`): a test-only frozen
//! copy of `coefficients.rs`, `residuals.rs`, `plastic.rs`, `damage.rs`, `coupled.rs` and
//! `law.rs` with their tests removed and `crate::` spelled `super::`. `state.rs` and
//! `roots.rs`, which the speed work left unchanged, are the crate's own.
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
mod tests;

// The state and the root finder did not change in the speed work: the reference uses the
// crate's own.
pub(crate) use crate::{Effects, Full, LawError, PairLaw, PairResponse, PairState, Params, roots};
pub(crate) use law::GmaLaw;
