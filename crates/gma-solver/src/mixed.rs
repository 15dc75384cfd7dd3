//! The general mixed-control material point: stages that prescribe one of each pair
//! `(G11 | S11)`, `(G22 | S22)`, `(G12 | S12)`, besides the piston-driven oedometric stages
//! of [`crate::MaterialPoint`], and a point that can start from saved per-direction states
//! (to replay a failed run).
//!
//! A [`PathStage`] moves every prescribed component linearly from its value at the start of
//! the stage to its target, in a path parameter `t ∈ [0, 1]`. The strain components whose
//! stress is prescribed are unknown; each step finds them by Newton's method on the stress
//! residual with the consistent tangent of the homogenised law
//! ([`MixedPoint::stress_tangent`], built from [`ConsistentTangent`]). The iteration is
//! safeguarded three ways, so that a spurious root is never accepted: a backtracking line
//! search on the residual norm, a check that every iterate is a deformation
//! (`I + 2G` positive definite, so `G22 ≥ ½` is never reached), and a bound on the strain
//! increment of a step (`max_step`): a step whose solution moved further is cut in half and
//! retried, a bounded number of times.
//!
//! # Step control of a path stage
//!
//! The *nominal* step is `1 / ⌈span / max_step⌉` of the stage, where `span` is the largest
//! change of a strain-controlled component; when every loaded component is
//! stress-controlled it is the whole stage. Each step starts from the smaller of the nominal
//! step and twice the last accepted one; the predictor (the last converged tangent) shrinks
//! it so that its predicted strain increment is `0.9 max_step` (a resize, not a cut); a step
//! whose Newton iteration fails is halved, at most `max_cuts` times
//! ([`MixedError::NotConverged`] after that, with the last attempt's residual).
//!
//! A converged step is accepted only if it makes progress: it moves `t` by at least
//! `0.5^max_cuts` of the nominal step, or some strain component by at least `0.5^max_cuts`
//! of `max_step` (steps cut short by the end of the stage or by a snapshot are exempt); and
//! the stage's strain travel, the sum over its steps of the largest component increment,
//! stays within [`MAX_STAGE_TRAVEL`]. Otherwise the stage ends with
//! [`MixedError::Stalled`]. So a stage takes at most
//! `2^max_cuts / nominal + 2^max_cuts · MAX_STAGE_TRAVEL / max_step + snapshots + 1` steps,
//! however its steps shrink, while a stress-controlled stage from the unloaded state, whose
//! first steps are a few 1e-5 of the stage but each moves the strain by `0.9 max_step`,
//! takes them as full steps. (A floor on `t` alone, `nominal · 0.5^max_cuts`, refused
//! those: with the whole stage as the nominal step no step could be shorter than 2.4e-4 of
//! it at the default 12 cuts.)
//!
//! An [`MixedStage::Oedometric`] stage runs the piston exactly as [`crate::MaterialPoint`]
//! does (the same steps, the same exact stops), so that a run resumed from saved states with
//! [`MixedPoint::from_states`] continues the run it was saved from.
//!
//! The linear systems are at most 3×3 and solved on the stack; a test checks the solver
//! against faer.

use gma_homogenizer::{
    Homogenized, Material, MaterialError, Reduction, States, StatesRef, Tangent3,
};
use gma_kinematics::Sym2;

use crate::control::{self, Condition, Driven, Failed, MAX_STRAIN_COMPONENT, Path, PathError};
use crate::point::MIN_MAX_STEP;
use crate::{Geometry, History, HistoryPoint, MaterialPoint, SolverError, Stage, StageQuantity};

/// How one component pair is controlled over a [`PathStage`]: its value at the end of the
/// stage (the path is linear from the stage's starting value).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// The Green–St-Venant strain component reaches this value.
    Strain(f64),
    /// The second Piola–Kirchhoff stress component reaches this value (N/m).
    Stress(f64),
}

/// A stage that drives `(G11|S11, G22|S22, G12|S12)` linearly to their targets.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathStage {
    /// The controls of the components `11`, `22`, `12`, in that order.
    pub controls: [Control; 3],
    /// The largest increment of any strain component per step.
    pub max_step: f64,
    /// Fractions of the stage (in `(0, 1]`) at which per-direction snapshots are taken.
    pub snapshots: Vec<f64>,
}

/// One stage of a mixed program.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MixedStage {
    /// A piston-driven stage (needs `G11 = G12 = 0` at its start).
    Oedometric(Stage),
    /// A mixed strain/stress path.
    Path(PathStage),
}

/// Errors of a mixed run that the oedometric driver does not have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MixedError {
    /// The errors shared with [`crate::MaterialPoint`].
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// The control of a path stage failed: a step that did not converge, a stage that
    /// stalled.
    #[error(transparent)]
    Path(#[from] PathError),
}

/// A material point under general mixed strain/stress control.
#[derive(Debug)]
pub struct MixedPoint<'a> {
    /// The converged state, the oedometric stages and the bookkeeping are the material
    /// point's; this type adds the stages under mixed control.
    core: MaterialPoint<'a>,
}

impl<'a> MixedPoint<'a> {
    /// A virgin material point.
    ///
    /// # Errors
    /// [`SolverError::InvalidGeometry`] for a bad geometry.
    pub fn new(material: &'a dyn Material, geometry: Geometry) -> Result<Self, SolverError> {
        Ok(Self { core: MaterialPoint::new(material, geometry)? })
    }

    /// A point resuming from converged per-direction `states`; see
    /// [`MaterialPoint::from_states`].
    ///
    /// # Errors
    /// As [`MaterialPoint::from_states`].
    pub fn from_states(
        material: &'a dyn Material,
        geometry: Geometry,
        states: impl Into<States>,
        point: HistoryPoint,
        peak_sigma22_mpa: f64,
    ) -> Result<Self, SolverError> {
        let core = MaterialPoint::from_states(material, geometry, states, point, peak_sigma22_mpa)?;
        Ok(Self { core })
    }

    /// The same point with another bound on step halvings.
    pub fn with_max_cuts(mut self, max_cuts: usize) -> Self {
        self.core = self.core.with_max_cuts(max_cuts);
        self
    }

    /// The last converged point.
    pub fn point(&self) -> &HistoryPoint {
        self.core.point()
    }

    /// The converged state of every computed direction.
    pub fn states(&self) -> StatesRef<'_> {
        self.core.states()
    }

    /// The largest `|σ22|` (MPa) so far.
    pub fn peak_sigma22_mpa(&self) -> f64 {
        self.core.peak_sigma22_mpa()
    }

    /// Converged steps taken so far.
    pub fn steps(&self) -> usize {
        self.core.steps()
    }

    /// Runs `stages` from the current state.
    ///
    /// # Errors
    /// See [`MixedError`].
    pub fn run(&mut self, stages: &[MixedStage]) -> Result<History, MixedError> {
        self.run_observed(stages, 0, None, &mut |_| {})
    }

    /// Runs `stages`, numbering them from `first_stage`; `stage_start` is the point at which
    /// the first of them began, when it is resumed in the middle (an unloading to a fraction
    /// of its starting stress needs it). `observer` is called after every converged step.
    ///
    /// # Errors
    /// See [`MixedError`].
    pub fn run_observed(
        &mut self,
        stages: &[MixedStage],
        first_stage: usize,
        stage_start: Option<HistoryPoint>,
        observer: &mut dyn FnMut(&HistoryPoint),
    ) -> Result<History, MixedError> {
        let mut history = History::starting_at(self.core.point);
        for (i, stage) in stages.iter().enumerate() {
            let k = first_stage + i;
            let start =
                if i == 0 { stage_start.unwrap_or(self.core.point) } else { self.core.point };
            match stage {
                MixedStage::Oedometric(s) => {
                    self.core.run_stage(k, s, start.stress.yy, &mut history, observer)?
                }
                MixedStage::Path(s) => self.run_path(k, s, &mut history, observer)?,
            }
            self.core.end_stage(&mut history);
        }
        Ok(history)
    }

    /// The consistent tangent `dS/dG` of the material at strain `g`, for the update from
    /// the converged states that produced the current trial states.
    fn tangent_at(&self, g: &Sym2) -> Tangent3 {
        self.core.states.tangent(self.core.material, g)
    }

    /// The history point of a general strain: `det F = √det(I + 2G)` and the piston
    /// displacement `ū = S(√(1 + 2G22) − 1)` of the vertical stretch.
    fn general_point(&self, stage: usize, strain: &Sym2, h: &Homogenized) -> HistoryPoint {
        let (c11, c22, c12) = (1.0 + 2.0 * strain.xx, 1.0 + 2.0 * strain.yy, 2.0 * strain.xy);
        let jacobian = (c11 * c22 - c12 * c12).sqrt();
        let ubar = self.core.geometry.side * (c22.sqrt() - 1.0);
        self.core.point_at(stage, strain, ubar, jacobian, h)
    }

    // ----- Mixed path stages ---------------------------------------------------------------

    fn validate_path(&self, k: usize, stage: &PathStage) -> Result<(), SolverError> {
        let invalid = |quantity: StageQuantity, value: f64, expected: &'static str| {
            Err(SolverError::InvalidStage { stage: k, quantity, value, expected })
        };
        if !(stage.max_step.is_finite() && stage.max_step >= MIN_MAX_STEP) {
            return invalid(
                StageQuantity::MaxStep,
                stage.max_step,
                "a strain increment >= 1.5e-8 (MIN_MAX_STEP: at most 1e8 steps per stage)",
            );
        }
        for (i, c) in stage.controls.iter().enumerate() {
            match *c {
                Control::Strain(v) if !(v.is_finite() && v.abs() <= MAX_STRAIN_COMPONENT) => {
                    return invalid(
                        StageQuantity::StrainControl(i),
                        v,
                        "a strain with |G| <= 1 (MAX_STRAIN_COMPONENT)",
                    );
                }
                Control::Stress(v) if !v.is_finite() => {
                    return invalid(StageQuantity::StressControl(i), v, "a finite stress in N/m");
                }
                _ => {}
            }
        }
        if let Control::Strain(g22) = stage.controls[1] {
            if g22 <= -0.5 {
                return invalid(
                    StageQuantity::StrainControl(1),
                    g22,
                    "G22 > -0.5 (a vertical strain G < 0.5)",
                );
            }
        }
        if let Control::Strain(g11) = stage.controls[0] {
            if g11 <= -0.5 {
                return invalid(StageQuantity::StrainControl(0), g11, "G11 > -0.5 (det F > 0)");
            }
        }
        if self.core.material.grid().reduction() == Reduction::Quadrant
            && stage.controls[2] != Control::Strain(0.0)
        {
            let (quantity, value) = match stage.controls[2] {
                Control::Strain(v) => (StageQuantity::StrainControl(2), v),
                Control::Stress(v) => (StageQuantity::StressControl(2), v),
            };
            return invalid(
                quantity,
                value,
                "G12 = 0 on a quadrant-reduced grid (use an antipodal grid for shear)",
            );
        }
        for (i, &s) in stage.snapshots.iter().enumerate() {
            if !(s > 0.0 && s <= 1.0) {
                return invalid(StageQuantity::Snapshot(i), s, "fractions of the stage in (0, 1]");
            }
        }
        Ok(())
    }

    fn run_path(
        &mut self,
        k: usize,
        stage: &PathStage,
        history: &mut History,
        observer: &mut dyn FnMut(&HistoryPoint),
    ) -> Result<(), MixedError> {
        self.validate_path(k, stage)?;
        let conditions: Vec<Condition> = stage
            .controls
            .iter()
            .enumerate()
            .map(|(i, c)| match *c {
                Control::Strain(v) => Condition::strain(i, v),
                Control::Stress(v) => Condition::stress(i, v),
            })
            .collect();
        let mut snapshots: Vec<f64> = stage.snapshots.clone();
        snapshots.sort_by(f64::total_cmp);
        snapshots.dedup();
        let path = Path {
            conditions: &conditions,
            max_step: stage.max_step,
            snapshots: &snapshots,
            stop: None,
        };
        let g_from = self.core.point.g;
        let mut driven = Plane { point: self, stage: k, history, observer };
        control::run_path(&mut driven, &path).map_err(|failure| {
            let step = self.core.steps + 1;
            match failure.sort(k, step, "N/m") {
                Failed::Path(e) => MixedError::Path(e),
                Failed::Law { source, g, cuts, .. } => {
                    MixedError::Solver(SolverError::StepFailed {
                        stage: k,
                        step,
                        g_from,
                        g_to: -g.yy,
                        cuts,
                        source,
                    })
                }
                Failed::Kinematics(source) => {
                    MixedError::Solver(SolverError::Kinematics { stage: k, source })
                }
                Failed::StopNotReached => unreachable!("plane path stages have no stop"),
            }
        })
    }
}

/// The plane point as the path control drives it, with the stage and the record it writes.
struct Plane<'p, 'a> {
    point: &'p mut MixedPoint<'a>,
    stage: usize,
    history: &'p mut History,
    observer: &'p mut dyn FnMut(&HistoryPoint),
}

impl Driven for Plane<'_, '_> {
    type T = Sym2;

    fn strain(&self) -> Sym2 {
        self.point.core.point.strain
    }

    fn stress(&self) -> Sym2 {
        self.point.core.point.stress
    }

    fn trial(&mut self, g: &Sym2) -> Result<Homogenized, MaterialError> {
        self.point.core.trial_strain(g)
    }

    fn tangent(&self, g: &Sym2) -> Tangent3 {
        self.point.tangent_at(g)
    }

    fn max_cuts(&self) -> usize {
        self.point.core.max_cuts
    }

    fn commit(&mut self, g: &Sym2, h: &Homogenized) {
        let p = self.point.general_point(self.stage, g, h);
        self.point.core.commit(p, self.history);
        (self.observer)(&p);
    }

    fn snapshot(&mut self) {
        self.point.core.snapshot(self.stage, self.history);
    }
}

// Matrix entries are compared by row and column index.
#[allow(clippy::needless_range_loop)]
#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Program, Stop};
    use gma_homogenizer::{Homogenizer, LawMaterial, OrientationGrid};
    use gma_kinematics::solve_small;
    use gma_law::{EffectSet, Elastic, Full, GmaLaw, Specimen};

    type Linear = EffectSet<false, false, false, false, false>;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
    }

    #[test]
    fn small_solver_agrees_with_faer() {
        // Seeded pseudo-random, diagonally unbiased 3×3 systems of every size 1..=3.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for case in 0..200 {
            let n = 1 + case % 3;
            let mut a = [[0.0; 3]; 3];
            let mut b = [0.0; 3];
            for i in 0..n {
                for j in 0..n {
                    a[i][j] = next() * 1e8;
                }
                b[i] = next() * 1e6;
            }
            let x = solve_small(n, a, b).expect("a random matrix is regular");
            let m = faer::Mat::from_fn(n, n, |i, j| a[i][j]);
            let rhs = faer::Mat::from_fn(n, 1, |i, _| b[i]);
            use faer::linalg::solvers::{DenseSolveCore, Solve};
            let lu = m.partial_piv_lu();
            let reference = lu.solve(&rhs);
            // Two backward-stable solvers agree to the condition number times round-off.
            let cond = m.norm_l2() * lu.inverse().norm_l2();
            for i in 0..n {
                let scale = (0..n).map(|i| reference[(i, 0)].abs()).fold(0.0, f64::max);
                assert!(
                    (x[i] - reference[(i, 0)]).abs() <= 1e-14 * cond * scale,
                    "case {case}: {x:?} vs faer {:?}",
                    reference[(i, 0)]
                );
            }
        }
    }

    fn linear_point(law: &GmaLaw<Linear>, grid: &OrientationGrid) -> MixedPoint<'static> {
        // The material is leaked so that the point can be returned; tests only.
        let material: &'static LawMaterial<GmaLaw<Linear>> =
            Box::leak(Box::new(LawMaterial::new(law.clone(), grid.clone())));
        MixedPoint::new(material, Geometry::paper(law.params())).unwrap()
    }

    #[test]
    fn linear_springs_follow_the_closed_form_under_mixed_control() {
        // Linear springs, periodic trapezoid exact for these trigonometric moments:
        // S11 = πL²[(3k/4 + k_τ) G11 + (k/4 − k_τ) G22], S12 = πL²(k/2 + 2k_τ) G12.
        let p = Specimen::Toyoura.params();
        let law = GmaLaw::<Linear>::new(p).unwrap();
        let pi_l2 = std::f64::consts::PI * p.l * p.l;
        let (k, kt) = (p.k_c, p.k_tau);

        // Lateral stress free, vertical strain driven.
        let grid = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
        let mut point = linear_point(&law, &grid);
        let stage = PathStage {
            controls: [Control::Stress(0.0), Control::Strain(-0.01), Control::Strain(0.0)],
            max_step: 1e-3,
            snapshots: vec![0.5],
        };
        let h = point.run(&[MixedStage::Path(stage)]).unwrap();
        let end = h.points.last().unwrap();
        let expected = -(k / 4.0 - kt) / (3.0 * k / 4.0 + kt) * -0.01;
        assert!(rel(end.strain.xx, expected) < 1e-9, "G11 {} vs {expected}", end.strain.xx);
        assert_eq!(end.strain.yy, -0.01);
        assert_eq!(h.snapshots.len(), 1);

        // Isotropic compression by stress: G11 = G22 = −p/(πL² k).
        let mut point = linear_point(&law, &grid);
        let s = -2.0e3;
        let stage = PathStage {
            controls: [Control::Stress(s), Control::Stress(s), Control::Strain(0.0)],
            max_step: 1e-3,
            snapshots: vec![],
        };
        let h = point.run(&[MixedStage::Path(stage)]).unwrap();
        let end = h.points.last().unwrap();
        let g_iso = s / (pi_l2 * k);
        assert!(rel(end.strain.xx, g_iso) < 1e-9 && rel(end.strain.yy, g_iso) < 1e-9);
        // The strain bound of max_step holds step by step.
        assert!(h.points.windows(2).all(|w| (w[1].strain.xx - w[0].strain.xx).abs() <= 1e-3));

        // Simple shear by stress on an antipodal grid.
        let grid = OrientationGrid::new(72, Reduction::Antipodal).unwrap();
        let mut point = linear_point(&law, &grid);
        let stage = PathStage {
            controls: [Control::Strain(0.0), Control::Strain(0.0), Control::Stress(500.0)],
            max_step: 1e-3,
            snapshots: vec![],
        };
        let end = *point.run(&[MixedStage::Path(stage)]).unwrap().points.last().unwrap();
        let expected = 500.0 / (pi_l2 * (k / 2.0 + 2.0 * kt));
        assert!(rel(end.strain.xy, expected) < 1e-9, "G12 {} vs {expected}", end.strain.xy);
    }

    #[test]
    fn quadrant_grids_refuse_shear() {
        let p = Specimen::Toyoura.params();
        let law = GmaLaw::<Linear>::new(p).unwrap();
        let grid = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
        let mut point = linear_point(&law, &grid);
        let stage = PathStage {
            controls: [Control::Strain(0.0), Control::Strain(0.0), Control::Stress(1.0)],
            max_step: 1e-3,
            snapshots: vec![],
        };
        match point.run(&[MixedStage::Path(stage)]) {
            Err(MixedError::Solver(SolverError::InvalidStage {
                quantity: StageQuantity::StressControl(2),
                ..
            })) => {}
            other => panic!("expected a refusal naming g12, got {other:?}"),
        }
    }

    #[test]
    fn nonlinear_elastic_stress_control_recovers_the_oedometric_strain() {
        // The nonlinear elastic law is path independent, so prescribing the lateral stress the
        // oedometer produced at G = 0.03 must bring G11 back to zero.
        let p = Specimen::Toyoura.params();
        let law = GmaLaw::<Elastic>::new(p).unwrap();
        let grid = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
        let hom = Homogenizer::new(&law, &grid);
        let mut oed = MaterialPoint::new(&hom, Geometry::paper(&p)).unwrap();
        let h = oed.run(&Program::new([Stage::load(Stop::Strain(0.03), 1e-3)])).unwrap();
        let s11 = h.points.last().unwrap().stress.xx;
        let mut point = MixedPoint::new(&hom, Geometry::paper(&p)).unwrap();
        let stage = PathStage {
            controls: [Control::Stress(s11), Control::Strain(-0.03), Control::Strain(0.0)],
            max_step: 1e-3,
            snapshots: vec![],
        };
        let end = *point.run(&[MixedStage::Path(stage)]).unwrap().points.last().unwrap();
        assert!(end.strain.xx.abs() < 1e-10, "G11 = {:e}", end.strain.xx);
        assert!(rel(end.stress.yy, h.points.last().unwrap().stress.yy) < 1e-8);
    }

    #[test]
    fn oedometric_stages_and_resuming_reproduce_the_material_point() {
        let p = Specimen::Toyoura.params();
        let law = GmaLaw::<Full>::new(p).unwrap();
        let grid = OrientationGrid::new(36, Reduction::Quadrant).unwrap();
        let hom = Homogenizer::new(&law, &grid);
        let stages = [
            Stage::load(Stop::Sigma22Mpa(10.0), 2e-3),
            Stage::unload(Stop::StartFraction(0.05), 2e-3).with_snapshots([0.02]),
            Stage::load(Stop::Strain(0.06), 2e-3),
        ];
        let mut reference = MaterialPoint::new(&hom, Geometry::paper(&p)).unwrap();
        let expected = reference.run(&Program::new(stages.clone())).unwrap();
        let mixed: Vec<MixedStage> = stages.iter().cloned().map(MixedStage::Oedometric).collect();
        let mut point = MixedPoint::new(&hom, Geometry::paper(&p)).unwrap();
        let got = point.run(&mixed).unwrap();
        assert_eq!(got.points, expected.points, "the same steps, the same bits");
        assert_eq!(got.stage_ends, expected.stage_ends);
        assert_eq!(got.snapshots.len(), expected.snapshots.len());

        // Resume in the middle of the unloading from the states saved there.
        let cut = expected.stage_ends[0] + 3;
        let mut first = MaterialPoint::new(&hom, Geometry::paper(&p)).unwrap();
        let mut partial = Program::new(stages[..1].iter().cloned());
        let mut s = stages[1].clone();
        s.until = Stop::Strain(expected.points[cut].g);
        s.snapshots.clear();
        partial.stages.push(s);
        first.run(&partial).unwrap();
        let saved = first.states().to_states();
        let peak = expected.points[..=cut].iter().map(|q| q.sigma22_mpa.abs()).fold(0.0, f64::max);
        let mut resumed =
            MixedPoint::from_states(&hom, Geometry::paper(&p), saved, *first.point(), peak)
                .unwrap();
        let start = expected.points[expected.stage_ends[0]];
        let rest = resumed.run_observed(&mixed[1..], 1, Some(start), &mut |_| {}).unwrap();
        let last = rest.points.last().unwrap();
        let want = expected.points.last().unwrap();
        assert!(
            rel(last.stress.yy, want.stress.yy) < 1e-12,
            "{} vs {}",
            last.stress.yy,
            want.stress.yy
        );
        assert_eq!(last.g, want.g);
    }
}
