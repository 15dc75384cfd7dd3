//! The material point in space (`docs/model.md` §10.6): the recipes against closed forms of
//! linear springs, the conditions each recipe promises (σ2 = σ3, εv = 0, constant p) held
//! under every effect, exact stops, cycles, the octant reduction against the full rule, the
//! plane model as the space model on a great circle, and the refusals of bad stages.

use gma_homogenizer::{
    Homogenizer, LawMaterial, Material, OrientationGrid, PAPER_THICKNESS, Reduction, SolidGrid,
    SphereGrid, SphereNode, SphereReduction,
};
use gma_kinematics::Sym3;
use gma_law::{EffectSet, Full, GmaLaw, Params, Specimen};
use gma_solver::{
    Condition, Control, Geometry, Measure, MixedPoint, MixedStage, PathStage, Quantity, SolidError,
    SolidField, SolidHistoryPoint, SolidPoint, SolidStage, Target,
};

type Linear = EffectSet<false, false, false, false, false>;

const E0: f64 = 0.8;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn lebedev(points: usize, reduction: SphereReduction) -> SolidGrid {
    SolidGrid::with_default_density(SphereGrid::lebedev(points, reduction).unwrap())
}

fn material<E: gma_law::Effects>(grid: SolidGrid) -> LawMaterial<GmaLaw<E>, SolidGrid> {
    LawMaterial::new(GmaLaw::<E>::new(Specimen::Toyoura.params()).unwrap(), grid)
}

/// The Lamé constants of linear springs on the sphere (`docs/model.md` §10.3).
fn lame(p: &Params, density: f64) -> (f64, f64) {
    let c = 4.0 * std::f64::consts::PI / 15.0 * density * p.l * p.l;
    (c * (p.k_c - 4.0 * p.k_tau), c * (p.k_c + 6.0 * p.k_tau))
}

fn last(
    h: &gma_solver::History<SolidHistoryPoint, gma_kinematics::UnitVector>,
) -> SolidHistoryPoint {
    *h.points.last().unwrap()
}

#[test]
fn linear_springs_follow_the_isotropic_closed_form_in_every_recipe() {
    let p = Specimen::Toyoura.params();
    let grid = lebedev(50, SphereReduction::Antipodal);
    let (lambda, mu) = lame(&p, grid.density());
    let m = material::<Linear>(grid);

    // Oedometric: S22/S11 = λ/(λ + 2μ) = (k_c − 4k_τ)/(3k_c + 8k_τ), the history's K0 the
    // Cauchy ratio S22 / ((1 + 2G11) S11).
    let mut point = SolidPoint::new(&m, E0).unwrap();
    let end = last(&point.run(&[SolidStage::oedometric(-0.01, 1e-3)]).unwrap());
    let k0 = (p.k_c - 4.0 * p.k_tau) / (3.0 * p.k_c + 8.0 * p.k_tau);
    assert!(rel(lambda / (lambda + 2.0 * mu), k0) < 1e-14);
    assert!(rel(end.stress.yy / end.stress.xx, k0) < 1e-12, "{}", end.stress.yy / end.stress.xx);
    assert!(rel(end.stress.xx, (lambda + 2.0 * mu) * -0.01) < 1e-12);
    let cauchy_k0 = end.stress.yy / ((1.0 - 0.02) * end.stress.xx);
    assert!(rel(end.k0.unwrap(), cauchy_k0) < 1e-12, "{:?} vs {cauchy_k0}", end.k0);

    // Isotropic compression by Cauchy pressure: S = 3K G and σ = S/√(1 + 2G), so
    // (3K G)² = p²(1 + 2G) with G < 0.
    let p_kpa = 200.0;
    let mut point = SolidPoint::new(&m, E0).unwrap();
    let end = last(&point.run(&[SolidStage::isotropic(p_kpa, 1e-3)]).unwrap());
    let (k3, pr) = (3.0 * lambda + 2.0 * mu, p_kpa * 1e3);
    // k3² G² − 2p² G − p² = 0.
    let g = (2.0 * pr * pr - ((2.0 * pr * pr).powi(2) + 4.0 * k3 * k3 * pr * pr).sqrt())
        / (2.0 * k3 * k3);
    for v in [end.strain.xx, end.strain.yy, end.strain.zz] {
        assert!(rel(v, g) < 1e-10, "G {v} vs {g}");
    }
    assert!(rel(end.p_kpa, p_kpa) < 1e-10 && end.q_kpa.abs() < 1e-10 * p_kpa);

    // Simple shear: S12 = 2μ G12, the normal stresses zero.
    let mut point = SolidPoint::new(&m, E0).unwrap();
    let end = last(&point.run(&[SolidStage::simple_shear(0.004, 1e-3)]).unwrap());
    assert!(rel(end.stress.xy, 2.0 * mu * 0.004) < 1e-12, "{}", end.stress.xy);
    assert!(end.stress.xx.abs() < 1e-12 * end.stress.xy.abs());
}

/// An isotropic compression to `p_kpa` followed by `stage`, with every effect on.
fn after_isotropic(grid: SolidGrid, p_kpa: f64, stages: &[SolidStage]) -> Vec<SolidHistoryPoint> {
    let m = material::<Full>(grid);
    let mut point = SolidPoint::new(&m, E0).unwrap();
    let mut all = vec![SolidStage::isotropic(p_kpa, 2e-3)];
    all.extend_from_slice(stages);
    point.run(&all).unwrap().points
}

#[test]
fn drained_triaxial_holds_the_cell_pressure_and_stops_on_q_exactly() {
    let stage = SolidStage::drained_triaxial(-0.2, 1e-3).until(Quantity::QKpa, 250.0);
    let points = after_isotropic(lebedev(110, SphereReduction::Octant), 100.0, &[stage]);
    let cell = points[1..].iter().find(|q| q.stage == 1).unwrap().sigma_kpa.yy;
    let mut steps = 0;
    for q in points.iter().filter(|q| q.stage == 1) {
        steps += 1;
        assert!(
            rel(q.sigma_kpa.yy, q.sigma_kpa.zz) < 1e-10,
            "σ2 {} σ3 {}",
            q.sigma_kpa.yy,
            q.sigma_kpa.zz
        );
        assert!(rel(q.sigma_kpa.yy, 100.0) < 1e-10, "cell pressure {}", q.sigma_kpa.yy);
        assert!(q.stress.xy == 0.0 && q.strain.xz == 0.0);
    }
    assert!(steps > 3 && rel(cell, 100.0) < 1e-10);
    let end = points.last().unwrap();
    assert!(rel(end.q_kpa, 250.0) < 1e-11, "q {}", end.q_kpa);
    assert!(rel(end.eta.unwrap(), end.q_kpa / end.p_kpa) < 1e-15);
    // Compression: the axial strain grows, p = 100 + q/3.
    assert!(end.eps1 > 0.0 && rel(end.p_kpa, 100.0 + 250.0 / 3.0) < 1e-10);
}

#[test]
fn undrained_triaxial_keeps_the_volume_and_constant_p_keeps_p() {
    let und = SolidStage::undrained_triaxial(-0.05, 1e-3).until(Quantity::Eps1, 0.03);
    let points = after_isotropic(lebedev(110, SphereReduction::Octant), 100.0, &[und]);
    let j0 = 1.0 - points.iter().find(|q| q.stage == 0 && q.p_kpa > 99.0).unwrap().epsv;
    let mut n = 0;
    for q in points.iter().filter(|q| q.stage == 1) {
        n += 1;
        assert!(((1.0 - q.epsv) - j0).abs() < 1e-12, "J {} vs {j0}", 1.0 - q.epsv);
        assert!(rel(q.sigma_kpa.yy, q.sigma_kpa.zz) < 1e-10);
    }
    assert!(n > 3);
    assert!(rel(points.last().unwrap().eps1, 0.03) < 1e-11);

    let cp = SolidStage::constant_p(-0.05, 1e-3).until(Quantity::Eta, 0.5);
    let points = after_isotropic(lebedev(110, SphereReduction::Octant), 100.0, &[cp]);
    for q in points.iter().filter(|q| q.stage == 1) {
        assert!(rel(q.p_kpa, 100.0) < 1e-10, "p {}", q.p_kpa);
        assert!(rel(q.sigma_kpa.yy, q.sigma_kpa.zz) < 1e-10);
    }
    assert!(rel(points.last().unwrap().eta.unwrap(), 0.5) < 1e-11);
}

#[test]
fn a_triaxial_cycle_unloads_to_zero_deviator_and_reloads_with_growing_dissipation() {
    let stages = [
        SolidStage::drained_triaxial(-0.2, 1e-3).until(Quantity::QKpa, 150.0),
        SolidStage::drained_triaxial(0.0, 1e-3).until(Quantity::QKpa, 0.0),
        SolidStage::drained_triaxial(-0.2, 1e-3).until(Quantity::QKpa, 150.0),
        // Extension past the isotropic state.
        SolidStage::drained_triaxial(0.0, 1e-3).until(Quantity::QKpa, -40.0),
    ];
    let points = after_isotropic(lebedev(110, SphereReduction::Octant), 100.0, &stages);
    let ends: Vec<f64> =
        (1..=4).map(|k| points.iter().rev().find(|q| q.stage == k).unwrap().q_kpa).collect();
    for (got, want) in ends.iter().zip([150.0, 0.0, 150.0, -40.0]) {
        assert!((got - want).abs() < 1e-9 * 150.0, "q {got} vs {want}");
    }
    for w in points.windows(2) {
        assert!(w[1].dissipated >= w[0].dissipated, "dissipation decreased");
    }
    // The first loading and the extension beyond the isotropic state damage the pairs.
    let d = |k: usize| points.iter().rev().find(|q| q.stage == k).unwrap().dissipated;
    assert!(d(1) > d(0) && d(4) > d(3));
}

#[test]
fn the_octant_reduction_equals_the_full_rule_on_oedometric_and_triaxial_paths() {
    let oed = [SolidStage::oedometric(-0.02, 1e-3)];
    let tri = [SolidStage::drained_triaxial(-0.2, 1e-3).until(Quantity::QKpa, 200.0)];
    for (stages, tol) in [(&oed[..], 1e-14), (&tri[..], 1e-14)] {
        let full = after_isotropic(lebedev(302, SphereReduction::Full), 50.0, stages);
        let octant = after_isotropic(lebedev(302, SphereReduction::Octant), 50.0, stages);
        assert_eq!(full.len(), octant.len());
        for (a, b) in full.iter().zip(&octant) {
            let scale = a.stress.components().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.stress.components().iter().zip(b.stress.components()) {
                assert!((x - y).abs() <= tol * scale, "{x} vs {y}");
            }
        }
    }
}

#[test]
fn the_plane_mixed_point_is_the_space_point_on_a_great_circle() {
    // Lateral stress free, vertical strain driven: the plane's S11 = 0 stage against space's
    // S11 = 0 with G33 = 0, on the plane's directions with the plane's weights (ρ = 1/t).
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let grid2 = OrientationGrid::new(72, Reduction::Full).unwrap();
    let nodes = grid2
        .nodes()
        .iter()
        .map(|n| SphereNode { n: [n.direction.c1, n.direction.c2, 0.0], weight: n.weight })
        .collect();
    let sphere = SphereGrid::from_nodes(nodes, SphereReduction::Full).unwrap();
    let grid3 = SolidGrid::new(sphere, 1.0 / PAPER_THICKNESS).unwrap();
    let plane = Homogenizer::new(&law, &grid2);
    let space = LawMaterial::new(law.clone(), grid3);

    let mut p2 = MixedPoint::new(&plane, Geometry::paper(&p)).unwrap();
    let stage = PathStage {
        controls: [Control::Stress(0.0), Control::Strain(-0.02), Control::Strain(0.0)],
        max_step: 1e-3,
        snapshots: vec![],
    };
    let h2 = p2.run(&[MixedStage::Path(stage)]).unwrap();
    let mut p3 = SolidPoint::new(&space, E0).unwrap();
    let conditions = [
        Condition::stress(0, 0.0),
        Condition::strain(1, -0.02),
        Condition::strain(2, 0.0),
        Condition::strain(3, 0.0),
        Condition::strain(4, 0.0),
        Condition::strain(5, 0.0),
    ];
    let h3 = p3.run(&[SolidStage::new(conditions, 1e-3)]).unwrap();
    let (a, b) = (h2.points.last().unwrap(), last(&h3));
    assert!(rel(a.strain.xx, b.strain.xx) < 1e-11, "G11 {} vs {}", a.strain.xx, b.strain.xx);
    assert!(rel(a.stress.yy / PAPER_THICKNESS, b.stress.yy) < 1e-11);
    assert_eq!(b.stress.zz, 0.0);
}

fn refused(stage: SolidStage, grid: SolidGrid) -> (SolidField, String) {
    let m = material::<Full>(grid);
    let mut point = SolidPoint::new(&m, E0).unwrap();
    match point.run(&[stage]) {
        Err(e @ SolidError::InvalidStage { field, .. }) => (field, e.to_string()),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn bad_stages_are_refused_naming_the_field() {
    let grid = || lebedev(26, SphereReduction::Antipodal);
    let mut five = SolidStage::oedometric(-0.01, 1e-3);
    five.conditions.pop();
    assert_eq!(refused(five, grid()).0, SolidField::Conditions);

    let mut twice = SolidStage::oedometric(-0.01, 1e-3);
    twice.conditions[1] = Condition::strain(0, -0.01);
    assert_eq!(refused(twice, grid()).0, SolidField::Condition(1));

    let mut sheared = SolidStage::drained_triaxial(-0.01, 1e-3);
    sheared.conditions[3] = Condition::strain(3, 0.01);
    let (field, message) = refused(sheared, grid());
    assert_eq!(field, SolidField::Conditions);
    assert!(message.contains("shear strains"), "{message}");

    let octant = lebedev(26, SphereReduction::Octant);
    assert_eq!(refused(SolidStage::simple_shear(0.01, 1e-3), octant).0, SolidField::Conditions);

    let nan = SolidStage::new(
        (0..6).map(|i| Condition { measure: Measure::Strain(i), target: Target::Value(f64::NAN) }),
        1e-3,
    );
    assert_eq!(refused(nan, grid()).0, SolidField::Condition(0));
    assert_eq!(refused(SolidStage::oedometric(-0.7, 1e-3), grid()).0, SolidField::Condition(0));
    assert_eq!(refused(SolidStage::oedometric(-0.01, 0.0), grid()).0, SolidField::MaxStep);
    let there = SolidStage::oedometric(-0.01, 1e-3).until(Quantity::PKpa, 0.0);
    assert_eq!(refused(there, grid()).0, SolidField::Stop);

    let m = material::<Full>(grid());
    assert!(matches!(
        SolidPoint::new(&m, f64::NAN),
        Err(SolidError::InvalidStage { field: SolidField::InitialVoidRatio, .. })
    ));
    // A stop beyond the stage's end is reported with where the stage ended.
    let mut point = SolidPoint::new(&m, E0).unwrap();
    let far = SolidStage::oedometric(-0.001, 1e-3).until(Quantity::PKpa, 1e9);
    match point.run(&[far]) {
        Err(SolidError::StopNotReached { quantity: Quantity::PKpa, reached, .. }) => {
            assert!(reached > 0.0 && reached < 1e9)
        }
        other => panic!("expected StopNotReached, got {other:?}"),
    }
    let _ = m.grid();
}

#[test]
fn the_cauchy_stress_has_the_invariants_of_any_deformation_with_this_strain() {
    // F = [[1, γ, 0], [0, 1, 0], [0, 0, 1]] (simple shear) has C = FᵀF; the Cauchy stress
    // F S Fᵀ / J and the history's U S U / J share trace and Frobenius norm.
    let gamma = 0.3;
    let g = Sym3::new([0.0, 0.5 * gamma * gamma, 0.0, 0.5 * gamma, 0.0, 0.0]);
    let s = Sym3::new([1.0, -2.0, 0.5, 0.7, -0.3, 0.2]);
    let f = [[1.0, gamma, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let sm = s.matrix();
    let mut fsft = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            fsft[i][j] =
                (0..3).map(|k| (0..3).map(|l| f[i][k] * sm[k][l] * f[j][l]).sum::<f64>()).sum();
        }
    }
    let sigma = s.cauchy(&g).unwrap();
    let trace: f64 = (0..3).map(|i| fsft[i][i]).sum();
    let norm2: f64 = fsft.iter().flatten().map(|v| v * v).sum();
    let m = sigma.matrix();
    assert!((sigma.trace() - trace).abs() < 1e-14);
    assert!((m.iter().flatten().map(|v| v * v).sum::<f64>() - norm2).abs() < 1e-13);
    // U² = C.
    let u = g.right_stretch().unwrap().matrix();
    for i in 0..3 {
        for j in 0..3 {
            let c = (0..3).map(|k| u[i][k] * u[k][j]).sum::<f64>();
            let want = if i == j { 1.0 + 2.0 * g.matrix()[i][j] } else { 2.0 * g.matrix()[i][j] };
            assert!((c - want).abs() < 1e-14, "U² {c} vs C {want}");
        }
    }
}
