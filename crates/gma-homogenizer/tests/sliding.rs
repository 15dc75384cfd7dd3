//! The homogenizer with tangential plasticity (`gma_law::Sliding`, `docs/model.md` §11): the
//! consistent tangent in the plane and in space against central differences, the exact
//! reductions (antipodal, quadrant, octant) against the full rules, μ → ∞ against the law
//! without sliding, the energy balance over a closed strain cycle, and shear at constant
//! normal stresses (saturation, and a residual stress after the cycle).

// Tangent entries are compared by row and column index.
#![allow(clippy::needless_range_loop)]

use gma_homogenizer::{
    Grid, Homogenized, Homogenizer, OrientationGrid, Reduction, SolidGrid, SphereGrid,
    SphereReduction, Tensor, TensorOf,
};
use gma_kinematics::{Sym2, Sym3};
use gma_law::{
    ConsistentTangent, EffectSet, Effects, Full, GmaLaw, LawError, PairLaw, Params, Sliding,
    Specimen,
};

type Linear = EffectSet<false, false, false, false, false>;

fn friction(mu: f64, psi: f64) -> Params {
    let mut p = Specimen::Toyoura.params();
    p.mu = mu;
    p.psi = psi;
    p
}

fn lebedev(points: usize, reduction: SphereReduction) -> SolidGrid {
    SolidGrid::with_default_density(SphereGrid::lebedev(points, reduction).unwrap())
}

/// Runs `path` and returns every step's homogenised response and the last step's states.
fn run<L, G>(h: &Homogenizer<'_, L, G>, path: &[TensorOf<G>]) -> Vec<Homogenized<TensorOf<G>>>
where
    L: PairLaw<Error = LawError>,
    G: Grid,
{
    let mut old = h.virgin_states();
    let mut new = old.clone();
    let mut out = Vec::new();
    for g in path {
        out.push(h.step(g, &old, &mut new).unwrap());
        std::mem::swap(&mut old, &mut new);
    }
    out
}

fn largest<T: Tensor>(h: &[Homogenized<T>]) -> f64 {
    h.iter().flat_map(|x| x.stress.components().as_ref().to_vec()).fold(0.0, |a, v| a.max(v.abs()))
}

/// The largest difference of two runs' stresses over the larger stress, and of their energies
/// over the larger energy.
fn difference<T: Tensor>(a: &[Homogenized<T>], b: &[Homogenized<T>]) -> (f64, f64) {
    let (s, e) = (largest(b), b.iter().fold(0.0f64, |m, x| m.max(x.energy.abs())));
    let mut out = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        for (u, v) in x.stress.components().as_ref().iter().zip(y.stress.components().as_ref()) {
            out.0 = out.0.max((u - v).abs() / s);
        }
        out.1 = out.1.max((x.energy - y.energy).abs() / e);
    }
    out
}

fn ramp<T>(n: usize, f: impl Fn(f64) -> T) -> Vec<T> {
    (1..=n).map(|i| f(i as f64 / n as f64)).collect()
}

/// Compression with a shear that goes out, reverses and comes back: slip both ways.
fn sheared_plane(n: usize) -> Vec<Sym2> {
    ramp(n, |s| {
        let shear = (2.0 * std::f64::consts::PI * s).sin();
        Sym2::new(-0.001 * s, -0.003 * s, 0.004 * shear)
    })
}

fn sheared_space(n: usize) -> Vec<Sym3> {
    ramp(n, |s| {
        let a = (2.0 * std::f64::consts::PI * s).sin();
        Sym3::new([-0.001 * s, -0.003 * s, -0.002 * s, 0.004 * a, -0.002 * a, 0.003 * s])
    })
}

/// Central differences of the stress of one step from `old` against the consistent tangent,
/// each entry relative to the largest entry.
fn check_tangent<L, G>(h: &Homogenizer<'_, L, G>, path: &[TensorOf<G>], what: &str)
where
    L: ConsistentTangent<Error = LawError>,
    G: Grid,
    <TensorOf<G> as Tensor>::Tangent: AsRef<[<TensorOf<G> as Tensor>::Components]>,
{
    let mut old = h.virgin_states();
    let mut new = old.clone();
    for g in &path[..path.len() - 1] {
        h.step(g, &old, &mut new).unwrap();
        std::mem::swap(&mut old, &mut new);
    }
    let g = path[path.len() - 1];
    h.step(&g, &old, &mut new).unwrap();
    let t = h.tangent(&g, &old, &new);
    let rows = t.as_ref();
    let scale = rows.iter().flat_map(|r| r.as_ref().to_vec()).fold(0.0, |a: f64, v| a.max(v.abs()));
    let n = g.components().as_ref().len();
    let mut trial = old.clone();
    for k in 0..n {
        let h_k = 1e-8;
        let at = |d: f64, trial: &mut Vec<L::State>| {
            let mut c = g.components();
            c.as_mut()[k] += d;
            h.step(&TensorOf::<G>::from_components(c), &old, trial).unwrap().stress.components()
        };
        let (p, m) = (at(h_k, &mut trial), at(-h_k, &mut trial));
        for i in 0..n {
            let fd = (p.as_ref()[i] - m.as_ref()[i]) / (2.0 * h_k);
            let err = (rows[i].as_ref()[k] - fd).abs() / scale;
            assert!(err < 1e-5, "{what}: dS{i}/dG{k} = {:e} vs FD {fd:e}", rows[i].as_ref()[k]);
        }
    }
    // The path slips: the tangent is not the elastic one.
    assert!(new.iter().zip(&old).any(|(n, o)| format!("{n:?}") != format!("{o:?}")), "{what}");
}

#[test]
fn the_tangent_with_sliding_matches_central_differences_in_the_plane_and_in_space() {
    for (p, what) in [(friction(0.2, 0.0), "no dilatancy"), (friction(0.2, 0.1), "dilatancy")] {
        let law = Sliding::<Full>::new(p).unwrap();
        // A generic point of the path (not at a reversal or a kink).
        let plane = OrientationGrid::new(30, Reduction::Full).unwrap();
        check_tangent(&Homogenizer::new(&law, &plane), &sheared_plane(37), &format!("2D {what}"));
        let space = lebedev(50, SphereReduction::Full);
        check_tangent(&Homogenizer::new(&law, &space), &sheared_space(37), &format!("3D {what}"));
    }
}

#[test]
fn the_reductions_stay_exact_with_sliding() {
    let law = Sliding::<Full>::new(friction(0.2, 0.1)).unwrap();
    let full = OrientationGrid::new(72, Reduction::Full).unwrap();
    let anti = OrientationGrid::new(72, Reduction::Antipodal).unwrap();
    let quad = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
    let path = sheared_plane(80);
    let reference = run(&Homogenizer::new(&law, &full), &path);
    let (ds, de) = difference(&run(&Homogenizer::new(&law, &anti), &path), &reference);
    assert!(ds <= 1e-14 && de <= 1e-14, "antipodal, plane: {ds:e}, {de:e}");
    let oedometric: Vec<Sym2> = ramp(80, |s| Sym2::new(0.002 * s, -0.006 * s, 0.0));
    let reference = run(&Homogenizer::new(&law, &full), &oedometric);
    let (ds, de) = difference(&run(&Homogenizer::new(&law, &quad), &oedometric), &reference);
    assert!(ds <= 1e-14 && de <= 1e-14, "quadrant, plane: {ds:e}, {de:e}");

    let full = lebedev(110, SphereReduction::Full);
    let anti = lebedev(110, SphereReduction::Antipodal);
    let octant = lebedev(110, SphereReduction::Octant);
    let path = sheared_space(60);
    let reference = run(&Homogenizer::new(&law, &full), &path);
    let (ds, de) = difference(&run(&Homogenizer::new(&law, &anti), &path), &reference);
    assert!(ds <= 1e-14 && de <= 1e-14, "antipodal, space: {ds:e}, {de:e}");
    let triaxial: Vec<Sym3> =
        ramp(60, |s| Sym3::new([-0.006 * s, 0.002 * s, 0.001 * s, 0.0, 0.0, 0.0]));
    let reference = run(&Homogenizer::new(&law, &full), &triaxial);
    let (ds, de) = difference(&run(&Homogenizer::new(&law, &octant), &triaxial), &reference);
    assert!(ds <= 1e-14 && de <= 1e-14, "octant, space: {ds:e}, {de:e}");
}

#[test]
fn an_infinite_friction_and_cohesion_is_the_homogenised_law_without_sliding() {
    let mut p = Specimen::Toyoura.params();
    p.mu = 1e12;
    p.c_tau = 1e12 * p.k_c * p.l;
    let sliding = Sliding::<Full>::new(p).unwrap();
    let plain = GmaLaw::<Full>::new(p).unwrap();
    let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
    let path = sheared_plane(60);
    let (ds, de) = difference(
        &run(&Homogenizer::new(&sliding, &grid), &path),
        &run(&Homogenizer::new(&plain, &grid), &path),
    );
    assert!(ds <= 1e-12 && de <= 1e-12, "plane: {ds:e}, {de:e}");
    let grid = lebedev(50, SphereReduction::Antipodal);
    let path = sheared_space(40);
    let (ds, de) = difference(
        &run(&Homogenizer::new(&sliding, &grid), &path),
        &run(&Homogenizer::new(&plain, &grid), &path),
    );
    assert!(ds <= 1e-12 && de <= 1e-12, "space: {ds:e}, {de:e}");
}

/// work − Δ(stored) − dissipated over a closed strain cycle of `n` steps, over the work's
/// scale (the sum of |S : dG|).
fn defect<E: Effects>(p: Params, n: usize) -> (f64, f64) {
    let law = Sliding::<E>::new(p).unwrap();
    let grid = OrientationGrid::new(24, Reduction::Full).unwrap();
    let h = Homogenizer::new(&law, &grid);
    let mut path = sheared_plane(n);
    path.extend(ramp(n, |s| Sym2::new(-0.001 * (1.0 - s), -0.003 * (1.0 - s), 0.0)));
    let mut old = h.virgin_states();
    let mut new = old.clone();
    let (mut work, mut scale, mut dissipated) = (0.0, 0.0, 0.0);
    let (mut g0, mut s0) = (Sym2::default(), Sym2::default());
    for g in &path {
        let s = h.step(g, &old, &mut new).unwrap().stress;
        let (d, _) = h.dissipation(g, &old, &new);
        assert!(d >= 0.0, "dissipation {d:e} < 0");
        dissipated += d;
        let dw = 0.5
            * ((s.xx + s0.xx) * (g.xx - g0.xx)
                + (s.yy + s0.yy) * (g.yy - g0.yy)
                + 2.0 * (s.xy + s0.xy) * (g.xy - g0.xy));
        work += dw;
        scale += dw.abs();
        (g0, s0) = (*g, s);
        std::mem::swap(&mut old, &mut new);
    }
    let end = h.evaluate(&Sym2::default(), &old).energy;
    let (_, hardening) = h.dissipation(&Sym2::default(), &old, &old);
    assert!(dissipated > 1e-3 * scale, "the cycle slips: {dissipated:e} of {scale:e}");
    ((work - end - hardening - dissipated) / scale, dissipated / scale)
}

#[test]
fn over_a_closed_strain_cycle_work_is_stored_plus_dissipated_energy() {
    // Springs whose force is ∂U/∂u (no Duffing, no switch: docs/model.md §3, §11.5), with
    // friction, dilatancy, damage and plasticity: the defect is backward Euler's, first order
    // in the step.
    type Dissipative = EffectSet<false, false, true, true, true>;
    for (p, what) in [(friction(0.2, 0.0), "friction"), (friction(0.2, 0.1), "dilatancy")] {
        let (coarse, _) = defect::<Linear>(p, 200);
        let (fine, share) = defect::<Linear>(p, 1600);
        assert!(fine.abs() <= 1e-4, "{what}, linear: defect {fine:e} (coarse {coarse:e})");
        assert!(fine.abs() <= coarse.abs() / 4.0, "{what}: {coarse:e} -> {fine:e}");
        assert!(share > 0.01, "{what}: dissipated {share}");
        // With damage and plasticity too: with dilatancy the defect halves with the step
        // (measured −2.2e-4, −1.1e-4, …, −1.3e-5 from 200 to 3200 steps); without it, it is
        // below 1e-5 already at 200 steps (−2.1e-6; 1.1e-6 at 1600).
        let (coarse, _) = defect::<Dissipative>(p, 200);
        let (fine, _) = defect::<Dissipative>(p, 1600);
        assert!(fine.abs() <= 1e-4, "{what}, damage: defect {fine:e} (coarse {coarse:e})");
        assert!(
            fine.abs() <= coarse.abs() / 4.0 || coarse.abs().max(fine.abs()) <= 1e-5,
            "{what}, damage: {coarse:e} -> {fine:e}"
        );
    }
}

/// Shear at constant normal stresses S11 = S22 = `s_n`: G12 driven, G11 and G22 by Newton
/// with the consistent tangent. Returns (G12, S12) along the shear.
fn shear_at_constant_normal_stress<L: ConsistentTangent<Error = LawError>>(
    h: &Homogenizer<'_, L, OrientationGrid>,
    s_n: f64,
    shear: &[f64],
) -> Vec<(f64, f64)> {
    let mut old = h.virgin_states();
    let mut new = old.clone();
    let (mut g11, mut g22) = (0.0, 0.0);
    // Compress isotropically to s_n first, then shear.
    let mut targets: Vec<(f64, f64)> = (1..=20).map(|i| (0.0, s_n * i as f64 / 20.0)).collect();
    targets.extend(shear.iter().map(|&g12| (g12, s_n)));
    let mut out = Vec::new();
    for (g12, target) in targets {
        let mut s = Sym2::default();
        for _ in 0..50 {
            let g = Sym2::new(g11, g22, g12);
            s = h.step(&g, &old, &mut new).unwrap().stress;
            let r = [s.xx - target, s.yy - target];
            if r[0].abs().max(r[1].abs()) <= 1e-12 * s_n.abs() {
                break;
            }
            let t = h.tangent(&g, &old, &new);
            let det = t[0][0] * t[1][1] - t[0][1] * t[1][0];
            g11 -= (t[1][1] * r[0] - t[0][1] * r[1]) / det;
            g22 -= (t[0][0] * r[1] - t[1][0] * r[0]) / det;
        }
        let miss = (s.xx - target).abs().max((s.yy - target).abs());
        assert!(miss <= 1e-10 * s_n.abs(), "normal stresses {:e}, {:e} vs {target:e}", s.xx, s.yy);
        if std::env::var_os("GMA_SHEAR_DEBUG").is_some() {
            eprintln!("{g12:.5} {g11:.6e} {g22:.6e} {:.5e}", s.xy);
        }
        out.push((g12, s.xy));
        std::mem::swap(&mut old, &mut new);
    }
    out.split_off(20)
}

#[test]
fn shear_at_constant_normal_stress_saturates_and_leaves_a_residual_stress() {
    // Contacts that open carry (almost) no force, as in sand: with Table 1's k_t = 0.1 k_c and
    // Duffing stiffening the stretched directions' normal springs carry a growing share of
    // the shear by themselves, which no friction bounds (docs/model.md §11.8).
    type NoDuffing = EffectSet<false, true, true, true, true>;
    let mut p = friction(0.3, 0.0);
    p.k_t = 1e-4 * p.k_c;
    let law = Sliding::<NoDuffing>::new(p).unwrap();
    let grid = OrientationGrid::new(72, Reduction::Antipodal).unwrap();
    let h = Homogenizer::new(&law, &grid);
    let s22 = -2e-3 * p.k_c * p.l * p.l;
    let n = 400;
    let mut shear: Vec<f64> = (1..=n).map(|i| 0.02 * i as f64 / n as f64).collect();
    shear.extend((0..n).map(|i| 0.02 * (n - 1 - i) as f64 / n as f64));
    let path = shear_at_constant_normal_stress(&h, s22, &shear);
    let peak = path[n - 1].1;
    let quarter = path[n / 4 - 1].1;
    let (half, three_quarters) = (path[n / 2 - 1].1, path[3 * n / 4 - 1].1);
    // Saturation: the last quarter of the shear adds less than 2 % to the shear stress and
    // less than a twentieth of what the first quarter did; the first half gives 90 % of it.
    let last = peak - three_quarters;
    assert!(peak > 0.0 && last < 0.02 * peak, "{three_quarters:e} -> {peak:e}");
    assert!(last < 0.05 * quarter, "first quarter {quarter:e}, last {last:e}");
    assert!(half > 0.9 * peak, "{half:e} of {peak:e}");
    // Back to G12 = 0: a residual shear stress of the opposite sign remains.
    let residual = path[2 * n - 1].1;
    assert!(residual < -0.05 * peak, "residual {residual:e} of peak {peak:e}");
    // Without sliding the same shear keeps stiffening and gives its stress back.
    let plain = GmaLaw::<NoDuffing>::new(p).unwrap();
    let elastic = shear_at_constant_normal_stress(&Homogenizer::new(&plain, &grid), s22, &shear);
    assert!(elastic[n - 1].1 > 2.0 * peak, "{:e} vs {peak:e}", elastic[n - 1].1);
}
