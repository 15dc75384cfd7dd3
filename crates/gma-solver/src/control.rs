//! Mixed strain/stress control of a material point, written once over the dimension: the
//! Newton iteration of one step, its predictor and safeguards, the step control of a path
//! stage and the exact stops inside it. The plane's [`crate::MixedPoint`] and the sphere's
//! [`crate::SolidPoint`] drive their points through [`run_path`].
//!
//! A path stage holds one *condition* per strain component: a [`Measure`] of the state and
//! its value at the end of the stage, reached linearly in the path parameter `t ∈ [0, 1]`
//! from its value at the stage's start. A [`Measure::Strain`] condition prescribes its
//! component outright; the other conditions fix the remaining components, which each step
//! finds by Newton's method on the conditions' residuals with the consistent tangent. The
//! conditions and their derivatives are in `docs/model.md` §10.6.

use gma_homogenizer::{Homogenized, MaterialError, Tensor};
use gma_kinematics::{KinematicsError, Sym2, Sym3, solve_small};

use crate::brent::brent;
use serde::{Deserialize, Serialize};

/// Condition residuals of a mixed step are iterated down to this fraction of the stress scale.
pub(crate) const NEWTON_TOL: f64 = 1e-10;
/// Newton iterations per step before the step is cut.
const MAX_NEWTON: usize = 40;
/// Backtracking halvings of one Newton step.
const MAX_BACKTRACK: usize = 30;
/// How many times the predictor may resize one step to the strain bound (it is linear in the
/// step, so once is enough but for rounding); resizing is not a cut.
const MAX_RESIZE: usize = 3;
/// Stops are iterated down to this fraction of their scale.
const STOP_TOL: f64 = 1e-12;

/// The largest `|G_ij|` a mixed stage may reach: the extension at which a piston-driven
/// unloading stops too ([`crate::MIN_VERTICAL_STRAIN`] is `G22 = 1`). With it every component
/// spans at most 1.5, so a stage needs at most `1.5 / max_step` steps, and a stress that is
/// never reached ends the stage instead of stretching the strain for ever.
pub const MAX_STRAIN_COMPONENT: f64 = 1.0;

/// The most strain a plane mixed stage may travel: the sum over its steps of the largest
/// component increment. Three components that each move monotonically within
/// `±`[`MAX_STRAIN_COMPONENT`] travel at most `3 · 2 · 1 = 6`; a stage that travels further
/// is going back and forth without reaching its target and ends with
/// [`crate::MixedError::Stalled`]. In space the bound is `6 · 2 · 1 = 12`
/// ([`stage_travel`]).
pub const MAX_STAGE_TRAVEL: f64 = 6.0 * MAX_STRAIN_COMPONENT;

/// The strain travel bound of a stage with `n` strain components: `2 n` [`MAX_STRAIN_COMPONENT`].
pub fn stage_travel(n: usize) -> f64 {
    2.0 * n as f64 * MAX_STRAIN_COMPONENT
}

/// What a condition of a path stage holds: a measure of the strain and the stress.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// The Green–St-Venant strain component `i` (the crate's component order).
    Strain(usize),
    /// The second Piola–Kirchhoff stress component `i` (N/m in the plane, Pa in space).
    Stress(usize),
    /// `Σ c_i σ_ii`, a combination of the normal Cauchy stresses (tension positive, Pa) of a
    /// state without shear strain, where `σ_ii = (1 + 2G_ii) S_ii / J`: the cell pressure
    /// (`c = e_2`), the mean stress (`c = (⅓, ⅓, ⅓)`), `σ22 − σ33` (`c = (0, 1, −1)`).
    /// Space only.
    Cauchy([f64; 3]),
    /// The volume ratio `J = det F = √det(I + 2G)`, in a state without shear strain. Space
    /// only.
    Volume,
}

/// Where a condition's measure goes over a stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// To this value at the end of the stage, linearly in `t` from its value at the start.
    Value(f64),
    /// Held at its value at the start of the stage throughout (a cell pressure, a volume).
    Hold,
}

/// One condition of a path stage: a measure and where it goes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// What is held.
    pub measure: Measure,
    /// Its value at the end of the stage, or held.
    pub target: Target,
}

impl Condition {
    /// A prescribed strain component reaching `target`.
    pub const fn strain(i: usize, target: f64) -> Self {
        Self { measure: Measure::Strain(i), target: Target::Value(target) }
    }

    /// A prescribed stress component reaching `target`.
    pub const fn stress(i: usize, target: f64) -> Self {
        Self { measure: Measure::Stress(i), target: Target::Value(target) }
    }

    /// A measure held at its value at the start of the stage.
    pub const fn hold(measure: Measure) -> Self {
        Self { measure, target: Target::Hold }
    }

    /// The value the measure reaches at the end of a stage that starts at `start`.
    pub fn end(&self, start: f64) -> f64 {
        match self.target {
            Target::Value(v) => v,
            Target::Hold => start,
        }
    }
}

/// A symmetric tensor the path control works on: the plane's `(11, 22, 12)` or space's
/// `(11, 22, 33, 12, 13, 23)`.
pub(crate) trait Space: Tensor {
    /// The number of independent components.
    const N: usize;
    /// The number of normal components.
    const NORMAL: usize;
    /// Component `i`.
    fn get(&self, i: usize) -> f64;
    /// Sets component `i`.
    fn set(&mut self, i: usize, v: f64);
    /// `dS_i/dG_j` of a tangent.
    fn entry(t: &Self::Tangent, i: usize, j: usize) -> f64;
    /// `det(I + 2G)`.
    fn det_c(&self) -> f64;
    /// Whether `C = I + 2G` is positive definite and every `|G_ij| ≤`
    /// [`MAX_STRAIN_COMPONENT`].
    fn admissible(&self) -> bool;
}

impl Space for Sym2 {
    const N: usize = 3;
    const NORMAL: usize = 2;

    fn get(&self, i: usize) -> f64 {
        match i {
            0 => self.xx,
            1 => self.yy,
            _ => self.xy,
        }
    }

    fn set(&mut self, i: usize, v: f64) {
        match i {
            0 => self.xx = v,
            1 => self.yy = v,
            _ => self.xy = v,
        }
    }

    fn entry(t: &[[f64; 3]; 3], i: usize, j: usize) -> f64 {
        t[i][j]
    }

    fn det_c(&self) -> f64 {
        (1.0 + 2.0 * self.xx) * (1.0 + 2.0 * self.yy) - 4.0 * self.xy * self.xy
    }

    fn admissible(&self) -> bool {
        let (c11, c22, c12) = (1.0 + 2.0 * self.xx, 1.0 + 2.0 * self.yy, 2.0 * self.xy);
        let in_range = [self.xx, self.yy, self.xy].iter().all(|v| v.abs() <= MAX_STRAIN_COMPONENT);
        self.is_finite() && in_range && c11 > 0.0 && c11 * c22 - c12 * c12 > 0.0
    }
}

impl Space for Sym3 {
    const N: usize = 6;
    const NORMAL: usize = 3;

    fn get(&self, i: usize) -> f64 {
        self.components()[i]
    }

    fn set(&mut self, i: usize, v: f64) {
        let mut c = self.components();
        c[i] = v;
        *self = Sym3::new(c);
    }

    fn entry(t: &[[f64; 6]; 6], i: usize, j: usize) -> f64 {
        t[i][j]
    }

    fn det_c(&self) -> f64 {
        self.stretch_determinant()
    }

    fn admissible(&self) -> bool {
        self.is_deformation() && self.components().iter().all(|v| v.abs() <= MAX_STRAIN_COMPONENT)
    }
}

/// The value of a measure at strain `g` and stress `s`.
pub(crate) fn measure<T: Space>(m: Measure, g: &T, s: &T) -> f64 {
    match m {
        Measure::Strain(i) => g.get(i),
        Measure::Stress(i) => s.get(i),
        Measure::Cauchy(c) => {
            let j = g.det_c().sqrt();
            (0..T::NORMAL).map(|i| c[i] * (1.0 + 2.0 * g.get(i)) * s.get(i)).sum::<f64>() / j
        }
        Measure::Volume => g.det_c().sqrt(),
    }
}

/// `d m / d G_j` at `g`, `s`, with `tangent = dS/dG`, for the unknown components `j`.
fn measure_gradient<T: Space>(
    m: Measure,
    g: &T,
    s: &T,
    tangent: &T::Tangent,
    columns: &[usize],
) -> [f64; 6] {
    let mut d = [0.0; 6];
    match m {
        Measure::Strain(i) => {
            for (b, &j) in columns.iter().enumerate() {
                d[b] = if i == j { 1.0 } else { 0.0 };
            }
        }
        Measure::Stress(i) => {
            for (b, &j) in columns.iter().enumerate() {
                d[b] = T::entry(tangent, i, j);
            }
        }
        Measure::Cauchy(c) => {
            // σ = Σ c_i λ_i² S_ii / J with λ_i² = 1 + 2G_ii and ∂ln J/∂G_jj = 1/λ_j².
            let value = measure(m, g, s);
            let j_vol = g.det_c().sqrt();
            for (b, &j) in columns.iter().enumerate() {
                let mut dj: f64 = (0..T::NORMAL)
                    .map(|i| c[i] * (1.0 + 2.0 * g.get(i)) * T::entry(tangent, i, j))
                    .sum::<f64>()
                    / j_vol;
                if j < T::NORMAL {
                    dj += (2.0 * c[j] * s.get(j)) / j_vol - value / (1.0 + 2.0 * g.get(j));
                }
                d[b] = dj;
            }
        }
        Measure::Volume => {
            let j_vol = g.det_c().sqrt();
            for (b, &j) in columns.iter().enumerate() {
                d[b] = if j < T::NORMAL { j_vol / (1.0 + 2.0 * g.get(j)) } else { 0.0 };
            }
        }
    }
    d
}

/// What the path control needs of a material point: its converged strain and stress, trial
/// steps from the converged states, the consistent tangent of the pending trial, and a way to
/// keep a converged step.
pub(crate) trait Driven {
    /// The strain and stress tensor of the dimension.
    type T: Space;
    /// The converged strain.
    fn strain(&self) -> Self::T;
    /// The converged stress.
    fn stress(&self) -> Self::T;
    /// Steps every direction from the converged states to `g`, into the trial states.
    fn trial(&mut self, g: &Self::T) -> Result<Homogenized<Self::T>, MaterialError>;
    /// `dS/dG` of the update from the converged states to the trial states, at `g`.
    fn tangent(&self, g: &Self::T) -> <Self::T as Tensor>::Tangent;
    /// Halvings of a failing step before the stage gives up.
    fn max_cuts(&self) -> usize;
    /// Keeps the pending trial at `g` as the new converged state and records it.
    fn commit(&mut self, g: &Self::T, h: &Homogenized<Self::T>);
    /// Records the per-direction snapshot of the converged state.
    fn snapshot(&mut self);
}

/// A path stage as the control runs it.
pub(crate) struct Path<'s, T> {
    /// One condition per strain component.
    pub conditions: &'s [Condition],
    /// The largest increment of any strain component per step.
    pub max_step: f64,
    /// Sorted, distinct fractions of the stage in `(0, 1]` at which snapshots are taken.
    pub snapshots: &'s [f64],
    /// A stop: a function of the strain and stress that is negative before the stop and
    /// `≥ 0` once it is met, with the scale of its values. The stage ends where it is zero.
    pub stop: Option<StopFn<'s, T>>,
}

/// Why a mixed stage stalled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stall {
    /// A converged step's progress fell below the floor.
    ShortStep {
        /// The path parameter the step reached.
        t_to: f64,
        /// Its increment of `t` over the stage's nominal step.
        t_progress: f64,
        /// Its largest strain increment over `max_step`.
        strain_progress: f64,
        /// The floor `0.5^max_cuts` both fell below.
        floor: f64,
    },
    /// The strain travelled further than the stage's bound ([`stage_travel`]).
    Travel {
        /// The stage's strain travel so far (the sum over its steps of the largest
        /// component increment).
        travel: f64,
        /// The bound.
        bound: f64,
    },
}

impl std::fmt::Display for Stall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Stall::ShortStep { t_to, t_progress, strain_progress, floor } => write!(
                f,
                "the step to t = {t_to} moved t by {t_progress:.3e} of the nominal step and \
                 the strain by {strain_progress:.3e} of max_step, both below \
                 0.5^max_cuts = {floor:e}"
            ),
            Stall::Travel { travel, bound } => write!(
                f,
                "the strain travelled {travel:.4} in total, more than the {bound} that \
                 monotone components within |G| <= {MAX_STRAIN_COMPONENT} need"
            ),
        }
    }
}

/// How a path stage failed in the control itself, the same in the plane and in space.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// The Newton iteration of a step did not converge, even after `max_cuts` halvings of the
    /// step.
    #[error(
        "stage {stage}, step {step}: the stage's conditions did not converge (t {t_from} -> \
         {t_to}, after {cuts} halvings of the step): {reason}, residual {residual:e} {unit}"
    )]
    NotConverged {
        /// Index of the stage.
        stage: usize,
        /// The global step number (1-based).
        step: usize,
        /// The path parameter of the converged state.
        t_from: f64,
        /// The path parameter of the last attempt.
        t_to: f64,
        /// Halvings tried (the point's `max_cuts`).
        cuts: usize,
        /// Why the last attempt failed.
        reason: &'static str,
        /// The smallest residual of the last attempt (its largest weighted component).
        residual: f64,
        /// The stress unit of the residual (N/m in the plane, Pa in space).
        unit: &'static str,
    },
    /// A stage stopped making progress: a converged step moved neither the path parameter
    /// nor any strain component by `0.5^max_cuts` of its unit (the nominal step, `max_step`),
    /// or the strain travelled further than any admissible path needs ([`stage_travel`]).
    #[error(
        "stage {stage}, step {step}: the stage stalled at t = {t_from} of 1 ({why}); its \
         conditions are still {gap:e} {unit} from their targets (a target beyond what the \
         material can reach?)"
    )]
    Stalled {
        /// Index of the stage.
        stage: usize,
        /// The global step number (1-based) of the step that was refused.
        step: usize,
        /// The path parameter of the last converged state.
        t_from: f64,
        /// What stalled, with its numbers.
        why: Stall,
        /// The largest (weighted) distance of a condition at the last converged state from its
        /// target at the end of the stage.
        gap: f64,
        /// The stress unit of the gap.
        unit: &'static str,
    },
}

impl PathError {
    /// The stage the error is about.
    pub fn stage(&self) -> usize {
        match self {
            PathError::NotConverged { stage, .. } | PathError::Stalled { stage, .. } => *stage,
        }
    }
}

/// A path failure sorted for a dimension's error type: the control's own errors, complete,
/// and the rest with what the dimension needs to describe them.
pub(crate) enum Failed<T> {
    /// Complete.
    Path(PathError),
    /// A direction's update failed at the guess `g` after `cuts` halvings.
    Law { source: MaterialError, g: T, t_from: f64, t_to: f64, cuts: usize },
    /// A guess that is not a deformation.
    Kinematics(KinematicsError),
    /// The stage ended without meeting its stop.
    StopNotReached,
}

impl<T> PathFailure<T> {
    /// Sorts the failure of stage `stage` at global step `step`, residuals in `unit`.
    pub(crate) fn sort(self, stage: usize, step: usize, unit: &'static str) -> Failed<T> {
        match self {
            PathFailure::Step { attempt, t_from, t_to, cuts } => match attempt {
                Attempt::Law(source, g) => Failed::Law { source, g, t_from, t_to, cuts },
                Attempt::Kinematics(source) => Failed::Kinematics(source),
                Attempt::Newton { reason, residual } => Failed::Path(PathError::NotConverged {
                    stage,
                    step,
                    t_from,
                    t_to,
                    cuts,
                    reason,
                    residual,
                    unit,
                }),
            },
            PathFailure::Stalled { t_from, why, gap } => {
                Failed::Path(PathError::Stalled { stage, step, t_from, why, gap, unit })
            }
            PathFailure::StopNotReached => Failed::StopNotReached,
        }
    }
}

/// A failed attempt of one mixed step.
pub(crate) enum Attempt<T> {
    /// A direction's update failed at the guess `g`.
    Law(MaterialError, T),
    /// The guess is not a deformation.
    Kinematics(KinematicsError),
    /// The Newton iteration did not converge.
    Newton { reason: &'static str, residual: f64 },
}

/// How a path stage failed; each dimension turns it into its error type.
pub(crate) enum PathFailure<T> {
    /// The last attempt of a step failed after `cuts` halvings.
    Step { attempt: Attempt<T>, t_from: f64, t_to: f64, cuts: usize },
    /// The stage stopped making progress.
    Stalled { t_from: f64, why: Stall, gap: f64 },
    /// The stage reached its end without meeting its stop; the stop function's value there.
    StopNotReached,
}

/// A path stage's line: its conditions split into the prescribed strain components and the
/// rest, their values at the stage's start, and the tolerance of its residuals.
struct Line<'s, T> {
    conditions: &'s [Condition],
    g0: T,
    known: Vec<usize>,
    unknown: Vec<usize>,
    /// The conditions that are not prescribed strains, in stage order.
    rows: Vec<Condition>,
    /// Their values at the start of the stage.
    start: Vec<f64>,
    /// Their values at the end of the stage.
    end: Vec<f64>,
    /// The weight of each row's residual in the norm (1, or the modulus for a volume).
    weight: Vec<f64>,
    tol: f64,
}

impl<'s, T: Space> Line<'s, T> {
    /// The rows' targets at `t` (the end of the stage is its target exactly, not a rounded
    /// sum).
    fn targets_at(&self, t: f64) -> [f64; 6] {
        let mut out = [0.0; 6];
        for (a, (&v0, &v1)) in self.start.iter().zip(&self.end).enumerate() {
            out[a] = if t == 1.0 { v1 } else { v0 + t * (v1 - v0) };
        }
        out
    }

    /// `from` with the prescribed components at their values at `t`.
    fn strain_at(&self, t: f64, from: &T) -> T {
        let mut g = *from;
        for c in self.conditions {
            if let Measure::Strain(i) = c.measure {
                let a = self.g0.get(i);
                let b = c.end(a);
                let v = if t == 1.0 { b } else { a + t * (b - a) };
                g.set(i, v);
            }
        }
        g
    }

    /// The largest weighted distance of a row's value at `(g, s)` from its end target.
    fn gap(&self, g: &T, s: &T) -> f64 {
        self.rows
            .iter()
            .zip(&self.end)
            .zip(&self.weight)
            .map(|((c, &v1), &w)| w * (measure(c.measure, g, s) - v1).abs())
            .fold(0.0, f64::max)
    }
}

/// Runs one path stage on `point`. The conditions must have been validated: one per
/// component, the prescribed strains distinct, as many other conditions as free components.
pub(crate) fn run_path<D: Driven>(
    point: &mut D,
    path: &Path<'_, D::T>,
) -> Result<(), PathFailure<D::T>> {
    let n = D::T::N;
    let g0 = point.strain();
    let s0 = point.stress();
    let mut known = Vec::new();
    let mut rows = Vec::new();
    for c in path.conditions {
        match c.measure {
            Measure::Strain(i) => known.push(i),
            _ => rows.push(*c),
        }
    }
    let unknown: Vec<usize> = (0..n).filter(|i| !known.contains(i)).collect();
    let start: Vec<f64> = rows.iter().map(|c| measure(c.measure, &g0, &s0)).collect();
    let end: Vec<f64> = rows.iter().zip(&start).map(|(c, &a)| c.end(a)).collect();
    let mut next_snapshot = 0;

    // The nominal step from the strain-controlled components; a stage whose loaded
    // components are all stress-controlled has the whole stage as its nominal step, and the
    // predictor sizes its steps to the strain bound.
    let largest = path
        .conditions
        .iter()
        .filter_map(|c| match c.measure {
            Measure::Strain(i) => Some((c.end(g0.get(i)) - g0.get(i)).abs()),
            _ => None,
        })
        .fold(0.0, f64::max);
    let nominal = 1.0 / (largest / path.max_step).ceil().max(1.0);
    let mut dt = nominal;
    let mut t = 0.0;
    let mut tangent = point.tangent(&g0);
    let modulus = (0..n).map(|i| D::T::entry(&tangent, i, i).abs()).fold(0.0, f64::max);
    // Stress-like conditions are measured against the stress scale; a volume condition
    // counts as a stress through the modulus (a strain error times the stiffness).
    let weight: Vec<f64> =
        rows.iter().map(|c| if c.measure == Measure::Volume { modulus } else { 1.0 }).collect();
    let stress_scale = end
        .iter()
        .zip(&start)
        .zip(&weight)
        .map(|((&b, &a), &w)| w * b.abs().max(a.abs()))
        .fold(modulus * path.max_step, f64::max);
    let line = Line {
        conditions: path.conditions,
        g0,
        known,
        unknown,
        rows,
        start,
        end,
        weight,
        tol: NEWTON_TOL * stress_scale,
    };
    // The progress floor: a converged step must move t by `floor · nominal` or a strain
    // component by `floor · max_step`.
    let floor = 0.5f64.powi(point.max_cuts().min(60) as i32);
    let bound = stage_travel(n);
    let mut travel = 0.0;
    let mut stop_from = path.stop.map(|(f, _)| f(&g0, &s0));

    while t < 1.0 {
        let mut cuts = 0;
        let mut resized = 0;
        loop {
            let mut t_to = (t + dt).min(1.0);
            if let Some(&s) = path.snapshots.get(next_snapshot) {
                t_to = t_to.min(s);
            }
            let from = point.strain();
            let targets = line.targets_at(t_to);
            let mut g_guess = line.strain_at(t_to, &from);
            if let Some((dx_max, g)) = predict(point, &line, &tangent, g_guess, &targets) {
                if dx_max > path.max_step && resized < MAX_RESIZE {
                    // Shrink the step so that the predicted increment fits, then retry.
                    dt = (t_to - t) * 0.9 * path.max_step / dx_max;
                    resized += 1;
                    continue;
                }
                g_guess = g;
            }
            match solve_step(point, &line, g_guess, &targets, Some(path.max_step)) {
                Ok((g, h, j)) => {
                    let moved = (0..n).map(|i| (g.get(i) - from.get(i)).abs()).fold(0.0, f64::max);
                    // A step cut short by the end of the stage or a snapshot is exempt: there
                    // are finitely many of those.
                    let at_mark = t_to == 1.0 || path.snapshots.get(next_snapshot) == Some(&t_to);
                    let (t_progress, strain_progress) =
                        ((t_to - t) / nominal, moved / path.max_step);
                    let why = if t_progress < floor && strain_progress < floor && !at_mark {
                        Some(Stall::ShortStep { t_to, t_progress, strain_progress, floor })
                    } else if travel + moved > bound {
                        Some(Stall::Travel { travel: travel + moved, bound })
                    } else {
                        None
                    };
                    if let Some(why) = why {
                        let gap = line.gap(&point.strain(), &point.stress());
                        return Err(PathFailure::Stalled { t_from: t, why, gap });
                    }
                    if let (Some((f, scale)), Some(v_from)) = (path.stop, stop_from) {
                        let v_to = f(&g, &h.stress);
                        if v_to >= 0.0 {
                            let (g, h, _) = stop_exactly(
                                point,
                                &line,
                                &tangent,
                                (f, scale),
                                (t, v_from),
                                (t_to, v_to),
                            )?;
                            point.commit(&g, &h);
                            return Ok(());
                        }
                        stop_from = Some(v_to);
                    }
                    travel += moved;
                    point.commit(&g, &h);
                    tangent = j;
                    t = t_to;
                    if path.snapshots.get(next_snapshot) == Some(&t) {
                        point.snapshot();
                        next_snapshot += 1;
                    }
                    dt = (2.0 * dt).min(nominal);
                    break;
                }
                Err(_) if cuts < point.max_cuts() => {
                    dt = 0.5 * (t_to - t);
                    cuts += 1;
                }
                Err(attempt) => {
                    return Err(PathFailure::Step { attempt, t_from: t, t_to, cuts });
                }
            }
        }
    }
    match stop_from {
        Some(_) => Err(PathFailure::StopNotReached),
        None => Ok(()),
    }
}

/// The predictor: the tangent of the last converged step, `J_uu Δx = Δc* − J_uk Δg`, from the
/// guess `g` (prescribed components at their targets, the others at the converged values).
/// Returns the largest predicted increment and the predicted strain, or `None` where the
/// block is singular.
fn predict<D: Driven>(
    point: &D,
    line: &Line<'_, D::T>,
    tangent: &<D::T as Tensor>::Tangent,
    mut g: D::T,
    targets: &[f64; 6],
) -> Option<(f64, D::T)> {
    let unknown = &line.unknown;
    if unknown.is_empty() {
        return Some((0.0, g));
    }
    let (g_c, s_c) = (point.strain(), point.stress());
    let mut rhs = [0.0; 6];
    let mut block = [[0.0; 6]; 6];
    for (a, c) in line.rows.iter().enumerate() {
        let d_known = measure_gradient(c.measure, &g_c, &s_c, tangent, &line.known);
        let d_unknown = measure_gradient(c.measure, &g_c, &s_c, tangent, unknown);
        rhs[a] = targets[a] - measure(c.measure, &g_c, &s_c);
        for (b, &j) in line.known.iter().enumerate() {
            rhs[a] -= d_known[b] * (g.get(j) - g_c.get(j));
        }
        block[a][..unknown.len()].copy_from_slice(&d_unknown[..unknown.len()]);
    }
    let dx = solve_small(unknown.len(), block, rhs)?;
    let largest = dx.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for (a, &i) in unknown.iter().enumerate() {
        g.set(i, g_c.get(i) + dx[a]);
    }
    Some((largest, g))
}

type Solved<T> = (T, Homogenized<T>, <T as Tensor>::Tangent);

/// Newton on the residuals of the line's conditions over its unknown components from the
/// guess `g`, with a backtracking line search, admissibility of every iterate and (when
/// given) the increment bound. Leaves the trial states at the solution and returns it with
/// its stress and tangent.
fn solve_step<D: Driven>(
    point: &mut D,
    line: &Line<'_, D::T>,
    mut g: D::T,
    targets: &[f64; 6],
    max_step: Option<f64>,
) -> Result<Solved<D::T>, Attempt<D::T>> {
    let unknown = &line.unknown;
    if !g.admissible() {
        return Err(Attempt::Kinematics(KinematicsError::NonPositiveJacobian { det: g.det_c() }));
    }
    let residual = |g: &D::T, h: &Homogenized<D::T>| -> ([f64; 6], f64) {
        let mut r = [0.0; 6];
        let mut norm = 0.0f64;
        for (a, c) in line.rows.iter().enumerate() {
            r[a] = measure(c.measure, g, &h.stress) - targets[a];
            norm = norm.max(line.weight[a] * r[a].abs());
        }
        (r, norm)
    };
    let mut h = point.trial(&g).map_err(|e| Attempt::Law(e, g))?;
    let (mut r, mut norm) = residual(&g, &h);
    let mut iterations = 0;
    while norm > line.tol {
        if iterations == MAX_NEWTON {
            return Err(Attempt::Newton { reason: "iteration limit", residual: norm });
        }
        iterations += 1;
        let j = point.tangent(&g);
        let mut block = [[0.0; 6]; 6];
        for (a, c) in line.rows.iter().enumerate() {
            let d = measure_gradient(c.measure, &g, &h.stress, &j, unknown);
            block[a][..unknown.len()].copy_from_slice(&d[..unknown.len()]);
        }
        let Some(dx) = solve_small(unknown.len(), block, r.map(|v| -v)) else {
            return Err(Attempt::Newton { reason: "singular tangent", residual: norm });
        };
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..MAX_BACKTRACK {
            let mut g_new = g;
            for (a, &i) in unknown.iter().enumerate() {
                g_new.set(i, g.get(i) + lambda * dx[a]);
            }
            if g_new.admissible() {
                if let Ok(h_new) = point.trial(&g_new) {
                    let (r_new, norm_new) = residual(&g_new, &h_new);
                    if norm_new < norm {
                        (g, h, r, norm) = (g_new, h_new, r_new, norm_new);
                        accepted = true;
                        break;
                    }
                }
            }
            lambda *= 0.5;
        }
        if !accepted {
            // Leave the trial states consistent with the best iterate before failing.
            let _ = point.trial(&g);
            return Err(Attempt::Newton {
                reason: "no descent along the Newton step",
                residual: norm,
            });
        }
    }
    if let Some(max_step) = max_step {
        let from = point.strain();
        for &i in unknown {
            if (g.get(i) - from.get(i)).abs() > max_step * (1.0 + 1e-9) {
                return Err(Attempt::Newton {
                    reason: "the solution moved a strain component by more than max_step",
                    residual: norm,
                });
            }
        }
    }
    let j = point.tangent(&g);
    Ok((g, h, j))
}

/// A stop: its function of the strain and stress, and the scale of its values.
type StopFn<'s, T> = (&'s dyn Fn(&T, &T) -> f64, f64);

/// Finds the path parameter of a stop inside the converged step `(t_from, t_to]`, whose stop
/// function changes sign, by Brent's method (each evaluation a mixed step from the converged
/// state with the converged tangent's predictor), and leaves the trial states there.
fn stop_exactly<D: Driven>(
    point: &mut D,
    line: &Line<'_, D::T>,
    tangent: &<D::T as Tensor>::Tangent,
    (f, scale): StopFn<'_, D::T>,
    (t_from, v_from): (f64, f64),
    (t_to, v_to): (f64, f64),
) -> Result<Solved<D::T>, PathFailure<D::T>> {
    let solve_at = |point: &mut D, t: f64| -> Result<Solved<D::T>, PathFailure<D::T>> {
        let targets = line.targets_at(t);
        let mut g = line.strain_at(t, &point.strain());
        if let Some((_, predicted)) = predict(point, line, tangent, g, &targets) {
            g = predicted;
        }
        solve_step(point, line, g, &targets, None).map_err(|attempt| PathFailure::Step {
            attempt,
            t_from,
            t_to: t,
            cuts: 0,
        })
    };
    let (t_stop, _) = brent(
        |t| solve_at(point, t).map(|(g, h, _)| f(&g, &h.stress)),
        t_from,
        v_from,
        t_to,
        v_to,
        STOP_TOL * scale,
        200,
    )?;
    solve_at(point, t_stop)
}
