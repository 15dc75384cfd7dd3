//! The 3D batch against independent expectations (the isotropic constants of linear springs,
//! `docs/model.md` §10.3; central differences of its own stress; the material's own step),
//! its protocol, failures and checkpoints, and the dissipated energy of both dimensions
//! against independent sums (the scene runner's history in 2D).

use gma_batch::{
    Batch, BatchError, BatchMaterial, BatchSpec, Field, Parallelism, SceneSource, SolidGrid,
    SolidSpec, Voigt6, load_scene, state_dimension, strain_to_voigt, voigt_to_tensor,
};
use gma_homogenizer::{DirectionStates, SphereGrid, SphereReduction};
use gma_law::{EffectFlags, Specimen};

mod common;
use common::{check_tangent, drive, integrate};

type Batch3 = Batch<SolidGrid>;

fn lebedev(points: usize) -> SolidGrid {
    SolidGrid::with_default_density(
        SphereGrid::lebedev(points, SphereReduction::Antipodal).unwrap(),
    )
}

fn solid(effects: EffectFlags, points: usize, max_iterations: usize) -> BatchMaterial<SolidGrid> {
    let p = Specimen::Toyoura.params();
    BatchMaterial::solid(SolidSpec { params: p, effects, grid: lebedev(points), max_iterations })
        .unwrap()
}

fn toyoura3(points: usize) -> BatchMaterial<SolidGrid> {
    solid(EffectFlags::default(), points, gma_law::DEFAULT_MAX_ITERATIONS)
}

const OFF: EffectFlags = EffectFlags {
    duffing: false,
    tension_compression: false,
    normal_damage: false,
    tangential_damage: false,
    plasticity: false,
    tangential_plasticity: false,
};

/// A compression with every component non-zero, scaled by `f`.
fn general(f: f64) -> Voigt6 {
    [-0.004 * f, -0.012 * f, -0.007 * f, 0.003 * f, -0.002 * f, 0.0015 * f]
}

#[test]
fn linear_springs_have_the_isotropic_constants_of_the_sphere() {
    let m = solid(OFF, 302, gma_law::DEFAULT_MAX_ITERATIONS);
    let p = Specimen::Toyoura.params();
    let rho = gma_homogenizer::DEFAULT_PAIR_DENSITY;
    let pi = std::f64::consts::PI;
    let bulk = 4.0 * pi / 9.0 * rho * p.l * p.l * p.k_c;
    let mu = 4.0 * pi / 15.0 * rho * p.l * p.l * (p.k_c + 6.0 * p.k_tau);
    let lambda = bulk - 2.0 * mu / 3.0;
    let mut b = Batch::new(m, 2).unwrap();
    let (e, g) = (-1e-3, 2e-3);
    let (s, k) =
        integrate(&mut b, &[[e, e, e, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, g, 0.0]]).unwrap();
    let close = |a: f64, x: f64, what: &str| {
        assert!((a - x).abs() <= 1e-10 * x.abs(), "{what}: {a:e} against {x:e}");
    };
    for s_ii in &s[0][..3] {
        close(s_ii / (3.0 * e), bulk, "K = S_ii / tr ε");
    }
    close(s[1][4] / g, mu, "μ = S13 / γ13");
    for i in 0..3 {
        close(k[0][i][i], lambda + 2.0 * mu, "∂S_ii/∂ε_ii");
        close(k[0][i][(i + 1) % 3], lambda, "∂S_ii/∂ε_jj");
        close(k[0][3 + i][3 + i], mu, "∂S_ij/∂γ_ij: the engineering shear column");
    }
}

#[test]
fn the_3d_tangent_is_the_derivative_of_the_stress_elastic_and_damaged() {
    let elastic = solid(
        EffectFlags {
            normal_damage: false,
            tangential_damage: false,
            plasticity: false,
            ..EffectFlags::default()
        },
        110,
        gma_law::DEFAULT_MAX_ITERATIONS,
    );
    let mut b = Batch::new(elastic, 1).unwrap();
    check_tangent("elastic", &mut b, general(1.0));
    let mut b = Batch::new(toyoura3(110), 1).unwrap();
    drive(&mut b, &[general(1.0)], 8);
    let d_max = b.field(Field::DEta).iter().fold(0.0_f64, |a, d| a.max(*d));
    assert!(d_max > 1e-3, "damaged: D_eta up to {d_max:e}");
    check_tangent("damaged", &mut b, general(1.04));
    check_tangent("unloading", &mut b, general(0.95));
}

#[test]
fn the_3d_batch_is_the_materials_own_step_and_its_modes_agree() {
    let m = toyoura3(110);
    let n = 9;
    let ends: Vec<Voigt6> = (0..n).map(|i| general(0.3 + 0.2 * i as f64)).collect();
    let mut seq = Batch::new(m.clone(), n).unwrap().with_parallelism(Parallelism::Sequential);
    let mut par = Batch::new(m.clone(), n).unwrap();
    drive(&mut seq, &ends, 4);
    drive(&mut par, &ends, 4);
    assert_eq!(seq.committed_states(), par.committed_states());
    assert_eq!(seq.dissipated(), par.dissipated());
    // Point 4 against the material's own steps on its own states.
    let mut states = DirectionStates::virgin(m.material().as_ref());
    let mut dissipated = 0.0;
    for k in 1..=4 {
        let e: Voigt6 = ends[4].map(|x| x * k as f64 / 4.0);
        let g = voigt_to_tensor::<SolidGrid>(&e);
        let h = states.step(m.material().as_ref(), &g).unwrap();
        dissipated += states.dissipation(m.material().as_ref(), &g).0;
        states.commit();
        if k == 4 {
            let s: Vec<Voigt6> = seq.stresses().collect();
            assert_eq!(s[4], gma_homogenizer::Tensor::components(&h.stress));
            assert_eq!(seq.energy()[4], h.energy);
        }
    }
    assert_eq!(seq.point_states(4), states.committed());
    assert_eq!(seq.dissipated()[4], dissipated, "the same sum, step by step");
    assert!(dissipated > 0.0);
    // Revert and a failed integration change nothing.
    let before = seq.committed_states().to_states();
    integrate(&mut seq, &ends.iter().map(|e| e.map(|x| 1.5 * x)).collect::<Vec<_>>()).unwrap();
    seq.revert();
    assert_eq!(seq.committed_states(), before.as_ref());
    assert!(matches!(seq.update(), Err(BatchError::NothingPending)));
}

#[test]
fn a_failing_3d_point_is_named_with_its_direction_and_bad_strains_are_refused() {
    let mut b = Batch::new(solid(EffectFlags::default(), 50, 1), 3).unwrap();
    let before = b.committed_states().to_states();
    let err = integrate(&mut b, &[[0.0; 6], general(5.0), [0.0; 6]]).unwrap_err();
    let BatchError::Integration { failures, .. } = &err else { panic!("{err}") };
    assert_eq!(failures.iter().map(|f| f.point).collect::<Vec<_>>(), vec![1]);
    let f = &failures[0];
    let n = f.direction_vector().unwrap();
    assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1.0).abs() < 1e-12, "{f}");
    assert!(f.direction().is_some() && f.theta_deg().is_none() && f.residual().is_some(), "{f}");
    assert!(err.to_string().contains("point 1: direction") && err.to_string().contains("n = ("));
    assert_eq!(b.committed_states(), before.as_ref());
    assert!(!b.pending());

    let mut b = Batch::new(toyoura3(50), 2).unwrap();
    let e = integrate(&mut b, &[[0.0; 6], [0.0, 0.0, -0.6, 0.0, 0.0, 0.0]]).unwrap_err();
    let e = e.to_string();
    assert!(
        e.starts_with("strain[1] = (0e0, 0e0, -6e-1, 0e0, 0e0, 0e0)") && e.contains("1 + 2 ε33"),
        "{e}"
    );
    assert!(e.contains("ε11, ε22, ε33, γ12, γ13, γ23"), "{e}");
    let e = integrate(&mut b, &[[0.0; 6], [0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0]]).unwrap_err();
    assert!(e.to_string().contains("NaN"), "{e}");
}

#[test]
fn the_3d_checkpoint_restores_the_same_bits_and_knows_its_dimension() {
    let mut b = Batch::new(toyoura3(110), 3).unwrap();
    drive(&mut b, &[general(0.5), general(1.0), general(-0.2)], 4);
    let bytes = b.save();
    assert_eq!(state_dimension(&bytes).unwrap(), 3);
    let mut c = Batch3::restore(&bytes).unwrap();
    assert_eq!(c.committed_states(), b.committed_states());
    assert_eq!(c.dissipated(), b.dissipated());
    assert_eq!(c.energy(), b.energy());
    assert_eq!(c.strains().collect::<Vec<_>>(), b.strains().collect::<Vec<_>>());
    assert_eq!(c.material(), b.material());
    let next = [general(0.6), general(1.1), general(-0.1)];
    assert_eq!(integrate(&mut b, &next).unwrap(), integrate(&mut c, &next).unwrap());
    assert_eq!(c.save(), {
        b.revert();
        b.save()
    });
    let e = Batch::from_bytes(&bytes).unwrap_err().to_string();
    assert!(e.contains("2D batch") && e.contains("3D batch"), "{e}");
    let two = Batch::new(
        BatchMaterial::new(BatchSpec { n_theta: 16, ..BatchSpec::preset(Specimen::Toyoura) })
            .unwrap(),
        1,
    )
    .unwrap();
    assert_eq!(state_dimension(&two.save()).unwrap(), 2);
    assert!(Batch3::restore(&two.save()).unwrap_err().to_string().contains("3D batch"));
}

#[test]
fn the_2d_dissipated_energy_is_the_scene_runners_and_never_decreases() {
    let text = common::OEDO_SCENE;
    let scene = load_scene(SceneSource::Toml(text), &[]).unwrap();
    let run = gma_scene::run(&scene, &mut |_| {}).unwrap();
    let mut b = Batch::new(BatchMaterial::new(BatchSpec::from_scene(&scene)).unwrap(), 2).unwrap();
    let mut s = vec![[0.0; 3]; 2];
    let mut last = 0.0;
    for p in &run.points[1..] {
        let e = strain_to_voigt(&p.strain);
        // A trial never adds: integrate twice, the second time for real.
        b.integrate(&[[e[0], 1.1 * e[1], e[2]]; 2], &mut s, None).unwrap();
        assert_eq!(b.dissipated()[0], last, "a trial adds nothing");
        b.revert();
        b.integrate(&[e; 2], &mut s, None).unwrap();
        b.update().unwrap();
        let d = b.dissipated()[0];
        assert!(d >= last, "non-decreasing: {d:e} after {last:e}");
        assert!(
            (d - p.dissipated()).abs() <= 1e-10 * p.dissipated().max(1e-300) + 1e-300,
            "at G = {}: {d:e} against the runner's {:e}",
            p.g,
            p.dissipated()
        );
        assert_eq!(b.dissipated()[1], d);
        last = d;
    }
    assert!(last > 0.0, "the cycle dissipates");
}
