//! The figure datasets (CSV with units in the header) and drawings (SVG, PNG) of the paper's
//! Figs. 3–16, drawn the way the paper draws them: compression positive.

use std::path::{Path, PathBuf};

use anyhow::Context;
use gma_law::Specimen;
use gma_report::{
    Axis, FigureFiles, LineFigure, LinePanel, PolarGrid, PolarPanel, RadialScale, Series, Table,
};
use gma_scene::{PolarRow, PolarSnapshot};
use gma_solver::{HistoryPoint, Stop};

use super::runs::{LEVELS_PER_WINDOW, PEAKS_MPA, Purpose, Run, WINDOWS, find};
use super::schedule::Queue;

/// A written figure: its id, title and files.
#[derive(Debug, Clone)]
pub struct Figure {
    /// `fig3`, `fig9a`, `fig12_1pct`, …
    pub id: String,
    /// The title drawn on it.
    pub title: String,
    /// The dataset.
    pub csv: PathBuf,
    /// The PNG drawing.
    pub png: PathBuf,
}

/// How a specimen is named in legends.
pub fn display_name(s: Specimen) -> &'static str {
    match s {
        Specimen::GlassBeads => "glass beads (dense)",
        Specimen::Toyoura => "Toyoura sand (mid-dense)",
        Specimen::Masado => "Masado sand (loose)",
    }
}

/// The names of the four stages of the two-cycle run.
pub const CYCLE_STAGES: [&str; 4] =
    ["1st loading", "1st unloading", "2nd loading", "2nd unloading"];

fn branch(stage: usize) -> &'static str {
    if stage % 2 == 0 { "loading" } else { "unloading" }
}

/// The column of `f` over `rows`.
fn col<R>(rows: &[R], f: impl Fn(&R) -> f64) -> Vec<f64> {
    rows.iter().map(f).collect()
}

/// A point of a run's history, as a row of a table.
type RunPoint<'r> = (&'r Run, &'r HistoryPoint);

/// A table of `rows` with their specimen and branch, to which the numbers are added.
fn by_specimen_and_branch(rows: &[RunPoint]) -> Table {
    Table::new()
        .labels("specimen", rows.iter().map(|(r, _)| r.specimen.name()))
        .labels("stage", rows.iter().map(|(_, p)| branch(p.stage)))
}

fn points(h: &[HistoryPoint], f: impl Fn(&HistoryPoint) -> Option<(f64, f64)>) -> Vec<(f64, f64)> {
    h.iter().filter_map(f).collect()
}

/// Where a figure group puts its files: each file (a dataset, or a figure's SVG and PNG) is a
/// task of the queue whose priority is its estimated cost in µs, so that the longest start
/// first and the last to finish are short.
pub struct Writer<'q, 's> {
    out: &'s Path,
    queue: &'q Queue<'s>,
    figures: Vec<Figure>,
}

impl<'q, 's> Writer<'q, 's> {
    /// A writer into `out`, queueing its files on `queue`.
    pub fn new(out: &'s Path, queue: &'q Queue<'s>) -> Self {
        Self { out, queue, figures: Vec::new() }
    }

    /// The figures queued, in the order queued.
    pub fn into_figures(self) -> Vec<Figure> {
        self.figures
    }

    /// Queues `data` as `<id>.csv` for each of `ids` (a dataset that several figures share is
    /// formatted once and the file copied); returns its number of rows.
    fn csv(&self, ids: &[&str], data: Table) -> anyhow::Result<usize> {
        let rows = data.n_rows()?;
        let paths: Vec<PathBuf> = ids.iter().map(|id| self.out.join(format!("{id}.csv"))).collect();
        // About 0.2 µs a row of six columns.
        self.queue.push(rows as u64 / 5, format!("{}.csv", ids.join(", ")), move |_| {
            data.write_csv(&paths[0])?;
            for to in &paths[1..] {
                std::fs::copy(&paths[0], to).with_context(|| {
                    format!("copying {} to {}", paths[0].display(), to.display())
                })?;
            }
            Ok(())
        });
        Ok(rows)
    }

    /// Lists the figure `id` (its dataset `<id>.csv`) and returns the stem of its drawings.
    fn figure(&mut self, id: &str, title: &str) -> PathBuf {
        let stem = self.out.join(id);
        let png = FigureFiles::from_stem(&stem).png;
        let csv = self.out.join(format!("{id}.csv"));
        self.figures.push(Figure { id: id.into(), title: title.into(), csv, png });
        stem
    }

    /// Queues `figure` as `<id>.svg` and `<id>.png`; `points` (about the rows of its dataset)
    /// estimates its cost.
    fn line(&mut self, id: &str, figure: LineFigure, title: &str, points: usize) {
        let stem = self.figure(id, title);
        let cost = 6_000 + points as u64 * 3 / 5;
        self.queue.push(cost, format!("{id}.svg, png"), move |_| {
            figure.write(stem)?;
            Ok(())
        });
    }

    /// Queues `figure` as `<id>.svg` and `<id>.png`, as [`Writer::line`].
    fn polar(&mut self, id: &str, figure: PolarGrid, title: &str, points: usize) {
        let stem = self.figure(id, title);
        let cost = 6_000 + points as u64 * 3 / 5;
        self.queue.push(cost, format!("{id}.svg, png"), move |_| {
            figure.write(stem)?;
            Ok(())
        });
    }
}

/// The figures drawn from one set of runs: which runs, and how they are drawn.
pub struct Group {
    /// Named in `--timings`.
    pub name: String,
    /// The runs it draws (by purpose and specimen), in the order handed to `draw`.
    pub needs: Vec<(Purpose, Specimen)>,
    /// Builds the figures' series and tables from those runs and queues their files.
    #[allow(clippy::type_complexity)]
    pub draw: Box<dyn Fn(&mut Writer<'_, '_>, &[&Run]) -> anyhow::Result<()> + Send + Sync>,
}

/// The Toyoura two-cycle run stopping its unloadings at `stop`.
fn two_cycles<'a>(runs: &'a [&Run], stop: Stop) -> &'a Run {
    find(runs, Purpose::TwoCycles(stop), Specimen::Toyoura)
}

/// Every group of figures, in the paper's order.
pub fn groups() -> Vec<Group> {
    let all = |purpose: Purpose| Specimen::ALL.iter().map(move |&s| (purpose, s));
    let mut groups = vec![
        Group {
            name: "fig3-6".into(),
            needs: all(Purpose::Peak(22.5)).collect(),
            draw: Box::new(fig3_to_6),
        },
        Group {
            name: "fig7-8".into(),
            needs: PEAKS_MPA.iter().flat_map(|&p| all(Purpose::Peak(p))).collect(),
            draw: Box::new(fig7_8),
        },
        Group {
            name: "fig9-10".into(),
            needs: all(Purpose::Strain).collect(),
            draw: Box::new(fig9_10),
        },
    ];
    for (suffix, stop, note) in [
        ("", Stop::S22Zero, "unloaded to S22 = 0 exactly"),
        ("_1pct", Stop::StartFraction(0.01), "unloaded to 1 % of each peak"),
    ] {
        let needs = vec![(Purpose::TwoCycles(stop), Specimen::Toyoura)];
        groups.push(Group {
            name: format!("fig11{suffix}"),
            needs: needs.clone(),
            draw: Box::new(move |w, runs| fig11(w, two_cycles(runs, stop), suffix, note)),
        });
        for field in FIELDS {
            groups.push(Group {
                name: format!("{}{suffix}", field.2),
                needs: needs.clone(),
                draw: Box::new(move |w, runs| {
                    polar_figure(w, two_cycles(runs, stop), suffix, note, field)
                }),
            });
        }
    }
    groups
}

fn fig3_to_6(w: &mut Writer<'_, '_>, runs: &[&Run]) -> anyhow::Result<()> {
    let peak_runs: Vec<&Run> =
        Specimen::ALL.iter().map(|&s| find(runs, Purpose::Peak(22.5), s)).collect();
    let all: Vec<RunPoint> =
        peak_runs.iter().flat_map(|&r| r.history.points.iter().map(move |p| (r, p))).collect();
    let loading: Vec<RunPoint> = all.iter().copied().filter(|(_, p)| p.stage == 0).collect();

    // Fig. 3: σ22 against G, loading and unloading.
    let title = "Fig. 3 — σ22 against G, loaded to 22.5 MPa and unloaded to S22 = 0";
    let mut panel = LinePanel::new(title, Axis::linear("G (–)"), Axis::linear("σ22 (MPa)"));
    for r in &peak_runs {
        panel.push(Series::new(
            display_name(r.specimen),
            points(&r.history.points, |p| Some((p.g, p.sigma22_mpa))),
        ));
    }
    let data = by_specimen_and_branch(&all)
        .numbers("G", col(&all, |(_, p)| p.g))
        .numbers("sigma22_MPa", col(&all, |(_, p)| p.sigma22_mpa));
    let rows = w.csv(&["fig3"], data)?;
    w.line("fig3", LineFigure::single(panel), title, rows);

    // Fig. 4: void ratio against log σ22 on loading.
    let title = "Fig. 4 — void ratio e against σ22 on loading";
    let mut panel = LinePanel::new(title, Axis::log10("σ22 (MPa)"), Axis::linear("e (–)"));
    for r in &peak_runs {
        panel.push(Series::new(
            display_name(r.specimen),
            points(r.history.stage(0), |p| Some((p.sigma22_mpa, p.void_ratio))),
        ));
    }
    let data = by_specimen_and_branch(&loading)
        .numbers("sigma22_MPa", col(&loading, |(_, p)| p.sigma22_mpa))
        .numbers("e", col(&loading, |(_, p)| p.void_ratio));
    let rows = w.csv(&["fig4"], data)?;
    w.line("fig4", LineFigure::single(panel), title, rows);

    // Fig. 5: the magnitude of the volumetric strain against log σ22 on loading.
    let title = "Fig. 5 — volumetric strain |G_V| against σ22 on loading";
    let mut panel =
        LinePanel::new(title, Axis::log10("σ22 (MPa)"), Axis::linear("|G_V| = |G11 + G22| (–)"));
    for r in &peak_runs {
        panel.push(Series::new(
            display_name(r.specimen),
            points(r.history.stage(0), |p| Some((p.sigma22_mpa, p.g_v.abs()))),
        ));
    }
    let data = by_specimen_and_branch(&loading)
        .numbers("sigma22_MPa", col(&loading, |(_, p)| p.sigma22_mpa))
        .numbers("G_V", col(&loading, |(_, p)| p.g_v));
    let rows = w.csv(&["fig5"], data)?;
    w.line("fig5", LineFigure::single(panel), title, rows);

    // Fig. 6: K0 against σ22, loading solid, unloading dashed.
    let title = "Fig. 6 — K0 = σ11/σ22 against σ22 (unloading dashed)";
    // K0 → −∞ as σ22 → 0 once σ11 has changed sign at the end of the unloading; the axis
    // shows the physical range and the CSV keeps every value.
    let mut panel = LinePanel::new(
        title,
        Axis::linear("σ22 (MPa)"),
        Axis::linear("K0 (–)").with_range(-0.25, 1.0),
    );
    for (i, r) in peak_runs.iter().enumerate() {
        let color = gma_report::palette(i);
        for stage in 0..2 {
            let pts = points(r.history.stage(stage), |p| p.k0.map(|k| (p.sigma22_mpa, k)));
            let s = Series::new(format!("{}, {}", display_name(r.specimen), branch(stage)), pts)
                .with_color(color);
            panel.push(if stage == 0 { s } else { s.dashed() });
        }
    }
    let data = by_specimen_and_branch(&all)
        .numbers("sigma22_MPa", col(&all, |(_, p)| p.sigma22_mpa))
        .numbers("K0", col(&all, |(_, p)| p.k0.unwrap_or(f64::NAN)));
    let rows = w.csv(&["fig6"], data)?;
    w.line("fig6", LineFigure::single(panel), title, rows);
    Ok(())
}

fn fig7_8(w: &mut Writer<'_, '_>, runs: &[&Run]) -> anyhow::Result<()> {
    let mut rows: Vec<(Specimen, f64, &HistoryPoint)> = Vec::new();
    let title7 = "Fig. 7 — σ22 against G, unloaded to S22 = 0 from four peaks";
    let title8 = "Fig. 8 — σ11 against σ22, the runs of Fig. 7";
    let mut fig7 = LineFigure::grid(title7, 1, 3).size(1500, 520);
    let mut fig8 = LineFigure::grid(title8, 1, 3).size(1500, 520);
    for (k, s) in Specimen::ALL.into_iter().enumerate() {
        let letter = ["(a)", "(b)", "(c)"][k];
        let mut p7 = LinePanel::new(
            format!("{letter} {}", display_name(s)),
            Axis::linear("G (–)"),
            Axis::linear("σ22 (MPa)"),
        );
        let mut p8 = LinePanel::new(
            format!("{letter} {}", display_name(s)),
            Axis::linear("σ22 (MPa)"),
            Axis::linear("σ11 (MPa)"),
        );
        for peak in PEAKS_MPA {
            let r = find(runs, Purpose::Peak(peak), s);
            let name = format!("peak {peak} MPa");
            p7.push(Series::new(
                name.clone(),
                points(&r.history.points, |p| Some((p.g, p.sigma22_mpa))),
            ));
            p8.push(Series::new(
                name,
                points(&r.history.points, |p| Some((p.sigma22_mpa, p.sigma11_mpa))),
            ));
            rows.extend(r.history.points.iter().map(|p| (s, peak, p)));
        }
        fig7 = fig7.panel(p7);
        fig8 = fig8.panel(p8);
    }
    // The columns in the order specimen, peak_MPa, stage, G, sigma11_MPa, sigma22_MPa.
    let data = Table::new()
        .labels("specimen", rows.iter().map(|(s, _, _)| s.name()))
        .numbers("peak_MPa", col(&rows, |r| r.1))
        .labels("stage", rows.iter().map(|(_, _, p)| branch(p.stage)))
        .numbers("G", col(&rows, |(_, _, p)| p.g))
        .numbers("sigma11_MPa", col(&rows, |(_, _, p)| p.sigma11_mpa))
        .numbers("sigma22_MPa", col(&rows, |(_, _, p)| p.sigma22_mpa));
    let rows = w.csv(&["fig7", "fig8"], data)?;
    w.line("fig7", fig7, title7, rows);
    w.line("fig8", fig8, title8, rows);
    Ok(())
}

fn fig9_10(w: &mut Writer<'_, '_>, runs: &[&Run]) -> anyhow::Result<()> {
    let strain_runs: Vec<&Run> =
        Specimen::ALL.iter().map(|&s| find(runs, Purpose::Strain, s)).collect();
    let title_a = "Fig. 9a — −S22 against G, loaded to G = 0.1";
    let title_b = "Fig. 9b — −S22/(k_c L²) against G: one curve";
    let title10 = "Fig. 10 — −S11 against −S22, the runs of Fig. 9";
    let mut a = LinePanel::new(title_a, Axis::linear("G (–)"), Axis::linear("−S22 (N/m)"));
    let mut b = LinePanel::new(title_b, Axis::linear("G (–)"), Axis::linear("−S22/(k_c L²) (–)"));
    let mut c = LinePanel::new(title10, Axis::linear("−S22 (N/m)"), Axis::linear("−S11 (N/m)"));
    for (i, r) in strain_runs.iter().enumerate() {
        let p = r.specimen.params();
        let norm = p.k_c * p.l * p.l;
        let name = display_name(r.specimen);
        a.push(Series::new(name, points(&r.history.points, |q| Some((q.g, -q.stress.yy)))));
        // Dashes of different lengths would hide nothing: the three curves coincide, so the
        // later ones are drawn as markers over the first.
        let sb = Series::new(name, points(&r.history.points, |q| Some((q.g, -q.stress.yy / norm))));
        b.push(match i {
            0 => sb,
            1 => sb.markers_only(gma_report::Marker::Circle),
            _ => sb.markers_only(gma_report::Marker::Cross),
        });
        c.push(Series::new(
            name,
            points(&r.history.points, |q| Some((-q.stress.yy, -q.stress.xx))),
        ));
    }
    let rows: Vec<RunPoint> =
        strain_runs.iter().flat_map(|&r| r.history.points.iter().map(move |p| (r, p))).collect();
    let norm = |r: &Run| {
        let p = r.specimen.params();
        p.k_c * p.l * p.l
    };
    let data = Table::new()
        .labels("specimen", rows.iter().map(|(r, _)| r.specimen.name()))
        .labels(
            "stage",
            rows.iter().map(|(_, q)| if q.stage < 2 { "loading" } else { "unloading" }),
        )
        .numbers("G", col(&rows, |(_, q)| q.g))
        .numbers("S11_N_per_m", col(&rows, |(_, q)| q.stress.xx))
        .numbers("S22_N_per_m", col(&rows, |(_, q)| q.stress.yy))
        .numbers("S22_over_kc_L2", col(&rows, |(r, q)| q.stress.yy / norm(r)));
    let rows = w.csv(&["fig9a", "fig9b", "fig10"], data)?;
    w.line("fig9a", LineFigure::single(a), title_a, rows);
    // Points of Fig. 9b are dense; thin them for the markers so the line underneath shows.
    w.line("fig9b", LineFigure::single(thin_markers(b)), title_b, rows);
    w.line("fig10", LineFigure::single(c), title10, rows);
    Ok(())
}

/// Keeps one point in 40 of marker-only series, so that markers stay legible.
fn thin_markers(mut panel: LinePanel) -> LinePanel {
    for s in &mut panel.series {
        if s.style.line == gma_report::LineKind::None {
            s.points = s.points.iter().copied().step_by(40).collect();
        }
    }
    panel
}

fn fig11(w: &mut Writer<'_, '_>, run: &Run, suffix: &str, note: &str) -> anyhow::Result<()> {
    let id = format!("fig11{suffix}");
    let title = format!("Fig. 11 — −S22 against G, two cycles, {note}");
    let mut panel = LinePanel::new(&title, Axis::linear("G (–)"), Axis::linear("−S22 (N/m)"));
    let mut rows: Vec<(&'static str, &HistoryPoint)> = Vec::new();
    for (k, name) in CYCLE_STAGES.iter().enumerate() {
        let pts = points(run.history.stage(k), |p| Some((p.g, -p.stress.yy)));
        let s = Series::new(*name, pts);
        panel.push(if k % 2 == 1 { s.dashed() } else { s });
        rows.extend(run.history.stage(k).iter().map(|p| (*name, p)));
    }
    let data = Table::new()
        .labels("stage", rows.iter().map(|(name, _)| *name))
        .numbers("G", col(&rows, |(_, p)| p.g))
        .numbers("S22_N_per_m", col(&rows, |(_, p)| p.stress.yy))
        .numbers("sigma22_MPa", col(&rows, |(_, p)| p.sigma22_mpa));
    let rows = w.csv(&[&id], data)?;
    w.line(&id, LineFigure::single(panel), &title, rows);
    Ok(())
}

/// The per-direction fields of Figs. 12–16: name, unit, file id and value.
pub type Field = (&'static str, &'static str, &'static str, fn(&PolarRow) -> f64);

pub const FIELDS: [Field; 5] = [
    ("elastic energy U", "U (J/m²)", "fig12", |r| r.u),
    ("normal damage D_η", "D_η (–)", "fig13", |r| r.d_eta),
    ("tangential damage D_τ", "D_τ (–)", "fig14", |r| r.d_tau),
    ("compression plastic variable λ_c", "λ_c (m)", "fig15", |r| r.lambda_c),
    ("tension plastic variable λ_t", "λ_t (m)", "fig16", |r| r.lambda_t),
];

fn in_window(g: f64, (lo, hi): (f64, f64)) -> bool {
    g >= lo - 1e-12 && g <= hi + 1e-12
}

fn polar_figure(
    w: &mut Writer<'_, '_>,
    run: &Run,
    suffix: &str,
    note: &str,
    (name, unit, fig, value): Field,
) -> anyhow::Result<()> {
    {
        let id = format!("{fig}{suffix}");
        let title = format!(
            "{} — {name} per direction, Toyoura sand, {note}",
            id.replace("fig", "Fig. ").replace("_1pct", "")
        );
        let mut polar = PolarGrid::new(&title, 4, 4)
            .radial_label(unit)
            .ramp_label("the order in which the stage passes its G levels")
            // Each panel on its own (labelled) scale, as the paper draws them: on a common
            // scale the early windows are dots.
            .radial_scale(RadialScale::PerPanel);
        // The table's columns, filled a direction at a time.
        let (mut stages, mut los, mut his) = (Vec::new(), Vec::new(), Vec::new());
        let (mut gs, mut thetas, mut values) = (Vec::new(), Vec::new(), Vec::new());
        for (k, stage) in CYCLE_STAGES.iter().enumerate() {
            let snaps: Vec<&PolarSnapshot> = run.polar.iter().filter(|s| s.stage == k).collect();
            for &(lo, hi) in &WINDOWS {
                let mut panel = PolarPanel::new(format!("{stage}, G ∈ [{lo}, {hi}]"));
                let in_panel: Vec<_> = snaps.iter().filter(|s| in_window(s.g, (lo, hi))).collect();
                if in_panel.is_empty() {
                    let span = run.history.stage(k);
                    let (a, b) = (span[0].g, span[span.len() - 1].g);
                    panel = panel.note(format!("not reached: the stage runs G = {a:.4} → {b:.4}"));
                }
                // A field that is zero in every direction at every level of the window (λ_t
                // before any unloading) is said so, rather than drawn as dots at the centre.
                let all_zero = !in_panel.is_empty()
                    && in_panel.iter().all(|s| s.rows.iter().all(|r| value(r) == 0.0));
                if all_zero {
                    panel = panel.note(format!(
                        "{} = 0 in every direction",
                        unit.split(' ').next().unwrap_or(name)
                    ));
                }
                for snap in in_panel.iter().take(LEVELS_PER_WINDOW) {
                    let curve: Vec<(f64, f64)> =
                        snap.rows.iter().map(|r| (r.theta, value(r))).collect();
                    for &(theta, v) in &curve {
                        stages.push(*stage);
                        los.push(lo);
                        his.push(hi);
                        gs.push(snap.g);
                        thetas.push(theta.to_degrees());
                        values.push(v);
                    }
                    if !all_zero {
                        panel = panel.curve(curve);
                    }
                }
                polar = polar.panel(panel);
            }
        }
        let value_col = match fig {
            "fig12" => "U_J_per_m2",
            "fig13" => "D_eta",
            "fig14" => "D_tau",
            "fig15" => "lambda_c_m",
            _ => "lambda_t_m",
        };
        let data = Table::new()
            .labels("stage", stages)
            .numbers("window_lo_G", los)
            .numbers("window_hi_G", his)
            .numbers("G", gs)
            .numbers("theta_deg", thetas)
            .numbers(value_col, values);
        let rows = w.csv(&[&id], data)?;
        w.polar(&id, polar, &title, rows);
    }
    Ok(())
}
