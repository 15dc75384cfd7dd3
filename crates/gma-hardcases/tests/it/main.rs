//! The hard-case suite of gma (docs/hard-cases.md): one module per case, each checking the shared
//! invariants of `gma_hardcases` at every step and direction and asserting its own outcome.
//! Run with `cargo test --release -p gma-hardcases -- --nocapture` to see each case's numbers.

mod common;

mod c01_sharp_switch;
mod c02_damage_near_one;
mod c03_giant_step;
mod c04_unloading_tail;
mod c05_tension;
mod c06_stiffening;
mod c07_many_cycles;
mod c08_grids;
mod c09_tiny_and_huge_steps;
mod c10_coupled_plasticity;
mod c11_deformation_limits;
mod c12_randomised;
mod failure_path;
mod s01_space_suite;
mod s02_space_cases;
