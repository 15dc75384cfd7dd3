//! The material of a batch: what it is made of ([`BatchSpec`] in the plane, [`SolidSpec`] in
//! space; serialisable, built from names with "did you mean" errors) and the built, shareable
//! material ([`BatchMaterial`]) on the antipodal grid of the circle or on a grid of the sphere.

use std::sync::Arc;

use gma_homogenizer::{
    DEFAULT_PARALLEL_THRESHOLD, Direction, Material, OrientationGrid, Parallelism, Reduction,
    SolidGrid, build,
};
use gma_law::{EffectFlags, LawError, Param, Params, Specimen};
use gma_scene::Scene;
use serde::{Deserialize, Serialize};

use crate::names::hint;
use crate::{BatchError, BatchGrid};

/// The names of the effects, as in scene files' `[effects]` table.
pub const EFFECT_NAMES: [&str; 6] = EffectFlags::NAMES;

/// The effects as `(name, on)` pairs in the order of [`EFFECT_NAMES`].
pub fn effect_flags(flags: &EffectFlags) -> [(&'static str, bool); 6] {
    std::array::from_fn(|i| (EFFECT_NAMES[i], flags.get(i)))
}

/// What a batch's material is made of. Serialisable: it travels with checkpoints and pickles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    /// The law's parameters.
    pub params: Params,
    /// The effects that are on.
    pub effects: EffectFlags,
    /// The full-circle number of directions `N_θ` (even, ≥ 4; `N_θ/2` are computed).
    pub n_theta: usize,
    /// The iteration cap of every KKT solve.
    pub max_iterations: usize,
}

impl BatchSpec {
    /// Table 1 for `specimen`, every effect on, `N_θ = 360`, the default iteration cap.
    pub fn preset(specimen: Specimen) -> Self {
        Self {
            params: specimen.params(),
            effects: EffectFlags::default(),
            n_theta: gma_scene::DEFAULT_N_THETA,
            max_iterations: gma_law::DEFAULT_MAX_ITERATIONS,
        }
    }

    /// A spec from names, as a front end receives them: a preset (or none, when `params`
    /// gives every parameter), parameter values overriding it, effects overriding "all on".
    ///
    /// # Errors
    /// [`BatchError::Invalid`] naming an unknown preset, parameter or effect (with the nearest
    /// valid name), a missing parameter, or a value out of range.
    pub fn from_names(
        preset: Option<&str>,
        params: &[(&str, f64)],
        effects: &[(&str, bool)],
        n_theta: usize,
        max_iterations: usize,
    ) -> Result<Self, BatchError> {
        let (values, flags) = named_material(preset, params, effects)?;
        let spec = Self { params: values, effects: flags, n_theta, max_iterations };
        spec.validate()?;
        Ok(spec)
    }

    /// The material of a scene (its parameters, effects, `N_θ` and iteration cap), for a
    /// batch on the antipodal grid.
    pub fn from_scene(scene: &Scene) -> Self {
        Self {
            params: scene.params,
            effects: scene.effects,
            n_theta: scene.n_theta,
            max_iterations: scene.solver.max_iterations,
        }
    }

    /// Checks the parameters, `N_θ` and the iteration cap.
    ///
    /// # Errors
    /// [`BatchError::Invalid`] naming the first offending value.
    pub fn validate(&self) -> Result<(), BatchError> {
        if self.n_theta < 4 || self.n_theta % 2 != 0 {
            return Err(BatchError::invalid(
                "n_theta",
                self.n_theta,
                "an even number of directions ≥ 4 (the antipodal grid computes N_θ/2 of them)",
            ));
        }
        if self.max_iterations == 0 {
            return Err(BatchError::invalid("max_iterations", 0, "at least 1 iteration"));
        }
        self.params.validate().map_err(law_error)
    }

    /// The grid: `N_θ` with the antipodal reduction.
    ///
    /// # Errors
    /// [`BatchError::Invalid`] for an `N_θ` the grid cannot have.
    pub fn grid(&self) -> Result<OrientationGrid, BatchError> {
        OrientationGrid::new(self.n_theta, Reduction::Antipodal)
            .map_err(|e| BatchError::invalid("n_theta", self.n_theta, e.to_string()))
    }
}

/// The parameters and effects named by a front end: a preset (or none, when `params` gives
/// every parameter), parameter values overriding it, effects overriding "all on".
///
/// # Errors
/// As [`BatchSpec::from_names`], for the preset, parameter and effect names.
pub fn named_material(
    preset: Option<&str>,
    params: &[(&str, f64)],
    effects: &[(&str, bool)],
) -> Result<(Params, EffectFlags), BatchError> {
    let presets: Vec<&str> = Specimen::ALL.iter().map(|s| s.name()).collect();
    let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
    let mut values = match preset {
        Some(name) => Specimen::from_name(name)
            .ok_or_else(|| {
                BatchError::invalid(
                    "preset",
                    format!("\"{name}\""),
                    format!("one of {}{}", presets.join(", "), hint(name, &presets)),
                )
            })?
            .params(),
        None => Params::table1(gma_law::TOYOURA_K_C),
    };
    let mut given = [false; Param::COUNT];
    for &(name, value) in params {
        let Some(p) = Param::from_name(name) else {
            return Err(BatchError::invalid(
                "parameter",
                format!("\"{name}\""),
                format!("one of {}{}", names.join(", "), hint(name, &names)),
            ));
        };
        p.set(&mut values, value);
        given[Param::ALL.iter().position(|q| *q == p).unwrap_or(0)] = true;
    }
    if preset.is_none() {
        if let Some(k) = given.iter().zip(Param::ALL).position(|(g, p)| !g && !p.has_default()) {
            let p = Param::ALL[k];
            return Err(BatchError::invalid(
                p.name(),
                "missing",
                format!(
                    "a value in {} (without a preset every parameter is required), or a \
                     preset: one of {}",
                    p.unit(),
                    presets.join(", ")
                ),
            ));
        }
    }
    let mut flags = EffectFlags::default();
    for &(name, on) in effects {
        let Some(i) = EFFECT_NAMES.iter().position(|e| *e == name) else {
            return Err(BatchError::invalid(
                "effect",
                format!("\"{name}\""),
                format!("one of {}{}", EFFECT_NAMES.join(", "), hint(name, &EFFECT_NAMES)),
            ));
        };
        flags.set(i, on);
    }
    Ok((values, flags))
}

fn law_error(e: LawError) -> BatchError {
    match e {
        LawError::InvalidParameter { name, value, expected } => {
            BatchError::invalid(name, value, expected)
        }
        other => BatchError::invalid("params", "", other.to_string()),
    }
}

/// What a 3D batch's material is made of: the law, its effects, the grid of the sphere with
/// the grain-pair density, and the iteration cap. Serialisable: it travels with checkpoints
/// and pickles (a grid of given directions carries its nodes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidSpec {
    /// The law's parameters.
    pub params: Params,
    /// The effects that are on.
    pub effects: EffectFlags,
    /// The quadrature of the sphere and the grain-pair density ρ.
    pub grid: SolidGrid,
    /// The iteration cap of every KKT solve.
    pub max_iterations: usize,
}

impl SolidSpec {
    /// The spec of a material named by a front end ([`named_material`]) on `grid`.
    ///
    /// # Errors
    /// As [`SolidSpec::validate`].
    pub fn on(
        (params, effects): (Params, EffectFlags),
        grid: SolidGrid,
        max_iterations: usize,
    ) -> Result<Self, BatchError> {
        let spec = Self { params, effects, grid, max_iterations };
        spec.validate()?;
        Ok(spec)
    }

    /// The material of a 3D scene: its parameters, effects, grid (a node file read relative
    /// to the scene file) and iteration cap.
    ///
    /// # Errors
    /// [`BatchError::Scene`] for a 2D scene or a grid that cannot be built (the message
    /// names the key).
    pub fn from_scene(scene: &Scene) -> Result<Self, BatchError> {
        Ok(Self {
            params: scene.params,
            effects: scene.effects,
            grid: scene.solid_grid()?,
            max_iterations: scene.solver.max_iterations,
        })
    }

    /// Checks the parameters and the iteration cap (the grid is checked when it is made).
    ///
    /// # Errors
    /// [`BatchError::Invalid`] naming the first offending value.
    pub fn validate(&self) -> Result<(), BatchError> {
        if self.max_iterations == 0 {
            return Err(BatchError::invalid("max_iterations", 0, "at least 1 iteration"));
        }
        self.params.validate().map_err(law_error)
    }
}

/// A built material: the spec and the type-erased [`Material`] (sequential inside each
/// point; a batch parallelises over points), of the plane by default or of space
/// (`BatchMaterial<SolidGrid>`). Cloning shares the material.
#[derive(Debug, Clone)]
pub struct BatchMaterial<G: BatchGrid = OrientationGrid> {
    spec: G::Spec,
    material: Arc<dyn Material<G>>,
    /// The same material with its directions on rayon's pool, for grids large enough that
    /// this pays ([`DEFAULT_PARALLEL_THRESHOLD`] computed nodes) when a batch has fewer
    /// points than threads. Its results are the same bits.
    wide: Option<Arc<dyn Material<G>>>,
}

impl BatchMaterial {
    /// Builds the plane material of `spec` through [`gma_homogenizer::build`].
    ///
    /// # Errors
    /// [`BatchError::Invalid`] as [`BatchSpec::validate`].
    pub fn new(spec: BatchSpec) -> Result<Self, BatchError> {
        Self::from_spec(spec)
    }

    /// The angles θ (radians, in `[0, π)`) of the computed directions; each stands for θ and
    /// θ + π.
    pub fn directions(&self) -> Vec<f64> {
        self.grid().nodes().iter().map(|n| n.direction.theta).collect()
    }
}

impl BatchMaterial<SolidGrid> {
    /// Builds the material in space of `spec` through [`gma_homogenizer::build`].
    ///
    /// # Errors
    /// [`BatchError::Invalid`] as [`SolidSpec::validate`].
    pub fn solid(spec: SolidSpec) -> Result<Self, BatchError> {
        Self::from_spec(spec)
    }
}

impl<G: BatchGrid> BatchMaterial<G> {
    /// Builds the material of `spec` of either dimension through [`gma_homogenizer::build`]
    /// ([`BatchMaterial::new`] in the plane, [`BatchMaterial::solid`] in space).
    ///
    /// # Errors
    /// [`BatchError::Invalid`] as [`BatchSpec::validate`] / [`SolidSpec::validate`].
    pub fn from_spec(spec: G::Spec) -> Result<Self, BatchError> {
        let mut ms = G::material_spec(&spec)?;
        let wide_pays = ms.grid.len() >= DEFAULT_PARALLEL_THRESHOLD;
        ms.parallelism = Parallelism::Sequential;
        let material: Arc<dyn Material<G>> = Arc::from(build(&ms).map_err(law_error)?);
        let wide = if wide_pays {
            ms.parallelism = Parallelism::Rayon;
            Some(Arc::from(build(&ms).map_err(law_error)?))
        } else {
            None
        };
        Ok(Self { spec, material, wide })
    }

    /// What the material is made of.
    pub fn spec(&self) -> &G::Spec {
        &self.spec
    }

    /// The type-erased material (sequential over directions).
    pub fn material(&self) -> &Arc<dyn Material<G>> {
        &self.material
    }

    /// The direction-parallel variant, if the grid is large enough for it to pay.
    pub(crate) fn wide(&self) -> Option<&Arc<dyn Material<G>>> {
        self.wide.as_ref()
    }

    /// The orientation grid.
    pub fn grid(&self) -> &G {
        self.material.grid()
    }

    /// The number of computed directions per point.
    pub fn n_directions(&self) -> usize {
        self.grid().len()
    }

    /// The computed directions as unit vectors of space (`(cos θ, sin θ, 0)` in the plane);
    /// each stands for itself and its opposite on an antipodal grid, for its orbit on an
    /// octant-reduced one.
    pub fn direction_vectors(&self) -> Vec<[f64; 3]> {
        self.grid().nodes().iter().map(|n| n.direction.vector()).collect()
    }
}

impl<G: BatchGrid> PartialEq for BatchMaterial<G> {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_build_the_spec_and_bad_names_get_the_nearest_valid_one() {
        let s = BatchSpec::from_names(
            Some("masado"),
            &[("k_c", 3.1e8)],
            &[("plasticity", false)],
            64,
            100,
        )
        .unwrap();
        assert_eq!(s.params.k_c, 3.1e8);
        assert_eq!(s.params.k_t, Specimen::Masado.params().k_t, "other parameters: the preset");
        assert!(!s.effects.plasticity && s.effects.normal_damage);

        let msg = |r: Result<BatchSpec, BatchError>| r.unwrap_err().to_string();
        let m = msg(BatchSpec::from_names(Some("toyora"), &[], &[], 64, 100));
        assert!(m.contains("\"toyora\"") && m.contains("did you mean `toyoura`"), "{m}");
        let m = msg(BatchSpec::from_names(None, &[("k_cc", 1.0)], &[], 64, 100));
        assert!(m.contains("\"k_cc\"") && m.contains("did you mean `k_c`"), "{m}");
        let m = msg(BatchSpec::from_names(None, &[("k_c", 1.0)], &[], 64, 100));
        assert!(m.starts_with("k_t = missing"), "{m}");
        let m = msg(BatchSpec::from_names(Some("toyoura"), &[], &[("plastcity", true)], 64, 100));
        assert!(m.contains("did you mean `plasticity`"), "{m}");
        let m = msg(BatchSpec::from_names(Some("toyoura"), &[("alpha", -1.0)], &[], 64, 100));
        assert_eq!(m, "alpha = -1: expected a value > 0");
        let m = msg(BatchSpec::from_names(Some("toyoura"), &[], &[], 63, 100));
        assert!(m.starts_with("n_theta = 63: expected an even number"), "{m}");
        let m = msg(BatchSpec::from_names(Some("toyoura"), &[], &[], 64, 0));
        assert!(m.starts_with("max_iterations = 0"), "{m}");
    }

    #[test]
    fn the_material_is_antipodal_with_half_the_directions() {
        let m =
            BatchMaterial::new(BatchSpec { n_theta: 64, ..BatchSpec::preset(Specimen::Toyoura) })
                .unwrap();
        assert_eq!(m.grid().reduction(), Reduction::Antipodal);
        assert_eq!(m.n_directions(), 32);
        assert!(!m.material().runs_parallel());
        assert!(m.wide().is_none(), "32 directions never pay for threads");
        let d = m.directions();
        assert_eq!(d[0], 0.0);
        assert!((d[31] - std::f64::consts::PI * 31.0 / 32.0).abs() < 1e-15);
        let e = effect_flags(&EffectFlags { plasticity: false, ..EffectFlags::default() });
        assert_eq!(e[4], ("plasticity", false));
        assert_eq!(e[0], ("duffing", true));
    }
}
