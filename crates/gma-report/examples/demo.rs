//! Draws one figure of each kind from synthetic data, to look at the output by eye.
//!
//! Run with `cargo run -p gma-report --example demo -- /tmp/gma-demo`; it writes a line figure
//! on a log x axis, a 1×3 grid of line panels, a 4×4 polar grid, a CSV table and a report page.

use std::f64::consts::PI;
use std::path::PathBuf;

use gma_report::{
    Axis, Cell, KeyTable, LineFigure, LinePanel, MarkdownReport, Marker, PolarGrid, PolarPanel,
    RadialScale, ReportError, Series, Table,
};

fn main() -> Result<(), ReportError> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp/gma-demo".into()));

    // Fig. 4-like: void ratio against log stress, a model line and dashed "experiment".
    let model: Vec<(f64, f64)> = (0..60)
        .map(|k| {
            let s = 0.01 * 10f64.powf(f64::from(k) / 59.0 * 3.4);
            (s, 0.9 - 0.08 * (1.0 + s).ln())
        })
        .collect();
    let experiment: Vec<(f64, f64)> =
        model.iter().step_by(6).map(|&(s, e)| (s, e + 0.01)).collect();
    let fig4 = LinePanel::new(
        "Void ratio versus vertical stress",
        Axis::log10("σ22 (MPa)"),
        Axis::linear("e (–)"),
    )
    .series(Series::new("model, Toyoura sand", model.clone()))
    .series(Series::new("experiment", experiment).dashed().with_markers(Marker::Circle));
    let files = LineFigure::single(fig4).write(out.join("fig4"))?;
    println!("{}", files.png.display());

    // Fig. 9-like: large values in N/m, every marker kind, a fixed x range that clips the
    // curves, and a narrow log y axis.
    let mut fig9 = LineFigure::grid("Fig. 9 — S22 versus G", 1, 2);
    let mut left = LinePanel::new(
        "(a)",
        Axis::linear("G (–)").with_range(0.0, 0.08),
        Axis::linear("S22 (N/m)"),
    );
    let mut right = LinePanel::new("(b)", Axis::linear("G (–)"), Axis::log10("S22 (N/m)"));
    for (i, marker) in
        [Marker::Circle, Marker::Square, Marker::Triangle, Marker::Cross].into_iter().enumerate()
    {
        let k = 1.0 + i as f64;
        let pts: Vec<(f64, f64)> =
            (0..=20).map(|j| 0.005 * f64::from(j)).map(|g| (g, 2.0e8 * k * g * g)).collect();
        left.push(Series::new(format!("k = {k}"), pts.clone()).with_markers(marker));
        let narrow: Vec<(f64, f64)> = pts.iter().skip(12).copied().collect();
        right.push(Series::new(format!("k = {k}"), narrow).markers_only(marker));
    }
    fig9 = fig9.panel(left).panel(right);
    println!("{}", fig9.write(out.join("fig9"))?.png.display());

    // Fig. 7-like: three panels of loading-unloading loops to several peaks.
    let mut grid = LineFigure::grid("Fig. 7 — σ22 versus G, unloading from several peaks", 1, 3);
    for (name, stiffness) in
        [("(a) glass beads", 3000.0_f64), ("(b) Toyoura sand", 900.0), ("(c) Masado sand", 300.0)]
    {
        let mut panel = LinePanel::new(name, Axis::linear("G (–)"), Axis::linear("σ22 (MPa)"));
        for peak in [5.0, 10.0, 15.0, 22.5] {
            let g_peak = (peak / stiffness).sqrt() * 0.1;
            let mut pts: Vec<(f64, f64)> = (0..=40)
                .map(|k| g_peak * f64::from(k) / 40.0)
                .map(|g| (g, peak * (g / g_peak).powi(2)))
                .collect();
            pts.extend((0..=20).map(|k| {
                let t = f64::from(k) / 20.0;
                (g_peak * (1.0 - 0.3 * t), peak * (1.0 - t).powi(3))
            }));
            panel.push(Series::new(format!("peak {peak} MPa"), pts));
        }
        grid = grid.panel(panel);
    }
    println!("{}", grid.write(out.join("fig7"))?.png.display());

    // Figs. 12-16-like: 4×4 polar panels of ten "8"-shaped curves each.
    let stages = ["1st loading", "1st unloading", "2nd loading", "2nd unloading"];
    let intervals = ["[0, 0.025]", "[0.025, 0.05]", "[0.05, 0.075]", "[0.075, 0.1]"];
    let mut polar = PolarGrid::new("Fig. 12 — elastic energy U of grain pairs", 4, 4)
        .radial_label("U (J/m²)")
        .ramp_label("G increasing within each panel");
    for (i, stage) in stages.iter().enumerate() {
        for (j, interval) in intervals.iter().enumerate() {
            let mut panel = PolarPanel::new(format!("{stage}, G ∈ {interval}"));
            for level in 0..10 {
                let g = (j as f64 + f64::from(level) / 9.0) / 4.0;
                let a = 0.2 * g * (1.0 + i as f64 * 0.1);
                let b = 1.2 * g * g * (1.0 - 0.15 * i as f64);
                let curve: Vec<(f64, f64)> = (0..180)
                    .map(|k| {
                        let t = 2.0 * PI * f64::from(k) / 180.0;
                        (t, a + b * t.sin().powi(2))
                    })
                    .collect();
                panel = panel.curve(curve);
            }
            polar = polar.panel(panel);
        }
    }
    println!("{}", polar.write(out.join("fig12"))?.png.display());

    // Fig. 13-like: a damage field in [0, 1] on a fixed scale, zero everywhere at first, drawn
    // smaller than the default.
    let mut damage = PolarGrid::new("Fig. 13 — normal damage D_η", 2, 4)
        .radial_label("D_η (–)")
        .radial_scale(RadialScale::Fixed(1.0))
        .ramp_label("G increasing")
        .size(1000, 620);
    for j in 0..8 {
        let mut panel = PolarPanel::new(format!("panel {}", j + 1));
        for level in 0..10 {
            let d = (f64::from(j) - 1.0 + f64::from(level) / 9.0).max(0.0) / 7.0;
            let curve: Vec<(f64, f64)> = (0..90)
                .map(|k| {
                    let t = 2.0 * PI * f64::from(k) / 90.0;
                    (t, d * t.sin().powi(4))
                })
                .collect();
            panel = panel.curve(curve);
        }
        damage = damage.panel(panel);
    }
    println!("{}", damage.write(out.join("fig13"))?.png.display());

    let table = Table::new()
        .numbers("sigma22_MPa", model.iter().map(|p| p.0).collect::<Vec<_>>())
        .numbers("e", model.iter().map(|p| p.1).collect::<Vec<_>>())
        .labels("specimen", model.iter().map(|_| "Toyoura sand"));
    table.write_csv(out.join("fig4.csv"))?;

    let mut page = MarkdownReport::new("gma-report demo");
    page.paragraph("Synthetic data, drawn to check the layout of the figures.");
    let key =
        KeyTable::new(["specimen", "e at 1 MPa", "e at 10 MPa"]).significant_digits(3).row([
            Cell::from("Toyoura sand"),
            Cell::from(0.9 - 0.08 * 2f64.ln()),
            Cell::from(0.9 - 0.08 * 11f64.ln()),
        ])?;
    page.table(key)
        .image("Fig. 4", out.join("fig4.png"))
        .image("Fig. 7", "fig7.png")
        .image("Fig. 12", "fig12.png");
    page.write(out.join("report.md"))?;
    Ok(())
}
