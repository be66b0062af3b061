//! The scene file: TOML, deserialised with serde. Every key, its unit and its default is
//! documented in `scenes/README.md`; unknown keys are errors. Angles are in degrees here (and
//! only here); positions in metres, world frame z up.

use serde::{Deserialize, Serialize};

use crate::phase::PhaseFunction;

/// A whole scene file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDescription {
    /// Image size, sampling and integrator settings.
    #[serde(default)]
    pub render: RenderSection,
    /// The camera.
    pub camera: CameraSection,
    /// The water.
    #[serde(deserialize_with = "deserialize_water")]
    pub water: WaterSection,
    /// Point, spot and directional lights.
    #[serde(default)]
    pub lights: Vec<LightSection>,
    /// Geometry.
    #[serde(default)]
    pub objects: Vec<ObjectSection>,
    /// The sun above the water (needs `water.surface_z`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun: Option<SunSection>,
    /// The sky above the water (needs `water.surface_z`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sky: Option<SkySection>,
    /// The sea surface (flat or waves) under the sun and sky.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceSection>,
    /// Resolution and effort of the sun's caustic field under waves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub caustics: Option<CausticsSection>,
}

/// `[sun]`: the sun above the water (see [`crate::sun::solar`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunSection {
    /// Elevation above the horizon, degrees, in (0, 90].
    pub elevation_deg: f32,
    /// Azimuth, degrees clockwise from +y (north) toward +x (east).
    #[serde(default)]
    pub azimuth_deg: f32,
    /// Irradiance on a plane facing the sun, above the surface, W/m².
    #[serde(default = "sun_irradiance")]
    pub irradiance_w_m2: f32,
    /// Angular diameter of the disc, degrees.
    #[serde(default = "sun_diameter")]
    pub angular_diameter_deg: f32,
}

fn sun_irradiance() -> f32 {
    900.1
}
fn sun_diameter() -> f32 {
    crate::sun::solar::SUN_ANGULAR_DIAMETER_DEG
}

/// The angular distribution of the sky.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyModel {
    /// The same radiance in every direction.
    #[default]
    Uniform,
    /// Preetham et al. (1999) clear sky of a turbidity (see [`crate::sun::sky`]).
    Preetham,
}

/// `[sky]`: the sky (see [`crate::sun::sky`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkySection {
    /// `"uniform"` or `"preetham"`.
    #[serde(default)]
    pub model: SkyModel,
    /// Diffuse irradiance on a horizontal plane above the water, W/m² (uniform: radiance = E/π).
    /// Required for a uniform sky; a Preetham sky without it uses the paper's zenith luminance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irradiance_w_m2: Option<f32>,
    /// Preetham turbidity T, in [1.7, 10].
    #[serde(default = "sky_turbidity")]
    pub turbidity: f32,
}

fn sky_turbidity() -> f32 {
    3.0
}

/// The kind of sea surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WavesKind {
    /// A flat surface.
    #[default]
    Flat,
    /// Linear waves with a Phillips spectrum (see [`crate::sun::waves`]).
    Phillips,
    /// Linear waves with a fetch-limited JONSWAP spectrum (see [`crate::sun::waves`]).
    Jonswap,
}

/// `[surface]`: the sea surface (its mean level is `water.surface_z`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceSection {
    /// `"flat"`, `"phillips"` or `"jonswap"`.
    pub waves: WavesKind,
    /// Wind speed, m/s, in (0, 30].
    pub wind_m_s: f32,
    /// Direction the wind blows toward, degrees clockwise from +y.
    pub wind_direction_deg: f32,
    /// Side of the periodic wave tile, metres.
    pub tile_m: f32,
    /// Seed of the wave amplitudes and phases.
    pub wave_seed: u64,
    /// Largest wave-vector length in lattice units (the shortest wave is tile_m / max_wave_index);
    /// default: the capillary–gravity transition, 363 rad/m.
    pub max_wave_index: Option<u32>,
    /// JONSWAP fetch, km.
    pub fetch_km: f32,
    /// JONSWAP peak enhancement factor γ.
    pub jonswap_gamma: f32,
    /// Time of the surface, seconds (a sequence adds frame / fps).
    pub time_s: f32,
    /// The water's refractive index at the surface (sea water at 15 °C, 35 PSU by default).
    pub water_index: turbid_core::refractive_index::RefractiveIndex,
}

impl Default for SurfaceSection {
    fn default() -> Self {
        Self {
            waves: WavesKind::Flat,
            wind_m_s: 5.0,
            wind_direction_deg: 0.0,
            tile_m: 2.0,
            wave_seed: 0,
            max_wave_index: None,
            fetch_km: 10.0,
            jonswap_gamma: crate::sun::waves::JONSWAP_GAMMA,
            time_s: 0.0,
            water_index: turbid_core::refractive_index::RefractiveIndex::SEA_WATER,
        }
    }
}

/// `[caustics]`: the caustic field under waves (see [`crate::sun::caustics`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CausticsSection {
    /// Cells per side of the wave tile.
    pub cells: u32,
    /// Horizontal levels between the lowest trough and the bottom.
    pub levels: u32,
    /// Photons per cell (effort).
    pub photons_per_cell: u32,
    /// Depth below the mean surface the field reaches, metres (default: the lowest geometry).
    pub depth_m: Option<f32>,
}

impl Default for CausticsSection {
    fn default() -> Self {
        Self {
            cells: 256,
            levels: 24,
            photons_per_cell: 16,
            depth_m: None,
        }
    }
}

/// `[render]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSection {
    /// Image width and height in pixels.
    pub resolution: [u32; 2],
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of the random numbers.
    pub seed: u64,
    /// Maximum scattering vertices per path.
    pub max_depth: u32,
    /// Vertices before Russian roulette. The default, 8, is the default `max_depth`: no roulette
    /// unless a scene asks for deeper paths. Measured with the roulette of
    /// [`crate::integrator`] at 32 spp against 512-spp renders without it (128 × 96), roulette
    /// from vertex 4 lost efficiency (RMSE² × time) on four of five scenes: `spot-seafloor.toml`
    /// 2.2× (max_depth 6) and 2.1× (max_depth 8), its coastal preset 1.5×, `sun-seafloor.toml`
    /// 1.16×; it won 1.2× in the harbour preset. Lamp-lit water's deep vertices near a lamp
    /// contribute far more than their throughput says, so roulette on the throughput costs more
    /// variance than time it saves on paths of a few vertices.
    pub rr_depth: u32,
    /// Equiangular sampling toward point and spot lights.
    pub equiangular: bool,
    /// Multiplier applied to the radiance before the 8-bit PNG is encoded.
    pub exposure: f32,
    /// Choose the exposure per image instead: the 99th percentile of the per-pixel larger
    /// luminance of I and of the clean image J maps to this value (in (0, 1]), so that neither
    /// clips; the sidecar's `png_exposure` records the exposure used.
    pub auto_exposure: Option<f32>,
    /// Render until the relative noise of I and of the clean layer (estimated from the two
    /// halves of the samples) is at most this; `spp` is then the cap. Absent: exactly `spp`.
    pub target_noise: Option<f32>,
    /// How light that scattered more than once is estimated: `"paths"` (path tracing, unbiased,
    /// the default) or `"photons"` (photon maps of the lamps' light, biased by the blur of
    /// `photon_radius`; for scenes lit by point and spot lights; [`crate::integrator::photon`]).
    pub estimator: EstimatorKind,
    /// With `estimator = "photons"`: photons traced per batch of 8 samples per pixel.
    pub photons: u32,
    /// With `estimator = "photons"`: the kernel radius, metres.
    pub photon_radius: f32,
    /// With `estimator = "photons"`: take B's multiply scattered light from water photons too
    /// (by default only J's comes from photons and B's from paths).
    pub photon_backscatter: bool,
    /// Estimate B by the ray-space kernel of [`crate::backscatter_kernel`] with this radius in
    /// pixels (up to 1024 spp; beyond, it shrinks as spp^(−1/6)); absent: each pixel's own
    /// path-traced B.
    pub backscatter_kernel: Option<f32>,
}

/// `render.estimator`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// Path tracing.
    #[default]
    Paths,
    /// Photon maps of the lamps' light.
    Photons,
}

/// Default `render.photons`.
pub const DEFAULT_PHOTONS: u32 = 400_000;
/// Default `render.photon_radius`, metres.
pub const DEFAULT_PHOTON_RADIUS: f32 = 0.1;

impl RenderSection {
    /// The estimator these settings ask for.
    pub fn estimator(&self) -> crate::integrator::Estimator {
        match self.estimator {
            EstimatorKind::Paths => crate::integrator::Estimator::Paths,
            EstimatorKind::Photons => crate::integrator::Estimator::Photons {
                photons: self.photons,
                radius: self.photon_radius,
                backscatter: self.photon_backscatter,
            },
        }
    }
}

impl Default for RenderSection {
    fn default() -> Self {
        let integrator = crate::integrator::IntegratorSettings::default();
        Self {
            resolution: [320, 240],
            spp: 64,
            seed: 0,
            max_depth: integrator.max_depth,
            rr_depth: integrator.rr_depth,
            equiangular: integrator.equiangular,
            exposure: 1.0,
            auto_exposure: None,
            target_noise: None,
            estimator: EstimatorKind::Paths,
            photons: DEFAULT_PHOTONS,
            photon_radius: DEFAULT_PHOTON_RADIUS,
            photon_backscatter: false,
            backscatter_kernel: None,
        }
    }
}

/// `[camera]`: pose, intrinsics, lens, housing, shutter, motion and sensor. The lens, housing,
/// shutter and sensor tables are turbid-core's types (documented there and in scenes/README.md).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// Centre of projection at the frame start, metres.
    pub position: [f32; 3],
    /// A point on the optical axis.
    pub look_at: [f32; 3],
    /// World direction that appears up in the image.
    #[serde(default = "z_up")]
    pub up: [f32; 3],
    /// Horizontal field of view, degrees (ignored when `intrinsics` is given).
    #[serde(default)]
    pub fov_deg: Option<f32>,
    /// Explicit intrinsics in pixels (Turbid's convention: the image's top-left corner is (0, 0)).
    #[serde(default)]
    pub intrinsics: Option<turbid_core::camera::Intrinsics>,
    /// The lens model (default pinhole).
    #[serde(default = "pinhole")]
    pub lens: turbid_core::camera::Lens,
    /// The housing (default none: the lens is in the water).
    #[serde(default = "no_housing")]
    pub housing: turbid_core::camera::Housing,
    /// Exposure and rolling-shutter timing.
    #[serde(default)]
    pub shutter: turbid_core::camera::Shutter,
    /// Constant motion of the camera during the exposure.
    #[serde(default)]
    pub motion: Option<MotionSection>,
    /// The sensor that turns radiance into the stored image (default: none, the PNG is the
    /// noise-free radiance times `render.exposure`, sRGB-encoded).
    #[serde(default)]
    pub sensor: Option<turbid_core::sensor::Sensor>,
}

fn pinhole() -> turbid_core::camera::Lens {
    turbid_core::camera::Lens::Pinhole
}
fn no_housing() -> turbid_core::camera::Housing {
    turbid_core::camera::Housing::None
}

/// `[camera.motion]`: either constant linear and angular velocity (world frame) from the pose at
/// t = 0 (the frame start), or timed look-at keyframes interpolated in SE(3) (slerp + lerp).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSection {
    /// Velocity of the camera centre, m/s.
    #[serde(default)]
    pub linear_velocity_m_s: [f64; 3],
    /// Angular velocity (axis × rate, right-handed), degrees per second.
    #[serde(default)]
    pub angular_velocity_deg_s: [f64; 3],
    /// Keyframes, strictly increasing in time (instead of the velocities).
    #[serde(default)]
    pub keyframes: Vec<LookAtKeyframe>,
}

/// A camera pose at a time, given as position, target and up.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LookAtKeyframe {
    /// Time after the frame start, seconds.
    pub time_s: f64,
    /// Centre of projection, metres.
    pub position: [f64; 3],
    /// A point on the optical axis.
    pub look_at: [f64; 3],
    /// World direction shown up in the image.
    #[serde(default = "z_up64")]
    pub up: [f64; 3],
}

fn z_up64() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

fn z_up() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

/// A spectrum given in a scene file: a number (the same at every wavelength) or a table.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SpectrumSpec {
    /// A constant.
    Constant(f32),
    /// A table of (wavelength nm, value) points, linearly interpolated.
    Table {
        /// Wavelengths, nm, increasing.
        wavelengths: Vec<f32>,
        /// Values.
        values: Vec<f32>,
    },
}

/// `[water]`: the homogeneous medium filling the scene below the surface. Three forms (see
/// scenes/README.md): a preset (`water = "jerlov-3C"` or `preset = "..."`), explicit spectra
/// (`absorption` + `scattering`), or constituents (`chlorophyll_mg_m3`, ...). Which keys may be
/// combined is checked by [`crate::build`]. Written as a string, the whole section is a preset name.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterSection {
    /// A named water ([`crate::water::presets::names`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Absorption coefficient a(λ), 1/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub absorption: Option<SpectrumSpec>,
    /// Scattering coefficient b(λ), 1/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scattering: Option<SpectrumSpec>,
    /// Chlorophyll-a, mg/m³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chlorophyll_mg_m3: Option<f32>,
    /// CDOM absorption at 440 nm, 1/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cdom_440_per_m: Option<f32>,
    /// CDOM spectral slope, 1/nm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cdom_slope_per_nm: Option<f32>,
    /// Non-algal particle absorption at 440 nm, 1/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nap_440_per_m: Option<f32>,
    /// NAP spectral slope, 1/nm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nap_slope_per_nm: Option<f32>,
    /// Particle scattering at 550 nm, 1/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles_b550_per_m: Option<f32>,
    /// Particle scattering exponent n of (550/λ)^n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles_exponent: Option<f32>,
    /// Salinity, PSU (scales molecular scattering).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub salinity_psu: Option<f32>,
    /// The particles' phase function (constituent form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particle_phase: Option<crate::phase::ParticlePhase>,
    /// Phase function (explicit-spectra form; with a preset it replaces the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<PhaseFunction>,
    /// Height of the water surface (world z, metres); absent: the water is unbounded.
    #[serde(default)]
    pub surface_z: Option<f32>,
}

/// `water = "name"` or a `[water]` table.
pub(crate) fn deserialize_water<'de, D: serde::Deserializer<'de>>(d: D) -> Result<WaterSection, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = WaterSection;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a preset name such as \"jerlov-3C\" or a [water] table")
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<WaterSection, E> {
            Ok(WaterSection {
                preset: Some(v.to_string()),
                ..Default::default()
            })
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<WaterSection, A::Error> {
            WaterSection::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(V)
}

/// The default phase function of the explicit-spectra form.
pub fn default_phase() -> PhaseFunction {
    PhaseFunction::HenyeyGreenstein { g: 0.9 }
}

/// Which frame a light's position and direction are given in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LightFrame {
    /// World coordinates.
    #[default]
    World,
    /// The camera frame (x right, y down, z forward): the light is mounted on the camera rig.
    Camera,
}

/// `[[lights]]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LightSection {
    /// An isotropic point light.
    Point {
        /// Position, metres.
        position: [f32; 3],
        /// Intensity, W/sr.
        intensity: f32,
        /// Emission spectrum (see [`EmissionSpectrum`]).
        #[serde(default = "d65")]
        spectrum: EmissionSpectrum,
        /// Frame of `position`.
        #[serde(default)]
        frame: LightFrame,
    },
    /// A spot light.
    Spot {
        /// Position, metres.
        position: [f32; 3],
        /// Beam axis (need not be unit).
        direction: [f32; 3],
        /// Intensity on the axis, W/sr.
        intensity: f32,
        /// Half-angle of full intensity, degrees.
        inner_angle_deg: f32,
        /// Half-angle beyond which there is no light, degrees.
        outer_angle_deg: f32,
        /// Emission spectrum.
        #[serde(default = "d65")]
        spectrum: EmissionSpectrum,
        /// Frame of `position` and `direction`.
        #[serde(default)]
        frame: LightFrame,
    },
    /// Light from one direction entering through the water surface.
    Directional {
        /// Direction the light travels (need not be unit).
        direction: [f32; 3],
        /// Irradiance normal to the beam just below the surface, W/m².
        irradiance: f32,
        /// Emission spectrum.
        #[serde(default = "d65")]
        spectrum: EmissionSpectrum,
    },
}

fn target_dark() -> [f32; 3] {
    [0.04; 3]
}
fn target_light() -> [f32; 3] {
    [0.8; 3]
}

fn d65() -> EmissionSpectrum {
    EmissionSpectrum::Named("d65".into())
}

/// The emission spectrum of a light or an emitting surface: a name or a measured table, used
/// normalised (see [`crate::illuminant`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EmissionSpectrum {
    /// `d65`, `halogen`, `blackbody-<K>`, a CIE LED illuminant (`led-b1` …) or `flat` (equal
    /// energy).
    Named(String),
    /// A measured spectrum: relative power at wavelengths in nm (strictly increasing), linearly
    /// interpolated and held constant beyond the ends.
    Table {
        /// Wavelengths, nm.
        wavelengths: Vec<f32>,
        /// Relative power, non-negative.
        values: Vec<f32>,
    },
}

/// A surface's material.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MaterialSpec {
    /// Lambertian.
    Diffuse {
        /// Reflectance as linear sRGB in [0, 1] (used unless `texture` is given).
        #[serde(default)]
        albedo: Option<[f32; 3]>,
        /// An image file (PNG/JPEG, sRGB-encoded; EXR linear), relative to the scene file.
        #[serde(default)]
        texture: Option<String>,
    },
    /// Lambertian with a checkerboard in texture space.
    Checkerboard {
        /// First colour.
        a: [f32; 3],
        /// Second colour.
        b: [f32; 3],
        /// Squares per unit of texture coordinates.
        squares: f32,
    },
    /// Lambertian with a calibration target's pattern (turbid-core's `target` module, the
    /// geometry turbid-calib detects) over the shape's uv square: the rectangle `size_m` of the
    /// board frame centred on the pattern's centre, rasterised at `texels_per_metre` (each texel
    /// the area coverage of 4 × 4 samples) and bilinearly filtered. Pair it with a
    /// `rectangle` of the same `size`. Board X runs along u, board Y (down on the print) along −v.
    Target {
        /// The pattern, e.g. `{ type = "charuco", squares_x = 6, squares_y = 6, square_m = 0.06,
        /// marker_m = 0.042 }` or `{ type = "circle-grid", cols = 4, rows = 11, spacing_m = 0.02,
        /// diameter_m = 0.015, layout = "asymmetric" }`.
        target: turbid_core::target::Target,
        /// The printed rectangle (x, y), metres.
        size_m: [f64; 2],
        /// Texture resolution, texels per metre.
        texels_per_metre: f64,
        /// Reflectance of the dark parts.
        #[serde(default = "target_dark")]
        dark: [f32; 3],
        /// Reflectance of the light parts.
        #[serde(default = "target_light")]
        light: [f32; 3],
    },
    /// Lambertian procedural sand and rock.
    Seafloor {
        /// Sand reflectance.
        #[serde(default = "sand")]
        sand: [f32; 3],
        /// Rock reflectance.
        #[serde(default = "rock")]
        rock: [f32; 3],
        /// Feature size, metres.
        #[serde(default = "one")]
        scale: f32,
        /// Noise seed.
        #[serde(default)]
        seed: u32,
    },
    /// The ColorChecker Classic chart with its 24 measured spectral reflectances, laid out over
    /// the texture space (put it on a `rectangle` of `size = [0.2794, 0.2159]`, the real chart's).
    ColorChecker,
    /// A smooth dielectric with a clear interior.
    Dielectric {
        /// Index of refraction relative to the water.
        ior: f32,
    },
}

fn sand() -> [f32; 3] {
    [0.55, 0.5, 0.4]
}
fn rock() -> [f32; 3] {
    [0.2, 0.19, 0.17]
}
fn one() -> f32 {
    1.0
}

/// Light emitted by a surface.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmissionSpec {
    /// Radiance, W/(m² sr).
    pub radiance: f32,
    /// Emission spectrum.
    #[serde(default = "d65")]
    pub spectrum: EmissionSpectrum,
    /// Whether both faces emit.
    #[serde(default)]
    pub two_sided: bool,
}

/// A transform applied to an object: scale, then rotate about x, y, z (degrees), then translate.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransformSpec {
    /// Translation, metres.
    pub translate: [f32; 3],
    /// Rotations about x, y, z, degrees, applied in that order.
    pub rotate_deg: [f32; 3],
    /// Scale, uniform (1 = unchanged).
    pub scale: Option<f32>,
}

/// `[[objects]]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSection {
    /// The shape, e.g. `shape = { type = "sphere", center = [0, 0, 1], radius = 0.5 }`.
    pub shape: ShapeSpec,
    /// The material (default: grey diffuse 0.5).
    #[serde(default)]
    pub material: Option<MaterialSpec>,
    /// Emission, making the object an area light.
    #[serde(default)]
    pub emission: Option<EmissionSpec>,
    /// Transform.
    #[serde(default)]
    pub transform: TransformSpec,
}

/// The shapes an object can have.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A procedural seafloor: a heightfield of fBm noise centred at the origin, z ≈ 0.
    Seafloor {
        /// Extent in x and y, metres.
        size: [f32; 2],
        /// Grid cells per side.
        #[serde(default = "grid")]
        resolution: u32,
        /// Height amplitude, metres.
        #[serde(default = "amplitude")]
        amplitude: f32,
        /// Horizontal feature size, metres.
        #[serde(default = "one")]
        feature_size: f32,
        /// Noise seed.
        #[serde(default)]
        seed: u32,
    },
    /// Rocks: noise-displaced spheres scattered over a rectangle of the seafloor.
    Rocks {
        /// How many.
        count: u32,
        /// Area [x_min, y_min, x_max, y_max], metres.
        area: [f32; 4],
        /// Smallest and largest radius, metres.
        radius: [f32; 2],
        /// Seed.
        #[serde(default)]
        seed: u32,
    },
    /// A rectangle in the plane z = center.z, facing +z (rotate it with `transform`).
    Rectangle {
        /// Centre, metres.
        center: [f32; 3],
        /// Extent in x and y, metres.
        size: [f32; 2],
    },
    /// An axis-aligned box.
    Box {
        /// Centre, metres.
        center: [f32; 3],
        /// Extent in x, y, z, metres.
        size: [f32; 3],
        /// Faces point inward (an enclosure seen from inside).
        #[serde(default)]
        inward: bool,
    },
    /// A sphere.
    Sphere {
        /// Centre, metres.
        center: [f32; 3],
        /// Radius, metres.
        radius: f32,
    },
    /// A procedural amphora ([`crate::amphora`]) standing on its foot at the origin, axis +z
    /// (place and tilt it with `transform`).
    Amphora {
        /// Height, metres.
        height: f32,
    },
    /// A mesh file: Wavefront OBJ (`.obj`) or glTF 2.0 (`.gltf`, `.glb`), relative to the scene file.
    Mesh {
        /// The file.
        file: String,
    },
}

fn grid() -> u32 {
    128
}
fn amplitude() -> f32 {
    0.3
}
