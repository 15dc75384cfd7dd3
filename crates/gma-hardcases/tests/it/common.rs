//! Builders shared by the cases: laws, grids, material points and checked runs.

use gma_hardcases::{PointAudit, Stats};
use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
use gma_law::{Effects, Full, GmaLaw, PairState, Params, Specimen};
use gma_solver::{Geometry, History, MaterialPoint, Program};

/// Table 1 for Toyoura sand.
pub fn toyoura() -> Params {
    Specimen::Toyoura.params()
}

/// The full law with these parameters.
pub fn full(p: Params) -> GmaLaw<Full> {
    GmaLaw::<Full>::new(p).unwrap()
}

/// A quadrant-reduced grid of `n_theta` full-circle nodes.
pub fn quadrant(n_theta: usize) -> OrientationGrid {
    OrientationGrid::new(n_theta, Reduction::Quadrant).unwrap()
}

/// Runs `program` on a material point of `law` and `grid`, then replays the history through
/// the invariant checker; returns the history, the final states and what was checked.
pub fn run_checked<E: Effects>(
    law: &GmaLaw<E>,
    grid: &OrientationGrid,
    program: &Program,
) -> (History, Vec<PairState>, Stats) {
    let params = *law.params();
    let material = Homogenizer::new(law, grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
    let history = point.run(program).unwrap_or_else(|e| panic!("the run failed: {e}"));
    let mut audit = PointAudit::new(Homogenizer::new(law, grid));
    audit.replay(&history).unwrap_or_else(|v| panic!("{v}"));
    assert_eq!(audit.states(), point.states(), "the replay ends in the run's state");
    (history, point.states().to_vec(), *audit.stats())
}

/// The largest value of `f` over the states.
pub fn max_of(states: &[PairState], f: impl Fn(&PairState) -> f64) -> f64 {
    states.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
}
