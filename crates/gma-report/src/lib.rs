//! Writing the results of gma: CSV tables with units, line and polar figures (SVG and PNG), and
//! Markdown report pages.
//!
//! This crate knows nothing of the mechanics. It receives named numeric series and writes
//! files; what the series mean (which stress, which strain, which specimen) is decided by its
//! callers, the `gma` command line and `xtask reproduce-paper`, and carried only by names and
//! axis labels.
//!
//! - [`Table`] — columns of numbers and labels, written as CSV that reads back bit for bit.
//! - [`LineFigure`] — one or a grid of [`LinePanel`]s of [`Series`] on linear or log10 [`Axis`].
//! - [`PolarGrid`] — a grid of [`PolarPanel`]s of closed curves r(θ), as in the paper's
//!   Figs. 12–16.
//! - [`MarkdownReport`] — a page of headings, paragraphs, [`KeyTable`]s and images.
//!
//! Design decisions:
//! - Text is drawn with DejaVu Sans embedded in the binary and registered with plotters at the
//!   first drawing, so figures render the same on a bare machine without fontconfig.
//! - Bad data never panics. NaN and infinite values are skipped in figures (and written as
//!   empty CSV cells); every other problem comes back as a [`ReportError`] naming the table,
//!   figure, panel or series. A figure in which nothing is left to draw after filtering is an
//!   error ([`ReportError::EmptyFigure`]), never a blank image.
//! - Each figure is validated before any file is touched, then drawn once per backend by the
//!   same code, so the SVG and the PNG always agree.
//!
//! Not for: interactive plotting, or figure layouts beyond regular grids of panels.
#![deny(missing_docs)]

mod axis;
mod error;
mod files;
mod line;
mod polar;
mod render;
mod report;
mod style;
mod table;

pub use axis::{Axis, Scale};
pub use error::{ReportError, Result};
pub use files::{FigureFiles, write_json};
pub use line::{LegendPosition, LineFigure, LinePanel, Series};
pub use polar::{PolarGrid, PolarPanel, RadialScale};
pub use report::{Cell, KeyTable, MarkdownReport, format_significant};
pub use style::{LineKind, Marker, PALETTE, Rgb, SeriesStyle, palette};
pub use table::{Column, ColumnData, Table, Value, format_number};
