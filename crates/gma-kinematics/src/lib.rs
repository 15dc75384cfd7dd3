//! Finite-strain kinematics of a plane granular continuum (paper Eqns. 1–15 and 58,
//! `docs/model.md` §1).
//!
//! This crate turns a deformation into the numbers a grain-pair law consumes: the
//! Green–St-Venant strain `G = ½(FᵀF − I)`, and for a grain-pair direction `c = (cos θ, sin θ)`
//! at distance `L` the normal relative displacement `u_η = L cᵀGc` and the squared tangential
//! one `u_τ² = 4L²(|Gc|² − (cᵀGc)²)`. It also holds the one-dimensional (oedometric)
//! compression map between the piston displacement `ū`, the deformation gradient and the
//! paper's vertical strain `G = −G22`.
//!
//! In three dimensions (`docs/model.md` §10, beyond the paper) the same projections act on a
//! symmetric 3×3 strain and a unit vector `n` on the sphere ([`Sym3`], [`UnitVector`]).
//!
//! It knows nothing of grain pairs, damage, orientation grids, threads or files: it is pure
//! geometry on stack values, with the small (n ≤ 3) linear solve that the layers above share.
#![deny(missing_docs)]

mod oedometer;
mod small;
mod solid;
mod tensor;

pub use oedometer::{Oedometer, OedometricState};
pub use small::solve_small;
pub use solid::{Mat3, Sym3, UnitVector};
pub use tensor::{Mat2, Sym2, UnitDirection};

/// What can go wrong when a deformation is not a deformation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// `det F ≤ 0`: the map folds or collapses the material.
    #[error("det F = {det} is not a deformation: expected det F > 0")]
    NonPositiveJacobian {
        /// The offending determinant.
        det: f64,
    },
    /// A vertical strain at or beyond ½, where `det F = √(1 − 2G)` vanishes.
    #[error("vertical strain G = {value} is not reachable: expected G < 0.5 (det F = √(1 − 2G))")]
    VerticalStrainOutOfRange {
        /// The offending vertical strain.
        value: f64,
    },
    /// A NaN or infinite input.
    #[error("{name} = {value} is not a finite number")]
    NotFinite {
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A non-positive specimen size.
    #[error("specimen side S = {value} m: expected a finite length > 0")]
    InvalidSide {
        /// The offending side length.
        value: f64,
    },
}
