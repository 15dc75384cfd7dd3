//! Writing a run's results with `gma-report`: the history CSV (units in the header), one CSV
//! per polar snapshot, `summary.json` and the figures.

use std::path::Path;

use anyhow::Result;
use gma_report::{Axis, LineFigure, LinePanel, PolarGrid, PolarPanel, Series, Table};
use gma_scene::{Field, PolarRow, RunOutput, Scene};

fn field_value(f: Field, r: &PolarRow) -> f64 {
    match f {
        Field::U => r.u,
        Field::DEta => r.d_eta,
        Field::DTau => r.d_tau,
        Field::LambdaC => r.lambda_c,
        Field::LambdaT => r.lambda_t,
    }
}

fn stage_label(scene: &Scene, k: usize) -> String {
    format!("stage {k}: {}", scene.describe_stage(k))
}

/// The history table of `gma run` (and of `gma fit`, for the same columns and units): one row
/// per point, units in the header.
pub fn history_table(p: &[gma_solver::HistoryPoint]) -> Table {
    let col = |f: &dyn Fn(&gma_solver::HistoryPoint) -> f64| p.iter().map(f).collect::<Vec<f64>>();
    Table::new()
        .numbers("stage", col(&|q| q.stage as f64))
        .numbers("G", col(&|q| q.g))
        .numbers("G11", col(&|q| q.strain.xx))
        .numbers("G22", col(&|q| q.strain.yy))
        .numbers("G12", col(&|q| q.strain.xy))
        .numbers("ubar_m", col(&|q| q.ubar))
        .numbers("S11_N_per_m", col(&|q| q.stress.xx))
        .numbers("S22_N_per_m", col(&|q| q.stress.yy))
        .numbers("S12_N_per_m", col(&|q| q.stress.xy))
        .numbers("sigma11_MPa", col(&|q| q.sigma11_mpa))
        .numbers("sigma22_MPa", col(&|q| q.sigma22_mpa))
        .numbers("K0", col(&|q| q.k0.unwrap_or(f64::NAN)))
        .numbers("void_ratio", col(&|q| q.void_ratio))
        .numbers("G_V", col(&|q| q.g_v))
        .numbers("elastic_energy_J_per_m2", col(&|q| q.elastic_energy))
        .numbers("work_J_per_m2", col(&|q| q.work))
        .numbers("hardening_energy_J_per_m2", col(&|q| q.hardening_energy))
        .numbers("dissipated_J_per_m2", col(&|q| q.dissipated()))
        .numbers("energy_defect_J_per_m2", col(&|q| q.energy_defect()))
}

/// Writes the line figure `figures/STEM.{svg,png}` titled "NAME: TITLE" with axis labels
/// `xl`, `yl` into `dir`, and records its files.
pub fn line_figure(
    dir: &Path,
    files: &mut Vec<String>,
    name: &str,
    [stem, title, xl, yl]: [&str; 4],
    series: Vec<Series>,
) -> Result<()> {
    let mut panel = LinePanel::new(format!("{name}: {title}"), Axis::linear(xl), Axis::linear(yl));
    for s in series {
        panel.push(s);
    }
    LineFigure::single(panel).write(dir.join("figures").join(stem))?;
    files.push(format!("figures/{stem}.svg"));
    files.push(format!("figures/{stem}.png"));
    Ok(())
}

/// Writes every output of `run` into the (new) directory `dir`.
pub fn write_all(dir: &Path, scene: &Scene, run: &RunOutput, elapsed: f64) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let p = &run.points;
    if scene.output.history {
        history_table(p).write_csv(dir.join("history.csv"))?;
        files.push("history.csv".to_owned());
    }
    let fields: Vec<Field> =
        scene.output.polar.as_ref().map(|o| o.fields.clone()).unwrap_or_default();
    let mut index = Table::new();
    let (mut names, mut stages, mut gs) = (Vec::new(), Vec::new(), Vec::new());
    for (i, snap) in run.snapshots.iter().enumerate() {
        let name = format!("polar/stage{}_{i:03}.csv", snap.stage);
        let mut t = Table::new()
            .numbers("theta_rad", snap.rows.iter().map(|r| r.theta).collect::<Vec<_>>());
        for &f in &fields {
            t = t.numbers(
                f.column(),
                snap.rows.iter().map(|r| field_value(f, r)).collect::<Vec<_>>(),
            );
        }
        t.write_csv(dir.join(&name))?;
        names.push(name.clone());
        stages.push(snap.stage as f64);
        gs.push(snap.g);
        files.push(name);
    }
    if !run.snapshots.is_empty() {
        index = index.labels("file", names).numbers("stage", stages).numbers("G", gs);
        index.write_csv(dir.join("polar/index.csv"))?;
        files.push("polar/index.csv".to_owned());
    }

    if scene.output.plots && p.len() > 1 {
        let stage_series =
            |y: &dyn Fn(&gma_solver::HistoryPoint) -> f64,
             x: &dyn Fn(&gma_solver::HistoryPoint) -> f64| {
                let mut out = Vec::new();
                for (i, &end) in run.stage_ends.iter().enumerate() {
                    let begin = if i == 0 { 0 } else { run.stage_ends[i - 1] };
                    let pts: Vec<(f64, f64)> =
                        p[begin..=end].iter().map(|q| (x(q), y(q))).collect();
                    out.push(Series::new(stage_label(scene, run.first_stage + i), pts));
                }
                out
            };
        let mut figure = |stem: &str, title: &str, xl: &str, yl: &str, series: Vec<Series>| {
            line_figure(dir, &mut files, &scene.name, [stem, title, xl, yl], series)
        };
        figure(
            "sigma22_vs_G",
            "vertical stress",
            "G (vertical strain)",
            "sigma22 (MPa)",
            stage_series(&|q| q.sigma22_mpa, &|q| q.g),
        )?;
        figure(
            "S11_vs_S22",
            "plane stresses",
            "S22 (N/m)",
            "S11 (N/m)",
            stage_series(&|q| q.stress.xx, &|q| q.stress.yy),
        )?;
        for &f in &fields {
            let mut rows: Vec<usize> = run.snapshots.iter().map(|s| s.stage).collect();
            rows.dedup();
            if rows.is_empty() {
                continue;
            }
            // Two panels a row, each stage's snapshots light to dark in the order taken, with
            // a key of their strains.
            let cols = rows.len().min(2);
            let mut grid = PolarGrid::new(
                format!("{}: {}", scene.name, f.name()),
                rows.len().div_ceil(cols),
                cols,
            )
            .radial_label(f.column());
            for &stage in &rows {
                let mut panel = PolarPanel::new(stage_label(scene, stage));
                for s in run.snapshots.iter().filter(|s| s.stage == stage) {
                    panel = panel.labelled_curve(
                        format!("G = {}", gma_scene::readable_to(s.g, 4)),
                        s.rows.iter().map(|r| (r.theta, field_value(f, r))).collect::<Vec<_>>(),
                    );
                }
                grid = grid.panel(panel);
            }
            let stem = format!("polar_{}", f.name());
            grid.write(dir.join("figures").join(&stem))?;
            files.push(format!("figures/{stem}.svg"));
            files.push(format!("figures/{stem}.png"));
        }
    }

    let stages: Vec<serde_json::Value> = run
        .stage_ends
        .iter()
        .enumerate()
        .map(|(i, &end)| {
            let q = &p[end];
            serde_json::json!({
                "index": run.first_stage + i,
                "description": stage_label(scene, run.first_stage + i),
                "end": {
                    "G": q.g, "G11": q.strain.xx, "G22": q.strain.yy, "G12": q.strain.xy,
                    "S11_N_per_m": q.stress.xx, "S22_N_per_m": q.stress.yy, "S12_N_per_m": q.stress.xy,
                    "sigma11_MPa": q.sigma11_mpa, "sigma22_MPa": q.sigma22_mpa, "K0": q.k0,
                    "void_ratio": q.void_ratio, "work_J_per_m2": q.work,
                    "elastic_energy_J_per_m2": q.elastic_energy,
                },
            })
        })
        .collect();
    let params: serde_json::Map<String, serde_json::Value> =
        scene.params.named().iter().map(|(n, v)| ((*n).to_owned(), serde_json::json!(v))).collect();
    let peak = p.iter().map(|q| q.sigma22_mpa).fold(f64::NEG_INFINITY, f64::max);
    files.push("summary.json".to_owned());
    let summary = serde_json::json!({
        "scene": scene.name,
        "description": scene.description,
        "preset": scene.preset.map(|s| s.name()),
        "params": params,
        "geometry": scene.geometry,
        "effects": scene.effects,
        "n_theta": run.n_theta,
        "reduction": run.reduction,
        "first_stage": run.first_stage,
        "steps": run.steps,
        "elapsed_s": elapsed,
        "seconds_per_step": if run.steps > 0 { elapsed / run.steps as f64 } else { 0.0 },
        "peak_sigma22_MPa": peak,
        "stages": stages,
        "snapshots": run.snapshots.len(),
        "files": files,
    });
    gma_report::write_json(dir.join("summary.json"), &summary)?;
    Ok(())
}
