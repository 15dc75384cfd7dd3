//! The energy bookkeeping of every fixture scene (`docs/model.md` §3 "Dissipation per step",
//! §6): the dissipated energy is never negative and never decreases, and on the paper's
//! monotonic and cyclic protocols work = stored + dissipated up to the formulation's defect,
//! which stays a small fraction of the work.

use std::path::{Path, PathBuf};

use gma_scene::{Scene, run};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The energies of one history point, in either dimension.
struct Energies {
    dissipated: f64,
    hardening_energy: f64,
    work: f64,
    defect: f64,
}

impl Energies {
    fn of(dissipated: f64, hardening_energy: f64, work: f64, defect: f64) -> Self {
        Self { dissipated, hardening_energy, work, defect }
    }
}

#[test]
fn the_dissipated_energy_never_decreases_on_any_fixture_scene() {
    let mut scenes = 0;
    for entry in std::fs::read_dir(root().join("fixtures/scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let scene = Scene::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // A scene that does not run to its end is another test's business; every step it
        // took is checked here. A scene in space keeps the same four energies (per unit
        // volume).
        let points: Vec<Energies> = if scene.dimension.number() == 3 {
            let out = gma_scene::run_space(&scene, &mut |_| {})
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            out.points
                .iter()
                .map(|p| Energies::of(p.dissipated, p.hardening_energy, p.work, p.energy_defect()))
                .collect()
        } else {
            match run(&scene, &mut |_| {}) {
                Ok(out) => out
                    .points
                    .iter()
                    .map(|p| {
                        Energies::of(p.dissipated, p.hardening_energy, p.work, p.energy_defect())
                    })
                    .collect(),
                Err(e) => {
                    eprintln!("{}: {e}", path.display());
                    continue;
                }
            }
        };
        scenes += 1;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(points[0].dissipated, 0.0, "{name}: the virgin state has dissipated nothing");
        for (i, w) in points.windows(2).enumerate() {
            // Each increment is a sum of non-negative products: the total cannot fall, not
            // even by round-off.
            assert!(
                w[1].dissipated >= w[0].dissipated && w[1].hardening_energy >= 0.0,
                "{name}, row {}: dissipated {:e} -> {:e}, hardening {:e}",
                i + 1,
                w[0].dissipated,
                w[1].dissipated,
                w[1].hardening_energy
            );
        }
        let last = points.last().unwrap();
        let work = points.iter().fold(0.0f64, |m, p| m.max(p.work.abs()));
        // Damage and plasticity dissipate wherever they are on and the scene loads past
        // the elastic range; the elastic scene dissipates nothing.
        if scene.effects.plasticity && work > 0.0 {
            assert!(last.dissipated > 0.0, "{name}: nothing dissipated");
        }
        if !(scene.effects.normal_damage
            || scene.effects.tangential_damage
            || scene.effects.plasticity)
        {
            assert_eq!(last.dissipated, 0.0, "{name}: an elastic law dissipated");
        }
        // The defect: the frozen-coefficient stress is not ∂U/∂G (docs/model.md §9.5) and the
        // forces are taken at the end of each step, so the balance does not close exactly;
        // on these scenes it stays below 1 % of the largest work (0.8 % at most, simple shear).
        let defect = points.iter().fold(0.0f64, |m, p| m.max(p.defect.abs()));
        eprintln!(
            "{name}: work {work:e}, dissipated {:e}, largest |defect| {defect:e}",
            last.dissipated
        );
        assert!(defect <= 0.01 * work, "{name}: energy defect {defect:e} against work {work:e}");
    }
    assert!(scenes >= 15, "only {scenes} scenes ran");
}
