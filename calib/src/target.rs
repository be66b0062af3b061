//! Calibration targets and their exact 3D points: turbid-core's [`turbid_core::target`] (shared
//! with the renderer, which draws them), re-exported here.
//!
//! - [`Checkerboard`]: `cols` × `rows` inner corners, detected by [`crate::detect`].
//! - [`CircleGrid`] (symmetric and asymmetric, OpenCV's layouts), detected by [`crate::circles`].
//! - [`CharucoBoard`]: a checkerboard with coded markers of a [`Dictionary`] (Turbid's
//!   [`MARKERS_4X4`], minimum Hamming distance [`MARKER_MIN_HAMMING_DISTANCE`], or one of
//!   OpenCV's predefined ones) so partial views work, detected by [`crate::charuco`].

pub use turbid_core::target::{
    BoardRaster, CharucoBoard, Checkerboard, CircleGrid, CircleLayout, Dictionary, MARKER_MIN_HAMMING_DISTANCE,
    MARKERS_4X4, MarkerPlacement, Target, TargetError, rotate_bits, rotate_code,
};
