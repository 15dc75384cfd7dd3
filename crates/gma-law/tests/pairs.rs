//! `PairLaw::update_pair` gives the bits of two calls of `PairLaw::update`: on the seeded
//! histories of every effect set and parameter case, each paired with the next history (the
//! lanes take different paths) and with a copy of itself scaled by 1 + 10⁻³ (the lanes take
//! the same path, so their iterations run in lockstep), state, response and error of every
//! step are compared bit for bit, in each compiled copy of the update (`KernelPath`).

use gma_law::{
    EffectSet, Effects, GmaLaw, KernelPath, LawError, PairLaw, PairResponse, PairState, Params,
};

mod common;
use common::{Step, cases, histories, update_bits};

type Outcome = Result<(PairState, PairResponse), LawError>;

/// The bits of an outcome: every number of state and response, or the error's text.
fn bits(r: &Outcome) -> Vec<u64> {
    match r {
        Ok((s, p)) => update_bits(s, p).to_vec(),
        Err(e) => e.to_string().bytes().map(u64::from).collect(),
    }
}

/// Runs two histories side by side; returns how many steps moved a variable in both lanes,
/// and how many failed in the pair.
fn compare<E: Effects>(law: &GmaLaw<E>, a: &[Step], b: &[Step], what: &str) -> (usize, usize) {
    let (mut s0, mut s1) = (PairState::VIRGIN, PairState::VIRGIN);
    let (mut both_moving, mut failed) = (0, 0);
    for (k, (&(u0, t0), &(u1, t1))) in a.iter().zip(b).enumerate() {
        let mut new = [PairState::VIRGIN; 2];
        let [n0, n1] = &mut new;
        let pair = law.update_pair([&s0, &s1], [u0, u1], [t0, t1], [n0, n1]);
        let (q0, q1) = (law.update(&s0, u0, t0), law.update(&s1, u1, t1));
        let at = || format!("{what}, step {k}: {pair:?} vs {q0:?}, {q1:?}");
        failed += usize::from(pair.is_err());
        match (&pair, &q0, &q1) {
            (Ok([r0, r1]), Ok(_), Ok(_)) => {
                assert_eq!(bits(&Ok((new[0], *r0))), bits(&q0), "{}", at());
                assert_eq!(bits(&Ok((new[1], *r1))), bits(&q1), "{}", at());
            }
            (Err((0, e)), Err(_), _) => {
                assert_eq!(bits(&Err((**e).clone())), bits(&q0), "{}", at())
            }
            // The lane before the failure is written.
            (Err((1, e)), Ok((s, _)), Err(_)) => {
                assert_eq!(new[0], *s, "{}", at());
                assert_eq!(bits(&Err((**e).clone())), bits(&q1), "{}", at());
            }
            _ => panic!("the outcomes differ: {}", at()),
        }
        let moved = |old: &PairState, r: &Outcome| r.as_ref().is_ok_and(|(new, _)| new != old);
        both_moving += usize::from(moved(&s0, &q0) && moved(&s1, &q1));
        // A failed step leaves its lane at the converged state, as the solver's halving would.
        if let Ok((new, _)) = q0 {
            s0 = new;
        }
        if let Ok((new, _)) = q1 {
            s1 = new;
        }
    }
    (both_moving, failed)
}

fn run<E: Effects>() {
    // Each compiled copy of the update (the fast one where the processor has it) against
    // itself.
    let paths = [KernelPath::Portable, KernelPath::Avx2Fma];
    for ((name, p, max_iterations), path) in cases().into_iter().flat_map(|c| paths.map(|k| (c, k)))
    {
        let p: Params = p;
        let law =
            GmaLaw::<E>::new(p).unwrap().with_max_iterations(max_iterations).with_kernel_path(path);
        let name = format!("{name} ({})", path.name());
        let name = name.as_str();
        let hs = histories(p.l);
        let (mut both_moving, mut failed) = (0, 0);
        for (i, h) in hs.iter().enumerate() {
            let next = &hs[(i + 1) % hs.len()];
            let (_, f) = compare(&law, h, next, &format!("{name}, histories {i} and {}", i + 1));
            let scaled: Vec<Step> = h.iter().map(|&(u, t)| (u * (1.0 + 1e-3), t)).collect();
            let (m, g) = compare(&law, h, &scaled, &format!("{name}, history {i} scaled"));
            (both_moving, failed) = (both_moving + m, failed + f + g);
        }
        // The capped case fails (in both lanes' positions), so the failure path is compared.
        let full = E::flags() == gma_law::Full::flags();
        assert!(!full || max_iterations >= 100 || failed > 100, "{name}: {failed} failures");
        let f = E::flags();
        let moves = f.normal_damage || f.plasticity || f.tangential_damage;
        assert!(!moves || both_moving > 100, "{name}: {both_moving} steps moved both lanes");
    }
}

/// Calls `run::<EffectSet<…>>()` for each of the 32 effect sets.
macro_rules! every_effect_set {
    ($($bits:literal),*; ) => {
        run::<EffectSet<$($bits),*>>()
    };
    ($($bits:literal),*; _ $($rest:tt)*) => {
        every_effect_set!($($bits,)* false; $($rest)*);
        every_effect_set!($($bits,)* true; $($rest)*);
    };
}

#[test]
fn update_pair_gives_the_bits_of_two_updates() {
    every_effect_set!(; _ _ _ _ _);
}

#[test]
fn a_bad_input_names_its_lane_and_the_lane_before_it_is_written() {
    let law = GmaLaw::<gma_law::Full>::new(gma_law::Specimen::Toyoura.params()).unwrap();
    let old = PairState::VIRGIN;
    let good = (-1e-4, 1e-10);
    let (expected, _) = law.update(&old, good.0, good.1).unwrap();
    for (lane, bad) in [(0, (f64::NAN, 0.0)), (1, (-1e-4, -1.0)), (1, (f64::INFINITY, 0.0))] {
        let (u, t) = if lane == 0 {
            ([bad.0, good.0], [bad.1, good.1])
        } else {
            ([good.0, bad.0], [good.1, bad.1])
        };
        let mut new = [PairState::VIRGIN; 2];
        let [n0, n1] = &mut new;
        let (failed, e) = law.update_pair([&old, &old], u, t, [n0, n1]).unwrap_err();
        assert_eq!(failed, lane);
        assert!(matches!(*e, LawError::NonFiniteInput { .. }), "{e}");
        if lane == 1 {
            assert_eq!(new[0], expected);
        }
    }
}
