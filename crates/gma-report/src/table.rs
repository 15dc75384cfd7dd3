//! CSV tables of named columns: numbers written so that they read back bit for bit, and labels.
//!
//! Column names should carry their unit (`sigma22_MPa`, `S22_N_per_m`, `theta_deg`); the table
//! does not interpret them. A table is built column by column ([`Table::numbers`],
//! [`Table::labels`]) or declared and then filled row by row ([`Table::with_columns`],
//! [`Table::push_row`]); both can be mixed as long as the columns end up the same length, which
//! is checked when the table is written.

use std::collections::HashSet;
use std::fs::File;
use std::io::Write;
use std::path::Path;

use crate::error::{ReportError, Result};
use crate::files::create_parent;

/// The contents of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Numbers; non-finite values are written as empty cells.
    Numbers(Vec<f64>),
    /// Text labels such as a specimen name or a loading stage.
    Labels(Vec<String>),
}

impl ColumnData {
    /// The number of cells.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::Numbers(v) => v.len(),
            ColumnData::Labels(v) => v.len(),
        }
    }

    /// Whether the column has no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The header, with its unit.
    pub name: String,
    /// The cells.
    pub data: ColumnData,
}

impl Column {
    /// An empty numeric column, to be filled by [`Table::push_row`].
    pub fn number(name: impl Into<String>) -> Self {
        Self { name: name.into(), data: ColumnData::Numbers(Vec::new()) }
    }

    /// An empty label column, to be filled by [`Table::push_row`].
    pub fn label(name: impl Into<String>) -> Self {
        Self { name: name.into(), data: ColumnData::Labels(Vec::new()) }
    }
}

/// One cell handed to [`Table::push_row`].
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number, for a numeric column.
    Number(f64),
    /// A label, for a label column.
    Label(String),
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Number(v)
    }
}

impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::Label(v.to_owned())
    }
}

impl From<String> for Value {
    fn from(v: String) -> Self {
        Value::Label(v)
    }
}

/// A table of named numeric and label columns, written as CSV.
///
/// Numbers are written in the shortest form that parses back to the same `f64` (Rust's
/// `Display`, or `LowerExp` for magnitudes below 1e-5 or from 1e16 up, which is equally exact
/// and shorter), so a round trip through the file is bit-exact, `-0` included. NaN and
/// infinities are written as **empty cells**.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    columns: Vec<Column>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// A table with the given (usually empty) columns, to be filled by [`Table::push_row`].
    pub fn with_columns(columns: impl IntoIterator<Item = Column>) -> Self {
        Self { columns: columns.into_iter().collect() }
    }

    /// Appends a numeric column.
    pub fn numbers(mut self, name: impl Into<String>, values: impl Into<Vec<f64>>) -> Self {
        self.push_column(Column { name: name.into(), data: ColumnData::Numbers(values.into()) });
        self
    }

    /// Appends a label column.
    pub fn labels<S: Into<String>>(
        mut self,
        name: impl Into<String>,
        values: impl IntoIterator<Item = S>,
    ) -> Self {
        let values = values.into_iter().map(Into::into).collect();
        self.push_column(Column { name: name.into(), data: ColumnData::Labels(values) });
        self
    }

    /// Appends a column (the non-consuming form of [`Table::numbers`] and [`Table::labels`]).
    pub fn push_column(&mut self, column: Column) {
        self.columns.push(column);
    }

    /// Appends one row, one value per column in column order.
    ///
    /// # Errors
    /// [`ReportError::InvalidData`] when the row's width differs from the number of columns,
    /// or a value's kind (number or label) does not match its column; the table is then left
    /// unchanged.
    pub fn push_row(&mut self, row: impl IntoIterator<Item = Value>) -> Result<()> {
        let row: Vec<Value> = row.into_iter().collect();
        if row.len() != self.columns.len() {
            return Err(ReportError::invalid(
                "table row",
                format!("{} values for {} columns", row.len(), self.columns.len()),
            ));
        }
        for (column, value) in self.columns.iter().zip(&row) {
            let matches = matches!(
                (&column.data, value),
                (ColumnData::Numbers(_), Value::Number(_))
                    | (ColumnData::Labels(_), Value::Label(_))
            );
            if !matches {
                let expected = match column.data {
                    ColumnData::Numbers(_) => "a number",
                    ColumnData::Labels(_) => "a label",
                };
                return Err(ReportError::invalid(
                    format!("table column \"{}\"", column.name),
                    format!("expected {expected}, got {value:?}"),
                ));
            }
        }
        for (column, value) in self.columns.iter_mut().zip(row) {
            match (&mut column.data, value) {
                (ColumnData::Numbers(v), Value::Number(x)) => v.push(x),
                (ColumnData::Labels(v), Value::Label(s)) => v.push(s),
                // The kinds were checked above, so this arm is never taken.
                _ => {}
            }
        }
        Ok(())
    }

    /// The columns, in order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The column names, in order.
    pub fn column_names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }

    /// The number of rows.
    ///
    /// # Errors
    /// [`ReportError::InvalidData`] when the table has no column, two columns share a name, or
    /// the columns differ in length (naming the first offending column).
    pub fn n_rows(&self) -> Result<usize> {
        let first = self
            .columns
            .first()
            .ok_or_else(|| ReportError::invalid("table", "it has no column"))?;
        let mut seen = HashSet::new();
        for c in &self.columns {
            if c.name.is_empty() {
                return Err(ReportError::invalid("table", "a column has an empty name"));
            }
            if !seen.insert(c.name.as_str()) {
                return Err(ReportError::invalid(
                    format!("table column \"{}\"", c.name),
                    "two columns have this name",
                ));
            }
        }
        let n = first.data.len();
        if let Some(c) = self.columns.iter().find(|c| c.data.len() != n) {
            return Err(ReportError::invalid(
                format!("table column \"{}\"", c.name),
                format!("{} rows, but column \"{}\" has {n}", c.data.len(), first.name),
            ));
        }
        Ok(n)
    }

    /// The table as CSV text (header line, then one line per row).
    ///
    /// # Errors
    /// As [`Table::n_rows`].
    pub fn to_csv_string(&self) -> Result<String> {
        let mut buf = Vec::new();
        self.write_to(&mut buf, Path::new("<memory>"))?;
        // The CSV writer only copies our UTF-8 strings, so the bytes are UTF-8.
        String::from_utf8(buf).map_err(|e| ReportError::invalid("table", e.to_string()))
    }

    /// Writes the table as CSV to `path`, creating missing parent directories.
    ///
    /// # Errors
    /// As [`Table::n_rows`], plus [`ReportError::Io`] or [`ReportError::Csv`] naming `path`.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        // Validating first means that bad data never leaves a truncated file behind.
        self.n_rows()?;
        create_parent(path)?;
        let file = File::create(path).map_err(|e| ReportError::io(path, e))?;
        let mut out = std::io::BufWriter::new(file);
        self.write_to(&mut out, path)?;
        out.flush().map_err(|e| ReportError::io(path, e))
    }

    fn write_to<W: Write>(&self, out: W, path: &Path) -> Result<()> {
        let n = self.n_rows()?;
        let csv_err = |source| ReportError::Csv { path: path.to_owned(), source };
        let mut w = csv::Writer::from_writer(out);
        w.write_record(self.columns.iter().map(|c| c.name.as_str())).map_err(csv_err)?;
        let mut record: Vec<String> = Vec::with_capacity(self.columns.len());
        for i in 0..n {
            record.clear();
            record.extend(self.columns.iter().map(|c| match &c.data {
                ColumnData::Numbers(v) => format_number(v[i]),
                ColumnData::Labels(v) => v[i].clone(),
            }));
            w.write_record(&record).map_err(csv_err)?;
        }
        w.flush().map_err(|e| ReportError::io(path, e))
    }
}

/// Formats `x` in the shortest form that parses back to the same bits; empty for NaN and ±inf.
///
/// Rust's float formatting is shortest-round-trip in both `{}` and `{:e}`; plain decimals are
/// used where they stay short, and exponent form where `{}` would write long runs of zeros.
pub fn format_number(x: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) { format!("{x}") } else { format!("{x:e}") }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
