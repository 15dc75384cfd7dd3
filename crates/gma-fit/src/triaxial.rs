//! Measured drained triaxial tests: reading a CSV of axial strain, volumetric strain,
//! deviator, mean stress and void ratio (the shearing of an isotropically consolidated
//! specimen at constant cell pressure), checking every cell, and finding the cell pressure.

use std::path::Path;

use serde::{Deserialize, Serialize};

use gma_scene::readable;

use crate::data::{DataError, csv_error, csv_reader, read_file};

/// The columns of a triaxial data file, all required, in any order.
pub const TRIAXIAL_COLUMNS: [&str; 5] =
    ["eps1_percent", "epsv_percent", "q_kpa", "p_kpa", "void_ratio"];

/// How far the cell pressure `σ₃ = p − q/3` of a row may stray from the first row's before the
/// file is refused as not drained at constant cell pressure: 10 % (the KFS tests hold it to
/// ±2 kPa of 50–400 kPa).
pub const CELL_PRESSURE_TOLERANCE: f64 = 0.1;

/// One row of a triaxial test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriaxialRow {
    /// Its 0-based data row.
    pub index: usize,
    /// Its line in the file (1-based; the header is line 1).
    pub line: usize,
    /// Axial strain `ε₁ = Δh/h₀` from the start of shearing (%, compression positive).
    pub eps1_percent: f64,
    /// Volumetric strain `εᵥ = −ΔV/V₀` from the start of shearing (%, contraction positive).
    pub epsv_percent: f64,
    /// Deviator `q = σ₁ − σ₃` (kPa).
    pub q_kpa: f64,
    /// Mean stress `p = (σ₁ + 2σ₃)/3` (kPa).
    pub p_kpa: f64,
    /// Void ratio.
    pub void_ratio: f64,
}

/// A drained triaxial compression test: rows in test order from the start of shearing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriaxialData {
    /// The test's name (the file stem).
    pub name: String,
    /// The rows.
    pub rows: Vec<TriaxialRow>,
    /// The cell pressure `σ₃ = p − q/3` of the first row (kPa): the isotropic consolidation
    /// the model is compressed to before it is sheared.
    pub cell_pressure_kpa: f64,
    /// The void ratio of the first row (at the start of shearing).
    pub initial_void_ratio: f64,
}

fn invalid(line: usize, row: usize, column: &str, value: f64, expected: String) -> DataError {
    DataError::Invalid { line, row, column: column.to_owned(), value: readable(value), expected }
}

/// Whether a header is that of a triaxial test (it names the triaxial columns `eps1_percent`
/// or `q_kpa`) rather than of an oedometer test.
pub fn is_triaxial_header(header: &[&str]) -> bool {
    header.iter().any(|h| matches!(h.trim_start_matches('\u{feff}'), "eps1_percent" | "q_kpa"))
}

impl TriaxialData {
    /// Reads a triaxial data file (CSV with a header line).
    ///
    /// # Errors
    /// A [`DataError`] naming the line, column and value.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, DataError> {
        let (text, name) = read_file(path.as_ref())?;
        Self::from_csv(&text, &name)
    }

    /// Reads CSV text with the header [`TRIAXIAL_COLUMNS`] (any order): the first row is the
    /// consolidated state at the start of shearing (`ε₁ = εᵥ = 0`), the axial strain never
    /// decreases, and the cell pressure `p − q/3` stays within [`CELL_PRESSURE_TOLERANCE`] of
    /// the first row's.
    ///
    /// # Errors
    /// A [`DataError`] naming the line, column and value.
    pub fn from_csv(text: &str, name: &str) -> Result<Self, DataError> {
        let (mut reader, header) = csv_reader(text, &TRIAXIAL_COLUMNS)?;
        let mut at = [0usize; 5];
        for (k, c) in TRIAXIAL_COLUMNS.iter().enumerate() {
            at[k] = header.iter().position(|h| h == c).ok_or_else(|| DataError::MissingColumn {
                what: "triaxial",
                expected: format!(
                    "every one of {} (a drained triaxial test)",
                    TRIAXIAL_COLUMNS.join(", ")
                ),
                found: header.iter().map(|h| format!("`{h}`")).collect::<Vec<_>>().join(", "),
            })?;
        }
        let mut rows: Vec<TriaxialRow> = Vec::new();
        for (row0, record) in reader.records().enumerate() {
            let record = record.map_err(|e| csv_error(&e, row0 + 2))?;
            let line = record.position().map_or(row0 + 2, |p| p.line() as usize);
            let row = row0 + 1;
            let mut v = [0.0; 5];
            for (k, &i) in at.iter().enumerate() {
                let text = record.get(i).unwrap_or("");
                let column = TRIAXIAL_COLUMNS[k];
                let x: f64 = text.parse().map_err(|_| DataError::NotANumber {
                    line,
                    row,
                    column: column.to_owned(),
                    value: text.to_owned(),
                })?;
                if !x.is_finite() {
                    return Err(invalid(
                        line,
                        row,
                        column,
                        x,
                        "a finite number (NaN and infinities are not measurements)".into(),
                    ));
                }
                v[k] = x;
            }
            let [eps1_percent, epsv_percent, q_kpa, p_kpa, void_ratio] = v;
            let r = TriaxialRow {
                index: row0,
                line,
                eps1_percent,
                epsv_percent,
                q_kpa,
                p_kpa,
                void_ratio,
            };
            if p_kpa <= 0.0 {
                return Err(invalid(line, row, "p_kpa", p_kpa, "a mean stress > 0 kPa".into()));
            }
            if void_ratio <= 0.0 {
                return Err(invalid(
                    line,
                    row,
                    "void_ratio",
                    void_ratio,
                    "a void ratio > 0".into(),
                ));
            }
            match rows.first() {
                None => {
                    for (column, x) in
                        [("eps1_percent", eps1_percent), ("epsv_percent", epsv_percent)]
                    {
                        if x != 0.0 {
                            return Err(invalid(
                                line,
                                row,
                                column,
                                x,
                                "0 in the first row: the strains are counted from the start of \
                                 shearing"
                                    .into(),
                            ));
                        }
                    }
                }
                Some(first) => {
                    let last = rows[rows.len() - 1];
                    if eps1_percent < last.eps1_percent {
                        return Err(invalid(
                            line,
                            row,
                            "eps1_percent",
                            eps1_percent,
                            format!(
                                "an axial strain ≥ the row before's ({} % at line {}): a \
                                 monotonic compression test",
                                readable(last.eps1_percent),
                                last.line
                            ),
                        ));
                    }
                    let s3 = first.p_kpa - first.q_kpa / 3.0;
                    let here = p_kpa - q_kpa / 3.0;
                    if (here - s3).abs() > CELL_PRESSURE_TOLERANCE * s3 {
                        return Err(invalid(
                            line,
                            row,
                            "p_kpa",
                            p_kpa,
                            format!(
                                "a cell pressure p − q/3 within {} % of the first row's {} kPa \
                                 (here {} kPa): a drained test at constant cell pressure",
                                100.0 * CELL_PRESSURE_TOLERANCE,
                                readable(s3),
                                readable(here)
                            ),
                        ));
                    }
                }
            }
            rows.push(r);
        }
        let Some(first) = rows.first().copied() else {
            return Err(DataError::Shape {
                what: "no data rows".into(),
                expected: "one row per measurement after the header".into(),
            });
        };
        let cell_pressure_kpa = first.p_kpa - first.q_kpa / 3.0;
        if cell_pressure_kpa <= 0.0 {
            return Err(invalid(
                first.line,
                1,
                "q_kpa",
                first.q_kpa,
                format!(
                    "a first row whose cell pressure p − q/3 is positive (p = {} kPa)",
                    readable(first.p_kpa)
                ),
            ));
        }
        let sheared = rows.iter().filter(|r| r.eps1_percent > 0.0).count();
        if sheared < 2 {
            return Err(DataError::Shape {
                what: format!("{sheared} rows with ε₁ > 0"),
                expected: "at least 2 rows after the start of shearing".into(),
            });
        }
        Ok(Self {
            name: name.to_owned(),
            rows,
            cell_pressure_kpa,
            initial_void_ratio: first.void_ratio,
        })
    }

    /// The largest deviator measured (kPa).
    pub fn peak_q_kpa(&self) -> f64 {
        self.rows.iter().map(|r| r.q_kpa).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The axial strain at the end of the test (%).
    pub fn final_eps1_percent(&self) -> f64 {
        self.rows[self.rows.len() - 1].eps1_percent
    }
}
