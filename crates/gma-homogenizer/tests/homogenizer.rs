//! Tests of the homogenizer: closed forms, symmetry reductions, parallel bit-identity and
//! rotation equivariance.

use std::f64::consts::PI;

use gma_homogenizer::{GridError, Homogenizer, OrientationGrid, Parallelism, Reduction};
use gma_kinematics::{Mat2, Sym2};
use gma_law::{EffectSet, Full, GmaLaw, PairState, Specimen};

/// The independent transcription of the KKT table of docs/model.md §3, shared with the law's
/// `tests/kkt.rs` and the hard-case checker (it calls none of the law's residuals).
#[path = "../../gma-law/tests/transcription/mod.rs"]
mod transcription;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// Steps a homogenizer along a strain path, returning the stress, energy and states after
/// each step.
fn run<L: gma_law::PairLaw>(
    h: &Homogenizer<'_, L>,
    path: &[Sym2],
) -> Vec<(gma_homogenizer::Homogenized, Vec<L::State>)> {
    let mut old = h.virgin_states();
    let mut new = old.clone();
    path.iter()
        .map(|g| {
            let out = h.step(g, &old, &mut new).unwrap();
            std::mem::swap(&mut old, &mut new);
            (out, old.clone())
        })
        .collect()
}

fn oedometric_path(g_end: f64, steps: usize) -> Vec<Sym2> {
    (1..=steps).map(|i| Sym2::new(0.0, -g_end * i as f64 / steps as f64, 0.0)).collect()
}

#[test]
fn linear_elastic_uniaxial_strain_has_a_closed_form() {
    // k_nn = 0, k_t = k_c, no dissipation: N = k_c L (cᵀGc), and with G = diag(0, −g),
    // S22 = −L² g (3π/4 k_c + π k_τ) and S11 = −L² g (π/4)(k_c − 4 k_τ)
    // (∫ sin⁴ = 3π/4, ∫ sin² = π, ∫ sin² cos² = π/4 over the circle).
    type Linear = EffectSet<true, true, false, false, false>;
    let mut p = Specimen::Toyoura.params();
    p.k_nn = 0.0;
    p.k_t = p.k_c;
    let law = GmaLaw::<Linear>::new(p).unwrap();
    let g = 0.03;
    let l2 = p.l * p.l;
    let s22 = -l2 * g * (0.75 * PI * p.k_c + PI * p.k_tau);
    let s11 = -l2 * g * 0.25 * PI * (p.k_c - 4.0 * p.k_tau);
    for (n, reduction) in [
        (8, Reduction::Full),
        (12, Reduction::Antipodal),
        (360, Reduction::Full),
        (360, Reduction::Antipodal),
        (360, Reduction::Quadrant),
        (16, Reduction::Quadrant),
    ] {
        let grid = OrientationGrid::new(n, reduction).unwrap();
        let h = Homogenizer::new(&law, &grid);
        let out = run(&h, &[Sym2::new(0.0, -g, 0.0)]);
        let s = out[0].0.stress;
        assert!(rel(s.yy, s22) < 1e-13, "{n} {reduction:?}: S22 {} vs {s22}", s.yy);
        assert!(rel(s.xx, s11) < 1e-13, "{n} {reduction:?}: S11 {} vs {s11}", s.xx);
        assert!(s.xy.abs() < 1e-13 * s22.abs(), "{n} {reduction:?}: S12 {}", s.xy);
        // The energy density of a linear law is ½ S : G.
        assert!(rel(out[0].0.energy, 0.5 * s.yy * -g) < 1e-13);
    }
}

#[test]
fn symmetry_reductions_equal_the_full_circle() {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let path = oedometric_path(0.1, 100);
    let full = OrientationGrid::new(360, Reduction::Full).unwrap();
    let reference = run(&Homogenizer::new(&law, &full), &path);
    for reduction in [Reduction::Antipodal, Reduction::Quadrant] {
        let grid = OrientationGrid::new(360, reduction).unwrap();
        let reduced = run(&Homogenizer::new(&law, &grid), &path);
        for (k, ((a, _), (b, _))) in reference.iter().zip(&reduced).enumerate() {
            assert!(rel(a.stress.yy, b.stress.yy) < 1e-12, "{reduction:?} step {k}");
            assert!(rel(a.stress.xx, b.stress.xx) < 1e-12, "{reduction:?} step {k}");
            assert!(rel(a.energy, b.energy) < 1e-12, "{reduction:?} step {k}");
        }
    }
    // The reduced states stand for the full-circle ones.
    let grid = OrientationGrid::new(360, Reduction::Quadrant).unwrap();
    let reduced = run(&Homogenizer::new(&law, &grid), &path);
    let (_, full_states) = reference.last().unwrap();
    let (_, quad_states) = reduced.last().unwrap();
    for (j, (_, st)) in grid.expand(quad_states).into_iter().enumerate() {
        let d_full: &PairState = &full_states[j];
        assert!((d_full.d_eta() - st.d_eta()).abs() < 1e-12, "node {j}");
        assert!((d_full.lambda_c - st.lambda_c).abs() < 1e-12 * 0.01, "node {j}");
    }
}

#[test]
fn sequential_and_parallel_give_the_same_bits() {
    let law = GmaLaw::<Full>::new(Specimen::Masado.params()).unwrap();
    let path: Vec<Sym2> = (1..=20)
        .map(|i| {
            let s = i as f64 / 20.0;
            Sym2::new(0.01 * s, -0.08 * s, 0.02 * s)
        })
        .collect();
    for n in [360, 4096] {
        let grid = OrientationGrid::new(n, Reduction::Full).unwrap();
        let seq = Homogenizer::new(&law, &grid).with_parallelism(Parallelism::Sequential);
        let par = Homogenizer::new(&law, &grid).with_parallel_threshold(0);
        assert!(par.runs_parallel() && !seq.runs_parallel());
        let a = run(&seq, &path);
        let b = run(&par, &path);
        for ((sa, st_a), (sb, st_b)) in a.iter().zip(&b) {
            assert_eq!(sa.stress.xx.to_bits(), sb.stress.xx.to_bits());
            assert_eq!(sa.stress.yy.to_bits(), sb.stress.yy.to_bits());
            assert_eq!(sa.stress.xy.to_bits(), sb.stress.xy.to_bits());
            assert_eq!(sa.energy.to_bits(), sb.energy.to_bits());
            assert_eq!(st_a, st_b);
        }
    }
}

#[test]
fn rotating_the_loading_by_grid_steps_rotates_the_stress() {
    let law = GmaLaw::<Full>::new(Specimen::GlassBeads.params()).unwrap();
    let n = 360;
    let grid = OrientationGrid::new(n, Reduction::Antipodal).unwrap();
    let h = Homogenizer::new(&law, &grid);
    let path: Vec<Sym2> = (1..=30)
        .map(|i| {
            let s = i as f64 / 30.0;
            Sym2::new(0.005 * s, -0.07 * s, 0.01 * s * s)
        })
        .collect();
    for k in [1usize, 30, 77] {
        let r = Mat2::rotation(std::f64::consts::TAU * k as f64 / n as f64);
        let rotated: Vec<Sym2> = path.iter().map(|g| g.transform(&r)).collect();
        let a = run(&h, &path);
        let b = run(&h, &rotated);
        for (step, ((sa, _), (sb, _))) in a.iter().zip(&b).enumerate() {
            let expected = sa.stress.transform(&r);
            let scale = sa.stress.xx.abs().max(sa.stress.yy.abs());
            for (x, y) in [
                (expected.xx, sb.stress.xx),
                (expected.yy, sb.stress.yy),
                (expected.xy, sb.stress.xy),
            ] {
                assert!((x - y).abs() < 1e-10 * scale, "k = {k}, step {step}: {x} vs {y}");
            }
            assert!(rel(sa.energy, sb.energy) < 1e-10);
        }
    }
}

#[test]
fn grids_refuse_what_their_reduction_cannot_do() {
    assert_eq!(
        OrientationGrid::new(90, Reduction::Quadrant),
        Err(GridError::NotDivisible { n_theta: 90, divisor: 4, reduction: Reduction::Quadrant })
    );
    assert!(OrientationGrid::new(1, Reduction::Full).is_err());
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let grid = OrientationGrid::new(8, Reduction::Quadrant).unwrap();
    let h = Homogenizer::new(&law, &grid);
    let old = h.virgin_states();
    let mut new = old.clone();
    assert!(matches!(
        h.step(&Sym2::new(0.0, -0.01, 1e-3), &old, &mut new),
        Err(gma_homogenizer::StepError::SymmetryBroken { .. })
    ));
    assert_eq!(OrientationGrid::best_reduction(360, true), Reduction::Quadrant);
    assert_eq!(OrientationGrid::best_reduction(90, true), Reduction::Antipodal);
    assert_eq!(OrientationGrid::best_reduction(91, false), Reduction::Full);
    // Quadrant weights add up to the circle.
    let total: f64 = OrientationGrid::new(360, Reduction::Quadrant)
        .unwrap()
        .nodes()
        .iter()
        .map(|n| n.weight)
        .sum();
    assert!(rel(total, std::f64::consts::TAU) < 1e-14);
}

mod random_histories {
    use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
    use gma_kinematics::Sym2;
    use gma_law::{Full, GmaLaw, PairLaw, Specimen};
    use proptest::prelude::*;

    use super::transcription::{Model, audit, audit_sliding};

    /// Random strain histories: sequences of increments of all three components with
    /// loading, unloading, shear and tension, kept inside |G_ij| < 0.3.
    fn strain_history() -> impl Strategy<Value = Vec<Sym2>> {
        prop::collection::vec((-0.04..0.03f64, -0.04..0.03f64, -0.02..0.02f64), 1..25).prop_map(
            |incs| {
                let mut g = Sym2::ZERO;
                incs.into_iter()
                    .map(|(a, b, c)| {
                        g = Sym2::new(
                            (g.xx + a).clamp(-0.3, 0.1),
                            (g.yy + b).clamp(-0.3, 0.1),
                            (g.xy + c).clamp(-0.1, 0.1),
                        );
                        g
                    })
                    .collect()
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(
            std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(64)
        ))]

        #[test]
        fn kkt_holds_at_every_step_and_direction(
            path in strain_history(),
            specimen in prop::sample::select(Specimen::ALL.to_vec()),
        ) {
            let law = GmaLaw::<Full>::new(specimen.params()).unwrap();
            let model = Model::new::<Full>(specimen.params());
            let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
            let h = Homogenizer::new(&law, &grid);
            let mut old = h.virgin_states();
            let mut new = old.clone();
            for (step, g) in path.iter().enumerate() {
                let out = h.step(g, &old, &mut new).unwrap();
                prop_assert!(out.stress.is_finite() && out.energy.is_finite());
                for (j, (node, (o, n))) in grid.nodes().iter().zip(old.iter().zip(&new)).enumerate() {
                    let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, 0.01);
                    // The law's own residuals (the solves converged) ...
                    let kkt = law.kkt(o, n, u_eta, u_tau_sq);
                    prop_assert!(kkt.worst() <= 1e-10, "step {step}, direction {j}: {kkt:?}");
                    // ... and the document's, transcribed independently of the law.
                    let r = law.response(n, u_eta, u_tau_sq);
                    let audited = audit::<Full>(&model, o, n, &r, u_eta, u_tau_sq);
                    prop_assert!(audited.is_ok(), "step {step}, direction {j}: {audited:?}");
                    prop_assert!(n.is_finite());
                    prop_assert!(n.tan_d_eta >= o.tan_d_eta && n.kappa_tau >= o.kappa_tau);
                    prop_assert!(n.lambda_t >= o.lambda_t && n.lambda_c >= o.lambda_c);
                }
                std::mem::swap(&mut old, &mut new);
            }
        }

        /// The same with tangential plasticity (docs/model.md §11): every direction's update
        /// audited by the transcription of §11, its slip length never decreasing and its
        /// dissipation never negative.
        #[test]
        fn sliding_kkt_holds_at_every_step_and_direction(
            path in strain_history(),
            mu in 0.0..0.8f64,
            psi_share in 0.0..1.0f64,
        ) {
            let mut p = Specimen::Toyoura.params();
            p.mu = mu;
            p.psi = psi_share * mu;
            let law = gma_law::Sliding::<Full>::new(p).unwrap();
            let model = Model::new::<Full>(p);
            let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
            let h = Homogenizer::new(&law, &grid);
            let mut old = h.virgin_states();
            let mut new = old.clone();
            for (step, g) in path.iter().enumerate() {
                let out = h.step(g, &old, &mut new).unwrap();
                prop_assert!(out.stress.is_finite() && out.energy.is_finite());
                for (j, (node, (o, n))) in grid.nodes().iter().zip(old.iter().zip(&new)).enumerate() {
                    use gma_homogenizer::Direction;
                    let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, 0.01);
                    let u_tau = node.direction.tangential_components(g, 0.01);
                    let kkt = law.kkt_sliding(o, n, u_eta, u_tau_sq, u_tau);
                    prop_assert!(kkt.worst() <= 1e-10, "step {step}, direction {j}: {kkt:?}");
                    let r = law.response_sliding(n, u_eta, u_tau_sq, u_tau);
                    let t = law.tangential_force(n, &r, u_tau);
                    let audited =
                        audit_sliding::<Full>(&model, o, n, &r, t, u_eta, u_tau_sq, u_tau);
                    prop_assert!(audited.is_ok(), "step {step}, direction {j}: {audited:?}");
                    prop_assert!(n.is_finite() && n.slip_length >= o.slip_length);
                    let d = law.dissipation_sliding(o, n, u_eta, u_tau);
                    prop_assert!(d >= -1e-14 * p.k_c * p.l * p.l, "dissipation {d:e}");
                }
                std::mem::swap(&mut old, &mut new);
            }
        }
    }
}
