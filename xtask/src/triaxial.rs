//! `cargo xtask triaxial`: the calibration study in space on the KFS tests, written to
//! `docs/triaxial.md` with its figures in `docs/triaxial/` — (d) each drained triaxial test
//! fitted on its own, beside von Wolffersdorff's hypoplasticity with its published parameters
//! (`docs/hypoplasticity/results.json`); (e) the oedometer tests fitted in space with the same
//! configuration; (f) one parameter set per density, fitted jointly on a triaxial test and the
//! oedometer test of the nearest e₀; (g) across densities, one stiffness factor on the
//! parameters Table 1 ties to `k_c`, from the densest-but-one test's fit. Every fit uses
//! `fixtures/kfs/fit-triaxial.toml` (sliding at the contacts on); (d) is also run with
//! `fixtures/kfs/fit-triaxial-frictionless.toml`, the same fit without sliding, as the baseline.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use gma_fit::{FitConfig, JointOutcome, JointProblem, JointReport, TestData, TestReport};
use gma_law::Param;
use gma_report::{Axis, LegendPosition, LineFigure, LinePanel, Marker, Series, palette};

/// Options of `triaxial`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the page (`triaxial.md`); the figures go to its `triaxial/` subfolder.
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// A smoke run on a small rule with one start (the numbers are not the study's).
    #[arg(long)]
    quick: bool,
}

/// The triaxial tests, loosest first, each with the oedometer test of the nearest e₀.
const PAIRS: [(&str, &str); 5] =
    [("TMD2", "OE4"), ("TMD8", "OE6"), ("TMD14", "OE9"), ("TMD16", "OE12"), ("TMD25", "OE12")];
/// The oedometer tests.
const OEDOMETER: [&str; 5] = ["OE1", "OE4", "OE6", "OE9", "OE12"];
/// The test whose own fit anchors (g).
const ANCHOR: &str = "TMD14";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The hypoplastic reference of one test, as `python/benchmarks/hypoplasticity.py` wrote it.
#[derive(Debug, serde::Deserialize)]
struct Reference {
    test: String,
    rms_q_kpa: f64,
    rms_epsv_percent: f64,
    model_peak_q_kpa: f64,
    model_eps1_at_peak_percent: f64,
    model: Curves,
}

#[derive(Debug, serde::Deserialize)]
struct Curves {
    eps1_percent: Vec<f64>,
    q_kpa: Vec<f64>,
    epsv_percent: Vec<f64>,
}

fn test(name: &str) -> anyhow::Result<TestData> {
    let dir = if name.starts_with("TMD") { "fixtures/kfs-triaxial" } else { "fixtures/kfs" };
    let path = root().join(dir).join(format!("{name}.csv"));
    TestData::from_path(&path, None).with_context(|| format!("reading {}", path.display()))
}

fn fit(tests: &[&str], config: &FitConfig, what: &str) -> anyhow::Result<JointOutcome> {
    let data = tests.iter().map(|t| test(t)).collect::<anyhow::Result<Vec<_>>>()?;
    let out = JointProblem::new(data, config)?.fit()?;
    let r = &out.report;
    eprintln!(
        "  {what} {}: rms e {:?}, rms q {:?} kPa, rms εv {:?} %, {} simulations, {:.1} s",
        tests.join("+"),
        r.rms_void_ratio.map(|v| (v * 1e5).round() / 1e5),
        r.rms_q_kpa.map(|v| v.round()),
        r.rms_epsv_percent.map(|v| (v * 100.0).round() / 100.0),
        r.n_simulations,
        r.wall_s
    );
    Ok(out)
}

/// A fit that may fail without stopping the study: its failure is one of its results.
fn attempt(tests: &[&str], config: &FitConfig, what: &str) -> Result<JointOutcome, String> {
    fit(tests, config, what).map_err(|e| {
        let message = format!("{e:#}");
        eprintln!("  {what} {}: failed: {message}", tests.join("+"));
        message
    })
}

/// The table row of a fit that failed.
fn failed_row(name: &str, message: &str, columns: usize) -> String {
    let mut row = format!("| {name} | failed: {} |", message.replace('|', "/"));
    for _ in 2..columns {
        row.push_str(" – |");
    }
    row
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

/// The ε₁ (%) at the largest model deviator, over the measured rows.
fn model_peak(t: &TestReport) -> (f64, f64) {
    t.triaxial_points
        .iter()
        .map(|p| (p.model_q_kpa, p.eps1_percent))
        .fold((f64::NEG_INFINITY, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

fn data_peak(t: &TestReport) -> (f64, f64) {
    t.triaxial_points
        .iter()
        .map(|p| (p.q_kpa, p.eps1_percent))
        .fold((f64::NEG_INFINITY, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

fn not_identifiable(r: &JointReport) -> String {
    if r.not_identifiable.is_empty() {
        "none".into()
    } else {
        r.not_identifiable.iter().map(|u| u.name.as_str()).collect::<Vec<_>>().join(", ")
    }
}

fn fitted_values(r: &JointReport) -> String {
    r.parameters
        .iter()
        .filter(|p| p.fitted)
        .map(|p| {
            let se = p
                .relative_standard_error
                .filter(|_| p.identifiable == Some(true))
                .map_or("*".to_owned(), |s| format!(" ± {:.0} %", 100.0 * s));
            format!("{} = {:.3e}{se}", p.name, p.value)
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The figure of (d): q and εv against ε₁ per test, data, GMA and hypoplasticity.
fn figure(own: &[JointOutcome], refs: &[&Reference], stem: &Path) -> anyhow::Result<()> {
    let mut f =
        LineFigure::grid("(d) drained triaxial tests: data, GMA fitted, hypoplasticity", 2, 5)
            .size(2400, 930);
    let mut q_panels = Vec::new();
    let mut v_panels = Vec::new();
    for (out, r) in own.iter().zip(refs) {
        let t = &out.report.tests[0];
        let p = &t.triaxial_points;
        for (k, panels) in [(0, &mut q_panels), (1, &mut v_panels)] {
            let (label, y) = if k == 0 { ("q (kPa)", "deviator") } else { ("εv (%)", "volume") };
            let mut panel = LinePanel::new(
                format!("{} {y} (e₀ {:.3})", t.name, t.initial_void_ratio),
                Axis::linear("ε₁ (%)"),
                Axis::linear(label),
            )
            .legend(LegendPosition::Auto);
            let pick = |q: &gma_fit::TriaxialPoint| if k == 0 { q.q_kpa } else { q.epsv_percent };
            let model = |q: &gma_fit::TriaxialPoint| {
                if k == 0 { q.model_q_kpa } else { q.model_epsv_percent }
            };
            panel.push(
                Series::new(
                    "data",
                    p.iter().step_by(3).map(|q| (q.eps1_percent, pick(q))).collect::<Vec<_>>(),
                )
                .markers_only(Marker::Circle)
                .with_color(palette(1)),
            );
            panel.push(
                Series::new(
                    "GMA",
                    p.iter().map(|q| (q.eps1_percent, model(q))).collect::<Vec<_>>(),
                )
                .with_color(palette(0)),
            );
            let ys = if k == 0 { &r.model.q_kpa } else { &r.model.epsv_percent };
            panel.push(
                Series::new(
                    "hypoplasticity",
                    r.model
                        .eps1_percent
                        .iter()
                        .copied()
                        .zip(ys.iter().copied())
                        .collect::<Vec<_>>(),
                )
                .with_color(palette(2))
                .dashed(),
            );
            panels.push(panel);
        }
    }
    for p in q_panels.into_iter().chain(v_panels) {
        f = f.panel(p);
    }
    f.write(stem)?;
    Ok(())
}

/// Runs the study and writes the page and its figures.
/// The fit configuration of `fixtures/kfs/<name>`, or its smoke-run variant.
fn config_of(name: &str, quick: bool) -> anyhow::Result<FitConfig> {
    let path = root().join("fixtures/kfs").join(name);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    if !quick {
        return FitConfig::from_toml(&text).with_context(|| format!("reading {}", path.display()));
    }
    let mut config = FitConfig::from_toml(
        &text.replace("points = 590", "points = 50").replace("starts = 4", "starts = 1"),
    )?;
    config.max_step = 4e-3;
    Ok(config)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let clock = Instant::now();
    let config = config_of("fit-triaxial.toml", args.quick)?;
    let frictionless = config_of("fit-triaxial-frictionless.toml", args.quick)?;
    let refs_path = root().join("docs/hypoplasticity/results.json");
    let refs: Vec<Reference> = serde_json::from_str(&std::fs::read_to_string(&refs_path)?)
        .with_context(|| format!("reading {}", refs_path.display()))?;
    let reference = |name: &str| refs.iter().find(|r| r.test == name);

    // (d) each triaxial test on its own, with and without sliding.
    let mut own = Vec::new();
    let mut base = Vec::new();
    for (tmd, _) in PAIRS {
        own.push(fit(&[tmd], &config, "(d)")?);
        base.push(fit(&[tmd], &frictionless, "(d) without sliding")?);
    }
    // (e) the oedometer tests in space.
    let mut oe = Vec::new();
    for name in OEDOMETER {
        oe.push((name, attempt(&[name], &config, "(e)")));
    }
    // (f) one parameter set per density.
    let mut joint = Vec::new();
    for (tmd, oed) in PAIRS {
        joint.push((format!("{oed} + {tmd}"), attempt(&[oed, tmd], &config, "(f)")));
    }
    // (g) the anchor's parameters, one factor on those tied to k_c.
    let anchor = PAIRS.iter().position(|(t, _)| *t == ANCHOR).expect("the anchor is a test");
    let mut scaled_config = config.clone().with_k_c_scaling();
    scaled_config.free = vec![Param::KC];
    scaled_config.bounds.retain(|b| b.param == Param::KC);
    scaled_config.base.params = own[anchor].params;
    let mut scaled = Vec::new();
    for (tmd, _) in PAIRS {
        scaled.push((tmd, attempt(&[tmd], &scaled_config, "(g)")));
    }

    let dir = args.out.join("triaxial");
    std::fs::create_dir_all(&dir)?;
    let ordered: Vec<&Reference> = PAIRS
        .iter()
        .map(|(t, _)| reference(t).with_context(|| format!("no reference for {t}")))
        .collect::<anyhow::Result<_>>()?;
    figure(&own, &ordered, &dir.join("d_triaxial"))?;

    let mut s = String::new();
    let e = config.base.effects;
    writeln!(s, "# The calibration study in space: KFS triaxial and oedometer tests\n")?;
    writeln!(
        s,
        "*Beyond the paper.* Generated by `cargo xtask triaxial`{} in {:.0} s on this machine \
         (2 cores). Every fit is the joint fit of `docs/calibration.md` (\"Several tests, and \
         triaxial tests\") with `fixtures/kfs/fit-triaxial.toml`: free {}, {} starts, \
         `max_step` {}, effects {}. Hypoplasticity is von Wolffersdorff's with the published KFS \
         parameters, not fitted (`docs/hypoplasticity.md`).\n",
        if args.quick { " --quick (a smoke run: not the study's numbers)" } else { "" },
        clock.elapsed().as_secs_f64(),
        config.free.iter().map(|p| format!("`{}`", p.name())).collect::<Vec<_>>().join(", "),
        config.starts,
        config.max_step,
        serde_json::to_string(&e)?,
    )?;
    writeln!(s, "## (d) Each triaxial test fitted on its own, beside hypoplasticity\n")?;
    writeln!(
        s,
        "| test | e₀ | σ₃ (kPa) | RMS q (kPa) | RMS q / peak | RMS εv (%) | peak q data / GMA / hypo. (kPa) | ε₁ at peak data / GMA / hypo. (%) | hypo. RMS q (kPa) | hypo. RMS εv (%) | without sliding: RMS q (kPa), RMS εv (%) | not identifiable |"
    )?;
    writeln!(
        s,
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | --- | ---: | ---: | --- | --- |"
    )?;
    for ((out, r), b) in own.iter().zip(&ordered).zip(&base) {
        let t = &out.report.tests[0];
        let bt = &b.report.tests[0];
        let (dq, de) = data_peak(t);
        let (mq, me) = model_peak(t);
        writeln!(
            s,
            "| {} | {:.4} | {:.1} | {} | {:.1} % | {} | {:.0} / {:.0} / {:.0} | {:.1} / {:.1} / {:.1} | {:.1} | {:.2} | {}, {} | {} |",
            t.name,
            t.initial_void_ratio,
            t.cell_pressure_kpa.unwrap_or(f64::NAN),
            opt(t.rms_q_kpa, 1),
            100.0 * t.rms_q_kpa.unwrap_or(f64::NAN) / dq,
            opt(t.rms_epsv_percent, 2),
            dq,
            mq,
            r.model_peak_q_kpa,
            de,
            me,
            r.model_eps1_at_peak_percent,
            r.rms_q_kpa,
            r.rms_epsv_percent,
            opt(bt.rms_q_kpa, 1),
            opt(bt.rms_epsv_percent, 2),
            not_identifiable(&out.report),
        )?;
    }
    writeln!(s, "\n![(d)](triaxial/d_triaxial.png)\n")?;
    writeln!(s, "The fitted parameters (`*`: not identifiable):\n")?;
    for out in &own {
        writeln!(s, "- {}: {}", out.report.tests[0].name, fitted_values(&out.report))?;
    }
    writeln!(s, "\n## (e) The oedometer tests fitted in space with the same configuration\n")?;
    writeln!(s, "| test | e₀ | RMS e | not identifiable |")?;
    writeln!(s, "| --- | ---: | ---: | --- |")?;
    for (name, out) in &oe {
        let out = match out {
            Ok(out) => out,
            Err(m) => {
                writeln!(s, "{}", failed_row(name, m, 4))?;
                continue;
            }
        };
        let t = &out.report.tests[0];
        writeln!(
            s,
            "| {} | {:.5} | {} | {} |",
            t.name,
            t.initial_void_ratio,
            opt(t.rms_void_ratio, 5),
            not_identifiable(&out.report)
        )?;
    }
    writeln!(
        s,
        "\n## (f) One parameter set per density: a triaxial test and the oedometer test of the nearest e₀\n"
    )?;
    writeln!(
        s,
        "| tests | RMS e (OE) | RMS q (kPa) | RMS εv (%) | RMS q alone (d) | not identifiable |"
    )?;
    writeln!(s, "| --- | ---: | ---: | ---: | ---: | --- |")?;
    for ((name, out), alone) in joint.iter().zip(&own) {
        let out = match out {
            Ok(out) => out,
            Err(m) => {
                writeln!(s, "{}", failed_row(name, m, 6))?;
                continue;
            }
        };
        let r = &out.report;
        writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            r.tests.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(" + "),
            opt(r.rms_void_ratio, 5),
            opt(r.rms_q_kpa, 1),
            opt(r.rms_epsv_percent, 2),
            opt(alone.report.rms_q_kpa, 1),
            not_identifiable(r)
        )?;
    }
    writeln!(
        s,
        "\n## (g) Across densities: {ANCHOR}'s parameters with one factor on those Table 1 ties to k_c\n"
    )?;
    writeln!(s, "| test | e₀ | factor on k_c | RMS q (kPa) | RMS εv (%) | own fit RMS q (kPa) |")?;
    writeln!(s, "| --- | ---: | ---: | ---: | ---: | ---: |")?;
    let k_anchor = own[anchor].params.k_c;
    for ((name, out), alone) in scaled.iter().zip(&own) {
        let out = match out {
            Ok(out) => out,
            Err(m) => {
                writeln!(s, "{}", failed_row(name, m, 6))?;
                continue;
            }
        };
        let t = &out.report.tests[0];
        writeln!(
            s,
            "| {} | {:.4} | {:.3} | {} | {} | {} |",
            t.name,
            t.initial_void_ratio,
            out.params.k_c / k_anchor,
            opt(t.rms_q_kpa, 1),
            opt(t.rms_epsv_percent, 2),
            opt(alone.report.tests[0].rms_q_kpa, 1)
        )?;
    }
    writeln!(s, "\n## What the study shows\n")?;
    let better_g = scaled
        .iter()
        .zip(&own)
        .filter(|((_, g), d)| {
            g.as_ref().is_ok_and(|g| g.report.tests[0].rms_q_kpa < d.report.tests[0].rms_q_kpa)
        })
        .count();
    let better_f = joint
        .iter()
        .zip(&own)
        .filter(|((_, f), d)| f.as_ref().is_ok_and(|f| f.report.rms_q_kpa < d.report.rms_q_kpa))
        .count();
    let failures = oe
        .iter()
        .map(|(_, o)| o.is_err())
        .chain(joint.iter().map(|(_, o)| o.is_err()))
        .chain(scaled.iter().map(|(_, o)| o.is_err()))
        .filter(|f| *f)
        .count();
    let converged = own.iter().filter(|o| o.report.converged).count();
    let beaten = own
        .iter()
        .zip(&ordered)
        .filter(|(o, r)| o.report.rms_q_kpa.is_some_and(|q| q < r.rms_q_kpa))
        .count();
    let helped =
        own.iter().zip(&base).filter(|(o, b)| o.report.rms_q_kpa < b.report.rms_q_kpa).count();
    let dilating = own
        .iter()
        .filter(|o| {
            // The shearing stage: εv (compression positive) falls from its largest value.
            o.runs.first().is_some_and(|(_, h)| match h {
                gma_fit::TestHistory::Space(h) => {
                    let shear = &h.points[h.stage_ends.first().copied().unwrap_or(0)..];
                    let top = shear.iter().map(|p| p.epsv).fold(f64::NEG_INFINITY, f64::max);
                    shear.last().is_some_and(|p| p.epsv < top - 1e-4)
                }
                gma_fit::TestHistory::Plane(_) => false,
            })
        })
        .count();
    writeln!(
        s,
        "- The GMA's RMS q is below hypoplasticity's on {beaten} of {n} triaxial tests; sliding \
         at the contacts lowers it against the same fit without sliding on {helped} of {n}, and \
         the fitted model turns from contraction to dilation while shearing (εv falls by more than \
         0.01 %) on {dilating} of {n}.\n\
         - {converged} of the {n} own fits (d) converged (projected gradient small); in \
         {better_g} of {n} tests the one-factor refit (g) from {ANCHOR}'s parameters reaches a \
         lower RMS q than the test's own fit, and in {better_f} of {n} the joint fit with an \
         oedometer test (f) does: the triaxial objective of this law is flat and multimodal, and \
         the multi-start stops short of its minimum.\n\
         - {failures} of the fits of (e)–(g) failed (their rows say why).\n\
         - Effects: {effects}. `docs/model.md` §11.9 says what bounds the deviator in this \
         law and what does not.",
        n = own.len(),
        effects = serde_json::to_string(&e)?,
    )?;
    let page = args.out.join("triaxial.md");
    std::fs::write(&page, s)?;
    eprintln!(
        "wrote {} and {} in {:.0} s",
        page.display(),
        dir.display(),
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}
