//! What a run records: one point per converged step, and per-direction snapshots on request.

use gma_homogenizer::DirectionField;
use gma_homogenizer::States;
use gma_kinematics::{Sym2, UnitDirection};
use gma_law::PairState;
use serde::{Deserialize, Serialize};

/// The material point after one converged step (`docs/model.md` §6 for the derived quantities).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryPoint {
    /// Index of the stage this step belongs to (the initial point has stage 0).
    pub stage: usize,
    /// Piston displacement `ū` (m, negative in compression).
    pub ubar: f64,
    /// Vertical strain `G = −G22` (positive in compression).
    pub g: f64,
    /// Green–St-Venant strain tensor.
    pub strain: Sym2,
    /// Plane second Piola–Kirchhoff stress `S` (N/m, compression negative).
    pub stress: Sym2,
    /// Lateral stress `σ11 = −S11/t` (MPa, compression positive).
    pub sigma11_mpa: f64,
    /// Vertical stress `σ22 = −S22/t` (MPa, compression positive).
    pub sigma22_mpa: f64,
    /// `K0 = σ11/σ22`, absent where `σ22 = 0`.
    pub k0: Option<f64>,
    /// Void ratio `e = (1 + e₀) det F − 1`.
    pub void_ratio: f64,
    /// Volumetric strain `G_V = G11 + G22` (negative in compression).
    pub g_v: f64,
    /// Elastic energy density (J/m²).
    pub elastic_energy: f64,
    /// Energy density stored in the internal variables besides the elastic energy, the
    /// hardening part of the plastic potential (J/m²; docs/model.md §3).
    pub hardening_energy: f64,
    /// Energy dissipated so far, the sum over steps and directions of the conjugate forces
    /// times the increments of the internal variables (J/m²; never negative, never
    /// decreasing; docs/model.md §3).
    pub dissipated: f64,
    /// Work done on the material since the start, `∫ S : dG` by the trapezoid rule (J/m²).
    pub work: f64,
}

impl HistoryPoint {
    /// The unstrained, unstressed point a virgin run starts from, at void ratio `e0`.
    pub fn initial(initial_void_ratio: f64) -> Self {
        Self {
            stage: 0,
            ubar: 0.0,
            g: 0.0,
            strain: Sym2::ZERO,
            stress: Sym2::ZERO,
            sigma11_mpa: 0.0,
            sigma22_mpa: 0.0,
            k0: None,
            void_ratio: initial_void_ratio,
            g_v: 0.0,
            elastic_energy: 0.0,
            hardening_energy: 0.0,
            dissipated: 0.0,
            work: 0.0,
        }
    }

    /// Energy dissipated so far (J/m²): the field [`HistoryPoint::dissipated`].
    pub fn dissipated(&self) -> f64 {
        self.dissipated
    }

    /// The formulation's energy defect (J/m²): work − elastic energy − hardening energy −
    /// dissipated energy. Zero for a stress that is the derivative of the stored energy; the
    /// paper's frozen-coefficient stress (Eqn. 47) is not, and the backward-Euler dissipation
    /// is first order in the step, so this is what the bookkeeping does not close
    /// (docs/model.md §3, §6).
    pub fn energy_defect(&self) -> f64 {
        self.work - self.elastic_energy - self.hardening_energy - self.dissipated
    }
}

/// Per-direction fields of one converged state (`D` the direction type: the plane's by
/// default, [`gma_kinematics::UnitVector`] in space).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot<D = UnitDirection> {
    /// The stage it was taken in.
    pub stage: usize,
    /// The strain it was taken at: the vertical strain `G = −G22` in the plane, the axial
    /// strain `−G11` in space (compression positive).
    pub g: f64,
    /// One entry per computed node of the grid.
    pub fields: Vec<DirectionField<PairState, D>>,
}

/// The record of a run (`P` the point type: [`HistoryPoint`] in the plane by default,
/// [`crate::SolidHistoryPoint`] in space).
#[derive(Debug, Clone, PartialEq)]
pub struct History<P = HistoryPoint, D = UnitDirection> {
    /// The initial point followed by one point per converged step.
    pub points: Vec<P>,
    /// For each stage, the index into `points` of its last point.
    pub stage_ends: Vec<usize>,
    /// Snapshots in the order they were taken.
    pub snapshots: Vec<Snapshot<D>>,
    /// For each stage, the converged state of every computed direction at its end.
    pub stage_states: Vec<States>,
}

impl<P, D> History<P, D> {
    /// A history that starts at `point`, with no stage run yet.
    pub fn starting_at(point: P) -> Self {
        Self {
            points: vec![point],
            stage_ends: Vec::new(),
            snapshots: Vec::new(),
            stage_states: Vec::new(),
        }
    }

    /// The points of stage `k` (its first point is the end of the previous stage).
    ///
    /// # Panics
    /// If `k` is not a stage of the run.
    #[track_caller]
    pub fn stage(&self, k: usize) -> &[P] {
        let start = if k == 0 { 0 } else { self.stage_ends[k - 1] };
        &self.points[start..=self.stage_ends[k]]
    }

    /// The last point of stage `k`.
    ///
    /// # Panics
    /// If `k` is not a stage of the run.
    #[track_caller]
    pub fn stage_end(&self, k: usize) -> &P {
        &self.points[self.stage_ends[k]]
    }
}

impl History {
    /// `∮ S22 dG22` over stages `from..=to` by the trapezoid rule (J/m²): the work of the
    /// vertical stress, positive for a dissipating load–unload cycle.
    pub fn vertical_work(&self, from: usize, to: usize) -> f64 {
        let start = if from == 0 { 0 } else { self.stage_ends[from - 1] };
        self.points[start..=self.stage_ends[to]]
            .windows(2)
            .map(|w| 0.5 * (w[0].stress.yy + w[1].stress.yy) * (w[1].strain.yy - w[0].strain.yy))
            .sum()
    }
}
