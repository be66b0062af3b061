//! The error type of turbid-render.

use std::path::PathBuf;

/// What can go wrong building or rendering a scene.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The scene file is not valid TOML or does not match the scene format.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line, column and key).
        message: String,
    },
    /// A value is impossible.
    #[error("{path}: {key}: {message}")]
    Value {
        /// The scene file.
        path: PathBuf,
        /// The key, e.g. `water.absorption` or `lights[1].intensity`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// An asset (mesh, texture) is missing or unreadable.
    #[error("{path}: {key}: asset {asset}: {message}")]
    Asset {
        /// The scene file.
        path: PathBuf,
        /// The key that names the asset.
        key: String,
        /// The asset's path.
        asset: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Writing the output failed.
    #[error(transparent)]
    Output(#[from] turbid_core::CoreError),
    /// The camera's sensor curves cannot make a spectral response.
    #[error("the camera's sensor: {0}")]
    Sensor(#[source] turbid_core::CoreError),
    /// An option of a render is impossible (a sequence's frame count or rate, ...).
    #[error("{option}: {message}")]
    Option {
        /// The option, as the command line names it (e.g. `--fps`).
        option: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The thread pool could not be built.
    #[error("could not start the render threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
}
