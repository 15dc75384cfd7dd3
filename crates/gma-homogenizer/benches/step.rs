//! One homogenised step of the full law at `N_θ` = 90 … 16384, sequential and on rayon's
//! pool: where parallelism pays on this machine, and so where
//! `DEFAULT_PARALLEL_THRESHOLD` belongs; and in 3D (`step3d`), a loading step of the full law
//! on Lebedev rules of 110, 302 and 590 points, full, antipodal and octant-reduced, with and
//! without the 6×6 consistent tangent (`docs/model.md` §10); and (`step3d_effects`) the same
//! loading step at Lebedev 302 (antipodal) with every effect on and with each effect off, each
//! a [`MaterialSpec`] built by [`build`], in which the effects that are off are not computed
//! (`docs/hard-cases.md`, "In space").
//!
//! The states are those of an oedometric loading to `G = 0.05` (steps of 1e-3), and the
//! measured step goes on to `G = 0.0501`: the typical loading step, with damage and plasticity
//! active in every compressed direction. The rayon variant forces the parallel path
//! (threshold 0) so that it is measured on small grids too.
//!
//! With `GMA_CALLGRIND=1` each sequential step is run once (`run_step`, never inlined) instead
//! of timed, for instruction counts: `GMA_CALLGRIND=1 valgrind --tool=callgrind
//! --toggle-collect='*run_step*' <bench binary>` counts every grid's step together, so run it
//! with `GMA_CALLGRIND=<N_θ>` to count one grid; `GMA_CALLGRIND=effects:<variant>` (`all`,
//! `no_duffing`, …, `sliding`, `sliding_dilatant`) runs one 3D effect variant's step once, in
//! `run_material_step`;
//! `GMA_CALLGRIND=sphere:<points>:<full|antipodal|octant>` runs the `step3d` loading step of
//! one Lebedev rule and reduction once, in `run_sphere_step` (add `+tangent` to the reduction
//! for the step with its 6×6 tangent).

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use gma_homogenizer::Homogenized;
use gma_homogenizer::{
    Grid, Homogenizer, Material, MaterialSpec, OrientationGrid, Parallelism, SolidGrid, SphereGrid,
    SphereReduction, States, StatesMut, StatesRef, build,
};
use gma_kinematics::{Sym2, Sym3};
use gma_law::{EffectFlags, Full, GmaLaw, PairState, Specimen};

/// The grid sizes measured.
const N_THETA: [usize; 6] = [64, 90, 360, 1024, 4096, 16384];

/// The oedometric strain at vertical strain `g` (`G22 = −G`, no lateral strain).
fn strain(g: f64) -> Sym2 {
    Sym2 { xx: 0.0, yy: -g, xy: 0.0 }
}

/// The converged states after loading to `G = 0.05`.
fn loaded(h: &Homogenizer<'_, GmaLaw<Full>>) -> Vec<PairState> {
    let mut states = h.virgin_states();
    let mut next = states.clone();
    for i in 1..=50 {
        h.step(&strain(1e-3 * i as f64), &states, &mut next).expect("the paper's path converges");
        std::mem::swap(&mut states, &mut next);
    }
    states
}

/// One step: what is timed, and what callgrind counts.
#[inline(never)]
fn run_step(
    h: &Homogenizer<'_, GmaLaw<Full>>,
    g: &Sym2,
    old: &[PairState],
    new: &mut [PairState],
) -> Homogenized {
    h.step(black_box(g), old, new).unwrap()
}

fn step(c: &mut Criterion) {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
    let mut group = c.benchmark_group("step");
    group.sample_size(30).warm_up_time(Duration::from_millis(300));
    group.measurement_time(Duration::from_secs(2));
    for n_theta in N_THETA {
        let grid = OrientationGrid::new(n_theta, OrientationGrid::best_reduction(n_theta, true))
            .expect("a valid grid");
        group.throughput(Throughput::Elements(grid.len() as u64));
        for (name, parallelism) in
            [("sequential", Parallelism::Sequential), ("rayon", Parallelism::Rayon)]
        {
            let h = Homogenizer::new(&law, &grid)
                .with_parallelism(parallelism)
                .with_parallel_threshold(0);
            let old = loaded(&h);
            let mut new = old.clone();
            let g = strain(0.0501);
            group.bench_with_input(BenchmarkId::new(name, n_theta), &n_theta, |b, _| {
                b.iter(|| black_box(run_step(&h, &g, &old, &mut new)))
            });
        }
    }
    group.finish();
}

/// The oedometric strain in 3D at vertical strain `g` (`G33 = −G`).
fn strain3(g: f64) -> Sym3 {
    Sym3::new([0.0, 0.0, -g, 0.0, 0.0, 0.0])
}

/// The converged states of `nodes` directions after the 3D oedometric loading to `G = 0.05`
/// (steps of 1e-3) through `step`.
fn loaded3(
    nodes: usize,
    step: impl Fn(&Sym3, &[PairState], &mut [PairState]) -> Result<(), String>,
) -> Vec<PairState> {
    let mut old = vec![PairState::VIRGIN; nodes];
    let mut new = old.clone();
    for i in 1..=50 {
        step(&strain3(1e-3 * i as f64), &old, &mut new).expect("the path converges");
        std::mem::swap(&mut old, &mut new);
    }
    old
}

/// One step in space (with its tangent if asked): what callgrind counts for `step3d`.
#[inline(never)]
fn run_sphere_step(
    h: &Homogenizer<'_, GmaLaw<Full>, SolidGrid>,
    g: &Sym3,
    old: &[PairState],
    new: &mut [PairState],
    tangent: bool,
) -> f64 {
    let s = h.step(black_box(g), old, new).unwrap();
    let t = if tangent {
        black_box(h.tangent(g, old, new));
        1.0
    } else {
        0.0
    };
    s.stress.zz + t
}

/// `GMA_CALLGRIND=sphere:<points>:<reduction>[+tangent]`: one `step3d` step, once.
fn callgrind_sphere(spec: &str) {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
    let mut parts = spec.split(':');
    let points: usize =
        parts.next().and_then(|p| p.parse().ok()).expect("sphere:<points>:<reduction>");
    let reduction = parts.next().unwrap_or("full");
    let (reduction, tangent) = match reduction.strip_suffix("+tangent") {
        Some(r) => (r, true),
        None => (reduction, false),
    };
    let r = match reduction {
        "full" => SphereReduction::Full,
        "antipodal" => SphereReduction::Antipodal,
        "octant" => SphereReduction::Octant,
        other => panic!("reduction {other}: expected full, antipodal or octant"),
    };
    let grid =
        SolidGrid::with_default_density(SphereGrid::lebedev(points, r).expect("an offered rule"));
    let h = Homogenizer::new(&law, &grid).with_parallelism(Parallelism::Sequential);
    let old = loaded3(grid.len(), |g, old, new| {
        h.step(g, old, new).map(|_| ()).map_err(|e| e.to_string())
    });
    let mut new = old.clone();
    let v = run_sphere_step(&h, &strain3(0.0501), &old, &mut new, tangent);
    println!("Lebedev {points} {reduction} ({} nodes, tangent {tangent}): {v:e}", grid.len());
}

fn step3d(c: &mut Criterion) {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
    let mut group = c.benchmark_group("step3d");
    group.sample_size(30).warm_up_time(Duration::from_millis(300));
    group.measurement_time(Duration::from_secs(2));
    for points in [110, 302, 590] {
        for (name, reduction) in [
            ("full", SphereReduction::Full),
            ("antipodal", SphereReduction::Antipodal),
            ("octant", SphereReduction::Octant),
        ] {
            let sphere = SphereGrid::lebedev(points, reduction).expect("an offered rule");
            let grid = SolidGrid::with_default_density(sphere);
            let h = Homogenizer::new(&law, &grid).with_parallelism(Parallelism::Sequential);
            let old = loaded3(grid.len(), |g, old, new| {
                h.step(g, old, new).map(|_| ()).map_err(|e| e.to_string())
            });
            let mut new = old.clone();
            let g = strain3(0.0501);
            group.throughput(Throughput::Elements(grid.len() as u64));
            group.bench_with_input(BenchmarkId::new(name, points), &points, |b, _| {
                b.iter(|| black_box(h.step(black_box(&g), &old, &mut new).unwrap()))
            });
            h.step(&g, &old, &mut new).unwrap();
            group.bench_with_input(
                BenchmarkId::new(format!("{name}+tangent"), points),
                &points,
                |b, _| {
                    b.iter(|| {
                        let s = h.step(black_box(&g), &old, &mut new).unwrap();
                        black_box((s, h.tangent(&g, &old, &new)))
                    })
                },
            );
        }
    }
    group.finish();
}

/// Every effect on, then each one off.
fn effect_variants() -> Vec<(&'static str, EffectFlags)> {
    let all = EffectFlags::default();
    let off = |f: fn(&mut EffectFlags)| {
        let mut e = all;
        f(&mut e);
        e
    };
    vec![
        ("all", all),
        ("no_duffing", off(|e| e.duffing = false)),
        ("no_tension_compression", off(|e| e.tension_compression = false)),
        ("no_normal_damage", off(|e| e.normal_damage = false)),
        ("no_tangential_damage", off(|e| e.tangential_damage = false)),
        ("no_plasticity", off(|e| e.plasticity = false)),
        ("sliding", off(|e| e.tangential_plasticity = true)),
        ("sliding_dilatant", off(|e| e.tangential_plasticity = true)),
    ]
}

/// A loaded material of one effect variant at Lebedev 302 (antipodal), sequential.
struct Variant {
    name: &'static str,
    material: Box<dyn Material<SolidGrid>>,
    old: States,
}

/// The states of `m` after 50 steps of the loading path of [`loaded3`].
fn loaded_material(m: &dyn Material<SolidGrid>) -> States {
    let mut old = m.virgin_states();
    let mut new = old.clone();
    for i in 1..=50 {
        m.step(&strain3(1e-3 * i as f64), old.as_ref(), new.as_mut()).expect("the path converges");
        std::mem::swap(&mut old, &mut new);
    }
    old
}

/// Every variant of [`effect_variants`], built by [`build`] and loaded by [`loaded3`].
fn effect_materials() -> Vec<Variant> {
    let sphere = SphereGrid::lebedev(302, SphereReduction::Antipodal).expect("an offered rule");
    let grid = SolidGrid::with_default_density(sphere);
    effect_variants()
        .into_iter()
        .map(|(name, effects)| {
            let mut spec = MaterialSpec::new(Specimen::Toyoura.params(), grid.clone());
            spec.effects = effects;
            if name == "sliding_dilatant" {
                // tan ψ = 0.2: the slip solve iterates on the normal update (docs/model.md §11.4).
                spec.params.psi = 0.2;
            }
            spec.parallelism = Parallelism::Sequential;
            let material = build(&spec).expect("Table 1 is valid");
            let old = loaded_material(material.as_ref());
            Variant { name, material, old }
        })
        .collect()
}

/// One step of a variant: what is timed, and what callgrind counts.
#[inline(never)]
fn run_material_step(
    m: &dyn Material<SolidGrid>,
    g: &Sym3,
    old: StatesRef<'_>,
    new: StatesMut<'_>,
) -> Homogenized<Sym3> {
    m.step(black_box(g), old, new).unwrap()
}

fn step3d_effects(c: &mut Criterion) {
    let mut group = c.benchmark_group("step3d_effects");
    group.sample_size(30).warm_up_time(Duration::from_millis(300));
    group.measurement_time(Duration::from_secs(2));
    let g = strain3(0.0501);
    for v in effect_materials() {
        let mut new = v.old.clone();
        group.throughput(Throughput::Elements(v.old.len() as u64));
        group.bench_function(BenchmarkId::new(v.name, 302), |b| {
            b.iter(|| black_box(run_material_step(&*v.material, &g, v.old.as_ref(), new.as_mut())))
        });
    }
    group.finish();
}

criterion_group!(benches, step, step3d, step3d_effects);

fn main() {
    if let Some(which) = std::env::var_os("GMA_CALLGRIND") {
        if let Some(spec) = which.to_str().and_then(|w| w.strip_prefix("sphere:")) {
            callgrind_sphere(spec);
            return;
        }
        // `GMA_CALLGRIND=effects:<variant>`: the 3D step of one effect variant, once.
        if let Some(name) = which.to_str().and_then(|w| w.strip_prefix("effects:")) {
            for v in effect_materials().into_iter().filter(|v| v.name == name) {
                let mut new = v.old.clone();
                let s =
                    run_material_step(&*v.material, &strain3(0.0501), v.old.as_ref(), new.as_mut());
                println!("{}: S33 = {:e}", v.name, s.stress.zz);
            }
            return;
        }
        let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
        let which: Option<usize> = which.to_str().and_then(|s| s.parse().ok());
        for n_theta in N_THETA.into_iter().filter(|&n| which.is_none_or(|w| w == n)) {
            let grid =
                OrientationGrid::new(n_theta, OrientationGrid::best_reduction(n_theta, true))
                    .expect("a valid grid");
            let h = Homogenizer::new(&law, &grid).with_parallelism(Parallelism::Sequential);
            let old = loaded(&h);
            let mut new = old.clone();
            let s = run_step(&h, &strain(0.0501), &old, &mut new);
            println!("N_theta = {n_theta} ({} nodes): S22 = {:e}", grid.len(), s.stress.yy);
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
