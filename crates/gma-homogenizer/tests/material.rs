//! Tests of the type-erased material: the factory's 64 kernels (32 with tangential
//! plasticity), the stress tangent against finite differences, and the commit/revert protocol
//! of `DirectionStates`.

// Matrix entries are compared by row and column index.
#![allow(clippy::needless_range_loop)]

use gma_homogenizer::{
    DirectionStates, Homogenizer, LawMaterial, Material, MaterialSpec, OrientationGrid,
    Parallelism, Reduction, StateKind, States, build,
};
use gma_kinematics::Sym2;
use gma_law::{
    EffectFlags, EffectSet, Effects, Elastic, Full, GmaLaw, LawError, PairState, Sliding, Specimen,
};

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
        tangential_plasticity: bits & 32 != 0,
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
fn stresses(material: &dyn Material) -> (Vec<Sym2>, States) {
    let mut states = DirectionStates::virgin(material);
    let out = path()
        .iter()
        .map(|g| {
            let h = states.step(material, g).unwrap();
            states.commit();
            h.stress
        })
        .collect();
    (out, states.committed().to_states())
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
    for bits in 0..64 {
        spec.effects = flags_of(bits);
        let material = build(&spec).unwrap();
        let kind = if bits & 32 != 0 { StateKind::Sliding } else { StateKind::Pair };
        assert_eq!(material.state_kind(), kind, "bits {bits:06b}");
        let (s, _) = stresses(material.as_ref());
        assert!(s.iter().all(|s| s.is_finite()), "bits {bits:06b}");
        distinct.push(s);
    }
    // Each effect changes the response on this path (none is silently ignored) ...
    for bits in 0..64 {
        for effect in 0..6 {
            let other = bits ^ (1 << effect);
            assert_ne!(distinct[bits], distinct[other], "bits {bits:06b} vs {other:06b}");
        }
    }
    // ... and the factory's kernel is the generic one, bit for bit, for the named sets.
    spec.effects = Full::flags();
    assert!(same_as_generic::<Full>(&spec));
    spec.effects = Elastic::flags();
    assert!(same_as_generic::<Elastic>(&spec));
    spec.effects = EffectSet::<false, true, false, true, true>::flags();
    assert!(same_as_generic::<EffectSet<false, true, false, true, true>>(&spec));
    // ... and with tangential plasticity, the factory's kernel is `Sliding` over the same law.
    spec.effects = EffectFlags { tangential_plasticity: true, ..Full::flags() };
    let sliding = LawMaterial::new(Sliding::<Full>::new(spec.params).unwrap(), spec.grid.clone());
    assert_eq!(stresses(&sliding), stresses(build(&spec).unwrap().as_ref()));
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
    let mut scratch = states.trial().of::<PairState>().unwrap().to_vec();
    let committed = states.committed().of::<PairState>().unwrap();
    let h = 1e-8;
    let modulus = params.k_c * params.l * params.l;
    for k in 0..3 {
        let gp = with_component(&g, k, component(&g, k) + h);
        let gm = with_component(&g, k, component(&g, k) - h);
        let sp = hom.step(&gp, committed, &mut scratch).unwrap().stress;
        let sm = hom.step(&gm, committed, &mut scratch).unwrap().stress;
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
    let trial = states.trial().to_states();
    assert_ne!(trial.as_ref(), states.committed(), "the step yields");
    // Integrating twice from the same committed states gives the same bits.
    assert_eq!(states.step(m, &g).unwrap(), first);
    assert_eq!(states.trial(), trial.as_ref());
    // Revert discards the trial: the committed states are still virgin.
    let virgin = states.committed().to_states();
    states.revert();
    assert!(!states.pending());
    assert_eq!(states.trial(), virgin.as_ref());
    // A failing step (non-finite strain) leaves the committed states and no pending trial.
    states.step(m, &g).unwrap();
    assert!(states.step(m, &Sym2::new(f64::NAN, 0.0, 0.0)).is_err());
    assert!(!states.pending());
    assert_eq!(states.committed(), virgin.as_ref());
    // Commit makes the trial the committed state.
    states.step(m, &g).unwrap();
    states.commit();
    assert_eq!(states.committed(), trial.as_ref());
    assert_eq!(states.trial(), trial.as_ref());
}

#[test]
fn sequential_and_parallel_materials_agree_bit_for_bit() {
    for sliding in [false, true] {
        let grid = OrientationGrid::new(4096, Reduction::Antipodal).unwrap();
        let mut spec = MaterialSpec::new(Specimen::Toyoura.params(), grid);
        spec.effects.tangential_plasticity = sliding;
        spec.parallelism = Parallelism::Sequential;
        let seq = build(&spec).unwrap();
        spec.parallelism = Parallelism::Rayon;
        let par = build(&spec).unwrap();
        assert!(par.runs_parallel() && !seq.runs_parallel());
        assert_eq!(stresses(seq.as_ref()), stresses(par.as_ref()), "sliding {sliding}");
    }
}

/// The built material with tangential plasticity: its states, its tangent against central
/// differences of its own step at a sliding state, and its refusal of the other kind.
#[test]
fn the_sliding_material_steps_differentiates_and_keeps_its_kind() {
    let grid = OrientationGrid::new(36, Reduction::Antipodal).unwrap();
    let params = Specimen::Toyoura.params();
    let mut spec = MaterialSpec::new(params, grid);
    spec.effects.tangential_plasticity = true;
    let material = build(&spec).unwrap();
    let m = material.as_ref();
    let mut states = DirectionStates::virgin(m);
    assert_eq!(states.committed().kind(), StateKind::Sliding);
    states.step(m, &Sym2::new(0.001, -0.01, 0.004)).unwrap();
    states.commit();
    let States::Sliding(s) = states.committed().to_states() else { panic!("sliding states") };
    assert!(s.iter().any(|s| s.slip_length > 0.0), "some direction slides on this path");
    let g = Sym2::new(0.0012, -0.012, 0.005);
    states.step(m, &g).unwrap();
    let t = states.tangent(m, &g);
    let mut scratch = states.trial().to_states();
    let h = 1e-8;
    let modulus = params.k_c * params.l * params.l;
    for k in 0..3 {
        let gp = with_component(&g, k, component(&g, k) + h);
        let gm = with_component(&g, k, component(&g, k) - h);
        let sp = m.step(&gp, states.committed(), scratch.as_mut()).unwrap().stress;
        let sm = m.step(&gm, states.committed(), scratch.as_mut()).unwrap().stress;
        for i in 0..3 {
            let fd = (component(&sp, i) - component(&sm, i)) / (2.0 * h);
            let err = (t[i][k] - fd).abs() / modulus.max(fd.abs());
            assert!(err < 1e-5, "dS{i}/dG{k} analytic {:e} vs FD {fd:e}", t[i][k]);
        }
    }
    let pair = vec![PairState::VIRGIN; m.grid().len()];
    let refused =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| m.evaluate(&g, (&pair).into())));
    assert!(refused.is_err(), "pair states given to a sliding material are a caller's bug");
}
