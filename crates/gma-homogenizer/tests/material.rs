//! Tests of the type-erased material: the factory's 32 kernels, the stress tangent against
//! finite differences, and the commit/revert protocol of `DirectionStates`.

// Matrix entries are compared by row and column index.
#![allow(clippy::needless_range_loop)]

use gma_homogenizer::{
    DirectionStates, Homogenizer, LawMaterial, Material, MaterialSpec, OrientationGrid,
    Parallelism, Reduction, build,
};
use gma_kinematics::Sym2;
use gma_law::{EffectFlags, EffectSet, Effects, Elastic, Full, GmaLaw, LawError, Specimen};

fn component(s: &Sym2, k: usize) -> f64 {
    [s.xx, s.yy, s.xy][k]
}

fn with_component(s: &Sym2, k: usize, v: f64) -> Sym2 {
    let mut out = *s;
    match k {
        0 => out.xx = v,
        1 => out.yy = v,
        _ => out.xy = v,
    }
    out
}

fn flags_of(bits: usize) -> EffectFlags {
    EffectFlags {
        duffing: bits & 1 != 0,
        tension_compression: bits & 2 != 0,
        normal_damage: bits & 4 != 0,
        tangential_damage: bits & 8 != 0,
        plasticity: bits & 16 != 0,
    }
}

/// A short strain path with loading, shear and unloading, as a direction sees it.
fn path() -> [Sym2; 4] {
    [
        Sym2::new(-0.002, -0.01, 0.001),
        Sym2::new(-0.004, -0.02, 0.003),
        Sym2::new(-0.003, -0.012, 0.002),
        Sym2::new(0.001, 0.002, -0.001),
    ]
}

/// Runs `material` along `path`, committing every step; the stresses and final states.
fn stresses(material: &dyn Material) -> (Vec<Sym2>, Vec<gma_law::PairState>) {
    let mut states = DirectionStates::virgin(material);
    let out = path()
        .iter()
        .map(|g| {
            let h = states.step(material, g).unwrap();
            states.commit();
            h.stress
        })
        .collect();
    (out, states.committed().to_vec())
}

fn same_as_generic<E: Effects>(spec: &MaterialSpec) -> bool {
    let law = GmaLaw::<E>::new(spec.params).unwrap();
    let generic = LawMaterial::new(law, spec.grid.clone());
    stresses(&generic) == stresses(build(spec).unwrap().as_ref())
}

#[test]
fn every_flag_combination_builds_its_own_kernel() {
    let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
    let mut spec = MaterialSpec::new(Specimen::Toyoura.params(), grid);
    let mut distinct = Vec::new();
    for bits in 0..32 {
        spec.effects = flags_of(bits);
        let (s, _) = stresses(build(&spec).unwrap().as_ref());
        assert!(s.iter().all(|s| s.is_finite()), "bits {bits:05b}");
        distinct.push(s);
    }
    // Each effect changes the response on this path (none is silently ignored) ...
    for bits in 0..32 {
        for effect in 0..5 {
            let other = bits ^ (1 << effect);
            assert_ne!(distinct[bits], distinct[other], "bits {bits:05b} vs {other:05b}");
        }
    }
    // ... and the factory's kernel is the generic one, bit for bit, for the named sets.
    spec.effects = Full::flags();
    assert!(same_as_generic::<Full>(&spec));
    spec.effects = Elastic::flags();
    assert!(same_as_generic::<Elastic>(&spec));
    spec.effects = EffectSet::<false, true, false, true, true>::flags();
    assert!(same_as_generic::<EffectSet<false, true, false, true, true>>(&spec));
}

#[test]
fn invalid_parameters_are_refused_by_the_factory() {
    let grid = OrientationGrid::new(8, Reduction::Quadrant).unwrap();
    let mut spec = MaterialSpec::new(Specimen::Toyoura.params(), grid);
    spec.params.alpha = -1.0;
    assert!(matches!(build(&spec), Err(LawError::InvalidParameter { name: "alpha", .. })));
}

/// The homogenised tangent against central differences of the homogenised update, at a state
/// with shear, damage and plasticity, in every entry.
fn check_tangent<E: Effects>(what: &str) {
    let params = Specimen::Toyoura.params();
    let law = GmaLaw::<E>::new(params).unwrap();
    let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
    let hom = Homogenizer::new(&law, &grid);
    let mut states = DirectionStates::virgin(&hom);
    // A loaded state first, so that the tangent is taken on a yielded, damaged state.
    states.step(&hom, &Sym2::new(-0.004, -0.01, 0.002)).unwrap();
    states.commit();
    let g = Sym2::new(-0.005, -0.012, 0.0025);
    states.step(&hom, &g).unwrap();
    let t = states.tangent(&hom, &g);
    let mut scratch = states.trial().to_vec();
    let h = 1e-8;
    let modulus = params.k_c * params.l * params.l;
    for k in 0..3 {
        let gp = with_component(&g, k, component(&g, k) + h);
        let gm = with_component(&g, k, component(&g, k) - h);
        let sp = hom.step(&gp, states.committed(), &mut scratch).unwrap().stress;
        let sm = hom.step(&gm, states.committed(), &mut scratch).unwrap().stress;
        for i in 0..3 {
            let fd = (component(&sp, i) - component(&sm, i)) / (2.0 * h);
            let err = (t[i][k] - fd).abs() / modulus.max(fd.abs());
            assert!(err < 1e-5, "{what}: dS{i}/dG{k} analytic {:e} vs FD {fd:e}", t[i][k]);
        }
    }
}

#[test]
fn homogenised_tangent_matches_finite_differences() {
    check_tangent::<Full>("full");
    check_tangent::<Elastic>("elastic");
    check_tangent::<EffectSet<true, true, true, true, false>>("damage, no plasticity");
    check_tangent::<EffectSet<false, false, false, false, true>>("plasticity only");
}

#[test]
fn commit_and_revert_follow_the_trial_protocol() {
    let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
    let spec = MaterialSpec::new(Specimen::Toyoura.params(), grid);
    let material = build(&spec).unwrap();
    let m = material.as_ref();
    let mut states = DirectionStates::virgin(m);
    let g = Sym2::new(-0.004, -0.02, 0.003);
    let first = states.step(m, &g).unwrap();
    assert!(states.pending());
    let trial = states.trial().to_vec();
    assert_ne!(trial.as_slice(), states.committed(), "the step yields");
    // Integrating twice from the same committed states gives the same bits.
    assert_eq!(states.step(m, &g).unwrap(), first);
    assert_eq!(states.trial(), trial.as_slice());
    // Revert discards the trial: the committed states are still virgin.
    let virgin = states.committed().to_vec();
    states.revert();
    assert!(!states.pending());
    assert_eq!(states.trial(), virgin.as_slice());
    // A failing step (non-finite strain) leaves the committed states and no pending trial.
    states.step(m, &g).unwrap();
    assert!(states.step(m, &Sym2::new(f64::NAN, 0.0, 0.0)).is_err());
    assert!(!states.pending());
    assert_eq!(states.committed(), virgin.as_slice());
    // Commit makes the trial the committed state.
    states.step(m, &g).unwrap();
    states.commit();
    assert_eq!(states.committed(), trial.as_slice());
    assert_eq!(states.trial(), trial.as_slice());
}

#[test]
fn sequential_and_parallel_materials_agree_bit_for_bit() {
    let grid = OrientationGrid::new(4096, Reduction::Antipodal).unwrap();
    let mut spec = MaterialSpec::new(Specimen::Toyoura.params(), grid);
    spec.parallelism = Parallelism::Sequential;
    let seq = build(&spec).unwrap();
    spec.parallelism = Parallelism::Rayon;
    let par = build(&spec).unwrap();
    assert!(par.runs_parallel() && !seq.runs_parallel());
    assert_eq!(stresses(seq.as_ref()), stresses(par.as_ref()));
}
