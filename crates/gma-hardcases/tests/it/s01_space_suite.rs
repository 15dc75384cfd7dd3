//! The suite's cases in space (`docs/model.md` §10, beyond the paper; `docs/hard-cases.md`,
//! "In space"): the cases of the plane that have a 3D meaning, on Lebedev rules, every
//! direction of every step checked with the plane's invariants (the independent KKT
//! transcription included), material-point histories replayed bit for bit.
//!
//! Asserts, case by case: the sharp switch converges at first order in `α` on an oedometric
//! cycle with S11 = 0 stops, whose stop is exact (the unloading tail); in tension the axial
//! direction's state equals the plane's vertical direction (the same `u_η`, `u_τ = 0`) and
//! damages more than in compression; linear springs give the isotropic constants of §10.3 on
//! a general strain, and with compression plasticity each direction's `λ_c` its closed form;
//! many cycles shake down; the rules converge to the 5810-point rule; tiny steps equal one
//! step, a small reversal is elastic and a huge reversing step equals 500; both plastic variables become active together near
//! the convexity limit; a stage to a normal strain at or below −1/2 (det F ≤ 0) and a NaN
//! strain are refused, and the octant reduction refuses a shear strain.

use gma_hardcases::{PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::{Direction, Grid, Homogenizer, SolidGrid, SphereReduction, StepError};
use gma_kinematics::Sym3;
use gma_law::{EffectSet, Effects, GmaLaw, PairState};
use gma_solver::{Quantity, SolidError, SolidPoint, SolidStage};

use crate::c10_coupled_plasticity::coupled;
use crate::common::{
    E0, full, lebedev, max_of, quadrant, solid_checked, state_difference, toyoura,
};

/// The oedometric strain of axial Green strain `g11` (compression negative).
pub(crate) fn oed(g11: f64) -> Sym3 {
    Sym3::new([g11, 0.0, 0.0, 0.0, 0.0, 0.0])
}

/// The index of the computed node closest to the axis 1.
pub(crate) fn axial(grid: &SolidGrid) -> usize {
    let n1 = |i: usize| grid.nodes()[i].direction.vector()[0].abs();
    (0..grid.len()).max_by(|&a, &b| n1(a).total_cmp(&n1(b))).expect("a grid has nodes")
}

/// An audit of `law` on `grid` after an oedometric loading to `g11` in `n` checked steps.
fn loaded<'a, E: Effects>(
    law: &'a GmaLaw<E>,
    grid: &'a SolidGrid,
    g11: f64,
    n: usize,
) -> PointAudit<'a, E, SolidGrid> {
    let mut audit = PointAudit::new(Homogenizer::new(law, grid));
    let path: Vec<Sym3> = linspace(0.0, g11, n)[1..].iter().map(|&g| oed(g)).collect();
    audit.path(&path).unwrap_or_else(|v| panic!("{v}"));
    audit
}

/// From `one`'s converged state, one step to the oedometric `G11 = to` against `n` steps to
/// it from the same state, both checked: the many-step audit, the difference of the states
/// ([`state_difference`]) and that of the stress components over the largest.
fn one_against_many<'a, E: Effects>(
    one: &mut PointAudit<'a, E, SolidGrid>,
    to: f64,
    n: usize,
) -> (PointAudit<'a, E, SolidGrid>, f64, f64) {
    let from = *one.strain();
    let mut many = PointAudit::from_states(*one.homogenizer(), one.states().to_vec(), from);
    let h1 = one.step_to(&oed(to)).unwrap_or_else(|v| panic!("{v}"));
    let path: Vec<Sym3> = linspace(from.xx, to, n)[1..].iter().map(|&g| oed(g)).collect();
    let hm = *many.path(&path).unwrap_or_else(|v| panic!("{v}")).last().unwrap();
    let ds = state_difference(one.states(), many.states());
    let (a, b) = (h1.stress.components(), hm.stress.components());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (many, ds, (0..6).map(|i| (a[i] - b[i]).abs() / scale).fold(0.0, f64::max))
}

/// Successive relative changes of a quantity over a list of runs.
fn changes(v: &[f64]) -> Vec<f64> {
    v.windows(2).map(|w| rel(w[0], w[1])).collect()
}

#[test]
fn sharp_switch_converges_in_alpha_and_the_unloading_stop_is_exact() {
    let grid = lebedev(302, SphereReduction::Octant);
    let stages = [
        SolidStage::oedometric(-0.1, 5e-3),
        SolidStage::oedometric(0.0, 5e-3).until(Quantity::Stress(0), 0.0),
        SolidStage::oedometric(-0.1, 5e-3),
        SolidStage::oedometric(0.0, 5e-3).until(Quantity::Stress(0), 0.0),
    ];
    let mut stats = Stats::default();
    let (mut peaks, mut residuals, mut worst_tail) = (Vec::new(), Vec::new(), 0.0f64);
    for k in 2..=9 {
        let mut p = toyoura();
        p.alpha = 10f64.powi(-k) * p.l;
        let (h, _, s) = solid_checked(&full(p), &grid, &stages);
        stats.merge(&s);
        let peak = h.stage_end(0).stress.xx;
        for stop in [1, 3] {
            let end = h.stage_end(stop);
            worst_tail = worst_tail.max(end.stress.xx.abs() / peak.abs());
            assert!(end.k0.is_none(), "K0 at S11 = 0 is undefined: {:?}", end.k0);
        }
        // K0 present and finite wherever σ11 is not negligible (1e-6 of its largest value;
        // the history leaves it out below 1e-9 of the peak so far).
        let top = h.points.iter().fold(0.0f64, |m, q| m.max(q.sigma_kpa.xx.abs()));
        assert!(
            h.points[1..]
                .iter()
                .filter(|q| q.sigma_kpa.xx.abs() > 1e-6 * top)
                .all(|q| q.k0.is_some_and(f64::is_finite))
        );
        peaks.push(peak);
        residuals.push(h.stage_end(1).strain.xx);
    }
    let (dp, dr) = (changes(&peaks), changes(&residuals));
    eprintln!(
        "3D sharp switch: changes of the peak S11 {}, of the residual G11 {}, worst |S11|/peak at the stops {worst_tail:.2e}",
        gma_hardcases::sci(&dp),
        gma_hardcases::sci(&dr)
    );
    // First order in α: from α = 1e-4 L on, each decade shrinks the change about tenfold.
    for w in dp[2..].windows(2).chain(dr[2..].windows(2)) {
        assert!(w[1] / w[0] > 0.05 && w[1] / w[0] < 0.2, "{w:?}");
    }
    assert!(worst_tail <= 1e-10);
    log_case("s01 sharp switch (3D)", &stats, &format!("|S11|/peak at stops {worst_tail:.1e}"));
}

#[test]
fn giant_step_in_oedometric_compression_equals_a_thousand() {
    let law = full(toyoura());
    let grid = lebedev(302, SphereReduction::Octant);
    let mut one = PointAudit::new(Homogenizer::new(&law, &grid));
    let (many, ds, dstress) = one_against_many(&mut one, -0.1, 1000);
    eprintln!("3D giant oedometric step: state {ds:.2e}, stress {dstress:.2e}");
    assert!(ds < 1e-9 && dstress < 1e-9);
    let mut stats = *one.stats();
    stats.merge(many.stats());
    log_case("s01 giant step (3D oedometric)", &stats, &format!("state {ds:.1e}"));
}

#[test]
fn tension_axial_direction_is_the_planes_vertical_one_and_damages_more() {
    let law = full(toyoura());
    let grid = lebedev(302, SphereReduction::Octant);
    let plane = quadrant(72);
    let i = axial(&grid);
    let mut stats = Stats::default();
    let mut ratios = Vec::new();
    for g in [0.01, 0.02, 0.05] {
        let mut run = |sign: f64| {
            let mut a = PointAudit::new(Homogenizer::new(&law, &grid));
            let mut b = PointAudit::new(Homogenizer::new(&law, &plane));
            let path = linspace(0.0, sign * g, 50);
            let h = a.path(&path[1..].iter().map(|&x| oed(x)).collect::<Vec<_>>()).unwrap();
            // The plane's vertical direction (the last node of the quadrant) under G22 = x.
            b.vertical_path(&path[1..].iter().map(|x| -x).collect::<Vec<_>>()).unwrap();
            let (s3, s2) = (a.states()[i], *b.states().last().unwrap());
            let d = rel(s3.tan_d_eta, s2.tan_d_eta)
                .max(rel(s3.lambda_c, s2.lambda_c))
                .max(rel(s3.lambda_t, s2.lambda_t));
            assert!(d < 1e-12, "axial vs vertical: {s3:?} vs {s2:?}");
            stats.merge(a.stats());
            stats.merge(b.stats());
            (s3, h.last().unwrap().stress.xx, max_of(a.states(), PairState::d_eta))
        };
        let (ext, s11_ext, d_ext) = run(1.0);
        let (comp, _, d_comp) = run(-1.0);
        assert!(s11_ext > 0.0, "extension gives tensile S11: {s11_ext}");
        assert!(d_ext > 2.0 * d_comp, "extension damages more: {d_ext} vs {d_comp}");
        ratios.push(ext.tan_d_eta / comp.tan_d_eta);
    }
    eprintln!("3D tension: axial tan(πD/2) extension/compression {}", gma_hardcases::sci(&ratios));
    assert!(ratios.iter().all(|&r| r > 5.0));
    log_case("s01 tension (3D)", &stats, "");
}

#[test]
fn linear_springs_give_the_isotropic_constants_and_plastic_closed_form() {
    type Linear = EffectSet<true, false, false, false, false>;
    type PlasticLinear = EffectSet<true, false, false, false, true>;
    let mut p = toyoura();
    p.k_nn = 0.0;
    let grid = lebedev(50, SphereReduction::Full);
    let c = 4.0 * std::f64::consts::PI / 15.0 * grid.density() * p.l * p.l;
    let (lambda, mu) = (c * (p.k_c - 4.0 * p.k_tau), c * (p.k_c + 6.0 * p.k_tau));
    let law = GmaLaw::<Linear>::new(p).unwrap();
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let direction = Sym3::new([-0.3, 0.1, -0.05, 0.04, -0.07, 0.02]);
    let mut worst: f64 = 0.0;
    for t in linspace(0.0, 1.0, 20).into_iter().skip(1) {
        let g = Sym3::new(direction.components().map(|x| t * x));
        let h = audit.step_to(&g).unwrap_or_else(|v| panic!("{v}"));
        // S = λ tr(G) I + 2μ G, component by component (the first three are normal).
        let want = g.components().map(|x| 2.0 * mu * x);
        let want: Vec<f64> =
            (0..6).map(|i| want[i] + if i < 3 { lambda * g.trace() } else { 0.0 }).collect();
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in h.stress.components().iter().zip(&want) {
            worst = worst.max((a - b).abs() / scale);
        }
    }
    eprintln!("3D linear springs: worst deviation from S = λ tr(G) I + 2μ G: {worst:.2e}");
    assert!(worst < 1e-13);
    let mut stats = *audit.stats();

    let law = GmaLaw::<PlasticLinear>::new(p).unwrap();
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let (mut worst, mut yielded) = (0.0f64, 0);
    for t in linspace(0.0, 1.4, 40).into_iter().skip(1) {
        let g = Sym3::new(direction.components().map(|x| t * x));
        audit.step_to(&g).unwrap_or_else(|v| panic!("{v}"));
        for (node, st) in grid.nodes().iter().zip(audit.states()) {
            let (u, _) = node.direction.pair_displacements(&g, p.l);
            let lc = ((-p.k_c * u - p.sigma_c) / (p.k_c + 2.0 * p.sigma_cc)).max(0.0);
            worst = worst.max((st.lambda_c - lc).abs() / p.l);
            yielded += usize::from(st.lambda_c > 0.0);
        }
    }
    eprintln!(
        "3D plastic linear springs: worst |λ_c − closed form|/L {worst:.2e}, {yielded} yielded"
    );
    assert!(yielded > 0 && worst < 1e-13);
    stats.merge(audit.stats());
    log_case("s01 linear springs (3D)", &stats, "");
}

#[test]
fn many_cycles_shake_down() {
    let law = full(toyoura());
    let grid = lebedev(110, SphereReduction::Octant);
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let to = |a: f64, b: f64| linspace(a, b, 10)[1..].iter().map(|&g| oed(g)).collect::<Vec<_>>();
    audit.path(&to(0.0, -0.1)).unwrap_or_else(|v| panic!("{v}"));
    let mut peaks = Vec::new();
    for cycle in 0..100 {
        audit.path(&to(-0.1, -0.015)).unwrap_or_else(|v| panic!("cycle {cycle}: {v}"));
        let h = audit.path(&to(-0.015, -0.1)).unwrap_or_else(|v| panic!("cycle {cycle}: {v}"));
        peaks.push(h.last().unwrap().stress.xx);
    }
    let dp = changes(&peaks);
    let u_pl = max_of(audit.states(), |s| (s.lambda_t - s.lambda_c).abs());
    eprintln!(
        "3D 100 cycles: peak change {:.2e} (1→2), {:.2e} (50→51), {:.2e} (99→100); max |u_pl| {u_pl:.2e} m",
        dp[0], dp[49], dp[98]
    );
    assert!(dp[98] < 1e-3 * dp[0], "no shakedown: {:e} vs {:e}", dp[98], dp[0]);
    assert!(dp[98] <= dp[49] && dp[49] <= dp[0]);
    assert!(u_pl < 0.1 * law.params().l);
    log_case("s01 many cycles (3D)", audit.stats(), "");
}

#[test]
fn lebedev_rules_converge_to_the_finest() {
    let law = full(toyoura());
    let path: Vec<Sym3> = linspace(0.0, -0.05, 25)[1..].iter().map(|&g| oed(g)).collect();
    let stress = |points: usize, stats: &mut Stats| {
        let grid = lebedev(points, SphereReduction::Octant);
        let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
        let h = *audit.path(&path).unwrap_or_else(|v| panic!("{points}: {v}")).last().unwrap();
        stats.merge(audit.stats());
        h.stress
    };
    let mut stats = Stats::default();
    let reference = stress(5810, &mut stats);
    let mut errors = Vec::new();
    for points in [26, 50, 110, 302, 590, 1202] {
        let s = stress(points, &mut stats);
        errors.push(rel(s.xx, reference.xx).max((s.yy - reference.yy).abs() / reference.xx.abs()));
    }
    eprintln!("3D rules 26, 50, 110, 302, 590, 1202 vs 5810: {}", gma_hardcases::sci(&errors));
    // Not monotone (302 is worse than 110 here), but every rule from 50 points on is within
    // 5e-4 and the default rule (590) and the next within 1e-5.
    assert!(errors[0] > 1e-2 && errors[1..].iter().all(|&e| e < 5e-4), "{errors:?}");
    assert!(errors[4] < 1e-5 && errors[5] < 1e-5, "{errors:?}");
    log_case("s01 rules (3D)", &stats, "");
}

#[test]
fn tiny_steps_equal_one_and_a_small_reversal_is_elastic() {
    let law = full(toyoura());
    let grid = lebedev(110, SphereReduction::Octant);
    let mut one = loaded(&law, &grid, -0.05, 50);
    let (many, ds, dstress) = one_against_many(&mut one, -0.05 - 1e-6, 1000);
    let h1 = one.homogenizer().evaluate(one.strain(), one.states());
    // Reversal: 1e-5 back is elastic; returning restores state and stress.
    let at = one.states().to_vec();
    one.step_to(&oed(-0.05 - 1e-6 + 1e-5)).unwrap();
    assert_eq!(one.states(), &at[..], "a reversal of 1e-5 moved an internal variable");
    let back = one.step_to(&oed(-0.05 - 1e-6)).unwrap();
    let restore = rel(back.stress.xx, h1.stress.xx).max(rel(back.stress.yy, h1.stress.yy));
    eprintln!(
        "3D tiny steps: state {ds:.2e}, stress {dstress:.2e}; reversal restores S to {restore:.1e}"
    );
    assert!(ds < 1e-9 && dstress < 1e-9 && restore < 1e-14);
    let mut stats = *one.stats();
    stats.merge(many.stats());
    log_case("s01 tiny steps (3D)", &stats, "");
}

#[test]
fn both_plastic_variables_act_together_near_the_convexity_limit() {
    let law = full(coupled(0.999));
    let grid = lebedev(110, SphereReduction::Octant);
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    // The one-direction path of the plane's case 10 for the axial direction: stretched to
    // u_η = 0.1 L, then compressed through zero to −0.1 L.
    let mut path = linspace(0.0, 0.1, 100);
    path.extend(linspace(0.1, -0.1, 400));
    let mut both = 0;
    for g in &path[1..] {
        let old = audit.states().to_vec();
        audit.step_to(&oed(*g)).unwrap_or_else(|v| panic!("{v}"));
        both += old
            .iter()
            .zip(audit.states())
            .filter(|(o, n)| n.lambda_t > o.lambda_t && n.lambda_c > o.lambda_c)
            .count();
    }
    eprintln!(
        "3D coupled plasticity at 0.999 of the limit: {both} direction-steps with both active"
    );
    assert!(both > 0);
    log_case("s01 coupled plasticity (3D)", audit.stats(), "");
}

#[test]
fn deformation_limits_and_bad_strains_are_refused() {
    let law = full(toyoura());
    let grid = lebedev(110, SphereReduction::Octant);
    // Near the limit G11 → −1/2 (det F → 0): finite and checked.
    let (h, _, stats) = solid_checked(&law, &grid, &[SolidStage::oedometric(-0.499, 5e-3)]);
    let end = h.points.last().unwrap();
    assert!(end.stress.is_finite() && end.sigma_kpa.is_finite());
    eprintln!("3D to G11 = -0.499: S11 = {:.3e} Pa in {} steps", end.stress.xx, h.points.len() - 1);
    for g11 in [-0.5, -0.75] {
        let material = Homogenizer::new(&law, &grid);
        let err = SolidPoint::new(&material, E0)
            .unwrap()
            .run(&[SolidStage::oedometric(g11, 5e-3)])
            .unwrap_err();
        eprintln!("G11 = {g11}: {err}");
        assert!(matches!(err, SolidError::InvalidStage { stage: 0, value, .. } if value == g11));
        assert!(err.to_string().contains("expected a normal strain G > -0.5"), "{err}");
    }
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let nan = audit.step_to(&oed(f64::NAN)).unwrap_err();
    assert!(
        matches!(&nan, gma_hardcases::Violation::StepFailed { source, .. }
        if matches!(**source, StepError::NonFiniteStrain3 { .. })),
        "{nan}"
    );
    let shear = audit.step_to(&Sym3::new([0.0, 0.0, 0.0, 1e-3, 0.0, 0.0])).unwrap_err();
    assert!(
        matches!(&shear, gma_hardcases::Violation::StepFailed { source, .. }
        if matches!(**source, StepError::OctantBroken { component: "G12", .. })),
        "{shear}"
    );
    log_case("s01 deformation limits (3D)", &stats, "");
}

#[test]
fn a_huge_reversing_step_equals_five_hundred() {
    // From G11 = −0.1 straight back to −0.015 (tension plasticity active) against 500 steps.
    let law = full(toyoura());
    let grid = lebedev(110, SphereReduction::Octant);
    let mut one = loaded(&law, &grid, -0.1, 50);
    let before = one.states().to_vec();
    let (many, ds, dstress) = one_against_many(&mut one, -0.015, 500);
    let plastic = before.iter().zip(one.states()).filter(|(o, n)| n.lambda_t > o.lambda_t).count();
    eprintln!(
        "3D huge reversal: state {ds:.2e}, stress {dstress:.2e}, λ_t grew in {plastic} directions"
    );
    assert!(plastic > 0 && ds < 1e-9 && dstress < 1e-9);
    let mut stats = *one.stats();
    stats.merge(many.stats());
    log_case("s01 huge reversal (3D)", &stats, &format!("state {ds:.1e}"));
}
