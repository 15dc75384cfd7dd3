//! `gma fit`: calibrate the model on a measured oedometer test and write the result —
//! `fit.json`, the scene that reproduces the fitted curve, the fitted history and the points
//! as CSV, and the figures — into a directory that appears only once it is complete. Several
//! tests, or a triaxial test, go to the joint fit (`joint.rs`).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Result;
use gma_fit::{FitConfig, FitError, FitOutcome, TestData, axial_strain, scene_toml};
use gma_law::Param;
use gma_report::{Axis, LegendPosition, LineFigure, LinePanel, Marker, Series, Table, palette};

use crate::Failure;

/// The options of `gma fit`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  gma fit fixtures/kfs/OE6.csv --config fixtures/kfs/fit.toml --out results/fit-OE6\n  \
    gma fit fixtures/kfs/OE6.csv fixtures/kfs-triaxial/TMD8.csv --config fixtures/kfs/fit-3d.toml\n\n\
    DATA.csv, an oedometer test: a header, stress as sigma_kpa or sigma_mpa, axial strain as\n\
    strain_percent or strain (compression positive), optionally void_ratio; rows in test order.\n\
    A drained triaxial test: eps1_percent, epsv_percent, q_kpa, p_kpa, void_ratio (from the\n\
    start of shearing; the cell pressure is p - q/3 of the first row); needs dimension = 3.\n\
    FIT.toml: see docs/calibration.md (without --config: preset toyoura, the default free set).\n\n\
    Output, one oedometer test: DIR/fit.json, DIR/fitted.toml (gma run reproduces the fit),\n\
    DIR/history.csv, DIR/points.csv, DIR/figures/*.{svg,png}. Several tests (or a triaxial\n\
    test): DIR/fit.json, and the same files per test in DIR/<test>/.\n\
    Bad input: exit code 2 and nothing written."
)]
pub struct Args {
    /// The measured tests (CSV): one oedometer test, or several tests fitted jointly.
    #[arg(required = true, num_args = 1..)]
    data: Vec<PathBuf>,
    /// The fit configuration (TOML; see docs/calibration.md).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The output directory [default: results/fit-<data file stem>].
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(crate) fn input(message: String) -> Failure {
    Failure { code: 2, error: anyhow::anyhow!(message) }
}

/// Runs `gma fit`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let config = match &args.config {
        Some(path) => {
            FitConfig::from_path(path).map_err(|e| input(format!("{}: {e}", path.display())))?
        }
        None => FitConfig::from_toml("[material]\npreset = \"toyoura\"\n")
            .expect("the default configuration is valid"),
    };
    let mut tests = Vec::new();
    for path in &args.data {
        tests.push(
            TestData::from_path(path, config.initial_void_ratio)
                .map_err(|e| input(format!("{}: {e}", path.display())))?,
        );
    }
    let default_out =
        |name: &str| Path::new("results").join(format!("fit-{}", name.replace(['/', '\\'], "_")));
    let config_file = args.config.as_ref().map_or("FIT.toml".into(), |p| p.display().to_string());
    let plane = matches!(config.base.dimension, gma_scene::Dimension::Plane);
    let data = match (tests.pop(), tests.is_empty()) {
        (Some(TestData::Oedometer(data)), true) if plane => data,
        (last, _) => {
            tests.extend(last);
            let out = args.out.clone().unwrap_or_else(|| {
                default_out(&tests.iter().map(TestData::name).collect::<Vec<_>>().join("+"))
            });
            return crate::joint::run(tests, &config, &config_file, &args.data, &out);
        }
    };
    let data_path = &args.data[0];
    let out = args.out.clone().unwrap_or_else(|| default_out(&data.name));
    let map = |e: FitError| match e {
        FitError::Config(ref c) => input(format!("{config_file}: {c}")),
        e if e.is_input() => input(format!("{}: {e}", data_path.display())),
        e => Failure { code: 1, error: anyhow::anyhow!("{}: {e}", data_path.display()) },
    };
    let problem = gma_fit::Problem::new(data, &config).map_err(map)?;
    let monitor = FitMonitor::new(&config, problem.residual_rows().len(), "rms e");
    let result = problem.fit_with(None, &|p| monitor.observe(p));
    monitor.finish();
    let outcome = result.map_err(map)?;

    crate::publish(&out, &|dir| write_all(dir, &outcome, data_path))
        .map_err(|e| e.context(format!("writing the fit of {}", data_path.display())))?;

    let r = &outcome.report;
    let warn = |n: &str| {
        n.contains("outlier")
            || n.contains("not identifiable")
            || n.contains("on its bound")
            || n.contains("projected gradient")
            || n.contains("had not reached the minimum")
    };
    for note in r.notes.iter().filter(|n| warn(n)) {
        eprintln!("warning: {note}");
    }
    if std::io::stdout().is_terminal() {
        println!(
            "{}: rms void ratio {:.3e} over {} points, {} simulations in {:.2} s; results in {}",
            r.test,
            r.rms_void_ratio,
            r.n_points,
            r.n_simulations,
            r.wall_s,
            out.display()
        );
    } else {
        let line = serde_json::json!({
            "status": "ok",
            "test": r.test,
            "converged": r.converged,
            "out": out.display().to_string(),
            "rms_void_ratio": r.rms_void_ratio,
            "n_simulations": r.n_simulations,
            "wall_s": r.wall_s,
            "outliers": r.outliers.len(),
            "not_identifiable": r.not_identifiable.iter().map(|u| u.name.clone()).collect::<Vec<_>>(),
        });
        println!("{line}");
    }
    Ok(())
}

/// Writes every output of a fit into the (new) directory `dir`.
fn write_all(dir: &Path, outcome: &FitOutcome, data_path: &Path) -> Result<()> {
    std::fs::create_dir_all(dir.join("figures"))?;
    let r = &outcome.report;
    gma_report::write_json(dir.join("fit.json"), r)?;

    let free: Vec<&str> = r.free.iter().map(String::as_str).collect();
    let comments = vec![
        format!(
            "Fitted by `gma fit` to {} ({} points): rms void ratio {:.4e}, loss {}.",
            data_path.display(),
            r.n_points,
            r.rms_void_ratio,
            r.loss.name()
        ),
        "The stages are the test's own program; `gma run` on this file reproduces the fit."
            .to_owned(),
    ];
    let mut scene = outcome.scene.clone();
    scene.output.history = true;
    scene.output.plots = true;
    let note = |p: Param| parameter_note(&r.parameters, &free, p);
    std::fs::write(dir.join("fitted.toml"), scene_toml(&scene, &comments, &note))?;

    // The same columns and units as `gma run` writes for the same history.
    crate::output::history_table(&outcome.history.points).write_csv(dir.join("history.csv"))?;

    let p = &r.points;
    let outlier_lines: Vec<usize> = r.outliers.iter().map(|o| o.line).collect();
    Table::new()
        .numbers("index", p.iter().map(|q| q.index as f64).collect::<Vec<_>>())
        .numbers("line", p.iter().map(|q| q.line as f64).collect::<Vec<_>>())
        .numbers("branch", p.iter().map(|q| q.branch as f64).collect::<Vec<_>>())
        .numbers("sigma_kPa", p.iter().map(|q| q.sigma_kpa).collect::<Vec<_>>())
        .numbers("strain", p.iter().map(|q| q.strain).collect::<Vec<_>>())
        .numbers("void_ratio", p.iter().map(|q| q.void_ratio).collect::<Vec<_>>())
        .numbers("model_void_ratio", p.iter().map(|q| q.model_void_ratio).collect::<Vec<_>>())
        .numbers("residual", p.iter().map(|q| q.residual.unwrap_or(f64::NAN)).collect::<Vec<_>>())
        .numbers(
            "standard_deviations",
            p.iter().map(|q| q.standard_deviations.unwrap_or(f64::NAN)).collect::<Vec<_>>(),
        )
        .numbers(
            "outlier",
            p.iter()
                .map(|q| f64::from(u8::from(outlier_lines.contains(&q.line))))
                .collect::<Vec<_>>(),
        )
        .write_csv(dir.join("points.csv"))?;

    figures(&dir.join("figures"), outcome)
}

/// The progress of a running fit: on a terminal (stderr) a spinner with the start, its
/// iteration and the best RMS so far; otherwise one JSON line per finished start on stderr (the
/// result's line stays alone on stdout).
pub(crate) struct FitMonitor {
    bar: Option<indicatif::ProgressBar>,
    /// `(best cost, starts done)`.
    state: std::sync::Mutex<(f64, usize)>,
    starts: usize,
    residuals: usize,
    linear: bool,
    /// "weighted RMS" in a joint fit, "RMS e" in the fit of one test.
    label: &'static str,
}

impl FitMonitor {
    pub(crate) fn new(config: &FitConfig, residuals: usize, label: &'static str) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_style(
                indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
                    .expect("a valid template"),
            );
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
            bar
        });
        Self {
            bar,
            state: std::sync::Mutex::new((f64::INFINITY, 0)),
            starts: config.starts,
            residuals,
            linear: config.loss == gma_fit::Loss::Linear,
            label,
        }
    }

    /// The cost as an RMS residual (linear loss), or as itself.
    fn shown(&self, cost: f64) -> String {
        if self.linear {
            format!("{} {:.4e}", self.label, (2.0 * cost / self.residuals.max(1) as f64).sqrt())
        } else {
            format!("cost {cost:.4e}")
        }
    }

    pub(crate) fn observe(&self, p: gma_fit::FitProgress) {
        let mut state = self.state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        match p {
            gma_fit::FitProgress::Iteration { start, iteration, cost } => {
                state.0 = state.0.min(cost);
                if let Some(bar) = &self.bar {
                    bar.set_message(format!(
                        "start {start}: iteration {iteration}, {}; best so far {} ({}/{} starts \
                         done)",
                        self.shown(cost),
                        self.shown(state.0),
                        state.1,
                        self.starts
                    ));
                }
            }
            gma_fit::FitProgress::StartDone { start, status, iterations, cost } => {
                state.1 += 1;
                if cost.is_finite() {
                    state.0 = state.0.min(cost);
                }
                if self.bar.is_none() {
                    let rms = (self.linear && cost.is_finite())
                        .then(|| (2.0 * cost / self.residuals.max(1) as f64).sqrt());
                    let line = serde_json::json!({
                        "event": "start_done",
                        "start": start,
                        "of": self.starts,
                        "status": status.name(),
                        "iterations": iterations,
                        "cost": cost.is_finite().then_some(cost),
                        "rms": rms,
                    });
                    eprintln!("{line}");
                }
            }
        }
    }

    pub(crate) fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The trailing comment of a parameter's line in a fitted scene: how it was fitted (its
/// relative standard error), or what it is tied to.
pub(crate) fn parameter_note(
    parameters: &[gma_fit::ParameterReport],
    free: &[&str],
    p: Param,
) -> Option<String> {
    let report = parameters.iter().find(|q| q.name == p.name())?;
    if free.contains(&p.name()) {
        Some(match report.identifiable {
            Some(false) => "fitted, not identifiable".to_owned(),
            _ if report.at_bound => "fitted, on its bound".to_owned(),
            _ => match report.relative_standard_error {
                Some(rel) => format!("fitted, ± {:.1} %", 100.0 * rel),
                None => "fitted".to_owned(),
            },
        })
    } else {
        report.tied_to.as_ref().map(|t| format!("tied to {t}"))
    }
}

/// The data as markers and the model as lines, branch by branch; outliers as crosses.
fn figures(dir: &Path, outcome: &FitOutcome) -> Result<()> {
    let r = &outcome.report;
    let run = &outcome.history;
    let outliers: Vec<usize> = r.outliers.iter().map(|o| o.index).collect();
    let title = |what: &str| format!("{}: {what} (rms e {:.2e})", r.test, r.rms_void_ratio);
    let model = |x: &dyn Fn(&gma_solver::HistoryPoint) -> f64,
                 y: &dyn Fn(&gma_solver::HistoryPoint) -> f64| {
        let mut series = Vec::new();
        for (b, &end) in run.stage_ends.iter().enumerate() {
            let begin = if b == 0 { 0 } else { run.stage_ends[b - 1] };
            let pts: Vec<(f64, f64)> =
                run.points[begin..=end].iter().map(|q| (x(q), y(q))).collect();
            let name = if b == 0 { "model".to_owned() } else { String::new() };
            series.push(Series::new(name, pts).with_color(palette(0)));
        }
        series
    };
    let data = |x: &dyn Fn(&gma_fit::PointReport) -> f64,
                y: &dyn Fn(&gma_fit::PointReport) -> f64,
                positive_x: bool| {
        let (normal, odd): (Vec<_>, Vec<_>) = r
            .points
            .iter()
            .filter(|p| !positive_x || x(p) > 0.0)
            .partition(|p| !outliers.contains(&p.index));
        let mut s = vec![
            Series::new("data", normal.iter().map(|p| (x(p), y(p))).collect::<Vec<_>>())
                .markers_only(Marker::Circle)
                .with_color(palette(1)),
        ];
        if !odd.is_empty() {
            s.push(
                Series::new("outlier", odd.iter().map(|p| (x(p), y(p))).collect::<Vec<_>>())
                    .markers_only(Marker::Cross)
                    .with_color(palette(3)),
            );
        }
        s
    };
    let panel = |name: &str, x: Axis, y: Axis, series: Vec<Series>| {
        let mut p = LinePanel::new(title(name), x, y).legend(LegendPosition::Auto);
        for s in series {
            p.push(s);
        }
        p
    };

    let mut s = data(&|p| p.strain * 100.0, &|p| p.sigma_kpa, false);
    s.extend(model(&|q| axial_strain(q.g) * 100.0, &|q| q.sigma22_mpa * 1e3));
    LineFigure::single(panel(
        "stress against strain",
        Axis::linear("axial strain Δh/h₀ (%)"),
        Axis::linear("σ (kPa)"),
        s,
    ))
    .write(dir.join("sigma_strain"))?;

    let mut s = data(&|p| p.sigma_kpa, &|p| p.void_ratio, true);
    s.extend(model(&|q| q.sigma22_mpa * 1e3, &|q| q.void_ratio));
    // The model's unloading tail reaches σ = 0 through ever smaller stresses: the axis spans
    // the measured stresses, and the lines are clipped there.
    let positive = r.points.iter().map(|p| p.sigma_kpa).filter(|&s| s > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(a, b), s| (a.min(s), b.max(s)));
    let log_axis = Axis::log10("σ (kPa), log scale; σ = 0 not shown");
    let log_axis = if lo < hi { log_axis.with_range(lo / 2.0, hi * 2.0) } else { log_axis };
    LineFigure::single(panel(
        "void ratio against stress",
        log_axis,
        Axis::linear("void ratio e"),
        s,
    ))
    .write(dir.join("e_log_sigma"))?;

    let mut residual = Vec::new();
    for (b, branch) in r.branches.iter().enumerate() {
        let pts: Vec<(f64, f64)> = r
            .points
            .iter()
            .filter(|p| p.branch == b && !outliers.contains(&p.index))
            .filter_map(|p| p.residual.map(|res| (p.sigma_kpa, res)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let kind = match branch.kind {
            gma_fit::BranchKind::Loading => "loading",
            gma_fit::BranchKind::Unloading => "unloading",
        };
        residual.push(
            Series::new(format!("branch {b} ({kind})"), pts)
                .with_markers(Marker::Circle)
                .with_color(palette(b)),
        );
    }
    let odd: Vec<(f64, f64)> = r.outliers.iter().map(|o| (o.sigma_kpa, o.residual)).collect();
    if !odd.is_empty() {
        residual
            .push(Series::new("outlier", odd).markers_only(Marker::Cross).with_color(palette(3)));
    }
    LineFigure::single(panel(
        "residuals",
        Axis::linear("σ (kPa)"),
        Axis::linear("e_model − e_measured"),
        residual,
    ))
    .write(dir.join("residuals"))?;
    Ok(())
}
