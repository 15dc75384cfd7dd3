//! File plumbing shared by the writers: parent directories, figure paths and JSON output.

use std::path::{Path, PathBuf};

use crate::error::{ReportError, Result};

/// Creates the parent directory of `path` if it is missing, so that writers can be pointed at
/// a fresh output folder.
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
        let has_image_ext = stem
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("svg") || e.eq_ignore_ascii_case("png"));
        let base = if has_image_ext { stem.with_extension("") } else { stem.to_owned() };
        let with = |ext: &str| {
            let mut s = base.clone().into_os_string();
            s.push(".");
            s.push(ext);
            PathBuf::from(s)
        };
        Self { svg: with("svg"), png: with("png") }
    }
}

/// Writes `value` as pretty-printed JSON to `path`, creating missing parent directories (for
/// run parameters and other metadata stored next to the tables).
///
/// # Errors
/// [`ReportError::Json`] or [`ReportError::Io`], naming `path`.
pub fn write_json<T: serde::Serialize + ?Sized>(path: impl AsRef<Path>, value: &T) -> Result<()> {
    let path = path.as_ref();
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|source| ReportError::Json { path: path.to_owned(), source })?;
    text.push('\n');
    create_parent(path)?;
    std::fs::write(path, text).map_err(|e| ReportError::io(path, e))
}
