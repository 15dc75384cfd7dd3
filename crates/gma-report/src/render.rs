//! Plumbing shared by the figures: validated and reduced to what will be drawn, a figure is
//! drawn by one routine generic over plotters' backends, so that its SVG and PNG agree.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{ReportError, Result};
use crate::files::{FigureFiles, create_parent};
use crate::raster::Raster;
use crate::style::{FONT_FAMILY, ensure_font};

/// A validated figure, ready to be drawn on any plotters backend.
pub(crate) trait Drawing {
    /// The size of the image in pixels.
    fn size(&self) -> (u32, u32);

    /// Draws the figure on `root`, filled with white; a backend failure comes back as text.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// The writers of a figure type that has a `prepare(&self) -> Result<impl Drawing>` method.
macro_rules! figure_writers {
    () => {
        /// Writes `stem.svg` and `stem.png` (see [`FigureFiles::from_stem`]). Unusable data is
        /// a [`ReportError::InvalidData`] or [`ReportError::EmptyFigure`], and then nothing is
        /// written; [`ReportError::Io`] or [`ReportError::Plot`] name the file that failed.
        pub fn write(&self, stem: impl AsRef<Path>) -> Result<FigureFiles> {
            let files = FigureFiles::from_stem(stem);
            crate::render::write_both(&self.prepare()?, &files)?;
            Ok(files)
        }

        /// The SVG document as a string, with the errors of [`Self::write`].
        pub fn to_svg_string(&self) -> Result<String> {
            crate::render::svg_string(&self.prepare()?, Path::new("<memory>"))
        }
    };
}
pub(crate) use figure_writers;

/// Checks that `n` panels fit the `rows` × `cols` grid of the figure `name`.
pub(crate) fn check_grid(name: &str, rows: usize, cols: usize, n: usize) -> Result<()> {
    let reason = match n {
        _ if rows == 0 || cols == 0 => format!("a {rows}×{cols} grid has no cell"),
        0 => return Err(ReportError::empty(name, "it has no panel")),
        _ if n > rows * cols => format!("{n} panels do not fit a {rows}×{cols} grid"),
        _ => return Ok(()),
    };
    Err(ReportError::invalid(format!("figure \"{name}\""), reason))
}

/// How errors name panel `i` of the figure `name`: by its title, or by its number.
pub(crate) fn panel_name(name: &str, i: usize, title: &str) -> String {
    if title.is_empty() {
        format!("{name}, panel {}", i + 1)
    } else {
        format!("{name}, panel {title}")
    }
}

pub(crate) fn msg(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A text style of the embedded font at `size` pixels, in black.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

/// Renders `drawing` as an SVG document (`path_for_errors` names it in errors).
pub(crate) fn svg_string(drawing: &impl Drawing, path_for_errors: &Path) -> Result<String> {
    let plot_err = |message| ReportError::Plot { path: path_for_errors.to_owned(), message };
    ensure_font().map_err(plot_err)?;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, drawing.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(msg(e)))?;
        drawing.draw(&root).map_err(plot_err)?;
        root.present().map_err(|e| plot_err(msg(e)))?;
    }
    Ok(buf)
}

/// Writes `drawing` as an SVG file and as a PNG file.
pub(crate) fn write_both(drawing: &impl Drawing, files: &FigureFiles) -> Result<()> {
    let text = svg_string(drawing, &files.svg)?;
    create_parent(&files.svg)?;
    std::fs::write(&files.svg, text).map_err(|e| ReportError::io(&files.svg, e))?;
    let plot_err = |message| ReportError::Plot { path: files.png.clone(), message };
    create_parent(&files.png)?;
    let root = Raster(BitMapBackend::new(&files.png, drawing.size())).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(msg(e)))?;
    drawing.draw(&root).map_err(plot_err)?;
    // The bitmap backend encodes and saves the file on `present`.
    root.present().map_err(|e| plot_err(msg(e)))
}
