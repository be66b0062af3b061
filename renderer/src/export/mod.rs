//! Writing a Turbid scene in other renderers' formats, so that the same scene can be rendered by an
//! independent implementation and the two images compared (cross-validation).
//!
//! - [`mitsuba`]: Mitsuba 3's XML scene format (Jakob et al. 2022, <https://mitsuba.readthedocs.io>),
//!   with meshes as binary PLY files ([`ply`]) beside the XML.

pub mod mitsuba;
pub mod ply;

pub use mitsuba::{ExportError, MitsubaExport, MitsubaOptions, export_mitsuba, write_mitsuba};
