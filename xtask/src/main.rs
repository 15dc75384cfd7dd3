//! The gma project runner: `cargo xtask <command>` (an alias for a release build of this
//! binary, see `.cargo/config.toml`).

use clap::{Parser, Subcommand};

mod accuracy;
mod accuracy3d;
mod calibration;
mod paper;
mod test;
mod triaxial;

/// Project automation for gma.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Regenerate the figure datasets of the paper.
    ReproducePaper(paper::Args),
    /// Measure what accuracy costs in time (N_theta and step) and write docs/accuracy.md.
    Accuracy(accuracy::Args),
    /// Measure what the rule over the sphere costs and buys in 3D and write
    /// docs/accuracy-3d.md.
    #[command(name = "accuracy-3d")]
    Accuracy3d(accuracy3d::Args),
    /// Calibrate the model on the five KFS oedometer tests and write docs/calibration.md.
    Calibration(calibration::Args),
    /// Calibrate the model in space on the KFS triaxial and oedometer tests, beside
    /// hypoplasticity, and write docs/triaxial.md.
    Triaxial(triaxial::Args),
    /// Run the whole test suite: cargo test, then the Python package in target/venv.
    Test(test::Args),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::ReproducePaper(args) => paper::run(&args),
        Command::Accuracy(args) => accuracy::run_study(&args),
        Command::Accuracy3d(args) => accuracy3d::run_study(&args),
        Command::Calibration(args) => calibration::run(&args),
        Command::Triaxial(args) => triaxial::run(&args),
        Command::Test(args) => test::run(&args),
    }
}
