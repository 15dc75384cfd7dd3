//! Integration tests of gma-report: the files it writes, read back as a user would.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use gma_report::{
    Axis, Cell, Column, FigureFiles, KeyTable, LineFigure, LinePanel, MarkdownReport, Marker,
    PALETTE, PolarGrid, PolarPanel, RadialScale, ReportError, Rgb, Series, Table, Value,
    format_number, format_significant, palette, write_json,
};

/// A fresh directory for one test, so that tests running in parallel never share files;
/// removed with everything in it when the guard is dropped at the end of the test.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("gma-report-it-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    Scratch::new(name)
}

/// Checks the PNG signature and reads the width and height from the IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn csv_round_trip_is_bit_exact_with_headers_and_labels() {
    let dir = scratch("csv");
    let g = vec![0.0, 1.0 / 3.0, 0.1, 1e-300, -0.0, f64::MAX, 5e-324, 0.025];
    let sigma: Vec<f64> = g.iter().map(|x| x / 3.0 + 1e-7).collect();
    let stage: Vec<String> = (0..g.len())
        .map(|i| if i % 2 == 0 { "load, 1st" } else { "unload \"1\"" }.into())
        .collect();
    let table = Table::new()
        .numbers("G", g.clone())
        .numbers("sigma22_MPa", sigma.clone())
        .labels("stage", stage.clone());
    let path = dir.join("sub/run.csv");
    table.write_csv(&path).unwrap();

    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(str::to_owned).collect();
    assert_eq!(header, ["G", "sigma22_MPa", "stage"]);
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), g.len());
    for (i, row) in rows.iter().enumerate() {
        let read_g: f64 = row[0].parse().unwrap();
        let read_s: f64 = row[1].parse().unwrap();
        assert_eq!(read_g.to_bits(), g[i].to_bits(), "G row {i}: {}", &row[0]);
        assert_eq!(read_s.to_bits(), sigma[i].to_bits(), "sigma row {i}: {}", &row[1]);
        assert_eq!(&row[2], stage[i]);
    }
}

#[test]
fn non_finite_numbers_are_empty_cells() {
    let mut table =
        Table::with_columns([Column::number("theta_deg"), Column::number("U_J_per_m2")]);
    table.push_row([Value::from(0.0), Value::from(f64::NAN)]).unwrap();
    table.push_row([Value::from(f64::INFINITY), Value::from(2.5)]).unwrap();
    assert_eq!(table.to_csv_string().unwrap(), "theta_deg,U_J_per_m2\n0,\n,2.5\n");
}

#[test]
fn unequal_columns_are_an_error_and_write_nothing() {
    let dir = scratch("unequal");
    let path = dir.join("bad.csv");
    let table = Table::new().numbers("G", vec![0.0, 0.1]).numbers("S22_N_per_m", vec![1.0]);
    let err = table.write_csv(&path).unwrap_err();
    assert!(matches!(err, ReportError::InvalidData { .. }));
    assert!(err.to_string().contains("S22_N_per_m"), "{err}");
    assert!(!path.exists());
}

fn log_x_figure() -> LineFigure {
    let model: Vec<(f64, f64)> = (0..50)
        .map(|k| {
            let s = 10f64.powf(-2.0 + f64::from(k) / 49.0 * 3.5);
            (s, 0.9 - 0.05 * (1.0 + s).ln())
        })
        .collect();
    // Points at zero stress and a NaN cannot be shown on the log axis and must be skipped.
    let mut data: Vec<(f64, f64)> = model.iter().step_by(7).map(|&(s, e)| (s, e + 0.01)).collect();
    data.insert(0, (0.0, 0.95));
    data.push((f64::NAN, 0.7));
    let panel = LinePanel::new(
        "Void ratio <e> versus σ22",
        Axis::log10("σ22 (MPa)"),
        Axis::linear("e (–)"),
    )
    .series(Series::new("model", model))
    .series(Series::new("experiment", data).markers_only(Marker::Square));
    LineFigure::single(panel).size(640, 480)
}

#[test]
fn line_figure_writes_svg_with_its_text_and_png_of_the_requested_size() {
    let dir = scratch("line");
    let files = log_x_figure().write(dir.join("fig4")).unwrap();
    assert_eq!(files.svg, dir.join("fig4.svg"));
    let svg = std::fs::read_to_string(&files.svg).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    // The title is escaped for XML, and the axis labels and legend entries are there.
    assert!(svg.contains("Void ratio &lt;e&gt; versus σ22"));
    for text in ["σ22 (MPa)", "e (–)", "model", "experiment", "0.01", "10"] {
        assert!(svg.contains(&format!(">{text}<")) || svg.contains(text), "missing {text}");
    }
    let png = std::fs::read(&files.png).unwrap();
    assert_eq!(png_size(&png), (640, 480));
}

#[test]
fn panel_grid_writes_every_panel() {
    let dir = scratch("grid");
    let mut fig = LineFigure::grid("Fig. 7", 1, 3).size(900, 320);
    for name in ["(a) glass beads", "(b) Toyoura sand", "(c) Masado sand"] {
        let pts: Vec<(f64, f64)> =
            (0..=20).map(|k| f64::from(k) / 200.0).map(|g| (g, 2000.0 * g * g)).collect();
        fig = fig.panel(
            LinePanel::new(name, Axis::linear("G (–)"), Axis::linear("σ22 (MPa)"))
                .series(Series::new("peak 5 MPa", pts).dashed()),
        );
    }
    let files = fig.write(dir.join("fig7.png")).unwrap();
    let svg = std::fs::read_to_string(&files.svg).unwrap();
    for text in ["Fig. 7", "(a) glass beads", "(b) Toyoura sand", "(c) Masado sand"] {
        assert!(svg.contains(text), "missing {text}");
    }
    assert_eq!(png_size(&std::fs::read(&files.png).unwrap()), (900, 320));
}

fn eight_grid() -> PolarGrid {
    let mut grid = PolarGrid::new("Fig. 12 — U", 4, 4)
        .radial_label("U (J/m²)")
        .ramp_label("G increasing")
        .size(720, 800);
    for row in 0..4 {
        for col in 0..4 {
            let mut panel = PolarPanel::new(format!("row {row}, G ∈ [{col}, {}]", col + 1));
            for level in 1..=10 {
                let b = f64::from(level) * (1.0 + f64::from(col));
                let curve: Vec<(f64, f64)> = (0..72)
                    .map(|k| {
                        let t = 2.0 * PI * f64::from(k) / 72.0;
                        (t, 0.1 * b + b * t.sin().powi(2))
                    })
                    .collect();
                panel = panel.curve(curve);
            }
            grid = grid.panel(panel);
        }
    }
    grid
}

#[test]
fn polar_grid_writes_svg_and_png() {
    let dir = scratch("polar");
    let files = eight_grid().write(dir.join("fig12")).unwrap();
    let svg = std::fs::read_to_string(&files.svg).unwrap();
    for text in ["Fig. 12 — U", "row 3, G ∈ [3, 4]", "U (J/m²)", "G increasing", "90°"] {
        assert!(svg.contains(text), "missing {text}");
    }
    assert_eq!(png_size(&std::fs::read(&files.png).unwrap()), (720, 800));
    // A fixed scale smaller than the data clips the curves instead of failing.
    let svg = eight_grid().radial_scale(RadialScale::Fixed(5.0)).to_svg_string().unwrap();
    assert!(svg.contains("Fig. 12"));
}

#[test]
fn labelled_polar_curves_get_a_key_and_long_titles_wrap_inside_the_panel() {
    let circle = |r: f64| -> Vec<(f64, f64)> {
        (0..36).map(|k| (2.0 * PI * f64::from(k) / 36.0, r)).collect()
    };
    let title = "stage 1: mixed: σ11 → 2 MPa, σ22 → 2 MPa, G12 → 0, and more words to wrap";
    let few = PolarPanel::new(title)
        .labelled_curve("G = 0.01", circle(1.0))
        .labelled_curve("G = 0.02", circle(2.0));
    let mut many = PolarPanel::new("eight levels");
    for k in 1..=8 {
        many = many.labelled_curve(format!("G = 0.00{k}"), circle(f64::from(k)));
    }
    let grid = PolarGrid::new("a scene: D_eta", 1, 2).panel(few).panel(many);
    let svg = grid.to_svg_string().unwrap();
    // Every label of a short key, the first and last two of a long one with an ellipsis.
    for text in ["G = 0.01", "G = 0.02", "G = 0.001", "G = 0.007", "G = 0.008", "…"] {
        assert!(svg.contains(&format!(">\n{text}\n<")), "missing {text}");
    }
    assert!(!svg.contains(">\nG = 0.004\n<"), "a long key shows its ends only");
    // The long title is broken into lines, none of them the whole title.
    assert!(!svg.contains(&format!(">\n{title}\n<")));
    assert!(svg.contains(">\nstage 1: mixed: σ11") && svg.contains(" words to wrap\n<"), "{svg}");
    // The default size leaves room for the keys under the 360-pixel panels.
    let dir = scratch("polar-key");
    let files = grid.write(dir.join("keyed")).unwrap();
    assert_eq!(png_size(&std::fs::read(&files.png).unwrap()), (720, 400 + 76));
    // A single panel is still wide enough for its title.
    let one = PolarGrid::new("one", 1, 1).panel(PolarPanel::new("p").curve(circle(1.0)));
    let files = one.write(dir.join("one")).unwrap();
    assert_eq!(png_size(&std::fs::read(&files.png).unwrap()).0, 480);
}

#[test]
fn io_errors_name_the_path() {
    let dir = scratch("io");
    let blocker = dir.join("file");
    std::fs::write(&blocker, "not a directory").unwrap();
    let err = log_x_figure().write(blocker.join("fig")).unwrap_err();
    assert!(matches!(err, ReportError::Io { ref path, .. } if path.starts_with(&blocker)), "{err}");
    let err = Table::new().numbers("G", vec![1.0]).write_csv(blocker.join("t.csv")).unwrap_err();
    assert!(err.to_string().contains("file"), "{err}");
}

#[test]
fn report_page_and_json_are_written() {
    let dir = scratch("report");
    let mut page = MarkdownReport::new("Run summary");
    let table = KeyTable::new(["specimen", "σ22 peak (MPa)"])
        .significant_digits(3)
        .row([Cell::from("dense"), Cell::from(22.4999)])
        .unwrap();
    page.heading(2, "Key numbers").table(table).image("Fig. 3", dir.join("figs/fig3.png"));
    let path = dir.join("report.md");
    page.write(&path).unwrap();
    let md = std::fs::read_to_string(&path).unwrap();
    assert!(md.contains("| dense | 22.5 |"), "{md}");
    assert!(md.contains("![Fig. 3](figs/fig3.png)"), "{md}");

    #[derive(serde::Serialize)]
    struct Params {
        k_c: f64,
        specimen: &'static str,
    }
    write_json(dir.join("params.json"), &Params { k_c: 1.5e6, specimen: "dense" }).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("params.json")).unwrap()).unwrap();
    assert_eq!(json["k_c"], 1.5e6);
}

// Behaviour of the public API in memory: number formats, tables, pages, paths, figure errors.

#[test]
fn numbers_are_formatted_short_and_exact() {
    assert_eq!(format_number(22.5), "22.5");
    assert_eq!(format_number(0.1), "0.1");
    assert_eq!(format_number(1e-300), "1e-300");
    assert_eq!(format_number(-0.0), "-0");
    assert_eq!(format_number(f64::NAN), "");
    assert_eq!(format_number(f64::NEG_INFINITY), "");
    for x in [1e-300, 5e-324, f64::MAX, 1.0 / 3.0, -2.5e17, 123456.789e-12] {
        assert_eq!(format_number(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
    }
}

#[test]
fn rows_of_the_wrong_width_or_kind_are_rejected() {
    let mut t = Table::with_columns([Column::number("G"), Column::label("stage")]);
    t.push_row([Value::from(0.0), "loading".into()]).unwrap();
    assert!(matches!(t.push_row([Value::from(1.0)]), Err(ReportError::InvalidData { .. })));
    let err = t.push_row([Value::from(1.0), Value::from(2.0)]).unwrap_err();
    assert!(err.to_string().contains("\"stage\""), "{err}");
    assert_eq!(t.n_rows().unwrap(), 1);
    let mut k = KeyTable::new(["a", "b"]);
    assert!(matches!(k.push_row([Cell::from(1.0)]), Err(ReportError::InvalidData { .. })));
}

#[test]
fn unequal_duplicate_or_missing_columns_are_errors() {
    let t = Table::new().numbers("G", vec![0.0, 0.1]).numbers("sigma22_MPa", vec![1.0]);
    let err = t.n_rows().unwrap_err();
    assert!(err.to_string().contains("sigma22_MPa"), "{err}");
    let t = Table::new().numbers("G", vec![0.0]).numbers("G", vec![1.0]);
    assert!(matches!(t.n_rows(), Err(ReportError::InvalidData { .. })));
    assert!(Table::new().n_rows().is_err());
    assert!(Table::new().numbers("", vec![1.0]).n_rows().is_err());
}

#[test]
fn significant_digits_follow_percent_g() {
    assert_eq!(format_significant(22.5, 3), "22.5");
    assert_eq!(format_significant(0.15, 3), "0.150");
    assert_eq!(format_significant(9.996, 3), "10.0");
    assert_eq!(format_significant(1500.0, 3), "1.50e3");
    assert_eq!(format_significant(-0.000123456, 2), "-0.00012");
    assert_eq!(format_significant(0.0000123456, 2), "1.2e-5");
    assert_eq!(format_significant(0.0, 3), "0.00");
    assert_eq!(format_significant(f64::NAN, 3), "NaN");
    assert_eq!(format_significant(f64::NEG_INFINITY, 3), "-inf");
    assert_eq!(format_significant(7.0, 0), "7");
}

#[test]
fn page_has_title_table_and_relative_images() {
    let mut page = MarkdownReport::new("Run");
    let t = KeyTable::new(["specimen", "K0"])
        .significant_digits(2)
        .row([Cell::from("a|b"), Cell::from(0.1534)])
        .unwrap();
    page.heading(2, "Numbers").paragraph("Text.").table(t).image("Fig. 3", "figs/fig 3.png");
    let md = page.to_markdown();
    assert!(md.starts_with("# Run\n"));
    assert!(md.contains("## Numbers\n"));
    assert!(md.contains("| specimen | K0 |\n| --- | ---: |\n| a\\|b | 0.15 |\n"), "{md}");
    assert!(md.contains("![Fig. 3](figs/fig%203.png)"), "{md}");
}

#[test]
fn absolute_images_become_relative_only_inside_the_page_folder() {
    let dir = scratch("page");
    let mut page = MarkdownReport::new("Run");
    page.image("inside", std::path::absolute(dir.join("f.png")).unwrap());
    page.image("outside", "/elsewhere/f.png");
    page.write(dir.join("page.md")).unwrap();
    let md = std::fs::read_to_string(dir.join("page.md")).unwrap();
    assert!(md.contains("![inside](f.png)") && md.contains("![outside](/elsewhere/f.png)"), "{md}");
}

#[test]
fn figure_paths_get_both_extensions_once() {
    let f = FigureFiles::from_stem("out/fig3");
    assert_eq!(f.svg, Path::new("out/fig3.svg"));
    assert_eq!(f.png, Path::new("out/fig3.png"));
    assert_eq!(FigureFiles::from_stem("out/fig3.PNG").svg, Path::new("out/fig3.svg"));
    assert_eq!(FigureFiles::from_stem("fig_0.5").png, Path::new("fig_0.5.png"));
}

fn log_panel(series: Vec<Series>) -> LinePanel {
    let mut p = LinePanel::new("Fig. T", Axis::log10("σ22 (MPa)"), Axis::linear("e (–)"));
    p.series = series;
    p
}

#[test]
fn bad_series_grids_and_ranges_are_errors_naming_them() {
    let err = LineFigure::single(log_panel(vec![Series::new("loose", vec![])])).to_svg_string();
    let err = err.unwrap_err();
    assert!(matches!(err, ReportError::InvalidData { .. }) && err.to_string().contains("loose"));
    // Every x is non-positive, so nothing can be shown on the log axis.
    let s = Series::new("dense", vec![(0.0, 1.0), (-1.0, 2.0), (f64::NAN, 3.0)]);
    let err = LineFigure::single(log_panel(vec![s])).to_svg_string().unwrap_err();
    assert!(matches!(err, ReportError::EmptyFigure { ref figure, .. } if figure == "Fig. T"));
    let err = LineFigure::grid("Fig. 7", 1, 3).to_svg_string().unwrap_err();
    assert!(matches!(err, ReportError::EmptyFigure { .. }));
    let s = Series::new("a", vec![(1.0, 1.0), (2.0, 2.0)]);
    let fig =
        LineFigure::grid("g", 1, 1).panel(log_panel(vec![s.clone()])).panel(log_panel(vec![s]));
    assert!(matches!(fig.to_svg_string(), Err(ReportError::InvalidData { .. })));
    let huge = Series::new("huge", vec![(1.0, -1e308), (2.0, 1e308)]);
    let err = LineFigure::single(log_panel(vec![huge])).to_svg_string().unwrap_err();
    assert!(err.to_string().contains("Fig. T"), "{err}");
}

#[test]
fn series_skipped_entirely_stays_in_the_legend() {
    let good = Series::new("good", vec![(1.0, 1.0), (10.0, 2.0)]);
    let bad = Series::new("bad", vec![(-1.0, 1.0)]);
    let svg = LineFigure::single(log_panel(vec![good, bad])).to_svg_string().unwrap();
    assert!(svg.contains("bad (nothing to draw)"));
}

#[test]
fn every_marker_and_line_kind_draws_on_every_scale_pair() {
    let markers = [Marker::None, Marker::Circle, Marker::Square, Marker::Triangle, Marker::Cross];
    let axis = |log: bool| if log { Axis::log10("a") } else { Axis::linear("a") };
    for (x_log, y_log) in [(false, false), (false, true), (true, false), (true, true)] {
        let mut p = LinePanel::new("all", axis(x_log), axis(y_log));
        for (k, &m) in markers.iter().enumerate() {
            let pts: Vec<(f64, f64)> =
                (1..=5).map(|i| (f64::from(i), f64::from(i) * (k as f64 + 1.0))).collect();
            p.push(Series::new(format!("s{k}"), pts.clone()).with_markers(m));
            p.push(Series::new(format!("d{k}"), pts).dashed().markers_only(m));
        }
        let svg = LineFigure::single(p).to_svg_string().unwrap();
        assert!(svg.contains("\ns4\n") && svg.contains("\nd4\n"));
    }
}

#[test]
fn empty_curves_panels_and_grids_are_errors() {
    let one = |panel: PolarPanel| PolarGrid::new("Fig. 12", 1, 1).panel(panel).to_svg_string();
    let err = one(PolarPanel::new("a").curve(vec![])).unwrap_err();
    assert!(matches!(err, ReportError::InvalidData { .. }), "{err}");
    assert!(matches!(one(PolarPanel::new("a")), Err(ReportError::EmptyFigure { .. })));
    let err = one(PolarPanel::new("a").curve(vec![(f64::NAN, 1.0), (0.0, f64::INFINITY)]));
    let err = err.unwrap_err();
    assert!(err.to_string().contains("Fig. 12"), "{err}");
    assert!(matches!(err, ReportError::EmptyFigure { .. }));
    assert!(PolarGrid::new("Fig. 12", 2, 2).to_svg_string().is_err());
    let fixed = PolarGrid::new("Fig. 12", 1, 1).radial_scale(RadialScale::Fixed(f64::NAN));
    let curve = vec![(0.0, 1.0), (PI, 1.0)];
    assert!(fixed.panel(PolarPanel::new("a").curve(curve)).to_svg_string().is_err());
}

/// The texts of an SVG document written by plotters (each on a line of its own).
fn texts(svg: &str) -> Vec<&str> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| t.split_once(">\n")?.1.split_once("\n</text>").map(|(s, _)| s))
        .collect()
}

fn labels_of(panel: LinePanel) -> Vec<String> {
    let svg = LineFigure::single(panel).to_svg_string().unwrap();
    texts(&svg).into_iter().map(str::to_owned).collect()
}

#[test]
fn ticks_are_labelled_with_the_digits_of_the_step_or_by_decade() {
    let pts = vec![(0.0, 1e-4), (0.1, 10.0)];
    let labels = labels_of(
        LinePanel::new("t", Axis::linear("G"), Axis::log10("s")).series(Series::new("a", pts)),
    );
    for label in ["0.00", "0.02", "0.10", "1e-4", "0.001", "0.01", "0.1", "1", "10"] {
        assert!(labels.iter().any(|l| l == label), "{label} not in {labels:?}");
    }
    let pts = vec![(0.0, 0.0), (1.0, 2e6)];
    let labels = labels_of(
        LinePanel::new("t", Axis::linear("G"), Axis::linear("S")).series(Series::new("a", pts)),
    );
    for label in ["0", "5e5", "1e6", "1.5e6", "2e6"] {
        assert!(labels.iter().any(|l| l == label), "{label} not in {labels:?}");
    }
}

#[test]
fn automatic_range_fits_the_points_inside_a_fixed_range() {
    // With x fixed to [1, 10], y fits 1 and 2 and ignores the 50 reached at x = 100.
    let s = Series::new("a", vec![(1.0, 1.0), (10.0, 2.0), (100.0, 50.0)]);
    let x = Axis::log10("x").with_range(1.0, 10.0);
    let labels = labels_of(LinePanel::new("t", x, Axis::linear("y")).series(s));
    assert!(labels.iter().any(|l| l == "2.0") && !labels.iter().any(|l| l == "50" || l == "10.0"));
}

#[test]
fn isolated_points_of_a_line_are_drawn_as_dots() {
    let circles = |s: Series| {
        let p = LinePanel::new("t", Axis::log10("x"), Axis::linear("y")).series(s);
        LineFigure::single(p).to_svg_string().unwrap().matches("<circle").count()
    };
    // Two points lose both neighbours to skipped (non-positive) x values.
    let gaps = vec![(1.0, 0.0), (-1.0, 0.0), (2.0, 1.0), (0.0, 1.0), (3.0, 2.0), (4.0, 3.0)];
    assert_eq!(circles(Series::new("gaps", gaps)), 2);
    assert_eq!(circles(Series::new("first step", vec![(1.0, 1.0)])), 1);
    let crossed = Series::new("first step", vec![(1.0, 1.0)]).with_markers(Marker::Cross);
    assert_eq!(circles(crossed), 0);
}

/// The ring labels of a one-row polar grid, as drawn.
fn ring_labels(scale: RadialScale, radii: &[f64]) -> Vec<String> {
    let mut grid = PolarGrid::new("t", 1, radii.len() + 1).radial_scale(scale);
    grid = grid.panel(PolarPanel::new("skipped").note("not reached"));
    for &r in radii {
        let circle: Vec<(f64, f64)> = (0..36).map(|k| (f64::from(k) * PI / 18.0, r)).collect();
        grid = grid.panel(PolarPanel::new("p").curve(circle));
    }
    let svg = grid.to_svg_string().unwrap();
    let numeric = |t: &&str| t.parse::<f64>().is_ok();
    texts(&svg).into_iter().filter(numeric).map(str::to_owned).collect()
}

#[test]
fn rings_end_at_a_round_value_on_a_common_or_per_panel_scale() {
    assert_eq!(ring_labels(RadialScale::PerPanel, &[1.44]), ["1.5", "1.0", "0.5"]);
    assert_eq!(ring_labels(RadialScale::PerPanel, &[3.3e5]), ["4e5", "3e5", "2e5", "1e5"]);
    // A field that is zero everywhere gets a unit scale; five rings are labelled every second.
    assert_eq!(ring_labels(RadialScale::PerPanel, &[0.0]), ["1.0", "0.6", "0.2"]);
    // The noted panel does not set the scale; the common one is the largest radius.
    assert_eq!(ring_labels(RadialScale::Common, &[2.0, 5.0]), ["5", "3", "1", "5", "3", "1"]);
    let per_panel = ring_labels(RadialScale::PerPanel, &[2.0, 5.0]);
    assert_eq!(per_panel, ["2.0", "1.5", "1.0", "0.5", "5", "3", "1"]);
}

/// Relative luminance (Rec. 709 weights on linearised sRGB).
fn luminance(Rgb(r, g, b): Rgb) -> f64 {
    let lin = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    0.2126 * lin(r) + 0.7152 * lin(g) + 0.0722 * lin(b)
}

#[test]
fn palette_cycles_and_has_no_pale_colour() {
    assert_eq!(palette(0), palette(PALETTE.len()));
    // Every series colour must contrast with white paper.
    assert!(PALETTE.iter().all(|&c| luminance(c) < 0.5));
}

#[test]
fn polar_curves_go_from_light_to_dark() {
    let mut panel = PolarPanel::new("p");
    for k in 1..=10 {
        panel = panel
            .curve((0..36).map(|i| (f64::from(i) * PI / 18.0, f64::from(k))).collect::<Vec<_>>());
    }
    let svg = PolarGrid::new("t", 1, 1).panel(panel).to_svg_string().unwrap();
    // The curves are the coloured polylines; spokes and rings are grey.
    let colors: Vec<Rgb> = svg
        .split("<polyline")
        .filter_map(|p| p.split_once("stroke=\"#")?.1.get(..6))
        .map(|hex| {
            let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).unwrap();
            Rgb(byte(0), byte(2), byte(4))
        })
        .filter(|c| !(c.0 == c.1 && c.1 == c.2))
        .collect();
    assert_eq!(colors.len(), 10);
    assert_eq!((colors[0], colors[9]), (Rgb(161, 218, 180), Rgb(8, 29, 88)));
    assert!(colors.windows(2).all(|w| luminance(w[0]) > luminance(w[1])), "{colors:?}");
    assert!(luminance(colors[0]) > 0.5 && luminance(colors[9]) < 0.05);
}

#[test]
fn unusable_axis_ranges_are_errors_not_hangs() {
    let figure = |x: Axis, pts: Vec<(f64, f64)>| {
        let panel = LinePanel::new("Fig. R", x, Axis::linear("y")).series(Series::new("s", pts));
        LineFigure::single(panel).to_svg_string()
    };
    let err = figure(Axis::linear("x").with_range(1.0, 1.0), vec![(1.0, 1.0)]).unwrap_err();
    assert!(err.to_string().contains("Fig. R") && err.to_string().contains("empty or reversed"));
    assert!(figure(Axis::log10("x").with_range(0.0, 1.0), vec![(1.0, 1.0)]).is_err());
    for pts in [vec![(5e-324, 0.0), (1e-323, 1.0)], vec![(-1e308, 0.0), (1e308, 1.0)]] {
        assert!(figure(Axis::linear("x"), pts).is_err());
    }
    assert!(figure(Axis::log10("x"), vec![(1e-300, 0.0), (1e300, 1.0)]).is_err());
}

/// The numbers of attribute `name` of the first `tag` element of `svg` that contains `marker`.
fn attrs(svg: &str, tag: &str, marker: &str, names: &[&str]) -> Vec<f64> {
    let element = svg.split(tag).skip(1).find(|e| e.split('>').next().unwrap().contains(marker));
    let element =
        element.unwrap_or_else(|| panic!("no {tag} with {marker}")).split('>').next().unwrap();
    let value =
        |n: &str| element.split(&format!(" {n}=\"")).nth(1).unwrap().split('"').next().unwrap();
    names.iter().map(|n| value(n).parse().unwrap()).collect()
}

#[test]
fn legend_goes_to_the_corner_the_curves_cross_least() {
    let legend_x = |points: Vec<(f64, f64)>| {
        let panel = LinePanel::new("t", Axis::log10("x"), Axis::linear("y"));
        let svg = LineFigure::single(panel.series(Series::new("s", points))).to_svg_string();
        // The legend box is the one drawn with a translucent white background.
        attrs(&svg.unwrap(), "<rect", "opacity=\"0.9\"", &["x"])[0]
    };
    // A rising diagonal crosses the lower left and upper right corners, a falling one the others.
    assert!(legend_x(vec![(1.0, 0.0), (100.0, 1.0)]) < 400.0);
    assert!(legend_x(vec![(1.0, 1.0), (100.0, 0.0)]) > 400.0);
}

#[test]
fn polar_angles_run_from_the_1_axis_towards_the_2_axis() {
    // Single dots, seen from the centre that the spokes start from.
    let dot = |theta: f64, r: f64| {
        let grid = PolarGrid::new("t", 1, 1).panel(PolarPanel::new("p").curve(vec![(theta, r)]));
        let svg = grid.to_svg_string().unwrap();
        let centre = svg.split("points=\"").nth(1).unwrap().split(' ').next().unwrap().to_owned();
        let (cx, cy) = centre.split_once(',').unwrap();
        let at = attrs(&svg, "<circle", "fill=\"#", &["cx", "cy"]);
        (at[0] - cx.parse::<f64>().unwrap(), at[1] - cy.parse::<f64>().unwrap())
    };
    let (dx, dy) = dot(PI / 2.0, 1.0);
    assert!(dx.abs() <= 1.0 && dy < -50.0, "{dx}, {dy}");
    let (dx, dy) = dot(0.0, 1.0);
    assert!(dx > 50.0 && dy.abs() <= 1.0, "{dx}, {dy}");
    // A negative radius points the other way.
    let (dx, dy) = dot(0.0, -1.0);
    assert!(dx < -50.0 && dy.abs() <= 1.0, "{dx}, {dy}");
}

#[test]
fn radii_too_large_to_draw_are_errors_not_hangs() {
    let huge = vec![(0.0, f64::MAX), (PI, 1.0)];
    let err =
        PolarGrid::new("Fig. H", 1, 1).panel(PolarPanel::new("p").curve(huge)).to_svg_string();
    assert!(err.unwrap_err().to_string().contains("Fig. H"));
    let inf = PolarGrid::new("Fig. H", 1, 1).radial_scale(RadialScale::Fixed(f64::INFINITY));
    assert!(inf.panel(PolarPanel::new("p").curve(vec![(0.0, 1.0)])).to_svg_string().is_err());
}

#[test]
fn a_noted_panel_may_be_empty_but_not_every_panel() {
    let circle: Vec<(f64, f64)> = (0..36).map(|k| (f64::from(k) * PI / 18.0, 2.0)).collect();
    let grid = PolarGrid::new("t", 1, 2)
        .panel(PolarPanel::new("a").note("not reached"))
        .panel(PolarPanel::new("b").curve(circle));
    assert!(grid.to_svg_string().unwrap().contains("not reached"));
    let only_notes = PolarGrid::new("t", 1, 1).panel(PolarPanel::new("a").note("n"));
    assert!(matches!(only_notes.to_svg_string(), Err(ReportError::EmptyFigure { .. })));
}
