//! The per-direction update compiled twice, chosen at run time (docs/performance.md, "Round two:
//! AVX2 and FMA chosen at run time"): the portable copy for the x86-64 baseline (SSE2), and on x86-64
//! processors with AVX2 and FMA a copy compiled for them (three-operand VEX instructions and
//! fused multiply-adds on the iterations' chains).
//!
//! [`KernelPath`] names the copy. A law takes [`kernel_path`] when it is built — the fast copy
//! where the processor has it, unless the environment variable `GMA_PORTABLE` is set to
//! anything but `0` or the empty string (read once per process) — and
//! `GmaLaw::with_kernel_path` fixes it for one law, which is how the tests run both copies
//! side by side and the bit digests of `tests/bits.rs` the portable one, whatever the
//! environment. The portable copy's bits are those of every earlier release; the fast copy
//! agrees with it to the solver tolerance (docs/model.md §3, "Tolerance"; tested on the
//! seeded histories of all 32 effect sets).
//!
//! This is the crate's one module with `unsafe` code: the three calls of the functions compiled
//! with `#[target_feature]`, each behind the law's path check, which is `Avx2Fma` only where the
//! processor has both features.

use std::sync::OnceLock;

use crate::law::Moving;
use crate::step::Step;
use crate::{Effects, GmaLaw, LawError, PairResponse, PairState};

/// Which compiled copy of the per-direction update a law runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KernelPath {
    /// The x86-64 baseline (or the target's own baseline elsewhere): the reference bits.
    Portable,
    /// Compiled for AVX2 and FMA (x86-64 only), chosen where the processor has both.
    Avx2Fma,
}

impl KernelPath {
    /// The path's name: `portable` or `avx2+fma`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Portable => "portable",
            Self::Avx2Fma => "avx2+fma",
        }
    }

    /// Whether this processor can run the path (the portable one always).
    pub fn is_available(self) -> bool {
        match self {
            Self::Portable => true,
            Self::Avx2Fma => avx2_fma_detected(),
        }
    }
}

/// Whether the processor has AVX2 and FMA (the standard library caches the answer).
#[inline(always)]
fn avx2_fma_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The path a law built now runs: [`KernelPath::Avx2Fma`] where the processor has it, unless
/// the environment variable `GMA_PORTABLE` is set (to anything but `0` or nothing), which
/// forces [`KernelPath::Portable`]. Decided once per process.
pub fn kernel_path() -> KernelPath {
    static PATH: OnceLock<KernelPath> = OnceLock::new();
    *PATH.get_or_init(|| {
        let forced = std::env::var_os("GMA_PORTABLE").is_some_and(|v| !v.is_empty() && v != "0");
        if !forced && KernelPath::Avx2Fma.is_available() {
            KernelPath::Avx2Fma
        } else {
            KernelPath::Portable
        }
    })
}

/// What [`crate::PairLaw::update_pair`] returns.
pub(crate) type PairResult = Result<[PairResponse; 2], (usize, Box<LawError>)>;

/// [`crate::PairLaw::update`] in the law's copy.
#[inline(always)]
pub(crate) fn update<E: Effects>(
    law: &GmaLaw<E>,
    old: &PairState,
    u_eta: f64,
    u_tau_sq: f64,
) -> Result<(PairState, PairResponse), LawError> {
    #[cfg(target_arch = "x86_64")]
    if law.kernel_path() == KernelPath::Avx2Fma {
        // The path is a field private to the law, and its only writers, `GmaLaw::new`
        // (through `kernel_path`) and `GmaLaw::with_kernel_path`, check
        // `KernelPath::is_available`.
        // SAFETY: a law's path is `Avx2Fma` only where the processor has AVX2 and FMA, the
        // only features the function is compiled for beyond the baseline.
        return unsafe { update_avx2_fma(law, old, u_eta, u_tau_sq) };
    }
    law.update_in::<false>(old, u_eta, u_tau_sq)
}

/// [`crate::PairLaw::update_pair`] in the law's copy.
#[inline(always)]
pub(crate) fn update_pair<E: Effects>(
    law: &GmaLaw<E>,
    old: [&PairState; 2],
    u_eta: [f64; 2],
    u_tau_sq: [f64; 2],
    new: [&mut PairState; 2],
) -> PairResult {
    #[cfg(target_arch = "x86_64")]
    if law.kernel_path() == KernelPath::Avx2Fma {
        // SAFETY: as in `update`: the law's path is `Avx2Fma` only where the processor has
        // AVX2 and FMA.
        return unsafe { update_pair_avx2_fma(law, old, u_eta, u_tau_sq, new) };
    }
    law.update_pair_in::<false>(old, u_eta, u_tau_sq, new)
}

/// What the solve of one moving update returns.
type Solved = Result<(PairState, PairResponse), LawError>;

/// The solve of one update whose trial state moves, in the law's copy, out of line (as the
/// portable `GmaLaw::solve_alone`): what the fast update of a pair calls for a lane that does
/// not take the lockstep path, so that it does not carry four inlined copies of the solve.
#[inline(always)]
pub(crate) fn solve_alone<E: Effects>(law: &GmaLaw<E>, step: &Step, m: &Moving) -> Solved {
    #[cfg(target_arch = "x86_64")]
    if law.kernel_path() == KernelPath::Avx2Fma {
        // SAFETY: as in `update`: the law's path is `Avx2Fma` only where the processor has
        // AVX2 and FMA.
        return unsafe { solve_alone_avx2_fma(law, step, m) };
    }
    law.solve_alone(step, m)
}

/// [`solve_alone`] compiled for AVX2 + FMA.
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
// SAFETY: callers must make sure the processor has AVX2 and FMA (`KernelPath::Avx2Fma`,
// checked by `KernelPath::is_available`); the body is safe code.
unsafe fn solve_alone_avx2_fma<E: Effects>(law: &GmaLaw<E>, step: &Step, m: &Moving) -> Solved {
    law.solve_alone_in::<true>(step, m)
}

/// The update, compiled for AVX2 + FMA, with everything it calls on its common paths
/// inlined.
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
// SAFETY: callers must make sure the processor has AVX2 and FMA (`KernelPath::Avx2Fma`,
// checked by `KernelPath::is_available`); the body is safe code.
unsafe fn update_avx2_fma<E: Effects>(
    law: &GmaLaw<E>,
    old: &PairState,
    u_eta: f64,
    u_tau_sq: f64,
) -> Result<(PairState, PairResponse), LawError> {
    law.update_in::<true>(old, u_eta, u_tau_sq)
}

/// The update of a pair, compiled for AVX2 + FMA: the trial states and the lockstep solves
/// inlined, a lane's solve on its own out of line ([`solve_alone_avx2_fma`]).
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
// SAFETY: callers must make sure the processor has AVX2 and FMA (`KernelPath::Avx2Fma`,
// checked by `KernelPath::is_available`); the body is safe code.
unsafe fn update_pair_avx2_fma<E: Effects>(
    law: &GmaLaw<E>,
    old: [&PairState; 2],
    u_eta: [f64; 2],
    u_tau_sq: [f64; 2],
    new: [&mut PairState; 2],
) -> PairResult {
    law.update_pair_in::<true>(old, u_eta, u_tau_sq, new)
}
