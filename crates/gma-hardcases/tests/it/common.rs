//! Builders shared by the cases: laws, grids, material points and checked runs, in the plane
//! and in space.

use gma_hardcases::{Located, PointAudit, Recorded, Stats};
use gma_homogenizer::{
    Grid, Homogenizer, OrientationGrid, Reduction, SolidGrid, SphereGrid, SphereReduction, TensorOf,
};
use gma_kinematics::UnitVector;
use gma_law::{Effects, Full, GmaLaw, PairState, Params, Specimen};
use gma_solver::{
    Geometry, History, MaterialPoint, Program, SolidHistoryPoint, SolidPoint, SolidStage,
};

/// The initial void ratio of the points in space (the paper's dense Toyoura specimen).
pub const E0: f64 = 0.8;

/// A history of a point in space.
pub type SolidHistory = History<SolidHistoryPoint, UnitVector>;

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
    let stats = replay_checked(law, grid, &history, point.states().of::<PairState>().unwrap());
    (history, point.states().pairs().copied().collect(), stats)
}

/// Replays `history` (recorded on `law` and `grid`) through the invariant checker and
/// requires it to end in the run's `end` states; returns what was checked.
pub fn replay_checked<E: Effects, G: Grid, P: Recorded<Tensor = TensorOf<G>>>(
    law: &GmaLaw<E>,
    grid: &G,
    history: &History<P, G::Direction>,
    end: &[PairState],
) -> Stats
where
    G::Direction: Located,
{
    let mut audit = PointAudit::new(Homogenizer::new(law, grid));
    audit.replay(history).unwrap_or_else(|v| panic!("{v}"));
    assert_eq!(audit.states(), end, "the replay ends in the run's state");
    *audit.stats()
}

/// A Lebedev rule of `points` points with the default grain-pair density.
pub fn lebedev(points: usize, reduction: SphereReduction) -> SolidGrid {
    SolidGrid::with_default_density(SphereGrid::lebedev(points, reduction).unwrap())
}

/// Runs `stages` on a point in space of `law` and `grid`, then replays the history through
/// the invariant checker; returns the history, the final states and what was checked.
pub fn solid_checked<E: Effects>(
    law: &GmaLaw<E>,
    grid: &SolidGrid,
    stages: &[SolidStage],
) -> (SolidHistory, Vec<PairState>, Stats) {
    let material = Homogenizer::new(law, grid);
    let mut point = SolidPoint::new(&material, E0).unwrap();
    let history = point.run(stages).unwrap_or_else(|e| panic!("the run in space failed: {e}"));
    let stats = replay_checked(law, grid, &history, point.states().of::<PairState>().unwrap());
    (history, point.states().pairs().copied().collect(), stats)
}

/// The largest value of `f` over the states.
pub fn max_of(states: &[PairState], f: impl Fn(&PairState) -> f64) -> f64 {
    states.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
}

/// The largest difference of two lists of states: in `D_η`, `D_τ`, and in `λ_c`, `λ_t` over
/// 0.01 m (Table 1's `L`).
pub fn state_difference(a: &[PairState], b: &[PairState]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            (x.d_eta() - y.d_eta())
                .abs()
                .max((x.d_tau() - y.d_tau()).abs())
                .max((x.lambda_c - y.lambda_c).abs() / 0.01)
                .max((x.lambda_t - y.lambda_t).abs() / 0.01)
        })
        .fold(0.0, f64::max)
}
