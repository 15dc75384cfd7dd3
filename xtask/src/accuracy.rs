//! `cargo xtask accuracy`: what accuracy costs in time. Runs the scene
//! `fixtures/accuracy/two-cycles.toml` (the paper's two cycles of Fig. 11, mid-dense) through
//! the scene runner over a range of orientation counts `N_θ` and strain steps, measures the
//! relative error of the quantities users read against references the study computes itself,
//! and writes `docs/accuracy.md` with its figures.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use gma_homogenizer::{OrientationGrid, Reduction};
use gma_report::{
    Axis, Cell, KeyTable, LegendPosition, LineFigure, LinePanel, MarkdownReport, Marker, Series,
    format_significant,
};
use gma_scene::{Scene, Symmetry};
use gma_solver::MixedStage;

/// The study's scene: its protocol, material and outputs.
const SCENE: &str = "fixtures/accuracy/two-cycles.toml";

/// Options of `accuracy`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the page; the figures go to its `accuracy/` subfolder.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// A smoke run with coarse references (minutes become seconds; the numbers are not the
    /// study's).
    #[arg(long)]
    quick: bool,
}

/// The quantities users read, in the order of [`Outcome::values`].
const QUANTITIES: [&str; 8] = [
    "S22 at G = 0.01 (before yield)",
    "S22 at the 1st peak",
    "S11 at the 1st peak",
    "max D_eta at the 1st peak",
    "residual G, 1st unloading",
    "S22 at the 2nd peak",
    "residual G, 2nd unloading",
    "max D_eta at the end",
];

/// Short column names of [`QUANTITIES`] for the tables.
const SHORT: [&str; 8] = [
    "S22(0.01)",
    "S22 peak 1",
    "S11 peak 1",
    "max D 1",
    "G res 1",
    "S22 peak 2",
    "G res 2",
    "max D end",
];

/// Markers of the quantities' curves, so that curves sharing a palette colour stay apart.
const MARKERS: [Marker; 4] = [Marker::Circle, Marker::Square, Marker::Triangle, Marker::Cross];

/// The relative-error targets of the recommendation table.
const TARGETS: [f64; 3] = [1e-3, 1e-6, 1e-9];

/// The default setting the study evaluates (and whose place on the frontier it marks): the
/// scene defaults.
const DEFAULT_N_THETA: usize = gma_scene::DEFAULT_N_THETA;
const DEFAULT_STEP: f64 = gma_scene::DEFAULT_MAX_STEP;

/// The rule that picks the recommended default: the cheapest setting with at most this
/// largest relative error over the quantities ...
const DEFAULT_RULE_ERROR: f64 = 1e-5;
/// ... and a step no larger than this (curves need points, whatever their accuracy).
const DEFAULT_RULE_STEP: f64 = 1e-3;

/// A setting of the study: orientation count, largest strain step, symmetry reduction.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Setting {
    n_theta: usize,
    step: f64,
    reduction: Reduction,
}

impl Setting {
    fn quadrant(n_theta: usize, step: f64) -> Self {
        Self { n_theta, step, reduction: Reduction::Quadrant }
    }
}

/// The result of one run.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    setting: Setting,
    values: [f64; 8],
    /// Wall time of the run (s).
    seconds: f64,
    steps: usize,
}

/// The study's scene at `setting`: its grid and every stage's step replaced, nothing else.
fn scene_at(base: &Scene, setting: Setting) -> Scene {
    let mut scene = base.clone();
    scene.n_theta = setting.n_theta;
    scene.symmetry = match setting.reduction {
        Reduction::Full => Symmetry::None,
        Reduction::Antipodal => Symmetry::Antipodal,
        Reduction::Quadrant => Symmetry::Quadrant,
    };
    for stage in &mut scene.stages {
        match stage {
            MixedStage::Oedometric(s) => s.max_step = setting.step,
            MixedStage::Path(s) => s.max_step = setting.step,
        }
    }
    scene
}

/// Runs `setting`, repeated (up to 5 times, until 0.2 s are spent) when a run is short, and
/// keeps the fastest wall time: the least disturbed by the other work on the machine.
fn run(base: &Scene, setting: Setting) -> anyhow::Result<Outcome> {
    let mut best = run_once(base, setting)?;
    let mut spent = best.seconds;
    for _ in 0..4 {
        if spent >= 0.2 {
            break;
        }
        let again = run_once(base, setting)?;
        spent += again.seconds;
        if again.seconds < best.seconds {
            best = again;
        }
    }
    Ok(best)
}

fn run_once(base: &Scene, setting: Setting) -> anyhow::Result<Outcome> {
    let scene = scene_at(base, setting);
    let start = Instant::now();
    let out = gma_scene::run(&scene, &mut |_| {}).map_err(|e| {
        anyhow::anyhow!("N_theta = {}, step {:e}: {e}", setting.n_theta, setting.step)
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let max_d = |states: &mut dyn Iterator<Item = f64>| states.fold(0.0, f64::max);
    let snapshot =
        out.snapshots.iter().find(|s| s.stage == 1).context("the snapshot at G = 0.1")?;
    let end = |k: usize| &out.points[out.stage_ends[k]];
    let last = out.stage_states.last().context("the states at the end")?;
    let values = [
        end(0).stress.yy,
        end(1).stress.yy,
        end(1).stress.xx,
        max_d(&mut snapshot.rows.iter().map(|r| r.d_eta)),
        end(2).g,
        end(3).stress.yy,
        end(4).g,
        max_d(&mut last.as_ref().pairs().map(|s| s.d_eta())),
    ];
    Ok(Outcome { setting, values, seconds, steps: out.steps })
}

fn run_all(base: &Scene, settings: &[Setting]) -> anyhow::Result<Vec<Outcome>> {
    settings
        .iter()
        .map(|&s| {
            let o = run(base, s)?;
            eprintln!(
                "  N_theta {:6} {:?} step {:8.1e}: {:6} steps, {:8.3} s",
                s.n_theta, s.reduction, s.step, o.steps, o.seconds
            );
            Ok(o)
        })
        .collect()
}

/// A reference: the finest level, and its estimated error (the difference to the level
/// below it, which bounds the error of the finest level for any convergence order ≥ 1).
#[derive(Debug, Clone, Copy)]
struct Reference {
    value: [f64; 8],
    error: [f64; 8],
}

fn reference(finest: &Outcome, next: &Outcome) -> Reference {
    let mut error = [0.0; 8];
    for (k, e) in error.iter_mut().enumerate() {
        *e = (finest.values[k] - next.values[k]).abs();
    }
    Reference { value: finest.values, error }
}

fn relative(value: f64, reference: f64) -> f64 {
    (value - reference).abs() / reference.abs()
}

/// The least-squares slope of `ln err` against `ln x` over the points with a finite error
/// well above `floor` (so that the reference's own error does not bend it) and above `min_err`
/// (below which the solver's and the stops' tolerances, not the discretisation, set it).
fn observed_order(points: &[(f64, f64)], floor: f64, min_err: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(_, e)| e.is_finite() && *e > 10.0 * floor && *e > min_err)
        .map(|&(x, e)| (x.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) =
        (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    Some(-sxy / sxx)
}

fn positive(v: f64) -> f64 {
    if v > 0.0 { v } else { f64::NAN }
}

fn step_label(step: f64) -> String {
    if step >= 0.01 { format!("{step}") } else { format!("{step:.0e}") }
}

/// Runs the study and writes the page.
pub fn run_study(args: &Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let (n_levels, n_ref, steps, step_ref): (Vec<usize>, [usize; 2], Vec<f64>, [f64; 2]) =
        if args.quick {
            (vec![8, 16, 32, 64, 128, 360], [1024, 512], vec![0.09, 1e-2, 1e-3], [1e-4, 1e-3])
        } else {
            (
                vec![8, 16, 32, 64, 128, 256, 360, 512, 1024, 2048, 4096, 8192, 16384, 32768],
                [131072, 65536],
                vec![0.09, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6],
                [1e-7, 1e-6],
            )
        };

    let base = Scene::from_path(SCENE).with_context(|| format!("reading {SCENE}"))?;
    eprintln!("orientation count (step {DEFAULT_STEP:e}):");
    let n_runs = run_all(
        &base,
        &n_levels.iter().map(|&n| Setting::quadrant(n, DEFAULT_STEP)).collect::<Vec<_>>(),
    )?;
    let n_refs = run_all(&base, &n_ref.map(|n| Setting::quadrant(n, DEFAULT_STEP)))?;
    let n_reference = reference(&n_refs[0], &n_refs[1]);

    eprintln!("strain step (N_theta {DEFAULT_N_THETA}):");
    let mut step_levels = steps.clone();
    if !step_levels.contains(&step_ref[1]) {
        step_levels.push(step_ref[1]);
    }
    let step_runs = run_all(
        &base,
        &step_levels.iter().map(|&s| Setting::quadrant(DEFAULT_N_THETA, s)).collect::<Vec<_>>(),
    )?;
    let step_finest = run(&base, Setting::quadrant(DEFAULT_N_THETA, step_ref[0]))?;
    eprintln!("  step {:e}: {:.3} s", step_ref[0], step_finest.seconds);
    let step_next = step_runs
        .iter()
        .find(|o| o.setting.step == step_ref[1])
        .context("the second-finest step level")?;
    let step_reference = reference(&step_finest, step_next);
    let default = n_runs
        .iter()
        .find(|o| o.setting.n_theta == DEFAULT_N_THETA)
        .context("the default setting")?;

    eprintln!("combinations and the symmetry reduction:");
    let combos: Vec<Setting> = if args.quick {
        vec![Setting::quadrant(64, 1e-3)]
    } else {
        let mut v = Vec::new();
        for n in [64, 256, 1024, 4096] {
            for s in [0.09, 1e-2, 1e-3, 1e-5] {
                v.push(Setting::quadrant(n, s));
            }
        }
        v
    };
    let combo_runs = run_all(&base, &combos)?;
    let reductions = run_all(
        &base,
        &[
            Setting { n_theta: DEFAULT_N_THETA, step: DEFAULT_STEP, reduction: Reduction::Full },
            Setting {
                n_theta: DEFAULT_N_THETA,
                step: DEFAULT_STEP,
                reduction: Reduction::Antipodal,
            },
        ],
    )?;

    // The combined reference: the finest grid at the default step, corrected by the step
    // error of the default step measured on the default grid (errors in N_θ and in the step
    // add to first order).
    let mut combined = Reference { value: [0.0; 8], error: [0.0; 8] };
    for k in 0..8 {
        combined.value[k] = n_reference.value[k] + (step_reference.value[k] - default.values[k]);
        combined.error[k] = n_reference.error[k] + step_reference.error[k];
    }

    let figures = args.out.join("accuracy");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    let mut page = MarkdownReport::new("Accuracy and its cost: orientation count and strain step");
    page.paragraph(format!(
        "Generated by `cargo xtask accuracy`{} in {:.0} s on this machine (2 cores, shared). \
         The protocol is the paper's Fig. 11 for the mid-dense specimen (Toyoura, \
         `k_c` = 2.93e8): load to G = 0.1 (with a stop at G = 0.01, before any direction \
         yields), unload to S22 = 0, reload to G = 0.1, unload to S22 = 0. Every run uses the \
         quadrant reduction unless said otherwise, and rayon above the homogenizer's default \
         threshold. Wall times are single measurements on a shared machine: read them to \
         within about 30 %.",
        if args.quick { " --quick (smoke run: coarse references)" } else { "" },
        started.elapsed().as_secs_f64()
    ));
    page.paragraph(
        "The quantities: S22 (N/m, the plane second Piola–Kirchhoff stress; compression \
         negative) at G = 0.01 and at the two peaks (G = 0.1), S11 at the first peak, the \
         largest normal damage over the directions at the first peak and at the end, and the \
         residual vertical strain G where each unloading reaches S22 = 0. Errors are relative: \
         |q − q_ref| / |q_ref|.",
    );

    // References.
    page.heading(2, "References");
    page.paragraph(format!(
        "Computed by the study itself. Orientation count: N_θ = {} at step {DEFAULT_STEP:e}, \
         its error estimated by the difference to N_θ = {}. Step: step {:e} at N_θ = \
         {DEFAULT_N_THETA}, its error estimated by the difference to step {:e}. Both \
         differences bound the error of the finer level for any convergence order ≥ 1.",
        n_ref[0], n_ref[1], step_ref[0], step_ref[1]
    ));
    let mut t = KeyTable::new([
        "quantity",
        "N_θ reference",
        "est. rel. error",
        "step reference",
        "est. rel. error",
    ])
    .significant_digits(10);
    for (k, name) in QUANTITIES.iter().enumerate() {
        t.push_row([
            Cell::from(*name),
            Cell::from(n_reference.value[k]),
            Cell::from(format_significant(n_reference.error[k] / n_reference.value[k].abs(), 2)),
            Cell::from(step_reference.value[k]),
            Cell::from(format_significant(
                step_reference.error[k] / step_reference.value[k].abs(),
                2,
            )),
        ])?;
    }
    page.table(t);

    // Orientation count.
    page.heading(2, "Orientation count");
    let mut header = vec!["N_θ".to_owned(), "nodes".to_owned(), "wall (s)".to_owned()];
    header.extend(SHORT.iter().map(|s| (*s).to_owned()));
    let mut t = KeyTable::new(header.clone()).significant_digits(2);
    let mut orders = Vec::new();
    for o in &n_runs {
        let nodes = o.setting.n_theta / 4 + 1;
        let mut row = vec![
            Cell::from(o.setting.n_theta.to_string()),
            Cell::from(nodes.to_string()),
            Cell::from(format_significant(o.seconds, 3)),
        ];
        row.extend((0..8).map(|k| {
            Cell::from(format_significant(relative(o.values[k], n_reference.value[k]), 2))
        }));
        t.push_row(row)?;
    }
    page.table(t);
    let mut panel = LinePanel::new(
        format!("Error against N_θ (step {DEFAULT_STEP:e})"),
        Axis::log10("N_θ"),
        Axis::log10("relative error"),
    )
    .legend(LegendPosition::LowerLeft);
    for (k, short) in SHORT.iter().enumerate() {
        let pts: Vec<(f64, f64)> = n_runs
            .iter()
            .map(|o| {
                (o.setting.n_theta as f64, positive(relative(o.values[k], n_reference.value[k])))
            })
            .collect();
        let floor = n_reference.error[k] / n_reference.value[k].abs();
        let fit: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 >= 256.0).collect();
        orders.push(observed_order(&fit, floor, 1e-14));
        panel.push(Series::new(*short, pts).with_markers(MARKERS[k % MARKERS.len()]));
    }
    let n_fig = LineFigure::single(panel).write(figures.join("ntheta"))?;
    page.image("error against N_θ", rel_to(&n_fig.svg, &args.out));
    let mut t = KeyTable::new(["quantity", "observed order p (err ∝ N_θ^-p, N_θ ≥ 256)"])
        .significant_digits(3);
    for k in 0..8 {
        let exact = n_runs.iter().all(|o| o.values[k] == n_reference.value[k]);
        let round_off = n_runs
            .iter()
            .find(|o| relative(o.values[k], n_reference.value[k]) <= 1e-14)
            .map(|o| o.setting.n_theta);
        t.push_row([
            Cell::from(QUANTITIES[k]),
            match orders[k] {
                _ if exact => Cell::from("independent of N_θ"),
                _ if round_off.is_some() => Cell::from(format!(
                    "geometric (spectral): at round-off, ≤ 1e-14, from N_θ = {}",
                    round_off.unwrap_or_default()
                )),
                Some(p) => Cell::from(p),
                None => Cell::from("at the reference's error already"),
            },
        ])?;
    }
    page.table(t);
    let pre_yield: Vec<String> = n_runs
        .iter()
        .filter(|o| o.setting.n_theta <= 128)
        .map(|o| {
            format!(
                "{} at N_θ = {}",
                format_significant(relative(o.values[0], n_reference.value[0]), 2),
                o.setting.n_theta
            )
        })
        .collect();
    page.paragraph(format!(
        "Why this order. The rule is the periodic trapezoid rule, which is spectral for a \
         smooth periodic integrand. Before yield (G = 0.01) every compressed direction damages \
         (the damage threshold is exceeded from the first compression) but none yields: \
         D_η(θ) and the force are smooth in θ, and the error of S22 at G = 0.01 falls \
         geometrically with N_θ ({}). After yield, λ_c(θ) and with it D_η(θ) and the force \
         have a kink at the yield angle, which moves with G and is not a node: the integrand \
         has a jump in its first derivative, and the trapezoid rule is then algebraic, of \
         order 2 at best (docs/model.md §4), with an error that oscillates with the position of the \
         kink between two nodes — hence the scatter of the curves. The largest damage at the \
         first peak does not depend on N_θ at all: under strain control each direction's \
         history is its own, and the maximum sits at θ = π/2, a node of every grid. At the \
         end it does, through the unloading stops, which are set by the homogenised S22.",
        pre_yield.join(", ")
    ));
    // Symmetry reduction.
    let reduction_title = format!("reduction (N_θ = {DEFAULT_N_THETA}, step {DEFAULT_STEP:e})");
    let mut t = KeyTable::new([
        reduction_title.as_str(),
        "nodes",
        "wall (s)",
        "largest rel. difference to quadrant",
    ])
    .significant_digits(3);
    for o in reductions.iter().chain(std::iter::once(default)) {
        let nodes = OrientationGrid::new(o.setting.n_theta, o.setting.reduction)?.len();
        let diff = (0..8).map(|k| relative(o.values[k], default.values[k])).fold(0.0, f64::max);
        t.push_row([
            Cell::from(format!("{:?}", o.setting.reduction)),
            Cell::from(nodes.to_string()),
            Cell::from(o.seconds),
            Cell::from(format_significant(diff, 2)),
        ])?;
    }
    page.table(t);
    page.paragraph(
        "Where the symmetry reduction moves the curve: not in error. The quadrant grid is the \
         full N_θ-node rule with its exact symmetries used (θ ↔ θ + π always, θ ↔ π − θ while \
         G12 = 0 from an isotropic start), so every quantity agrees with the full grid to \
         round-off, as the table shows. It moves every point of the error-against-time curve \
         left, by the ratio of computed nodes (N_θ against N_θ/4 + 1, about 4×; 2× for the \
         antipodal grid), less where the per-step overhead (the stop iterations, the \
         history) dominates on small grids.",
    );

    // Step size.
    page.heading(2, "Strain step");
    let mut header = vec!["step".to_owned(), "steps".to_owned(), "wall (s)".to_owned()];
    header.extend(SHORT.iter().map(|s| (*s).to_owned()));
    let mut t = KeyTable::new(header).significant_digits(2);
    let mut all_steps: Vec<&Outcome> = step_runs.iter().collect();
    if !all_steps.iter().any(|o| o.setting.step == DEFAULT_STEP) {
        all_steps.push(default);
    }
    all_steps.sort_by(|a, b| b.setting.step.total_cmp(&a.setting.step));
    for o in &all_steps {
        let mut row = vec![
            Cell::from(step_label(o.setting.step)),
            Cell::from(o.steps.to_string()),
            Cell::from(format_significant(o.seconds, 3)),
        ];
        row.extend((0..8).map(|k| {
            Cell::from(format_significant(relative(o.values[k], step_reference.value[k]), 2))
        }));
        t.push_row(row)?;
    }
    page.table(t);
    let mut panel = LinePanel::new(
        format!("Error against the strain step (N_θ = {DEFAULT_N_THETA})"),
        Axis::log10("largest strain step"),
        Axis::log10("relative error"),
    )
    .legend(LegendPosition::LowerRight);
    for (k, short) in SHORT.iter().enumerate() {
        let pts: Vec<(f64, f64)> = all_steps
            .iter()
            .map(|o| (o.setting.step, positive(relative(o.values[k], step_reference.value[k]))))
            .collect();
        panel.push(Series::new(*short, pts).with_markers(MARKERS[k % MARKERS.len()]));
    }
    let s_fig = LineFigure::single(panel).write(figures.join("step"))?;
    let mut t =
        KeyTable::new(["quantity", "observed order in the step (err ∝ step^p, step ≤ 0.01)"])
            .significant_digits(3);
    for (k, name) in QUANTITIES.iter().enumerate() {
        let floor = step_reference.error[k] / step_reference.value[k].abs();
        let pts: Vec<(f64, f64)> = all_steps
            .iter()
            .filter(|o| o.setting.step <= 1e-2)
            .map(|o| (1.0 / o.setting.step, relative(o.values[k], step_reference.value[k])))
            .collect();
        let largest = all_steps
            .iter()
            .map(|o| relative(o.values[k], step_reference.value[k]))
            .fold(0.0, f64::max);
        t.push_row([
            Cell::from(*name),
            match observed_order(&pts, floor, 1e-9) {
                Some(p) if largest > 1e-9 => Cell::from(p),
                None if largest > 1e-9 => Cell::from(format!(
                    "depends on the step (up to {}); too few levels above 1e-9 for an order",
                    format_significant(largest, 2)
                )),
                _ => Cell::from(format!(
                    "step-independent: ≤ {} at every step",
                    format_significant(largest, 2)
                )),
            },
        ])?;
    }
    page.table(t);
    page.image("error against the strain step", rel_to(&s_fig.svg, &args.out));
    page.paragraph(
        "0.09 is one step per stage (the first stage, to G = 0.01, is one step of 0.01; each \
         unloading is found by root-finding inside its steps). Monotonic loading does not \
         depend on the step: the KKT update is rate-independent and every active variable \
         grows monotonically, so S22 and the damage at the first peak agree with the finest \
         step to the solver tolerance whatever the step. The cycles do depend on it, weakly: \
         along an unloading and reloading the active sets change inside a step (λ_t starts, \
         damage restarts in tension near the end of an unloading, docs/model.md §7), and a step \
         that crosses such a change returns only the state at its end. Quantities whose error \
         stays below 1e-9 at every step are listed as step-independent: there the tolerances \
         of the KKT solve and of the stress stops (about 1e-10 on the residual strains, whose \
         S22 is extremely flat near zero) set the error, not the step.",
    );

    // Frontier.
    page.heading(2, "Time against error");
    let mut everything: Vec<&Outcome> = n_runs.iter().collect();
    everything.extend(step_runs.iter());
    everything.extend(combo_runs.iter());
    let worst =
        |o: &Outcome| (0..8).map(|k| relative(o.values[k], combined.value[k])).fold(0.0, f64::max);
    let pts: Vec<(f64, f64)> = everything.iter().map(|o| (o.seconds, positive(worst(o)))).collect();
    let panel = LinePanel::new(
        "Largest relative error over the quantities against wall time",
        Axis::log10("wall time of the run (s)"),
        Axis::log10("largest relative error"),
    )
    .series(Series::new("(N_θ, step) settings", pts).markers_only(Marker::Circle))
    .series(
        Series::new(
            format!("default (N_θ = {DEFAULT_N_THETA}, step {DEFAULT_STEP:e})"),
            vec![(default.seconds, positive(worst(default)))],
        )
        .markers_only(Marker::Square),
    )
    .legend(LegendPosition::UpperRight);
    let f_fig = LineFigure::single(panel).write(figures.join("frontier"))?;
    page.image("time against error", rel_to(&f_fig.svg, &args.out));
    page.paragraph(
        "The error of a setting (N_θ, step) is measured against the combined reference: the \
         N_θ reference corrected by the step error of the default step on the default grid \
         (to first order the two errors add). A setting cannot be shown to be more accurate \
         than the reference's own estimated error; such entries below say so.",
    );
    let mut t = KeyTable::new(["setting", "wall (s)", "largest rel. error"]).significant_digits(3);
    let mut sorted = everything.clone();
    sorted.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    for o in &sorted {
        t.push_row([
            Cell::from(format!("N_θ = {}, step {}", o.setting.n_theta, step_label(o.setting.step))),
            Cell::from(o.seconds),
            Cell::from(format_significant(worst(o), 2)),
        ])?;
    }
    page.table(t);

    // Recommendation.
    page.heading(2, "Recommendation");
    let mut t = KeyTable::new(["quantity", "≤ 1e-3", "≤ 1e-6", "≤ 1e-9"]);
    let mut all_1e3: Option<&Outcome> = None;
    for (k, name) in QUANTITIES.iter().enumerate() {
        let floor = combined.error[k] / combined.value[k].abs();
        let mut row = vec![Cell::from(*name)];
        for &target in &TARGETS {
            let best = sorted.iter().find(|o| relative(o.values[k], combined.value[k]) <= target);
            row.push(Cell::from(match best {
                _ if floor > target => {
                    format!("not resolvable (reference ± {})", format_significant(floor, 1))
                }
                Some(o) => format!(
                    "N_θ = {}, step {} ({} s)",
                    o.setting.n_theta,
                    step_label(o.setting.step),
                    format_significant(o.seconds, 2)
                ),
                None => "not reached".to_owned(),
            }));
        }
        t.push_row(row)?;
    }
    page.table(t);
    for o in &sorted {
        if (0..8).all(|k| relative(o.values[k], combined.value[k]) <= 1e-3) {
            all_1e3 = Some(o);
            break;
        }
    }
    let default_worst = worst(default);
    page.paragraph(match all_1e3 {
        Some(o) => format!(
            "The cheapest setting tried that reaches 1e-3 on every quantity is N_θ = {}, step \
             {} ({} s). The current default, N_θ = {DEFAULT_N_THETA} with step \
             {DEFAULT_STEP:e}, has a largest relative error of {} in {} s, on {}.",
            o.setting.n_theta,
            step_label(o.setting.step),
            format_significant(o.seconds, 2),
            format_significant(default_worst, 2),
            format_significant(default.seconds, 2),
            QUANTITIES[worst_quantity(default, &combined)],
        ),
        None => format!(
            "No setting tried reaches 1e-3 on every quantity; the default (N_θ = \
             {DEFAULT_N_THETA}, step {DEFAULT_STEP:e}) has a largest relative error of {}.",
            format_significant(default_worst, 2)
        ),
    });
    let one_step_error = step_runs
        .iter()
        .filter(|o| o.setting.step == steps[0])
        .map(|o| (0..8).map(|k| relative(o.values[k], step_reference.value[k])).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let rule = sorted
        .iter()
        .find(|o| o.setting.step <= DEFAULT_RULE_STEP && worst(o) <= DEFAULT_RULE_ERROR);
    page.paragraph(match rule {
        Some(o) => format!(
            "**Default.** Rule: the cheapest setting whose largest relative error over all \
             eight quantities is ≤ {DEFAULT_RULE_ERROR:e} and whose step is ≤ \
             {DEFAULT_RULE_STEP:e} (so that a curve has at least 100 points per 0.1 of strain). \
             It is N_θ = {}, step {} ({} s for this protocol, largest error {}). Accuracy alone \
             would allow far larger steps: with one step per stage (N_θ = {DEFAULT_N_THETA}) the \
             largest step error is {}, so the step is a matter of output resolution, and N_θ is \
             what buys accuracy.",
            o.setting.n_theta,
            step_label(o.setting.step),
            format_significant(o.seconds, 2),
            format_significant(worst(o), 2),
            format_significant(one_step_error, 2),
        ),
        None => format!(
            "**Default.** No setting tried has a largest error ≤ {DEFAULT_RULE_ERROR:e} with \
             a step ≤ {DEFAULT_RULE_STEP:e}."
        ),
    });
    let at_spec = sorted.iter().find(|o| {
        o.setting.n_theta == DEFAULT_N_THETA
            && o.setting.step <= DEFAULT_RULE_STEP
            && worst(o) <= DEFAULT_RULE_ERROR
    });
    if let Some(o) = at_spec {
        let verdict = if o.setting.step == DEFAULT_STEP {
            format!(
                "the scenes' default step (`gma_scene::DEFAULT_MAX_STEP` = {DEFAULT_STEP:e}) is \
                 that step"
            )
        } else {
            format!(
                "the scenes' default step {DEFAULT_STEP:e} takes {} s with largest error {}",
                format_significant(default.seconds, 2),
                format_significant(worst(default), 2),
            )
        };
        page.paragraph(format!(
            "docs/model.md §4 fixes N_θ = {DEFAULT_N_THETA}; at that N_θ the same rule picks \
             step {} ({} s, largest error {}), and {verdict}.",
            step_label(o.setting.step),
            format_significant(o.seconds, 2),
            format_significant(worst(o), 2),
        ));
    }
    let path = args.out.join("accuracy.md");
    page.write(&path)?;
    println!("wrote {} in {:.1} s", path.display(), started.elapsed().as_secs_f64());
    Ok(())
}

/// The quantity with the largest relative error of `o` against `reference`.
fn worst_quantity(o: &Outcome, reference: &Reference) -> usize {
    (0..8)
        .max_by(|&a, &b| {
            relative(o.values[a], reference.value[a])
                .total_cmp(&relative(o.values[b], reference.value[b]))
        })
        .unwrap_or(0)
}

/// `path` relative to `base` when it lies inside it (the page links its figures relatively).
fn rel_to(path: &Path, base: &Path) -> PathBuf {
    path.strip_prefix(base).map(Path::to_path_buf).unwrap_or_else(|_| path.to_path_buf())
}
