//! The history-driven material point: runs a loading program through the homogenizer,
//! keeping the converged state of every direction between steps.

use gma_homogenizer::{Homogenized, Homogenizer, StepError};
use gma_kinematics::{Oedometer, OedometricState, Sym2};
use gma_law::PairLaw;

use crate::brent::brent;
use crate::{
    Geometry, History, HistoryPoint, Program, Snapshot, SolverError, Stage, StageKind, Stop,
};

/// Loading stages stop with an error if their condition is not met before this vertical
/// strain (`G < ½` for every deformation; `det F = √(1 − 2G)`).
pub const MAX_VERTICAL_STRAIN: f64 = 0.5 - 1e-9;
/// Unloading stages stop with an error if their condition is not met before this vertical
/// strain (an extension with `ū/S = √3 − 1`).
pub const MIN_VERTICAL_STRAIN: f64 = -1.0;
/// How many times a failing step is halved before the run gives up.
pub const DEFAULT_MAX_CUTS: usize = 12;
/// Stress stops are iterated down to this fraction of their scale (the target, or the
/// stress at the start of the unloading).
const STOP_TOL: f64 = 1e-12;
/// `K0` is not reported where `|σ22|` is below this fraction of the largest `|σ22|` so far:
/// there it is a ratio of round-off, not a material property.
const K0_FLOOR: f64 = 1e-9;

/// A material point under oedometric compression.
#[derive(Debug)]
pub struct MaterialPoint<'a, L: PairLaw> {
    pub(crate) homogenizer: Homogenizer<'a, L>,
    pub(crate) geometry: Geometry,
    oedometer: Oedometer,
    /// The converged state of every computed direction.
    pub(crate) states: Vec<L::State>,
    /// The buffer a trial step writes into; swapped with `states` on commit.
    pub(crate) trial: Vec<L::State>,
    /// The last converged point.
    pub(crate) point: HistoryPoint,
    peak_sigma22: f64,
    pub(crate) steps: usize,
    pub(crate) max_cuts: usize,
}

impl<'a, L: PairLaw> MaterialPoint<'a, L> {
    /// A virgin material point.
    ///
    /// # Errors
    /// [`SolverError::InvalidGeometry`] for a bad geometry.
    pub fn new(
        homogenizer: Homogenizer<'a, L>,
        geometry: Geometry,
    ) -> Result<Self, SolverError<L::Error>> {
        let states = homogenizer.virgin_states();
        let point = HistoryPoint {
            stage: 0,
            ubar: 0.0,
            g: 0.0,
            strain: Sym2::ZERO,
            stress: Sym2::ZERO,
            sigma11_mpa: 0.0,
            sigma22_mpa: 0.0,
            k0: None,
            void_ratio: geometry.initial_void_ratio,
            g_v: 0.0,
            elastic_energy: 0.0,
            work: 0.0,
        };
        Self::from_states(homogenizer, geometry, states, point, 0.0)
    }

    /// A point resuming from converged per-direction `states` (one per computed node of the
    /// homogenizer's grid), the converged `point` they belong to, and the largest `|σ22|`
    /// (MPa) seen before (which decides where `K0` is reported).
    ///
    /// # Errors
    /// [`SolverError::InvalidGeometry`] for a bad geometry, and [`SolverError::InvalidStage`]
    /// (field `states`) when the number of states does not match the grid.
    pub fn from_states(
        homogenizer: Homogenizer<'a, L>,
        geometry: Geometry,
        states: Vec<L::State>,
        point: HistoryPoint,
        peak_sigma22_mpa: f64,
    ) -> Result<Self, SolverError<L::Error>> {
        geometry.validate()?;
        let oedometer = Oedometer::new(geometry.side)
            .map_err(|source| SolverError::Kinematics { stage: 0, source })?;
        if states.len() != homogenizer.grid().len() {
            return Err(SolverError::InvalidStage {
                stage: point.stage,
                field: "states",
                value: states.len() as f64,
                expected: "one state per computed node of the grid",
            });
        }
        Ok(Self {
            homogenizer,
            geometry,
            oedometer,
            trial: states.clone(),
            states,
            point,
            peak_sigma22: peak_sigma22_mpa.abs(),
            steps: 0,
            max_cuts: DEFAULT_MAX_CUTS,
        })
    }

    /// The same point with another bound on step halvings.
    pub fn with_max_cuts(mut self, max_cuts: usize) -> Self {
        self.max_cuts = max_cuts;
        self
    }

    /// The last converged point.
    pub fn point(&self) -> &HistoryPoint {
        &self.point
    }

    /// The converged state of every computed direction.
    pub fn states(&self) -> &[L::State] {
        &self.states
    }

    /// The homogenizer.
    pub fn homogenizer(&self) -> &Homogenizer<'a, L> {
        &self.homogenizer
    }

    /// Converged steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The largest `|σ22|` (MPa) so far.
    pub fn peak_sigma22_mpa(&self) -> f64 {
        self.peak_sigma22
    }

    /// Runs a program from the current state.
    ///
    /// # Errors
    /// See [`SolverError`]: an invalid stage, a stop that cannot be reached, or a step that
    /// fails even after the allowed number of halvings.
    pub fn run(&mut self, program: &Program) -> Result<History<L::State>, SolverError<L::Error>> {
        self.run_observed(program, &mut |_| {})
    }

    /// Runs a program, calling `observer` after every converged step (for progress output).
    ///
    /// # Errors
    /// As [`MaterialPoint::run`].
    pub fn run_observed(
        &mut self,
        program: &Program,
        observer: &mut dyn FnMut(&HistoryPoint),
    ) -> Result<History<L::State>, SolverError<L::Error>> {
        let mut history =
            History { points: vec![self.point], stage_ends: Vec::new(), snapshots: Vec::new() };
        for (k, stage) in program.stages.iter().enumerate() {
            let s22_start = self.point.stress.yy;
            self.run_stage(k, stage, s22_start, &mut history, observer)?;
            history.stage_ends.push(history.points.len() - 1);
        }
        Ok(history)
    }

    /// Steps every direction from the converged states to vertical strain `g`, into the
    /// trial buffer.
    fn trial_at(&mut self, g: f64) -> Result<(OedometricState, Homogenized), TrialError<L::Error>> {
        let os = self.oedometer.at_vertical_strain(g).map_err(TrialError::Kinematics)?;
        let h = self
            .homogenizer
            .step(&os.strain, &self.states, &mut self.trial)
            .map_err(TrialError::Step)?;
        Ok((os, h))
    }

    /// The history point of a trial at `strain` with piston displacement `ubar` and
    /// `det F = jacobian`, continuing the work from the converged point.
    pub(crate) fn point_at(
        &self,
        stage: usize,
        strain: &Sym2,
        ubar: f64,
        jacobian: f64,
        h: &Homogenized,
    ) -> HistoryPoint {
        let sigma11_mpa = self.geometry.sigma_mpa(h.stress.xx);
        let sigma22_mpa = self.geometry.sigma_mpa(h.stress.yy);
        let peak = self.peak_sigma22.max(sigma22_mpa.abs());
        let k0 = (sigma22_mpa.abs() > K0_FLOOR * peak).then(|| sigma11_mpa / sigma22_mpa);
        let d_strain = strain.sub(&self.point.strain);
        let work = self.point.work + 0.5 * self.point.stress.add(&h.stress).ddot(&d_strain);
        HistoryPoint {
            stage,
            ubar,
            g: -strain.yy,
            strain: *strain,
            stress: h.stress,
            sigma11_mpa,
            sigma22_mpa,
            k0,
            void_ratio: (1.0 + self.geometry.initial_void_ratio) * jacobian - 1.0,
            g_v: strain.trace(),
            elastic_energy: h.energy,
            work,
        }
    }

    fn point_of(&self, stage: usize, os: &OedometricState, h: &Homogenized) -> HistoryPoint {
        let mut p = self.point_at(stage, &os.strain, os.ubar, os.jacobian(), h);
        // The map's own G, not −G22 recomputed, so that strain stops land bit-exactly.
        p.g = os.vertical_strain;
        p
    }

    /// Steps every direction from the converged states to a general strain `g`, into the
    /// trial buffer.
    pub(crate) fn trial_strain(&mut self, g: &Sym2) -> Result<Homogenized, StepError<L::Error>> {
        self.homogenizer.step(g, &self.states, &mut self.trial)
    }

    pub(crate) fn commit(&mut self, point: HistoryPoint, history: &mut History<L::State>) {
        std::mem::swap(&mut self.states, &mut self.trial);
        self.peak_sigma22 = self.peak_sigma22.max(point.sigma22_mpa.abs());
        self.point = point;
        self.steps += 1;
        history.points.push(point);
    }

    /// The stop function of a stress stop: negative before the stop, `≥ 0` once it is met.
    fn stop_value(until: Stop, kind: StageKind, s22_start: f64, p: &HistoryPoint) -> Option<f64> {
        match until {
            Stop::Strain(_) => None,
            Stop::Sigma22Mpa(t) => Some(kind.sign() * (p.sigma22_mpa - t)),
            Stop::S22Zero => Some(p.stress.yy),
            Stop::PeakFraction(f) => Some(p.stress.yy - f * s22_start),
        }
    }

    fn validate_stage(
        &self,
        k: usize,
        stage: &Stage,
        s22_start: f64,
    ) -> Result<(), SolverError<L::Error>> {
        let invalid = |field: &'static str, value: f64, expected: &'static str| {
            Err(SolverError::InvalidStage { stage: k, field, value, expected })
        };
        // A point resumed from a mixed-control state may not be on the oedometric path.
        if self.point.strain.xx != 0.0 || self.point.strain.xy != 0.0 {
            return invalid(
                "kind",
                self.point.strain.xx.abs().max(self.point.strain.xy.abs()),
                "G11 = G12 = 0 at the start of a piston-driven stage (use a mixed stage)",
            );
        }
        if !(stage.max_step.is_finite() && stage.max_step > 0.0) {
            return invalid("max_step", stage.max_step, "a strain increment > 0");
        }
        let sign = stage.kind.sign();
        let g = self.point.g;
        match (stage.kind, stage.until) {
            (_, Stop::Strain(t)) => {
                if !t.is_finite() || t >= 0.5 {
                    return invalid("until.strain", t, "a vertical strain G < 0.5");
                }
                if sign * (t - g) <= 0.0 {
                    return invalid(
                        "until.strain",
                        t,
                        "a strain beyond the current G in the stage's direction",
                    );
                }
            }
            (_, Stop::Sigma22Mpa(t)) => {
                if !t.is_finite() {
                    return invalid("until.sigma22_mpa", t, "a finite stress in MPa");
                }
                if sign * (self.point.sigma22_mpa - t) >= 0.0 {
                    return invalid(
                        "until.sigma22_mpa",
                        t,
                        "a stress beyond the current sigma22 in the stage's direction",
                    );
                }
            }
            (StageKind::Load, Stop::S22Zero) => {
                return invalid("until.s22", 0.0, "an unloading stage (S22 = 0 ends an unloading)");
            }
            (StageKind::Load, Stop::PeakFraction(f)) => {
                return invalid("until.peak_fraction", f, "an unloading stage");
            }
            (StageKind::Unload, Stop::S22Zero) => {
                if s22_start >= 0.0 {
                    return invalid(
                        "until.s22",
                        self.point.stress.yy,
                        "a compressed state (S22 < 0) to unload",
                    );
                }
            }
            (StageKind::Unload, Stop::PeakFraction(f)) => {
                if !(f > 0.0 && f < 1.0) {
                    return invalid("until.peak_fraction", f, "a fraction in (0, 1)");
                }
                if self.point.stress.yy >= 0.0 {
                    return invalid(
                        "until.peak_fraction",
                        f,
                        "a compressed state (S22 < 0) to unload",
                    );
                }
            }
        }
        for &s in &stage.snapshots {
            if !s.is_finite() || s >= 0.5 {
                return invalid("snapshots", s, "vertical strains G < 0.5");
            }
        }
        Ok(())
    }

    /// Runs one piston-driven stage numbered `k`; `s22_start` is `S22` where the stage began
    /// (the current point, unless the stage is resumed in the middle).
    pub(crate) fn run_stage(
        &mut self,
        k: usize,
        stage: &Stage,
        s22_start: f64,
        history: &mut History<L::State>,
        observer: &mut dyn FnMut(&HistoryPoint),
    ) -> Result<(), SolverError<L::Error>> {
        self.validate_stage(k, stage, s22_start)?;
        let sign = stage.kind.sign();
        let strain_target = match stage.until {
            Stop::Strain(t) => Some(t),
            _ => None,
        };
        let end = strain_target.unwrap_or(match stage.kind {
            StageKind::Load => MAX_VERTICAL_STRAIN,
            StageKind::Unload => MIN_VERTICAL_STRAIN,
        });
        // Snapshots ahead of the current strain and not beyond the end, in stage order.
        let mut snapshots: Vec<f64> = stage
            .snapshots
            .iter()
            .copied()
            .filter(|&s| sign * (s - self.point.g) >= 0.0 && sign * (end - s) >= 0.0)
            .collect();
        snapshots.sort_by(|a, b| (sign * a).total_cmp(&(sign * b)));
        snapshots.dedup();
        let mut next_snapshot = 0;
        let scale = match stage.until {
            Stop::Sigma22Mpa(t) => t.abs().max(f64::MIN_POSITIVE),
            _ => s22_start.abs().max(f64::MIN_POSITIVE),
        };

        loop {
            while next_snapshot < snapshots.len() && snapshots[next_snapshot] == self.point.g {
                self.snapshot(k, history);
                next_snapshot += 1;
            }
            if self.point.g == end {
                return match strain_target {
                    Some(_) => Ok(()),
                    None => Err(SolverError::StopNotReached {
                        stage: k,
                        condition: stage.until.to_string(),
                        g: end,
                    }),
                };
            }
            let mut g_to = self.point.g + sign * stage.max_step;
            for bound in snapshots.get(next_snapshot).into_iter().chain(std::iter::once(&end)) {
                if sign * (g_to - bound) > 0.0 {
                    g_to = *bound;
                }
            }
            let (g_to, os, h) = self.attempt(k, g_to)?;
            let p = self.point_of(k, &os, &h);
            let v = Self::stop_value(stage.until, stage.kind, s22_start, &p);
            if let Some(v_to) = v.filter(|&v| v >= 0.0) {
                let p = self.stop_exactly(k, stage, s22_start, g_to, v_to, scale)?;
                self.commit(p, history);
                observer(&p);
                return Ok(());
            }
            self.commit(p, history);
            observer(&p);
        }
    }

    /// One step to `g_to`, halving the increment on failure up to `max_cuts` times. Returns
    /// the strain actually reached, with the trial state filled.
    fn attempt(
        &mut self,
        k: usize,
        mut g_to: f64,
    ) -> Result<(f64, OedometricState, Homogenized), SolverError<L::Error>> {
        let g_from = self.point.g;
        let mut cuts = 0;
        loop {
            match self.trial_at(g_to) {
                Ok((os, h)) => return Ok((g_to, os, h)),
                Err(e) if cuts >= self.max_cuts => {
                    return Err(e.into_solver(k, self.steps + 1, g_from, g_to, cuts));
                }
                Err(_) => {
                    g_to = g_from + 0.5 * (g_to - g_from);
                    cuts += 1;
                }
            }
        }
    }

    /// Finds the strain of a stress stop inside the step `[G_committed, g_to]`, whose stop
    /// function changes sign, and leaves the trial state there.
    fn stop_exactly(
        &mut self,
        k: usize,
        stage: &Stage,
        s22_start: f64,
        g_to: f64,
        v_to: f64,
        scale: f64,
    ) -> Result<HistoryPoint, SolverError<L::Error>> {
        let g_from = self.point.g;
        let v_from = Self::stop_value(stage.until, stage.kind, s22_start, &self.point)
            .expect("a stress stop");
        let step = self.steps + 1;
        let mut eval = |g: f64| -> Result<f64, SolverError<L::Error>> {
            let (os, h) = self.trial_at(g).map_err(|e| e.into_solver(k, step, g_from, g, 0))?;
            let p = self.point_of(k, &os, &h);
            Ok(Self::stop_value(stage.until, stage.kind, s22_start, &p).expect("a stress stop"))
        };
        let (g_stop, _) = brent(&mut eval, g_from, v_from, g_to, v_to, STOP_TOL * scale, 200)?;
        let (os, h) =
            self.trial_at(g_stop).map_err(|e| e.into_solver(k, step, g_from, g_stop, 0))?;
        Ok(self.point_of(k, &os, &h))
    }

    pub(crate) fn snapshot(&self, k: usize, history: &mut History<L::State>) {
        let fields = self.homogenizer.fields(&self.point.strain, &self.states);
        history.snapshots.push(Snapshot { stage: k, g: self.point.g, fields });
    }
}

/// A failed trial step, before the solver knows which stage and step it belongs to.
enum TrialError<E> {
    Kinematics(gma_kinematics::KinematicsError),
    Step(StepError<E>),
}

impl<E> TrialError<E> {
    fn into_solver(
        self,
        stage: usize,
        step: usize,
        g_from: f64,
        g_to: f64,
        cuts: usize,
    ) -> SolverError<E> {
        match self {
            TrialError::Kinematics(source) => SolverError::Kinematics { stage, source },
            TrialError::Step(source) => {
                SolverError::StepFailed { stage, step, g_from, g_to, cuts, source }
            }
        }
    }
}
