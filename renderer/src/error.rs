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
    /// A value is out of its range or a part of the scene is inconsistent; `source` says which.
    #[error("{path}: {key}: {source}")]
    Invalid {
        /// The scene file.
        path: PathBuf,
        /// The key, e.g. `objects[0].shape.size` or `lights[1]`.
        key: String,
        /// What is wrong (boxed: the variants carry values and keep `RenderError` small).
        source: Box<InvalidValue>,
    },
    /// A mesh or texture file could not be imported.
    #[error("{path}: {key}: asset {asset}: {source}")]
    Import {
        /// The scene file.
        path: PathBuf,
        /// The key that names the asset.
        key: String,
        /// The asset's path.
        asset: PathBuf,
        /// What is wrong.
        source: Box<crate::import::ImportError>,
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

impl RenderError {
    /// The scene key the error is about, if it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Value { key, .. }
            | Self::Asset { key, .. }
            | Self::Invalid { key, .. }
            | Self::Import { key, .. } => Some(key),
            _ => None,
        }
    }
}

/// The typed reasons behind [`RenderError::Invalid`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InvalidValue {
    /// A number out of its range (or not finite).
    #[error(transparent)]
    Range(#[from] crate::check::OutOfRange),
    /// A phase function's parameters.
    #[error(transparent)]
    Phase(#[from] crate::phase::PhaseError),
    /// A light's parameters.
    #[error(transparent)]
    Light(#[from] crate::light::LightError),
    /// The water's coefficients or surface.
    #[error(transparent)]
    Medium(#[from] crate::medium::MediumError),
    /// A tabulated spectrum.
    #[error(transparent)]
    Spectrum(#[from] crate::spectrum::SpectrumError),
    /// A generated or transformed mesh.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
}
