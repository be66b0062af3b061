//! The error type of turbid-eval.

/// What can go wrong when scoring: inputs that do not fit together or cannot be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// Two inputs that must have the same shape do not.
    #[error("size mismatch: {0}")]
    SizeMismatch(String),
    /// An input holds no samples (or a mask selects none).
    #[error("empty input: {0}")]
    Empty(String),
    /// An input holds NaN or an infinity where a finite value is needed.
    #[error("non-finite value: {0}")]
    NonFinite(String),
    /// An image lacks a channel the metric needs.
    #[error("missing channel: {0}")]
    MissingChannel(String),
    /// A metric of the registry was evaluated without one of the inputs it needs.
    #[error("metric '{metric}' needs the input '{input}'")]
    MissingInput {
        /// The metric's registry name.
        metric: String,
        /// The missing field of [`crate::MetricInputs`].
        input: &'static str,
    },
    /// The image is smaller than the metric's window or block.
    #[error("image too small: {0}")]
    TooSmall(String),
    /// A parameter is out of its domain (data range ≤ 0, a zero vector, a patch outside the image, ...).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
}

/// What can go wrong in a benchmark run, its report or the regression gate.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: std::path::PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// An image could not be read or written.
    #[error("{}: {source}", path.display())]
    Image {
        /// The image file.
        path: std::path::PathBuf,
        /// turbid-core's error.
        source: turbid_core::CoreError,
    },
    /// A dataset could not be rendered or read.
    #[error("dataset: {0}")]
    Dataset(String),
    /// An option of the run is wrong (an unknown algorithm, a bad suite name, ...).
    #[error("{0}")]
    Invalid(String),
    /// A results or tolerance file is malformed.
    #[error("{0}")]
    Format(String),
    /// A plot could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
}

impl RunError {
    /// An [`RunError::Io`] error of `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An [`RunError::Image`] error of `path`.
    pub fn image(path: &std::path::Path, source: turbid_core::CoreError) -> Self {
        Self::Image {
            path: path.to_path_buf(),
            source,
        }
    }
}
