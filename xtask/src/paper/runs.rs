//! The simulations behind the paper's figures (`MODEL.md` §8): the scene files of
//! `fixtures/scenes/`, run in parallel over the independent runs.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};
use gma_homogenizer::{Homogenizer, OrientationGrid};
use gma_law::{EffectFlags, Full, GmaLaw, PairState, Specimen};
use gma_scene::Scene;
use gma_solver::{History, MaterialPoint, MixedStage, Program, Stop};
use rayon::prelude::*;

/// The peaks of Figs. 7–8 (MPa).
pub const PEAKS_MPA: [f64; 4] = [5.0, 10.0, 15.0, 22.5];
/// The strain windows of the polar figures' columns.
pub const WINDOWS: [(f64, f64); 4] = [(0.0, 0.025), (0.025, 0.05), (0.05, 0.075), (0.075, 0.1)];
/// Strain levels per window.
pub const LEVELS_PER_WINDOW: usize = 10;

/// What a run is for, read from its scene file's name in `fixtures/scenes/`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Purpose {
    /// Figs. 3–8: load to a peak σ22 (MPa), unload to S22 = 0. The 22.5 MPa run of each
    /// specimen is `fig3-<specimen>.toml` (Figs. 3–6, the peak numbers and Fig. 7's top
    /// curve); the lower peaks are `fig7-<specimen>-peak<P>.toml`.
    Peak(f64),
    /// `fig9-<specimen>.toml` (Figs. 9–10): load to G = 0.05, on to G = 0.1, unload.
    Strain,
    /// `fig11-two-cycles-<variant>.toml` (Figs. 11–16): two cycles to G = 0.1; the unloading
    /// stop is the variant.
    TwoCycles(Stop),
}

impl Purpose {
    /// The purpose and specimen of a scene file name, if it is one of the paper's.
    fn of_file(stem: &str) -> Option<(Purpose, Specimen)> {
        let specimen_of = |name: &str| Specimen::from_name(name);
        if let Some(rest) = stem.strip_prefix("fig3-") {
            return specimen_of(rest).map(|s| (Purpose::Peak(22.5), s));
        }
        if let Some(rest) = stem.strip_prefix("fig9-") {
            return specimen_of(rest).map(|s| (Purpose::Strain, s));
        }
        if let Some(rest) = stem.strip_prefix("fig7-") {
            let (name, peak) = rest.rsplit_once("-peak")?;
            let peak: f64 = peak.replace('p', ".").parse().ok()?;
            return specimen_of(name).map(|s| (Purpose::Peak(peak), s));
        }
        match stem {
            "fig11-two-cycles-s22-zero" => {
                Some((Purpose::TwoCycles(Stop::S22Zero), Specimen::Toyoura))
            }
            "fig11-two-cycles-peak-fraction" => {
                Some((Purpose::TwoCycles(Stop::PeakFraction(0.01)), Specimen::Toyoura))
            }
            _ => None,
        }
    }
}

/// One run: its purpose, its specimen and its results.
#[derive(Debug)]
pub struct Run {
    /// What the run is for.
    pub purpose: Purpose,
    /// The specimen.
    pub specimen: Specimen,
    /// The grid it ran on.
    pub grid: OrientationGrid,
    /// The history of all stages, stage indices global.
    pub history: History<PairState>,
    /// The converged states at the end of each stage.
    pub stage_states: Vec<Vec<PairState>>,
    /// Steps taken.
    pub steps: usize,
    /// Wall time of the run (s).
    pub seconds: f64,
}

/// A paper scene: its file, what it is for, and the scene itself.
struct PaperScene {
    path: PathBuf,
    purpose: Purpose,
    specimen: Specimen,
    scene: Scene,
}

/// Reads the paper's scenes from `dir`: the protocols live there and nowhere else.
fn read_scenes(dir: &Path) -> anyhow::Result<Vec<PaperScene>> {
    let mut scenes = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading the paper's scenes in {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    paths.sort();
    for path in paths {
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else { continue };
        let Some((purpose, specimen)) = Purpose::of_file(stem) else { continue };
        let scene =
            Scene::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
        if scene.effects != EffectFlags::default() || !scene.oedometric_only() {
            bail!("{}: the paper's scenes run the full model in the oedometer", path.display());
        }
        if scene.preset != Some(specimen) {
            bail!("{}: expected the {} preset", path.display(), specimen.name());
        }
        scenes.push(PaperScene { path, purpose, specimen, scene });
    }
    Ok(scenes)
}

/// Runs the stages of a scene one at a time, so that the states at each stage end are kept,
/// and joins their histories.
fn run_one(ps: &PaperScene) -> anyhow::Result<Run> {
    let start = Instant::now();
    let (purpose, specimen, scene) = (ps.purpose, ps.specimen, &ps.scene);
    let grid = scene.grid()?;
    let law = GmaLaw::<Full>::new(scene.params)?.with_max_iterations(scene.solver.max_iterations);
    let mut point = MaterialPoint::new(Homogenizer::new(&law, &grid), scene.geometry)?
        .with_max_cuts(scene.solver.max_cuts);
    let mut history: Option<History<PairState>> = None;
    let mut stage_states = Vec::new();
    let stages = scene.stages.iter().map(|s| match s {
        MixedStage::Oedometric(stage) => stage.clone(),
        MixedStage::Path(_) => unreachable!("checked by read_scenes"),
    });
    for (k, stage) in stages.enumerate() {
        let mut part = point
            .run(&Program::new([stage]))
            .with_context(|| format!("{}, stage {k}", ps.path.display()))?;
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
    let steps = point.steps();
    drop(point);
    Ok(Run {
        purpose,
        specimen,
        grid,
        history: history.expect("every purpose has stages"),
        stage_states,
        steps,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Every run of the paper's scenes in `dir`, in file order, with a progress line per run on
/// stderr. The runs are independent and run in parallel.
pub fn run_all(dir: &Path) -> anyhow::Result<Vec<Run>> {
    let scenes = read_scenes(dir)?;
    let total = scenes.len();
    let done = AtomicUsize::new(0);
    let runs: Vec<Run> = scenes
        .par_iter()
        .map(|ps| {
            let run = run_one(ps)?;
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            eprintln!(
                "[{k:2}/{total}] {:<40} {:6} steps {:7.3} s",
                ps.path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default(),
                run.steps,
                run.seconds
            );
            Ok(run)
        })
        .collect::<anyhow::Result<_>>()?;
    // Every figure needs its runs: fail here, naming the missing file, rather than in a figure.
    for s in Specimen::ALL {
        for purpose in
            std::iter::once(Purpose::Strain).chain(PEAKS_MPA.iter().map(|&p| Purpose::Peak(p)))
        {
            if !runs.iter().any(|r| r.purpose == purpose && r.specimen == s) {
                bail!("{}: no scene for {purpose:?} of {}", dir.display(), s.name());
            }
        }
    }
    for stop in [Stop::S22Zero, Stop::PeakFraction(0.01)] {
        if !runs.iter().any(|r| r.purpose == Purpose::TwoCycles(stop)) {
            bail!("{}: no two-cycle scene stopping at {stop}", dir.display());
        }
    }
    Ok(runs)
}

/// The run of `purpose` for `specimen`.
///
/// # Panics
/// If there is no such run (a programming error of the figure code).
#[track_caller]
pub fn find(runs: &[Run], purpose: Purpose, specimen: Specimen) -> &Run {
    runs.iter()
        .find(|r| r.purpose == purpose && r.specimen == specimen)
        .unwrap_or_else(|| panic!("no run {purpose:?} for {}", specimen.name()))
}
