//! `RenderError`: why a picture, a replay page or a plot could not be made.

use std::path::PathBuf;

/// Why a picture could not be made. The messages are the ones the CLI prints
/// after its context.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// plotters refused a drawing operation.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// A replay page would pass its size bound at the asked sampling; the
    /// message says what would fit.
    #[error("{0}")]
    PageTooBig(String),
    /// The folder holds no runs that can be read: the folder and why.
    #[error("{}: {message}", dir.display())]
    Runs { dir: PathBuf, message: String },
    /// The columns asked for cannot be plotted so.
    #[error("{0}")]
    Plot(String),
    /// A sweep folder's plan or runs cannot be read.
    #[error(transparent)]
    Folder(#[from] crate::sweep::FolderError),
    /// The runs cannot be grouped, or lack a column asked for.
    #[error(transparent)]
    Summary(#[from] crate::sweep::summary::SummaryError),
}

/// The `Result` of this module's fallible functions.
pub type Result<T> = std::result::Result<T, RenderError>;
