//! The error type of the crate: every failure names the file or the piece of data it is about.

use std::path::PathBuf;

/// Everything that can go wrong while writing a table, a figure or a report page: bad data
/// (naming the table, column, figure, panel or series), or a failure writing a file (its path).
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Creating a directory, or creating or writing a file, failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file or directory being written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Serialising a value to JSON failed.
    #[error("JSON error on {}: {source}", path.display())]
    Json {
        /// The JSON file being written.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// A plotting backend (SVG or PNG) failed; only its message is kept.
    #[error("plotting error on {}: {message}", path.display())]
    Plot {
        /// The image file being written.
        path: PathBuf,
        /// The backend's description of the failure.
        message: String,
    },
    /// The data is unusable: unequal column lengths, an empty series, a row of the wrong width,
    /// a duplicate column name, a grid with too many panels, and the like.
    #[error("invalid data in {what}: {reason}")]
    InvalidData {
        /// What the data belongs to, e.g. `table column "G"` or `figure "Fig. 3", series "loose"`.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A figure would have no curve: filtering (non-finite, or non-positive on a log axis)
    /// removed every point.
    #[error("figure \"{figure}\" has nothing to draw: {reason}")]
    EmptyFigure {
        /// The figure (and panel, for grids) that would be empty.
        figure: String,
        /// Why nothing is left to draw.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = ReportError> = std::result::Result<T, E>;

impl ReportError {
    pub(crate) fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidData { what: what.into(), reason: reason.into() }
    }

    pub(crate) fn empty(figure: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::EmptyFigure { figure: figure.into(), reason: reason.into() }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
}
