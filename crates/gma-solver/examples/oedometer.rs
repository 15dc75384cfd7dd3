//! Loads each specimen of the paper to σ22 = 22.5 MPa and unloads it to S22 = 0, printing the
//! key numbers and the time per step: `cargo run --release -p gma-solver --example oedometer`.

use std::time::Instant;

use gma_homogenizer::{Homogenizer, OrientationGrid, Parallelism, Reduction};
use gma_law::{Full, GmaLaw, Specimen};
use gma_solver::{Geometry, MaterialPoint, Program, Stage, Stop};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let grid = OrientationGrid::new(360, Reduction::Quadrant)?;
    println!("specimen      e0      G(22.5 MPa)  residual G   K0(peak)  steps  time/step");
    for specimen in Specimen::ALL {
        let params = specimen.params();
        let law = GmaLaw::<Full>::new(params)?;
        let material = Homogenizer::new(&law, &grid);
        let mut point = MaterialPoint::new(&material, Geometry::paper(&params))?;
        let program = Program::new([
            Stage::load(Stop::Sigma22Mpa(22.5), 1e-4),
            Stage::unload(Stop::S22Zero, 1e-4),
        ]);
        let t = Instant::now();
        let h = point.run(&program)?;
        let dt = t.elapsed().as_secs_f64();
        let peak = h.stage_end(0);
        println!(
            "{:12} {:.4}  {:.6}     {:.6}    {:.4}   {:5}  {:.2} µs",
            specimen.name(),
            Geometry::paper(&params).initial_void_ratio,
            peak.g,
            h.stage_end(1).g,
            peak.k0.unwrap_or(f64::NAN),
            point.steps(),
            dt / point.steps() as f64 * 1e6
        );
    }
    // S22/(k_c L²) at G = 0.05 and 0.1, and the largest damage and plasticity at G = 0.1.
    let params = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(params)?;
    let material = Homogenizer::new(&law, &grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(&params))?;
    let h = point.run(&Program::new([
        Stage::load(Stop::Strain(0.05), 1e-4),
        Stage::load(Stop::Strain(0.1), 1e-4),
    ]))?;
    let norm = params.k_c * params.l * params.l;
    println!(
        "S22/(k_c L^2): G=0.05 {:.6e}, G=0.1 {:.6e}",
        h.stage_end(0).stress.yy / norm,
        h.stage_end(1).stress.yy / norm
    );
    let s = point.states();
    let max = |f: &dyn Fn(&gma_law::PairState) -> f64| s.pairs().map(f).fold(0.0, f64::max);
    println!(
        "max over theta at G=0.1: D_eta {:.6}, D_tau {:.6}, lambda_c {:.6e} m, lambda_t {:.3e} m",
        max(&|p| p.d_eta()),
        max(&|p| p.d_tau()),
        max(&|p| p.lambda_c),
        max(&|p| p.lambda_t)
    );
    // Time per step at two grid sizes, sequential and parallel.
    for n in [360, 4096] {
        for par in [Parallelism::Sequential, Parallelism::Rayon] {
            let grid = OrientationGrid::new(n, Reduction::Quadrant)?;
            let h = Homogenizer::new(&law, &grid).with_parallelism(par);
            let mut point = MaterialPoint::new(&h, Geometry::paper(&params))?;
            let t = Instant::now();
            point.run(&Program::new([Stage::load(Stop::Strain(0.1), 1e-4)]))?;
            println!(
                "N_theta = {n:5} ({} nodes) {par:?}: {:.2} µs/step",
                grid.len(),
                t.elapsed().as_secs_f64() / point.steps() as f64 * 1e6
            );
        }
    }
    Ok(())
}
