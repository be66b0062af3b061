//! turbid-enhance: underwater image enhancement algorithms, each returning the enhanced image
//! and the intermediate estimates it makes, so an evaluation harness can score both.
//!
//! # Entry points
//! - Plain functions, one algorithm per module: [`dark_channel`], [`udcp`], [`red_channel`],
//!   [`bianco_lab`], [`white_balance`], [`clahe`], [`fusion`], [`sea_thru`], [`sun_flicker`];
//!   the O(1) filters they use: [`min_filter`], [`box_filter`], [`guided_filter`].
//! - The harness interface: [`Algorithm`] (name, parameters with defaults, `run`), [`Input`],
//!   [`Output`] (the image(s) and the named optional estimates), [`Params`].
//!
//! # Conventions
//! Images are linear RGB [`turbid_core::Image`]s with planes `R`, `G`, `B` (other planes are
//! ignored). Every default parameter is the paper's; each module's doc states it with the paper,
//! and says where a value is ours because the paper fixes none. An algorithm works on the
//! values it is given; [`InputSpace`] maps a linear image to the sRGB-encoded values the
//! published implementations take, and back.
//!
//! # Estimates each algorithm returns ([`Output`] fields besides `images`)
//! | algorithm | estimates |
//! |---|---|
//! | `dcp`, `udcp`, `red-channel` | `transmission` (`T`, refined), `raw_transmission`, `veiling_light` A, `dark_channel` |
//! | `bianco`, `grey-world`, `white-patch`, `shades-of-grey`, `fusion` | `illuminant` (chromaticity) |
//! | `clahe` | none |
//! | `sea-thru` | `backscatter` B̂(z), `veiling_light` B^∞, `illuminant_map` Ê, `attenuation` β_D(z), `transmission` e^(−β_D z) (R, G, B) |
//! | `sun-flicker` | `illumination_fields` (one `F` per frame, multiplicative) |
//!
//! # Tests (tolerances stated in each)
//! - O(1) filters vs their definitions on random images with borders: min filter exactly, box
//!   and guided filters (grey and colour guide) within 1e-6 / 1e-5;
//! - OpenCV reference vectors (`tests/reference_vectors.rs`, made by
//!   `tools/make_reference_vectors.py`): `cv2.erode` exactly, `cv2.ximgproc.guidedFilter`
//!   within 1e-5 in the interior, `cv::CLAHE` exactly;
//! - DCP on I = J·t + A·(1 − t): A within 2%, t RMSE < 0.03, J PSNR > 25 dB, with the exact
//!   and the fast (s = 4) guided filter; the fast refinement within 0.08 (max) and 0.003 (RMS)
//!   of the exact one; the veiling light (histogram and block-maxima forms) equal to He et
//!   al.'s rule evaluated by sorting;
//! - grey world (f32 and 8-bit, the 8-bit form equal to its definition) and Bianco
//!   neutralise a cast; Sea-thru J PSNR > 28 dB with β_D ≠ β_B;
//!   flicker removal ≥ 5× lower temporal std, PSNR > 31 dB against the flicker-free frames.

#![deny(missing_docs)]
// Numeric kernels index several planes in lockstep; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod bianco_lab;
pub mod box_filter;
pub mod clahe;
pub mod dark_channel;
pub mod error;
pub mod fit;
pub mod fusion;
pub mod guided_filter;
pub mod input_space;
pub mod min_filter;
pub mod params;
pub mod pyramid;
pub mod red_channel;
pub mod registry;
pub mod sea_thru;
pub mod sun_flicker;
pub mod synth;
pub mod udcp;
pub mod util;
pub mod white_balance;

pub use error::{EnhanceError, Result};
pub use input_space::InputSpace;
pub use params::{ParamSpec, Params};
pub use registry::{Algorithm, Input, Output};
