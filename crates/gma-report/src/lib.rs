//! Writing the results of gma: CSV tables with units, line and polar figures (SVG and PNG), and
//! Markdown pages. It knows nothing of the mechanics: its callers (`gma`, `xtask`) hand over
//! named series, whose meaning travels only in names and axis labels.
//!
//! - [`Table`]: columns of numbers and labels, written as CSV that reads back bit for bit.
//! - [`LineFigure`]: one or a grid of [`LinePanel`]s of [`Series`] on linear or log10 [`Axis`].
//! - [`PolarGrid`]: a grid of [`PolarPanel`]s of closed curves r(θ), as in the paper's Figs. 12–16.
//! - [`MarkdownReport`]: a page of headings, paragraphs, [`KeyTable`]s and images.
//!
//! Figures are plotters charts, their text in DejaVu Sans embedded in the binary; PNGs are drawn
//! by plotters' bitmap backend with its polygon fill and text rasteriser done without the work
//! that changes no pixel (the same pixels, tested against plotters). Bad data never
//! panics: NaN and infinite values are skipped in figures and written as empty CSV cells, and
//! any other problem is a [`ReportError`] naming the table, figure, panel or series (a figure
//! left with nothing to draw is one); figures are validated before any file is touched.
#![deny(missing_docs)]

mod axis;
mod error;
mod files;
mod line;
mod polar;
mod raster;
mod render;
mod report;
mod style;
mod table;

pub use axis::Axis;
pub use error::{ReportError, Result};
pub use files::{FigureFiles, write_json};
pub use line::{LegendPosition, LineFigure, LinePanel, Series};
pub use polar::{PolarGrid, PolarPanel, RadialScale};
pub use report::{Cell, KeyTable, MarkdownReport, format_significant};
pub use style::{LineKind, Marker, PALETTE, Rgb, SeriesStyle, palette};
pub use table::{Column, ColumnData, Table, Value, format_number};
