//! Integration tests of gma-report: the files it writes, read back as a user would.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use gma_report::{
    Axis, Cell, Column, KeyTable, LineFigure, LinePanel, MarkdownReport, Marker, PolarGrid,
    PolarPanel, RadialScale, ReportError, Series, Table, Value, write_json,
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
