//! Backend plumbing shared by all figures: grid checks, and one drawing routine rendered to SVG
//! and to PNG.
//!
//! A figure is first validated and reduced to what will be drawn (a `prepared` figure, whose
//! errors are proper [`ReportError`] values); only then is it drawn, generically over plotters'
//! backends, so that the SVG and the PNG always show the same thing.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{ReportError, Result};
use crate::files::create_parent;
use crate::style::{FONT_FAMILY, ensure_font};

/// A validated figure, ready to be drawn on any plotters backend.
pub(crate) trait Drawing {
    /// The size of the image in pixels.
    fn size(&self) -> (u32, u32);

    /// Draws the figure on `root`, already filled with white. Failures of the backend come
    /// back as their message because their type depends on the backend.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// The writers of a figure type that has a `prepare(&self) -> Result<impl Drawing>` method.
macro_rules! figure_writers {
    () => {
        /// Writes `stem.svg` and `stem.png` (see [`FigureFiles::from_stem`]).
        ///
        /// # Errors
        /// [`ReportError::InvalidData`] or [`ReportError::EmptyFigure`] for unusable data
        /// (nothing is written then), [`ReportError::Io`] or [`ReportError::Plot`] naming the
        /// file.
        pub fn write(&self, stem: impl AsRef<Path>) -> Result<FigureFiles> {
            let drawing = self.prepare()?;
            let files = FigureFiles::from_stem(stem);
            crate::render::write_svg(&drawing, &files.svg)?;
            crate::render::write_png(&drawing, &files.png)?;
            Ok(files)
        }

        /// The SVG document as a string.
        ///
        /// # Errors
        /// As [`Self::write`].
        pub fn to_svg_string(&self) -> Result<String> {
            crate::render::svg_string(&self.prepare()?, Path::new("<memory>"))
        }
    };
}
pub(crate) use figure_writers;

/// Checks that `n` panels fit the `rows` × `cols` grid of the figure `name`.
pub(crate) fn check_grid(name: &str, rows: usize, cols: usize, n: usize) -> Result<()> {
    let bad = |reason| Err(ReportError::invalid(format!("figure \"{name}\""), reason));
    if rows == 0 || cols == 0 {
        return bad(format!("a {rows}×{cols} grid has no cell"));
    }
    if n == 0 {
        return Err(ReportError::empty(name, "it has no panel"));
    }
    if n > rows * cols {
        return bad(format!("{n} panels do not fit a {rows}×{cols} grid"));
    }
    Ok(())
}

/// How errors name panel `i` of the figure `name`: by its title, or by its number.
pub(crate) fn panel_name(name: &str, i: usize, title: &str) -> String {
    if title.is_empty() {
        format!("{name}, panel {}", i + 1)
    } else {
        format!("{name}, panel {title}")
    }
}

/// Converts a plotters error, whatever its backend, into its message.
pub(crate) fn msg(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A text style of the embedded font at `size` pixels, in black.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

/// Pixel size of `text` in `style` as the backend would lay it out.
pub(crate) fn text_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
) -> Result<(u32, u32), String> {
    area.estimate_text_size(text, style).map_err(msg)
}

/// Renders `drawing` as an SVG document.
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

/// Writes `drawing` as an SVG file.
pub(crate) fn write_svg(drawing: &impl Drawing, path: &Path) -> Result<()> {
    let text = svg_string(drawing, path)?;
    create_parent(path)?;
    std::fs::write(path, text).map_err(|e| ReportError::io(path, e))
}

/// Writes `drawing` as a PNG file (the format follows from the `.png` extension).
pub(crate) fn write_png(drawing: &impl Drawing, path: &Path) -> Result<()> {
    let plot_err = |message| ReportError::Plot { path: path.to_owned(), message };
    ensure_font().map_err(plot_err)?;
    create_parent(path)?;
    let root = BitMapBackend::new(path, drawing.size()).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(msg(e)))?;
    drawing.draw(&root).map_err(plot_err)?;
    // The bitmap backend encodes and saves the file on `present`.
    root.present().map_err(|e| plot_err(msg(e)))
}
