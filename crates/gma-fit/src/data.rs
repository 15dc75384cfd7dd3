//! Measured oedometer curves: reading a CSV of stress, strain and void ratio, checking every
//! cell, and splitting the rows into branches (loading, unloading, …) where the stress turns.

use std::path::Path;

use serde::{Deserialize, Serialize};

use gma_scene::{nearest, readable};

/// The stress columns a data file may have (one of them).
pub const STRESS_COLUMNS: [&str; 2] = ["sigma_kpa", "sigma_mpa"];
/// The strain columns a data file may have (at most one of them).
pub const STRAIN_COLUMNS: [&str; 2] = ["strain_percent", "strain"];
/// The void ratio column.
pub const VOID_RATIO_COLUMN: &str = "void_ratio";

/// Every column name a data file may have.
pub const COLUMNS: [&str; 5] =
    ["sigma_kpa", "sigma_mpa", "strain_percent", "strain", VOID_RATIO_COLUMN];

/// What is wrong with a data file. Every variant names the line, column or value it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not CSV (a row with the wrong number of cells, invalid UTF-8, …).
    #[error("line {line}: {message}")]
    Csv {
        /// The line (1-based, the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A required column is absent.
    #[error("no {what} column: expected {expected}; the header has {found}")]
    MissingColumn {
        /// What the column holds (`"stress"`, `"strain or void ratio"`).
        what: &'static str,
        /// The valid names.
        expected: String,
        /// The header as found.
        found: String,
    },
    /// A column the format does not have.
    #[error("unknown column `{column}`{}; valid columns: {valid}", did_you_mean(.suggestion))]
    UnknownColumn {
        /// The column name as found.
        column: String,
        /// The nearest valid name, if one is close.
        suggestion: Option<String>,
        /// Every valid name.
        valid: String,
    },
    /// Two columns for the same quantity, or one column twice.
    #[error("columns `{first}` and `{second}` both give the {what}: expected one of them")]
    DuplicateColumn {
        /// The first column.
        first: String,
        /// The second column.
        second: String,
        /// The quantity.
        what: &'static str,
    },
    /// A cell that is not a number.
    #[error("line {line} (data row {row}), column `{column}`: \"{value}\" is not a number")]
    NotANumber {
        /// The line (1-based, the header is line 1).
        line: usize,
        /// The data row (1-based, the first row after the header is row 1).
        row: usize,
        /// The column.
        column: String,
        /// The cell as found.
        value: String,
    },
    /// A number that is not usable here (NaN, infinite, negative stress, …).
    #[error("line {line} (data row {row}), column `{column}` = {value}: expected {expected}")]
    Invalid {
        /// The line (1-based).
        line: usize,
        /// The data row (1-based).
        row: usize,
        /// The column.
        column: String,
        /// The cell as found.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The curve cannot be fitted as it is (too few rows, one branch only, …).
    #[error("{what}: expected {expected}")]
    Shape {
        /// What was found.
        what: String,
        /// What was expected.
        expected: String,
    },
}

fn did_you_mean(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

/// Whether a branch loads (the stress rises) or unloads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchKind {
    /// The stress rises along the branch.
    Loading,
    /// The stress falls along the branch.
    Unloading,
}

/// One branch of a test: consecutive rows along which the stress moves one way.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// Loading or unloading.
    pub kind: BranchKind,
    /// The index of its first row in [`Measurements::points`].
    pub first: usize,
    /// The index of its last row.
    pub last: usize,
    /// The stress at which it ends (kPa): the turning stress, the last row's stress.
    pub end_kpa: f64,
}

/// One measured row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeasuredPoint {
    /// The 0-based index of the row among the data rows.
    pub index: usize,
    /// The line of the file it was read from (1-based; the header is line 1).
    pub line: usize,
    /// The branch it belongs to (index into [`Measurements::branches`]).
    pub branch: usize,
    /// The vertical stress (kPa, compression positive).
    pub sigma_kpa: f64,
    /// The axial strain `ε = Δh/h₀` (compression positive; not in percent).
    pub strain: f64,
    /// The void ratio `e`.
    pub void_ratio: f64,
}

/// A measured oedometer test: its rows in test order, split into branches.
///
/// The model's quantities follow `docs/model.md` §1 and §6: the oedometer has
/// `det F = h/h₀ = 1 − ε`, so the void ratio is `e = (1 + e₀)(1 − ε) − 1` and the
/// Green–St-Venant vertical strain is `G = ε − ε²/2`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    /// A name for the test (the file stem when read from a file).
    pub name: String,
    /// The initial void ratio `e₀`: the first row's void ratio (or given, when the data has
    /// strain only).
    pub initial_void_ratio: f64,
    /// Whether the void ratios were measured (a `void_ratio` column) or computed from the
    /// strain and `e₀`.
    pub void_ratio_measured: bool,
    /// Every row, in test order.
    pub points: Vec<MeasuredPoint>,
    /// The branches, in test order; the first is a loading.
    pub branches: Vec<Branch>,
}

/// The void ratio of an oedometric strain `ε = Δh/h₀`: `e = (1 + e₀)(1 − ε) − 1`.
pub fn void_ratio_of_strain(e0: f64, strain: f64) -> f64 {
    (1.0 + e0) * (1.0 - strain) - 1.0
}

/// The axial strain `ε = Δh/h₀ = 1 − det F` of a void ratio: `ε = (e₀ − e)/(1 + e₀)`.
pub fn strain_of_void_ratio(e0: f64, e: f64) -> f64 {
    (e0 - e) / (1.0 + e0)
}

/// The Green–St-Venant vertical strain `G` of an axial strain `ε` (`det F = 1 − ε =
/// √(1 − 2G)`, `docs/model.md` §1): `G = ε − ε²/2`.
pub fn green_strain(strain: f64) -> f64 {
    strain - 0.5 * strain * strain
}

/// The axial strain `ε = 1 − √(1 − 2G)` of a vertical Green–St-Venant strain `G`.
pub fn axial_strain(g: f64) -> f64 {
    2.0 * g / (1.0 + (1.0 - 2.0 * g).sqrt())
}

/// Where a value of a row came from, for error messages.
#[derive(Debug, Clone, Copy)]
struct Origin<'a> {
    line: usize,
    row: usize,
    column: &'a str,
}

fn invalid(o: Origin<'_>, value: f64, expected: &str) -> DataError {
    DataError::Invalid {
        line: o.line,
        row: o.row,
        column: o.column.to_owned(),
        value: value.to_string(),
        expected: expected.to_owned(),
    }
}

/// The columns of a test, as given (before checks).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Columns {
    /// The stress in kPa, compression positive.
    pub sigma_kpa: Vec<f64>,
    /// The axial strain `Δh/h₀` (not in percent), compression positive.
    pub strain: Option<Vec<f64>>,
    /// The void ratio.
    pub void_ratio: Option<Vec<f64>>,
    /// The file line of each row (`None`: row `k` is line `k + 2`, after a header line).
    pub lines: Option<Vec<usize>>,
    /// The names of the columns as the user knows them, for messages: stress, strain, void
    /// ratio (`None`: `sigma_kpa`, `strain`, `void_ratio`).
    pub names: Option<[String; 3]>,
    /// Scale of the strain column as written relative to `Δh/h₀` (100 for percent), for
    /// messages showing the value as written.
    pub strain_unit: f64,
    /// kPa per unit of the stress column as written (1000 for MPa; 0, the default, is 1), for
    /// messages showing the value as written. An exact factor: the kPa of an MPa cell is one
    /// rounding of `cell × 1000`, and the cell as written is `kPa / 1000`.
    pub kpa_per_stress_unit: f64,
}

impl Measurements {
    /// Reads a data file (CSV with a header line); `initial_void_ratio` as in
    /// [`Measurements::from_csv`] (`FitConfig::initial_void_ratio`, from `data.initial_void_ratio`).
    ///
    /// # Errors
    /// A [`DataError`] naming the line, column and value.
    pub fn from_path(
        path: impl AsRef<Path>,
        initial_void_ratio: Option<f64>,
    ) -> Result<Self, DataError> {
        let (text, name) = read_file(path.as_ref())?;
        Self::from_csv(&text, &name, initial_void_ratio)
    }

    /// Reads CSV text with a header: stress as `sigma_kpa` or `sigma_mpa`, axial strain as
    /// `strain_percent` or `strain` (`Δh/h₀`, compression positive), and optionally
    /// `void_ratio`. Without a `void_ratio` column `initial_void_ratio` must be given; with
    /// one it must not (e₀ is the first row's void ratio).
    ///
    /// # Errors
    /// A [`DataError`] naming the line, column and value.
    pub fn from_csv(
        text: &str,
        name: &str,
        initial_void_ratio: Option<f64>,
    ) -> Result<Self, DataError> {
        let (mut reader, header) = csv_reader(text, &COLUMNS)?;
        let find = |names: &[&str], what: &'static str| -> Result<Option<usize>, DataError> {
            let found: Vec<usize> =
                (0..header.len()).filter(|&i| names.contains(&header[i].as_str())).collect();
            match found.as_slice() {
                [] => Ok(None),
                [i] => Ok(Some(*i)),
                [i, j, ..] => Err(DataError::DuplicateColumn {
                    first: header[*i].clone(),
                    second: header[*j].clone(),
                    what,
                }),
            }
        };
        let header_list = || header.iter().map(|h| format!("`{h}`")).collect::<Vec<_>>().join(", ");
        let stress = find(&STRESS_COLUMNS, "stress")?.ok_or_else(|| DataError::MissingColumn {
            what: "stress",
            expected: "`sigma_kpa` (kPa) or `sigma_mpa` (MPa)".into(),
            found: header_list(),
        })?;
        let strain = find(&STRAIN_COLUMNS, "axial strain")?;
        let void = find(&[VOID_RATIO_COLUMN], "void ratio")?;
        if strain.is_none() && void.is_none() {
            return Err(DataError::MissingColumn {
                what: "strain or void ratio",
                expected: "`strain_percent` (Δh/h₀ in %), `strain` (Δh/h₀) or `void_ratio`".into(),
                found: header_list(),
            });
        }
        let kpa_per_stress_unit = if header[stress] == "sigma_mpa" { 1e3 } else { 1.0 };
        let strain_unit = match strain.map(|i| header[i].as_str()) {
            Some("strain_percent") => 100.0,
            _ => 1.0,
        };

        let mut cols = Columns {
            strain: strain.map(|_| Vec::new()),
            void_ratio: void.map(|_| Vec::new()),
            lines: Some(Vec::new()),
            names: Some([
                header[stress].clone(),
                strain.map_or_else(|| "strain".to_owned(), |i| header[i].clone()),
                VOID_RATIO_COLUMN.to_owned(),
            ]),
            strain_unit,
            kpa_per_stress_unit,
            ..Columns::default()
        };
        for (row0, record) in reader.records().enumerate() {
            let record = record.map_err(|e| csv_error(&e, row0 + 2))?;
            let line = record.position().map_or(row0 + 2, |p| p.line() as usize);
            let row = row0 + 1;
            let cell = |i: usize| -> Result<f64, DataError> {
                let text = record.get(i).unwrap_or("");
                let column = header[i].as_str();
                let value: f64 = text.parse().map_err(|_| DataError::NotANumber {
                    line,
                    row,
                    column: column.to_owned(),
                    value: text.to_owned(),
                })?;
                if !value.is_finite() {
                    return Err(invalid(
                        Origin { line, row, column },
                        value,
                        "a finite number (NaN and infinities are not measurements)",
                    ));
                }
                Ok(value)
            };
            cols.sigma_kpa.push(cell(stress)? * kpa_per_stress_unit);
            if let (Some(i), Some(v)) = (strain, cols.strain.as_mut()) {
                v.push(cell(i)? / strain_unit);
            }
            if let (Some(i), Some(v)) = (void, cols.void_ratio.as_mut()) {
                v.push(cell(i)?);
            }
            if let Some(l) = cols.lines.as_mut() {
                l.push(line);
            }
        }
        Self::from_columns(name, cols, initial_void_ratio)
    }

    /// Builds a test from its columns (the programmatic form of [`Measurements::from_csv`],
    /// for front ends that hold arrays).
    ///
    /// # Errors
    /// A [`DataError`] naming the row, column and value.
    pub fn from_columns(
        name: &str,
        columns: Columns,
        initial_void_ratio: Option<f64>,
    ) -> Result<Self, DataError> {
        let n = columns.sigma_kpa.len();
        let names = columns.names.clone().unwrap_or_else(|| {
            ["sigma_kpa".to_owned(), "strain".to_owned(), VOID_RATIO_COLUMN.to_owned()]
        });
        let line_of = |k: usize| columns.lines.as_ref().and_then(|l| l.get(k).copied());
        let line = |k: usize| line_of(k).unwrap_or(k + 2);
        let origin = |k: usize, c: usize| Origin { line: line(k), row: k + 1, column: &names[c] };
        let unit = |u: f64| if u > 0.0 { u } else { 1.0 };
        let (stress_unit, strain_unit) =
            (unit(columns.kpa_per_stress_unit), unit(columns.strain_unit));
        for (c, col) in [(1, &columns.strain), (2, &columns.void_ratio)] {
            if let Some(v) = col {
                if v.len() != n {
                    return Err(DataError::Shape {
                        what: format!("{} values of `{}` for {n} stresses", v.len(), names[c]),
                        expected: "one value per row in every column".into(),
                    });
                }
            }
        }
        if columns.strain.is_none() && columns.void_ratio.is_none() {
            return Err(DataError::MissingColumn {
                what: "strain or void ratio",
                expected: "`strain_percent` (Δh/h₀ in %), `strain` (Δh/h₀) or `void_ratio`".into(),
                found: format!("`{}` only", names[0]),
            });
        }
        if n < 3 {
            return Err(DataError::Shape {
                what: format!("{n} data row(s)"),
                expected: "at least 3 rows: a loading and an unloading branch".into(),
            });
        }
        for k in 0..n {
            let s = columns.sigma_kpa[k];
            if !s.is_finite() {
                return Err(invalid(origin(k, 0), s / stress_unit, "a finite number"));
            }
            if s < 0.0 {
                return Err(invalid(
                    origin(k, 0),
                    s / stress_unit,
                    "a stress ≥ 0 (compression positive)",
                ));
            }
            if let Some(eps) = &columns.strain {
                let e = eps[k];
                if !e.is_finite() {
                    return Err(invalid(origin(k, 1), e * strain_unit, "a finite number"));
                }
                if e >= 1.0 || e <= -1.0 {
                    return Err(invalid(
                        origin(k, 1),
                        e * strain_unit,
                        "an axial strain Δh/h₀ in (−1, 1) (100 % would flatten the specimen)",
                    ));
                }
            }
            if let Some(v) = &columns.void_ratio {
                if !(v[k].is_finite() && v[k] >= 0.0) {
                    return Err(invalid(origin(k, 2), v[k], "a void ratio ≥ 0"));
                }
            }
        }
        let e0 = match (&columns.void_ratio, initial_void_ratio) {
            (Some(v), None) => v[0],
            (Some(v), Some(given)) => {
                return Err(DataError::Shape {
                    what: format!(
                        "an initial void ratio {given} given for data with a `void_ratio` column \
                         (whose first row gives e₀ = {})",
                        v[0]
                    ),
                    expected: "e₀ from the first row: leave data.initial_void_ratio out".into(),
                });
            }
            (None, Some(e0)) if e0.is_finite() && e0 >= 0.0 => e0,
            (None, Some(e0)) => {
                return Err(DataError::Shape {
                    what: format!("data.initial_void_ratio = {e0}"),
                    expected: "a void ratio ≥ 0".into(),
                });
            }
            (None, None) => {
                return Err(DataError::Shape {
                    what:
                        "the data has no `void_ratio` column, and no initial void ratio was given"
                            .into(),
                    expected: "a `void_ratio` column, or data.initial_void_ratio = e₀ (the void \
                               ratio at the first row)"
                        .into(),
                });
            }
        };
        let void: Vec<f64> = match (&columns.void_ratio, &columns.strain) {
            (Some(v), _) => v.clone(),
            (None, Some(eps)) => {
                let eps0 = eps[0];
                eps.iter().map(|&e| void_ratio_of_strain(e0, e - eps0)).collect()
            }
            (None, None) => unreachable!("checked above"),
        };
        let strain: Vec<f64> = match &columns.strain {
            Some(eps) => eps.clone(),
            None => void.iter().map(|&e| strain_of_void_ratio(e0, e)).collect(),
        };

        let (branch_of, branches) = split_branches(&columns.sigma_kpa, &line)?;
        let points = (0..n)
            .map(|k| MeasuredPoint {
                index: k,
                line: line(k),
                branch: branch_of[k],
                sigma_kpa: columns.sigma_kpa[k],
                strain: strain[k],
                void_ratio: void[k],
            })
            .collect();
        Ok(Self {
            name: name.to_owned(),
            initial_void_ratio: e0,
            void_ratio_measured: columns.void_ratio.is_some(),
            points,
            branches,
        })
    }

    /// The largest stress of the test (kPa).
    pub fn peak_kpa(&self) -> f64 {
        self.points.iter().map(|p| p.sigma_kpa).fold(0.0, f64::max)
    }
}

/// A data file's text and its name (the file stem).
pub(crate) fn read_file(path: &Path) -> Result<(String, String), DataError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| DataError::Io { path: path.display().to_string(), message: e.to_string() })?;
    let name =
        path.file_stem().map_or_else(|| "data".to_owned(), |s| s.to_string_lossy().into_owned());
    Ok((text, name))
}

/// A CSV reader of a data file's text (a header, trimmed cells, `#` comments) and its header
/// (a byte-order mark dropped), every column one of `valid` and none twice.
pub(crate) fn csv_reader<'t>(
    text: &'t str,
    valid: &[&str],
) -> Result<(csv::Reader<&'t [u8]>, Vec<String>), DataError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(&e, 1))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').to_owned())
        .collect();
    if header.iter().all(|h| h.is_empty()) {
        return Err(DataError::Shape {
            what: "the file is empty".into(),
            expected: format!(
                "a header line naming the columns ({}) and one row per measurement",
                valid.join(", ")
            ),
        });
    }
    for (i, h) in header.iter().enumerate() {
        if !valid.contains(&h.as_str()) {
            return Err(DataError::UnknownColumn {
                column: h.clone(),
                suggestion: nearest(h, valid).map(str::to_owned),
                valid: valid.join(", "),
            });
        }
        if let Some(j) = header[..i].iter().position(|g| g == h) {
            return Err(DataError::DuplicateColumn {
                first: header[j].clone(),
                second: h.clone(),
                what: "same column",
            });
        }
    }
    Ok((reader, header))
}

pub(crate) fn csv_error(e: &csv::Error, fallback_line: usize) -> DataError {
    let line = e.position().map_or(fallback_line, |p| p.line() as usize);
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => {
            format!("{len} cells where the header has {expected_len}")
        }
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8 text".to_owned(),
        _ => e.to_string(),
    };
    DataError::Csv { line, message }
}

/// Splits rows into branches where the stress turns. Row `k ≥ 1` belongs to the branch of the
/// step from row `k − 1` to row `k`; a step that does not change the stress keeps the
/// direction of the step before it (a repeated peak row stays on the loading, a repeated row
/// at zero stress on the unloading).
fn split_branches(
    sigma: &[f64],
    line: &dyn Fn(usize) -> usize,
) -> Result<(Vec<usize>, Vec<Branch>), DataError> {
    let n = sigma.len();
    let mut branch_of = vec![0usize; n];
    let mut branches: Vec<Branch> = Vec::new();
    let mut direction: Option<BranchKind> = None;
    for k in 1..n {
        let step = sigma[k] - sigma[k - 1];
        let this = if step > 0.0 {
            Some(BranchKind::Loading)
        } else if step < 0.0 {
            Some(BranchKind::Unloading)
        } else {
            direction
        };
        match (direction, this) {
            (None, Some(BranchKind::Unloading)) => {
                return Err(DataError::Shape {
                    what: format!(
                        "the stress falls from {} kPa (line {}) to {} kPa (line {}) before it \
                         ever rises",
                        readable(sigma[k - 1]),
                        line(k - 1),
                        readable(sigma[k]),
                        line(k)
                    ),
                    expected: "a test that starts with a loading from its first row (the model \
                               starts from a virgin, stress-free state)"
                        .into(),
                });
            }
            (None, Some(kind)) => {
                branches.push(Branch { kind, first: 0, last: k, end_kpa: sigma[k] });
            }
            (Some(old), Some(kind)) if old != kind => {
                branches.push(Branch { kind, first: k, last: k, end_kpa: sigma[k] });
            }
            (_, Some(_)) => {
                let b = branches.last_mut().expect("a branch is open");
                b.last = k;
                b.end_kpa = sigma[k];
            }
            (_, None) => {}
        }
        if this.is_some() {
            direction = this;
        }
        branch_of[k] = branches.len().saturating_sub(1);
    }
    match branches.len() {
        0 => Err(DataError::Shape {
            what: format!("the stress never changes (every row at {} kPa)", readable(sigma[0])),
            expected: "a loading and an unloading branch".into(),
        }),
        1 => Err(DataError::Shape {
            what: format!(
                "one branch only: a loading from {} to {} kPa (lines {}–{})",
                readable(sigma[0]),
                readable(branches[0].end_kpa),
                line(0),
                line(n - 1)
            ),
            expected: "at least two branches (a loading, then an unloading where the stress \
                       turns): one monotonic curve cannot separate the elastic from the \
                       irreversible response"
                .into(),
        }),
        _ => Ok((branch_of, branches)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strain_and_void_ratio_follow_model_md() {
        // e = (1 + e0) det F − 1 with det F = 1 − ε; det F = √(1 − 2G).
        let (e0, eps) = (0.9, 0.03);
        let e = void_ratio_of_strain(e0, eps);
        assert!((e - (e0 - (1.0 + e0) * eps)).abs() < 1e-15);
        assert!((strain_of_void_ratio(e0, e) - eps).abs() < 1e-15);
        let g = green_strain(eps);
        assert!(((1.0 - 2.0 * g).sqrt() - (1.0 - eps)).abs() < 1e-15);
        assert!((axial_strain(g) - eps).abs() < 1e-15);
    }

    #[test]
    fn plateaus_keep_the_direction_of_the_step_before() {
        let text = "sigma_kpa,void_ratio\n0,0.9\n0,0.9\n1,0.89\n2,0.88\n2,0.88\n1,0.881\n0,0.882\n0,0.95\n1,0.881\n";
        let m = Measurements::from_csv(text, "t", None).unwrap();
        let kinds: Vec<_> = m.branches.iter().map(|b| (b.kind, b.first, b.last)).collect();
        assert_eq!(
            kinds,
            vec![
                (BranchKind::Loading, 0, 4),
                (BranchKind::Unloading, 5, 7),
                (BranchKind::Loading, 8, 8)
            ]
        );
        assert_eq!(m.branches[1].end_kpa, 0.0);
        assert_eq!(m.points[7].branch, 1);
        assert_eq!(m.points[7].line, 9);
    }
}
