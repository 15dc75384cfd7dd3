//! The fit configuration (`FIT.toml`, every key documented in `docs/calibration.md`): the
//! material and grid of the simulations, which parameters are free, their bounds and ties, and
//! the settings of the least-squares iteration.

use std::path::Path;

use gma_law::Param;
use gma_scene::{Scene, SceneError};
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use gma_scene::nearest;

/// The parameters fitted when `fit.free` is not given: those the oedometer sees best (the
/// compression stiffness, the damage length, the compression plasticity, the Duffing factor
/// and the tangential stiffness).
pub const DEFAULT_FREE: [Param; 6] =
    [Param::KC, Param::BC, Param::SigmaC, Param::SigmaCc, Param::KNn, Param::KTau];

/// Default number of starts of the multi-start.
pub const DEFAULT_STARTS: usize = 6;
/// Default largest strain step of the simulations (finer than a scene's default: the KFS
/// tests reach strains of a few percent only).
pub const DEFAULT_MAX_STEP: f64 = 2e-4;
/// Default scale of the robust losses, in void ratio: residuals well above it count
/// linearly rather than quadratically.
pub const DEFAULT_F_SCALE: f64 = 2e-3;
/// Default iteration cap of each start.
pub const DEFAULT_MAX_ITERATIONS: usize = 60;
/// Default tolerances (the values of SciPy's `least_squares`; `xtol` and `gtol` are tests of
/// stationarity here, see `docs/calibration.md`).
pub const DEFAULT_TOLERANCE: f64 = 1e-8;
/// Default statistical tolerance: a step, or a Gauss–Newton promise, below 1 % of the noise
/// level `s²` (one residual's share of the sum of squares) is a change the data cannot see.
pub const DEFAULT_STAT_TOL: f64 = 0.01;
/// Default finite-difference step, in the fitted coordinate (`ln p`, or `p` over its scale).
pub const DEFAULT_DIFF_STEP: f64 = 1e-6;
/// Default threshold of the outlier flag, in standard deviations.
pub const DEFAULT_OUTLIER_THRESHOLD: f64 = 4.0;

/// Whether a parameter can be fitted: every one but the grain-pair distance `L`, which the
/// others can compensate exactly (scaling `L` by `a`, the stiffnesses by `1/a²`, lengths by `a`
/// and thresholds by `1/a` gives the same stress), so no data can ever determine it.
pub fn fittable(p: Param) -> bool {
    p != Param::L
}

/// How residuals are weighted (SciPy's `least_squares` losses, with `z = (r/f_scale)²`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// `ρ(z) = z`: ordinary least squares.
    Linear,
    /// `ρ(z) = 2(√(1 + z) − 1)`: quadratic for small residuals, linear for large ones.
    SoftL1,
    /// `ρ(z) = z` for `z ≤ 1`, `2√z − 1` beyond.
    Huber,
}

impl Loss {
    /// Every loss.
    pub const ALL: [Loss; 3] = [Loss::Linear, Loss::SoftL1, Loss::Huber];

    /// The name used in `FIT.toml`.
    pub fn name(self) -> &'static str {
        match self {
            Loss::Linear => "linear",
            Loss::SoftL1 => "soft_l1",
            Loss::Huber => "huber",
        }
    }

    /// `ρ(z)`, `ρ'(z)` and `ρ''(z)`.
    pub fn rho(self, z: f64) -> [f64; 3] {
        match self {
            Loss::Linear => [z, 1.0, 0.0],
            Loss::SoftL1 => {
                let t = 1.0 + z;
                [2.0 * (t.sqrt() - 1.0), 1.0 / t.sqrt(), -0.5 / (t * t.sqrt())]
            }
            Loss::Huber => {
                if z <= 1.0 {
                    [z, 1.0, 0.0]
                } else {
                    let s = z.sqrt();
                    [2.0 * s - 1.0, 1.0 / s, -0.5 / (z * s)]
                }
            }
        }
    }
}

/// Bounds on a free parameter, in its SI unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// The parameter.
    pub param: Param,
    /// The lower bound.
    pub lower: f64,
    /// The upper bound.
    pub upper: f64,
}

/// A parameter that moves with a free one in the ratio of their start values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tie {
    /// The tied (not free) parameter.
    pub param: Param,
    /// The free parameter it follows.
    pub target: Param,
}

/// A fit: the base scene (material = start values and fixed values, geometry, grid, effects,
/// solver settings; its stages and e₀ are replaced by the data's) and the fit settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitConfig {
    /// The base scene.
    pub base: Scene,
    /// The free parameters, in order.
    pub free: Vec<Param>,
    /// Bounds on free parameters.
    pub bounds: Vec<Bound>,
    /// Tied parameters.
    pub ties: Vec<Tie>,
    /// Number of starts (the first is the material's values).
    pub starts: usize,
    /// Seed of the other starts.
    pub seed: u64,
    /// Largest strain step of every stage.
    pub max_step: f64,
    /// The loss.
    pub loss: Loss,
    /// Scale of the robust losses (void ratio).
    pub f_scale: f64,
    /// Iteration cap of each start.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction (`ftol`, not
    /// converged unless the point it reaches is stationary).
    pub ftol: f64,
    /// Stop when an accepted step lowers the sum of squares by less than this fraction of the
    /// noise level `s² = SSR / (m − n)` (`noise`, not converged unless the point it reaches is
    /// stationary); converged when the Gauss–Newton step promises less than this times `s²`.
    pub stat_tol: f64,
    /// Converged when the Gauss–Newton step is shorter than this in every fitted coordinate
    /// (unit-free: `ln p`, or `p` over its scale); stopped (`xtol`) when no damped step longer
    /// than this lowers the cost.
    pub xtol: f64,
    /// Converged when the residual's cosine with the span of the free Jacobian columns (the
    /// scaled projected gradient) is below this.
    pub gtol: f64,
    /// Finite-difference step in the fitted coordinates.
    pub diff_step: f64,
    /// Points whose studentized residual exceeds this are flagged as outliers.
    pub outlier_threshold: f64,
    /// The initial void ratio for data without a `void_ratio` column.
    pub initial_void_ratio: Option<f64>,
}

/// The keys of each table of `FIT.toml` that `gma-fit` reads itself.
const TOP_KEYS: [&str; 8] =
    ["dimension", "material", "geometry", "grid", "effects", "solver", "data", "fit"];
const FIT_KEYS: [&str; 15] = [
    "free",
    "starts",
    "seed",
    "max_step",
    "loss",
    "f_scale",
    "max_iterations",
    "ftol",
    "stat_tol",
    "xtol",
    "gtol",
    "diff_step",
    "outlier_threshold",
    "bounds",
    "tie",
];
const DATA_KEYS: [&str; 1] = ["initial_void_ratio"];

fn unknown(path: &str, key: &str, valid: &[&str]) -> SceneError {
    let join = |k: &str| if path.is_empty() { k.to_owned() } else { format!("{path}.{k}") };
    SceneError::UnknownKey {
        key: join(key),
        suggestion: nearest(key, valid).map(join),
        valid: valid.join(", "),
    }
}

fn only(path: &str, table: &Table, valid: &[&str]) -> Result<(), SceneError> {
    match table.keys().find(|k| !valid.contains(&k.as_str())) {
        Some(k) => Err(unknown(path, k, valid)),
        None => Ok(()),
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn wrong(key: &str, v: &Value, expected: &str) -> SceneError {
    SceneError::WrongType {
        key: key.to_owned(),
        value: v.to_string(),
        found: type_name(v),
        expected: expected.to_owned(),
    }
}

fn invalid(key: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> SceneError {
    SceneError::Invalid { key: key.to_owned(), value: value.to_string(), expected: expected.into() }
}

fn number(key: &str, v: &Value, expected: &str) -> Result<f64, SceneError> {
    match v {
        Value::Float(x) if x.is_finite() => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        Value::Float(x) => Err(invalid(key, x, format!("a finite number: {expected}"))),
        other => Err(wrong(key, other, &format!("a number: {expected}"))),
    }
}

fn integer(key: &str, v: &Value, expected: &str) -> Result<u64, SceneError> {
    match v {
        Value::Integer(i) if *i >= 0 => Ok(*i as u64),
        Value::Integer(i) => Err(invalid(key, i, format!("a non-negative integer: {expected}"))),
        other => Err(wrong(key, other, &format!("an integer: {expected}"))),
    }
}

/// The parameter of a name in a key or value, or an error naming the nearest one.
fn param_named(key: &str, name: &str, quoted: bool) -> Result<Param, SceneError> {
    let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
    Param::from_name(name).ok_or_else(|| {
        let shown = if quoted { format!("\"{name}\"") } else { name.to_owned() };
        invalid(
            key,
            shown,
            match nearest(name, &names) {
                Some(n) => {
                    format!("a parameter name (did you mean \"{n}\"?): one of {}", names.join(", "))
                }
                None => format!("a parameter name: one of {}", names.join(", ")),
            },
        )
    })
}

impl FitConfig {
    /// A fit of `base`'s material with every setting at its default.
    pub fn new(base: Scene) -> Self {
        Self {
            base,
            free: DEFAULT_FREE.to_vec(),
            bounds: Vec::new(),
            ties: Vec::new(),
            starts: DEFAULT_STARTS,
            seed: 0,
            max_step: DEFAULT_MAX_STEP,
            loss: Loss::Linear,
            f_scale: DEFAULT_F_SCALE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            ftol: DEFAULT_TOLERANCE,
            stat_tol: DEFAULT_STAT_TOL,
            xtol: DEFAULT_TOLERANCE,
            gtol: DEFAULT_TOLERANCE,
            diff_step: DEFAULT_DIFF_STEP,
            outlier_threshold: DEFAULT_OUTLIER_THRESHOLD,
            initial_void_ratio: None,
        }
    }

    /// Reads a fit configuration file.
    ///
    /// # Errors
    /// [`SceneError::Io`] when it cannot be read, else as [`FitConfig::from_toml`].
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, SceneError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text)
    }

    /// Reads a fit configuration from TOML text. `[material]`, `[geometry]`, `[grid]`,
    /// `[effects]` and `[solver]` are read by the scene reader, with the scene's keys and
    /// messages (`docs/scenes.md`); `[data]` and `[fit]` are the fit's own.
    ///
    /// # Errors
    /// A [`SceneError`] naming the key, the value and what was expected.
    pub fn from_toml(text: &str) -> Result<Self, SceneError> {
        let table: Table = text
            .parse()
            .map_err(|e: toml::de::Error| SceneError::Syntax { message: e.to_string() })?;
        only("", &table, &TOP_KEYS)?;
        let section = |name: &str| -> Result<Option<&Table>, SceneError> {
            match table.get(name) {
                None => Ok(None),
                Some(Value::Table(t)) => Ok(Some(t)),
                Some(v) => Err(wrong(name, v, "a table")),
            }
        };
        if let Some(m) = section("material")? {
            if m.contains_key("initial_void_ratio") {
                return Err(invalid(
                    "material.initial_void_ratio",
                    m["initial_void_ratio"].to_string(),
                    "no value here: e₀ is the data's first void ratio (for data without a \
                     void_ratio column, give data.initial_void_ratio)",
                ));
            }
        }
        // The scene sections go through the scene reader, with one placeholder stage (the
        // stages are the data's, set by `Problem::new`).
        let mut scene = Table::new();
        scene.insert("name".into(), Value::String("fit".into()));
        let space = matches!(table.get("dimension"), Some(Value::Integer(3)));
        if let Some(d) = table.get("dimension") {
            scene.insert("dimension".into(), d.clone());
        }
        for name in ["material", "geometry", "grid", "effects", "solver"] {
            if let Some(t) = section(name)? {
                scene.insert(name.into(), Value::Table(t.clone()));
            }
        }
        let mut stage = Table::new();
        if space {
            stage.insert("kind".into(), Value::String("oedometric".into()));
            stage.insert("eps1".into(), Value::Float(0.01));
        } else {
            stage.insert("kind".into(), Value::String("load".into()));
            let mut until = Table::new();
            until.insert("strain".into(), Value::Float(0.01));
            stage.insert("until".into(), Value::Table(until));
        }
        scene.insert("stage".into(), Value::Array(vec![Value::Table(stage)]));
        let text = toml::to_string(&scene).map_err(|e| SceneError::Syntax {
            message: format!("the scene sections cannot be written back as TOML: {e}"),
        })?;
        let mut base = Scene::from_toml(&text)?;
        base.output.plots = false;
        base.output.polar = None;
        let mut config = Self::new(base);

        if let Some(d) = section("data")? {
            only("data", d, &DATA_KEYS)?;
            if let Some(v) = d.get("initial_void_ratio") {
                let e0 =
                    number("data.initial_void_ratio", v, "the void ratio e₀ at the first row")?;
                if e0 < 0.0 {
                    return Err(invalid("data.initial_void_ratio", e0, "a void ratio ≥ 0"));
                }
                config.initial_void_ratio = Some(e0);
            }
        }
        if let Some(f) = section("fit")? {
            config.read_fit(f)?;
        }
        config.validate()?;
        Ok(config)
    }

    fn read_fit(&mut self, f: &Table) -> Result<(), SceneError> {
        only("fit", f, &FIT_KEYS)?;
        if let Some(v) = f.get("free") {
            let Value::Array(items) = v else {
                return Err(wrong("fit.free", v, "an array of parameter names"));
            };
            self.free = items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    let key = format!("fit.free[{i}]");
                    match item {
                        Value::String(s) => param_named(&key, s, true),
                        other => Err(wrong(&key, other, "a parameter name (a string)")),
                    }
                })
                .collect::<Result<_, _>>()?;
        }
        let num = |key: &str, expected: &str| -> Result<Option<f64>, SceneError> {
            f.get(key).map(|v| number(&format!("fit.{key}"), v, expected)).transpose()
        };
        let int = |key: &str, expected: &str| -> Result<Option<u64>, SceneError> {
            f.get(key).map(|v| integer(&format!("fit.{key}"), v, expected)).transpose()
        };
        if let Some(n) = int("starts", "the number of starts, ≥ 1")? {
            self.starts = n as usize;
        }
        if let Some(n) = int("seed", "the seed of the random starts")? {
            self.seed = n;
        }
        if let Some(n) = int("max_iterations", "iterations per start, ≥ 1")? {
            self.max_iterations = n as usize;
        }
        if let Some(x) = num("max_step", "the largest strain step, in (0, 0.5)")? {
            self.max_step = x;
        }
        if let Some(x) = num("f_scale", "the scale of the robust loss (void ratio), > 0")? {
            self.f_scale = x;
        }
        for (key, slot) in [
            ("ftol", &mut self.ftol),
            ("stat_tol", &mut self.stat_tol),
            ("xtol", &mut self.xtol),
            ("gtol", &mut self.gtol),
            ("diff_step", &mut self.diff_step),
            ("outlier_threshold", &mut self.outlier_threshold),
        ] {
            if let Some(v) = f.get(key) {
                *slot = number(&format!("fit.{key}"), v, "a number > 0")?;
            }
        }
        if let Some(v) = f.get("loss") {
            let names: Vec<&str> = Loss::ALL.iter().map(|l| l.name()).collect();
            let expected = format!(
                "one of {}",
                names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ")
            );
            let Value::String(s) = v else { return Err(wrong("fit.loss", v, &expected)) };
            self.loss = Loss::ALL.into_iter().find(|l| l.name() == s).ok_or_else(|| {
                invalid(
                    "fit.loss",
                    format!("\"{s}\""),
                    match nearest(s, &names) {
                        Some(n) => format!("{expected} (did you mean \"{n}\"?)"),
                        None => expected.clone(),
                    },
                )
            })?;
        }
        if let Some(v) = f.get("bounds") {
            let Value::Table(t) = v else {
                return Err(wrong("fit.bounds", v, "a table: parameter = [lower, upper]"));
            };
            self.bounds.clear();
            for (name, value) in t {
                let key = format!("fit.bounds.{name}");
                let param = param_named(&key, name, false)?;
                let pair = match value {
                    Value::Array(a) if a.len() == 2 => [
                        number(&format!("{key}[0]"), &a[0], "the lower bound")?,
                        number(&format!("{key}[1]"), &a[1], "the upper bound")?,
                    ],
                    other => {
                        return Err(wrong(&key, other, "an array [lower, upper] of two numbers"));
                    }
                };
                self.bounds.push(Bound { param, lower: pair[0], upper: pair[1] });
            }
        }
        if let Some(v) = f.get("tie") {
            let Value::Table(t) = v else {
                return Err(wrong("fit.tie", v, "a table: parameter = \"free parameter\""));
            };
            self.ties.clear();
            for (name, value) in t {
                let key = format!("fit.tie.{name}");
                let param = param_named(&key, name, false)?;
                let target = match value {
                    Value::String(s) => param_named(&key, s, true)?,
                    other => return Err(wrong(&key, other, "the name of a free parameter")),
                };
                self.ties.push(Tie { param, target });
            }
        }
        Ok(())
    }

    /// Ties every parameter that Table 1 makes proportional to `k_c`
    /// ([`Param::scales_with_k_c`]) to `k_c`, so that fitting `k_c` alone fits a single
    /// factor on all of them ([`gma_law::Params::scaled_to_k_c`]). `k_c` must be free and the
    /// others not.
    pub fn with_k_c_scaling(mut self) -> Self {
        self.ties = Param::ALL
            .into_iter()
            .filter(|p| p.scales_with_k_c() && *p != Param::KC)
            .map(|param| Tie { param, target: Param::KC })
            .collect();
        self
    }

    /// The bounds given for a parameter, if any.
    pub fn bound(&self, p: Param) -> Option<Bound> {
        self.bounds.iter().copied().find(|b| b.param == p)
    }

    /// Checks the settings against each other and the start values (the material's).
    ///
    /// # Errors
    /// A [`SceneError`] naming the key (`fit.free[2]`, `fit.bounds.k_c`, …), the value and
    /// what was expected.
    pub fn validate(&self) -> Result<(), SceneError> {
        let start = &self.base.params;
        if self.free.is_empty() {
            return Err(invalid("fit.free", "[]", "at least one free parameter"));
        }
        for (i, &p) in self.free.iter().enumerate() {
            let key = format!("fit.free[{i}]");
            if !fittable(p) {
                return Err(invalid(
                    &key,
                    format!("\"{p}\""),
                    "a fittable parameter: `l` (the grain-pair distance L) is not one — scaling \
                     L together with the stiffnesses, lengths and thresholds leaves every stress \
                     unchanged, so no data determine it",
                ));
            }
            if self.free[..i].contains(&p) {
                return Err(invalid(&key, format!("\"{p}\""), "each parameter once"));
            }
            let friction = matches!(p, Param::Mu | Param::CTau | Param::Psi);
            if friction && !self.base.effects.tangential_plasticity {
                return Err(invalid(
                    &key,
                    format!("\"{p}\""),
                    "a parameter the simulations use: mu, c_tau and psi act only with \
                     tangential plasticity (`[effects] tangential_plasticity = true`)",
                ));
            }
        }
        let positive = |key: &str, v: f64, what: &str| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(invalid(key, v, what)) }
        };
        if self.starts == 0 || self.starts > 10_000 {
            return Err(invalid("fit.starts", self.starts, "a number of starts in 1..=10000"));
        }
        if self.max_iterations == 0 {
            return Err(invalid("fit.max_iterations", 0, "at least 1 iteration"));
        }
        if !(self.max_step > 0.0 && self.max_step < 0.5) {
            return Err(invalid("fit.max_step", self.max_step, "a strain step in (0, 0.5)"));
        }
        positive("fit.f_scale", self.f_scale, "a scale > 0 (void ratio)")?;
        positive("fit.ftol", self.ftol, "a tolerance > 0")?;
        positive("fit.stat_tol", self.stat_tol, "a tolerance > 0")?;
        positive("fit.xtol", self.xtol, "a tolerance > 0")?;
        positive("fit.gtol", self.gtol, "a tolerance > 0")?;
        positive(
            "fit.outlier_threshold",
            self.outlier_threshold,
            "a number of standard deviations > 0",
        )?;
        if !(self.diff_step > 0.0 && self.diff_step < 0.1) {
            return Err(invalid(
                "fit.diff_step",
                self.diff_step,
                "a finite-difference step in (0, 0.1) of the fitted coordinate",
            ));
        }
        for (i, b) in self.bounds.iter().enumerate() {
            let key = format!("fit.bounds.{}", b.param);
            if self.bounds[..i].iter().any(|c| c.param == b.param) {
                return Err(invalid(&key, "given twice", "one pair of bounds per parameter"));
            }
            let shown = format!("[{}, {}]", b.lower, b.upper);
            if !self.free.contains(&b.param) {
                return Err(invalid(
                    &key,
                    shown,
                    format!("bounds on a free parameter only ({} is not in fit.free)", b.param),
                ));
            }
            if b.lower.is_nan() || b.upper.is_nan() || b.lower >= b.upper {
                return Err(invalid(&key, shown, "lower < upper"));
            }
            let s = b.param.get(start);
            if !(b.lower <= s && s <= b.upper) {
                return Err(invalid(
                    &key,
                    shown,
                    format!(
                        "bounds that contain the start value {} = {s:e} (the material's value)",
                        b.param
                    ),
                ));
            }
            if b.param != Param::SigmaTc && b.lower < 0.0 && !b.param.strictly_positive() {
                return Err(invalid(
                    &key,
                    shown,
                    format!("a lower bound ≥ 0 ({} cannot be negative)", b.param),
                ));
            }
        }
        for &p in &self.free {
            if p.get(start) == 0.0 {
                let finite =
                    self.bound(p).is_some_and(|b| b.lower.is_finite() && b.upper.is_finite());
                if !finite {
                    return Err(invalid(
                        &format!("fit.bounds.{p}"),
                        "none",
                        format!(
                            "finite bounds [lower, upper] for {p}: its start value is 0, so the \
                             bounds give the scale on which it is fitted"
                        ),
                    ));
                }
            }
        }
        for (i, t) in self.ties.iter().enumerate() {
            let key = format!("fit.tie.{}", t.param);
            let shown = format!("\"{}\"", t.target);
            if self.ties[..i].iter().any(|u| u.param == t.param) {
                return Err(invalid(&key, shown, "one tie per parameter"));
            }
            if self.free.contains(&t.param) {
                return Err(invalid(
                    &key,
                    shown,
                    format!("a tie for a parameter that is not free ({} is in fit.free)", t.param),
                ));
            }
            if !fittable(t.param) {
                return Err(invalid(&key, shown, "a fittable parameter (`l` cannot move)"));
            }
            if !self.free.contains(&t.target) {
                return Err(invalid(
                    &key,
                    shown,
                    format!("a free parameter to follow ({} is not in fit.free)", t.target),
                ));
            }
            if t.target.get(start) == 0.0 {
                return Err(invalid(
                    &key,
                    shown,
                    format!(
                        "a target whose start value is not 0 (the tie keeps {} / {})",
                        t.param, t.target
                    ),
                ));
            }
        }
        Ok(())
    }
}
