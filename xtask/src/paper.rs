//! `cargo xtask reproduce-paper`: the paper's protocols (`MODEL.md` §8) run through the
//! solver.

use std::time::Instant;

use anyhow::Context;
use gma_homogenizer::{Homogenizer, OrientationGrid};
use gma_law::{Full, GmaLaw, Specimen};
use gma_solver::{Geometry, MaterialPoint, Program, Stage, Stop};

/// Options of `reproduce-paper`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of grain-pair directions over the circle.
    #[arg(long, default_value_t = 360)]
    n_theta: usize,
}

/// Runs Fig. 3's protocol for the three specimens and prints its key numbers.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let grid =
        OrientationGrid::new(args.n_theta, OrientationGrid::best_reduction(args.n_theta, true))?;
    println!(
        "Fig. 3 protocol: load to sigma22 = 22.5 MPa, unload to S22 = 0 (N_theta = {})",
        args.n_theta
    );
    println!(
        "{:<12} {:>8} {:>14} {:>14} {:>10}",
        "specimen", "e0", "G(22.5 MPa)", "residual G", "K0(peak)"
    );
    let start = Instant::now();
    for specimen in Specimen::ALL {
        let params = specimen.params();
        let law = GmaLaw::<Full>::new(params)?;
        let geometry = Geometry::paper(&params);
        let mut point = MaterialPoint::new(Homogenizer::new(&law, &grid), geometry)?;
        let history = point
            .run(&Program::new([
                Stage::load(Stop::Sigma22Mpa(22.5), 1e-4),
                Stage::unload(Stop::S22Zero, 1e-4),
            ]))
            .with_context(|| format!("running {}", specimen.name()))?;
        let peak = history.stage_end(0);
        println!(
            "{:<12} {:>8.4} {:>14.6} {:>14.6} {:>10.4}",
            specimen.name(),
            geometry.initial_void_ratio,
            peak.g,
            history.stage_end(1).g,
            peak.k0.unwrap_or(f64::NAN)
        );
    }
    println!("wall time {:.3} s", start.elapsed().as_secs_f64());
    Ok(())
}
