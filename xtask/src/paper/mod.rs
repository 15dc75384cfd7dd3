//! `cargo xtask reproduce-paper`: runs every protocol of `docs/model.md` §8 and writes the figure
//! datasets (CSV), drawings (SVG, PNG), `summary.json` and `REPORT.md`; `--check` compares the
//! numbers with the committed `fixtures/paper/summary.json`.

mod figures;
mod report;
mod runs;
mod summary;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};

/// Options of `reproduce-paper`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the figures, `summary.json` and `REPORT.md`.
    #[arg(long, default_value = "target/paper")]
    out: PathBuf,
    /// Regenerate into a temporary directory and compare `summary.json` with the committed
    /// `fixtures/paper/summary.json`; fail with a table of what drifted.
    #[arg(long)]
    check: bool,
    /// Overwrite `fixtures/paper/summary.json` with this run's numbers (on purpose only: say
    /// why in the commit).
    #[arg(long, conflicts_with = "check")]
    bless: bool,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let root = workspace_root();
    let out = if args.check {
        std::env::temp_dir().join(format!("gma-paper-check-{}", std::process::id()))
    } else if args.out.is_absolute() {
        args.out.clone()
    } else {
        root.join(&args.out)
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;

    let start = Instant::now();
    let all = runs::run_all(&root.join("fixtures/scenes"))?;
    let n_theta = all[0].grid.n_theta();
    if let Some(r) = all.iter().find(|r| r.grid.n_theta() != n_theta) {
        bail!(
            "the paper's scenes use one grid: found N_theta = {} and {n_theta}",
            r.grid.n_theta()
        );
    }
    let simulate_s = start.elapsed().as_secs_f64();
    let draw = Instant::now();
    let figures = figures::write_all(&out, &all)?;
    let draw_s = draw.elapsed().as_secs_f64();
    let total = start.elapsed().as_secs_f64();
    let summary = summary::summary(&all, n_theta, total);
    gma_report::write_json(out.join("summary.json"), &summary)?;
    report::write(&out, &all, &figures, simulate_s, draw_s)?;
    eprintln!(
        "{} figures in {}: simulations {:.2} s, drawing {:.2} s",
        figures.len(),
        out.display(),
        simulate_s,
        draw_s
    );

    let fixture = root.join("fixtures/paper/summary.json");
    if args.bless {
        gma_report::write_json(&fixture, &summary)?;
        eprintln!("wrote {}", fixture.display());
    }
    if args.check {
        let drift = summary::compare(&summary, &fixture)?;
        std::fs::remove_dir_all(&out).ok();
        if !drift.is_empty() {
            eprintln!("| key | committed | now | relative change |\n|---|---|---|---|");
            for line in &drift {
                eprintln!("{line}");
            }
            bail!(
                "{} numbers of summary.json drifted from {}; if the change is intended, run \
                 `cargo xtask reproduce-paper --bless` and say why in the commit",
                drift.len(),
                fixture.display()
            );
        }
        eprintln!("summary.json agrees with {}", fixture.display());
    }
    Ok(())
}
