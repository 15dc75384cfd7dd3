//! The figure datasets (CSV with units in the header) and drawings (SVG, PNG) of the paper's
//! Figs. 3–16, drawn the way the paper draws them: compression positive.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use gma_law::Specimen;
use gma_report::{
    Axis, Column, LineFigure, LinePanel, PolarGrid, PolarPanel, RadialScale, Series, Table, Value,
};
use gma_scene::{PolarRow, PolarSnapshot};
use gma_solver::{HistoryPoint, Stop};

use super::runs::{LEVELS_PER_WINDOW, PEAKS_MPA, Purpose, Run, WINDOWS, find};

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

fn table(
    columns: &[(&str, bool)],
    rows: impl IntoIterator<Item = Vec<Value>>,
) -> anyhow::Result<Table> {
    let mut t = Table::with_columns(
        columns
            .iter()
            .map(|&(name, label)| if label { Column::label(name) } else { Column::number(name) }),
    );
    for row in rows {
        t.push_row(row)?;
    }
    Ok(t)
}

fn points(h: &[HistoryPoint], f: impl Fn(&HistoryPoint) -> Option<(f64, f64)>) -> Vec<(f64, f64)> {
    h.iter().filter_map(f).collect()
}

struct Writer<'a> {
    out: &'a Path,
    figures: Vec<Figure>,
}

impl Writer<'_> {
    fn line(
        &mut self,
        id: &str,
        figure: LineFigure,
        title: &str,
        data: Table,
    ) -> anyhow::Result<()> {
        let csv = self.out.join(format!("{id}.csv"));
        data.write_csv(&csv)?;
        let files = figure.write(self.out.join(id))?;
        self.figures.push(Figure { id: id.into(), title: title.into(), csv, png: files.png });
        Ok(())
    }
}

/// Writes every figure into `out` and returns them in the paper's order.
/// A group of figures drawn by one task.
type Group<'r> = Box<dyn Fn(&mut Writer<'_>) -> anyhow::Result<()> + Send + Sync + 'r>;

/// Draws every figure, the independent groups in parallel on rayon's pool; the list comes
/// back in the paper's order whatever the schedule.
pub fn write_all(out: &Path, runs: &[Run]) -> anyhow::Result<Vec<Figure>> {
    let mut groups: Vec<Group<'_>> = vec![
        Box::new(|w| fig3_to_6(w, runs)),
        Box::new(|w| fig7_8(w, runs)),
        Box::new(|w| fig9_10(w, runs)),
    ];
    for (suffix, stop, note) in [
        ("", Stop::S22Zero, "unloaded to S22 = 0 exactly"),
        ("_1pct", Stop::StartFraction(0.01), "unloaded to 1 % of each peak"),
    ] {
        let run = find(runs, Purpose::TwoCycles(stop), Specimen::Toyoura);
        groups.push(Box::new(move |w| fig11(w, run, suffix, note)));
        for field in FIELDS {
            groups.push(Box::new(move |w| polar_figure(w, run, suffix, note, field)));
        }
    }
    let parts = groups
        .par_iter()
        .map(|group| {
            let mut w = Writer { out, figures: Vec::new() };
            group(&mut w)?;
            Ok(w.figures)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(parts.concat())
}

fn fig3_to_6(w: &mut Writer<'_>, runs: &[Run]) -> anyhow::Result<()> {
    let peak_runs: Vec<&Run> =
        Specimen::ALL.iter().map(|&s| find(runs, Purpose::Peak(22.5), s)).collect();
    let rows = |f: &dyn Fn(&HistoryPoint) -> Vec<Value>, loading_only: bool| {
        peak_runs
            .iter()
            .flat_map(|r| {
                r.history.points.iter().filter(move |p| !loading_only || p.stage == 0).map(
                    move |p| {
                        let mut row =
                            vec![Value::from(r.specimen.name()), Value::from(branch(p.stage))];
                        row.extend(f(p));
                        row
                    },
                )
            })
            .collect::<Vec<_>>()
    };
    let labelled = |rest: &[(&'static str, bool)]| {
        let mut c = vec![("specimen", true), ("stage", true)];
        c.extend_from_slice(rest);
        c
    };

    // Fig. 3: σ22 against G, loading and unloading.
    let title = "Fig. 3 — σ22 against G, loaded to 22.5 MPa and unloaded to S22 = 0";
    let mut panel = LinePanel::new(title, Axis::linear("G (–)"), Axis::linear("σ22 (MPa)"));
    for r in &peak_runs {
        panel.push(Series::new(
            display_name(r.specimen),
            points(&r.history.points, |p| Some((p.g, p.sigma22_mpa))),
        ));
    }
    let data = table(
        &labelled(&[("G", false), ("sigma22_MPa", false)]),
        rows(&|p| vec![p.g.into(), p.sigma22_mpa.into()], false),
    )?;
    w.line("fig3", LineFigure::single(panel), title, data)?;

    // Fig. 4: void ratio against log σ22 on loading.
    let title = "Fig. 4 — void ratio e against σ22 on loading";
    let mut panel = LinePanel::new(title, Axis::log10("σ22 (MPa)"), Axis::linear("e (–)"));
    for r in &peak_runs {
        panel.push(Series::new(
            display_name(r.specimen),
            points(r.history.stage(0), |p| Some((p.sigma22_mpa, p.void_ratio))),
        ));
    }
    let data = table(
        &labelled(&[("sigma22_MPa", false), ("e", false)]),
        rows(&|p| vec![p.sigma22_mpa.into(), p.void_ratio.into()], true),
    )?;
    w.line("fig4", LineFigure::single(panel), title, data)?;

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
    let data = table(
        &labelled(&[("sigma22_MPa", false), ("G_V", false)]),
        rows(&|p| vec![p.sigma22_mpa.into(), p.g_v.into()], true),
    )?;
    w.line("fig5", LineFigure::single(panel), title, data)?;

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
    let data = table(
        &labelled(&[("sigma22_MPa", false), ("K0", false)]),
        rows(&|p| vec![p.sigma22_mpa.into(), p.k0.unwrap_or(f64::NAN).into()], false),
    )?;
    w.line("fig6", LineFigure::single(panel), title, data)?;
    Ok(())
}

fn fig7_8(w: &mut Writer<'_>, runs: &[Run]) -> anyhow::Result<()> {
    let mut rows7 = Vec::new();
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
            for p in &r.history.points {
                rows7.push(vec![
                    Value::from(s.name()),
                    Value::from(peak),
                    Value::from(branch(p.stage)),
                    p.g.into(),
                    p.sigma11_mpa.into(),
                    p.sigma22_mpa.into(),
                ]);
            }
        }
        fig7 = fig7.panel(p7);
        fig8 = fig8.panel(p8);
    }
    let cols = [
        ("specimen", true),
        ("peak_MPa", false),
        ("stage", true),
        ("G", false),
        ("sigma11_MPa", false),
        ("sigma22_MPa", false),
    ];
    w.line("fig7", fig7, title7, table(&cols, rows7.clone())?)?;
    w.line("fig8", fig8, title8, table(&cols, rows7)?)?;
    Ok(())
}

fn fig9_10(w: &mut Writer<'_>, runs: &[Run]) -> anyhow::Result<()> {
    let strain_runs: Vec<&Run> =
        Specimen::ALL.iter().map(|&s| find(runs, Purpose::Strain, s)).collect();
    let mut rows = Vec::new();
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
        for q in &r.history.points {
            rows.push(vec![
                Value::from(r.specimen.name()),
                Value::from(if q.stage < 2 { "loading" } else { "unloading" }),
                q.g.into(),
                q.stress.xx.into(),
                q.stress.yy.into(),
                (q.stress.yy / norm).into(),
            ]);
        }
    }
    let cols = [
        ("specimen", true),
        ("stage", true),
        ("G", false),
        ("S11_N_per_m", false),
        ("S22_N_per_m", false),
        ("S22_over_kc_L2", false),
    ];
    w.line("fig9a", LineFigure::single(a), title_a, table(&cols, rows.clone())?)?;
    // Points of Fig. 9b are dense; thin them for the markers so the line underneath shows.
    w.line("fig9b", LineFigure::single(thin_markers(b)), title_b, table(&cols, rows.clone())?)?;
    w.line("fig10", LineFigure::single(c), title10, table(&cols, rows)?)?;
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

fn fig11(w: &mut Writer<'_>, run: &Run, suffix: &str, note: &str) -> anyhow::Result<()> {
    let id = format!("fig11{suffix}");
    let title = format!("Fig. 11 — −S22 against G, two cycles, {note}");
    let mut panel = LinePanel::new(&title, Axis::linear("G (–)"), Axis::linear("−S22 (N/m)"));
    let mut rows = Vec::new();
    for (k, name) in CYCLE_STAGES.iter().enumerate() {
        let pts = points(run.history.stage(k), |p| Some((p.g, -p.stress.yy)));
        let s = Series::new(*name, pts);
        panel.push(if k % 2 == 1 { s.dashed() } else { s });
        for p in run.history.stage(k) {
            rows.push(vec![
                Value::from(*name),
                p.g.into(),
                p.stress.yy.into(),
                p.sigma22_mpa.into(),
            ]);
        }
    }
    let cols = [("stage", true), ("G", false), ("S22_N_per_m", false), ("sigma22_MPa", false)];
    w.line(&id, LineFigure::single(panel), &title, table(&cols, rows)?)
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
    w: &mut Writer<'_>,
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
        let mut rows = Vec::new();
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
                        rows.push(vec![
                            Value::from(*stage),
                            lo.into(),
                            hi.into(),
                            snap.g.into(),
                            theta.to_degrees().into(),
                            v.into(),
                        ]);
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
        let cols = [
            ("stage", true),
            ("window_lo_G", false),
            ("window_hi_G", false),
            ("G", false),
            ("theta_deg", false),
            (value_col, false),
        ];
        let csv = w.out.join(format!("{id}.csv"));
        table(&cols, rows)?.write_csv(&csv)?;
        let files = polar.write(w.out.join(&id))?;
        w.figures.push(Figure { id, title, csv, png: files.png });
    }
    Ok(())
}
