//! From the runtime effect flags of a scene to a monomorphised law: the one place where the
//! effects are matched, once per run, outside every loop.
//!
//! Each of the five flags picks a const parameter in turn, so the 32 combinations are 32
//! instantiations of the caller's generic code, each with its own compiled per-direction
//! kernel in which the effects that are off do not exist.

use gma_law::{EffectFlags, EffectSet, Effects, GmaLaw, LawError, Params};

/// Generic code to run with the law a scene asks for.
pub trait LawVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with the law of effects `E`.
    fn visit<E: Effects>(self, law: GmaLaw<E>) -> Self::Output;
}

/// Builds the law with the effects `flags` (validating `params`, with the iteration cap
/// `max_iterations`) and hands it to `visitor`.
///
/// # Errors
/// [`LawError::InvalidParameter`] for invalid parameters.
pub fn dispatch<V: LawVisitor>(
    flags: EffectFlags,
    params: Params,
    max_iterations: usize,
    visitor: V,
) -> Result<V::Output, LawError> {
    if flags.duffing {
        d2::<true, V>(flags, params, max_iterations, visitor)
    } else {
        d2::<false, V>(flags, params, max_iterations, visitor)
    }
}

fn d2<const A: bool, V: LawVisitor>(
    f: EffectFlags,
    p: Params,
    n: usize,
    v: V,
) -> Result<V::Output, LawError> {
    if f.tension_compression { d3::<A, true, V>(f, p, n, v) } else { d3::<A, false, V>(f, p, n, v) }
}

fn d3<const A: bool, const B: bool, V: LawVisitor>(
    f: EffectFlags,
    p: Params,
    n: usize,
    v: V,
) -> Result<V::Output, LawError> {
    if f.normal_damage { d4::<A, B, true, V>(f, p, n, v) } else { d4::<A, B, false, V>(f, p, n, v) }
}

fn d4<const A: bool, const B: bool, const C: bool, V: LawVisitor>(
    f: EffectFlags,
    p: Params,
    n: usize,
    v: V,
) -> Result<V::Output, LawError> {
    if f.tangential_damage {
        d5::<A, B, C, true, V>(f, p, n, v)
    } else {
        d5::<A, B, C, false, V>(f, p, n, v)
    }
}

fn d5<const A: bool, const B: bool, const C: bool, const D: bool, V: LawVisitor>(
    f: EffectFlags,
    p: Params,
    n: usize,
    v: V,
) -> Result<V::Output, LawError> {
    if f.plasticity {
        leaf::<A, B, C, D, true, V>(p, n, v)
    } else {
        leaf::<A, B, C, D, false, V>(p, n, v)
    }
}

fn leaf<
    const A: bool,
    const B: bool,
    const C: bool,
    const D: bool,
    const E: bool,
    V: LawVisitor,
>(
    p: Params,
    n: usize,
    v: V,
) -> Result<V::Output, LawError> {
    let law = GmaLaw::<EffectSet<A, B, C, D, E>>::new(p)?.with_max_iterations(n);
    Ok(v.visit(law))
}

#[cfg(test)]
mod tests {
    use super::*;
    use gma_law::Specimen;

    struct Flags;
    impl LawVisitor for Flags {
        type Output = EffectFlags;
        fn visit<E: Effects>(self, _law: GmaLaw<E>) -> EffectFlags {
            E::flags()
        }
    }

    #[test]
    fn every_combination_reaches_its_own_instantiation() {
        for bits in 0u8..32 {
            let flags = EffectFlags {
                duffing: bits & 1 != 0,
                tension_compression: bits & 2 != 0,
                normal_damage: bits & 4 != 0,
                tangential_damage: bits & 8 != 0,
                plasticity: bits & 16 != 0,
            };
            let got = dispatch(flags, Specimen::Toyoura.params(), 10, Flags).unwrap();
            assert_eq!(got, flags, "bits {bits:05b}");
        }
    }

    #[test]
    fn invalid_parameters_are_refused_before_the_visit() {
        let mut p = Specimen::Toyoura.params();
        p.alpha = -1.0;
        assert!(matches!(
            dispatch(EffectFlags::default(), p, 10, Flags),
            Err(LawError::InvalidParameter { name: "alpha", .. })
        ));
    }
}
