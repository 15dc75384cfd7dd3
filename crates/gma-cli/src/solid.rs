//! Writing a run in space: the history CSV (the columns of `gma_scene::SOLID_COLUMNS`, units in
//! the header), `summary.json`, and the figures a triaxial or oedometric test is read from
//! (q and εv against ε1, the stress path q–p, the void ratio against p).

use std::path::Path;

use anyhow::Result;
use gma_report::{Series, Table};
use gma_scene::{SOLID_COLUMNS, Scene, SolidRunOutput};
use gma_solver::SolidHistoryPoint;

use crate::output::line_figure;

/// The history table of a run in space.
pub fn solid_history_table(p: &[SolidHistoryPoint]) -> Table {
    SOLID_COLUMNS
        .iter()
        .fold(Table::new(), |t, (name, f)| t.numbers(*name, p.iter().map(f).collect::<Vec<_>>()))
}

/// Writes every output of a run in space into the (new) directory `dir`.
pub fn write_solid(dir: &Path, scene: &Scene, run: &SolidRunOutput, elapsed: f64) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let p = &run.points;
    if scene.output.history {
        solid_history_table(p).write_csv(dir.join("history.csv"))?;
        files.push("history.csv".to_owned());
    }
    let label = |k: usize| format!("stage {k}: {}", scene.describe_stage(k));
    if scene.output.plots && p.len() > 1 {
        let stage_series = |x: &dyn Fn(&SolidHistoryPoint) -> f64,
                            y: &dyn Fn(&SolidHistoryPoint) -> f64| {
            let mut out = Vec::new();
            for (i, &end) in run.stage_ends.iter().enumerate() {
                let begin = if i == 0 { 0 } else { run.stage_ends[i - 1] };
                let pts: Vec<(f64, f64)> = p[begin..=end].iter().map(|q| (x(q), y(q))).collect();
                out.push(Series::new(label(i), pts));
            }
            out
        };
        let pct = |v: f64| 100.0 * v;
        let figures: [([&str; 4], Vec<Series>); 4] = [
            (
                ["q_vs_eps1", "deviator", "eps1 (%, axial strain)", "q (kPa)"],
                stage_series(&|q| pct(q.eps1), &|q| q.q_kpa),
            ),
            (
                ["epsv_vs_eps1", "volumetric strain", "eps1 (%, axial strain)", "epsv (%)"],
                stage_series(&|q| pct(q.eps1), &|q| pct(q.epsv)),
            ),
            (
                ["q_vs_p", "stress path", "p (kPa)", "q (kPa)"],
                stage_series(&|q| q.p_kpa, &|q| q.q_kpa),
            ),
            (
                ["void_ratio_vs_p", "compression", "p (kPa)", "void ratio"],
                stage_series(&|q| q.p_kpa, &|q| q.void_ratio),
            ),
        ];
        for (names, series) in figures {
            line_figure(dir, &mut files, &scene.name, names, series)?;
        }
    }
    let stages: Vec<serde_json::Value> = run
        .stage_ends
        .iter()
        .enumerate()
        .map(|(i, &end)| {
            let q = &p[end];
            let row: serde_json::Map<String, serde_json::Value> = SOLID_COLUMNS
                .iter()
                .map(|(name, f)| ((*name).to_owned(), serde_json::json!(f(q))))
                .collect();
            serde_json::json!({ "index": i, "description": label(i), "end": row })
        })
        .collect();
    let params: serde_json::Map<String, serde_json::Value> =
        scene.params.named().iter().map(|(n, v)| ((*n).to_owned(), serde_json::json!(v))).collect();
    files.push("summary.json".to_owned());
    let summary = serde_json::json!({
        "scene": scene.name,
        "description": scene.description,
        "dimension": 3,
        "preset": scene.preset.map(|s| s.name()),
        "params": params,
        "initial_void_ratio": scene.geometry.initial_void_ratio,
        "effects": scene.effects,
        "directions": run.directions,
        "steps": run.steps,
        "elapsed_s": elapsed,
        "seconds_per_step": if run.steps > 0 { elapsed / run.steps as f64 } else { 0.0 },
        "stages": stages,
        "files": files,
    });
    gma_report::write_json(dir.join("summary.json"), &summary)?;
    Ok(())
}
