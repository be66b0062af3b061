//! turbid-render: a spectral volumetric path tracer for underwater scenes that writes exact
//! ground-truth layers (direct, backscatter, clean image, transmission, range).
//!
//! # Entry points
//! - [`build::load_description`] + [`build::build_scene`]: a TOML scene file → [`scene::Scene`].
//! - [`render::render`]: a scene → a multi-layer frame; [`output::write_frame`] writes it.
//! - [`integrator`]: the estimator, its physics and its references.
//!
//! # Conventions
//! World frame right-handed, z up, metres. Wavelengths in nm over [`spectrum::LAMBDA_MIN`,
//! `LAMBDA_MAX`]. Coefficients in 1/m. Camera conventions are turbid-core's (OpenCV axes, pose
//! `T_world_cam`). Radiance is `f32`; camera geometry `f64`.

#![deny(missing_docs)]

pub mod accel;
mod amphora;
pub mod backscatter_kernel;
pub mod build;
pub mod check;
pub mod cie;
pub mod color_checker;
pub mod dataset;
pub mod description;
mod error;
pub mod export;
mod film;
pub mod illuminant;
pub mod import;
pub mod integrator;
pub mod light;
pub mod material;
pub mod medium;
pub mod mesh;
mod noise;
pub mod output;
pub mod phase;
pub mod phase_equiangular;
pub mod render;
pub mod rgb_spectrum;
pub mod rng;
pub mod sampling;
pub mod scene;
mod seafloor;
pub mod sequence;
pub mod spectrum;
pub mod sun;
mod tables;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod texture;
pub mod water;

pub use error::RenderError;
