//! Writing a scene back as a scene file (`docs/scenes.md`), every number in its shortest form
//! that reads back to the same bits, so that `gma run` on the file reproduces the run exactly.

use gma_law::Param;
use gma_scene::{Dimension, Scene, SolidGridSpec, SphereRuleSpec, Symmetry, reduction_name};
use gma_solver::{
    COMPONENTS, Condition, Measure, MixedStage, Quantity, SolidStage, StageKind, Stop, Target,
};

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
/// In the plane only piston-driven stages (`load`/`unload`) are written; the fit's scenes have
/// no other. In space every stage is written as its recipe (`oedometric`, `isotropic`,
/// `drained_triaxial`) where it is one, else as `mixed`; a stage with a condition a `mixed`
/// stage cannot state is written as a comment that says so.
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
    if let Dimension::Space(_) = scene.dimension {
        t.push_str("dimension = 3\n");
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
    // In space there is no pseudo-thickness: the stress is a true stress.
    if let Dimension::Plane = scene.dimension {
        t.push_str(&format!("thickness = {}\n", num(scene.geometry.thickness)));
    }
    t.push_str("\n[grid]\n");
    match &scene.dimension {
        Dimension::Plane => {
            t.push_str(&format!("n_theta = {}\n", scene.n_theta));
            let symmetry = match scene.symmetry {
                Symmetry::Auto => "auto",
                Symmetry::None => "none",
                Symmetry::Antipodal => "antipodal",
                Symmetry::Quadrant => "quadrant",
            };
            t.push_str(&format!("symmetry = \"{symmetry}\"\n"));
        }
        Dimension::Space(g) => t.push_str(&sphere_grid(g)),
    }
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
    for stage in &scene.solid_stages {
        t.push_str(&solid_stage(stage));
    }
    t.push_str("\n[output]\n");
    t.push_str(&format!("history = {}\nplots = {}\n", scene.output.history, scene.output.plots));
    t
}

/// The `[grid]` keys of a grid of the sphere.
fn sphere_grid(g: &SolidGridSpec) -> String {
    let mut t = match &g.rule {
        SphereRuleSpec::Lebedev { points } => format!("kind = \"lebedev\"\npoints = {points}\n"),
        SphereRuleSpec::Product { polar, azimuth } => {
            format!("kind = \"product\"\npolar = {polar}\nazimuth = {azimuth}\n")
        }
        SphereRuleSpec::File { path } => {
            format!("kind = \"file\"\npath = {}\n", quoted(&path.display().to_string()))
        }
    };
    t.push_str(&format!("reduction = \"{}\"\n", reduction_name(g.reduction)));
    t.push_str(&format!("density = {}\n", num(g.density)));
    t
}

/// The kPa value, compression positive, that a scene's `σ` key reads back as the Cauchy
/// target `pa` (Pa, tension positive): the reader computes `−1e3 × kPa`, so the value is
/// searched among the neighbours of `−pa / 1e3` for one that gives the same bits.
fn kpa_of(pa: f64) -> f64 {
    let guess = -pa / 1e3;
    let mut candidates = vec![guess];
    let (mut up, mut down) = (guess, guess);
    for _ in 0..4 {
        up = next(up, 1);
        down = next(down, -1);
        candidates.extend([up, down]);
    }
    candidates.into_iter().find(|&k| -1e3 * k == pa).unwrap_or(guess)
}

/// The neighbouring `f64` of a finite non-zero `x` away from (`dir = 1`) or towards
/// (`dir = −1`) +∞ (`f64::next_up` needs a newer Rust than the workspace promises).
fn next(x: f64, dir: i64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let step = if x > 0.0 { dir } else { -dir };
    f64::from_bits((x.to_bits() as i64 + step) as u64)
}

fn unit(i: usize) -> [f64; 3] {
    let mut c = [0.0; 3];
    c[i] = 1.0;
    c
}

/// One `[[stage]]` of a scene in space.
fn solid_stage(stage: &SolidStage) -> String {
    let c = &stage.conditions;
    let value = |k: usize| match c.get(k).map(|c| c.target) {
        Some(Target::Value(v)) => Some(v),
        _ => None,
    };
    let is = |k: usize, m: Measure| c.get(k).is_some_and(|c| c.measure == m);
    let coaxial =
        c.len() == 6 && (3..6).all(|i| is(i, Measure::Strain(i)) && value(i) == Some(0.0));
    let mut t = String::from("\n[[stage]]\n");
    let recipe = if !coaxial {
        None
    } else if is(0, Measure::Strain(0))
        && is(1, Measure::Strain(1))
        && is(2, Measure::Strain(2))
        && value(1) == Some(0.0)
        && value(2) == Some(0.0)
    {
        value(0).map(|g| format!("kind = \"oedometric\"\ng11 = {}\n", num(g)))
    } else if is(0, Measure::Strain(0))
        && c[1] == (Condition { measure: Measure::Cauchy(unit(1)), target: Target::Hold })
        && c[2] == (Condition { measure: Measure::Cauchy(unit(2)), target: Target::Hold })
    {
        value(0).map(|g| format!("kind = \"drained_triaxial\"\ng11 = {}\n", num(g)))
    } else if (0..3).all(|i| is(i, Measure::Cauchy(unit(i))))
        && value(0).is_some()
        && value(0) == value(1)
        && value(1) == value(2)
    {
        value(0).map(|v| format!("kind = \"isotropic\"\np_kpa = {}\n", num(kpa_of(v))))
    } else {
        None
    };
    match recipe {
        Some(r) => t.push_str(&r),
        None => {
            t.push_str("kind = \"mixed\"\n");
            for (i, cond) in c.iter().enumerate() {
                let target = |v: f64| match cond.target {
                    Target::Value(_) => num(v),
                    Target::Hold => "\"hold\"".to_owned(),
                };
                let v = match cond.target {
                    Target::Value(v) => v,
                    Target::Hold => 0.0,
                };
                let line = match cond.measure {
                    Measure::Strain(j) if j == i => format!("g{} = {}", COMPONENTS[i], target(v)),
                    Measure::Stress(j) if j == i => {
                        format!("s{}_pa = {}", COMPONENTS[i], target(v))
                    }
                    Measure::Cauchy(k) if i < 3 && k == unit(i) => {
                        format!("sigma{}_kpa = {}", COMPONENTS[i], target(kpa_of(v)))
                    }
                    other => {
                        return format!(
                            "\n# A stage whose condition {i} ({other:?}) a scene file cannot \
                             state was left out here.\n"
                        );
                    }
                };
                t.push_str(&line);
                t.push('\n');
            }
        }
    }
    if let Some(stop) = stage.until {
        let key = match stop.quantity {
            Quantity::Strain(i) => format!("g{}", COMPONENTS[i]),
            Quantity::Stress(i) => format!("s{}_pa", COMPONENTS[i]),
            Quantity::SigmaKpa(i) => format!("sigma{}_kpa", COMPONENTS[i]),
            Quantity::PKpa => "p_kpa".into(),
            Quantity::QKpa => "q_kpa".into(),
            Quantity::Eta => "eta".into(),
            Quantity::Eps1 => "eps1".into(),
            Quantity::Epsv => "epsv".into(),
        };
        t.push_str(&format!("until = {{ {key} = {} }}\n", num(stop.value)));
    }
    t.push_str(&format!("max_step = {}\n", num(stage.max_step)));
    t
}
