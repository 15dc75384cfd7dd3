//! The gma project runner: `cargo xtask <command>` (an alias for a release build of this
//! binary, see `.cargo/config.toml`).

use clap::{Parser, Subcommand};

mod paper;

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
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::ReproducePaper(args) => paper::run(&args),
    }
}
