//! `cargo xtask accuracy-3d`: what the quadrature over the sphere costs and buys (beyond the
//! paper, `docs/model.md` §10). Runs an oedometric and a drained triaxial path of Toyoura sand
//! in space with every effect on, over the Lebedev rules and the Gauss–Legendre × azimuth
//! product rules, measures the relative error of the quantities users read against a reference
//! the study computes itself, times a step, picks the default rule and writes
//! `docs/accuracy-3d.md` with its figure.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use gma_homogenizer::{
    DirectionField, Grid, Material, MaterialSpec, Parallelism, SolidGrid, SphereGrid,
    SphereReduction, build,
};
use gma_kinematics::UnitVector;
use gma_law::{EffectFlags, PairState, Specimen};
use gma_report::{
    Axis, Cell, KeyTable, LegendPosition, LineFigure, LinePanel, MarkdownReport, Marker, Series,
};
use gma_solver::{Quantity, SolidPoint, SolidStage};

/// Options of `accuracy-3d`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the page; the figure goes to its `accuracy/` subfolder.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// A smoke run with a coarse reference and few rules (the numbers are not the study's).
    #[arg(long)]
    quick: bool,
}

/// The quantities, in the order of [`Outcome::values`].
const QUANTITIES: [&str; 6] = [
    "oedometer: S11 at G11 = -0.002",
    "oedometer: S11 at G11 = -0.05",
    "oedometer: K0 at G11 = -0.05",
    "triaxial: q at 0.2 % axial strain of shearing",
    "triaxial: q at 5 % axial strain of shearing",
    "triaxial: epsv at 5 % axial strain of shearing",
];

const SHORT: [&str; 6] = ["S11 early", "S11 late", "K0 late", "q early", "q late", "epsv late"];

/// The strain step of every run (the step's own error is the 2D study's subject).
const STEP: f64 = 1e-3;
/// The cell pressure of the triaxial path (kPa): Toyoura's parameters are set for MPa.
const CELL_KPA: f64 = 1000.0;
/// The rule that picks the default: the cheapest rule whose largest error over the
/// quantities is at most this.
const DEFAULT_RULE_ERROR: f64 = 1e-4;

/// One run's result.
#[derive(Debug, Clone)]
struct Outcome {
    rule: String,
    /// Points of the full rule, and nodes actually computed (octant reduction).
    points: usize,
    nodes: usize,
    values: [f64; 6],
    /// The largest plastic multiplier over the directions at the early and the late points
    /// (m): zero before yield.
    lambda: [f64; 2],
    seconds_per_step: f64,
}

fn material(sphere: SphereGrid) -> anyhow::Result<Box<dyn Material<SolidGrid>>> {
    let mut spec =
        MaterialSpec::new(Specimen::Toyoura.params(), SolidGrid::with_default_density(sphere));
    spec.effects = EffectFlags::default();
    spec.parallelism = Parallelism::Sequential;
    Ok(build(&spec)?)
}

fn max_lambda(fields: &[DirectionField<PairState, UnitVector>]) -> f64 {
    fields.iter().map(|f| f.state.lambda_c.max(f.state.lambda_t)).fold(0.0, f64::max)
}

fn run(rule: String, sphere: SphereGrid) -> anyhow::Result<Outcome> {
    let points = sphere.full_len();
    let m = material(sphere)?;
    let nodes = m.grid().len();
    let start = Instant::now();
    let mut steps = 0;
    // Oedometer, stopping at the early point, then on to the late one.
    let mut p = SolidPoint::new(m.as_ref(), 0.8)?;
    p.run(&[SolidStage::oedometric(-0.002, STEP)])?;
    let early = *p.point();
    let lambda_early = max_lambda(&m.fields(&early.strain, p.states()));
    p.run(&[SolidStage::oedometric(-0.05, STEP)])?;
    let late = *p.point();
    let lambda_late = max_lambda(&m.fields(&late.strain, p.states()));
    steps += p.steps();
    // Drained triaxial from an isotropic state.
    let mut t = SolidPoint::new(m.as_ref(), 0.8)?;
    t.run(&[SolidStage::isotropic(CELL_KPA, STEP)])?;
    // Axial strains of the shearing are counted from its start, as the laboratory does.
    let eps0 = t.point().eps1;
    t.run(&[SolidStage::drained_triaxial(-0.4, STEP).until(Quantity::Eps1, eps0 + 0.002)])?;
    let q_early = t.point().q_kpa;
    t.run(&[SolidStage::drained_triaxial(-0.4, STEP).until(Quantity::Eps1, eps0 + 0.05)])?;
    let tri = *t.point();
    steps += t.steps();
    let seconds = start.elapsed().as_secs_f64();
    Ok(Outcome {
        rule,
        points,
        nodes,
        values: [
            early.stress.xx,
            late.stress.xx,
            late.k0.unwrap_or(f64::NAN),
            q_early,
            tri.q_kpa,
            tri.epsv,
        ],
        lambda: [lambda_early, lambda_late],
        seconds_per_step: seconds / steps as f64,
    })
}

fn worst(o: &Outcome, reference: &[f64; 6]) -> f64 {
    o.values.iter().zip(reference).map(|(v, r)| ((v - r) / r).abs()).fold(0.0, f64::max)
}

/// Runs the study and writes the page.
pub fn run_study(args: &Args) -> anyhow::Result<()> {
    let begin = Instant::now();
    let octant = SphereReduction::Octant;
    let lebedev: Vec<usize> =
        if args.quick { vec![6, 26, 110, 302] } else { SphereGrid::lebedev_sizes().to_vec() };
    let products: Vec<usize> =
        if args.quick { vec![4, 8, 16] } else { vec![2, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96] };
    let mut leb = Vec::new();
    for &n in &lebedev {
        leb.push(run(format!("lebedev {n}"), SphereGrid::lebedev(n, octant)?)?);
        eprintln!("lebedev {n}: {:.3e} s/step", leb.last().unwrap().seconds_per_step);
    }
    let mut prod = Vec::new();
    for &n in &products {
        prod.push(run(format!("product {n} x {}", 2 * n), SphereGrid::product(n, 2 * n, octant)?)?);
        eprintln!("product {n}: {:.3e} s/step", prod.last().unwrap().seconds_per_step);
    }
    // The reference: the finest Lebedev rule; its error is estimated by its difference to the
    // finest product rule, which converges to the same integral by another route.
    let reference = leb.last().context("no Lebedev rule")?.values;
    let check = prod.last().context("no product rule")?;
    let estimate = worst(check, &reference);

    let mut page = MarkdownReport::new("Accuracy and its cost in space: the rule over the sphere");
    page.paragraph(format!(
        "Generated by `cargo xtask accuracy-3d` in {:.0} s on this machine (2 cores, shared; \
         one core used: the runs are sequential). Beyond the paper (`docs/model.md` §10). \
         Toyoura (Table 1) with every effect on, grain-pair density 1/t, strain step {STEP}, \
         every rule with its octant reduction (exact on these coaxial paths, tested to \
         1e-14). Two paths: an oedometric compression to G11 = -0.05 and, from an isotropic \
         compression to {CELL_KPA} kPa, a drained triaxial compression by 5 % axial strain. The \
         largest plastic multiplier over the directions tells before from after yield.",
        begin.elapsed().as_secs_f64()
    ));
    page.paragraph(format!(
        "Errors are relative to the finest Lebedev rule ({}); its own error, estimated by the \
         largest difference to the finest product rule ({}), is {:.1e}. Errors below that \
         estimate are not resolved. Before yield the integrand is smooth and the errors fall \
         fast with the rule's degree; after yield each direction's response has kinks on the \
         sphere where it starts to yield or to damage, and the errors fall slowly and \
         unevenly, for both families alike. Times per step are single measurements on a \
         machine shared with other builds: read them to within a factor of two.",
        leb.last().unwrap().rule,
        check.rule,
        estimate
    ));
    let r = leb.last().unwrap();
    page.paragraph(format!(
        "Largest plastic multiplier (m) at the reference: {:.3e} at G11 = -0.002 (the early \
         points are {} yield), {:.3e} at G11 = -0.05 (after yield).",
        r.lambda[0],
        if r.lambda[0] == 0.0 { "before" } else { "after" },
        r.lambda[1]
    ));
    page.paragraph(format!(
        "The columns: {}; \"worst\" is the largest of them, \"nodes\" the directions computed \
         after the octant reduction.",
        SHORT
            .iter()
            .zip(QUANTITIES)
            .map(|(s, q)| format!("\"{s}\" is {q}"))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    let mut header = vec!["rule", "points", "nodes", "s/step"];
    header.extend(SHORT);
    header.push("worst");
    let table = |rows: &[Outcome]| -> anyhow::Result<KeyTable> {
        let mut t = KeyTable::new(header.clone()).significant_digits(2);
        for o in rows {
            let mut row = vec![
                Cell::from(o.rule.as_str()),
                Cell::from(o.points.to_string().as_str()),
                Cell::from(o.nodes.to_string().as_str()),
                Cell::from(o.seconds_per_step),
            ];
            row.extend(
                o.values.iter().zip(&reference).map(|(v, r)| Cell::from(((v - r) / r).abs())),
            );
            row.push(Cell::from(worst(o, &reference)));
            t.push_row(row)?;
        }
        Ok(t)
    };
    page.heading(2, "Lebedev rules");
    page.table(table(&leb)?);
    page.heading(2, "Gauss–Legendre × azimuth product rules (n polar × 2n azimuthal)");
    page.table(table(&prod)?);

    anyhow::ensure!(
        estimate <= DEFAULT_RULE_ERROR,
        "the reference's estimated error {estimate:e} is above the default's {DEFAULT_RULE_ERROR:e}"
    );
    let default = leb
        .iter()
        .filter(|o| o.rule != r.rule && worst(o, &reference) <= DEFAULT_RULE_ERROR)
        .min_by(|a, b| a.nodes.cmp(&b.nodes))
        .context("no rule meets the default's error")?;
    page.heading(2, "The default rule");
    page.paragraph(format!(
        "The cheapest rule whose largest error over the six quantities is at most \
         {DEFAULT_RULE_ERROR:e}: **{}** ({} nodes under the octant reduction, {:.1e} relative \
         error, {:.2e} s a step). Scenes and Python use it when no rule is given.",
        default.rule,
        default.nodes,
        worst(default, &reference),
        default.seconds_per_step
    ));

    let figures = args.out.join("accuracy");
    std::fs::create_dir_all(&figures)?;
    let series = |rows: &[Outcome], name: &str, marker: Marker| {
        Series::new(
            name,
            rows.iter()
                .filter(|o| o.rule != r.rule)
                .map(|o| (o.nodes as f64, worst(o, &reference).max(1e-17)))
                .collect::<Vec<_>>(),
        )
        .with_markers(marker)
    };
    let panel = LinePanel::new(
        "Largest relative error against nodes computed",
        Axis::log10("nodes (octant)"),
        Axis::log10("largest relative error"),
    )
    .series(series(&leb, "Lebedev", Marker::Circle))
    .series(series(&prod, "product", Marker::Square))
    .legend(LegendPosition::UpperRight);
    LineFigure::single(panel).write(figures.join("sphere"))?;
    page.image("Largest relative error against the number of nodes", "accuracy/sphere.png");
    page.write(args.out.join("accuracy-3d.md"))?;
    println!(
        "wrote {} ({:.0} s)",
        args.out.join("accuracy-3d.md").display(),
        begin.elapsed().as_secs_f64()
    );
    Ok(())
}
