//! The batch against independent expectations: the scene runner's history, finite
//! differences of its own stress, bit-identity of its modes, the commit/revert protocol,
//! failure isolation and checkpoints.

use gma_batch::{
    Batch, BatchError, BatchMaterial, BatchSpec, Field, Parallelism, SceneSource, Voigt,
    VoigtTangent, load_scene, strain_to_voigt,
};
use gma_homogenizer::States;
use gma_law::{EffectFlags, Specimen};

mod common;
use common::{check_tangent, drive, integrate};

fn toyoura(n_theta: usize) -> BatchMaterial {
    BatchMaterial::new(BatchSpec { n_theta, ..BatchSpec::preset(Specimen::Toyoura) }).unwrap()
}

/// An oedometric strain of vertical compression `g` (Voigt).
fn oedo(g: f64) -> Voigt {
    [0.0, -g, 0.0]
}

/// A mix of paths: oedometric, biaxial, with shear, unloaded.
fn mixed_end(n: usize) -> Vec<Voigt> {
    (0..n)
        .map(|i| {
            let f = (i + 1) as f64 / n as f64;
            match i % 4 {
                0 => oedo(0.06 * f),
                1 => [-0.01 * f, -0.03 * f, 0.0],
                2 => [-0.002, -0.02 * f, 0.015 * f],
                _ => [0.001 * f, -0.04 * f, -0.01 * f],
            }
        })
        .collect()
}

#[test]
fn reproduces_the_scene_runners_oedometric_history_to_round_off() {
    // The runner uses the quadrant grid, the batch the antipodal one: both are exact.
    let text = common::OEDO_SCENE;
    let scene = load_scene(SceneSource::Toml(text), &[]).unwrap();
    let run = gma_scene::run(&scene, &mut |_| {}).unwrap();
    assert_eq!(run.reduction, gma_homogenizer::Reduction::Quadrant);
    let material = BatchMaterial::new(BatchSpec::from_scene(&scene)).unwrap();
    assert_eq!(material.grid().reduction(), gma_homogenizer::Reduction::Antipodal);
    let mut b = Batch::new(material, 3).unwrap();
    let mut worst: f64 = 0.0;
    for p in &run.points[1..] {
        let e = strain_to_voigt(&p.strain);
        let (s, _) = integrate(&mut b, &[e; 3]).unwrap();
        b.update().unwrap();
        let scale = p.stress.xx.abs().max(p.stress.yy.abs());
        for (i, sp) in s.iter().enumerate() {
            let d = [sp[0] - p.stress.xx, sp[1] - p.stress.yy, sp[2] - p.stress.xy];
            let rel = d.iter().fold(0.0_f64, |a, v| a.max(v.abs())) / scale;
            assert!(rel <= 1e-12, "point {i} at G = {}: {sp:?} against {:?}", p.g, p.stress);
            worst = worst.max(rel);
            let de = (b.energy()[i] - p.elastic_energy).abs() / p.elastic_energy;
            assert!(
                de <= 1e-12,
                "energy at G = {}: {} against {}",
                p.g,
                b.energy()[i],
                p.elastic_energy
            );
        }
    }
    assert!(run.points.len() > 50, "the run has {} points", run.points.len());
    eprintln!("largest relative stress difference: {worst:e}");
}

#[test]
fn sequential_and_parallel_integration_are_the_same_bits() {
    let n = 37;
    let mut seq = Batch::new(toyoura(64), n).unwrap().with_parallelism(Parallelism::Sequential);
    let mut par = Batch::new(toyoura(64), n).unwrap().with_parallelism(Parallelism::Rayon);
    let end = mixed_end(n);
    drive(&mut seq, &end, 8);
    drive(&mut par, &end, 8);
    assert_eq!(seq.committed_states(), par.committed_states());
    let next: Vec<Voigt> = end.iter().map(|e| [e[0] * 1.01, e[1] * 1.01, e[2] * 0.99]).collect();
    let (s1, k1) = integrate(&mut seq, &next).unwrap();
    let (s2, k2) = integrate(&mut par, &next).unwrap();
    let bits = |v: &[Voigt]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&s1), bits(&s2));
    let kbits =
        |v: &[VoigtTangent]| v.iter().flatten().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(kbits(&k1), kbits(&k2));
    assert_eq!(seq.energy(), par.energy());
}

#[test]
fn direction_parallel_points_are_the_same_bits_as_sequential_ones() {
    // 2048 directions: a batch with fewer points than threads runs its directions on the
    // pool; the result must not depend on it.
    let n_theta = 4096;
    let mut seq =
        Batch::new(toyoura(n_theta), 1).unwrap().with_parallelism(Parallelism::Sequential);
    let mut par = Batch::new(toyoura(n_theta), 1).unwrap();
    for g in [0.01, 0.02, 0.021] {
        let (a, ka) = integrate(&mut seq, &[oedo(g)]).unwrap();
        let (b, kb) = integrate(&mut par, &[oedo(g)]).unwrap();
        assert_eq!(a, b);
        assert_eq!(ka, kb);
        seq.update().unwrap();
        par.update().unwrap();
    }
    assert_eq!(seq.committed_states(), par.committed_states());
}

#[test]
fn revert_keeps_the_committed_state_and_integrate_always_starts_from_it() {
    let mut b = Batch::new(toyoura(64), 5).unwrap();
    drive(&mut b, &mixed_end(5), 4);
    let before = b.committed_states().to_states();
    let energy = b.energy().to_vec();
    let further: Vec<Voigt> = mixed_end(5).iter().map(|e| e.map(|x| 1.5 * x)).collect();
    let (s1, k1) = integrate(&mut b, &further).unwrap();
    assert!(b.pending());
    b.revert();
    assert!(!b.pending());
    assert_eq!(b.committed_states(), before.as_ref(), "revert leaves the states as they were");
    assert_eq!(b.energy(), &energy[..]);
    // Another strain, then the first again without update: the same result as the first time.
    integrate(&mut b, &mixed_end(5)).unwrap();
    let (s2, k2) = integrate(&mut b, &further).unwrap();
    assert_eq!(s1, s2);
    assert_eq!(k1, k2);
    b.revert();
    assert!(matches!(b.update(), Err(BatchError::NothingPending)));
    assert_eq!(b.committed_states(), before.as_ref());
    integrate(&mut b, &further).unwrap();
    b.update().unwrap();
    assert_ne!(b.committed_states(), before.as_ref(), "update commits");
    assert_eq!(b.stresses().collect::<Vec<_>>(), s1);
}

#[test]
fn a_failing_point_changes_no_committed_state_and_the_batch_stays_usable() {
    // One iteration per KKT solve: elastic-enough steps pass, damaging ones cannot converge.
    let spec = BatchSpec { n_theta: 64, max_iterations: 1, ..BatchSpec::preset(Specimen::Toyoura) };
    let mut b = Batch::new(BatchMaterial::new(spec).unwrap(), 6).unwrap();
    let before = b.committed_states().to_states();
    let strain: Vec<Voigt> =
        (0..6).map(|i| if i % 3 == 1 { oedo(0.05) } else { oedo(0.0) }).collect();
    let err = integrate(&mut b, &strain).unwrap_err();
    let BatchError::Integration { failures, n_points } = &err else { panic!("{err}") };
    assert_eq!(*n_points, 6);
    assert_eq!(failures.iter().map(|f| f.point).collect::<Vec<_>>(), vec![1, 4]);
    for f in failures {
        assert!(f.direction().is_some() && f.theta_deg().is_some(), "{f}");
        assert!(f.residual().is_some_and(|r| r > 0.0), "{f}");
    }
    let msg = err.to_string();
    assert!(msg.contains("2 of 6 points (1, 4)") && msg.contains("did not converge"), "{msg}");
    assert!(!b.pending());
    assert_eq!(b.committed_states(), before.as_ref());
    assert!(matches!(b.update(), Err(BatchError::NothingPending)));
    // Usable: a strain every point can take.
    let (s, _) = integrate(&mut b, &[oedo(0.0); 6]).unwrap();
    assert_eq!(s, vec![[0.0; 3]; 6]);
    b.update().unwrap();

    // A strain that is not a deformation is refused before anything runs.
    let mut ok = Batch::new(toyoura(64), 4).unwrap();
    drive(&mut ok, &[oedo(0.02); 4], 2);
    let before = ok.committed_states().to_states();
    let mut bad = vec![oedo(0.03); 4];
    bad[2] = [0.0, -0.6, 0.0];
    let e = integrate(&mut ok, &bad).unwrap_err().to_string();
    assert!(e.starts_with("strain[2] = (0e0, -6e-1, 0e0)") && e.contains("1 + 2 ε22"), "{e}");
    bad[2] = [0.3, 0.3, 2.0];
    let e = integrate(&mut ok, &bad).unwrap_err().to_string();
    assert!(e.contains("det(I + 2G)"), "{e}");
    bad[2] = [f64::NAN, 0.0, 0.0];
    let e = integrate(&mut ok, &bad).unwrap_err().to_string();
    assert!(e.contains("strain[2]") && e.contains("NaN"), "{e}");
    assert_eq!(ok.committed_states(), before.as_ref());
    assert!(!ok.pending());
}

/// The committed states of a Toyoura batch of one point driven to `end` in `steps` steps.
fn state_at(material: &BatchMaterial, path: &[(Voigt, usize)]) -> Batch {
    let mut b = Batch::new(material.clone(), 1).unwrap();
    for (end, steps) in path {
        drive(&mut b, &[*end], *steps);
    }
    b
}

#[test]
fn the_tangent_is_the_derivative_of_the_stress_in_every_regime() {
    // The paths keep a little lateral compression: on a purely oedometric strain the
    // direction θ = 0 sits at u_η = 0 exactly, where tension plasticity starts (σ_t = 0), so
    // S11 has a kink in ε11 there and a central difference straddles it.
    let full = toyoura(64);
    let elastic = BatchMaterial::new(BatchSpec {
        effects: EffectFlags {
            normal_damage: false,
            tangential_damage: false,
            plasticity: false,
            ..EffectFlags::default()
        },
        ..BatchSpec { n_theta: 64, ..BatchSpec::preset(Specimen::Toyoura) }
    })
    .unwrap();
    let lateral = |g: f64| [-0.1 * g, -g, 0.0];
    let mut b = state_at(&elastic, &[]);
    check_tangent("elastic", &mut b, [-0.004, -0.01, 0.006]);
    let mut b = state_at(&full, &[(lateral(0.012), 6)]);
    check_tangent("damage (before yield)", &mut b, lateral(0.0125));
    let d_max = b.field(Field::DEta).iter().fold(0.0_f64, |a, d| a.max(*d));
    assert!(d_max > 1e-3, "damaged: D_eta up to {d_max:e}");
    assert!(b.field(Field::LambdaC).iter().all(|l| *l == 0.0), "not yet plastic");
    let mut b = state_at(&full, &[(lateral(0.05), 25)]);
    assert!(b.field(Field::LambdaC).iter().any(|l| *l > 0.0), "plastic");
    check_tangent("plastic loading", &mut b, lateral(0.0505));
    check_tangent("unloading", &mut b, lateral(0.046));
    let mut b = state_at(&full, &[(lateral(0.03), 15), ([-0.003, -0.03, 0.02], 10)]);
    // Trial strains whose increment changes the normal strain of every node: a node whose
    // u_η does not move sits between loading and unloading, another kink.
    check_tangent("shear", &mut b, [-0.0032, -0.031, 0.0215]);
    check_tangent("shear reversal", &mut b, [-0.0025, -0.0295, 0.018]);
}

#[test]
fn the_voigt_shear_column_is_half_the_tensor_tangent() {
    let m = toyoura(64);
    let mut b = state_at(&m, &[(oedo(0.02), 10)]);
    let e = [0.0, -0.021, 0.004];
    let (_, k) = integrate(&mut b, &[e]).unwrap();
    b.revert();
    let g = gma_batch::voigt_to_strain(&e);
    assert_eq!(g.xy, 0.002);
    let mut trial = b.point_states(0).to_states();
    m.material().step(&g, b.point_states(0), trial.as_mut()).unwrap();
    let t = m.material().tangent(&g, b.point_states(0), trial.as_ref());
    for i in 0..3 {
        assert_eq!(k[0][i][0], t[i][0]);
        assert_eq!(k[0][i][1], t[i][1]);
        assert_eq!(k[0][i][2], 0.5 * t[i][2]);
    }
}

#[test]
fn fields_and_energy_are_those_of_the_committed_states() {
    let m = toyoura(64);
    let mut b = Batch::new(m.clone(), 4).unwrap();
    drive(&mut b, &mixed_end(4), 6);
    let u = b.field(Field::U);
    assert_eq!(u.len(), 4 * 32);
    let w = std::f64::consts::TAU / 64.0 * 2.0;
    for i in 0..4 {
        let sum: f64 = u[i * 32..(i + 1) * 32].iter().map(|x| w * x).sum();
        assert!((sum - b.energy()[i]).abs() <= 1e-12 * b.energy()[i], "point {i}: Σ w U = energy");
    }
    let d = b.field(Field::DEta);
    for (k, s) in b.committed_states().pairs().enumerate() {
        assert_eq!(d[k], s.d_eta());
    }
    // The field is of the committed state: a pending trial does not show.
    let before = b.field(Field::DTau);
    integrate(&mut b, &mixed_end(4).iter().map(|e| e.map(|x| 2.0 * x)).collect::<Vec<_>>())
        .unwrap();
    assert_eq!(b.field(Field::DTau), before);
}

#[test]
fn checkpoints_restore_the_same_bits_and_refuse_what_is_not_one() {
    let mut b = Batch::new(toyoura(64), 3).unwrap();
    drive(&mut b, &mixed_end(3), 5);
    let bytes = b.save();
    let mut c = Batch::from_bytes(&bytes).unwrap();
    assert_eq!(c.committed_states(), b.committed_states());
    assert_eq!(c.energy(), b.energy());
    assert_eq!(c.strains().collect::<Vec<_>>(), b.strains().collect::<Vec<_>>());
    let next: Vec<Voigt> = mixed_end(3).iter().map(|e| e.map(|x| 1.2 * x)).collect();
    assert_eq!(integrate(&mut b, &next).unwrap(), integrate(&mut c, &next).unwrap());
    // Restore into a batch that moved on.
    c.update().unwrap();
    c.load(&bytes).unwrap();
    assert_eq!(c.committed_states(), b.committed_states());

    let err = |r: Result<Batch, BatchError>| r.unwrap_err().to_string();
    assert!(err(Batch::from_bytes(b"not a state at all")).contains("GMABATCH"));
    assert!(err(Batch::from_bytes(&bytes[..bytes.len() - 8])).contains("bytes of values"));
    let mut corrupt = bytes.clone();
    let at = corrupt.len() - 8; // lambda_c of the last direction of the last point
    corrupt[at..].copy_from_slice(&(-1.0f64).to_le_bytes());
    assert!(err(Batch::from_bytes(&corrupt)).contains("point 2, direction 31"));
    let mut other = Batch::new(toyoura(64), 2).unwrap();
    assert!(other.load(&bytes).unwrap_err().to_string().contains("2 points"));
    let mut other = Batch::new(toyoura(32), 3).unwrap();
    assert!(other.load(&bytes).unwrap_err().to_string().contains("this material"));
}

/// Toyoura with tangential plasticity (`docs/model.md` §11).
fn sliding(n_theta: usize) -> BatchMaterial {
    let mut spec = BatchSpec { n_theta, ..BatchSpec::preset(Specimen::Toyoura) };
    spec.effects.tangential_plasticity = true;
    BatchMaterial::new(spec).unwrap()
}

#[test]
fn a_sliding_batch_slides_and_keeps_its_bits_tangent_and_checkpoint() {
    let n = 5;
    let mut seq = Batch::new(sliding(64), n).unwrap().with_parallelism(Parallelism::Sequential);
    let mut par = Batch::new(sliding(64), n).unwrap();
    // Lateral extension with shear: the directions near the tensile axis carry no
    // compressive force and slide.
    let end: Vec<Voigt> = (0..n).map(|i| [0.002, -0.01 - 0.001 * i as f64, 0.006]).collect();
    drive(&mut seq, &end, 6);
    drive(&mut par, &end, 6);
    assert_eq!(seq.committed_states(), par.committed_states());
    let States::Sliding(s) = seq.committed_states().to_states() else { panic!("sliding states") };
    assert!(s.iter().any(|s| s.slip_length > 0.0), "some direction slides");
    // Friction dissipates: more than the same batch without sliding on this path.
    let mut plain = Batch::new(toyoura(64), n).unwrap();
    drive(&mut plain, &end, 6);
    for i in 0..n {
        assert!(seq.dissipated()[i] > plain.dissipated()[i], "point {i}");
    }
    let mut one = state_at(&sliding(64), &[(end[0], 6)]);
    check_tangent("sliding", &mut one, [0.0021, -0.0105, 0.0064]);

    let bytes = seq.save();
    let mut c = Batch::from_bytes(&bytes).unwrap();
    assert_eq!(c.committed_states(), seq.committed_states());
    let next: Vec<Voigt> = end.iter().map(|e| e.map(|x| 1.1 * x)).collect();
    assert_eq!(integrate(&mut seq, &next).unwrap(), integrate(&mut c, &next).unwrap());
    let mut corrupt = bytes.clone();
    let at = corrupt.len() - 8; // the slip length of the last direction of the last point
    corrupt[at..].copy_from_slice(&(-1.0f64).to_le_bytes());
    let e = Batch::from_bytes(&corrupt).unwrap_err().to_string();
    assert!(e.contains("point 4, direction 31") && e.contains("slip length"), "{e}");
    // A state without sliding does not load into a sliding batch.
    let mut other = Batch::new(sliding(64), 3).unwrap();
    let plain3 = Batch::new(toyoura(64), 3).unwrap().save();
    assert!(other.load(&plain3).unwrap_err().to_string().contains("this material"));
}
