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
    /// [`Table::n_rows`], plus [`ReportError::Io`] naming `path`.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        // Validating first means that bad data never leaves a truncated file behind.
        self.n_rows()?;
        create_parent(path)?;
        let file = File::create(path).map_err(|e| ReportError::io(path, e))?;
        let mut out = std::io::BufWriter::with_capacity(1 << 16, file);
        self.write_to(&mut out, path)?;
        out.flush().map_err(|e| ReportError::io(path, e))
    }

    /// Writes the CSV text: the bytes of the `csv` crate's default writer (fields quoted only
    /// when they hold a comma, a quote or a line break, quotes doubled, `""` for a record that
    /// is one empty field), built a line at a time without an allocation per cell. A number
    /// equal to one met shortly before in its column reuses that one's text (a column's few
    /// distinct values, such as a stage's strain level, are formatted once).
    fn write_to<W: Write>(&self, mut out: W, path: &Path) -> Result<()> {
        let n = self.n_rows()?;
        let mut line: Vec<u8> = Vec::with_capacity(256);
        for (j, c) in self.columns.iter().enumerate() {
            if j > 0 {
                line.push(b',');
            }
            push_text(&mut line, &c.name);
        }
        end_record(&mut line);
        let mut caches: Vec<NumberCache> =
            self.columns.iter().map(|_| NumberCache::new()).collect();
        for i in 0..n {
            for (j, (c, cache)) in self.columns.iter().zip(&mut caches).enumerate() {
                if j > 0 {
                    line.push(b',');
                }
                match &c.data {
                    ColumnData::Numbers(v) => line.extend_from_slice(cache.format(v[i])),
                    ColumnData::Labels(v) => push_text(&mut line, &v[i]),
                }
            }
            end_record(&mut line);
            if line.len() >= 1 << 14 {
                out.write_all(&line).map_err(|e| ReportError::io(path, e))?;
                line.clear();
            }
        }
        out.write_all(&line).map_err(|e| ReportError::io(path, e))?;
        out.flush().map_err(|e| ReportError::io(path, e))
    }
}

/// Appends `text` as a CSV field: quoted, with its quotes doubled, if it holds a comma, a quote
/// or a line break (the `csv` crate's `QuoteStyle::Necessary` with its default delimiter,
/// quote and terminator), as it is otherwise.
fn push_text(line: &mut Vec<u8>, text: &str) {
    let bytes = text.as_bytes();
    if !bytes.iter().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r')) {
        line.extend_from_slice(bytes);
        return;
    }
    line.push(b'"');
    for &b in bytes {
        if b == b'"' {
            line.push(b'"');
        }
        line.push(b);
    }
    line.push(b'"');
}

/// Ends the record that `line` ends with: a record that is one empty field is written as
/// `""`, so that it is not read as an empty line (as the `csv` crate does).
fn end_record(line: &mut Vec<u8>) {
    if line.last().is_none_or(|&b| b == b'\n') {
        line.extend_from_slice(b"\"\"");
    }
    line.push(b'\n');
}

/// The text of [`format_number`] is at most 24 bytes (a sign, `0.0000` and 17 digits).
const NUMBER_BYTES: usize = 32;

/// Slots of a [`NumberCache`].
const CACHE_SLOTS: usize = 512;

/// The texts of recently written numbers of one column, by their bits (direct-mapped: a number
/// whose slot holds another is formatted and takes the slot).
struct NumberCache {
    slots: Vec<(u64, u8, [u8; NUMBER_BYTES])>,
    spare: String,
}

impl NumberCache {
    fn new() -> Self {
        // NaN bits are never stored (non-finite numbers are empty), so they mark a free slot.
        Self {
            slots: vec![(f64::NAN.to_bits(), 0, [0; NUMBER_BYTES]); CACHE_SLOTS],
            spare: String::new(),
        }
    }

    /// The text of `x`, as [`format_number`] writes it.
    fn format(&mut self, x: f64) -> &[u8] {
        if !x.is_finite() {
            return b"";
        }
        let bits = x.to_bits();
        let slot = (bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 55) as usize % CACHE_SLOTS;
        let (key, len, text) = &mut self.slots[slot];
        if *key != bits {
            let mut cursor = &mut text[..];
            let room = cursor.len();
            if write_number(&mut cursor, x).is_err() {
                // Never expected; kept correct rather than fast.
                self.spare = format_number(x);
                return self.spare.as_bytes();
            }
            (*key, *len) = (bits, (room - cursor.len()) as u8);
        }
        &text[..usize::from(*len)]
    }
}

/// Writes finite `x` as [`format_number`] does.
fn write_number(out: &mut impl Write, x: f64) -> std::io::Result<()> {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) { write!(out, "{x}") } else { write!(out, "{x:e}") }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The table as the `csv` crate's default writer writes it, with [`format_number`].
    fn csv_crate_text(table: &Table) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(table.columns.iter().map(|c| c.name.as_str())).unwrap();
        for i in 0..table.n_rows().unwrap() {
            w.write_record(table.columns.iter().map(|c| match &c.data {
                ColumnData::Numbers(v) => format_number(v[i]),
                ColumnData::Labels(v) => v[i].clone(),
            }))
            .unwrap();
        }
        String::from_utf8(w.into_inner().unwrap()).unwrap()
    }

    /// Seeded bits of every kind of double: small and large exponents, integers, repeats.
    fn numbers(n: usize) -> Vec<f64> {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut v = vec![0.0, -0.0, 1e-5, 9.999999999999999e-6, 1e16, 9999999999999998.0, 5e-324];
        v.extend([f64::MAX, f64::MIN_POSITIVE, -1.0 / 3.0, 0.1, 22.5, f64::NAN, f64::INFINITY]);
        while v.len() < n {
            let bits = next();
            v.push(match bits % 4 {
                0 => f64::from_bits(bits),
                1 => (bits >> 11) as f64 * 1e-3,
                2 => f64::from((bits % 360) as u32).to_radians().to_degrees(),
                _ => v[(bits >> 8) as usize % v.len()],
            });
        }
        v
    }

    #[test]
    fn the_text_is_the_csv_crates_byte_for_byte() {
        let x = numbers(20_000);
        let labels = ["", "plain", "a,b", "say \"hi\"", "two\nlines", "cr\r", "\"", "ü, θ"];
        let names: Vec<String> = (0..x.len()).map(|i| labels[i % labels.len()].into()).collect();
        let table = Table::new()
            .numbers("G", x.clone())
            .labels("stage, \"name\"", names.clone())
            .numbers("rev", x.iter().rev().copied().collect::<Vec<_>>());
        assert_eq!(table.to_csv_string().unwrap(), csv_crate_text(&table));
        // A record of one empty field is quoted, whether a label or a non-finite number.
        let one = Table::new().labels("s", ["", "a", ""]);
        assert_eq!(one.to_csv_string().unwrap(), csv_crate_text(&one));
        assert_eq!(one.to_csv_string().unwrap(), "s\n\"\"\na\n\"\"\n");
        let one = Table::new().numbers("x", [f64::NAN, 1.0, f64::INFINITY]);
        assert_eq!(one.to_csv_string().unwrap(), csv_crate_text(&one));
        let empty = Table::new().numbers("x", Vec::new());
        assert_eq!(empty.to_csv_string().unwrap(), csv_crate_text(&empty));
    }

    #[test]
    fn cached_numbers_are_formatted_as_format_number() {
        let mut cache = NumberCache::new();
        // Twice over, so that the second pass meets the first's slots (hits and stale ones).
        for x in numbers(50_000).into_iter().chain(numbers(50_000)) {
            assert_eq!(cache.format(x), format_number(x).as_bytes(), "{x:e}");
        }
    }
}
