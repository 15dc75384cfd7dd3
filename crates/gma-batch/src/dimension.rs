//! What a batch needs of its dimension beyond the homogenizer's [`Grid`]: the serialisable
//! description of its material, the Voigt conventions (how many components are normal, the
//! rest being engineering shear) and the check that a strain is that of a deformation. The
//! plane ([`OrientationGrid`], Voigt `(ε11, ε22, γ12)`) and space ([`SolidGrid`], Voigt
//! `(ε11, ε22, ε33, γ12, γ13, γ23)`, the order of Abaqus and MFront) implement it, so the
//! batch, its checkpoint and its fields are written once.

use std::fmt::Debug;

use gma_homogenizer::{
    Grid, MaterialSpec, OrientationGrid, SolidGrid, TangentOf, Tensor, TensorOf,
};
use gma_kinematics::{Sym2, Sym3};
use gma_law::{EffectFlags, Params};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::{BatchError, BatchSpec, SolidSpec};

/// A strain or stress in the Voigt order of dimension `G` (`[f64; 3]` in the plane,
/// `[f64; 6]` in space).
pub type VoigtOf<G> = <TensorOf<G> as Tensor>::Components;

/// A tangent `K[i][j] = ∂S_i/∂ε_j` in the Voigt order of dimension `G`.
pub type VoigtTangentOf<G> = TangentOf<G>;

/// A dimension a batch integrates in: its grid, its material description and its Voigt
/// conventions.
pub trait BatchGrid: Grid {
    /// What a material of this dimension is made of (it travels with checkpoints).
    type Spec: Clone + Debug + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static;
    /// The dimension, 2 or 3 (written in checkpoints): also the number of normal Voigt
    /// components, those after them being engineering shears `γij = 2 Gij`.
    const DIMENSION: usize;
    /// The Voigt strain components, for messages.
    const STRAIN_NAMES: &'static str;
    /// The engineering shear convention, for messages.
    const SHEAR_NOTE: &'static str;

    /// Checks `spec` and gives the homogenizer's description of its material (its parallelism
    /// is set by the caller).
    ///
    /// # Errors
    /// [`BatchError::Invalid`] naming the first offending value.
    fn material_spec(spec: &Self::Spec) -> Result<MaterialSpec<Self>, BatchError>;

    /// Why `g` is not the Green strain of a deformation (`C = I + 2G` not positive
    /// definite), or `None` if it is.
    fn deformation_error(g: &TensorOf<Self>) -> Option<String>;

    /// `dS/dG` (tensor shears) to `dS/dε` (engineering shears): the shear columns halved.
    fn tangent_to_voigt(t: &TangentOf<Self>) -> TangentOf<Self>;
}

/// The tensor of a Voigt strain: the shears halved (`Gij = γij / 2`).
pub fn voigt_to_tensor<G: BatchGrid>(e: &VoigtOf<G>) -> TensorOf<G> {
    let mut c = *e;
    for v in &mut c.as_mut()[G::DIMENSION..] {
        *v *= 0.5;
    }
    TensorOf::<G>::from_components(c)
}

/// The Voigt strain of a tensor: the shears doubled (`γij = 2 Gij`).
pub fn tensor_to_voigt<G: BatchGrid>(g: &TensorOf<G>) -> VoigtOf<G> {
    let mut c = g.components();
    for v in &mut c.as_mut()[G::DIMENSION..] {
        *v *= 2.0;
    }
    c
}

/// The homogenizer's spec, sequential over directions (a batch parallelises over points).
fn sequential<G>(
    params: Params,
    effects: EffectFlags,
    grid: G,
    max_iterations: usize,
) -> MaterialSpec<G> {
    let mut spec = MaterialSpec::new(params, grid);
    spec.effects = effects;
    spec.max_iterations = max_iterations;
    spec.parallelism = gma_homogenizer::Parallelism::Sequential;
    spec
}

impl BatchGrid for OrientationGrid {
    type Spec = BatchSpec;
    const DIMENSION: usize = 2;
    const STRAIN_NAMES: &'static str = "ε11, ε22, γ12";
    const SHEAR_NOTE: &'static str = "γ12 = 2 G12";

    fn material_spec(spec: &BatchSpec) -> Result<MaterialSpec<Self>, BatchError> {
        spec.validate()?;
        Ok(sequential(spec.params, spec.effects, spec.grid()?, spec.max_iterations))
    }

    fn deformation_error(g: &Sym2) -> Option<String> {
        let c12 = g.xy * 2.0;
        not_positive_definite([[1.0 + 2.0 * g.xx, c12], [c12, 1.0 + 2.0 * g.yy]])
    }

    fn tangent_to_voigt(t: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        t.map(|row| [row[0], row[1], 0.5 * row[2]])
    }
}

impl BatchGrid for SolidGrid {
    type Spec = SolidSpec;
    const DIMENSION: usize = 3;
    const STRAIN_NAMES: &'static str = "ε11, ε22, ε33, γ12, γ13, γ23";
    const SHEAR_NOTE: &'static str = "γij = 2 Gij";

    fn tangent_to_voigt(t: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
        t.map(|row| [row[0], row[1], row[2], 0.5 * row[3], 0.5 * row[4], 0.5 * row[5]])
    }

    fn deformation_error(g: &Sym3) -> Option<String> {
        let (c12, c13, c23) = (2.0 * g.xy, 2.0 * g.xz, 2.0 * g.yz);
        not_positive_definite([
            [1.0 + 2.0 * g.xx, c12, c13],
            [c12, 1.0 + 2.0 * g.yy, c23],
            [c13, c23, 1.0 + 2.0 * g.zz],
        ])
    }

    fn material_spec(spec: &SolidSpec) -> Result<MaterialSpec<Self>, BatchError> {
        spec.validate()?;
        Ok(sequential(spec.params, spec.effects, spec.grid.clone(), spec.max_iterations))
    }
}

/// Why the symmetric `C = I + 2G` is not positive definite, or `None` if it is: a diagonal
/// entry ≤ 0, else a leading principal minor ≤ 0 (Sylvester's criterion), the last being the
/// determinant.
fn not_positive_definite<const N: usize>(c: [[f64; N]; N]) -> Option<String> {
    for (i, row) in c.iter().enumerate() {
        if row[i] <= 0.0 {
            return Some(format!("1 + 2 ε{0}{0} = {1:e} ≤ 0", i + 1, row[i]));
        }
    }
    let minor = c[0][0] * c[1][1] - c[0][1] * c[0][1];
    let product = "(1 + 2 ε11)(1 + 2 ε22) − γ12²";
    if N == 2 {
        return (minor <= 0.0).then(|| format!("det(I + 2G) = {product} = {minor:e} ≤ 0"));
    }
    if minor <= 0.0 {
        return Some(format!("{product} = {minor:e} ≤ 0"));
    }
    let det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[1][2])
        - c[0][1] * (c[0][1] * c[2][2] - c[1][2] * c[0][2])
        + c[0][2] * (c[0][1] * c[1][2] - c[1][1] * c[0][2]);
    (det <= 0.0).then(|| format!("det(I + 2G) = {det:e} ≤ 0"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voigt_shears_are_twice_the_tensor_shears_in_both_dimensions() {
        let g = voigt_to_tensor::<SolidGrid>(&[1.0, 2.0, 3.0, 4.0, 6.0, 8.0]);
        assert_eq!(g, Sym3::new([1.0, 2.0, 3.0, 2.0, 3.0, 4.0]));
        assert_eq!(tensor_to_voigt::<SolidGrid>(&g), [1.0, 2.0, 3.0, 4.0, 6.0, 8.0]);
        let g = voigt_to_tensor::<OrientationGrid>(&[1.0, 2.0, 4.0]);
        assert_eq!(g, crate::voigt_to_strain(&[1.0, 2.0, 4.0]));
        assert_eq!(tensor_to_voigt::<OrientationGrid>(&g), crate::strain_to_voigt(&g));
    }

    #[test]
    fn a_strain_is_a_deformation_exactly_when_c_is_positive_definite() {
        // C = I + 2G with eigenvalues of I + 2G; a shear γ12 = 2G12 with 1 + 2ε = 1 is a
        // deformation while |γ12| < 1.
        let ok = Sym3::new([0.0, 0.0, 0.0, 0.49, 0.0, 0.0]);
        assert!(SolidGrid::deformation_error(&ok).is_none());
        let bad = Sym3::new([0.0, 0.0, 0.0, 0.51, 0.0, 0.0]);
        assert!(SolidGrid::deformation_error(&bad).unwrap().contains("γ12²"));
        // Only the full determinant sees this one: C has eigenvalues 1 − √2·0.8 < 0 with the
        // 2×2 minors positive.
        let bad = Sym3::new([0.0, 0.0, 0.0, 0.0, 0.4, 0.4]);
        assert!(SolidGrid::deformation_error(&bad).unwrap().starts_with("det"));
        let bad = Sym3::new([0.0, 0.0, -0.5, 0.0, 0.0, 0.0]);
        assert!(SolidGrid::deformation_error(&bad).unwrap().starts_with("1 + 2 ε33 = 0e0"));
        let bad = Sym2::new(0.3, 0.3, 1.0);
        let m = OrientationGrid::deformation_error(&bad).unwrap();
        assert!(
            m.starts_with("det(I + 2G) = (1 + 2 ε11)(1 + 2 ε22) − γ12² = -1.4399999999999995e0"),
            "{m}"
        );
    }
}
