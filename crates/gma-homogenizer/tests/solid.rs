//! The homogenizer in three dimensions (`docs/model.md` §10): the isotropic elastic closed
//! form, objectivity of the quadrature, the 2D model as the 3D model on a great circle, the
//! exact reductions, the 6×6 consistent tangent against finite differences, and parallel =
//! sequential.

// Tangent entries are compared by row and column index.
#![allow(clippy::needless_range_loop)]

use gma_homogenizer::{
    DEFAULT_PAIR_DENSITY, Grid, Homogenizer, MaterialSpec, OrientationGrid, PAPER_THICKNESS,
    Parallelism, Reduction, SolidGrid, SphereGrid, SphereNode, SphereReduction, StepError,
    Tangent6, build,
};
use gma_kinematics::{Mat3, Sym2, Sym3};
use gma_law::{EffectFlags, EffectSet, Effects, Full, GmaLaw, PairLaw, Specimen};

type Linear = EffectSet<false, false, false, false, false>;
type DuffingOnly = EffectSet<true, false, false, false, false>;

/// A seeded xorshift generator of numbers in [−1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn rotation(&mut self) -> Mat3 {
        let axis = [self.next(), self.next(), self.next()];
        let norm = axis.iter().map(|v| v * v).sum::<f64>().sqrt();
        Mat3::rotation(axis.map(|v| v / norm), std::f64::consts::PI * self.next())
    }
}

fn lebedev(points: usize, reduction: SphereReduction) -> SolidGrid {
    SolidGrid::with_default_density(SphereGrid::lebedev(points, reduction).unwrap())
}

/// Runs `path` from the virgin state, returning each step's stress.
fn run<L: PairLaw<State = gma_law::PairState>>(
    h: &Homogenizer<'_, L, SolidGrid>,
    path: &[Sym3],
) -> Vec<(Sym3, Vec<gma_law::PairState>)> {
    let mut old = vec![gma_law::PairState::VIRGIN; h.grid().len()];
    let mut new = old.clone();
    path.iter()
        .map(|g| {
            let s = h.step(g, &old, &mut new).unwrap().stress;
            std::mem::swap(&mut old, &mut new);
            (s, old.clone())
        })
        .collect()
}

fn max_abs(s: &Sym3) -> f64 {
    s.components().iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn diff(a: &Sym3, b: &Sym3) -> f64 {
    a.components().iter().zip(b.components()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn linear_springs_give_the_isotropic_closed_form_with_every_rule_of_degree_five_or_more() {
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Linear>::new(p).unwrap();
    let rho = DEFAULT_PAIR_DENSITY;
    let c = 4.0 * std::f64::consts::PI / 15.0 * rho * p.l * p.l;
    let lambda = c * (p.k_c - 4.0 * p.k_tau);
    let mu = c * (p.k_c + 6.0 * p.k_tau);
    // The closed forms of docs/model.md §10.3, independently of the stress sum.
    let bulk = 4.0 * std::f64::consts::PI / 9.0 * rho * p.l * p.l * p.k_c;
    assert!((lambda + 2.0 * mu / 3.0 - bulk).abs() <= 1e-12 * bulk);
    let nu = (p.k_c - 4.0 * p.k_tau) / (4.0 * p.k_c + 4.0 * p.k_tau);
    assert!((lambda / (2.0 * (lambda + mu)) - nu).abs() < 1e-15);
    assert!((nu - 0.6 / 4.4).abs() < 1e-15, "Toyoura's k_tau = k_c/10 gives 0.13636");

    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut checked = 0;
    for &points in SphereGrid::lebedev_sizes() {
        let sphere = SphereGrid::lebedev(points, SphereReduction::Full).unwrap();
        if sphere.degree().unwrap() < 5 || points > 1202 {
            continue;
        }
        for reduction in [SphereReduction::Full, SphereReduction::Antipodal] {
            let grid = lebedev(points, reduction);
            let h = Homogenizer::new(&law, &grid);
            for _ in 0..4 {
                let g = Sym3::new([0.0; 6].map(|_| 1e-3 * rng.next()));
                let s = run(&h, &[g])[0].0;
                let tr = g.trace();
                let expected = Sym3::new([
                    lambda * tr + 2.0 * mu * g.xx,
                    lambda * tr + 2.0 * mu * g.yy,
                    lambda * tr + 2.0 * mu * g.zz,
                    2.0 * mu * g.xy,
                    2.0 * mu * g.xz,
                    2.0 * mu * g.yz,
                ]);
                assert!(
                    diff(&s, &expected) <= 1e-12 * max_abs(&expected),
                    "{points} points, {reduction:?}: {s:?} vs {expected:?}"
                );
                // The tangent is the same constant tensor.
                let states = vec![gma_law::PairState::VIRGIN; grid.len()];
                let t = h.tangent(&g, &states, &states);
                let scale = lambda.abs() + 2.0 * mu;
                for i in 0..6 {
                    for k in 0..6 {
                        let want = match (i, k) {
                            (i, k) if i < 3 && k < 3 => {
                                lambda + if i == k { 2.0 * mu } else { 0.0 }
                            }
                            (i, k) if i == k => 2.0 * mu,
                            _ => 0.0,
                        };
                        assert!(
                            (t[i][k] - want).abs() <= 1e-12 * scale,
                            "{points}: dS{i}/dG{k} = {} vs {want}",
                            t[i][k]
                        );
                    }
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} rules checked");
}

#[test]
fn the_quadrature_is_objective_for_a_polynomial_law_with_rules_of_degree_nine_or_more() {
    // Duffing on, everything else off: N = k_c u + k_nn k_c/L² u³ is a polynomial, the
    // integrand has degree 8 in n, and a rule of degree >= 9 integrates it exactly whatever
    // the frame.
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<DuffingOnly>::new(p).unwrap();
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for &points in SphereGrid::lebedev_sizes() {
        let sphere = SphereGrid::lebedev(points, SphereReduction::Full).unwrap();
        if sphere.degree().unwrap() < 9 || points > 974 {
            continue;
        }
        let grid = lebedev(points, SphereReduction::Antipodal);
        let h = Homogenizer::new(&law, &grid);
        for _ in 0..3 {
            let g = Sym3::new([0.0; 6].map(|_| 2e-2 * rng.next()));
            let r = rng.rotation();
            let s = run(&h, &[g])[0].0;
            let s_rot = run(&h, &[g.transform(&r)])[0].0;
            let want = s.transform(&r);
            assert!(
                diff(&s_rot, &want) <= 1e-12 * max_abs(&want),
                "{points} points: S(RGRᵀ) {s_rot:?} vs R S Rᵀ {want:?}"
            );
        }
    }
}

/// The directions of a 2D grid on the great circle n3 = 0, with the 2D weights.
fn great_circle(grid: &OrientationGrid) -> SphereGrid {
    let nodes = grid
        .nodes()
        .iter()
        .map(|n| SphereNode { n: [n.direction.c1, n.direction.c2, 0.0], weight: n.weight })
        .collect();
    SphereGrid::from_nodes(nodes, SphereReduction::Full).unwrap()
}

fn plane(g: &Sym3) -> Sym2 {
    Sym2::new(g.xx, g.yy, g.xy)
}

fn both_models<E: Effects>(path: &[Sym3]) {
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<E>::new(p).unwrap();
    let grid2 = OrientationGrid::new(72, Reduction::Full).unwrap();
    let grid3 = SolidGrid::new(great_circle(&grid2), 1.0 / PAPER_THICKNESS).unwrap();
    let h2 = Homogenizer::new(&law, &grid2);
    let h3 = Homogenizer::new(&law, &grid3);
    let mut old2 = h2.virgin_states();
    let mut new2 = old2.clone();
    let mut old3 = vec![gma_law::PairState::VIRGIN; grid3.len()];
    let mut new3 = old3.clone();
    for (step, g) in path.iter().enumerate() {
        let s2 = h2.step(&plane(g), &old2, &mut new2).unwrap();
        let s3 = h3.step(g, &old3, &mut new3).unwrap();
        let scale =
            [s2.stress.xx, s2.stress.yy, s2.stress.xy].iter().fold(0.0f64, |m, v| m.max(v.abs()))
                / PAPER_THICKNESS;
        for (name, a, b) in [
            ("S11", s3.stress.xx, s2.stress.xx / PAPER_THICKNESS),
            ("S22", s3.stress.yy, s2.stress.yy / PAPER_THICKNESS),
            ("S12", s3.stress.xy, s2.stress.xy / PAPER_THICKNESS),
        ] {
            assert!((a - b).abs() <= 1e-12 * scale, "step {step}, {name}: {a:e} vs {b:e}");
        }
        for (name, v) in [("S33", s3.stress.zz), ("S13", s3.stress.xz), ("S23", s3.stress.yz)] {
            assert!(v.abs() <= 1e-12 * scale, "step {step}: {name} = {v:e}");
        }
        // Every direction's state is the 2D one (the same numbers into the same law).
        for (j, (a, b)) in new2.iter().zip(&new3).enumerate() {
            let rel = |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300);
            assert!(
                rel(a.d_eta(), b.d_eta())
                    && rel(a.d_tau(), b.d_tau())
                    && rel(a.lambda_c, b.lambda_c)
                    && rel(a.lambda_t, b.lambda_t),
                "step {step}, direction {j}: {a:?} vs {b:?}"
            );
        }
        std::mem::swap(&mut old2, &mut new2);
        std::mem::swap(&mut old3, &mut new3);
    }
}

/// Loading with shear, unloading and a pass into tension.
fn plane_path() -> Vec<Sym3> {
    (1..=80)
        .map(|i| {
            let s = if i <= 40 { i as f64 / 40.0 } else { (80 - i) as f64 / 40.0 - 0.1 };
            Sym3::new([-0.004 * s, -0.06 * s, 0.0, 0.006 * s, 0.0, 0.0])
        })
        .collect()
}

#[test]
fn the_2d_model_is_the_3d_model_on_a_great_circle() {
    both_models::<Full>(&plane_path());
    both_models::<Linear>(&plane_path());
    both_models::<EffectSet<true, true, true, true, false>>(&plane_path());
}

/// Diagonal paths: an oedometric loading and unloading, and a triaxial-like compression
/// with lateral extension.
fn diagonal_paths() -> Vec<Vec<Sym3>> {
    let oedometric = (1..=60)
        .map(|i| {
            let s = if i <= 30 { i as f64 / 30.0 } else { (60 - i) as f64 / 30.0 };
            Sym3::new([0.0, 0.0, -0.05 * s, 0.0, 0.0, 0.0])
        })
        .collect();
    let triaxial = (1..=60)
        .map(|i| {
            let s = i as f64 / 60.0;
            Sym3::new([
                0.004 * s - 0.01 * s * s,
                0.004 * s - 0.01 * s * s,
                -0.08 * s,
                0.0,
                0.0,
                0.0,
            ])
        })
        .collect();
    let unequal = (1..=40)
        .map(|i| {
            let s = i as f64 / 40.0;
            Sym3::new([-0.01 * s, 0.003 * s, -0.04 * s, 0.0, 0.0, 0.0])
        })
        .collect();
    vec![oedometric, triaxial, unequal]
}

#[test]
fn the_octant_and_antipodal_reductions_equal_the_full_rule() {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    for points in [38, 110, 302] {
        let full = lebedev(points, SphereReduction::Full);
        let hf = Homogenizer::new(&law, &full);
        for reduced in
            [lebedev(points, SphereReduction::Octant), lebedev(points, SphereReduction::Antipodal)]
        {
            let hr = Homogenizer::new(&law, &reduced);
            for path in diagonal_paths() {
                let a = run(&hf, &path);
                let b = run(&hr, &path);
                for (step, ((sa, _), (sb, _))) in a.iter().zip(&b).enumerate() {
                    assert!(
                        diff(sa, sb) <= 1e-14 * max_abs(sa).max(1.0),
                        "{points}, {:?}, step {step}: {sa:?} vs {sb:?}",
                        reduced.reduction()
                    );
                }
            }
        }
    }
}

#[test]
fn an_octant_grid_refuses_shear() {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let grid = lebedev(50, SphereReduction::Octant);
    let h = Homogenizer::new(&law, &grid);
    let mut states = vec![gma_law::PairState::VIRGIN; grid.len()];
    let old = states.clone();
    let g = Sym3::new([0.0, 0.0, -0.01, 0.0, 1e-4, 0.0]);
    match h.step(&g, &old, &mut states) {
        Err(StepError::OctantBroken { component: "G13", value }) => assert_eq!(value, 1e-4),
        other => panic!("expected a refusal naming G13, got {other:?}"),
    }
}

/// The central difference of the stress of one step from `old` along strain column `k`.
fn fd_column<L: PairLaw<State = gma_law::PairState>>(
    h: &Homogenizer<'_, L, SolidGrid>,
    g: &Sym3,
    old: &[gma_law::PairState],
    k: usize,
    step: f64,
) -> [f64; 6] {
    let mut scratch = old.to_vec();
    let mut at = |sign: f64| {
        let mut c = g.components();
        c[k] += sign * step;
        h.step(&Sym3::new(c), old, &mut scratch).unwrap().stress.components()
    };
    let (plus, minus) = (at(1.0), at(-1.0));
    std::array::from_fn(|i| (plus[i] - minus[i]) / (2.0 * step))
}

fn check_tangent<E: Effects>(what: &str, path: &[Sym3], probe: Sym3) {
    let law = GmaLaw::<E>::new(Specimen::Toyoura.params()).unwrap();
    let grid = lebedev(110, SphereReduction::Antipodal);
    let h = Homogenizer::new(&law, &grid);
    let history = run(&h, path);
    let old = &history.last().unwrap().1;
    let mut new = old.clone();
    let g = probe;
    h.step(&g, old, &mut new).unwrap();
    let t: Tangent6 = h.tangent(&g, old, &new);
    let scale = t.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..6 {
        let fd = fd_column(&h, &g, old, k, 1e-8);
        for i in 0..6 {
            assert!(
                (t[i][k] - fd[i]).abs() <= 2e-5 * scale,
                "{what}: dS{i}/dG{k} = {:e}, central difference {:e} (scale {scale:e})",
                t[i][k],
                fd[i]
            );
        }
    }
}

#[test]
fn the_6x6_tangent_matches_central_differences() {
    let load: Vec<Sym3> = (1..=20)
        .map(|i| {
            let s = i as f64 / 20.0;
            Sym3::new([-0.0031 * s, -0.0043 * s, -0.041 * s, 0.0017 * s, -0.0009 * s, 0.0013 * s])
        })
        .collect();
    let last = *load.last().unwrap();
    let next = |f: f64| Sym3::new(last.components().map(|v| v * f));
    // Generic increments: no grid direction sits on a loading/unloading boundary.
    check_tangent::<EffectSet<true, true, false, false, false>>(
        "elastic (Duffing, switch)",
        &load,
        next(1.013_7),
    );
    check_tangent::<EffectSet<true, true, true, true, false>>("damaging", &load, next(1.011_3));
    check_tangent::<EffectSet<true, true, false, false, true>>("plastic", &load, next(1.012_9));
    check_tangent::<Full>("full, loading", &load, next(1.010_7));
    check_tangent::<Full>("full, unloading", &load, next(0.981_3));
    // Every component moves: a direction whose u_η repeats the last step's (here n = e3 if
    // G33 stayed put) sits on its loading/unloading kink, where the one-sided tangent and a
    // central difference rightly differ.
    let shear = Sym3::new([
        last.xx * 1.004_3,
        last.yy * 1.006_1,
        last.zz * 1.007_1,
        last.xy + 0.004_1,
        last.xz - 0.002_3,
        last.yz + 0.003_7,
    ]);
    check_tangent::<Full>("full, shear", &load, shear);
}

#[test]
fn parallel_and_sequential_3d_steps_are_bit_identical_and_build_makes_the_same_material() {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let grid = lebedev(5810, SphereReduction::Full);
    let seq = Homogenizer::new(&law, &grid).with_parallelism(Parallelism::Sequential);
    let par = Homogenizer::new(&law, &grid).with_parallelism(Parallelism::Rayon);
    assert!(par.runs_parallel());
    let path: Vec<Sym3> = (1..=5)
        .map(|i| Sym3::new([-0.001 * i as f64, 0.0, -0.01 * i as f64, 0.002, 0.0, -0.001]))
        .collect();
    let a = run(&seq, &path);
    let b = run(&par, &path);
    for ((sa, xa), (sb, xb)) in a.iter().zip(&b) {
        assert_eq!(sa.components().map(f64::to_bits), sb.components().map(f64::to_bits));
        assert_eq!(xa, xb);
    }
    // The factory's material computes the same bits as the homogenizer of the same law.
    let mut spec = MaterialSpec::new(Specimen::Toyoura.params(), grid.clone());
    spec.effects = EffectFlags::default();
    let material = build(&spec).unwrap();
    let states = vec![gma_law::PairState::VIRGIN; grid.len()];
    let mut trial = states.clone();
    let h = material.step(&path[0], (&states).into(), (&mut trial).into()).unwrap();
    assert_eq!(h.stress.components().map(f64::to_bits), a[0].0.components().map(f64::to_bits));
}
