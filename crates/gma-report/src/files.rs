//! File plumbing shared by the writers: parent directories, figure paths and JSON output.

use std::path::{Path, PathBuf};

use crate::error::{ReportError, Result};

/// Creates the missing parent directories of `path`, for writers pointed at a fresh folder.
pub(crate) fn create_parent(path: &Path) -> Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))
        }
        _ => Ok(()),
    }
}

/// The two files written for one figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureFiles {
    /// The vector image.
    pub svg: PathBuf,
    /// The raster image.
    pub png: PathBuf,
}

impl FigureFiles {
    /// The paths `stem.svg` and `stem.png`; a `stem` that already ends in `.svg` or `.png` has
    /// that extension replaced rather than doubled, while any other dot (`fig_0.5`) is kept.
    pub fn from_stem(stem: impl AsRef<Path>) -> Self {
        let stem = stem.as_ref();
        let ext = stem.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let base = match ext.as_deref() {
            Some("svg" | "png") => stem.with_extension(""),
            _ => stem.to_owned(),
        };
        let with = |ext: &str| {
            let mut name = base.clone().into_os_string();
            name.push(format!(".{ext}"));
            PathBuf::from(name)
        };
        Self { svg: with("svg"), png: with("png") }
    }
}

/// Writes `value` (run parameters and other metadata) as pretty-printed JSON to `path`,
/// creating missing parent directories; [`ReportError::Json`] or [`ReportError::Io`] on failure.
pub fn write_json<T: serde::Serialize + ?Sized>(path: impl AsRef<Path>, value: &T) -> Result<()> {
    let path = path.as_ref();
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|source| ReportError::Json { path: path.to_owned(), source })?;
    text.push('\n');
    create_parent(path)?;
    std::fs::write(path, text).map_err(|e| ReportError::io(path, e))
}
