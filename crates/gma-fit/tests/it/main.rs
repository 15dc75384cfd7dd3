//! Integration tests of gma-fit: recovery of known parameters from synthetic data (exact and
//! noisy), identifiability, the KFS glitch, the fitted scene file, and every kind of bad input.

mod input;
mod joint;
mod kfs;
mod synthetic;

use std::path::PathBuf;

use gma_fit::{Columns, FitConfig, Measurements, Problem};
use gma_law::Params;

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A KFS test from the fixtures.
pub fn kfs(name: &str) -> Measurements {
    Measurements::from_path(root().join(format!("fixtures/kfs/{name}.csv")), None).unwrap()
}

/// A coarse fit configuration (the algorithm is the point, not the physics).
pub fn coarse(extra_material: &str, fit: &str) -> FitConfig {
    FitConfig::from_toml(&format!(
        "[material]\npreset = \"toyoura\"\n{extra_material}\n[grid]\nn_theta = 36\n\
         [fit]\nmax_step = 1e-3\n{fit}\n"
    ))
    .unwrap()
}

/// Synthetic data: the model's own void ratios at OE6's stresses, on OE6's program, with the
/// parameters `truth`, plus `noise[i]` on row `i` (row 0, which defines e₀, has none).
pub fn synthetic(config: &FitConfig, truth: &Params, noise: &[f64]) -> Measurements {
    let template = kfs("OE6");
    let problem = Problem::new(template.clone(), config).unwrap();
    let run = problem.simulate(truth).unwrap();
    let e = problem.model_void_ratios(&run).unwrap();
    let e: Vec<f64> =
        e.iter().enumerate().map(|(i, v)| if i == 0 { *v } else { v + noise[i] }).collect();
    Measurements::from_columns(
        "synthetic",
        Columns {
            sigma_kpa: template.points.iter().map(|p| p.sigma_kpa).collect(),
            void_ratio: Some(e),
            ..Columns::default()
        },
        None,
    )
    .unwrap()
}
