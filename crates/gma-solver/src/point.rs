//! The history-driven material point: runs a loading program through the homogenizer,
//! keeping the converged state of every direction between steps.

use gma_homogenizer::{
    DirectionStates, Homogenized, Material, MaterialError, StateKind, States, StatesRef,
};
use gma_kinematics::{Oedometer, OedometricState, Sym2};

use crate::brent::brent;
use crate::{
    Geometry, History, HistoryPoint, Program, Snapshot, SolverError, Stage, StageKind,
    StageQuantity, Stop,
};

/// Loading stages stop with an error if their condition is not met before this vertical
/// strain (`G < ½` for every deformation; `det F = √(1 − 2G)`).
pub const MAX_VERTICAL_STRAIN: f64 = 0.5 - 1e-9;
/// Unloading stages stop with an error if their condition is not met before this vertical
/// strain (an extension with `ū/S = √3 − 1`).
pub const MIN_VERTICAL_STRAIN: f64 = -1.0;
/// The most steps one stage may need (its strain range over `max_step`): a bound that keeps a
/// mistyped step (`max_step = 1e-300`) from a run that never ends.
pub const MAX_STAGE_STEPS: f64 = 1e8;
/// The smallest `max_step` any stage accepts: a stage spans at most `1.5` in `G` (from
/// [`MIN_VERTICAL_STRAIN`] to [`MAX_VERTICAL_STRAIN`]), so this bounds every stage to
/// 1.5·10⁸ steps. The accuracy study's finest step, 1e-7, is well above it.
pub const MIN_MAX_STEP: f64 = 1.5 / MAX_STAGE_STEPS;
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
pub struct MaterialPoint<'a> {
    pub(crate) material: &'a dyn Material,
    pub(crate) geometry: Geometry,
    oedometer: Oedometer,
    /// The committed and trial states of every computed direction.
    pub(crate) states: DirectionStates,
    /// The last converged point.
    pub(crate) point: HistoryPoint,
    peak_sigma22: f64,
    pub(crate) steps: usize,
    pub(crate) max_cuts: usize,
}

/// What a resumed point's states must be, for a material whose law carries `kind`.
pub(crate) fn kind_expected(kind: StateKind) -> &'static str {
    match kind {
        StateKind::Pair => "states of a law without tangential plasticity (6 values each)",
        StateKind::Sliding => "states of a law with tangential plasticity (9 values each)",
    }
}

impl<'a> MaterialPoint<'a> {
    /// A virgin material point.
    ///
    /// # Errors
    /// [`SolverError::InvalidGeometry`] for a bad geometry.
    pub fn new(material: &'a dyn Material, geometry: Geometry) -> Result<Self, SolverError> {
        let states = material.virgin_states();
        let point = HistoryPoint::initial(geometry.initial_void_ratio);
        Self::from_states(material, geometry, states, point, 0.0)
    }

    /// A point resuming from converged per-direction `states` (one per computed node of the
    /// material's grid), the converged `point` they belong to, and the largest `|σ22|`
    /// (MPa) seen before (which decides where `K0` is reported).
    ///
    /// # Errors
    /// [`SolverError::InvalidGeometry`] for a bad geometry, and [`SolverError::InvalidStage`]
    /// ([`StageQuantity::States`]) when the number of states does not match the grid.
    pub fn from_states(
        material: &'a dyn Material,
        geometry: Geometry,
        states: impl Into<States>,
        point: HistoryPoint,
        peak_sigma22_mpa: f64,
    ) -> Result<Self, SolverError> {
        geometry.validate()?;
        let oedometer = Oedometer::new(geometry.side)
            .map_err(|source| SolverError::Kinematics { stage: 0, source })?;
        let states = states.into();
        if states.len() != material.grid().len() {
            return Err(SolverError::InvalidStage {
                stage: point.stage,
                quantity: StageQuantity::States,
                value: states.len() as f64,
                expected: "one state per computed node of the grid",
            });
        }
        if states.kind() != material.state_kind() {
            return Err(SolverError::InvalidStage {
                stage: point.stage,
                quantity: StageQuantity::States,
                value: states.kind().values() as f64,
                expected: kind_expected(material.state_kind()),
            });
        }
        Ok(Self {
            material,
            geometry,
            oedometer,
            states: DirectionStates::from_committed(states),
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
    pub fn states(&self) -> StatesRef<'_> {
        self.states.committed()
    }

    /// The material.
    pub fn material(&self) -> &'a dyn Material {
        self.material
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
    pub fn run(&mut self, program: &Program) -> Result<History, SolverError> {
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
    ) -> Result<History, SolverError> {
        let mut history = History::starting_at(self.point);
        for (k, stage) in program.stages.iter().enumerate() {
            let s22_start = self.point.stress.yy;
            self.run_stage(k, stage, s22_start, &mut history, observer)?;
            self.end_stage(&mut history);
        }
        Ok(history)
    }

    /// Steps every direction from the converged states to vertical strain `g`, into the
    /// trial buffer.
    fn trial_at(&mut self, g: f64) -> Result<(OedometricState, Homogenized), TrialError> {
        let os = self.oedometer.at_vertical_strain(g).map_err(TrialError::Kinematics)?;
        let h = self.states.step(self.material, &os.strain).map_err(TrialError::Step)?;
        Ok((os, h))
    }

    /// Closes a stage in `history`: its last point and the states at its end.
    pub(crate) fn end_stage(&self, history: &mut History) {
        history.stage_ends.push(history.points.len() - 1);
        history.stage_states.push(self.states.committed_states().clone());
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
            // Filled in by `commit`, for the steps that are kept only.
            hardening_energy: 0.0,
            dissipated: self.point.dissipated,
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
    pub(crate) fn trial_strain(&mut self, g: &Sym2) -> Result<Homogenized, MaterialError> {
        self.states.step(self.material, g)
    }

    pub(crate) fn commit(&mut self, mut point: HistoryPoint, history: &mut History) {
        // The energies of the step's internal variables, from the pending trial states: done
        // here, once per kept step, not for every trial of a stop's root search.
        let (dissipated, hardening) = self.states.dissipation(self.material, &point.strain);
        point.dissipated = self.point.dissipated + dissipated;
        point.hardening_energy = hardening;
        self.states.commit();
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
            Stop::StartFraction(f) => Some(p.stress.yy - f * s22_start),
        }
    }

    fn validate_stage(&self, k: usize, stage: &Stage, s22_start: f64) -> Result<(), SolverError> {
        let invalid = |quantity: StageQuantity, value: f64, expected: &'static str| {
            Err(SolverError::InvalidStage { stage: k, quantity, value, expected })
        };
        // A point resumed from a mixed-control state may not be on the oedometric path.
        if self.point.strain.xx != 0.0 || self.point.strain.xy != 0.0 {
            return invalid(
                StageQuantity::StartStrain,
                self.point.strain.xx.abs().max(self.point.strain.xy.abs()),
                "G11 = G12 = 0 at the start of a piston-driven stage (use a mixed stage)",
            );
        }
        if !(stage.max_step.is_finite() && stage.max_step >= MIN_MAX_STEP) {
            return invalid(
                StageQuantity::MaxStep,
                stage.max_step,
                "a strain increment >= 1.5e-8 (MIN_MAX_STEP: at most 1e8 steps per stage)",
            );
        }
        let sign = stage.kind.sign();
        let g = self.point.g;
        match (stage.kind, stage.until) {
            (_, Stop::Strain(t)) => {
                if !t.is_finite() || t >= 0.5 {
                    return invalid(StageQuantity::StopStrain, t, "a vertical strain G < 0.5");
                }
                if sign * (t - g) <= 0.0 {
                    return invalid(
                        StageQuantity::StopStrain,
                        t,
                        "a strain beyond the current G in the stage's direction",
                    );
                }
            }
            (_, Stop::Sigma22Mpa(t)) => {
                if !t.is_finite() {
                    return invalid(StageQuantity::StopSigma22, t, "a finite stress in MPa");
                }
                if sign * (self.point.sigma22_mpa - t) >= 0.0 {
                    return invalid(
                        StageQuantity::StopSigma22,
                        t,
                        "a stress beyond the current sigma22 in the stage's direction",
                    );
                }
            }
            (StageKind::Load, Stop::S22Zero) => {
                return invalid(
                    StageQuantity::StopS22Zero,
                    0.0,
                    "an unloading stage (S22 = 0 ends an unloading)",
                );
            }
            (StageKind::Load, Stop::StartFraction(f)) => {
                return invalid(StageQuantity::StopStartFraction, f, "an unloading stage");
            }
            (StageKind::Unload, Stop::S22Zero) => {
                if s22_start >= 0.0 {
                    return invalid(
                        StageQuantity::StopS22Zero,
                        self.point.stress.yy,
                        "a compressed state (S22 < 0) to unload",
                    );
                }
            }
            (StageKind::Unload, Stop::StartFraction(f)) => {
                if !(f > 0.0 && f < 1.0) {
                    return invalid(StageQuantity::StopStartFraction, f, "a fraction in (0, 1)");
                }
                if self.point.stress.yy >= 0.0 {
                    return invalid(
                        StageQuantity::StopStartFraction,
                        f,
                        "a compressed state (S22 < 0) to unload",
                    );
                }
            }
        }
        for (i, &s) in stage.snapshots.iter().enumerate() {
            if !s.is_finite() || s >= 0.5 {
                return invalid(StageQuantity::Snapshot(i), s, "vertical strains G < 0.5");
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
        history: &mut History,
        observer: &mut dyn FnMut(&HistoryPoint),
    ) -> Result<(), SolverError> {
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
                    None => {
                        Err(SolverError::StopNotReached { stage: k, stop: stage.until, g: end })
                    }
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
    ) -> Result<(f64, OedometricState, Homogenized), SolverError> {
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
    ) -> Result<HistoryPoint, SolverError> {
        let g_from = self.point.g;
        let v_from = Self::stop_value(stage.until, stage.kind, s22_start, &self.point)
            .expect("a stress stop");
        let step = self.steps + 1;
        let mut eval = |g: f64| -> Result<f64, SolverError> {
            let (os, h) = self.trial_at(g).map_err(|e| e.into_solver(k, step, g_from, g, 0))?;
            let p = self.point_of(k, &os, &h);
            Ok(Self::stop_value(stage.until, stage.kind, s22_start, &p).expect("a stress stop"))
        };
        let (g_stop, _) = brent(&mut eval, g_from, v_from, g_to, v_to, STOP_TOL * scale, 200)?;
        let (os, h) =
            self.trial_at(g_stop).map_err(|e| e.into_solver(k, step, g_from, g_stop, 0))?;
        Ok(self.point_of(k, &os, &h))
    }

    pub(crate) fn snapshot(&self, k: usize, history: &mut History) {
        let fields = self.material.fields(&self.point.strain, self.states.committed());
        history.snapshots.push(Snapshot { stage: k, g: self.point.g, fields });
    }
}

/// A failed trial step, before the solver knows which stage and step it belongs to.
enum TrialError {
    Kinematics(gma_kinematics::KinematicsError),
    Step(MaterialError),
}

impl TrialError {
    fn into_solver(
        self,
        stage: usize,
        step: usize,
        g_from: f64,
        g_to: f64,
        cuts: usize,
    ) -> SolverError {
        match self {
            TrialError::Kinematics(source) => SolverError::Kinematics { stage, source },
            TrialError::Step(source) => {
                SolverError::StepFailed { stage, step, g_from, g_to, cuts, source }
            }
        }
    }
}
