//! Writing a scene back as a scene file (`docs/scenes.md`), every number in its shortest form
//! that reads back to the same bits, so that `gma run` on the file reproduces the run exactly.

use gma_law::Param;
use gma_scene::{Scene, Symmetry};
use gma_solver::{MixedStage, StageKind, Stop};

/// A number as TOML, reading back to the same `f64`.
fn num(x: f64) -> String {
    // `{:e}` is the shortest representation that round-trips; TOML needs a digit before `e`,
    // which it always has.
    format!("{x:e}")
}

fn quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The scene file of `scene`: every parameter written out (no preset), the geometry, grid,
/// effects, solver settings, stages and outputs. `comments` are written as `#` lines at the
/// top, and `note(param)` may add a trailing comment to a parameter's line.
///
/// Only piston-driven stages (`load`/`unload`) are written; the fit's scenes have no other.
pub fn scene_toml(
    scene: &Scene,
    comments: &[String],
    note: &dyn Fn(Param) -> Option<String>,
) -> String {
    let mut t = String::new();
    for c in comments {
        for line in c.lines() {
            t.push_str(&format!("# {line}\n"));
        }
    }
    t.push_str(&format!("name = {}\n", quoted(&scene.name)));
    if let Some(d) = &scene.description {
        t.push_str(&format!("description = {}\n", quoted(d)));
    }
    t.push_str("\n[material]\n");
    for p in Param::ALL {
        let line = format!("{} = {}", p.name(), num(p.get(&scene.params)));
        match note(p) {
            Some(n) => t.push_str(&format!("{line:<32} # {n}\n")),
            None => t.push_str(&format!("{line}\n")),
        }
    }
    t.push_str(&format!("initial_void_ratio = {}\n", num(scene.geometry.initial_void_ratio)));
    t.push_str("\n[geometry]\n");
    t.push_str(&format!("side = {}\n", num(scene.geometry.side)));
    t.push_str(&format!("thickness = {}\n", num(scene.geometry.thickness)));
    t.push_str("\n[grid]\n");
    t.push_str(&format!("n_theta = {}\n", scene.n_theta));
    let symmetry = match scene.symmetry {
        Symmetry::Auto => "auto",
        Symmetry::None => "none",
        Symmetry::Antipodal => "antipodal",
        Symmetry::Quadrant => "quadrant",
    };
    t.push_str(&format!("symmetry = \"{symmetry}\"\n"));
    let e = scene.effects;
    t.push_str("\n[effects]\n");
    for (k, v) in [
        ("duffing", e.duffing),
        ("tension_compression", e.tension_compression),
        ("normal_damage", e.normal_damage),
        ("tangential_damage", e.tangential_damage),
        ("plasticity", e.plasticity),
    ] {
        t.push_str(&format!("{k} = {v}\n"));
    }
    t.push_str("\n[solver]\n");
    t.push_str(&format!("max_iterations = {}\n", scene.solver.max_iterations));
    t.push_str(&format!("max_cuts = {}\n", scene.solver.max_cuts));
    for stage in &scene.stages {
        let MixedStage::Oedometric(s) = stage else { continue };
        let kind = if s.kind == StageKind::Load { "load" } else { "unload" };
        let until = match s.until {
            Stop::Strain(g) => format!("{{ strain = {} }}", num(g)),
            Stop::Sigma22Mpa(x) => format!("{{ sigma22_mpa = {} }}", num(x)),
            Stop::S22Zero => "{ s22 = 0.0 }".to_owned(),
            Stop::StartFraction(f) => format!("{{ start_fraction = {} }}", num(f)),
        };
        t.push_str(&format!(
            "\n[[stage]]\nkind = \"{kind}\"\nuntil = {until}\nmax_step = {}\n",
            num(s.max_step)
        ));
    }
    t.push_str("\n[output]\n");
    t.push_str(&format!("history = {}\nplots = {}\n", scene.output.history, scene.output.plots));
    t
}
