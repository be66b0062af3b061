//! Turning a scene file into a [`Scene`]: parsing (serde + toml), validation with errors that
//! name the file, the key and what is wrong, asset loading, and geometry generation. One
//! submodule a part of the scene: `camera`, `water`, `lights`, `objects` and `surface` (sun, sky
//! and sea surface).

use std::path::{Path, PathBuf};

use glam::{DVec3, EulerRot, Mat4, Quat, Vec2, Vec3};
use turbid_core::camera::{Camera, Keyframe, Pose, Trajectory};

use crate::accel::Geometry;
use crate::check::{Interval, widen};
use crate::description::*;
use crate::error::{InvalidValue, RenderError};
use crate::illuminant;
use crate::light::{Emission, Light};
use crate::material::Material;
use crate::medium::HomogeneousMedium;
use crate::mesh::TriangleMesh;
use crate::scene::Scene;
use crate::seafloor;
use crate::spectrum::{PiecewiseLinear, Spectrum};
use crate::texture::Texture;

mod camera;
mod lights;
mod objects;
mod surface;
mod water;

use camera::build_camera;
use lights::build_lights;
use objects::{Objects, build_objects};
use surface::sun_sky;
pub use surface::{has_waves, make_flicker_free, set_surface};
use water::build_water;

/// The largest image side accepted, pixels.
pub const MAX_RESOLUTION: u32 = 16384;

/// Reads and parses a scene file (unknown keys are errors).
pub fn load_description(path: &Path) -> Result<SceneDescription, RenderError> {
    let text = std::fs::read_to_string(path).map_err(|e| RenderError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    parse_description(&text, path)
}

/// Parses scene-file text; `path` is used in messages only.
pub fn parse_description(text: &str, path: &Path) -> Result<SceneDescription, RenderError> {
    let desc: SceneDescription = toml::from_str(text).map_err(|e| RenderError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if let Some(m) = crate::check::dropped_elements(text, &desc) {
        return Err(RenderError::Value {
            path: path.to_path_buf(),
            key: m.key,
            message: format!("{} elements given, it takes {}", m.given, m.taken),
        });
    }
    Ok(desc)
}

struct Ctx<'a> {
    path: &'a Path,
    base: PathBuf,
}

impl Ctx<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> RenderError {
        RenderError::Value {
            path: self.path.to_path_buf(),
            key: key.into(),
            message: message.into(),
        }
    }

    fn invalid(&self, key: impl Into<String>, source: impl Into<InvalidValue>) -> RenderError {
        RenderError::Invalid {
            path: self.path.to_path_buf(),
            key: key.into(),
            source: Box::new(source.into()),
        }
    }

    fn finite(&self, key: &str, values: &[f32]) -> Result<(), RenderError> {
        Interval::open(f64::NEG_INFINITY, f64::INFINITY)
            .check_all(widen(values))
            .map_err(|e| self.invalid(key, e))
    }

    /// Every value in `interval` (a NaN is never in one).
    fn within(&self, key: &str, interval: Interval, values: &[f32]) -> Result<(), RenderError> {
        interval.check_all(widen(values)).map_err(|e| self.invalid(key, e))
    }

    /// Points and directions: finite, within [`crate::check::MAX_COORDINATE_M`].
    fn coordinates(&self, key: &str, values: &[f32]) -> Result<(), RenderError> {
        self.within(key, Interval::coordinate(), values)
    }

    /// Lengths of shapes: in [[`crate::check::MIN_SIZE_M`], [`crate::check::MAX_SIZE_M`]].
    fn sizes(&self, key: &str, values: &[f32]) -> Result<(), RenderError> {
        self.within(key, Interval::size(), values)
    }

    /// An emission spectrum, normalised ([`illuminant::normalized`]).
    fn emission_spectrum(&self, key: &str, spec: &EmissionSpectrum) -> Result<Spectrum, RenderError> {
        let spectrum = match spec {
            EmissionSpectrum::Named(name) => illuminant::by_name(name).ok_or_else(|| {
                self.err(
                    key,
                    format!(
                        "unknown spectrum '{name}' (d65, flat, halogen, blackbody-<K>, {}, or a table \
                         {{ wavelengths, values }})",
                        illuminant::LED_NAMES.join(", ")
                    ),
                )
            })?,
            EmissionSpectrum::Table { wavelengths, values } => {
                let table = PiecewiseLinear {
                    wavelengths: wavelengths.clone(),
                    values: values.clone(),
                };
                table.validate().map_err(|e| self.err(key, e.to_string()))?;
                if let Some(v) = values.iter().find(|v| !(**v >= 0.0)) {
                    return Err(self.err(format!("{key}.values"), format!("{v} must be non-negative")));
                }
                Spectrum::Tabulated(table)
            }
        };
        if !(spectrum.luminance_mean() > 0.0) {
            return Err(self.err(key, "the spectrum has no visible power (380–720 nm)"));
        }
        Ok(illuminant::normalized(spectrum))
    }

    fn coefficient(&self, key: &str, spec: &SpectrumSpec) -> Result<Spectrum, RenderError> {
        let s = match spec {
            SpectrumSpec::Constant(v) => Spectrum::constant(*v),
            SpectrumSpec::Table { wavelengths, values } => Spectrum::Tabulated(
                PiecewiseLinear::new(wavelengths.clone(), values.clone()).map_err(|e| self.invalid(key, e))?,
            ),
        };
        let (lo, hi) = s.range();
        if !(lo >= 0.0) || !hi.is_finite() {
            return Err(self.err(
                key,
                format!("coefficients must be finite and non-negative, got {lo} to {hi} 1/m"),
            ));
        }
        if hi > 1000.0 {
            return Err(self.err(key, format!("{hi} 1/m is beyond any natural water (at most ~1000 1/m)")));
        }
        Ok(s)
    }

    fn asset(&self, file: &str) -> PathBuf {
        self.base.join(file)
    }
}

/// Values given on the command line that override the scene file.
#[derive(Clone, Copy, Debug, Default)]
pub struct Overrides {
    /// Image size.
    pub resolution: Option<[u32; 2]>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Seed.
    pub seed: Option<u64>,
}

/// Applies command-line overrides to a description. A new resolution keeps the field of view:
/// explicit intrinsics and the rolling shutter's line delay are scaled with it.
pub fn apply_overrides(desc: &mut SceneDescription, o: &Overrides) {
    if let Some(r) = o.resolution {
        let [w0, h0] = desc.render.resolution;
        if w0 > 0 && h0 > 0 && r[0] > 0 && r[1] > 0 {
            let (sx, sy) = (r[0] as f64 / w0 as f64, r[1] as f64 / h0 as f64);
            if let Some(k) = &mut desc.camera.intrinsics {
                *k = turbid_core::camera::Intrinsics {
                    fx: k.fx * sx,
                    fy: k.fy * sy,
                    cx: k.cx * sx,
                    cy: k.cy * sy,
                };
            }
            desc.camera.shutter.line_delay_s /= sy;
        }
        desc.render.resolution = r;
    }
    if let Some(s) = o.spp {
        desc.render.spp = s;
    }
    if let Some(s) = o.seed {
        desc.render.seed = s;
    }
}

/// The attenuation coefficient c(λ) = a(λ) + b(λ) of the scene's water, 1/m.
pub fn water_attenuation(desc: &SceneDescription, path: &Path, lambda_nm: f32) -> Result<f32, RenderError> {
    let ctx = Ctx {
        path,
        base: path.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let m = water::water_medium(&ctx, &desc.water)?;
    Ok(m.sigma_a.eval(lambda_nm) + m.sigma_s.eval(lambda_nm))
}

/// Validates a description and builds the scene; `path` is the scene file (assets are
/// relative to its folder). The sections are checked in the file's order: render, camera,
/// water, lights, objects, then sun, sky and surface.
pub fn build_scene(desc: &SceneDescription, path: &Path) -> Result<Scene, RenderError> {
    let ctx = Ctx {
        path,
        base: path.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    validate_render(&ctx, &desc.render)?;
    if desc.lights.len() > crate::check::MAX_LIGHTS {
        return Err(ctx.err(
            "lights",
            format!(
                "{} lights are more than {}",
                desc.lights.len(),
                crate::check::MAX_LIGHTS
            ),
        ));
    }
    if desc.objects.len() > crate::check::MAX_OBJECTS {
        return Err(ctx.err(
            "objects",
            format!(
                "{} objects are more than {}",
                desc.objects.len(),
                crate::check::MAX_OBJECTS
            ),
        ));
    }
    let c = &desc.camera;
    let (camera, pose, trajectory) = build_camera(&ctx, c, desc.render.resolution)?;
    let medium = build_water(&ctx, &desc.water, c)?;
    let lights = build_lights(&ctx, &desc.lights, &desc.water, &pose)?;
    let Objects {
        materials,
        emissions,
        meshes,
    } = build_objects(&ctx, &desc.objects)?;

    // Sun, sky and sea surface: the caustic field reaches down to the lowest geometry.
    let lowest_z = meshes
        .iter()
        .flat_map(|m| m.positions.iter())
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min);
    let time_s = desc.surface.as_ref().map_or(0.0, |s| s.time_s);
    let sun_sky = sun_sky(desc, path, lowest_z, time_s, false)?;

    let geometry = Geometry::new(meshes);
    let mut scene = Scene::new(geometry, materials, emissions, lights, medium, camera, pose);
    scene.sun_sky = sun_sky;
    // The sidecar's `pose` is the pose at the frame start, whatever defines the motion.
    scene.pose = trajectory.pose_at(0.0);
    scene.trajectory = trajectory;
    scene.sensor = c.sensor;
    if desc.render.estimator == crate::description::EstimatorKind::Photons {
        crate::integrator::photon::check_scene(&scene).map_err(|e| ctx.err("render.estimator", e.to_string()))?;
    }
    Ok(scene)
}

/// Checks `[render]`: resolution, samples, depth and exposure.
fn validate_render(ctx: &Ctx, r: &RenderSection) -> Result<(), RenderError> {
    let [w, h] = r.resolution;
    if w == 0 || h == 0 || w > MAX_RESOLUTION || h > MAX_RESOLUTION {
        return Err(ctx.err(
            "render.resolution",
            format!("{w}x{h} must be between 1 and {MAX_RESOLUTION} pixels a side"),
        ));
    }
    if r.spp == 0 || r.spp > 1 << 20 {
        return Err(ctx.err("render.spp", format!("{} must be between 1 and {}", r.spp, 1 << 20)));
    }
    if r.max_depth == 0 || r.max_depth > 1024 {
        return Err(ctx.err(
            "render.max_depth",
            format!("{} must be between 1 and 1024", r.max_depth),
        ));
    }
    ctx.within("render.exposure", Interval::left_open(0.0, 1e6), &[r.exposure])?;
    if let Some(a) = r.auto_exposure {
        ctx.within("render.auto_exposure", Interval::left_open(0.0, 1.0), &[a])?;
    }
    if let Some(t) = r.target_noise
        && !(t > 0.0 && t < 1.0)
    {
        return Err(ctx.err(
            "render.target_noise",
            format!("{t} must be in (0, 1), e.g. 0.02 for 2 %"),
        ));
    }
    if !(1000..=100_000_000).contains(&r.photons) {
        return Err(ctx.err(
            "render.photons",
            format!("{} must be between 1000 and 100000000", r.photons),
        ));
    }
    ctx.within("render.photon_radius", Interval::closed(1e-4, 10.0), &[r.photon_radius])?;
    if let Some(k) = r.backscatter_kernel {
        ctx.within("render.backscatter_kernel", Interval::closed(1.0, 32.0), &[k])?;
    }
    Ok(())
}
