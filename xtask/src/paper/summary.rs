//! `summary.json`: the key numbers of the paper's figures (the numbers `--check` compares), and the
//! `--check` comparison against the committed copy.

use std::path::Path;

use anyhow::Context;
use gma_homogenizer::States;
use gma_law::{PairState, Specimen};
use gma_solver::{Geometry, Stop};
use serde_json::{Map, Value, json};

use super::runs::{Purpose, Run, find};

fn max_over(states: &States, f: impl Fn(&PairState) -> f64) -> f64 {
    states.as_ref().pairs().map(f).fold(0.0, f64::max)
}

/// The summary of a set of runs (SI unless the key says otherwise).
pub fn summary(runs: &[Run], n_theta: usize, wall_time_s: f64) -> Value {
    let mut specimens = Map::new();
    for s in Specimen::ALL {
        let p = s.params();
        let norm = p.k_c * p.l * p.l;
        let fig3 = find(runs, Purpose::Peak(22.5), s);
        let fig9 = find(runs, Purpose::Strain, s);
        let peak = fig3.history.stage_end(0);
        let at_peak = &fig3.history.stage_states[0];
        specimens.insert(
            s.name().into(),
            json!({
                "k_c": p.k_c,
                "e0": Geometry::paper(&p).initial_void_ratio,
                "strain_at_22_5_mpa": peak.g,
                "residual_strain": fig3.history.stage_end(1).g,
                "k0_at_peak": peak.k0,
                "max_d_eta_at_peak": max_over(at_peak, PairState::d_eta),
                "max_d_tau_at_peak": max_over(at_peak, PairState::d_tau),
                "max_lambda_c_at_peak_m": max_over(at_peak, |x| x.lambda_c),
                "s22_over_kc_l2_at_g_0_05": fig9.history.stage_end(0).stress.yy / norm,
                "s22_over_kc_l2_at_g_0_10": fig9.history.stage_end(1).stress.yy / norm,
            }),
        );
    }
    let cycles = |stop| {
        let r = find(runs, Purpose::TwoCycles(stop), Specimen::Toyoura);
        let h = &r.history;
        json!({
            "residual_strain_1": h.stage_end(1).g,
            "residual_strain_2": h.stage_end(3).g,
            "peak2_sigma22_mpa": h.stage_end(2).sigma22_mpa,
            "loop_work_1_j_per_m2": h.vertical_work(0, 1),
            "loop_work_2_j_per_m2": h.vertical_work(2, 3),
        })
    };
    json!({
        "n_theta": n_theta,
        "specimens": specimens,
        "two_cycles": cycles(Stop::S22Zero),
        "two_cycles_stop_at_1_percent": cycles(Stop::StartFraction(0.01)),
        "wall_time_s": wall_time_s,
    })
}

/// Relative tolerance of a key in `--check`: every number is a deterministic result of the
/// same code, so anything beyond the solvers' own tolerance (1e-10 residuals, 1e-12 stops) is
/// a change of the model or of its numerics. Wall time is not compared.
fn tolerance(key: &str) -> Option<f64> {
    match key {
        "wall_time_s" => None,
        "n_theta" => Some(0.0),
        _ => Some(1e-7),
    }
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Option<f64>)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&key, x, out);
            }
        }
        Value::Number(n) => out.push((prefix.to_owned(), n.as_f64())),
        Value::Null => out.push((prefix.to_owned(), None)),
        _ => {}
    }
}

/// Compares `fresh` with the committed summary at `reference`; returns the lines of a table
/// of drifted keys (empty when everything agrees).
pub fn compare(fresh: &Value, reference: &Path) -> anyhow::Result<Vec<String>> {
    let text = std::fs::read_to_string(reference)
        .with_context(|| format!("reading the committed summary {}", reference.display()))?;
    let committed: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", reference.display()))?;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    flatten("", fresh, &mut a);
    flatten("", &committed, &mut b);
    let mut drift = Vec::new();
    for (key, new) in &a {
        let leaf = key.rsplit('.').next().unwrap_or(key);
        let Some(tol) = tolerance(leaf) else { continue };
        let old = b.iter().find(|(k, _)| k == key).map(|(_, v)| *v);
        match (old, new) {
            (None, _) => drift.push(format!("| {key} | (missing) | {new:?} | new key |")),
            (Some(Some(o)), Some(n)) => {
                let rel = (n - o).abs() / o.abs().max(n.abs()).max(1e-300);
                if rel > tol {
                    drift.push(format!("| {key} | {o:e} | {n:e} | {rel:.2e} > {tol:e} |"));
                }
            }
            (Some(o), n) if o != *n => drift.push(format!("| {key} | {o:?} | {n:?} | changed |")),
            _ => {}
        }
    }
    for (key, _) in &b {
        if !a.iter().any(|(k, _)| k == key) {
            drift.push(format!("| {key} | present | (missing) | key removed |"));
        }
    }
    Ok(drift)
}
