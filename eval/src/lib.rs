//! turbid-eval: the metrics that score Turbid's enhancement and estimation algorithms against
//! exact ground truth, the benchmark runner, its reports and the regression gate.
//!
//! # Entry points
//! - [`runner::run_bench`] with [`runner::BenchOptions`] (a [`runner::Suite`]: `tiny`, `quick`,
//!   `full`): renders or reuses the suite's datasets, runs every enhancement algorithm and
//!   calibration method, scores and times them, writes `results.json` ([`results`]),
//!   `report.md` and `report.html` ([`report`]).
//! - [`regress::compare`] of two runs' [`results::BenchResults::scores`] under
//!   [`regress::Tolerances`]: the regression gate.
//! - [`quality::run_quality`]: the renderer's time to quality (two-seed noise per layer, T(2 %))
//!   for this build and a baseline binary.
//! - [`Metric`]: the registry the harness and the regression gate use: every metric's name
//!   (`"psnr"`, `"ssim"`, `"ciede2000"`, `"uiqm:paper"`, `"uciqe:jou"`, ...), its
//!   [`Direction`] (higher or lower is better) and [`Metric::evaluate`] on [`MetricInputs`].
//! - The metrics themselves, one module each under [`metrics`], as plain functions on
//!   [`turbid_core::Image`] (linear RGB) or on slices; the calibration scores
//!   ([`metrics::calibration`]) take points, parameters and camera models as closures.
//!
//! ```
//! use turbid_core::Image;
//! use turbid_eval::{Direction, Metric, MetricInputs};
//!
//! let truth = Image::from_interleaved_rgb(16, 16, &[0.5; 3 * 256]).unwrap();
//! let output = Image::from_interleaved_rgb(16, 16, &[0.45; 3 * 256]).unwrap();
//! let inputs = MetricInputs { image: Some(&output), reference: Some(&truth), ..Default::default() };
//! let m = Metric::from_name("ssim").unwrap();
//! assert_eq!(m.direction(), Direction::HigherIsBetter);
//! let score = m.evaluate(&inputs).unwrap();
//! assert!(score > 0.99 && score < 1.0);
//! ```
//!
//! # Conventions
//! - Images are `turbid_core::Image` with channels `R`, `G`, `B` in **linear** sRGB
//!   (BT.709 primaries, D65), as Turbid renders them. Each metric states which encoding it
//!   scores: PSNR and SSIM take an [`Encoding`] (the registry uses sRGB-encoded values in
//!   [0, 1], data range 1, as published scores are computed on encoded 8-bit images);
//!   CIEDE2000 goes linear RGB → XYZ → CIELAB (D65) with the constants of
//!   [`turbid_core::color`]; UIQM and UCIQE encode to sRGB first, as their papers and public code
//!   work on 8-bit sRGB images (each variant says whether it quantises to 8 bits).
//! - Arithmetic is `f64` throughout; inputs are the `f32` of the images.
//! - Bad input (mismatched sizes, empty images, NaN, images smaller than a window) returns an
//!   [`EvalError`], never a panic.

#![deny(missing_docs)]

pub mod environment;
pub mod error;
pub mod metrics;
pub mod quality;
pub mod ranking;
pub mod regress;
pub mod report;
pub mod results;
pub mod runner;

pub use error::{EvalError, RunError};
pub use metrics::{CalibrationScore, Direction, Encoding, Metric, MetricInputs, direction_of};
