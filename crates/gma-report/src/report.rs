//! Markdown report pages (CommonMark with GitHub tables): headings, paragraphs, tables of key
//! numbers, and figures linked relative to the page, so that its folder can be moved whole.

use std::path::{Component, Path, PathBuf};

use crate::error::{ReportError, Result};
use crate::files::create_parent;
use crate::table::Value;

/// Formats `x` with `digits` significant digits (at least 1), like C's `%g` without dropping
/// trailing zeros: plain decimals for exponents from -4 to `digits - 1`, scientific notation
/// (`1.50e6`) outside; `NaN`, `inf` and `-inf` are written as such.
pub fn format_significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        }
        .to_owned();
    }
    let digits = digits.max(1);
    if x == 0.0 {
        return format!("{:.*}", digits - 1, 0.0);
    }
    // Rounding to `digits` first (via the exponent form) decides the exponent, so that 9.996
    // with three digits becomes "10.0" and not "9.996" or "10.00".
    let sci = format!("{:.*e}", digits - 1, x);
    let exp: i32 = sci.split_once('e').and_then(|(_, e)| e.parse().ok()).unwrap_or(0);
    if exp < -4 || exp >= digits as i32 {
        sci
    } else {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        format!("{x:.decimals$}")
    }
}

/// One cell of a [`KeyTable`]: a number, formatted with the table's significant digits, or
/// text, written as given (pipes escaped).
pub type Cell = Value;

/// A small table of key numbers for a report page (a header and rows of equal width).
#[derive(Debug, Clone, PartialEq)]
pub struct KeyTable {
    header: Vec<String>,
    rows: Vec<Vec<Cell>>,
    digits: usize,
}

impl KeyTable {
    /// A table with the given column headers, formatting numbers with 4 significant digits.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self { header: header.into_iter().map(Into::into).collect(), rows: Vec::new(), digits: 4 }
    }

    /// Sets the number of significant digits of the numeric cells.
    pub fn significant_digits(self, digits: usize) -> Self {
        Self { digits: digits.max(1), ..self }
    }

    /// Appends a row; [`ReportError::InvalidData`] when its width differs from the header's.
    pub fn push_row(&mut self, row: impl IntoIterator<Item = Cell>) -> Result<()> {
        let row: Vec<Cell> = row.into_iter().collect();
        if row.len() != self.header.len() {
            let what = format!("report table [{}]", self.header.join(", "));
            let reason = format!("a row of {} cells for {} columns", row.len(), self.header.len());
            return Err(ReportError::invalid(what, reason));
        }
        self.rows.push(row);
        Ok(())
    }

    /// Appends a row (builder form of [`KeyTable::push_row`], with its errors).
    pub fn row(mut self, row: impl IntoIterator<Item = Cell>) -> Result<Self> {
        self.push_row(row)?;
        Ok(self)
    }

    fn to_markdown(&self) -> String {
        let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
        let cell = |c: &Cell| match c {
            Value::Number(x) => format_significant(*x, self.digits),
            Value::Label(t) => escape_cell(t),
        };
        // Numbers are right-aligned so that their digits line up in rendered tables.
        let numeric = |j: usize| {
            !self.rows.is_empty() && self.rows.iter().all(|r| matches!(r[j], Value::Number(_)))
        };
        let rule = (0..self.header.len()).map(|j| if numeric(j) { "---:" } else { "---" }.into());
        let mut out =
            line(self.header.iter().map(|h| escape_cell(h)).collect()) + &line(rule.collect());
        for row in &self.rows {
            out += &line(row.iter().map(cell).collect());
        }
        out
    }
}

/// Escapes what would break a table row: pipes, and line breaks (turned into spaces).
fn escape_cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// A block of a page: its Markdown, or an image whose link depends on where the page goes.
#[derive(Debug, Clone, PartialEq)]
enum Block {
    Text(String),
    Image { alt: String, path: PathBuf },
}

/// A Markdown page assembled block by block and written to a file.
///
/// ```no_run
/// use gma_report::{Cell, KeyTable, MarkdownReport};
/// let mut page = MarkdownReport::new("Oedometric compression");
/// page.paragraph("Three specimens loaded to 22.5 MPa.");
/// let table = KeyTable::new(["specimen", "G at peak"]).significant_digits(3)
///     .row([Cell::from("loose"), Cell::from(0.0812)])?;
/// page.table(table).image("σ22 versus G", "fig3.png");
/// page.write("out/report.md")?;
/// # Ok::<(), gma_report::ReportError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MarkdownReport {
    title: String,
    blocks: Vec<Block>,
}

impl MarkdownReport {
    /// A page whose first line is `# title`.
    pub fn new(title: impl Into<String>) -> Self {
        Self { title: title.into(), blocks: Vec::new() }
    }

    /// Adds a heading of `level` 2 to 6 (level 1 is the page title; other levels are clamped).
    pub fn heading(&mut self, level: u8, text: impl Into<String>) -> &mut Self {
        let hashes = "#".repeat(usize::from(level.clamp(2, 6)));
        self.blocks.push(Block::Text(format!("{hashes} {}\n", text.into().trim())));
        self
    }

    /// Adds a paragraph of text, written as given (Markdown markup in it is kept).
    pub fn paragraph(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Text(format!("{}\n", text.into().trim_end())));
        self
    }

    /// Adds a table of key numbers.
    pub fn table(&mut self, table: KeyTable) -> &mut Self {
        self.blocks.push(Block::Text(table.to_markdown()));
        self
    }

    /// Adds an image. A relative `path` is taken relative to the page; an absolute one is made
    /// relative to the page's folder when the page is written, if it lies inside it.
    pub fn image(&mut self, alt: impl Into<String>, path: impl Into<PathBuf>) -> &mut Self {
        self.blocks.push(Block::Image { alt: alt.into(), path: path.into() });
        self
    }

    /// The page as Markdown, with image paths written as given.
    pub fn to_markdown(&self) -> String {
        self.render(None)
    }

    /// Writes the page to `path`, creating missing parent directories; [`ReportError::Io`]
    /// naming `path` on failure.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        create_parent(path)?;
        std::fs::write(path, self.render(path.parent())).map_err(|e| ReportError::io(path, e))
    }

    fn render(&self, page_dir: Option<&Path>) -> String {
        let mut out = format!("# {}\n", self.title.trim());
        for block in &self.blocks {
            out += &match block {
                Block::Text(text) => format!("\n{text}"),
                Block::Image { alt, path } => {
                    let url = url_path(&relative_to(path, page_dir));
                    format!("\n![{}]({url})\n", alt.replace(['[', ']'], ""))
                }
            };
        }
        out
    }
}

/// `path` relative to `dir` when it is absolute and inside `dir`, otherwise unchanged.
fn relative_to(path: &Path, dir: Option<&Path>) -> PathBuf {
    match dir {
        Some(dir) if path.is_absolute() => {
            let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_owned());
            path.strip_prefix(&dir).map(Path::to_owned).unwrap_or_else(|_| path.to_owned())
        }
        _ => path.to_owned(),
    }
}

/// A path written with forward slashes, and with spaces and parentheses percent-encoded so that
/// the Markdown link is not cut short.
fn url_path(path: &Path) -> String {
    let parts: Vec<String> = path
        .components()
        .filter_map(|c| match c {
            Component::RootDir => Some(String::new()),
            Component::CurDir => None,
            other => Some(other.as_os_str().to_string_lossy().into_owned()),
        })
        .collect();
    parts.join("/").replace(' ', "%20").replace('(', "%28").replace(')', "%29")
}
