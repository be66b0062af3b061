//! The dataset spec (TOML; every key documented in `scenes/datasets/README.md`). Unknown keys
//! are errors; every distribution is checked against the domain of its parameter (a range of
//! 0 m, an elevation beyond 90°, a negative scale) and the base scene is built once, so a bad
//! spec fails before any frame is rendered.
//!
//! A distribution is a number (fixed), `{ uniform = [lo, hi] }`, `{ log_uniform = [lo, hi] }`
//! (lo > 0) or `{ levels = [v1, v2, ...] }`. Lists of levels — numeric `levels`, `[[water.levels]]`,
//! `[[lights.setups]]`, `camera.housings` — are the axes of the design: with `design = "grid"`
//! (default) frame `i` takes the combination `i mod (product of the axis lengths)`, the first
//! axis varying fastest, in the order of [`GRID_AXES`]; with `design = "random"` each frame
//! draws each level uniformly; with `design = "latin"` the range is a Latin square over the
//! other axes (each water and each light setup meets each range once).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::DatasetError;
pub use super::distribution::Distribution;
use super::distribution::Domain;
use crate::build::{build_scene, load_description};
use crate::description::{LightSection, MaterialSpec, SceneDescription, SpectrumSpec};
use crate::phase::PhaseFunction;

/// The index of `camera.range_m` in [`GRID_AXES`] (the Latin design's square).
pub(crate) const RANGE_AXIS: usize = 1;

/// The order in which the axes of a grid design vary (first fastest).
pub const GRID_AXES: [&str; 11] = [
    "water.levels",
    "camera.range_m",
    "lights.setups",
    "camera.housings",
    "camera.azimuth_deg",
    "camera.elevation_deg",
    "camera.fov_deg",
    "water.absorption_scale",
    "water.scattering_scale",
    "water.phase_g",
    "lights.intensity_scale",
];

/// The whole spec file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    /// `[dataset]`: base scene, count, seed, render settings.
    pub dataset: DatasetSection,
    /// `[water]`: water settings and scale factors.
    #[serde(default)]
    pub water: WaterVariation,
    /// `[camera]`: pose ranges or a trajectory, field of view, housings.
    #[serde(default)]
    pub camera: CameraVariation,
    /// `[lights]`: light setups and an intensity scale.
    #[serde(default)]
    pub lights: LightVariation,
    /// `[target]`: a calibration board added to the scene, with per-frame corner truth.
    #[serde(default)]
    pub target: Option<TargetSection>,
    /// `[marine_snow]`: a random field of small particles in front of the camera.
    #[serde(default)]
    pub marine_snow: Option<MarineSnowSection>,
    /// `[color_checker]`: a ColorChecker chart added to the scene, with per-frame patch truth.
    #[serde(default)]
    pub color_checker: Option<super::chart::ColorCheckerSection>,
}

/// How the levels of the design are combined.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// Full factorial: frame `i` takes combination `i mod N`.
    #[default]
    Grid,
    /// Each frame draws each level uniformly.
    Random,
    /// Latin square in the range: the full factorial of every other axis, frame `i` taking
    /// combination `i mod N`, and the range level the sum of the other levels modulo the
    /// number of ranges, so that each water and each light setup meets each range once
    /// (3 waters × 3 setups × 3 ranges in 9 frames).
    Latin,
}

/// `[dataset]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSection {
    /// The base scene file, relative to the spec file.
    pub scene: String,
    /// Number of frames.
    pub count: u32,
    /// The spec seed; frame `i`'s seed is `frame_seed(seed, i)`.
    pub seed: u64,
    /// Image size (overrides the scene's; the field of view is kept).
    #[serde(default)]
    pub resolution: Option<[u32; 2]>,
    /// Samples per pixel (overrides the scene's).
    #[serde(default)]
    pub spp: Option<u32>,
    /// Maximum path vertices (overrides the scene's).
    #[serde(default)]
    pub max_depth: Option<u32>,
    /// Render each frame until its relative noise (I and clean) is at most this, with `spp` as the
    /// cap (overrides the scene's `render.target_noise`); each sidecar records the noise reached.
    #[serde(default)]
    pub target_noise: Option<f32>,
    /// `render.estimator` of every frame (overrides the scene's; `photons` needs frames lit by
    /// point and spot lights and a sun and sky over a flat surface only).
    #[serde(default)]
    pub estimator: Option<crate::description::EstimatorKind>,
    /// `render.photons` of every frame (overrides the scene's).
    #[serde(default)]
    pub photons: Option<u32>,
    /// `render.backscatter_kernel` of every frame (overrides the scene's).
    #[serde(default)]
    pub backscatter_kernel: Option<f32>,
    /// `render.photon_radius` of every frame, metres (overrides the scene's).
    #[serde(default)]
    pub photon_radius: Option<f32>,
    /// `render.photon_radius` of each frame as this fraction of its camera's range (the
    /// distance from the camera to its look-at point), so that the kernel covers the same part
    /// of every image and, with photons spread over the view's footprint, gathers as many.
    #[serde(default)]
    pub photon_radius_per_range: Option<f32>,
    /// How levels combine.
    #[serde(default)]
    pub design: Design,
    /// Frame names are `PREFIX-00000`.
    #[serde(default = "frame_prefix")]
    pub name_prefix: String,
}

fn frame_prefix() -> String {
    "frame".into()
}

/// `[water]`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterVariation {
    /// Named water settings (an axis of the design); none: the base scene's water.
    #[serde(default)]
    pub levels: Vec<WaterLevel>,
    /// Factor on the absorption a(λ) (a distribution).
    #[serde(default)]
    pub absorption_scale: Option<toml::Value>,
    /// Factor on the scattering b(λ) (a distribution).
    #[serde(default)]
    pub scattering_scale: Option<toml::Value>,
    /// Henyey–Greenstein asymmetry g of the particles (a distribution); replaces the phase function.
    #[serde(default)]
    pub phase_g: Option<toml::Value>,
}

/// One `[[water.levels]]`: explicit spectra and/or factors on the base scene's.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterLevel {
    /// Name recorded in the manifest, e.g. `"coastal"`.
    pub name: String,
    /// A named water (`turbid water --list`, e.g. `"jerlov-IB"`) replacing the base scene's
    /// (its surface height is kept); not combined with spectra or scale factors.
    #[serde(default)]
    pub preset: Option<String>,
    /// Height of the sea surface, metres (default: the base scene's); a light setup with a sun
    /// or sky needs one.
    #[serde(default)]
    pub surface_z: Option<f32>,
    /// Absorption a(λ), 1/m (default: the base scene's).
    #[serde(default)]
    pub absorption: Option<SpectrumSpec>,
    /// Scattering b(λ), 1/m (default: the base scene's).
    #[serde(default)]
    pub scattering: Option<SpectrumSpec>,
    /// Factor on the absorption.
    #[serde(default = "unit")]
    pub absorption_scale: f32,
    /// Factor on the scattering.
    #[serde(default = "unit")]
    pub scattering_scale: f32,
    /// Phase function (default: the base scene's).
    #[serde(default)]
    pub phase: Option<PhaseFunction>,
}

fn unit() -> f32 {
    1.0
}

/// `[camera]`. With `range_m` given, the camera orbits `target`: it sits at distance `range_m`
/// from the target, at `azimuth_deg` about the world z axis (0 = on the −y side) and
/// `elevation_deg` above the target's horizontal plane, looking at the target.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraVariation {
    /// The point looked at, metres (default: the base scene's `look_at`).
    #[serde(default)]
    pub target: Option<[f64; 3]>,
    /// Uniform jitter of the target, ± metres per axis.
    #[serde(default)]
    pub target_jitter_m: [f64; 3],
    /// Distance from the camera to the target, metres (a distribution).
    #[serde(default)]
    pub range_m: Option<toml::Value>,
    /// Distance from the camera to the target in attenuation lengths of the frame's water,
    /// c(550 nm)·range (a distribution), instead of `range_m`: the same levels are then equally
    /// visible in clear and turbid water.
    #[serde(default)]
    pub attenuation_lengths: Option<toml::Value>,
    /// Azimuth, degrees (a distribution; default 0).
    #[serde(default)]
    pub azimuth_deg: Option<toml::Value>,
    /// Elevation, degrees (a distribution; default: the base scene's).
    #[serde(default)]
    pub elevation_deg: Option<toml::Value>,
    /// Horizontal field of view, degrees (a distribution).
    #[serde(default)]
    pub fov_deg: Option<toml::Value>,
    /// Housings (an axis of the design), turbid-core's housing tables.
    #[serde(default)]
    pub housings: Vec<turbid_core::camera::Housing>,
    /// A straight trajectory instead of the orbit: frame `i` of `n` at `start + i/(n-1) (end - start)`.
    #[serde(default)]
    pub trajectory: Option<TrajectorySection>,
}

/// `[camera.trajectory]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySection {
    /// First camera position, metres.
    pub start: [f64; 3],
    /// Last camera position, metres.
    pub end: [f64; 3],
    /// Viewing direction (need not be unit).
    pub look_direction: [f64; 3],
    /// World direction that appears up in the image.
    #[serde(default = "y_up")]
    pub up: [f64; 3],
    /// Height (world z, metres) of the plane whose homographies from frame 0 are written as
    /// registration truth (pinhole cameras without housing only).
    #[serde(default)]
    pub registration_plane_z: Option<f64>,
    /// Frames per second: frame `i` is at time `i / fps` s, and the base scene's sea surface
    /// (`[surface]`, at its `time_s` + i/fps) evolves with it; a scene with waves then also gets
    /// each frame's flicker-free truth `NAME_flat.*`. Absent: every frame sees the surface at its
    /// `time_s` (the waves frozen), and no flicker-free truth is written.
    #[serde(default)]
    pub fps: Option<f64>,
}

fn y_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// `[lights]`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightVariation {
    /// Light setups (an axis of the design), each replacing the scene's lights.
    #[serde(default)]
    pub setups: Vec<LightSetup>,
    /// Factor on every light's intensity (a distribution).
    #[serde(default)]
    pub intensity_scale: Option<toml::Value>,
}

/// One `[[lights.setups]]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSetup {
    /// Name recorded in the manifest.
    pub name: String,
    /// The lights, as in a scene file's `[[lights]]` (may be empty with a sun or sky).
    #[serde(default)]
    pub lights: Vec<LightSection>,
    /// The sun, as a scene file's `[sun]` (default: none, whatever the base scene has).
    #[serde(default)]
    pub sun: Option<crate::description::SunSection>,
    /// The sky, as a scene file's `[sky]` (default: none).
    #[serde(default)]
    pub sky: Option<crate::description::SkySection>,
}

/// `[target]`: a square checkerboard of `squares` × `squares` squares of side `square_m`,
/// centred at `center`, in its local plane z = 0 (facing +z), rotated by `rotate_deg`
/// (about x, y, z, in that order, degrees) — the scene-file transform convention.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSection {
    /// Squares per side (even or odd; the board is square).
    pub squares: u32,
    /// Side of a square, metres.
    pub square_m: f64,
    /// Centre of the board, metres.
    #[serde(default)]
    pub center: [f64; 3],
    /// Rotation, degrees.
    #[serde(default)]
    pub rotate_deg: [f64; 3],
    /// Reflectance of the light squares (linear sRGB).
    #[serde(default = "white")]
    pub light: [f32; 3],
    /// Reflectance of the dark squares.
    #[serde(default = "black")]
    pub dark: [f32; 3],
    /// The pattern on the `squares` × `square_m` square (see [`TargetPattern`]).
    #[serde(default)]
    pub pattern: TargetPattern,
    /// Marker side of the `charuco` pattern, metres (default 0.7 `square_m`).
    #[serde(default)]
    pub marker_m: Option<f64>,
    /// Marker dictionary of the `charuco` pattern: `"turbid-4x4"` (the default) or one of
    /// OpenCV's (`"DICT_4X4_50"`, `"DICT_5X5_100"`, `"DICT_6X6_250"`, …; turbid-core's
    /// `target::Dictionary`).
    #[serde(default)]
    pub dictionary: Option<turbid_core::target::Dictionary>,
    /// Circle diameter of the circle patterns, metres (default 0.5 `square_m` symmetric,
    /// 0.35 `square_m` asymmetric).
    #[serde(default)]
    pub circle_diameter_m: Option<f64>,
}

/// The pattern of a `[target]`, on a board of `squares` × `squares` squares of `square_m`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetPattern {
    /// A checkerboard of (squares − 1)² inner corners.
    #[default]
    Checkerboard,
    /// Coded board (turbid-core's ChArUco-like `CharucoBoard`): the squares, markers in the
    /// light ones; (squares − 1)² identified inner corners.
    Charuco,
    /// A symmetric grid of (squares − 1)² dark circles at pitch `square_m`, centred.
    Circles,
    /// An asymmetric grid (OpenCV's layout) of `squares` − 1 circles per row and
    /// 2 `squares` − 3 rows at pitch `square_m` / 2, centred.
    AsymmetricCircles,
}

impl TargetSection {
    /// The pattern as turbid-core's target geometry (board frame: OpenCV's, X right, Y down on
    /// the print); `None` for the plain checkerboard, whose corners are listed by
    /// [`super::truth::board_corners`] directly.
    pub fn target(&self) -> Option<turbid_core::target::Target> {
        use turbid_core::target::{CharucoBoard, CircleGrid, CircleLayout, Target};
        let (n, s) = (self.squares as usize, self.square_m);
        match self.pattern {
            TargetPattern::Checkerboard => None,
            TargetPattern::Charuco => Some(Target::Charuco(CharucoBoard {
                squares_x: n,
                squares_y: n,
                square_m: s,
                marker_m: self.marker_m.unwrap_or(0.7 * s),
                dictionary: self.dictionary.unwrap_or_default(),
            })),
            TargetPattern::Circles => Some(Target::CircleGrid(CircleGrid {
                cols: n.saturating_sub(1),
                rows: n.saturating_sub(1),
                spacing_m: s,
                diameter_m: self.circle_diameter_m.unwrap_or(0.5 * s),
                layout: CircleLayout::Symmetric,
            })),
            TargetPattern::AsymmetricCircles => Some(Target::CircleGrid(CircleGrid {
                cols: n.saturating_sub(1),
                rows: (2 * n).saturating_sub(3),
                spacing_m: 0.5 * s,
                diameter_m: self.circle_diameter_m.unwrap_or(0.35 * s),
                layout: CircleLayout::Asymmetric,
            })),
        }
    }
}

fn white() -> [f32; 3] {
    [0.8; 3]
}
fn black() -> [f32; 3] {
    [0.04; 3]
}

/// `[marine_snow]`: `count` particles uniform in a camera-frame box (x, y within ± `half_width_m`
/// × depth / far, depth in [`near_m`, `far_m`]), each a small sphere of radius drawn from `radius_m`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarineSnowSection {
    /// Number of particles.
    pub count: u32,
    /// Radius, metres (a distribution; e.g. `{ log_uniform = [0.002, 0.01] }`).
    pub radius_m: toml::Value,
    /// Nearest distance in front of the camera, metres.
    #[serde(default = "snow_near")]
    pub near_m: f64,
    /// Farthest distance, metres.
    #[serde(default = "snow_far")]
    pub far_m: f64,
    /// Half-width of the box at `far_m`, metres.
    #[serde(default = "snow_far")]
    pub half_width_m: f64,
    /// Reflectance of the particles (linear sRGB).
    #[serde(default = "snow_albedo")]
    pub albedo: [f32; 3],
}

fn snow_near() -> f64 {
    0.3
}
fn snow_far() -> f64 {
    2.0
}
fn snow_albedo() -> [f32; 3] {
    [0.7; 3]
}

/// The scalar parameters of a spec, parsed and checked.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Parameters {
    /// `camera.range_m`, or `camera.attenuation_lengths` when `range_in_attenuation_lengths`.
    pub range_m: Option<Distribution>,
    /// Whether `range_m` holds attenuation lengths c(550 nm)·range rather than metres.
    pub range_in_attenuation_lengths: bool,
    /// `camera.azimuth_deg`.
    pub azimuth_deg: Option<Distribution>,
    /// `camera.elevation_deg`.
    pub elevation_deg: Option<Distribution>,
    /// `camera.fov_deg`.
    pub fov_deg: Option<Distribution>,
    /// `water.absorption_scale`.
    pub absorption_scale: Option<Distribution>,
    /// `water.scattering_scale`.
    pub scattering_scale: Option<Distribution>,
    /// `water.phase_g`.
    pub phase_g: Option<Distribution>,
    /// `lights.intensity_scale`.
    pub intensity_scale: Option<Distribution>,
    /// `marine_snow.radius_m`.
    pub snow_radius_m: Option<Distribution>,
}

/// A loaded, validated spec: what [`super::frame`] expands into frames.
#[derive(Clone, Debug)]
pub struct DatasetPlan {
    /// The spec file.
    pub spec_path: PathBuf,
    /// Its text, as read.
    pub spec_text: String,
    /// SHA-256 of the text, hex.
    pub spec_sha256: String,
    /// The parsed spec.
    pub spec: DatasetSpec,
    /// The parsed distributions.
    pub parameters: Parameters,
    /// The base scene file (resolved against the spec's folder).
    pub scene_path: PathBuf,
    /// The base scene.
    pub base: SceneDescription,
    /// Lengths of the design's axes, in [`GRID_AXES`] order.
    pub axes: Vec<usize>,
}

impl DatasetPlan {
    /// Reads, parses and validates a spec file; builds frame 0's scene to check the base scene
    /// and its assets.
    pub fn load(path: &Path) -> Result<Self, DatasetError> {
        let text = std::fs::read_to_string(path).map_err(|e| DatasetError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::from_text(&text, path)
    }

    /// Parses and validates spec text; `path` locates the base scene (relative to its folder)
    /// and names the spec in messages.
    pub fn from_text(text: &str, path: &Path) -> Result<Self, DatasetError> {
        let spec: DatasetSpec = toml::from_str(text).map_err(|e| DatasetError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let err = |key: &str, message: String| DatasetError::Value {
            path: path.to_path_buf(),
            key: key.to_string(),
            message,
        };
        if let Some(m) = crate::check::dropped_elements(text, &spec) {
            return Err(err(&m.key, format!("{} elements given, it takes {}", m.given, m.taken)));
        }
        let d = &spec.dataset;
        if d.count == 0 {
            return Err(err("dataset.count", "must be at least 1".into()));
        }
        if d.count > 10_000_000 {
            return Err(err(
                "dataset.count",
                format!("{} frames is more than 10 million", d.count),
            ));
        }
        if d.name_prefix.is_empty()
            || !d
                .name_prefix
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(err(
                "dataset.name_prefix",
                format!("'{}' must be letters, digits, '-' or '_'", d.name_prefix),
            ));
        }
        let parse = |v: &Option<toml::Value>, key: &str, dom: Domain| -> Result<Option<Distribution>, DatasetError> {
            match v {
                None => Ok(None),
                Some(v) => {
                    let dist = Distribution::parse(v, path, key)?;
                    dom.check(&dist, path, key)?;
                    Ok(Some(dist))
                }
            }
        };
        let c = &spec.camera;
        let w = &spec.water;
        let parameters = Parameters {
            range_m: match (&c.range_m, &c.attenuation_lengths) {
                (Some(_), Some(_)) => {
                    return Err(err(
                        "camera.attenuation_lengths",
                        "give range_m or attenuation_lengths, not both".into(),
                    ));
                }
                (None, Some(_)) => parse(
                    &c.attenuation_lengths,
                    "camera.attenuation_lengths",
                    Domain(0.0, 100.0, false, true),
                )?,
                _ => parse(&c.range_m, "camera.range_m", Domain(0.0, 1e4, false, true))?,
            },
            range_in_attenuation_lengths: c.attenuation_lengths.is_some(),
            azimuth_deg: parse(&c.azimuth_deg, "camera.azimuth_deg", Domain(-360.0, 360.0, true, true))?,
            elevation_deg: parse(
                &c.elevation_deg,
                "camera.elevation_deg",
                Domain(-90.0, 90.0, false, false),
            )?,
            fov_deg: parse(&c.fov_deg, "camera.fov_deg", Domain(0.0, 180.0, false, false))?,
            absorption_scale: parse(
                &w.absorption_scale,
                "water.absorption_scale",
                Domain(0.0, 1e3, true, true),
            )?,
            scattering_scale: parse(
                &w.scattering_scale,
                "water.scattering_scale",
                Domain(0.0, 1e3, true, true),
            )?,
            phase_g: parse(
                &w.phase_g,
                "water.phase_g",
                Domain(-crate::check::MAX_HG_G, crate::check::MAX_HG_G, true, true),
            )?,
            intensity_scale: parse(
                &spec.lights.intensity_scale,
                "lights.intensity_scale",
                Domain(0.0, 1e6, true, true),
            )?,
            snow_radius_m: match &spec.marine_snow {
                Some(s) => parse(
                    &Some(s.radius_m.clone()),
                    "marine_snow.radius_m",
                    Domain(crate::check::MIN_SIZE_M, 1.0, true, true),
                )?,
                None => None,
            },
        };
        if c.trajectory.is_some() && (parameters.range_m.is_some() || c.target.is_some()) {
            return Err(err(
                "camera.trajectory",
                "give either a trajectory or an orbit (`range_m`, `target`), not both".into(),
            ));
        }
        if (parameters.azimuth_deg.is_some() || parameters.elevation_deg.is_some()) && parameters.range_m.is_none() {
            return Err(err(
                "camera.range_m",
                "azimuth_deg and elevation_deg need range_m (the orbit's radius)".into(),
            ));
        }
        if c.target_jitter_m.iter().any(|j| !(j.is_finite() && *j >= 0.0)) {
            return Err(err("camera.target_jitter_m", "must be finite and non-negative".into()));
        }
        if let Some(t) = &c.target
            && t.iter().any(|x| !x.is_finite())
        {
            return Err(err("camera.target", "must be finite".into()));
        }
        if let Some(t) = &c.trajectory {
            let len = t.look_direction.iter().map(|x| x * x).sum::<f64>().sqrt();
            if t.start
                .iter()
                .chain(&t.end)
                .chain(&t.look_direction)
                .chain(&t.up)
                .any(|x| !x.is_finite())
            {
                return Err(err("camera.trajectory", "must be finite".into()));
            }
            if len == 0.0 {
                return Err(err("camera.trajectory.look_direction", "must not be zero".into()));
            }
            if let Some(fps) = t.fps
                && !(fps > 0.0 && fps <= 10_000.0)
            {
                return Err(err(
                    "camera.trajectory.fps",
                    format!("{fps} must lie in (0, 10000] frames per second"),
                ));
            }
        }
        for (i, l) in w.levels.iter().enumerate() {
            if let Some(name) = &l.preset {
                if crate::water::presets::by_name(name).is_none() {
                    return Err(err(
                        &format!("water.levels[{i}].preset"),
                        format!(
                            "unknown water {name:?}; known: {}",
                            crate::water::presets::names().join(", ")
                        ),
                    ));
                }
                if l.absorption.is_some()
                    || l.scattering.is_some()
                    || l.absorption_scale != 1.0
                    || l.scattering_scale != 1.0
                {
                    return Err(err(
                        &format!("water.levels[{i}].preset"),
                        "a preset level takes no absorption, scattering or scale factors".into(),
                    ));
                }
            }
            for (k, s) in [
                ("absorption_scale", l.absorption_scale),
                ("scattering_scale", l.scattering_scale),
            ] {
                if !crate::check::Interval::closed(0.0, 1e3).contains(s as f64) {
                    return Err(err(
                        &format!("water.levels[{i}].{k}"),
                        format!("{s} must be finite and lie in [0, 1000]"),
                    ));
                }
            }
            // The level's own values are checked here, so that a bad one is reported under its
            // key rather than under the base scene's `water.absorption`.
            for (k, spectrum, scale) in [
                ("absorption", &l.absorption, l.absorption_scale),
                ("scattering", &l.scattering, l.scattering_scale),
            ] {
                let key = format!("water.levels[{i}].{k}");
                let values: Vec<f32> = match spectrum {
                    None => continue,
                    Some(crate::description::SpectrumSpec::Constant(v)) => vec![*v],
                    Some(crate::description::SpectrumSpec::Table { wavelengths, values }) => {
                        crate::spectrum::PiecewiseLinear::new(wavelengths.clone(), values.clone())
                            .map_err(|e| err(&key, e.to_string()))?;
                        values.clone()
                    }
                };
                crate::check::Interval::closed(0.0, 1e3)
                    .check_all(values.iter().map(|&v| v as f64 * scale as f64))
                    .map_err(|e| err(&key, format!("coefficient (times the level's scale) in 1/m: {e}")))?;
            }
            if let Some(p) = &l.phase {
                p.validate()
                    .map_err(|e| err(&format!("water.levels[{i}].phase"), e.to_string()))?;
            }
        }
        for (i, s) in spec.lights.setups.iter().enumerate() {
            if s.lights.is_empty() && s.sun.is_none() && s.sky.is_none() {
                return Err(err(
                    &format!("lights.setups[{i}].lights"),
                    "is empty (and no sun or sky)".into(),
                ));
            }
        }
        for (i, l) in spec.water.levels.iter().enumerate() {
            if let Some(z) = l.surface_z
                && !z.is_finite()
            {
                return Err(err(
                    &format!("water.levels[{i}].surface_z"),
                    format!("{z} must be finite"),
                ));
            }
        }
        if let Some(t) = &spec.target {
            if !(2..=64).contains(&t.squares) {
                return Err(err("target.squares", format!("{} must be between 2 and 64", t.squares)));
            }
            if !(t.square_m > 0.0 && t.square_m < 10.0) {
                return Err(err(
                    "target.square_m",
                    format!("{} must lie in (0, 10) metres", t.square_m),
                ));
            }
            if t.center.iter().chain(&t.rotate_deg).any(|x| !x.is_finite()) {
                return Err(err("target", "center and rotate_deg must be finite".into()));
            }
            if t.dictionary.is_some() && t.pattern != TargetPattern::Charuco {
                return Err(err("target.dictionary", "only the charuco pattern has markers".into()));
            }
            if let Some(target) = t.target() {
                target.validate().map_err(|e| err("target.pattern", e.to_string()))?;
            }
        }
        if let Some(c) = &spec.color_checker {
            c.validate().map_err(|(key, message)| err(&key, message))?;
        }
        if let Some(s) = &spec.marine_snow {
            if s.count > 5000 {
                return Err(err(
                    "marine_snow.count",
                    format!("{} particles is more than 5000", s.count),
                ));
            }
            if !(s.near_m > 0.0 && s.far_m > s.near_m && s.far_m.is_finite() && s.half_width_m > 0.0) {
                return Err(err(
                    "marine_snow",
                    "needs 0 < near_m < far_m and half_width_m > 0".into(),
                ));
            }
        }

        // The base scene: it must exist and parse; frame 0 must build (assets included).
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let scene_path = base_dir.join(&d.scene);
        if !scene_path.is_file() {
            return Err(err(
                "dataset.scene",
                format!("the base scene {} does not exist", scene_path.display()),
            ));
        }
        let base = load_description(&scene_path)?;
        // Scale factors multiply tabulated spectra: a base scene whose water is a preset or a list
        // of constituents has none to scale.
        let scales = parameters.absorption_scale.is_some()
            || parameters.scattering_scale.is_some()
            || w.levels
                .iter()
                .any(|l| l.absorption_scale != 1.0 || l.scattering_scale != 1.0);
        if scales && (base.water.absorption.is_none() || base.water.scattering.is_none()) {
            let explicit = w
                .levels
                .iter()
                .all(|l| l.absorption.is_some() && l.scattering.is_some());
            if !explicit || parameters.absorption_scale.is_some() || parameters.scattering_scale.is_some() {
                return Err(DatasetError::Value {
                    path: path.to_path_buf(),
                    key: "water".into(),
                    message:
                        "scale factors need explicit `absorption` and `scattering` spectra (the base scene's water \
                              is a preset or constituents)"
                            .into(),
                });
            }
        }
        let axes = vec![
            w.levels.len().max(1),
            parameters.range_m.as_ref().map_or(1, Distribution::level_count),
            spec.lights.setups.len().max(1),
            c.housings.len().max(1),
            parameters.azimuth_deg.as_ref().map_or(1, Distribution::level_count),
            parameters.elevation_deg.as_ref().map_or(1, Distribution::level_count),
            parameters.fov_deg.as_ref().map_or(1, Distribution::level_count),
            parameters
                .absorption_scale
                .as_ref()
                .map_or(1, Distribution::level_count),
            parameters
                .scattering_scale
                .as_ref()
                .map_or(1, Distribution::level_count),
            parameters.phase_g.as_ref().map_or(1, Distribution::level_count),
            parameters.intensity_scale.as_ref().map_or(1, Distribution::level_count),
        ];
        let plan = Self {
            spec_path: path.to_path_buf(),
            spec_sha256: super::manifest::sha256_hex(text.as_bytes()),
            spec_text: text.to_string(),
            spec,
            parameters,
            scene_path,
            base,
            axes,
        };
        if let Some(k) = plan.spec.dataset.photon_radius_per_range {
            if plan.spec.dataset.photon_radius.is_some() {
                return Err(err(
                    "dataset.photon_radius_per_range",
                    "give photon_radius or photon_radius_per_range, not both".into(),
                ));
            }
            if !(k > 0.0 && k <= 1.0) {
                return Err(err(
                    "dataset.photon_radius_per_range",
                    format!("{k} must lie in (0, 1]"),
                ));
            }
        }
        if plan.spec.dataset.design == Design::Latin && plan.axes[RANGE_AXIS] < 2 {
            return Err(err(
                "dataset.design",
                "\"latin\" needs levels of camera.range_m or camera.attenuation_lengths (at least 2)".into(),
            ));
        }
        // Frame 0 and the frames at the extremes of the design must build.
        let n = plan.spec.dataset.count as u64;
        let design = plan.combinations();
        let mut probes = vec![0, n - 1];
        if design > 1 {
            probes.push((design - 1).min(n - 1));
        }
        probes.dedup();
        if plan.parameters.range_in_attenuation_lengths {
            // Every water level (the fastest axis of a grid) must have an attenuation length.
            for i in 0..(plan.axes[0] as u64).min(n) {
                let frame = plan.frame(i);
                let c = crate::build::water_attenuation(&frame.description, &plan.scene_path, 550.0);
                if !c.as_ref().is_ok_and(|c| c.is_finite() && *c > 0.0) {
                    return Err(err(
                        "camera.attenuation_lengths",
                        format!(
                            "frame {i}'s water has c(550 nm) = {}: no attenuation length to scale the range by",
                            c.map_or_else(|e| e.to_string(), |c| c.to_string())
                        ),
                    ));
                }
            }
        }
        for i in probes {
            let frame = plan.frame(i);
            build_scene(&frame.description, &plan.scene_path).map_err(|source| DatasetError::Frame {
                path: path.to_path_buf(),
                index: i,
                source: Box::new(source),
            })?;
        }
        Ok(plan)
    }

    /// The number of level combinations the design enumerates before it repeats.
    pub fn combinations(&self) -> u64 {
        let all: u64 = self.axes.iter().map(|&a| a as u64).product();
        match self.spec.dataset.design {
            Design::Latin => all / self.axes[RANGE_AXIS] as u64,
            Design::Grid | Design::Random => all,
        }
    }

    /// The number of frames.
    pub fn count(&self) -> u64 {
        self.spec.dataset.count as u64
    }

    /// The name of frame `index`, e.g. `frame-00007`.
    pub fn frame_name(&self, index: u64) -> String {
        format!("{}-{index:05}", self.spec.dataset.name_prefix)
    }

    /// The board's material (a checkerboard over the rectangle's uv square).
    pub(crate) fn target_material(t: &TargetSection) -> MaterialSpec {
        if let Some(target) = t.target() {
            let side = t.squares as f64 * t.square_m;
            return MaterialSpec::Target {
                target,
                size_m: [side, side],
                texels_per_metre: 64.0 / t.square_m,
                dark: t.dark,
                light: t.light,
            };
        }
        MaterialSpec::Checkerboard {
            a: t.dark,
            b: t.light,
            squares: t.squares as f32,
        }
    }
}
