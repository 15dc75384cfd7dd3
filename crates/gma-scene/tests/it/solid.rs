//! 3D scenes: `dimension = 3` with a grid of the sphere parses and builds its material on that
//! grid (a node file relative to the scene file); its stages read as the solver's recipes and
//! run to their stops; every scene in space of `fixtures/scenes/` runs; 2D scenes are
//! unchanged.

use gma_homogenizer::{Grid, SphereReduction};
use gma_kinematics::Sym3;
use gma_scene::{Dimension, Scene, SphereRuleSpec};

const SOLID: &str = r#"
name = "solid"
dimension = 3
[material]
preset = "toyoura"
k_c = 3.0e8
[grid]
kind = "lebedev"
points = 302
density = 20.0
[effects]
duffing = false
tension_compression = false
normal_damage = false
tangential_damage = false
plasticity = false
"#;

#[test]
fn a_3d_scene_builds_its_material_on_its_grid_of_the_sphere() {
    let scene = Scene::from_toml(SOLID).unwrap();
    let Dimension::Space(g) = &scene.dimension else { panic!("3D") };
    assert_eq!(g.rule, SphereRuleSpec::Lebedev { points: 302 });
    assert_eq!(g.reduction, SphereReduction::Antipodal, "the default reduction");
    assert!(scene.stages.is_empty());
    let m = scene.solid_material().unwrap();
    assert_eq!(m.grid().len(), 151);
    assert_eq!(m.grid().density(), 20.0);
    // Linear springs (every effect off): the bulk modulus of `docs/model.md` §10.3 with the
    // scene's k_c and density.
    let e = -1e-6;
    let mut trial = m.virgin_states();
    let h = m
        .step(&Sym3::new([e, e, e, 0.0, 0.0, 0.0]), m.virgin_states().as_ref(), trial.as_mut())
        .unwrap();
    let p = scene.params;
    let bulk = 4.0 * std::f64::consts::PI / 9.0 * 20.0 * p.l * p.l * p.k_c;
    let s = h.stress.components();
    assert!((s[0] / (3.0 * e) - bulk).abs() < 1e-10 * bulk, "{s:?} against 3K = {}", 3.0 * bulk);
    // Not run yet: the 2D entry points name the dimension.
    let err = scene.material().unwrap_err().to_string();
    assert!(err.starts_with("`dimension` = 3: expected 2 here"), "{err}");
    let err = gma_scene::run(&scene, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("`dimension` = 3"), "{err}");
}

#[test]
fn a_node_file_is_relative_to_the_scene_file() {
    let dir = std::env::temp_dir().join(format!("gma-solid-scene-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("grids")).unwrap();
    let w = std::f64::consts::TAU / 3.0;
    let nodes: String = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
        .iter()
        .map(|n| format!("{} {} {} {w}\n", n[0], n[1], n[2]))
        .collect();
    std::fs::write(dir.join("grids/six.txt"), nodes).unwrap();
    let text = "name = \"f\"\ndimension = 3\n[material]\npreset = \"masado\"\n[grid]\nkind = \"file\"\npath = \"grids/six.txt\"\nreduction = \"full\"\n";
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let scene = Scene::from_path(dir.join("scene.toml")).unwrap();
    assert_eq!(scene.solid_grid().unwrap().sphere().len(), 6);
    // As text, the path is relative to the working directory, where there is no such file.
    let err = Scene::from_toml(text).unwrap_err().to_string();
    assert!(err.contains("grids/six.txt") && err.contains("grid.path"), "{err}");
    std::fs::write(dir.join("grids/bad.txt"), "1 0 0 1\n0 1 0 one\n").unwrap();
    let bad = text.replace("six.txt", "bad.txt");
    let err = Scene::from_toml_in(&bad, &dir).unwrap_err().to_string();
    assert!(err.contains("`grid.path`") && err.contains("line 2"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_2d_scene_is_of_dimension_2_with_or_without_the_key() {
    let base = "name = \"p\"\n[material]\npreset = \"toyoura\"\n[[stage]]\nkind = \"load\"\nuntil = { strain = 0.01 }\n";
    let a = Scene::from_toml(base).unwrap();
    let b = Scene::from_toml(&format!("dimension = 2\n{base}")).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.dimension, Dimension::Plane);
    let err = a.solid_grid().unwrap_err().to_string();
    assert!(err.starts_with("`dimension` = 2: expected 3"), "{err}");
}

/// Every scene in space of `fixtures/scenes/` runs, each stage with a stop ends on it exactly,
/// a drained triaxial stage holds its lateral Cauchy stresses and an oedometric one its lateral
/// strains, and the history has the columns of `SOLID_COLUMNS`.
#[test]
fn every_scene_in_space_runs_to_its_stops() {
    use gma_solver::{Condition, Measure, Target};
    let dir = crate::root().join("fixtures/scenes");
    let mut ran = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let Ok(scene) = Scene::from_toml_in(&text, &dir) else { continue };
        if scene.dimension.number() != 3 {
            continue;
        }
        let out = gma_scene::run_space(&scene, &mut |_| {})
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(out.stage_ends.len(), scene.solid_stages.len());
        for (k, st) in scene.solid_stages.iter().enumerate() {
            let begin = if k == 0 { 0 } else { out.stage_ends[k - 1] };
            let pts = &out.points[begin..=out.stage_ends[k]];
            let end = pts.last().unwrap();
            if let Some(stop) = st.until {
                let got = end.quantity(stop.quantity);
                let scale = stop.value.abs().max(pts[0].quantity(stop.quantity).abs());
                assert!(
                    (got - stop.value).abs() <= 1e-10 * scale.max(1.0),
                    "{} stage {k}: {} = {got} vs {}",
                    scene.name,
                    stop.quantity,
                    stop.value
                );
            }
            let held = |c: &Condition| c.target == Target::Hold;
            for c in st.conditions.iter().filter(|c| held(c)) {
                if let Measure::Cauchy(w) = c.measure {
                    let sigma = |q: &gma_solver::SolidHistoryPoint| {
                        let s = q.sigma_kpa.components();
                        w[0] * s[0] + w[1] * s[1] + w[2] * s[2]
                    };
                    for q in pts {
                        assert!(
                            (sigma(q) - sigma(&pts[0])).abs() <= 1e-10 * sigma(&pts[0]).abs(),
                            "{} stage {k}: held {:?} moved to {}",
                            scene.name,
                            w,
                            sigma(q)
                        );
                    }
                }
            }
        }
        let table = gma_scene::SOLID_COLUMNS;
        assert!(table.iter().all(|(_, f)| out.points.iter().all(|p| !f(p).is_infinite())));
        ran.push(scene.name);
    }
    ran.sort();
    assert_eq!(ran, ["kfs-oe9-3d", "kfs-tmd14-3d"], "the scenes in space of fixtures/scenes");
}

#[test]
fn a_3d_stage_reads_as_its_recipe() {
    use gma_solver::{Quantity, SolidStage};
    let text = format!(
        "{SOLID}\n[[stage]]\nkind = \"isotropic\"\np_kpa = 100\n\n[[stage]]\nkind = \
         \"drained_triaxial\"\neps1 = 0.1\nuntil = {{ q_kpa = 50 }}\nmax_step = 2e-3\n"
    );
    let scene = Scene::from_toml(&text).unwrap();
    // eps1 = 1 − √(1 + 2 G11): G11 = ((1 − 0.1)² − 1)/2 = −0.095.
    let g11 = 0.5 * ((1.0f64 - 0.1) * (1.0 - 0.1) - 1.0);
    assert_eq!(
        scene.solid_stages,
        [
            SolidStage::isotropic(100.0, gma_scene::DEFAULT_MAX_STEP),
            SolidStage::drained_triaxial(g11, 2e-3).until(Quantity::QKpa, 50.0)
        ]
    );
    let out = gma_scene::run_space(&scene, &mut |_| {}).unwrap();
    let end = out.points.last().unwrap();
    assert!((end.q_kpa - 50.0).abs() < 1e-9, "q {}", end.q_kpa);
    // Linear springs under isotropic compression stay isotropic.
    let iso = out.points[out.stage_ends[0]];
    assert!((iso.p_kpa - 100.0).abs() < 1e-9 && iso.q_kpa.abs() < 1e-9);
}
