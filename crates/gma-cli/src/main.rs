//! The `gma` command line: run, check and replay scene files, and list the material presets.
//!
//! Exit codes: 0 on success, 2 for bad input (a scene that cannot be read or is not
//! physical; the message names the key, the value and what was expected), 1 when the solver
//! fails (a reproducer is written) or the output cannot be written. A run writes into a
//! temporary directory next to `--out` and renames it into place only when everything is
//! written, so a directory at `--out` is always a complete result.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use gma_law::{Param, Params, Specimen};
use gma_scene::{RunError, RunOutput, SavedState, Scene, SceneError};
use gma_solver::HistoryPoint;

mod fit;
mod joint;
mod output;
mod solid;
mod umat;

const EXAMPLES: &str = "Examples:
  gma check fixtures/scenes/fig3-toyoura.toml
  gma run fixtures/scenes/fig3-toyoura.toml --out results/fig3-toyoura
  gma presets
  gma replay results/fig3-toyoura.failed/reproducer";

/// Simulate one-dimensional compression of granular materials (granular micromechanics).
#[derive(Debug, Parser)]
#[command(name = "gma", version, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scene and write the history CSV, polar snapshots, summary.json and figures.
    #[command(
        after_help = "Examples:\n  gma run fixtures/scenes/fig3-toyoura.toml --out results/fig3-toyoura\n  \
        gma run fixtures/scenes/fig3-toyoura.toml --set k_c=3.1e8 --set scale_with_k_c=true\n\n\
        Output: DIR/history.csv (units in the header), DIR/polar/*.csv, DIR/summary.json,\n\
        DIR/figures/*.{svg,png}. On a solver failure nothing is written to DIR; the reproducer\n\
        goes to DIR.failed/reproducer and the command that replays it is printed."
    )]
    Run {
        /// The scene file (TOML; see docs/scenes.md).
        scene: PathBuf,
        /// The output directory [default: results/<scene name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a key of the scene: KEY=VALUE, a [material] key (k_c=3.1e8,
        /// scale_with_k_c=true) or section.key (grid.n_theta=720); repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Validate a scene without running it.
    #[command(after_help = "Example:\n  gma check fixtures/scenes/fig11-two-cycles-s22-zero.toml")]
    Check {
        /// The scene file.
        scene: PathBuf,
        /// Override a key of the scene, as for `gma run`; repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Print the material presets with every parameter (SI units).
    #[command(
        after_help = "The presets are Table 1 at three values of k_c: k_t, k_tau, sigma_t, sigma_c,\n\
        sigma_tt, sigma_cc and sigma_tc are multiples of k_c and differ in the same ratio; l,\n\
        b_c, b_t, b_tau0, alpha, alpha1 and k_nn are shared (docs/scenes.md). A scene's\n\
        material.scale_with_k_c = true scales them with a given k_c.\n\n\
        Example:\n  gma presets\n  gma presets --json"
    )]
    Presets {
        /// Machine-readable JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Resume a failed run from its reproducer (the scene and the saved per-direction state).
    #[command(
        after_help = "Example:\n  gma replay results/fig3-toyoura.failed/reproducer --out results/replayed\n\n\
        Edit DIR/scene.toml first (e.g. raise solver.max_iterations) to try a fix; the grid\n\
        and the stages must stay as they were."
    )]
    Replay {
        /// The reproducer directory (holding scene.toml and state.json).
        dir: PathBuf,
        /// The output directory [default: DIR/replay].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Calibrate the model on a measured oedometer test, with uncertainty (docs/calibration.md).
    Fit(fit::Args),
    /// gma's UMAT for finite-element codes: print its PROPS and NSTATV (docs/umat.md).
    Umat(umat::Args),
}

/// An error with its exit code.
struct Failure {
    code: u8,
    error: anyhow::Error,
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Self {
        Self { code: 1, error }
    }
}

fn bad_input(e: SceneError, path: &Path) -> Failure {
    Failure { code: 2, error: anyhow::anyhow!("{}: {e}", path.display()) }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run { scene, out, sets } => cmd_run(&scene, out, &sets),
        Command::Check { scene, sets } => cmd_check(&scene, &sets),
        Command::Presets { json } => cmd_presets(json).map_err(Failure::from),
        Command::Replay { dir, out } => cmd_replay(&dir, out),
        Command::Fit(args) => fit::run(&args),
        Command::Umat(args) => umat::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}

/// Reads a scene with the `--set` overrides applied; the text returned is the scene that
/// runs (the file's own text without overrides, else the overridden TOML with a comment
/// saying so), for the reproducer.
fn read_scene(path: &Path, sets: &[String]) -> Result<(Scene, String), Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        bad_input(SceneError::Io { path: path.display().to_string(), message: e.to_string() }, path)
    })?;
    // A 3D grid's node file is relative to the scene file.
    let dir = path.parent().unwrap_or(Path::new("."));
    let text = if sets.is_empty() {
        text
    } else {
        // The file's own errors come first, then those of the overrides.
        Scene::from_toml_in(&text, dir).map_err(|e| bad_input(e, path))?;
        let set = gma_scene::apply_sets(&text, sets).map_err(|e| bad_input(e, path))?;
        let args: Vec<String> = sets.iter().map(|s| format!("--set {s}")).collect();
        format!("# {} with {}\n{set}", path.display(), args.join(" "))
    };
    let scene = Scene::from_toml_in(&text, dir).map_err(|e| bad_input(e, path))?;
    Ok((scene, text))
}

fn cmd_check(path: &Path, sets: &[String]) -> Result<(), Failure> {
    let (scene, _) = read_scene(path, sets)?;
    let report = scene.check_report().map_err(|e| bad_input(e, path))?;
    println!("{}: ok\n{report}", path.display());
    Ok(())
}

fn cmd_presets(json: bool) -> Result<()> {
    // Written with `writeln!`, so that a closed pipe (`gma presets | head`) ends the listing
    // quietly instead of panicking in `println!`.
    match write_presets(&mut std::io::stdout().lock(), json) {
        Err(e)
            if e.downcast_ref::<std::io::Error>().map(|e| e.kind())
                == Some(std::io::ErrorKind::BrokenPipe) =>
        {
            Ok(())
        }
        other => other,
    }
}

fn write_presets(out: &mut impl std::io::Write, json: bool) -> Result<()> {
    if json {
        let value: serde_json::Map<String, serde_json::Value> = Specimen::ALL
            .iter()
            .map(|s| {
                (s.name().to_owned(), serde_json::to_value(s.params()).expect("plain numbers"))
            })
            .collect();
        writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
        return Ok(());
    }
    let names: Vec<&str> = Specimen::ALL.iter().map(|s| s.name()).collect();
    writeln!(
        out,
        "{:<10} {:>14} {:>14} {:>14}  {:<6} across presets",
        "parameter", names[0], names[1], names[2], "unit"
    )?;
    let all: Vec<Params> = Specimen::ALL.iter().map(|s| s.params()).collect();
    for param in Param::ALL {
        let v: Vec<f64> = all.iter().map(|p| param.get(p)).collect();
        let how = if param.scales_with_k_c() { "scales with k_c" } else { "shared" };
        // Every digit Table 1 gives, without the round-off of the k_c multiples
        // (`--json` has the exact values).
        let r = |x: f64| gma_scene::readable(x);
        writeln!(
            out,
            "{:<10} {:>14} {:>14} {:>14}  {:<6} {how}",
            param.name(),
            r(v[0]),
            r(v[1]),
            r(v[2]),
            param.unit()
        )?;
    }
    let e0: Vec<f64> = all.iter().map(gma_solver::initial_void_ratio).collect();
    writeln!(
        out,
        "{:<10} {:>14.4} {:>14.4} {:>14.4}  1   (Eqns. 60-61)",
        "e0", e0[0], e0[1], e0[2]
    )?;
    Ok(())
}

/// A progress spinner on a terminal once a run has taken a second, nothing otherwise: short
/// runs and pipes stay quiet.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    shown: bool,
    start: Instant,
    steps: u64,
}

impl Progress {
    fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                None,
                indicatif::ProgressDrawTarget::hidden(),
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template("{spinner} {elapsed} {pos} steps  {msg}")
                    .expect("a valid template"),
            );
            bar
        });
        Self { bar, shown: false, start: Instant::now(), steps: 0 }
    }

    fn step(&mut self, p: &HistoryPoint) {
        self.tick(|| {
            format!("stage {}  G = {:.5}  sigma22 = {:.4} MPa", p.stage, p.g, p.sigma22_mpa)
        });
    }

    /// Counts a converged step; every 16th step shows `message()`.
    fn tick(&mut self, message: impl FnOnce() -> String) {
        self.steps += 1;
        if let Some(bar) = &self.bar {
            if !self.shown && self.start.elapsed().as_secs_f64() > 1.0 {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                self.shown = true;
            }
            bar.set_position(self.steps);
            if self.steps % 16 == 1 {
                bar.set_message(message());
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

fn default_out(scene: &Scene) -> PathBuf {
    Path::new("results").join(&scene.name)
}

fn cmd_run(path: &Path, out: Option<PathBuf>, sets: &[String]) -> Result<(), Failure> {
    let (scene, text) = read_scene(path, sets)?;
    let out = out.unwrap_or_else(|| default_out(&scene));
    if scene.dimension.number() == 3 {
        return run_in_space(&scene, path, &out);
    }
    let mut progress = Progress::new();
    let start = Instant::now();
    let result = gma_scene::run(&scene, &mut |p| progress.step(p));
    progress.finish();
    finish(&scene, &text, path, &out, result, start)
}

fn cmd_replay(dir: &Path, out: Option<PathBuf>) -> Result<(), Failure> {
    let scene_path = dir.join("scene.toml");
    let state_path = dir.join("state.json");
    let (scene, text) = read_scene(&scene_path, &[])?;
    let state_text = std::fs::read_to_string(&state_path).map_err(|e| {
        bad_input(
            SceneError::Io { path: state_path.display().to_string(), message: e.to_string() },
            &state_path,
        )
    })?;
    let state: SavedState = serde_json::from_str(&state_text).map_err(|e| {
        bad_input(
            SceneError::Invalid {
                key: "state".into(),
                value: state_path.display().to_string(),
                expected: format!("a state.json written by gma run ({e})"),
            },
            &state_path,
        )
    })?;
    let out = out.unwrap_or_else(|| dir.join("replay"));
    let mut progress = Progress::new();
    let start = Instant::now();
    let result = gma_scene::replay(&scene, &state, &mut |p| progress.step(p));
    progress.finish();
    finish(&scene, &text, &scene_path, &out, result, start)
}

/// `gma run` on a scene in space: the run, its files written as a whole, and the line that
/// reports it. A solver failure is reported with exit code 1 and no reproducer (replay is for
/// the plane).
fn run_in_space(scene: &Scene, path: &Path, out: &Path) -> Result<(), Failure> {
    let mut progress = Progress::new();
    let start = Instant::now();
    let result = gma_scene::run_space(scene, &mut |p| {
        progress.tick(|| {
            format!(
                "stage {}  eps1 = {:.5}  p = {:.4} kPa  q = {:.4} kPa",
                p.stage, p.eps1, p.p_kpa, p.q_kpa
            )
        })
    });
    progress.finish();
    let elapsed = start.elapsed().as_secs_f64();
    let run = match result {
        Ok(run) => run,
        Err(RunError::Input(e)) => return Err(bad_input(e, path)),
        Err(e) => {
            return Err(Failure {
                code: 1,
                error: anyhow::anyhow!("{}: the solver failed: {e}", path.display()),
            });
        }
    };
    publish(out, &|dir| solid::write_solid(dir, scene, &run, elapsed))
        .map_err(|e| e.context(format!("writing the results of {}", path.display())))?;
    report_ok(scene, out, run.steps, elapsed);
    Ok(())
}

/// Writes results into a temporary sibling of `out` with `write`, then moves them into place:
/// `out` appears only once it is complete, and replaces what was there.
fn publish(out: &Path, write: &dyn Fn(&Path) -> Result<()>) -> Result<()> {
    let temp = sibling(out, &format!(".partial-{}", std::process::id()));
    if let Err(e) = write(&temp) {
        let _ = std::fs::remove_dir_all(&temp);
        return Err(e);
    }
    replace_dir(&temp, out).map_err(|f| f.error)
}

/// Moves the finished results `temp` to `out`, replacing old results.
fn replace_dir(temp: &Path, out: &Path) -> Result<(), Failure> {
    if out.exists() {
        std::fs::remove_dir_all(out)
            .with_context(|| format!("replacing the old results in {}", out.display()))?;
    }
    std::fs::rename(temp, out)
        .with_context(|| format!("moving the results into {}", out.display()))?;
    Ok(())
}

/// The line a finished run prints: readable on a terminal, one JSON object otherwise.
fn report_ok(scene: &Scene, out: &Path, steps: usize, elapsed: f64) {
    if std::io::stdout().is_terminal() {
        println!("{}: {steps} steps in {elapsed:.2} s, results in {}", scene.name, out.display());
    } else {
        let line = serde_json::json!({
            "status": "ok",
            "scene": scene.name,
            "out": out.display().to_string(),
            "steps": steps,
            "seconds": elapsed,
        });
        println!("{line}");
    }
}

/// A sibling of `out` with a suffix (`results/x` → `results/x.failed`).
fn sibling(out: &Path, suffix: &str) -> PathBuf {
    let mut name = out.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| "out".into());
    name.push(suffix);
    out.with_file_name(name)
}

fn finish(
    scene: &Scene,
    text: &str,
    scene_path: &Path,
    out: &Path,
    result: Result<RunOutput, RunError>,
    start: Instant,
) -> Result<(), Failure> {
    let elapsed = start.elapsed().as_secs_f64();
    match result {
        Ok(run) => {
            let temp = sibling(out, &format!(".partial-{}", std::process::id()));
            let written = output::write_all(&temp, scene, &run, elapsed);
            if let Err(e) = written {
                let _ = std::fs::remove_dir_all(&temp);
                return Err(e
                    .context(format!("writing the results of {}", scene_path.display()))
                    .into());
            }
            replace_dir(&temp, out)?;
            report_ok(scene, out, run.steps, elapsed);
            Ok(())
        }
        Err(RunError::Input(e)) => Err(bad_input(e, scene_path)),
        Err(RunError::FailedInSpace { message }) => Err(Failure {
            code: 1,
            error: anyhow::anyhow!("{}: the solver failed: {message}", scene_path.display()),
        }),
        Err(RunError::Failed { message, state }) => {
            let failed = sibling(out, ".failed");
            let reproducer = failed.join("reproducer");
            write_reproducer(&failed, &reproducer, text, &state, &message)
                .with_context(|| format!("writing the reproducer to {}", reproducer.display()))?;
            Err(Failure {
                code: 1,
                error: anyhow::anyhow!(
                    "{}: the solver failed: {message}\nreproducer: {}\nreplay with: gma replay {}",
                    scene_path.display(),
                    reproducer.display(),
                    reproducer.display()
                ),
            })
        }
    }
}

fn write_reproducer(
    failed: &Path,
    reproducer: &Path,
    text: &str,
    state: &SavedState,
    message: &str,
) -> Result<()> {
    if failed.exists() {
        std::fs::remove_dir_all(failed)?;
    }
    std::fs::create_dir_all(reproducer)?;
    std::fs::write(reproducer.join("scene.toml"), text)?;
    std::fs::write(reproducer.join("state.json"), serde_json::to_string(state)?)?;
    std::fs::write(failed.join("error.txt"), format!("{message}\n"))?;
    Ok(())
}
