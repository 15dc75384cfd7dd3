//! Tests of the quadrature over the sphere (`docs/sphere.md`): every rule against the closed
//! form of the monomial integrals up to its degree, Gauss–Legendre against its closed forms,
//! the symmetry reductions against the full rules, the representative map, and the errors.

use std::f64::consts::PI;

use gma_homogenizer::{
    NodeAt, SphereGrid, SphereGridError, SphereNode, SphereReduction, SphereRule, gauss_legendre,
};
use rayon::prelude::*;

/// Neumaier's compensated sum: the tests measure the rules, not the order of addition.
#[derive(Clone, Copy, Default)]
struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.s + x;
        self.c += if self.s.abs() >= x.abs() { (self.s - t) + x } else { (x - t) + self.s };
        self.s = t;
    }

    fn value(self) -> f64 {
        self.s + self.c
    }
}

fn integrate(nodes: &[SphereNode], f: impl Fn([f64; 3]) -> f64) -> f64 {
    let mut sum = Sum::default();
    for node in nodes {
        sum.add(node.weight * f(node.n));
    }
    sum.value()
}

/// `Γ(m + ½)/√π = ∏_{i=1}^{m} (i − ½)`.
fn gamma_half(m: usize) -> f64 {
    (1..=m).map(|i| i as f64 - 0.5).product()
}

/// The closed form `∫ x^a y^b z^c dΩ`: 0 if an exponent is odd, else
/// `2Γ((a+1)/2)Γ((b+1)/2)Γ((c+1)/2)/Γ((a+b+c+3)/2)`; with even exponents every argument is a
/// half-integer, `Γ(m + ½) = √π ∏_{i≤m}(i − ½)`, and the `√π`s leave `2π`.
fn sphere_monomial(a: usize, b: usize, c: usize) -> f64 {
    if a % 2 == 1 || b % 2 == 1 || c % 2 == 1 {
        return 0.0;
    }
    2.0 * PI * gamma_half(a / 2) * gamma_half(b / 2) * gamma_half(c / 2)
        / gamma_half((a + b + c) / 2 + 1)
}

#[test]
fn the_monomial_closed_form_has_the_textbook_values() {
    let cases = [
        ((0, 0, 0), 4.0 * PI),
        ((2, 0, 0), 4.0 * PI / 3.0),
        ((0, 4, 0), 4.0 * PI / 5.0),
        ((2, 2, 0), 4.0 * PI / 15.0),
        ((2, 2, 2), 4.0 * PI / 105.0),
        ((0, 0, 6), 4.0 * PI / 7.0),
        ((4, 2, 0), 4.0 * PI / 35.0),
        ((1, 2, 2), 0.0),
    ];
    for ((a, b, c), expected) in cases {
        let got = sphere_monomial(a, b, c);
        assert!((got - expected).abs() <= 1e-15 * expected.abs(), "{a} {b} {c}: {got}");
    }
}

/// `Σ_j v_j u_j` with error-free additions (Knuth's TwoSum) in eight independent lanes: the
/// error is that of the products, a few ulps of `Σ|v_j u_j|`.
fn dot(v: &[f64], u: &[f64]) -> f64 {
    let (mut s, mut e) = ([0.0; 8], [0.0; 8]);
    let two_sum = |s: &mut f64, e: &mut f64, x: f64| {
        let t = *s + x;
        let bp = t - *s;
        *e += (*s - (t - bp)) + (x - bp);
        *s = t;
    };
    let (vc, uc) = (v.chunks_exact(8), u.chunks_exact(8));
    let (vr, ur) = (vc.remainder(), uc.remainder());
    for (v, u) in vc.zip(uc) {
        for l in 0..8 {
            two_sum(&mut s[l], &mut e[l], v[l] * u[l]);
        }
    }
    let mut total = Sum::default();
    for l in 0..8 {
        total.add(s[l]);
        total.add(e[l]);
    }
    for (v, u) in vr.iter().zip(ur) {
        total.add(v * u);
    }
    total.value()
}

/// The largest error over the monomials `x^a y^b z^c` of degree `≤ degree` (and where it is),
/// and over those of degree `degree + 1`.
fn monomial_errors(nodes: &[SphereNode], degree: usize) -> (f64, f64, (usize, usize, usize)) {
    let top = degree + 1;
    // powers[i][k][j] = (n_j)_i^k, exponent-major.
    let powers: Vec<Vec<Vec<f64>>> = (0..3)
        .map(|i| {
            let mut p = vec![vec![1.0; nodes.len()]];
            for k in 1..=top {
                let next = p[k - 1].iter().zip(nodes).map(|(x, n)| x * n.n[i]).collect();
                p.push(next);
            }
            p
        })
        .collect();
    let rows: Vec<_> = (0..=top)
        .into_par_iter()
        .map(|a| {
            let (mut within, mut above, mut worst) = (0.0_f64, 0.0_f64, (0, 0, 0));
            for b in 0..=top - a {
                let v: Vec<f64> = (0..nodes.len())
                    .map(|j| nodes[j].weight * powers[0][a][j] * powers[1][b][j])
                    .collect();
                for (c, zc) in powers[2][..=top - a - b].iter().enumerate() {
                    let err = (dot(&v, zc) - sphere_monomial(a, b, c)).abs();
                    if a + b + c <= degree {
                        if err > within {
                            (within, worst) = (err, (a, b, c));
                        }
                    } else {
                        above = above.max(err);
                    }
                }
            }
            (within, above, worst)
        })
        .collect();
    rows.into_iter().fold((0.0, 0.0, (0, 0, 0)), |acc, r| {
        let (within, worst) = if r.0 > acc.0 { (r.0, r.2) } else { (acc.0, acc.2) };
        (within, acc.1.max(r.1), worst)
    })
}

#[test]
fn every_lebedev_rule_integrates_every_monomial_up_to_its_degree() {
    let sizes = SphereGrid::lebedev_sizes();
    let results: Vec<_> = sizes
        .iter()
        .map(|&points| {
            let grid = SphereGrid::lebedev(points, SphereReduction::Full).unwrap();
            let degree = grid.degree().unwrap();
            (points, degree, grid.full_len(), monomial_errors(grid.nodes(), degree))
        })
        .collect();
    for (points, degree, len, (within, above, worst)) in results {
        assert_eq!(len, points);
        assert!(within <= 1e-14, "{points} points, degree {degree}: error {within:e} at {worst:?}");
        // The degree is sharp: some monomial of the next degree is not integrated (visible in
        // f64 for the low degrees only: a monomial's top harmonic shrinks like 2^−degree).
        if degree <= 15 {
            assert!(
                above > 1e-6,
                "{points} points: degree {} is exact too ({above:e})",
                degree + 1
            );
        }
    }
}

#[test]
fn the_offered_lebedev_sizes_are_scipys_positive_rules() {
    let sizes = SphereGrid::lebedev_sizes();
    assert_eq!(sizes.len(), 29);
    assert_eq!((sizes[0], sizes[28]), (6, 5810));
    assert!(sizes.windows(2).all(|w| w[0] < w[1]));
    for refused in [74, 230, 266] {
        assert!(!sizes.contains(&refused));
    }
    // Lebedev's rules of degree 2k + 1 ≥ 15 have about (2k + 2)²/3 points (Lebedev & Laikov).
    for &points in sizes {
        let grid = SphereGrid::lebedev(points, SphereReduction::Full).unwrap();
        assert_eq!(grid.rule(), &SphereRule::Lebedev { points });
        let d = grid.degree().unwrap() as f64;
        if d >= 15.0 {
            let ratio = points as f64 / ((d + 1.0) * (d + 1.0) / 3.0);
            assert!((0.95..1.15).contains(&ratio), "{points} points, degree {d}");
        }
        assert!(grid.nodes().iter().all(|n| n.weight > 0.0));
    }
}

#[test]
fn gauss_legendre_has_the_closed_form_nodes_and_weights() {
    let s35 = (3.0_f64 / 5.0).sqrt();
    let r = 2.0 * (10.0_f64 / 7.0).sqrt();
    let (a5, b5) = ((5.0 - r).sqrt() / 3.0, (5.0 + r).sqrt() / 3.0);
    let (wa, wb) =
        ((322.0 + 13.0 * 70.0_f64.sqrt()) / 900.0, (322.0 - 13.0 * 70.0_f64.sqrt()) / 900.0);
    let cases: [(Vec<f64>, Vec<f64>); 4] = [
        (vec![0.0], vec![2.0]),
        (vec![-(1.0 / 3.0_f64).sqrt(), (1.0 / 3.0_f64).sqrt()], vec![1.0, 1.0]),
        (vec![-s35, 0.0, s35], vec![5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]),
        (vec![-b5, -a5, 0.0, a5, b5], vec![wb, wa, 128.0 / 225.0, wa, wb]),
    ];
    for (t, w) in cases {
        let (gt, gw) = gauss_legendre(t.len());
        for i in 0..t.len() {
            assert!(
                (gt[i] - t[i]).abs() <= 5e-16,
                "p = {}: node {i} {} vs {}",
                t.len(),
                gt[i],
                t[i]
            );
            assert!(
                (gw[i] - w[i]).abs() <= 5e-16,
                "p = {}: weight {i} {} vs {}",
                t.len(),
                gw[i],
                w[i]
            );
        }
    }
}

#[test]
fn gauss_legendre_integrates_polynomials_to_degree_2p_minus_1() {
    for p in [1, 2, 3, 4, 7, 16, 33, 64, 128, 257] {
        let (t, w) = gauss_legendre(p);
        assert!(t.windows(2).all(|x| x[0] < x[1]) && t[0] > -1.0 && t[p - 1] < 1.0);
        assert!(w.iter().all(|&w| w > 0.0));
        for i in 0..p {
            assert_eq!(t[i], -t[p - 1 - i]);
            assert_eq!(w[i], w[p - 1 - i]);
        }
        let moment = |k: usize| {
            let mut s = Sum::default();
            for (t, w) in t.iter().zip(&w) {
                s.add(w * t.powi(k as i32));
            }
            s.value()
        };
        for k in 0..2 * p {
            let exact = if k % 2 == 1 { 0.0 } else { 2.0 / (k as f64 + 1.0) };
            assert!((moment(k) - exact).abs() <= 1e-14, "p = {p}, k = {k}: {}", moment(k));
        }
        // t^{2p} is not: Gauss's error term with f^{(2p)} = (2p)! is
        // E = 2^{2p+1} (p!)⁴ / ((2p + 1) ((2p)!)²) (visible in f64 while E is not round-off).
        if p <= 16 {
            let factorial = |n: usize| (1..=n).map(|i| i as f64).product::<f64>();
            let e = 2.0_f64.powi(2 * p as i32 + 1) * factorial(p).powi(4)
                / ((2 * p + 1) as f64 * factorial(2 * p).powi(2));
            let deficit = 2.0 / (2.0 * p as f64 + 1.0) - moment(2 * p);
            assert!((deficit - e).abs() <= 1e-15 + 1e-9 * e, "p = {p}: {deficit:e} vs {e:e}");
        }
    }
    // Large rules keep their accuracy: the low moments to round-off.
    for p in [1000, 2001] {
        let (t, w) = gauss_legendre(p);
        assert!(w.iter().all(|&w| w > 0.0) && t.windows(2).all(|x| x[0] < x[1]));
        for k in [0, 2, 4, 10, 40] {
            let mut s = Sum::default();
            t.iter().zip(&w).for_each(|(t, w)| s.add(w * t.powi(k)));
            let exact = 2.0 / (f64::from(k) + 1.0);
            assert!((s.value() - exact).abs() <= 1e-13, "p = {p}, k = {k}: {}", s.value());
        }
    }
}

#[test]
fn product_rules_integrate_every_monomial_up_to_their_degree() {
    let cases =
        [(1, 1), (1, 3), (2, 4), (3, 6), (4, 8), (5, 7), (6, 20), (10, 9), (16, 32), (33, 66)];
    let results: Vec<_> = cases
        .iter()
        .map(|&(polar, azimuthal)| {
            let grid = SphereGrid::product(polar, azimuthal, SphereReduction::Full).unwrap();
            let degree = grid.degree().unwrap();
            assert_eq!(degree, (2 * polar - 1).min(azimuthal - 1));
            assert_eq!(grid.full_len(), polar * azimuthal);
            (polar, azimuthal, degree, monomial_errors(grid.nodes(), degree))
        })
        .collect();
    for (polar, azimuthal, degree, (within, above, worst)) in results {
        assert!(within <= 1e-14, "{polar} × {azimuthal}, degree {degree}: {within:e} at {worst:?}");
        if degree <= 15 {
            assert!(above > 1e-6, "{polar} × {azimuthal}: degree {} is exact too", degree + 1);
        }
    }
}

/// A reproducible pseudo-random stream (SplitMix64) in [−1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A random polynomial of degree ≤ 2·`half` in `(n1², n2², n3²)`, normalised to be O(1).
fn random_square_polynomial(rng: &mut Rng, half: usize) -> impl Fn([f64; 3]) -> f64 {
    let mut terms = Vec::new();
    for a in 0..=half {
        for b in 0..=half - a {
            for c in 0..=half - a - b {
                terms.push((2 * a as i32, 2 * b as i32, 2 * c as i32, rng.next()));
            }
        }
    }
    move |n: [f64; 3]| {
        terms.iter().map(|&(a, b, c, k)| k * n[0].powi(a) * n[1].powi(b) * n[2].powi(c)).sum()
    }
}

/// A random antipodally even function: a polynomial of even degrees plus `|n·v| + exp((n·u)²)`.
fn random_even_function(rng: &mut Rng, degree: usize) -> impl Fn([f64; 3]) -> f64 {
    let mut terms = Vec::new();
    for a in 0..=degree {
        for b in 0..=degree - a {
            for c in 0..=degree - a - b {
                if (a + b + c) % 2 == 0 {
                    terms.push((a as i32, b as i32, c as i32, rng.next()));
                }
            }
        }
    }
    let u = [rng.next(), rng.next(), rng.next()];
    let v = [rng.next(), rng.next(), rng.next()];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    move |n: [f64; 3]| {
        let p: f64 =
            terms.iter().map(|&(a, b, c, k)| k * n[0].powi(a) * n[1].powi(b) * n[2].powi(c)).sum();
        p + dot(n, v).abs() + dot(n, u).powi(2).exp()
    }
}

/// Reduced = full to 1e-14 relative to `∫|f|` (the scale of the sum; a random polynomial's
/// integral itself may be near zero).
fn assert_reduction_exact(full: &SphereGrid, reduced: &SphereGrid, f: &dyn Fn([f64; 3]) -> f64) {
    let (a, b) = (integrate(full.nodes(), f), integrate(reduced.nodes(), f));
    let scale = integrate(full.nodes(), |n| f(n).abs());
    assert!(
        (a - b).abs() <= 1e-14 * scale,
        "{:?} {:?}: full {a}, reduced {b} ({:e} of {scale})",
        full.rule(),
        reduced.reduction(),
        (a - b).abs()
    );
}

/// Every rule the reduction tests run: every Lebedev rule and product rules with an even
/// number of azimuths, including ones with nodes on the coordinate planes and the equator.
fn rules(reduction: SphereReduction) -> Vec<(SphereGrid, SphereGrid)> {
    let mut out: Vec<_> = SphereGrid::lebedev_sizes()
        .iter()
        .map(|&p| {
            (
                SphereGrid::lebedev(p, SphereReduction::Full).unwrap(),
                SphereGrid::lebedev(p, reduction).unwrap(),
            )
        })
        .collect();
    for (p, q) in [(1, 2), (2, 4), (3, 6), (4, 10), (5, 8), (7, 14), (12, 24), (13, 30)] {
        out.push((
            SphereGrid::product(p, q, SphereReduction::Full).unwrap(),
            SphereGrid::product(p, q, reduction).unwrap(),
        ));
    }
    out
}

#[test]
fn the_antipodal_reduction_equals_the_full_rule_on_even_integrands() {
    let mut rng = Rng(17);
    for (full, reduced) in rules(SphereReduction::Antipodal) {
        assert_eq!(2 * reduced.len(), full.len(), "{:?}", full.rule());
        for degree in [2, 6, 10] {
            let f = random_even_function(&mut rng, degree);
            assert_reduction_exact(&full, &reduced, &f);
        }
        // Representatives lie in the closed upper hemisphere.
        assert!(reduced.nodes().iter().all(|n| n.n[2] >= 0.0));
    }
}

#[test]
fn the_octant_reduction_equals_the_full_rule_on_integrands_of_the_squares() {
    let mut rng = Rng(42);
    for (full, reduced) in rules(SphereReduction::Octant) {
        assert!(reduced.len() * 8 >= full.len() && reduced.len() < full.len());
        for half in [1, 3, 6] {
            let f = random_square_polynomial(&mut rng, half);
            assert_reduction_exact(&full, &reduced, &f);
        }
        let g = |n: [f64; 3]| n[0].abs() + (n[1] * n[1]).exp();
        assert_reduction_exact(&full, &reduced, &g);
        let h = |n: [f64; 3]| {
            (n[0] * n[1] * n[2]).abs().sqrt() + n[2].cos() / (2.0 + (n[0] * n[1]).powi(2))
        };
        assert_reduction_exact(&full, &reduced, &h);
        assert!(reduced.nodes().iter().all(|n| n.n.iter().all(|&x| x >= 0.0)));
    }
}

#[test]
fn the_small_rules_reduce_to_the_orbits_by_hand() {
    // The 6-point rule is the ± axes, weight 4π/6: three antipodal pairs, three octant orbits.
    for reduction in [SphereReduction::Antipodal, SphereReduction::Octant] {
        let g = SphereGrid::lebedev(6, reduction).unwrap();
        assert_eq!(g.len(), 3);
        let mut axes: Vec<[f64; 3]> = g.nodes().iter().map(|n| n.n).collect();
        axes.sort_by(|a, b| b.partial_cmp(a).unwrap());
        assert_eq!(axes, vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(g.nodes().iter().all(|n| (n.weight - 4.0 * PI / 3.0).abs() <= 4e-15));
    }
    // Gauss–Legendre 2 × 4 azimuths: nodes (±s, 0, ±t) and (0, ±s, ±t), weight π/2 each; the
    // octant keeps two orbits of four, weight 2π each.
    let g = SphereGrid::product(2, 4, SphereReduction::Octant).unwrap();
    assert_eq!(g.len(), 2);
    let (s, t) = ((2.0_f64 / 3.0).sqrt(), (1.0_f64 / 3.0).sqrt());
    for (node, expected) in g.nodes().iter().zip([[s, 0.0, t], [0.0, s, t]]) {
        for (x, e) in node.n.iter().zip(expected) {
            assert!((x - e).abs() <= 2e-16, "{:?}", node.n);
        }
        assert!((node.weight - 2.0 * PI).abs() <= 4e-15, "{}", node.weight);
    }
    // The 14-point rule: 6 axes and 8 cube corners (±1, ±1, ±1)/√3; one corner in the octant.
    let g = SphereGrid::lebedev(14, SphereReduction::Octant).unwrap();
    assert_eq!(g.len(), 4);
    let corner = g.nodes().iter().find(|n| n.n[0] > 0.1 && n.n[1] > 0.1).unwrap();
    let full = SphereGrid::lebedev(14, SphereReduction::Full).unwrap();
    let w_corner = full.nodes().iter().find(|n| n.n[0] > 0.1 && n.n[1] > 0.1 && n.n[2] > 0.1);
    assert!((corner.weight - 8.0 * w_corner.unwrap().weight).abs() <= 1e-15);
}

#[test]
fn representative_and_expand_round_trip() {
    let grids = [
        SphereGrid::lebedev(302, SphereReduction::Full).unwrap(),
        SphereGrid::lebedev(302, SphereReduction::Antipodal).unwrap(),
        SphereGrid::lebedev(302, SphereReduction::Octant).unwrap(),
        SphereGrid::lebedev(5810, SphereReduction::Octant).unwrap(),
        SphereGrid::product(7, 14, SphereReduction::Octant).unwrap(),
        SphereGrid::product(4, 12, SphereReduction::Antipodal).unwrap(),
        SphereGrid::product(3, 5, SphereReduction::Full).unwrap(),
    ];
    for g in &grids {
        let values: Vec<usize> = (0..g.len()).collect();
        let expanded = g.expand(&values);
        assert_eq!(expanded.len(), g.full_len());
        let mut weight = vec![Sum::default(); g.len()];
        for (j, &(n, i)) in expanded.iter().enumerate() {
            assert_eq!(g.representative(j), (n, i));
            assert_eq!(n, g.full_nodes()[j].n);
            let rep = g.nodes()[i].n;
            match g.reduction() {
                SphereReduction::Full => assert_eq!(rep, n),
                SphereReduction::Antipodal => assert!(rep == n || rep == n.map(|x| -x)),
                SphereReduction::Octant => assert_eq!(rep, n.map(f64::abs)),
            }
            weight[i].add(g.full_nodes()[j].weight);
        }
        // Every computed node stands for its orbit, and its weight is the orbit's total.
        for (node, w) in g.nodes().iter().zip(&weight) {
            assert!((node.weight - w.value()).abs() <= 1e-15 * node.weight, "{:?}", g.rule());
        }
        let total = |nodes: &[SphereNode]| integrate(nodes, |_| 1.0);
        assert!((total(g.nodes()) - 4.0 * PI).abs() <= 1e-14);
        assert!((total(g.full_nodes()) - 4.0 * PI).abs() <= 1e-14);
    }
}

fn great_circle(n: usize) -> Vec<SphereNode> {
    (0..n)
        .map(|j| {
            let (s, c) = (std::f64::consts::TAU * j as f64 / n as f64).sin_cos();
            SphereNode { n: [c, s, 0.0], weight: std::f64::consts::TAU / n as f64 }
        })
        .collect()
}

#[test]
fn a_great_circle_with_the_2d_weights_is_a_legal_set() {
    let nodes = great_circle(12);
    let text: String = nodes
        .iter()
        .map(|n| format!("{:?} {:?} {:?} {:?}  # a node\n", n.n[0], n.n[1], n.n[2], n.weight))
        .collect();
    let text = format!("# the 2D limit\n\n{text}\n");
    let parsed = SphereGrid::parse_nodes(&text).unwrap();
    assert_eq!(parsed, nodes);
    let full = SphereGrid::from_nodes(parsed, SphereReduction::Full).unwrap();
    assert_eq!((full.rule(), full.degree()), (&SphereRule::Given, None));
    // The weights sum to 2π, the circle's length, and the set is not refused for it.
    assert!((integrate(full.nodes(), |_| 1.0) - 2.0 * PI).abs() <= 1e-14);
    // ∫ cos⁴θ dθ = 3π/4 on the circle, the 2D model's sum.
    assert!((integrate(full.nodes(), |n| n[0].powi(4)) - 0.75 * PI).abs() <= 1e-14);
    let a = SphereGrid::from_nodes(nodes.clone(), SphereReduction::Antipodal).unwrap();
    assert_eq!(a.len(), 6);
    // cos(π/2) is not exactly 0 in floating point: the octant finds θ = π/2's images to
    // 1e-12, not exactly, and the orbits are still the right ones.
    let o = SphereGrid::from_nodes(nodes, SphereReduction::Octant).unwrap();
    assert_eq!(o.len(), 4);
    let f = |n: [f64; 3]| n[0].powi(4) + (n[1] * n[1]).exp();
    assert!((integrate(o.nodes(), f) - integrate(full.nodes(), f)).abs() <= 1e-14);
}

#[test]
fn unknown_and_refused_lebedev_sizes_name_the_nearest_offered_ones() {
    for (points, below, above) in
        [(75, Some(50), Some(86)), (0, None, Some(6)), (6000, Some(5810), None)]
    {
        let e = SphereGrid::lebedev(points, SphereReduction::Full).unwrap_err();
        assert_eq!(e, SphereGridError::UnknownLebedevSize { points, below, above });
        let msg = e.to_string();
        assert!(msg.contains(&format!("points = {points}")), "{msg}");
        for s in below.iter().chain(&above) {
            assert!(msg.contains(&s.to_string()), "{msg}");
        }
    }
    let e = SphereGrid::lebedev(230, SphereReduction::Octant).unwrap_err();
    assert_eq!(
        e,
        SphereGridError::NegativeLebedevWeights {
            points: 230,
            degree: 25,
            negative: 6,
            below: Some(194),
            above: Some(302)
        }
    );
    let msg = e.to_string();
    assert!(msg.contains("230") && msg.contains("negative") && msg.contains("194 below"), "{msg}");
    assert!(matches!(
        SphereGrid::lebedev(74, SphereReduction::Full),
        Err(SphereGridError::NegativeLebedevWeights { below: Some(50), above: Some(86), .. })
    ));
}

#[test]
fn bad_product_rules_are_refused() {
    let e = SphereGrid::product(0, 4, SphereReduction::Full).unwrap_err();
    assert_eq!(e, SphereGridError::ProductZero { field: "polar" });
    assert!(e.to_string().contains("polar = 0"));
    let e = SphereGrid::product(3, 0, SphereReduction::Full).unwrap_err();
    assert_eq!(e, SphereGridError::ProductZero { field: "azimuthal" });
    for reduction in [SphereReduction::Antipodal, SphereReduction::Octant] {
        let e = SphereGrid::product(3, 5, reduction).unwrap_err();
        assert_eq!(e, SphereGridError::OddAzimuthal { azimuthal: 5, reduction });
        assert!(e.to_string().contains("azimuthal = 5 is odd"));
    }
    let e = SphereGrid::product(4097, 1, SphereReduction::Full).unwrap_err();
    assert_eq!(e, SphereGridError::ProductPolarTooLarge { polar: 4097 });
    assert!(e.to_string().contains("polar = 4097: expected at most 4096"), "{e}");
    for (p, q) in [(4096, 4097), (2, usize::MAX)] {
        let e = SphereGrid::product(p, q, SphereReduction::Full).unwrap_err();
        assert_eq!(e, SphereGridError::ProductTooLarge { polar: p, azimuthal: q });
        assert!(e.to_string().contains(&p.to_string()));
    }
}

#[test]
fn node_files_with_errors_name_the_line_and_the_value() {
    let parse = SphereGrid::parse_nodes;
    let ok = "1 0 0 1.5\n";
    assert_eq!(parse(ok).unwrap(), vec![SphereNode { n: [1.0, 0.0, 0.0], weight: 1.5 }]);
    let cases: [(&str, SphereGridError, &str); 8] = [
        ("# header\n1 0 0\n", SphereGridError::Fields { line: 2, found: 3 }, "line 2: 3 fields"),
        (
            "1 0 0 1\n\n0 x 1 1\n",
            SphereGridError::Number { line: 3, field: "n2", text: "x".into() },
            "n2 = \"x\"",
        ),
        (
            "1 1 0 1\n",
            SphereGridError::NotUnit {
                at: NodeAt::Line(1),
                n: [1.0, 1.0, 0.0],
                norm: 2.0_f64.sqrt(),
            },
            "not normalised",
        ),
        ("1 0 0 0\n", SphereGridError::Weight { at: NodeAt::Line(1), weight: 0.0 }, "weight = 0"),
        (
            "1 0 0 -2\n",
            SphereGridError::Weight { at: NodeAt::Line(1), weight: -2.0 },
            "weight = -2",
        ),
        (
            "0 1 0 1\n1 0 0 inf\n",
            SphereGridError::Weight { at: NodeAt::Line(2), weight: f64::INFINITY },
            "line 2: weight = inf",
        ),
        (
            "1 0 0 1\n0 1 0 1\n1 0 0 2 # again\n",
            SphereGridError::Duplicate {
                first: NodeAt::Line(1),
                second: NodeAt::Line(3),
                n: [1.0, 0.0, 0.0],
            },
            "line 1 and line 3",
        ),
        ("# nothing\n\n   \n", SphereGridError::Empty, "no node"),
    ];
    for (text, error, words) in cases {
        let e = parse(text).unwrap_err();
        assert_eq!(e, error, "{text:?}");
        assert!(e.to_string().contains(words), "{text:?}: {e}");
    }
    // 2e-12 off unit length is refused, with the line counting comments (the norm's last
    // bit is sqrt's, so the message is checked, not the number).
    let e = parse("0 0 1 1\n# c\n0 1.000000000002 0 1\n").unwrap_err();
    assert!(matches!(
        e,
        SphereGridError::NotUnit { at: NodeAt::Line(3), n: [0.0, 1.000000000002, 0.0], .. }
    ));
    assert!(
        e.to_string()
            .starts_with("line 3: direction [0.0, 1.000000000002, 0.0] has norm 1.0000000000"),
        "{e}"
    );
    // A NaN direction is not a unit vector (and not silently accepted).
    let e = parse("nan 0 0 1\n").unwrap_err();
    assert!(
        matches!(e, SphereGridError::NotUnit { at: NodeAt::Line(1), norm, .. } if norm.is_nan())
    );
    // A direction within 1e-12 of unit length is taken as given.
    let n = parse("0 0 1.0000000000009 1\n").unwrap();
    assert_eq!(n[0].n, [0.0, 0.0, 1.0000000000009]);
}

#[test]
fn given_sets_that_break_a_reduction_are_refused() {
    let node = |n: [f64; 3], weight: f64| SphereNode { n, weight };
    let e = SphereGrid::from_nodes(vec![], SphereReduction::Full).unwrap_err();
    assert_eq!(e, SphereGridError::Empty);
    let e = SphereGrid::from_nodes(
        vec![node([0.0, 0.6, 0.8], 1.0), node([0.0, 0.6, 0.7], 1.0)],
        SphereReduction::Full,
    )
    .unwrap_err();
    assert!(matches!(e, SphereGridError::NotUnit { at: NodeAt::Node(1), .. }), "{e}");
    assert!(e.to_string().starts_with("node 1: direction [0.0, 0.6, 0.7]"), "{e}");

    // An antipodal pair: fine for Antipodal, not for the octant (no (−0.6, 0.8, 0) image…).
    let pair = vec![node([0.6, 0.8, 0.0], 1.0), node([-0.6, -0.8, 0.0], 1.0)];
    assert_eq!(SphereGrid::from_nodes(pair.clone(), SphereReduction::Antipodal).unwrap().len(), 1);
    let e = SphereGrid::from_nodes(pair, SphereReduction::Octant).unwrap_err();
    assert_eq!(
        e,
        SphereGridError::NotInvariant {
            reduction: SphereReduction::Octant,
            node: 0,
            n: [0.6, 0.8, 0.0],
            flip: [-1, 1, 1]
        }
    );
    assert!(e.to_string().contains("(−n1, n2, n3)"), "{e}");
    // …and a lone direction is not antipodal.
    let e = SphereGrid::from_nodes(vec![node([0.0, 0.0, 1.0], 2.0)], SphereReduction::Antipodal)
        .unwrap_err();
    assert!(matches!(e, SphereGridError::NotInvariant { flip: [-1, -1, -1], .. }), "{e}");
    // An antipodal pair with different weights.
    let e = SphereGrid::from_nodes(
        vec![node([0.0, 0.0, 1.0], 2.0), node([0.0, 0.0, -1.0], 2.0 + 1e-9)],
        SphereReduction::Antipodal,
    )
    .unwrap_err();
    assert!(matches!(e, SphereGridError::WeightNotInvariant { node: 0, image: 1, .. }), "{e}");
    assert!(e.to_string().contains("weight 2"), "{e}");
    // A rotated Lebedev rule is still a rule of its degree, but not octant-symmetric.
    let (c, s) = (0.3_f64.cos(), 0.3_f64.sin());
    let rotated: Vec<SphereNode> = SphereGrid::lebedev(26, SphereReduction::Full)
        .unwrap()
        .nodes()
        .iter()
        .map(|n| node([c * n.n[0] - s * n.n[1], s * n.n[0] + c * n.n[1], n.n[2]], n.weight))
        .collect();
    assert!(SphereGrid::from_nodes(rotated.clone(), SphereReduction::Antipodal).is_ok());
    let e = SphereGrid::from_nodes(rotated, SphereReduction::Octant).unwrap_err();
    assert!(matches!(e, SphereGridError::NotInvariant { .. }), "{e}");
}
