//! `gma fit` on several tests, or on a triaxial test: the joint fit of one parameter set, and
//! its results — `fit.json` for all tests, and per test the scene that reproduces its fitted
//! curve, its history, its points and figures, in `DIR/<test>/`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Result;
use gma_fit::{
    FitConfig, FitError, JointOutcome, JointProblem, TestData, TestHistory, TestKind, scene_toml,
};
use gma_report::{Axis, LegendPosition, LineFigure, LinePanel, Marker, Series, Table, palette};

use crate::Failure;
use crate::fit::{FitMonitor, input, parameter_note};

/// Fits `tests` (read from `paths`) jointly with `config` and writes the results into `out`.
pub fn run(
    tests: Vec<TestData>,
    config: &FitConfig,
    config_file: &str,
    paths: &[PathBuf],
    out: &Path,
) -> Result<(), Failure> {
    let files = paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
    let map = |e: FitError| match e {
        FitError::Config(ref c) => input(format!("{config_file}: {c}")),
        e if e.is_input() => input(format!("{files}: {e}")),
        e => Failure { code: 1, error: anyhow::anyhow!("{files}: {e}") },
    };
    let problem = JointProblem::new(tests, config).map_err(map)?;
    if std::io::stderr().is_terminal() {
        eprintln!(
            "fitting {} parameters to {} residuals of {} tests ({} starts)",
            problem.coordinates().len(),
            problem.n_residuals(),
            paths.len(),
            config.starts
        );
    }
    let monitor = FitMonitor::new(config, problem.n_residuals(), "weighted rms");
    let result = problem.fit_with(None, &|p| monitor.observe(p));
    monitor.finish();
    let outcome = result.map_err(map)?;
    crate::publish(out, &|dir| write_joint(dir, &outcome, &files))
        .map_err(|e| e.context(format!("writing the fit of {files}")))?;

    let r = &outcome.report;
    for note in r.notes.iter().filter(|n| {
        n.contains("not identifiable")
            || n.contains("on its bound")
            || n.contains("projected gradient")
    }) {
        eprintln!("warning: {note}");
    }
    let opt = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.4}"));
    if std::io::stdout().is_terminal() {
        println!(
            "{} tests: rms void ratio {}, rms q {} kPa, rms epsv {} %; {} simulations in {:.1} s; \
             results in {}",
            r.tests.len(),
            opt(r.rms_void_ratio),
            opt(r.rms_q_kpa),
            opt(r.rms_epsv_percent),
            r.n_simulations,
            r.wall_s,
            out.display()
        );
    } else {
        let line = serde_json::json!({
            "status": "ok",
            "tests": r.tests.iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
            "converged": r.converged,
            "out": out.display().to_string(),
            "rms_void_ratio": r.rms_void_ratio,
            "rms_q_kpa": r.rms_q_kpa,
            "rms_epsv_percent": r.rms_epsv_percent,
            "n_simulations": r.n_simulations,
            "wall_s": r.wall_s,
            "not_identifiable": r.not_identifiable.iter().map(|u| u.name.clone()).collect::<Vec<_>>(),
        });
        println!("{line}");
    }
    Ok(())
}

/// Writes every output of a joint fit into the (new) directory `dir`.
fn write_joint(dir: &Path, outcome: &JointOutcome, files: &str) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let r = &outcome.report;
    gma_report::write_json(dir.join("fit.json"), r)?;
    let free: Vec<&str> = r.free.iter().map(String::as_str).collect();
    for (test, (scene, history)) in r.tests.iter().zip(&outcome.runs) {
        let sub = dir.join(test.name.replace(['/', '\\'], "_"));
        std::fs::create_dir_all(sub.join("figures"))?;
        let comments = vec![
            format!(
                "Fitted by `gma fit` jointly to {files}; this test: {}.",
                summary(test.rms_void_ratio, test.rms_q_kpa, test.rms_epsv_percent)
            ),
            "The stages are the test's own program; `gma run` on this file reproduces the fit."
                .to_owned(),
        ];
        let mut scene = scene.clone();
        scene.output.history = true;
        scene.output.plots = true;
        let note = |p: gma_law::Param| parameter_note(&r.parameters, &free, p);
        std::fs::write(sub.join("fitted.toml"), scene_toml(&scene, &comments, &note))?;
        match history {
            TestHistory::Plane(run) => crate::output::history_table(&run.points),
            TestHistory::Space(run) => crate::solid::solid_history_table(&run.points),
        }
        .write_csv(sub.join("history.csv"))?;
        let title = |what: &str| {
            format!(
                "{}: {what} ({})",
                test.name,
                summary(test.rms_void_ratio, test.rms_q_kpa, test.rms_epsv_percent)
            )
        };
        match test.kind {
            TestKind::Oedometer => {
                let p = &test.oedometer_points;
                Table::new()
                    .numbers("index", p.iter().map(|q| q.index as f64).collect::<Vec<_>>())
                    .numbers("line", p.iter().map(|q| q.line as f64).collect::<Vec<_>>())
                    .numbers("branch", p.iter().map(|q| q.branch as f64).collect::<Vec<_>>())
                    .numbers("sigma_kPa", p.iter().map(|q| q.sigma_kpa).collect::<Vec<_>>())
                    .numbers("void_ratio", p.iter().map(|q| q.void_ratio).collect::<Vec<_>>())
                    .numbers(
                        "model_void_ratio",
                        p.iter().map(|q| q.model_void_ratio).collect::<Vec<_>>(),
                    )
                    .write_csv(sub.join("points.csv"))?;
                let shown: Vec<_> = p.iter().filter(|q| q.sigma_kpa > 0.0).collect();
                let mut panel = LinePanel::new(
                    title("void ratio against stress"),
                    Axis::log10("σ (kPa), log scale; σ = 0 not shown"),
                    Axis::linear("void ratio e"),
                )
                .legend(LegendPosition::Auto);
                panel.push(
                    Series::new(
                        "data",
                        shown.iter().map(|q| (q.sigma_kpa, q.void_ratio)).collect::<Vec<_>>(),
                    )
                    .markers_only(Marker::Circle)
                    .with_color(palette(1)),
                );
                let branches = shown.iter().map(|q| q.branch).max().unwrap_or(0);
                for b in 0..=branches {
                    let pts: Vec<(f64, f64)> = shown
                        .iter()
                        .filter(|q| q.branch == b)
                        .map(|q| (q.sigma_kpa, q.model_void_ratio))
                        .collect();
                    let name = if b == 0 { "model (at the measured stresses)" } else { "" };
                    panel.push(Series::new(name, pts).with_color(palette(0)));
                }
                LineFigure::single(panel).write(sub.join("figures").join("e_log_sigma"))?;
            }
            TestKind::Triaxial => {
                let p = &test.triaxial_points;
                Table::new()
                    .numbers("index", p.iter().map(|q| q.index as f64).collect::<Vec<_>>())
                    .numbers("line", p.iter().map(|q| q.line as f64).collect::<Vec<_>>())
                    .numbers("eps1_percent", p.iter().map(|q| q.eps1_percent).collect::<Vec<_>>())
                    .numbers("q_kPa", p.iter().map(|q| q.q_kpa).collect::<Vec<_>>())
                    .numbers("model_q_kPa", p.iter().map(|q| q.model_q_kpa).collect::<Vec<_>>())
                    .numbers("epsv_percent", p.iter().map(|q| q.epsv_percent).collect::<Vec<_>>())
                    .numbers(
                        "model_epsv_percent",
                        p.iter().map(|q| q.model_epsv_percent).collect::<Vec<_>>(),
                    )
                    .write_csv(sub.join("points.csv"))?;
                let figure = |stem: &str,
                              what: &str,
                              y: &str,
                              data: Vec<(f64, f64)>,
                              model: Vec<(f64, f64)>| {
                    let mut panel = LinePanel::new(
                        title(what),
                        Axis::linear("ε1 from the start of shearing (%)"),
                        Axis::linear(y),
                    )
                    .legend(LegendPosition::Auto);
                    panel.push(
                        Series::new("data", data)
                            .markers_only(Marker::Circle)
                            .with_color(palette(1)),
                    );
                    panel.push(Series::new("model", model).with_color(palette(0)));
                    LineFigure::single(panel).write(sub.join("figures").join(stem))
                };
                figure(
                    "q_eps1",
                    "deviator",
                    "q (kPa)",
                    p.iter().map(|q| (q.eps1_percent, q.q_kpa)).collect(),
                    p.iter().map(|q| (q.eps1_percent, q.model_q_kpa)).collect(),
                )?;
                figure(
                    "epsv_eps1",
                    "volumetric strain (contraction positive)",
                    "εv (%)",
                    p.iter().map(|q| (q.eps1_percent, q.epsv_percent)).collect(),
                    p.iter().map(|q| (q.eps1_percent, q.model_epsv_percent)).collect(),
                )?;
            }
        }
    }
    Ok(())
}

/// The RMS residuals a test has, as text.
fn summary(e: Option<f64>, q: Option<f64>, v: Option<f64>) -> String {
    let mut parts = Vec::new();
    if let Some(e) = e {
        parts.push(format!("rms e {e:.2e}"));
    }
    if let Some(q) = q {
        parts.push(format!("rms q {q:.1} kPa"));
    }
    if let Some(v) = v {
        parts.push(format!("rms εv {v:.2} %"));
    }
    parts.join(", ")
}
