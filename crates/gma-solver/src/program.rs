//! Loading programs: stages that drive the piston monotonically until a stop condition
//! (`docs/model.md` §7).

use serde::{Deserialize, Serialize};

/// Which way a stage drives the piston.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageKind {
    /// Compress: the vertical strain `G` increases.
    Load,
    /// Release: `G` decreases.
    Unload,
}

impl StageKind {
    /// `+1` for loading, `−1` for unloading: the sign of `dG` along the stage.
    pub fn sign(self) -> f64 {
        match self {
            StageKind::Load => 1.0,
            StageKind::Unload => -1.0,
        }
    }
}

/// Where a stage ends. Every stop is met exactly: strain stops by landing the last step on
/// the target, stress stops by root-finding on the displacement within the step that crosses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// The vertical strain `G` reaches this value.
    Strain(f64),
    /// The vertical stress `σ22` (MPa, compression positive) reaches this value.
    Sigma22Mpa(f64),
    /// Unloading until `S22 = 0` exactly.
    S22Zero,
    /// Unloading until `S22` is this fraction of its value at the start of the stage.
    StartFraction(f64),
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Strain(g) => write!(f, "G = {g}"),
            Stop::Sigma22Mpa(s) => write!(f, "sigma22 = {s} MPa"),
            Stop::S22Zero => write!(f, "S22 = 0"),
            Stop::StartFraction(x) => write!(f, "S22 = {x} x (S22 at stage start)"),
        }
    }
}

/// One stage of a program.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stage {
    /// Loading or unloading.
    pub kind: StageKind,
    /// The stop condition.
    pub until: Stop,
    /// The largest increment of the vertical strain `G` per step.
    pub max_step: f64,
    /// Vertical strains at which per-direction snapshots are taken (steps land on them).
    #[serde(default)]
    pub snapshots: Vec<f64>,
}

impl Stage {
    /// A loading stage with steps of at most `max_step` in `G`.
    pub fn load(until: Stop, max_step: f64) -> Self {
        Self { kind: StageKind::Load, until, max_step, snapshots: Vec::new() }
    }

    /// An unloading stage with steps of at most `max_step` in `G`.
    pub fn unload(until: Stop, max_step: f64) -> Self {
        Self { kind: StageKind::Unload, until, max_step, snapshots: Vec::new() }
    }

    /// The same stage with snapshots at these vertical strains.
    pub fn with_snapshots(mut self, strains: impl IntoIterator<Item = f64>) -> Self {
        self.snapshots = strains.into_iter().collect();
        self
    }
}

/// A loading program: stages run in order from the virgin state.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Program {
    /// The stages.
    pub stages: Vec<Stage>,
}

impl Program {
    /// A program of these stages.
    pub fn new(stages: impl IntoIterator<Item = Stage>) -> Self {
        Self { stages: stages.into_iter().collect() }
    }
}
