//! `cargo xtask test`: the whole test suite, Rust and Python, as the README's test command and
//! CI run it. Rust first (`cargo test --workspace --release`), then the Python package in its
//! own virtual environment (`target/venv`, made with `python3 -m venv` if missing, never the
//! system Python): `pip install ./python[test]`, `ruff format --check` and `ruff check` on
//! `python/`, and pytest on `python/tests`. Every step's own output (cargo's and pytest's
//! summary lines among it) goes to the terminal; the first failing step fails the command.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};

/// Options of `cargo xtask test`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Only the Python steps (venv, install, ruff, pytest).
    #[arg(long, conflicts_with = "rust_only")]
    python_only: bool,
    /// Only `cargo test --workspace --release`.
    #[arg(long)]
    rust_only: bool,
    /// The interpreter that makes the virtual environment [default: $PYTHON or python3].
    #[arg(long)]
    python: Option<String>,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask sits in the workspace").to_owned()
}

/// Runs one step, echoing it; an error names the step and its exit status.
fn step(name: &str, cmd: &mut Command) -> Result<()> {
    println!("== {name}: {cmd:?}");
    let start = Instant::now();
    let status = cmd.status().with_context(|| format!("{name}: cannot start {cmd:?}"))?;
    println!("== {name}: {status} in {:.1} s", start.elapsed().as_secs_f64());
    if !status.success() {
        bail!("{name} failed ({status})");
    }
    Ok(())
}

/// Runs the suite.
pub fn run(args: &Args) -> Result<()> {
    let root = root();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    if !args.python_only {
        step(
            "rust tests",
            Command::new(&cargo).args(["test", "--workspace", "--release"]).current_dir(&root),
        )?;
    }
    if args.rust_only {
        return Ok(());
    }
    let venv = root.join("target").join("venv");
    let bin = venv.join("bin");
    let python = bin.join("python");
    if !python.is_file() {
        let base = args
            .python
            .clone()
            .or_else(|| std::env::var("PYTHON").ok())
            .unwrap_or_else(|| "python3".to_owned());
        step("virtual environment", Command::new(base).arg("-m").arg("venv").arg(&venv))?;
    }
    step(
        "install ./python[test]",
        Command::new(&python)
            .args(["-m", "pip", "install", "--disable-pip-version-check", "--progress-bar", "off"])
            .arg("./python[test]")
            .current_dir(&root),
    )?;
    step(
        "ruff format --check",
        Command::new(bin.join("ruff")).args(["format", "--check", "python"]).current_dir(&root),
    )?;
    step(
        "ruff check",
        Command::new(bin.join("ruff")).args(["check", "python"]).current_dir(&root),
    )?;
    // The `gma` binary the CLI-equivalence test compares with and the UMAT library Kratos
    // loads (python/tests/test_kratos.py), built (or found current) by cargo: `cargo test`
    // builds the library only into target/release/deps.
    let gma = root.join("target").join("release").join("gma");
    let umat = root.join("target").join("release").join("libgma_umat.so");
    step(
        "build gma and libgma_umat",
        Command::new(&cargo)
            .args(["build", "--release", "-p", "gma-cli", "-p", "gma-umat"])
            .current_dir(&root),
    )?;
    step(
        "pytest",
        Command::new(&python)
            .args(["-m", "pytest", "python/tests", "-p", "no:cacheprovider"])
            .env("GMA_BIN", &gma)
            .env("GMA_UMAT_LIB", &umat)
            .current_dir(&root),
    )?;
    println!("== all tests passed");
    Ok(())
}
