//! The simulations behind the paper's figures (`docs/model.md` §8): the scene files of
//! `fixtures/scenes/`, each run on its own.

use std::borrow::Borrow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use gma_homogenizer::OrientationGrid;
use gma_law::{EffectFlags, Specimen};
use gma_scene::{PolarSnapshot, Scene};
use gma_solver::{History, MixedStage, StageKind, Stop};

/// The peaks of Figs. 7–8 (MPa).
pub const PEAKS_MPA: [f64; 4] = [5.0, 10.0, 15.0, 22.5];
/// The strain windows of the polar figures' columns.
pub const WINDOWS: [(f64, f64); 4] = [(0.0, 0.025), (0.025, 0.05), (0.05, 0.075), (0.075, 0.1)];
/// Strain levels per window.
pub const LEVELS_PER_WINDOW: usize = 10;

/// What a run is for, read from its scene's stages (a protocol is what the scene says).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Purpose {
    /// Figs. 3–8: load to a peak σ22 (MPa), unload to S22 = 0. The 22.5 MPa run of each
    /// specimen serves Figs. 3–6, the peak numbers and Fig. 7's top curve.
    Peak(f64),
    /// Figs. 9–10: load to G = 0.05, on to G = 0.1, unload to S22 = 0.
    Strain,
    /// Figs. 11–16: two cycles to G = 0.1; the unloading stop is the variant.
    TwoCycles(Stop),
}

impl Purpose {
    /// The purpose of a scene, if its stages are one of the paper's protocols.
    fn of_scene(scene: &Scene) -> Option<Purpose> {
        let stops: Vec<(StageKind, Stop)> = scene
            .stages
            .iter()
            .map(|s| match s {
                MixedStage::Oedometric(stage) => Some((stage.kind, stage.until)),
                MixedStage::Path(_) => None,
            })
            .collect::<Option<_>>()?;
        use StageKind::{Load, Unload};
        match stops.as_slice() {
            [(Load, Stop::Sigma22Mpa(p)), (Unload, Stop::S22Zero)] => Some(Purpose::Peak(*p)),
            [(Load, Stop::Strain(a)), (Load, Stop::Strain(b)), (Unload, Stop::S22Zero)]
                if *a == 0.05 && *b == 0.1 =>
            {
                Some(Purpose::Strain)
            }
            [(Load, Stop::Strain(a)), (Unload, u1), (Load, Stop::Strain(b)), (Unload, u2)]
                if *a == 0.1 && *b == 0.1 && u1 == u2 =>
            {
                Some(Purpose::TwoCycles(*u1))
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
    /// The history of all stages, with the converged states at each stage's end.
    pub history: History,
    /// The per-direction fields at the scene's polar strains, over the full circle.
    pub polar: Vec<PolarSnapshot>,
    /// Steps taken.
    pub steps: usize,
    /// Wall time of the run (s).
    pub seconds: f64,
}

/// A paper scene: its file, what it is for, and the scene itself.
pub struct PaperScene {
    /// The scene file.
    pub path: PathBuf,
    /// What its run is for.
    pub purpose: Purpose,
    /// The specimen.
    pub specimen: Specimen,
    /// The scene.
    pub scene: Scene,
    /// Its grid.
    pub grid: OrientationGrid,
}

impl PaperScene {
    /// The scene file's name, for progress lines.
    pub fn file_name(&self) -> String {
        self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
    }
}

/// Reads the paper's scenes from `dir`: every full-model oedometric scene of a preset whose
/// stages are one of the paper's protocols. The protocols live there and nowhere else. Every
/// figure needs its scenes, on one grid: a missing one is an error here, before any run.
pub fn read_scenes(dir: &Path) -> anyhow::Result<Vec<PaperScene>> {
    let mut scenes = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading the paper's scenes in {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    paths.sort();
    for path in paths.into_iter().filter(|p| p.extension().is_some_and(|e| e == "toml")) {
        let scene =
            Scene::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
        if scene.effects != EffectFlags::default() {
            continue;
        }
        let (Some(purpose), Some(specimen)) = (Purpose::of_scene(&scene), scene.preset) else {
            continue;
        };
        let grid = scene.grid()?;
        scenes.push(PaperScene { path, purpose, specimen, scene, grid });
    }
    let has = |purpose, s| scenes.iter().any(|p| p.purpose == purpose && p.specimen == s);
    for s in Specimen::ALL {
        for purpose in
            std::iter::once(Purpose::Strain).chain(PEAKS_MPA.iter().map(|&p| Purpose::Peak(p)))
        {
            if !has(purpose, s) {
                bail!("{}: no scene for {purpose:?} of {}", dir.display(), s.name());
            }
        }
    }
    for stop in [Stop::S22Zero, Stop::StartFraction(0.01)] {
        if !has(Purpose::TwoCycles(stop), Specimen::Toyoura) {
            bail!("{}: no two-cycle scene of toyoura stopping at {stop}", dir.display());
        }
    }
    let n_theta = scenes[0].grid.n_theta();
    if let Some(p) = scenes.iter().find(|p| p.grid.n_theta() != n_theta) {
        bail!(
            "the paper's scenes use one grid: {} has N_theta = {}, {} has {n_theta}",
            p.path.display(),
            p.grid.n_theta(),
            scenes[0].path.display()
        );
    }
    Ok(scenes)
}

/// Runs a scene through the scene runner, the one run path of `gma run`.
pub fn run_one(ps: &PaperScene) -> anyhow::Result<Run> {
    let start = Instant::now();
    let out = gma_scene::run(&ps.scene, &mut |_| {})
        .map_err(|e| anyhow::anyhow!("{}: {e}", ps.path.display()))?;
    Ok(Run {
        purpose: ps.purpose,
        specimen: ps.specimen,
        grid: ps.grid.clone(),
        history: History {
            points: out.points,
            stage_ends: out.stage_ends,
            snapshots: Vec::new(),
            stage_states: out.stage_states,
        },
        polar: out.snapshots,
        steps: out.steps,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The run of `purpose` for `specimen`.
///
/// # Panics
/// If there is no such run (a programming error of the figure code).
#[track_caller]
pub fn find<R: Borrow<Run>>(runs: &[R], purpose: Purpose, specimen: Specimen) -> &Run {
    runs.iter()
        .map(Borrow::borrow)
        .find(|r| r.purpose == purpose && r.specimen == specimen)
        .unwrap_or_else(|| panic!("no run {purpose:?} for {}", specimen.name()))
}
