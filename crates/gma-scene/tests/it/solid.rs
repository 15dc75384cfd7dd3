//! 3D scenes: `dimension = 3` with a grid of the sphere parses, builds its material on that
//! grid (a node file relative to the scene file), and is not run; 2D scenes are unchanged.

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
    let mut trial = vec![gma_law::PairState::VIRGIN; 151];
    let h = m
        .step(
            &Sym3::new([e, e, e, 0.0, 0.0, 0.0]),
            &vec![gma_law::PairState::VIRGIN; 151],
            &mut trial,
        )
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
