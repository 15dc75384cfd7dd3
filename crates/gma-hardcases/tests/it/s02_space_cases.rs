//! The cases space brings (`docs/model.md` §10, beyond the paper; `docs/hard-cases.md`, "In
//! space"): the 6-point Lebedev rule, shear-dominated paths with many directions near the
//! tension switch, a giant step along a general strain, near-full damage, a randomised
//! property over parameters and 3D strain paths, and the failure path in space.
//!
//! Asserts: the 6-point rule (degree 3) integrates the second moments exactly, so under an
//! isotropic strain it equals the 5810-point rule for the full law to round-off, while its
//! fourth moments are wrong: with linear springs its oedometric S11 is `(4π/3)ρL²k_c G11`
//! (not `(λ + 2μ) G11`), its lateral stress and so K0 are exactly zero, its shear modulus is
//! `(8π/3)ρL²k_τ` (not μ); for any law its oedometric S11 is `(4π/3)ρL N(L G11)` of the one
//! axial direction; simple shear and triaxial extension after isotropic compression keep
//! every invariant with many directions crossing or resting near `u_el = 0`, and replay bit
//! for bit; one step along a general (all six components) proportional strain equals a
//! thousand to 1e-9; near-full damage in space keeps `1 − D` positive and exact; a forced
//! failure (one iteration per solve) names the direction by its `n`, leaves the converged
//! state as it was and replays with the default cap through every invariant.

use std::f64::consts::PI;

use gma_hardcases::{LawAudit, PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::{Direction, Grid, Homogenizer, SphereReduction};
use gma_kinematics::Sym3;
use gma_law::{EffectSet, Full, GmaLaw, PairLaw, PairState};
use gma_solver::{Quantity, SolidStage};
use proptest::prelude::*;

use crate::c02_damage_near_one::brittle;
use crate::c12_randomised::{cases, grid_case, log_uniform, params};
use crate::common::{
    SolidHistory, full, lebedev, max_of, solid_checked, state_difference, toyoura,
};
use crate::s01_space_suite::{axial, oed};

/// `t` times `g`.
fn scaled(g: &Sym3, t: f64) -> Sym3 {
    Sym3::new(g.components().map(|x| t * x))
}

#[test]
fn the_six_point_rule_is_right_on_second_moments_and_wrong_on_fourth() {
    type Linear = EffectSet<true, false, false, false, false>;
    let mut p = toyoura();
    p.k_nn = 0.0;
    let six = lebedev(6, SphereReduction::Full);
    let fine = lebedev(5810, SphereReduction::Octant);
    let c = six.density() * p.l * p.l;
    let mut stats = Stats::default();
    // Linear springs: the closed forms of the 6-point sum against §10.3's constants.
    let law = GmaLaw::<Linear>::new(p).unwrap();
    let mut audit = PointAudit::new(Homogenizer::new(&law, &six));
    let g = -0.01;
    let oedometric = audit.step_to(&oed(g)).unwrap_or_else(|v| panic!("{v}"));
    let shear = audit.step_to(&Sym3::new([0.0, 0.0, 0.0, g, 0.0, 0.0])).unwrap();
    let iso = audit.step_to(&Sym3::new([g, g, g, 0.0, 0.0, 0.0])).unwrap();
    stats.merge(audit.stats());
    let m_exact = 4.0 * PI / 15.0 * c * (3.0 * p.k_c + 8.0 * p.k_tau);
    let mu_exact = 4.0 * PI / 15.0 * c * (p.k_c + 6.0 * p.k_tau);
    assert!(rel(oedometric.stress.xx, 4.0 * PI / 3.0 * c * p.k_c * g) < 1e-14);
    assert_eq!((oedometric.stress.yy, oedometric.stress.zz), (0.0, 0.0), "K0 = 0 exactly");
    assert!(rel(shear.stress.xy, 16.0 * PI / 3.0 * c * p.k_tau * g) < 1e-14);
    assert!(shear.stress.xx.abs() < 1e-14 * shear.stress.xy.abs());
    // Right: the bulk modulus K = (4π/9)ρL²k_c, S = 3K G under G = g I.
    assert!(rel(iso.stress.xx, 3.0 * 4.0 * PI / 9.0 * c * p.k_c * g) < 1e-14);
    let (m_ratio, mu_ratio) =
        (oedometric.stress.xx / (m_exact * g), shear.stress.xy / (2.0 * mu_exact * g));
    // 5k_c/(3k_c + 8k_τ) and 10k_τ/(k_c + 6k_τ).
    assert!(rel(m_ratio, 5.0 * p.k_c / (3.0 * p.k_c + 8.0 * p.k_tau)) < 1e-14);
    assert!(rel(mu_ratio, 10.0 * p.k_tau / (p.k_c + 6.0 * p.k_tau)) < 1e-14);

    // The full law: isotropic compression equals the fine rule (every direction has the
    // same state, and both rules integrate n⊗n exactly); oedometric S11 is the axial
    // direction's force alone.
    let law = full(p);
    let iso_path: Vec<Sym3> = linspace(0.0, -0.05, 25)[1..]
        .iter()
        .map(|&x| Sym3::new([x, x, x, 0.0, 0.0, 0.0]))
        .collect();
    let oed_path: Vec<Sym3> = linspace(0.0, -0.05, 25)[1..].iter().map(|&x| oed(x)).collect();
    let run = |grid: &gma_homogenizer::SolidGrid, path: &[Sym3], stats: &mut Stats| {
        let mut a = PointAudit::new(Homogenizer::new(&law, grid));
        let h = *a.path(path).unwrap_or_else(|v| panic!("{v}")).last().unwrap();
        stats.merge(a.stats());
        h.stress
    };
    let (iso6, iso_fine) = (run(&six, &iso_path, &mut stats), run(&fine, &iso_path, &mut stats));
    let (oed6, oed_fine) = (run(&six, &oed_path, &mut stats), run(&fine, &oed_path, &mut stats));
    let iso_error = rel(iso6.xx, iso_fine.xx).max(rel(iso6.zz, iso_fine.zz));
    let mut one = LawAudit::new(&law);
    for &x in &linspace(0.0, -0.05, 25)[1..] {
        one.step(p.l * x, 0.0).unwrap_or_else(|v| panic!("{v}"));
    }
    let n = law.response(one.state(), -0.05 * p.l, 0.0).normal_force;
    stats.merge(one.stats());
    let axial_error = rel(oed6.xx, 4.0 * PI / 3.0 * six.density() * p.l * n);
    let (k0_6, k0_fine) = (oed6.yy / oed6.xx, oed_fine.yy / oed_fine.xx);
    eprintln!(
        "6-point rule: linear M/M_exact {m_ratio:.4}, μ/μ_exact {mu_ratio:.4}, K0 0 vs {:.4}; \
         full law: isotropic vs 5810 {iso_error:.1e}, oedometric S11 {:.4} of 5810's, \
         K0 {k0_6} vs {k0_fine:.4}, S11 vs the axial direction's force {axial_error:.1e}",
        (p.k_c - 4.0 * p.k_tau) / (3.0 * p.k_c + 8.0 * p.k_tau),
        oed6.xx / oed_fine.xx
    );
    assert!(iso_error < 1e-13, "isotropic: {iso6:?} vs {iso_fine:?}");
    assert!(axial_error < 1e-14 && k0_6 == 0.0 && k0_fine > 0.1);
    assert!((oed6.xx / oed_fine.xx - 1.0).abs() > 0.1, "the 6-point rule is not that good");
    log_case("s02 six-point rule", &stats, "");
}

/// Over the steps of stage `stage` of a replayed history: the directions that cross the
/// tension switch (`u_el` changes sign in a step), the direction-steps that cross it, and the
/// direction-steps that end within `α` of it (`|u_el| < α`, the width of the switch).
fn near_the_switch(
    law: &GmaLaw<Full>,
    grid: &gma_homogenizer::SolidGrid,
    h: &SolidHistory,
    stage: usize,
) -> (usize, usize, usize, Stats) {
    let (l, alpha) = (law.pair_length(), law.params().alpha);
    let u_el =
        |node: &gma_homogenizer::Node<gma_kinematics::UnitVector>, st: &PairState, g: &Sym3| {
            let (u, uts) = node.direction.pair_displacements(g, l);
            law.response(st, u, uts).u_el
        };
    let (mut crossed, mut crossings, mut within) = (vec![false; grid.len()], 0, 0);
    let mut audit = PointAudit::new(Homogenizer::new(law, grid));
    let mut k = 0;
    audit
        .replay_observed(h, |a, old| {
            k += 1;
            if h.points[k].stage != stage {
                return;
            }
            let before = h.points[k - 1].strain;
            for (i, ((node, st), o)) in grid.nodes().iter().zip(a.states()).zip(old).enumerate() {
                let (now, was) = (u_el(node, st, a.strain()), u_el(node, o, &before));
                if now * was < 0.0 {
                    crossed[i] = true;
                    crossings += 1;
                }
                within += usize::from(now.abs() < alpha);
            }
        })
        .unwrap_or_else(|v| panic!("{v}"));
    (crossed.iter().filter(|&&c| c).count(), crossings, within, *audit.stats())
}

#[test]
fn shear_dominated_paths_with_many_directions_near_the_tension_switch() {
    let law = full(toyoura());
    let iso = SolidStage::isotropic(100.0, 2e-3);
    let mut stats = Stats::default();
    for (name, grid, stage) in [
        (
            "simple shear",
            lebedev(302, SphereReduction::Antipodal),
            SolidStage::simple_shear(0.05, 1e-3),
        ),
        (
            "triaxial extension",
            lebedev(302, SphereReduction::Octant),
            SolidStage::drained_triaxial(0.2, 2e-4).until(Quantity::SigmaKpa(0), 0.0),
        ),
    ] {
        let (h, _, s) = solid_checked(&law, &grid, &[iso.clone(), stage]);
        stats.merge(&s);
        let (directions, crossings, within, s) = near_the_switch(&law, &grid, &h, 1);
        stats.merge(&s);
        let end = h.points.last().unwrap();
        let steps = h.stage(1).len();
        eprintln!(
            "{name} (Lebedev 302, {} nodes, {steps} steps): {directions} directions cross the switch \
             ({crossings} crossings), {within} direction-steps within α of it; end q = {:.2} kPa, \
             S12 = {:.3e} Pa",
            grid.len(),
            end.q_kpa,
            end.stress.xy
        );
        assert!(directions * 4 >= grid.len(), "{name}: only {directions} directions cross");
    }
    log_case("s02 shear-dominated paths", &stats, "");
}

#[test]
fn a_giant_step_along_a_general_strain_equals_a_thousand() {
    let law = full(toyoura());
    let grid = lebedev(302, SphereReduction::Antipodal);
    let end = Sym3::new([-0.08, 0.02, 0.01, 0.03, -0.02, 0.015]);
    let mut one = PointAudit::new(Homogenizer::new(&law, &grid));
    let mut many = PointAudit::new(Homogenizer::new(&law, &grid));
    let h1 = one.step_to(&end).unwrap_or_else(|v| panic!("{v}"));
    let path: Vec<Sym3> = linspace(0.0, 1.0, 1000)[1..].iter().map(|&t| scaled(&end, t)).collect();
    let hm = *many.path(&path).unwrap_or_else(|v| panic!("{v}")).last().unwrap();
    let ds = state_difference(one.states(), many.states());
    let scale = hm.stress.components().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dstress = h1
        .stress
        .components()
        .iter()
        .zip(hm.stress.components())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / scale));
    let damaged = max_of(one.states(), PairState::d_eta);
    eprintln!(
        "3D giant general step: state {ds:.2e}, stress {dstress:.2e}, max D_eta {damaged:.3}"
    );
    assert!(ds < 1e-9 && dstress < 1e-9 && damaged > 0.01);
    let mut stats = *one.stats();
    stats.merge(many.stats());
    log_case("s02 giant step (general 3D strain)", &stats, &format!("state {ds:.1e}"));
}

#[test]
fn near_full_damage_in_space_keeps_one_minus_d() {
    type NoPlasticity = EffectSet<true, true, true, true, false>;
    let grid = lebedev(110, SphereReduction::Octant);
    let stages = [
        SolidStage::oedometric(-0.45, 5e-3),
        SolidStage::oedometric(0.0, 5e-3).until(Quantity::Stress(0), 0.0),
    ];
    let mut stats = Stats::default();
    let min = |s: &[PairState], f: fn(&PairState) -> f64| -max_of(s, |x| -f(x));
    // The full law with B_c = 0.006 L: 1 − D_τ goes far below ε.
    let (h, states, s) = solid_checked(&full(brittle()), &grid, &stages);
    stats.merge(&s);
    let tau = min(&states, |x| x.one_minus_d_tau);
    assert!(h.stage(0)[1..].iter().all(|q| q.stress.xx < 0.0), "S11 compressive while loading");
    // No plasticity and B_c a thousand times smaller: D_η within 1e-6 of 1.
    let mut p = brittle();
    p.b_c *= 1e-3;
    p.b_t = 0.1 * p.b_c;
    let (h2, states2, s) = solid_checked(&GmaLaw::<NoPlasticity>::new(p).unwrap(), &grid, &stages);
    stats.merge(&s);
    let eta = min(&states2, |x| x.one_minus_d_eta);
    let axial_eta = states2[axial(&grid)].one_minus_d_eta;
    eprintln!(
        "3D near-full damage: full law min 1 - D_tau {tau:.3e}; no plasticity min 1 - D_eta {eta:.3e} \
         (axial {axial_eta:.3e}), residual G11 {:.4}",
        h2.stage_end(1).strain.xx
    );
    assert!(tau > 0.0 && tau < 1e-15, "1 - D_tau = {tau:e}");
    assert!(eta > 0.0 && eta < 1e-6, "1 - D_eta = {eta:e}");
    assert!(h2.stage(0)[1..].iter().all(|q| q.stress.xx < 0.0));
    log_case("s02 near-full damage (3D)", &stats, &format!("1-D_eta {eta:.2e}, 1-D_tau {tau:.2e}"));
}

/// A path of general 3D strains: increments of sizes 1e-7 to 0.03 in random components and
/// signs, the normal components kept in `[−0.3, 0.05]` and the shears in `[−0.05, 0.05]` (so
/// that `C = I + 2G` stays positive definite).
fn strain_path_3d() -> impl Strategy<Value = Vec<Sym3>> {
    prop::collection::vec((0..6usize, prop::bool::ANY, log_uniform(-7.0, -1.5)), 1..30).prop_map(
        |incs| {
            let mut c = [0.0f64; 6];
            incs.into_iter()
                .map(|(i, up, dg)| {
                    let (lo, hi) = if i < 3 { (-0.3, 0.05) } else { (-0.05, 0.05) };
                    c[i] = (c[i] + if up { dg } else { -dg }).clamp(lo, hi);
                    Sym3::new(c)
                })
                .collect()
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn a_sphere_grid_keeps_every_invariant(
        p in params(),
        path in strain_path_3d(),
        points in prop::sample::select(vec![6usize, 14, 26]),
    ) {
        let law = GmaLaw::<Full>::new(p).unwrap();
        let grid = lebedev(points, SphereReduction::Antipodal);
        grid_case(&law, &grid, &path, "s02 randomised (sphere)")?;
    }
}

#[test]
fn a_forced_failure_in_space_names_the_direction_and_replays() {
    // The failure path in space: a law capped at one iteration per scalar solve.
    let p = toyoura();
    let capped = full(p).with_max_iterations(1);
    let law = full(p);
    let grid = lebedev(110, SphereReduction::Octant);
    let material = Homogenizer::new(&capped, &grid);
    let mut point =
        gma_solver::SolidPoint::new(&material, crate::common::E0).unwrap().with_max_cuts(3);
    let err = point.run(&[SolidStage::oedometric(-0.1, 1e-2)]).unwrap_err();
    eprintln!("forced failure in space: {err}");
    let message = err.to_string();
    let gma_solver::SolidError::StepFailed { stage, step, cuts, source, .. } = err else {
        panic!("expected a step failure, got {err:?}");
    };
    assert_eq!((stage, cuts, step), (0, 3, point.steps() + 1));
    let gma_homogenizer::StepError::SphereDirection { index, n, source } = source else {
        panic!("expected a direction of the sphere, got {source:?}");
    };
    assert_eq!(n, grid.nodes()[index].direction.vector());
    let gma_law::LawError::KktNotConverged { iterations, residual, u_eta, u_tau, state, .. } =
        *source
    else {
        panic!("expected a KKT failure");
    };
    assert!(iterations == 1 && residual.is_finite() && residual > 0.0);
    // Nothing half-applied: the reported state is the point's converged one.
    assert_eq!(state, *point.states().pair(index));
    assert!(message.contains("halvings") && message.contains("iterations"), "{message}");
    // Replayed with the default cap from that state, the update passes every invariant.
    let (new, r) = law.update(&state, u_eta, u_tau * u_tau).unwrap();
    let site = gma_hardcases::Site { step, direction: Some((index, gma_hardcases::At::Vector(n))) };
    let kkt = gma_hardcases::check_direction(&law, site, &state, &new, u_eta, u_tau * u_tau, &r)
        .unwrap_or_else(|v| panic!("{v}"));
    let mut one = LawAudit::from_state(&law, state);
    one.step(u_eta, u_tau * u_tau).unwrap();
    log_case("s02 failure path (3D replay)", one.stats(), &format!("replayed KKT {kkt:.2e}"));
}
