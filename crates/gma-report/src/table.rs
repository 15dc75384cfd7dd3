//! CSV tables of named columns (whose names should carry their unit, `sigma22_MPa`): numbers
//! written so that they read back bit for bit, and labels.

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
    fn len(&self) -> usize {
        match self {
            ColumnData::Numbers(v) => v.len(),
            ColumnData::Labels(v) => v.len(),
        }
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

/// One cell handed to [`Table::push_row`] (or to a report's [`KeyTable`](crate::KeyTable)).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number, for a numeric column.
    Number(f64),
    /// A label (text), for a label column.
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

/// A table of named numeric and label columns, built column by column or declared and filled
/// row by row, and written as CSV: a round trip through the file is bit-exact (see
/// [`format_number`]), and NaN and infinities are written as **empty cells**.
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

    /// Appends one row, one value per column in order; [`ReportError::InvalidData`], leaving
    /// the table unchanged, when the width or a value's kind does not match the columns.
    pub fn push_row(&mut self, row: impl IntoIterator<Item = Value>) -> Result<()> {
        let row: Vec<Value> = row.into_iter().collect();
        if row.len() != self.columns.len() {
            let reason = format!("{} values for {} columns", row.len(), self.columns.len());
            return Err(ReportError::invalid("table row", reason));
        }
        for (column, value) in self.columns.iter().zip(&row) {
            let expected = match (&column.data, value) {
                (ColumnData::Numbers(_), Value::Label(_)) => "a number",
                (ColumnData::Labels(_), Value::Number(_)) => "a label",
                _ => continue,
            };
            let what = format!("table column \"{}\"", column.name);
            return Err(ReportError::invalid(what, format!("expected {expected}, got {value:?}")));
        }
        for (column, value) in self.columns.iter_mut().zip(row) {
            match (&mut column.data, value) {
                (ColumnData::Numbers(v), Value::Number(x)) => v.push(x),
                (ColumnData::Labels(v), Value::Label(s)) => v.push(s),
                _ => unreachable!("the kinds were checked above"),
            }
        }
        Ok(())
    }

    /// The number of rows; [`ReportError::InvalidData`] when the table has no column, two
    /// columns share a name, or the columns differ in length (naming the first offending one).
    pub fn n_rows(&self) -> Result<usize> {
        let first =
            self.columns.first().ok_or(ReportError::invalid("table", "it has no column"))?;
        let mut seen = HashSet::new();
        for c in &self.columns {
            if c.name.is_empty() {
                return Err(ReportError::invalid("table", "a column has an empty name"));
            }
            if !seen.insert(c.name.as_str()) {
                let what = format!("table column \"{}\"", c.name);
                return Err(ReportError::invalid(what, "two columns have this name"));
            }
        }
        let n = first.data.len();
        if let Some(c) = self.columns.iter().find(|c| c.data.len() != n) {
            let reason = format!("{} rows, but column \"{}\" has {n}", c.data.len(), first.name);
            return Err(ReportError::invalid(format!("table column \"{}\"", c.name), reason));
        }
        Ok(n)
    }

    /// The table as CSV text (header line, then one line per row); errors as [`Table::n_rows`].
    pub fn to_csv_string(&self) -> Result<String> {
        let mut buf = Vec::new();
        self.write_to(&mut buf, Path::new("<memory>"))?;
        // The CSV writer only copies our UTF-8 strings, so the bytes are UTF-8.
        String::from_utf8(buf).map_err(|e| ReportError::invalid("table", e.to_string()))
    }

    /// Writes the table as CSV to `path`, creating missing parent directories; errors as
    /// [`Table::n_rows`], plus [`ReportError::Io`] or [`ReportError::Csv`] naming `path`.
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

/// Formats `x` in the shortest form that parses back to the same bits (Rust's `{}`, or `{:e}`
/// below 1e-5 and from 1e16 up, where `{}` would write long runs of zeros); empty if not finite.
pub fn format_number(x: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) { format!("{x}") } else { format!("{x:e}") }
}
