//! Human-readable text about a scene: numbers without binary noise, what each stage does
//! (for legends and `summary.json`), and the multi-line report of `gma check`.
//!
//! Machine-readable outputs (CSV, JSON, TOML written back) keep the shortest representation
//! that reads back to the same bits; text meant for reading uses [`readable`], which drops the
//! round-off that a computed value carries (Table 1's `σ_c = 0.34 k_c L` is
//! `597720.0000000001` for Masado in `f64`; printed for reading it is `597720`).

use gma_law::{EffectFlags, Param, Specimen};
use gma_solver::{Control, MixedStage, StageKind, Stop};

use crate::Scene;

/// Significant digits of [`readable`]: far more than any input of a scene carries, and few
/// enough to drop the last-bit noise of a product or a unit conversion (about 16 digits).
pub const READABLE_DIGITS: usize = 12;

/// A number for reading: at most [`READABLE_DIGITS`] significant digits, trailing zeros
/// dropped, plain between 1e-4 and 1e7 and in exponent form (`2.93e8`) outside.
pub fn readable(v: f64) -> String {
    readable_to(v, READABLE_DIGITS)
}

/// [`readable`] with at most `digits` (1 to 17) significant digits, for derived values in
/// legends (`σ11 4.391 MPa`, `G = 0.001614`).
pub fn readable_to(v: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    // Round to the digits first, then pick the form from the rounded value.
    let rounded: f64 = format!("{:.*e}", digits - 1, v).parse().unwrap_or(v);
    if (1e-4..1e7).contains(&rounded.abs()) { rounded.to_string() } else { format!("{rounded:e}") }
}

const STRAINS: [&str; 3] = ["G11", "G22", "G12"];
const STRESSES: [&str; 3] = ["S11", "S22", "S12"];

/// What the stop of a piston-driven stage is, for reading.
fn stop_text(stop: Stop) -> String {
    match stop {
        Stop::Strain(g) => format!("G = {}", readable(g)),
        Stop::Sigma22Mpa(s) => format!("σ22 = {} MPa", readable(s)),
        Stop::S22Zero => "S22 = 0".into(),
        Stop::StartFraction(f) => format!("{} % of its starting S22", readable(100.0 * f)),
    }
}

impl Scene {
    /// What stage `k` does, in a few words, for legends and `summary.json`: `load to
    /// G = 0.1`, `unload to S22 = 0`, `mixed: σ11 → 2 MPa, G22 → -0.05, G12 → 0` (each
    /// control's target at the end of the stage; normal stresses as σ = −S/t in MPa,
    /// compression positive, to 4 digits).
    pub fn describe_stage(&self, k: usize) -> String {
        self.stage_text(k, false)
    }

    /// The stage's text; `exact` also gives every stress target in N/m as the scene holds
    /// it (`S11 → -200000 N/m (σ11 4.391 MPa)`), for `gma check`.
    fn stage_text(&self, k: usize, exact: bool) -> String {
        if self.dimension.number() == 3 {
            return match self.solid_stages.get(k) {
                Some(s) => crate::describe_solid_stage(s),
                None => "not in the scene".into(),
            };
        }
        match self.stages.get(k) {
            Some(MixedStage::Oedometric(s)) => {
                let kind = if s.kind == StageKind::Load { "load" } else { "unload" };
                format!("{kind} to {}", stop_text(s.until))
            }
            Some(MixedStage::Path(p)) => {
                let parts: Vec<String> = p
                    .controls
                    .iter()
                    .enumerate()
                    .map(|(i, c)| match *c {
                        Control::Strain(v) => format!("{} → {}", STRAINS[i], readable(v)),
                        Control::Stress(v) if i < 2 => {
                            let sigma = readable_to(-v / self.geometry.thickness / 1e6, 4);
                            let name = &STRESSES[i][1..];
                            if exact {
                                format!(
                                    "{} → {} N/m (σ{name} {sigma} MPa)",
                                    STRESSES[i],
                                    readable(v)
                                )
                            } else {
                                format!("σ{name} → {sigma} MPa")
                            }
                        }
                        Control::Stress(v) => format!("{} → {} N/m", STRESSES[i], readable(v)),
                    })
                    .collect();
                format!("mixed: {}", parts.join(", "))
            }
            None => "not in the scene".into(),
        }
    }

    /// The rest of `gma check`'s report for a scene in space.
    fn check_report_in_space(&self, mut out: Vec<String>) -> Result<String, crate::SceneError> {
        use gma_homogenizer::Grid;
        let grid = self.solid_grid()?;
        let sphere = grid.sphere();
        out.push(format!(
            "grid        sphere: {}, {} reduction ({} computed directions of {}), density {} 1/m",
            match sphere.rule() {
                gma_homogenizer::SphereRule::Lebedev { points } =>
                    format!("Lebedev rule of {points} points"),
                gma_homogenizer::SphereRule::Product { polar, azimuthal } => {
                    format!("Gauss–Legendre × azimuth product rule {polar} × {azimuthal}")
                }
                gma_homogenizer::SphereRule::Given => "directions given in a file".to_owned(),
            },
            crate::reduction_name(sphere.reduction()),
            grid.len(),
            sphere.full_len(),
            readable_to(grid.density(), 6)
        ));
        out.push(format!("effects     {}", effects_text(&self.effects)));
        out.push(format!(
            "solver      at most {} iterations per KKT solve, {} step halvings",
            self.solver.max_iterations, self.solver.max_cuts
        ));
        out.push(format!(
            "geometry    initial void ratio {}",
            readable_to(self.geometry.initial_void_ratio, 6)
        ));
        for (k, s) in self.solid_stages.iter().enumerate() {
            out.push(format!(
                "stage {k:<5} {} (max_step {})",
                crate::describe_solid_stage(s),
                readable(s.max_step)
            ));
        }
        if self.solid_stages.is_empty() {
            out.push("stages      none: the scene describes a material".into());
        }
        let mut outputs = Vec::new();
        if self.output.history {
            outputs.push("history.csv");
        }
        if self.output.plots {
            outputs.push("figures");
        }
        outputs.push("summary.json");
        out.push(format!("output      {}", outputs.join(", ")));
        Ok(out.join("\n"))
    }

    /// The report of `gma check`: one line per aspect of the scene, every number readable.
    ///
    /// # Errors
    /// As [`Scene::grid`].
    pub fn check_report(&self) -> Result<String, crate::SceneError> {
        let mut out = Vec::new();
        let name = match &self.description {
            Some(d) => format!("\"{}\": {d}", self.name),
            None => format!("\"{}\"", self.name),
        };
        out.push(format!("scene       {name}"));
        out.push(format!("material    {}", self.material_text()));
        if self.dimension.number() == 3 {
            return self.check_report_in_space(out);
        }
        let grid = self.grid()?;
        out.push(format!(
            "grid        N_θ = {}, {} reduction ({} computed directions)",
            grid.n_theta(),
            match grid.reduction() {
                gma_homogenizer::Reduction::Full => "no",
                gma_homogenizer::Reduction::Antipodal => "antipodal",
                gma_homogenizer::Reduction::Quadrant => "quadrant",
            },
            grid.len()
        ));
        out.push(format!("effects     {}", effects_text(&self.effects)));
        out.push(format!(
            "solver      at most {} iterations per KKT solve, {} step halvings",
            self.solver.max_iterations, self.solver.max_cuts
        ));
        out.push(format!(
            "geometry    side {} m, thickness {} m, initial void ratio {}",
            readable(self.geometry.side),
            readable_to(self.geometry.thickness, 6),
            readable_to(self.geometry.initial_void_ratio, 6)
        ));
        for k in 0..self.stages.len() {
            let step = match &self.stages[k] {
                MixedStage::Oedometric(s) => s.max_step,
                MixedStage::Path(p) => p.max_step,
            };
            out.push(format!(
                "stage {k:<5} {} (max_step {})",
                self.stage_text(k, true),
                readable(step)
            ));
        }
        let mut outputs = Vec::new();
        if self.output.history {
            outputs.push("history.csv".to_owned());
        }
        if self.output.plots {
            outputs.push("figures".to_owned());
        }
        if let Some(p) = &self.output.polar {
            let fields: Vec<&str> = p.fields.iter().map(|f| f.name()).collect();
            outputs.push(format!(
                "polar snapshots of {} at {} strain level(s) and {} stage fraction(s)",
                fields.join(", "),
                p.strains.len(),
                p.fractions.len()
            ));
        }
        out.push(format!("output      summary.json, {}", outputs.join(", ")));
        Ok(out.join("\n"))
    }

    /// The material in words: the preset and the parameters that differ from it, or every
    /// parameter.
    fn material_text(&self) -> String {
        let base = self.preset.map(Specimen::params);
        let changed: Vec<String> = Param::ALL
            .iter()
            .filter(|p| base.is_none_or(|b| p.get(&b) != p.get(&self.params)))
            .map(|p| format!("{} = {} {}", p.name(), readable(p.get(&self.params)), p.unit()))
            .collect();
        match (self.preset, changed.is_empty()) {
            (Some(s), true) => format!("preset {}, as in Table 1", s.name()),
            (Some(s), false) => format!("preset {} with {}", s.name(), changed.join(", ")),
            (None, _) => changed.join(", "),
        }
    }
}

/// The effects in words: all on, or which are off.
fn effects_text(e: &EffectFlags) -> String {
    let all = [
        ("duffing", e.duffing),
        ("tension_compression", e.tension_compression),
        ("normal_damage", e.normal_damage),
        ("tangential_damage", e.tangential_damage),
        ("plasticity", e.plasticity),
    ];
    let on: Vec<&str> = all.iter().filter(|(_, v)| *v).map(|(n, _)| *n).collect();
    let off: Vec<&str> = all.iter().filter(|(_, v)| !*v).map(|(n, _)| *n).collect();
    match (on.is_empty(), off.is_empty()) {
        (_, true) => "all on (duffing, tension_compression, normal_damage, tangential_damage, \
                      plasticity)"
            .into(),
        (true, _) => "all off: linear elastic springs".into(),
        _ => format!("on: {}; off: {}", on.join(", "), off.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readable_numbers_drop_the_round_off_and_keep_the_digits() {
        // The noisy values of the issue: a k_c multiple, a unit conversion, a fit's stop.
        assert_eq!(readable(0.34 * (0.6 * 2.93e8) * 0.01), "597720");
        assert_eq!(readable(0.002586 * 1e3), "2.586");
        assert_eq!(readable(0.407089 * (1.0 + f64::EPSILON)), "0.407089");
        assert_eq!(readable(2.93e8), "2.93e8");
        assert_eq!(readable(-2.0e5), "-200000");
        assert_eq!(readable(1e-5), "1e-5");
        assert_eq!(readable(0.0), "0");
        // Twelve significant digits survive.
        assert_eq!(readable(1.23456789012e-3), "0.00123456789012");
        assert_eq!(readable(f64::NAN), "NaN");
        assert_eq!(readable_to(4.390580416714, 4), "4.391");
        assert_eq!(readable_to(0.0016137, 4), "0.001614");
    }
}
