//! The simulations behind the paper's figures (`MODEL.md` §8), run in parallel over the
//! independent runs.

use std::time::Instant;

use anyhow::Context;
use gma_homogenizer::{Homogenizer, OrientationGrid};
use gma_law::{Full, GmaLaw, PairState, Specimen};
use gma_solver::{Geometry, History, MaterialPoint, Program, Stage, Stop};
use rayon::prelude::*;

/// The largest strain increment of the paper's protocols.
pub const MAX_STEP: f64 = 1e-4;
/// The peaks of Figs. 7–8 (MPa).
pub const PEAKS_MPA: [f64; 4] = [5.0, 10.0, 15.0, 22.5];
/// The strain windows of the polar figures' columns.
pub const WINDOWS: [(f64, f64); 4] = [(0.0, 0.025), (0.025, 0.05), (0.05, 0.075), (0.075, 0.1)];
/// Strain levels per window.
pub const LEVELS_PER_WINDOW: usize = 10;

/// What a run is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Purpose {
    /// Figs. 3–8: load to a peak σ22 (MPa), unload to S22 = 0.
    Peak(f64),
    /// Figs. 9–10: load to G = 0.05, on to G = 0.1, unload to S22 = 0.
    Strain,
    /// Fig. 11: two cycles to G = 0.1; the unloading stop is the variant.
    TwoCycles(Stop),
}

/// One run: its purpose, its specimen and its results.
#[derive(Debug)]
pub struct Run {
    /// What the run is for.
    pub purpose: Purpose,
    /// The specimen.
    pub specimen: Specimen,
    /// The history of all stages, stage indices global.
    pub history: History<PairState>,
    /// The converged states at the end of each stage.
    pub stage_states: Vec<Vec<PairState>>,
    /// Steps taken.
    pub steps: usize,
    /// Wall time of the run (s).
    pub seconds: f64,
}

/// The strain levels of the polar snapshots: ten equally spaced in each window, ends
/// included.
pub fn snapshot_levels() -> Vec<f64> {
    let mut levels: Vec<f64> = WINDOWS
        .iter()
        .flat_map(|&(lo, hi)| {
            (0..LEVELS_PER_WINDOW)
                .map(move |k| lo + (hi - lo) * k as f64 / (LEVELS_PER_WINDOW - 1) as f64)
        })
        .collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    levels
}

fn stages(purpose: Purpose) -> Vec<Stage> {
    match purpose {
        Purpose::Peak(p) => {
            vec![Stage::load(Stop::Sigma22Mpa(p), MAX_STEP), Stage::unload(Stop::S22Zero, MAX_STEP)]
        }
        Purpose::Strain => vec![
            Stage::load(Stop::Strain(0.05), MAX_STEP),
            Stage::load(Stop::Strain(0.1), MAX_STEP),
            Stage::unload(Stop::S22Zero, MAX_STEP),
        ],
        Purpose::TwoCycles(unload) => {
            let levels = snapshot_levels();
            vec![
                Stage::load(Stop::Strain(0.1), MAX_STEP).with_snapshots(levels.clone()),
                Stage::unload(unload, MAX_STEP).with_snapshots(levels.clone()),
                Stage::load(Stop::Strain(0.1), MAX_STEP).with_snapshots(levels.clone()),
                Stage::unload(unload, MAX_STEP).with_snapshots(levels),
            ]
        }
    }
}

/// Runs the stages of `purpose` one at a time, so that the states at each stage end are kept,
/// and joins their histories.
fn run_one(purpose: Purpose, specimen: Specimen, grid: &OrientationGrid) -> anyhow::Result<Run> {
    let start = Instant::now();
    let params = specimen.params();
    let law = GmaLaw::<Full>::new(params)?;
    let mut point = MaterialPoint::new(Homogenizer::new(&law, grid), Geometry::paper(&params))?;
    let mut history: Option<History<PairState>> = None;
    let mut stage_states = Vec::new();
    for (k, stage) in stages(purpose).into_iter().enumerate() {
        let mut part = point
            .run(&Program::new([stage]))
            .with_context(|| format!("{} {purpose:?}, stage {k}", specimen.name()))?;
        stage_states.push(point.states().to_vec());
        for p in &mut part.points {
            p.stage = k;
        }
        for s in &mut part.snapshots {
            s.stage = k;
        }
        history = Some(match history {
            None => part,
            Some(mut h) => {
                // The first point of a part is the last point of the previous one.
                let offset = h.points.len() - 1;
                h.points.extend(part.points.into_iter().skip(1));
                h.stage_ends.extend(part.stage_ends.iter().map(|e| e + offset));
                h.snapshots.extend(part.snapshots);
                h
            }
        });
    }
    Ok(Run {
        purpose,
        specimen,
        history: history.expect("every purpose has stages"),
        stage_states,
        steps: point.steps(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Every run behind the paper's figures, in a fixed order, with a progress line per run on
/// stderr.
pub fn run_all(grid: &OrientationGrid) -> anyhow::Result<Vec<Run>> {
    let mut specs: Vec<(Purpose, Specimen)> = Vec::new();
    for specimen in Specimen::ALL {
        for peak in PEAKS_MPA {
            specs.push((Purpose::Peak(peak), specimen));
        }
        specs.push((Purpose::Strain, specimen));
    }
    specs.push((Purpose::TwoCycles(Stop::S22Zero), Specimen::Toyoura));
    specs.push((Purpose::TwoCycles(Stop::PeakFraction(0.01)), Specimen::Toyoura));
    let total = specs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    specs
        .into_par_iter()
        .map(|(purpose, specimen)| {
            let run = run_one(purpose, specimen, grid)?;
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            eprintln!(
                "[{k:2}/{total}] {:<12} {:<28} {:6} steps {:7.3} s",
                specimen.name(),
                format!("{purpose:?}"),
                run.steps,
                run.seconds
            );
            Ok(run)
        })
        .collect()
}

/// The run of `purpose` for `specimen`.
///
/// # Panics
/// If there is no such run (a programming error of the figure code).
#[track_caller]
pub fn find<'a>(runs: &'a [Run], purpose: Purpose, specimen: Specimen) -> &'a Run {
    runs.iter()
        .find(|r| r.purpose == purpose && r.specimen == specimen)
        .unwrap_or_else(|| panic!("no run {purpose:?} for {}", specimen.name()))
}
