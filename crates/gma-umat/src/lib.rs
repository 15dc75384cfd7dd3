//! gma's 3D material as a shared library for finite-element codes (`docs/umat.md`): the
//! Abaqus-style user material `umat_` ([`umat::umat_`]) and a C API of materials and batches
//! of points ([`capi`], declared in `include/gma.h`).
//!
//! - [`props`]: the PROPS layout (version, preset, Lebedev rule, effects, initial void ratio,
//!   shear order, then `(k, value)` parameter pairs) read with errors naming the entry, and
//!   written for a named material (`gma umat props`).
//! - [`statev`]: the STATEV encoding, six values per computed direction and three outputs,
//!   with an all-zero STATEV the virgin state.
//! - [`point`]: one increment on safe slices, and the materials built once per distinct PROPS.
//! - [`umat`] and [`capi`]: the only code that touches raw pointers (this crate is the one
//!   place of the workspace that allows `unsafe`); every block is small, with a `// SAFETY:`
//!   comment, every pointer is checked for NULL, and nothing unwinds into the caller.
//!
//! Conventions: the caller's strains are small-strain engineering strains, `STRAN + DSTRAN`
//! taken as gma's Green–St-Venant strain G (engineering shears `γ = 2 G`), and STRESS is
//! gma's second Piola–Kirchhoff stress S in Pa, tension positive — at small strain the Cauchy
//! stress; at finite strain they are the material's response to `G = STRAN + DSTRAN`
//! whatever strain measure the caller accumulates (`docs/umat.md`, "Strain and stress").
#![deny(missing_docs)]

pub mod capi;
pub mod point;
pub mod props;
pub mod statev;
pub mod umat;

pub use point::{Failure, Increment, Response, Umat, integrate, material};
pub use props::{NamedMaterial, ShearOrder, UmatMaterial, nstatv_for_points, parse, props_of};
