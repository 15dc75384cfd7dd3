//! The material point in space (beyond the paper, `docs/model.md` §10.6): six strain
//! components under any mix of conditions per stage, the tests a laboratory runs as stage
//! recipes (oedometric, isotropic, drained and undrained triaxial, constant mean stress,
//! simple shear), exact stops on strain, stress, p, q, η and εv, and a history of the
//! quantities a geotechnical engineer reads.
//!
//! Axis 1 is the axial (vertical) direction of every recipe. Stresses reported in kPa are
//! Cauchy stresses, compression positive, of the deformation `F = U = √(I + 2G)` without
//! rotation: `σ = −J⁻¹ U S U`. `p = tr σ / 3`, `q = σ11 − (σ22 + σ33)/2` (the triaxial
//! deviator, negative in extension), `η = q/p`, `ε1 = 1 − √(1 + 2G11)` (the axial
//! shortening over the initial height) and `εv = 1 − J` (the volume decrease over the
//! initial volume).

use gma_homogenizer::{
    DirectionStates, Grid, Homogenized, Material, MaterialError, SolidGrid, SphereReduction,
    States, StatesRef, Tangent6,
};
use gma_kinematics::{KinematicsError, Sym3, UnitVector};
use serde::{Deserialize, Serialize};

use crate::control::{
    self, Condition, Driven, Failed, MAX_STRAIN_COMPONENT, Measure, Path, PathError, Target,
};
use crate::point::{DEFAULT_MAX_CUTS, MIN_MAX_STEP};
use crate::{History, Snapshot};

/// `K0` and `η` are not reported where their denominator is below this fraction of its
/// largest magnitude so far: there they are ratios of round-off.
const RATIO_FLOOR: f64 = 1e-9;

/// The component names of space, in the crate's order.
pub const COMPONENTS: [&str; 6] = ["11", "22", "33", "12", "13", "23"];

/// The material point in space after one converged step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolidHistoryPoint {
    /// Index of the stage this step belongs to (the initial point has stage 0).
    pub stage: usize,
    /// Green–St-Venant strain.
    pub strain: Sym3,
    /// Second Piola–Kirchhoff stress (Pa, tension positive).
    pub stress: Sym3,
    /// Cauchy stress of `F = U` (kPa, compression positive).
    pub sigma_kpa: Sym3,
    /// Mean stress `p = tr σ / 3` (kPa).
    pub p_kpa: f64,
    /// Triaxial deviator `q = σ11 − (σ22 + σ33)/2` (kPa).
    pub q_kpa: f64,
    /// Stress ratio `η = q/p`, absent where `p` is round-off.
    pub eta: Option<f64>,
    /// `K0 = (σ22 + σ33) / (2 σ11)`, absent where `σ11` is round-off.
    pub k0: Option<f64>,
    /// Axial strain `ε1 = 1 − √(1 + 2G11)` (compression positive).
    pub eps1: f64,
    /// Volumetric strain `εv = 1 − J` (compression positive).
    pub epsv: f64,
    /// Void ratio `e = (1 + e₀) J − 1`.
    pub void_ratio: f64,
    /// Elastic energy density (J/m³).
    pub elastic_energy: f64,
    /// Hardening part of the stored energy (J/m³).
    pub hardening_energy: f64,
    /// Energy dissipated so far (J/m³; never negative, never decreasing).
    pub dissipated: f64,
    /// Work done on the material, `∫ S : dG` by the trapezoid rule (J/m³).
    pub work: f64,
}

/// The stress and strain measures of the history at strain `g` and stress `s`, or `None` if
/// `g` is not a deformation.
struct Derived {
    sigma_kpa: Sym3,
    p_kpa: f64,
    q_kpa: f64,
    eps1: f64,
    epsv: f64,
    jacobian: f64,
}

fn derived(g: &Sym3, s: &Sym3) -> Option<Derived> {
    let sigma_kpa = s.cauchy(g)?.scale(-1e-3);
    let jacobian = g.stretch_determinant().sqrt();
    Some(Derived {
        sigma_kpa,
        p_kpa: sigma_kpa.trace() / 3.0,
        q_kpa: sigma_kpa.xx - 0.5 * (sigma_kpa.yy + sigma_kpa.zz),
        eps1: 1.0 - (1.0 + 2.0 * g.xx).sqrt(),
        epsv: 1.0 - jacobian,
        jacobian,
    })
}

impl SolidHistoryPoint {
    /// The unstrained, unstressed point a virgin run starts from, at void ratio `e0`.
    pub fn initial(initial_void_ratio: f64) -> Self {
        Self {
            stage: 0,
            strain: Sym3::ZERO,
            stress: Sym3::ZERO,
            sigma_kpa: Sym3::ZERO,
            p_kpa: 0.0,
            q_kpa: 0.0,
            eta: None,
            k0: None,
            eps1: 0.0,
            epsv: 0.0,
            void_ratio: initial_void_ratio,
            elastic_energy: 0.0,
            hardening_energy: 0.0,
            dissipated: 0.0,
            work: 0.0,
        }
    }

    /// The formulation's energy defect (J/m³): work − elastic − hardening − dissipated.
    pub fn energy_defect(&self) -> f64 {
        self.work - self.elastic_energy - self.hardening_energy - self.dissipated
    }

    /// The value of a stop quantity at this point (the same function of the strain and the
    /// stress that the stop is found with).
    pub fn quantity(&self, q: Quantity) -> f64 {
        q.at(&self.strain, &self.stress)
    }
}

/// A quantity a stage can stop on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Green strain component `i` (order 11, 22, 33, 12, 13, 23).
    Strain(usize),
    /// Second Piola–Kirchhoff stress component `i` (Pa); `S_i = 0` is the unloading stop.
    Stress(usize),
    /// Cauchy stress component `i` (kPa, compression positive).
    SigmaKpa(usize),
    /// Mean stress `p` (kPa).
    PKpa,
    /// Triaxial deviator `q` (kPa).
    QKpa,
    /// Stress ratio `η = q/p`.
    Eta,
    /// Axial strain `ε1` (compression positive).
    Eps1,
    /// Volumetric strain `εv` (compression positive).
    Epsv,
}

impl Quantity {
    /// The quantity at strain `g` and stress `s` (NaN where `g` is not a deformation; the
    /// control never evaluates it there).
    fn at(self, g: &Sym3, s: &Sym3) -> f64 {
        let Some(d) = derived(g, s) else { return f64::NAN };
        match self {
            Quantity::Strain(i) => g.components()[i],
            Quantity::Stress(i) => s.components()[i],
            Quantity::SigmaKpa(i) => d.sigma_kpa.components()[i],
            Quantity::PKpa => d.p_kpa,
            Quantity::QKpa => d.q_kpa,
            Quantity::Eta => d.q_kpa / d.p_kpa,
            Quantity::Eps1 => d.eps1,
            Quantity::Epsv => d.epsv,
        }
    }
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Quantity::Strain(i) => write!(f, "G{}", COMPONENTS[i]),
            Quantity::Stress(i) => write!(f, "S{} (Pa)", COMPONENTS[i]),
            Quantity::SigmaKpa(i) => write!(f, "sigma{} (kPa)", COMPONENTS[i]),
            Quantity::PKpa => write!(f, "p (kPa)"),
            Quantity::QKpa => write!(f, "q (kPa)"),
            Quantity::Eta => write!(f, "eta = q/p"),
            Quantity::Eps1 => write!(f, "eps1"),
            Quantity::Epsv => write!(f, "epsv"),
        }
    }
}

/// Where a stage in space ends early: the first time `quantity` reaches `value`, coming from
/// its value at the start of the stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolidStop {
    /// What is watched.
    pub quantity: Quantity,
    /// The value that ends the stage.
    pub value: f64,
}

/// One stage of a material point in space: six conditions reached linearly in the path
/// parameter, or a stop on the way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolidStage {
    /// One condition per strain component (the prescribed strains distinct).
    pub conditions: Vec<Condition>,
    /// The largest increment of any strain component per step.
    pub max_step: f64,
    /// An early end of the stage; without it the stage runs to its targets.
    pub until: Option<SolidStop>,
    /// Fractions of the stage (in `(0, 1]`) at which per-direction snapshots are taken.
    pub snapshots: Vec<f64>,
}

/// The shear strains held at zero: the conditions of every coaxial recipe.
const NO_SHEAR: [Condition; 3] =
    [Condition::strain(3, 0.0), Condition::strain(4, 0.0), Condition::strain(5, 0.0)];

fn cauchy(i: usize) -> Measure {
    let mut c = [0.0; 3];
    c[i] = 1.0;
    Measure::Cauchy(c)
}

impl SolidStage {
    /// A stage of these conditions, steps of at most `max_step`, no stop, no snapshot.
    pub fn new(conditions: impl IntoIterator<Item = Condition>, max_step: f64) -> Self {
        Self {
            conditions: conditions.into_iter().collect(),
            max_step,
            until: None,
            snapshots: vec![],
        }
    }

    fn coaxial(first: [Condition; 3], max_step: f64) -> Self {
        Self::new(first.into_iter().chain(NO_SHEAR), max_step)
    }

    /// Oedometric compression (or release) to the axial Green strain `g11`: the lateral
    /// strains held at zero. `K0` is in the history.
    pub fn oedometric(g11: f64, max_step: f64) -> Self {
        Self::coaxial(
            [Condition::strain(0, g11), Condition::strain(1, 0.0), Condition::strain(2, 0.0)],
            max_step,
        )
    }

    /// Isotropic compression (or release) to the Cauchy pressure `p_kpa` on every face.
    pub fn isotropic(p_kpa: f64, max_step: f64) -> Self {
        let face = |i| Condition { measure: cauchy(i), target: Target::Value(-1e3 * p_kpa) };
        Self::coaxial([face(0), face(1), face(2)], max_step)
    }

    /// Drained triaxial compression (`g11` below the current `G11`) or extension (above it):
    /// the axial strain driven, the lateral Cauchy stresses `σ2`, `σ3` held at their values
    /// at the stage's start (the cell pressure).
    pub fn drained_triaxial(g11: f64, max_step: f64) -> Self {
        Self::coaxial(
            [Condition::strain(0, g11), Condition::hold(cauchy(1)), Condition::hold(cauchy(2))],
            max_step,
        )
    }

    /// Undrained triaxial compression or extension: the axial strain driven at constant
    /// volume (`J` held), with equal lateral stresses (`σ22 − σ33 = 0`).
    pub fn undrained_triaxial(g11: f64, max_step: f64) -> Self {
        Self::coaxial(
            [
                Condition::strain(0, g11),
                Condition::hold(Measure::Volume),
                Condition {
                    measure: Measure::Cauchy([0.0, 1.0, -1.0]),
                    target: Target::Value(0.0),
                },
            ],
            max_step,
        )
    }

    /// Triaxial compression or extension at constant mean stress: the axial strain driven,
    /// `p` held at its value at the stage's start, equal lateral stresses.
    pub fn constant_p(g11: f64, max_step: f64) -> Self {
        let third = 1.0 / 3.0;
        Self::coaxial(
            [
                Condition::strain(0, g11),
                Condition::hold(Measure::Cauchy([third, third, third])),
                Condition {
                    measure: Measure::Cauchy([0.0, 1.0, -1.0]),
                    target: Target::Value(0.0),
                },
            ],
            max_step,
        )
    }

    /// Simple shear in the 1–2 plane to the Green shear `g12`, at constant height: every
    /// other strain component held where it is.
    pub fn simple_shear(g12: f64, max_step: f64) -> Self {
        let mut c: Vec<Condition> = (0..6).map(|i| Condition::hold(Measure::Strain(i))).collect();
        c[3] = Condition::strain(3, g12);
        Self::new(c, max_step)
    }

    /// The same stage, ending where `quantity` reaches `value`.
    pub fn until(mut self, quantity: Quantity, value: f64) -> Self {
        self.until = Some(SolidStop { quantity, value });
        self
    }

    /// The same stage with snapshots at these fractions of it.
    pub fn with_snapshots(mut self, fractions: impl IntoIterator<Item = f64>) -> Self {
        self.snapshots = fractions.into_iter().collect();
        self
    }
}

/// What an [`SolidError::InvalidStage`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolidField {
    /// The list of conditions (its length).
    Conditions,
    /// Condition `i` of the stage's list.
    Condition(usize),
    /// The step bound `max_step`.
    MaxStep,
    /// The stop's value.
    Stop,
    /// Snapshot `i`.
    Snapshot(usize),
    /// The number of per-direction states a point resumes from.
    States,
    /// The initial void ratio.
    InitialVoidRatio,
}

impl std::fmt::Display for SolidField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolidField::Conditions => write!(f, "the stage's conditions"),
            SolidField::Condition(i) => write!(f, "condition {i}"),
            SolidField::MaxStep => write!(f, "the step bound max_step"),
            SolidField::Stop => write!(f, "the stop value"),
            SolidField::Snapshot(i) => write!(f, "snapshot {i}"),
            SolidField::States => write!(f, "the number of states"),
            SolidField::InitialVoidRatio => write!(f, "the initial void ratio"),
        }
    }
}

/// Errors of a material point in space.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolidError {
    /// A stage (or the point) asks for something impossible or meaningless.
    #[error("stage {stage}: {field} = {value}: expected {expected}")]
    InvalidStage {
        /// Index of the stage.
        stage: usize,
        /// The offending field.
        field: SolidField,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A direction's update failed after every halving of the step.
    #[error("stage {stage}, step {step} (t {t_from} -> {t_to}, after {cuts} halvings): {source}")]
    StepFailed {
        /// Index of the stage.
        stage: usize,
        /// The global step number (1-based).
        step: usize,
        /// The path parameter of the converged state.
        t_from: f64,
        /// The path parameter of the last attempt.
        t_to: f64,
        /// Halvings tried.
        cuts: usize,
        /// The failure: the direction, and the law's residual.
        source: MaterialError,
    },
    /// A guess that is not a deformation, after every halving.
    #[error("stage {stage}: {source}")]
    Kinematics {
        /// Index of the stage.
        stage: usize,
        /// The kinematic error.
        source: KinematicsError,
    },
    /// The control of a stage failed: a step that did not converge, a stage that stalled.
    #[error(transparent)]
    Path(#[from] PathError),
    /// The stage reached its targets without meeting its stop.
    #[error(
        "stage {stage}: the stop {quantity} = {value} is not reached by the end of the stage \
         (it ends at {reached})"
    )]
    StopNotReached {
        /// Index of the stage.
        stage: usize,
        /// The stop's quantity.
        quantity: Quantity,
        /// The stop's value.
        value: f64,
        /// The quantity at the end of the stage.
        reached: f64,
    },
}

/// A material point in space under stages of mixed conditions.
#[derive(Debug)]
pub struct SolidPoint<'a> {
    material: &'a dyn Material<SolidGrid>,
    initial_void_ratio: f64,
    states: DirectionStates,
    point: SolidHistoryPoint,
    /// The largest `|σ11|` and `|p|` so far (kPa), the scales of `K0` and `η`.
    peaks: (f64, f64),
    steps: usize,
    max_cuts: usize,
}

impl<'a> SolidPoint<'a> {
    /// A virgin material point at void ratio `initial_void_ratio`.
    ///
    /// # Errors
    /// [`SolidError::InvalidStage`] for a void ratio that is not positive and finite.
    pub fn new(
        material: &'a dyn Material<SolidGrid>,
        initial_void_ratio: f64,
    ) -> Result<Self, SolidError> {
        let states = material.virgin_states();
        Self::from_states(
            material,
            initial_void_ratio,
            states,
            SolidHistoryPoint::initial(initial_void_ratio),
        )
    }

    /// A point resuming from converged per-direction `states` and the `point` they belong to.
    ///
    /// # Errors
    /// [`SolidError::InvalidStage`] for a bad void ratio or a number of states that does not
    /// match the grid.
    pub fn from_states(
        material: &'a dyn Material<SolidGrid>,
        initial_void_ratio: f64,
        states: impl Into<States>,
        point: SolidHistoryPoint,
    ) -> Result<Self, SolidError> {
        let invalid = |field, value, expected| SolidError::InvalidStage {
            stage: point.stage,
            field,
            value,
            expected,
        };
        if !(initial_void_ratio.is_finite() && initial_void_ratio > 0.0) {
            return Err(invalid(
                SolidField::InitialVoidRatio,
                initial_void_ratio,
                "a positive, finite void ratio",
            ));
        }
        let states = states.into();
        if states.len() != material.grid().len() {
            return Err(invalid(
                SolidField::States,
                states.len() as f64,
                "one state per computed node of the grid",
            ));
        }
        if states.kind() != material.state_kind() {
            return Err(invalid(
                SolidField::States,
                states.kind().values() as f64,
                crate::point::kind_expected(material.state_kind()),
            ));
        }
        let peaks = (point.sigma_kpa.xx.abs(), point.p_kpa.abs());
        Ok(Self {
            material,
            initial_void_ratio,
            states: DirectionStates::from_committed(states),
            point,
            peaks,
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
    pub fn point(&self) -> &SolidHistoryPoint {
        &self.point
    }

    /// The converged state of every computed direction.
    pub fn states(&self) -> StatesRef<'_> {
        self.states.committed()
    }

    /// Converged steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Runs `stages` from the current state.
    ///
    /// # Errors
    /// See [`SolidError`].
    pub fn run(
        &mut self,
        stages: &[SolidStage],
    ) -> Result<History<SolidHistoryPoint, UnitVector>, SolidError> {
        self.run_observed(stages, 0, &mut |_| {})
    }

    /// Runs `stages`, numbering them from `first_stage`, calling `observer` after every
    /// converged step.
    ///
    /// # Errors
    /// See [`SolidError`].
    pub fn run_observed(
        &mut self,
        stages: &[SolidStage],
        first_stage: usize,
        observer: &mut dyn FnMut(&SolidHistoryPoint),
    ) -> Result<History<SolidHistoryPoint, UnitVector>, SolidError> {
        let mut history = History::starting_at(self.point);
        for (i, stage) in stages.iter().enumerate() {
            let k = first_stage + i;
            self.run_stage(k, stage, &mut history, observer)?;
            history.stage_ends.push(history.points.len() - 1);
            history.stage_states.push(self.states.committed_states().clone());
        }
        Ok(history)
    }

    fn validate(&self, k: usize, stage: &SolidStage) -> Result<(), SolidError> {
        let invalid = |field, value, expected| {
            Err(SolidError::InvalidStage { stage: k, field, value, expected })
        };
        if !(stage.max_step.is_finite() && stage.max_step >= MIN_MAX_STEP) {
            return invalid(
                SolidField::MaxStep,
                stage.max_step,
                "a strain increment >= 1.5e-8 (MIN_MAX_STEP: at most 1e8 steps per stage)",
            );
        }
        if stage.conditions.len() != 6 {
            return invalid(
                SolidField::Conditions,
                stage.conditions.len() as f64,
                "six conditions, one per strain component",
            );
        }
        let g0 = self.point.strain.components();
        let mut strained = [false; 6];
        let mut stressed = [false; 6];
        let mut coaxial_only = false;
        for (n, c) in stage.conditions.iter().enumerate() {
            let here = SolidField::Condition(n);
            let target = match c.target {
                Target::Value(v) if !v.is_finite() => {
                    return invalid(here, v, "a finite target");
                }
                Target::Value(v) => Some(v),
                Target::Hold => None,
            };
            match c.measure {
                Measure::Strain(i) | Measure::Stress(i) if i >= 6 => {
                    return invalid(
                        here,
                        i as f64,
                        "a component index 0..=5 (11, 22, 33, 12, 13, 23)",
                    );
                }
                Measure::Strain(i) => {
                    if strained[i] {
                        return invalid(here, i as f64, "each strain component prescribed once");
                    }
                    strained[i] = true;
                    let v = target.unwrap_or(g0[i]);
                    if v.abs() > MAX_STRAIN_COMPONENT {
                        return invalid(here, v, "a strain with |G| <= 1 (MAX_STRAIN_COMPONENT)");
                    }
                    if i < 3 && v <= -0.5 {
                        return invalid(here, v, "a normal strain G > -0.5 (det F > 0)");
                    }
                }
                Measure::Stress(i) => {
                    if stressed[i] {
                        return invalid(here, i as f64, "each stress component prescribed once");
                    }
                    stressed[i] = true;
                }
                Measure::Cauchy(coefficients) => {
                    if !coefficients.iter().all(|v| v.is_finite()) {
                        return invalid(here, f64::NAN, "finite Cauchy coefficients");
                    }
                    coaxial_only = true;
                }
                Measure::Volume => {
                    if let Some(v) = target.filter(|v| *v <= 0.0) {
                        return invalid(here, v, "a volume ratio J > 0");
                    }
                    coaxial_only = true;
                }
            }
        }
        for i in 0..6 {
            if strained[i] && stressed[i] {
                return invalid(
                    SolidField::Condition(i),
                    i as f64,
                    "either the strain or the stress of a component, not both",
                );
            }
        }
        let shear_held_at_zero = |i: usize| {
            stage.conditions.iter().any(|c| {
                c.measure == Measure::Strain(i)
                    && match c.target {
                        Target::Value(v) => v == 0.0,
                        Target::Hold => g0[i] == 0.0,
                    }
            }) && g0[i] == 0.0
        };
        if coaxial_only && !(3..6).all(shear_held_at_zero) {
            return invalid(
                SolidField::Conditions,
                0.0,
                "the shear strains G12, G13, G23 held at zero in a stage with Cauchy-stress or \
                 volume conditions",
            );
        }
        if self.material.grid().reduction() == SphereReduction::Octant
            && !(3..6).all(shear_held_at_zero)
        {
            return invalid(
                SolidField::Conditions,
                0.0,
                "the shear strains held at zero on an octant-reduced grid (use an antipodal \
                 grid for shear)",
            );
        }
        if let Some(stop) = stage.until {
            let current = self.point.quantity(stop.quantity);
            if !stop.value.is_finite() {
                return invalid(SolidField::Stop, stop.value, "a finite stop value");
            }
            if let Quantity::Strain(i) | Quantity::Stress(i) | Quantity::SigmaKpa(i) = stop.quantity
            {
                if i >= 6 {
                    return invalid(SolidField::Stop, i as f64, "a component index 0..=5");
                }
            }
            if current == stop.value {
                return invalid(
                    SolidField::Stop,
                    stop.value,
                    "a value the stage has not reached yet",
                );
            }
        }
        for (i, &s) in stage.snapshots.iter().enumerate() {
            if !(s > 0.0 && s <= 1.0) {
                return invalid(SolidField::Snapshot(i), s, "fractions of the stage in (0, 1]");
            }
        }
        Ok(())
    }

    fn run_stage(
        &mut self,
        k: usize,
        stage: &SolidStage,
        history: &mut History<SolidHistoryPoint, UnitVector>,
        observer: &mut dyn FnMut(&SolidHistoryPoint),
    ) -> Result<(), SolidError> {
        self.validate(k, stage)?;
        let mut snapshots = stage.snapshots.clone();
        snapshots.sort_by(f64::total_cmp);
        snapshots.dedup();
        // The stop function: negative before the stop, ≥ 0 once met, from the stage's start.
        let stop = stage.until.map(|s| {
            let sign = (s.value - self.point.quantity(s.quantity)).signum();
            (s, sign)
        });
        let stop_fn = stop.map(|(s, sign)| {
            move |g: &Sym3, stress: &Sym3| sign * (s.quantity.at(g, stress) - s.value)
        });
        let stop_scale = stop.map(|(s, _)| {
            s.value.abs().max(self.point.quantity(s.quantity).abs()).max(f64::MIN_POSITIVE)
        });
        let path = Path {
            conditions: &stage.conditions,
            max_step: stage.max_step,
            snapshots: &snapshots,
            stop: stop_fn
                .as_ref()
                .map(|f| (f as &dyn Fn(&Sym3, &Sym3) -> f64, stop_scale.unwrap_or(1.0))),
        };
        let mut driven = Space3 { point: self, stage: k, history, observer };
        let result = control::run_path(&mut driven, &path);
        let step = self.steps + 1;
        result.map_err(|failure| match failure.sort(k, step, "Pa") {
            Failed::Path(e) => SolidError::Path(e),
            Failed::Law { source, t_from, t_to, cuts, .. } => {
                SolidError::StepFailed { stage: k, step, t_from, t_to, cuts, source }
            }
            Failed::Kinematics(source) => SolidError::Kinematics { stage: k, source },
            Failed::StopNotReached => {
                let s = stage.until.expect("only a stage with a stop misses it");
                SolidError::StopNotReached {
                    stage: k,
                    quantity: s.quantity,
                    value: s.value,
                    reached: self.point.quantity(s.quantity),
                }
            }
        })
    }

    /// The history point of the pending trial at `g` with stress and energy `h`.
    fn point_at(&self, stage: usize, g: &Sym3, h: &Homogenized<Sym3>) -> SolidHistoryPoint {
        let d = derived(g, &h.stress).expect("a converged step is a deformation");
        let peak_axial = self.peaks.0.max(d.sigma_kpa.xx.abs());
        let peak_p = self.peaks.1.max(d.p_kpa.abs());
        let k0 = (d.sigma_kpa.xx.abs() > RATIO_FLOOR * peak_axial)
            .then(|| 0.5 * (d.sigma_kpa.yy + d.sigma_kpa.zz) / d.sigma_kpa.xx);
        let eta = (d.p_kpa.abs() > RATIO_FLOOR * peak_p).then(|| d.q_kpa / d.p_kpa);
        let d_strain = g.add(&self.point.strain.scale(-1.0));
        let work = self.point.work + 0.5 * self.point.stress.add(&h.stress).ddot(&d_strain);
        SolidHistoryPoint {
            stage,
            strain: *g,
            stress: h.stress,
            sigma_kpa: d.sigma_kpa,
            p_kpa: d.p_kpa,
            q_kpa: d.q_kpa,
            eta,
            k0,
            eps1: d.eps1,
            epsv: d.epsv,
            void_ratio: (1.0 + self.initial_void_ratio) * d.jacobian - 1.0,
            elastic_energy: h.energy,
            hardening_energy: 0.0,
            dissipated: self.point.dissipated,
            work,
        }
    }
}

/// The point in space as the path control drives it, with the stage and the record it
/// writes.
struct Space3<'p, 'a> {
    point: &'p mut SolidPoint<'a>,
    stage: usize,
    history: &'p mut History<SolidHistoryPoint, UnitVector>,
    observer: &'p mut dyn FnMut(&SolidHistoryPoint),
}

impl Driven for Space3<'_, '_> {
    type T = Sym3;

    fn strain(&self) -> Sym3 {
        self.point.point.strain
    }

    fn stress(&self) -> Sym3 {
        self.point.point.stress
    }

    fn trial(&mut self, g: &Sym3) -> Result<Homogenized<Sym3>, MaterialError> {
        self.point.states.step(self.point.material, g)
    }

    fn tangent(&self, g: &Sym3) -> Tangent6 {
        self.point.states.tangent(self.point.material, g)
    }

    fn max_cuts(&self) -> usize {
        self.point.max_cuts
    }

    fn commit(&mut self, g: &Sym3, h: &Homogenized<Sym3>) {
        let p = &mut *self.point;
        let mut q = p.point_at(self.stage, g, h);
        let (dissipated, hardening) = p.states.dissipation(p.material, g);
        q.dissipated = p.point.dissipated + dissipated;
        q.hardening_energy = hardening;
        p.states.commit();
        p.peaks = (p.peaks.0.max(q.sigma_kpa.xx.abs()), p.peaks.1.max(q.p_kpa.abs()));
        p.point = q;
        p.steps += 1;
        self.history.points.push(q);
        (self.observer)(&q);
    }

    fn snapshot(&mut self) {
        let p = &*self.point;
        let fields = p.material.fields(&p.point.strain, p.states.committed());
        self.history.snapshots.push(Snapshot { stage: self.stage, g: -p.point.strain.xx, fields });
    }
}
