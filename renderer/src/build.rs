//! Turning a scene file into a [`Scene`]: parsing (serde + toml), validation with errors that
//! name the file, the key and what is wrong, asset loading, and geometry generation.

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

/// The medium of the `[water]` section: a preset, explicit spectra or constituents (exactly one form).
fn water_medium(ctx: &Ctx, w: &WaterSection) -> Result<HomogeneousMedium, RenderError> {
    let constituent_keys: Vec<&str> = [
        ("chlorophyll_mg_m3", w.chlorophyll_mg_m3.is_some()),
        ("cdom_440_per_m", w.cdom_440_per_m.is_some()),
        ("cdom_slope_per_nm", w.cdom_slope_per_nm.is_some()),
        ("nap_440_per_m", w.nap_440_per_m.is_some()),
        ("nap_slope_per_nm", w.nap_slope_per_nm.is_some()),
        ("particles_b550_per_m", w.particles_b550_per_m.is_some()),
        ("particles_exponent", w.particles_exponent.is_some()),
        ("salinity_psu", w.salinity_psu.is_some()),
        ("particle_phase", w.particle_phase.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, set)| set.then_some(k))
    .collect();
    let spectra = w.absorption.is_some() || w.scattering.is_some();
    let forms = w.preset.is_some() as u8 + spectra as u8 + (!constituent_keys.is_empty()) as u8;
    if forms > 1 {
        let key = if w.preset.is_some() && spectra {
            "water.absorption".to_string()
        } else {
            format!("water.{}", constituent_keys.first().copied().unwrap_or("preset"))
        };
        return Err(ctx.err(
            key,
            "give the water as one of: a preset, explicit `absorption` + `scattering`, or constituents — not a mix",
        ));
    }
    let iops = if let Some(name) = &w.preset {
        let iops = crate::water::presets::by_name(name).ok_or_else(|| {
            ctx.err(
                "water.preset",
                format!(
                    "unknown water preset '{name}' (one of {})",
                    crate::water::presets::names().join(", ")
                ),
            )
        })?;
        Some(iops)
    } else if !constituent_keys.is_empty() {
        if w.phase.is_some() {
            return Err(ctx.err(
                "water.phase",
                "with constituents give the particles' `particle_phase`; the phase function is their mixture with water",
            ));
        }
        let d = crate::water::Constituents::default();
        let c = crate::water::Constituents {
            chlorophyll_mg_m3: w.chlorophyll_mg_m3.unwrap_or(d.chlorophyll_mg_m3),
            cdom_440_per_m: w.cdom_440_per_m.unwrap_or(d.cdom_440_per_m),
            cdom_slope_per_nm: w.cdom_slope_per_nm.unwrap_or(d.cdom_slope_per_nm),
            nap_440_per_m: w.nap_440_per_m.unwrap_or(d.nap_440_per_m),
            nap_slope_per_nm: w.nap_slope_per_nm.unwrap_or(d.nap_slope_per_nm),
            particles_b550_per_m: w.particles_b550_per_m.unwrap_or(d.particles_b550_per_m),
            particles_exponent: w.particles_exponent.unwrap_or(d.particles_exponent),
            salinity_psu: w.salinity_psu.unwrap_or(d.salinity_psu),
            particle_phase: w.particle_phase.clone().unwrap_or(d.particle_phase),
        };
        c.validate().map_err(|(k, m)| ctx.err(format!("water.{k}"), m))?;
        Some(c.iops())
    } else {
        None
    };
    let mut medium = match iops {
        Some(i) => i.to_medium(w.surface_z),
        None => {
            let (Some(a), Some(b)) = (&w.absorption, &w.scattering) else {
                let key = if w.absorption.is_some() {
                    "water.scattering"
                } else {
                    "water.absorption"
                };
                return Err(ctx.err(
                    key,
                    "missing: give `preset`, both `absorption` and `scattering`, or constituents (e.g. `chlorophyll_mg_m3`)",
                ));
            };
            HomogeneousMedium {
                sigma_a: ctx.coefficient("water.absorption", a)?,
                sigma_s: ctx.coefficient("water.scattering", b)?,
                phase: w.phase.clone().unwrap_or_else(default_phase),
                surface_z: w.surface_z,
            }
        }
    };
    if w.preset.is_some()
        && let Some(p) = &w.phase
    {
        medium.phase = p.clone();
    }
    Ok(medium)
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
    if let Some(t) = r.target_noise
        && !(t > 0.0 && t < 1.0)
    {
        return Err(ctx.err(
            "render.target_noise",
            format!("{t} must be in (0, 1), e.g. 0.02 for 2 %"),
        ));
    }
    Ok(())
}

/// The camera of `[camera]` for an image of `[w, h]` pixels, its pose at the frame start and its
/// motion.
fn build_camera(ctx: &Ctx, c: &CameraSection, [w, h]: [u32; 2]) -> Result<(Camera, Pose, Trajectory), RenderError> {
    ctx.coordinates("camera.position", &c.position)?;
    ctx.coordinates("camera.look_at", &c.look_at)?;
    ctx.coordinates("camera.up", &c.up)?;
    let camera = match (&c.intrinsics, c.fov_deg) {
        (Some(_), Some(_)) => {
            return Err(ctx.err("camera.intrinsics", "give `fov_deg` or `intrinsics`, not both"));
        }
        (Some(k), None) => {
            // Focal lengths and principal point in pixels, bounded so rays stay finite.
            ctx.within("camera.intrinsics.fx", Interval::left_open(0.0, 1e7), &[k.fx as f32])?;
            ctx.within("camera.intrinsics.fy", Interval::left_open(0.0, 1e7), &[k.fy as f32])?;
            ctx.within("camera.intrinsics.cx", Interval::closed(-1e7, 1e7), &[k.cx as f32])?;
            ctx.within("camera.intrinsics.cy", Interval::closed(-1e7, 1e7), &[k.cy as f32])?;
            Camera::pinhole_from_fov(w, h, 1.0).map(|cam| Camera { intrinsics: *k, ..cam })
        }
        (None, Some(fov)) => {
            if !(fov > 0.0 && fov < 180.0) {
                return Err(ctx.err("camera.fov_deg", format!("{fov} must lie in (0, 180) degrees")));
            }
            Camera::pinhole_from_fov(w, h, (fov as f64).to_radians())
        }
        (None, None) => return Err(ctx.err("camera", "give `fov_deg` or `intrinsics`")),
    }
    .map_err(|e| ctx.err("camera", e.to_string()))?
    .with_lens(c.lens.clone())
    .with_housing(c.housing.clone())
    .with_shutter(c.shutter);
    camera.validate().map_err(|e| ctx.err("camera", e.to_string()))?;
    camera
        .shutter
        .validate(h)
        .map_err(|e| ctx.err("camera.shutter", e.to_string()))?;
    if let Some(s) = &c.sensor {
        s.validate().map_err(|e| ctx.err("camera.sensor", e.to_string()))?;
    }
    let pose = Pose::look_at(
        Vec3::from_array(c.position).as_dvec3(),
        Vec3::from_array(c.look_at).as_dvec3(),
        Vec3::from_array(c.up).as_dvec3(),
    )
    .ok_or_else(|| ctx.err("camera.look_at", "must differ from the position and not lie along `up`"))?;
    let trajectory = camera_motion(ctx, c, pose)?;
    Ok((camera, pose, trajectory))
}

/// The camera's motion from `camera.motion`: static, keyframes or constant velocities from `pose`.
fn camera_motion(ctx: &Ctx, c: &CameraSection, pose: Pose) -> Result<Trajectory, RenderError> {
    Ok(match &c.motion {
        None => Trajectory::Static { pose },
        Some(m) if !m.keyframes.is_empty() => {
            if m.linear_velocity_m_s != [0.0; 3] || m.angular_velocity_deg_s != [0.0; 3] {
                return Err(ctx.err("camera.motion", "give either velocities or keyframes, not both"));
            }
            let mut keyframes = Vec::new();
            for (i, k) in m.keyframes.iter().enumerate() {
                let key = format!("camera.motion.keyframes[{i}]");
                if !k.time_s.is_finite() {
                    return Err(ctx.err(format!("{key}.time_s"), "must be finite"));
                }
                for (name, v) in [("position", k.position), ("look_at", k.look_at), ("up", k.up)] {
                    Interval::coordinate()
                        .check_all(v)
                        .map_err(|e| ctx.invalid(format!("{key}.{name}"), e))?;
                }
                let pose = Pose::look_at(
                    DVec3::from_array(k.position),
                    DVec3::from_array(k.look_at),
                    DVec3::from_array(k.up),
                )
                .ok_or_else(|| ctx.err(key.clone(), "look_at must differ from position and not lie along up"))?;
                keyframes.push(Keyframe { time_s: k.time_s, pose });
            }
            let t = Trajectory::Keyframes { keyframes };
            t.validate()
                .map_err(|e| ctx.err("camera.motion.keyframes", e.to_string()))?;
            t
        }
        Some(m) => {
            let (v, wdeg) = (m.linear_velocity_m_s, m.angular_velocity_deg_s);
            Interval::closed(-1e3, 1e3)
                .check_all(v)
                .map_err(|e| ctx.invalid("camera.motion.linear_velocity_m_s", e))?;
            Interval::closed(-1e6, 1e6)
                .check_all(wdeg)
                .map_err(|e| ctx.invalid("camera.motion.angular_velocity_deg_s", e))?;
            Trajectory::ConstantVelocity {
                pose,
                time_s: 0.0,
                linear_velocity_m_s: DVec3::from_array(v),
                angular_velocity_rad_s: DVec3::from_array(wdeg) * std::f64::consts::PI / 180.0,
            }
        }
    })
}

/// The medium of `[water]`, with its phase function checked and the camera `c` under the surface.
fn build_water(ctx: &Ctx, wsec: &WaterSection, c: &CameraSection) -> Result<HomogeneousMedium, RenderError> {
    let medium = water_medium(ctx, wsec)?;
    medium.phase.validate().map_err(|e| ctx.invalid("water.phase", e))?;
    if let Some(z) = wsec.surface_z {
        ctx.coordinates("water.surface_z", &[z])?;
        if c.position[2] >= z {
            return Err(ctx.err(
                "water.surface_z",
                format!("the camera (z = {}) must be under the surface (z = {z})", c.position[2]),
            ));
        }
    }
    Ok(medium)
}

/// The point, spot and directional lights of `[[lights]]`; those in the camera frame are placed
/// by the camera's `pose`.
fn build_lights(
    ctx: &Ctx,
    sections: &[LightSection],
    wsec: &WaterSection,
    pose: &Pose,
) -> Result<Vec<Light>, RenderError> {
    let cam_to_world_p = |p: [f32; 3], frame: LightFrame| -> Vec3 {
        match frame {
            LightFrame::World => Vec3::from_array(p),
            LightFrame::Camera => pose.transform_point(Vec3::from_array(p).as_dvec3()).as_vec3(),
        }
    };
    let cam_to_world_v = |v: [f32; 3], frame: LightFrame| -> Vec3 {
        match frame {
            LightFrame::World => Vec3::from_array(v),
            LightFrame::Camera => pose.transform_vector(Vec3::from_array(v).as_dvec3()).as_vec3(),
        }
    };
    let mut lights = Vec::new();
    for (i, l) in sections.iter().enumerate() {
        let key = format!("lights[{i}]");
        let light = match l {
            LightSection::Point {
                position,
                intensity,
                spectrum,
                frame,
            } => {
                ctx.coordinates(&format!("{key}.position"), position)?;
                ctx.within(&format!("{key}.intensity"), Interval::power(), &[*intensity])?;
                Light::Point {
                    position: cam_to_world_p(*position, *frame),
                    intensity: *intensity,
                    spectrum: ctx.emission_spectrum(&format!("{key}.spectrum"), spectrum)?,
                }
            }
            LightSection::Spot {
                position,
                direction,
                intensity,
                inner_angle_deg,
                outer_angle_deg,
                spectrum,
                frame,
            } => {
                ctx.coordinates(&format!("{key}.position"), position)?;
                ctx.coordinates(&format!("{key}.direction"), direction)?;
                ctx.within(&format!("{key}.intensity"), Interval::power(), &[*intensity])?;
                if !(*inner_angle_deg >= 0.0 && inner_angle_deg <= outer_angle_deg && *outer_angle_deg < 180.0) {
                    return Err(ctx.err(
                        format!("{key}.outer_angle_deg"),
                        format!("need 0 <= inner ({inner_angle_deg}) <= outer ({outer_angle_deg}) < 180 degrees"),
                    ));
                }
                let axis = cam_to_world_v(*direction, *frame)
                    .try_normalize()
                    .ok_or_else(|| ctx.err(format!("{key}.direction"), "must not be zero"))?;
                Light::Spot {
                    position: cam_to_world_p(*position, *frame),
                    axis,
                    intensity: *intensity,
                    cos_inner: inner_angle_deg.to_radians().cos(),
                    cos_outer: outer_angle_deg.to_radians().cos(),
                    spectrum: ctx.emission_spectrum(&format!("{key}.spectrum"), spectrum)?,
                }
            }
            LightSection::Directional {
                direction,
                irradiance,
                spectrum,
            } => {
                ctx.coordinates(&format!("{key}.direction"), direction)?;
                ctx.within(&format!("{key}.irradiance"), Interval::power(), &[*irradiance])?;
                let d = Vec3::from_array(*direction)
                    .try_normalize()
                    .ok_or_else(|| ctx.err(format!("{key}.direction"), "must not be zero"))?;
                if d.z >= 0.0 {
                    return Err(ctx.err(
                        format!("{key}.direction"),
                        "sunlight must travel downwards (negative z)",
                    ));
                }
                if wsec.surface_z.is_none() {
                    return Err(ctx.err(
                        key.to_string(),
                        "a directional light needs `water.surface_z`, where it enters the water",
                    ));
                }
                Light::Directional {
                    direction: d,
                    irradiance: *irradiance,
                    spectrum: ctx.emission_spectrum(&format!("{key}.spectrum"), spectrum)?,
                }
            }
        };
        light.validate().map_err(|e| ctx.invalid(key.clone(), e))?;
        lights.push(light);
    }
    Ok(lights)
}

/// The meshes of `[[objects]]`, each with its own material (index into `materials`) and emission
/// (index into `emissions`), in the world frame.
struct Objects {
    materials: Vec<Material>,
    emissions: Vec<Emission>,
    meshes: Vec<TriangleMesh>,
}

/// The meshes, materials and emissions of `[[objects]]`.
fn build_objects(ctx: &Ctx, objects: &[ObjectSection]) -> Result<Objects, RenderError> {
    let mut materials = Vec::new();
    let mut emissions = Vec::new();
    let mut meshes = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let key = format!("objects[{i}]");
        let transform = object_transform(ctx, &key, &o.transform)?;
        let emission = match &o.emission {
            Some(e) => {
                ctx.within(&format!("{key}.emission.radiance"), Interval::power(), &[e.radiance])?;
                emissions.push(Emission {
                    radiance: e.radiance,
                    spectrum: ctx.emission_spectrum(&format!("{key}.emission.spectrum"), &e.spectrum)?,
                    two_sided: e.two_sided,
                });
                Some(emissions.len() - 1)
            }
            None => None,
        };
        let explicit = match &o.material {
            Some(m) => Some(material(ctx, &format!("{key}.material"), m)?),
            None => None,
        };
        for (mut m, default) in shape_meshes(ctx, &format!("{key}.shape"), &o.shape)? {
            materials.push(explicit.clone().unwrap_or(default));
            m.material = materials.len() - 1;
            m.emission = emission;
            m.transform(transform);
            // The shape's own limits and the transform's keep this true; a mesh file may not.
            m.validate().map_err(|e| ctx.invalid(key.clone(), e))?;
            meshes.push(m);
        }
    }
    Ok(Objects {
        materials,
        emissions,
        meshes,
    })
}

/// The meshes of one object's shape (`skey` its key), in the object's frame, each with the
/// material it has when the object names none.
fn shape_meshes(ctx: &Ctx, skey: &str, shape: &ShapeSpec) -> Result<Vec<(TriangleMesh, Material)>, RenderError> {
    let grey = Material::Diffuse {
        albedo: Texture::Constant(Vec3::splat(0.5)),
    };
    Ok(match shape {
        ShapeSpec::Seafloor {
            size,
            resolution,
            amplitude,
            feature_size,
            seed,
        } => {
            ctx.sizes(&format!("{skey}.size"), size)?;
            ctx.sizes(&format!("{skey}.feature_size"), &[*feature_size])?;
            ctx.within(
                &format!("{skey}.amplitude"),
                Interval::closed(-crate::check::MAX_SIZE_M, crate::check::MAX_SIZE_M),
                &[*amplitude],
            )?;
            if *resolution == 0 || *resolution > 4096 {
                return Err(ctx.err(
                    format!("{skey}.resolution"),
                    format!("{resolution} must be between 1 and 4096"),
                ));
            }
            let m = seafloor::heightfield(
                Vec2::from_array(*size),
                *resolution,
                *amplitude,
                *feature_size,
                *seed,
                0,
            );
            let default = Material::Diffuse {
                albedo: Texture::Seafloor {
                    sand: Vec3::from_array(sand_default()),
                    rock: Vec3::from_array(rock_default()),
                    scale: 1.0,
                    seed: *seed,
                },
            };
            vec![(m, default)]
        }
        ShapeSpec::Rocks {
            count,
            area,
            radius,
            seed,
        } => {
            ctx.coordinates(&format!("{skey}.area"), area)?;
            ctx.sizes(&format!("{skey}.radius"), radius)?;
            if !(radius[1] >= radius[0]) {
                return Err(ctx.err(format!("{skey}.radius"), "needs 0 < min <= max"));
            }
            if *count > 10_000 {
                return Err(ctx.err(format!("{skey}.count"), format!("{count} rocks is more than 10000")));
            }
            (0..*count)
                .map(|k| {
                    let (u, v, s) = (
                        seafloor::hash01(k, 0, *seed),
                        seafloor::hash01(k, 1, *seed),
                        seafloor::hash01(k, 2, *seed),
                    );
                    let centre = Vec3::new(
                        area[0] + u * (area[2] - area[0]),
                        area[1] + v * (area[3] - area[1]),
                        0.0,
                    );
                    let r = radius[0] + s * (radius[1] - radius[0]);
                    let m = seafloor::rock(centre + Vec3::new(0.0, 0.0, 0.2 * r), r, seed.wrapping_add(k), 0);
                    let default = Material::Diffuse {
                        albedo: Texture::Seafloor {
                            sand: Vec3::new(0.3, 0.28, 0.24),
                            rock: Vec3::new(0.12, 0.12, 0.11),
                            scale: 0.3,
                            seed: k,
                        },
                    };
                    (m, default)
                })
                .collect()
        }
        ShapeSpec::Rectangle { center, size } => {
            ctx.coordinates(&format!("{skey}.center"), center)?;
            ctx.sizes(&format!("{skey}.size"), size)?;
            let m = TriangleMesh::rectangle(center[0], center[1], center[2], size[0], size[1], 0);
            vec![(m, grey)]
        }
        ShapeSpec::Box { center, size, inward } => {
            ctx.coordinates(&format!("{skey}.center"), center)?;
            ctx.sizes(&format!("{skey}.size"), size)?;
            let m = TriangleMesh::cuboid(Vec3::from_array(*center), 0.5 * Vec3::from_array(*size), *inward, 0);
            vec![(m, grey)]
        }
        ShapeSpec::Sphere { center, radius } => {
            ctx.coordinates(&format!("{skey}.center"), center)?;
            ctx.sizes(&format!("{skey}.radius"), &[*radius])?;
            // Tessellate so the chord's sagitta r(1 − cos(π/n)) stays within max(0.2 mm, r/500):
            // fine for a boulder, a few hundred triangles for a marine-snow particle.
            let tol = (2e-4f32).max(radius / 500.0);
            let segments = (std::f32::consts::PI / (1.0 - tol / radius).clamp(-1.0, 1.0).acos())
                .ceil()
                .clamp(12.0, 96.0) as u32;
            let m = TriangleMesh::sphere(Vec3::from_array(*center), *radius, segments / 2, segments, 0);
            vec![(m, grey)]
        }
        ShapeSpec::Amphora { height } => {
            ctx.within(&format!("{skey}.height"), Interval::right_open(1e-3, 100.0), &[*height])?;
            let terracotta = Material::Diffuse {
                albedo: Texture::Constant(Vec3::new(0.45, 0.22, 0.12)),
            };
            vec![(crate::amphora::amphora(*height, 0), terracotta)]
        }
        ShapeSpec::Mesh { file } => {
            let asset = ctx.asset(file);
            if !asset.is_file() {
                return Err(RenderError::Asset {
                    path: ctx.path.to_path_buf(),
                    key: format!("{skey}.file"),
                    asset,
                    message: "no such file".into(),
                });
            }
            let imported = crate::import::load_mesh_file(&asset).map_err(|source| RenderError::Import {
                path: ctx.path.to_path_buf(),
                key: format!("{skey}.file"),
                asset: asset.clone(),
                source: Box::new(source),
            })?;
            imported
                .into_iter()
                .map(|im| (im.mesh, Material::Diffuse { albedo: im.albedo }))
                .collect()
        }
    })
}

fn sand_default() -> [f32; 3] {
    [0.55, 0.5, 0.4]
}
fn rock_default() -> [f32; 3] {
    [0.2, 0.19, 0.17]
}

fn object_transform(ctx: &Ctx, key: &str, t: &TransformSpec) -> Result<Mat4, RenderError> {
    ctx.coordinates(&format!("{key}.transform.translate"), &t.translate)?;
    ctx.within(
        &format!("{key}.transform.rotate_deg"),
        Interval::closed(-36000.0, 36000.0),
        &t.rotate_deg,
    )?;
    let s = t.scale.unwrap_or(1.0);
    ctx.within(
        &format!("{key}.transform.scale"),
        Interval::closed(crate::check::MIN_SCALE, crate::check::MAX_SCALE),
        &[s],
    )?;
    let [rx, ry, rz] = t.rotate_deg.map(f32::to_radians);
    let q = Quat::from_euler(EulerRot::ZYX, rz, ry, rx);
    Ok(Mat4::from_scale_rotation_translation(
        Vec3::splat(s),
        q,
        Vec3::from_array(t.translate),
    ))
}

fn rgb(ctx: &Ctx, key: &str, c: [f32; 3]) -> Result<Vec3, RenderError> {
    if c.iter().all(|v| (0.0..=1.0).contains(v)) {
        Ok(Vec3::from_array(c))
    } else {
        Err(ctx.err(
            key,
            format!("reflectance {c:?} must lie in [0, 1] (energy conservation)"),
        ))
    }
}

fn material(ctx: &Ctx, key: &str, m: &MaterialSpec) -> Result<Material, RenderError> {
    Ok(match m {
        MaterialSpec::Diffuse { albedo, texture } => match texture {
            Some(file) => {
                let asset = ctx.asset(file);
                let tex = crate::import::load_mesh_texture(&asset).map_err(|source| RenderError::Import {
                    path: ctx.path.to_path_buf(),
                    key: format!("{key}.texture"),
                    asset,
                    source: Box::new(source),
                })?;
                Material::Diffuse { albedo: tex }
            }
            None => Material::Diffuse {
                albedo: Texture::Constant(rgb(ctx, &format!("{key}.albedo"), albedo.unwrap_or([0.5; 3]))?),
            },
        },
        MaterialSpec::Checkerboard { a, b, squares } => {
            ctx.within(&format!("{key}.squares"), Interval::left_open(0.0, 1e6), &[*squares])?;
            Material::Diffuse {
                albedo: Texture::Checkerboard {
                    a: rgb(ctx, &format!("{key}.a"), *a)?,
                    b: rgb(ctx, &format!("{key}.b"), *b)?,
                    squares: *squares,
                },
            }
        }
        MaterialSpec::Target {
            target,
            size_m,
            texels_per_metre,
            dark,
            light,
        } => {
            let (dark, light) = (
                rgb(ctx, &format!("{key}.dark"), *dark)?,
                rgb(ctx, &format!("{key}.light"), *light)?,
            );
            let texels = size_m[0] * texels_per_metre * size_m[1] * texels_per_metre;
            if !(texels <= (64u64 << 20) as f64) {
                return Err(ctx.err(
                    format!("{key}.texels_per_metre"),
                    format!("{texels_per_metre} gives {texels} texels over {size_m:?} m, more than 64 Mi"),
                ));
            }
            let raster = target
                .raster(*size_m, *texels_per_metre)
                .map_err(|e| ctx.err(key, e.to_string()))?;
            Material::Diffuse {
                albedo: Texture::Image(crate::texture::ImageTexture {
                    width: raster.width,
                    height: raster.height,
                    texels: raster.texels.iter().map(|v| dark.lerp(light, *v)).collect(),
                }),
            }
        }
        MaterialSpec::Seafloor {
            sand,
            rock,
            scale,
            seed,
        } => {
            ctx.sizes(&format!("{key}.scale"), &[*scale])?;
            Material::Diffuse {
                albedo: Texture::Seafloor {
                    sand: rgb(ctx, &format!("{key}.sand"), *sand)?,
                    rock: rgb(ctx, &format!("{key}.rock"), *rock)?,
                    scale: *scale,
                    seed: *seed,
                },
            }
        }
        MaterialSpec::ColorChecker => Material::Diffuse {
            albedo: Texture::ColorChecker,
        },
        MaterialSpec::Dielectric { ior } => {
            if !(*ior > 0.0 && *ior < 10.0) {
                return Err(ctx.err(format!("{key}.ior"), format!("{ior} must lie in (0, 10)")));
            }
            Material::Dielectric { ior: *ior }
        }
    })
}

/// The sun, sky and sea surface of a description at time `time_s` (seconds; the `[surface]`
/// section's own `time_s` is ignored), or `None` without `[sun]` and `[sky]`. `lowest_z` is the
/// lowest geometry (where the caustic field ends unless `caustics.depth_m` is given); `flat`
/// replaces any waves by the flat mean surface (the flicker-free truth of a sequence).
fn sun_sky(
    desc: &SceneDescription,
    path: &Path,
    lowest_z: f32,
    time_s: f32,
    flat: bool,
) -> Result<Option<crate::sun::SunSky>, RenderError> {
    use crate::sun::{SunSky, caustics::CausticSettings, sky::Sky, solar::Sun, surface::WaterIndex, waves};
    let ctx = Ctx {
        path,
        base: PathBuf::new(),
    };
    if desc.sun.is_none() && desc.sky.is_none() {
        if desc.surface.is_some() || desc.caustics.is_some() {
            let key = if desc.surface.is_some() { "surface" } else { "caustics" };
            return Err(ctx.err(key, "a sea surface needs a `[sun]` or a `[sky]` above it"));
        }
        return Ok(None);
    }
    let key = if desc.sun.is_some() { "sun" } else { "sky" };
    let Some(surface_z) = desc.water.surface_z else {
        return Err(ctx.err(
            key,
            "the sun and sky need `water.surface_z`, where their light enters the water",
        ));
    };
    let sun = match &desc.sun {
        Some(s) => {
            if !(s.elevation_deg > 0.0 && s.elevation_deg <= 90.0) {
                return Err(ctx.err(
                    "sun.elevation_deg",
                    format!("{} must lie in (0, 90] degrees", s.elevation_deg),
                ));
            }
            ctx.finite("sun.azimuth_deg", &[s.azimuth_deg])?;
            if !(s.irradiance_w_m2 >= 0.0 && s.irradiance_w_m2.is_finite() && s.irradiance_w_m2 <= 1e5) {
                return Err(ctx.err(
                    "sun.irradiance_w_m2",
                    format!(
                        "{} must be finite, non-negative and at most 1e5 W/m^2",
                        s.irradiance_w_m2
                    ),
                ));
            }
            if !(s.angular_diameter_deg > 0.0 && s.angular_diameter_deg <= 5.0) {
                return Err(ctx.err(
                    "sun.angular_diameter_deg",
                    format!("{} must lie in (0, 5] degrees", s.angular_diameter_deg),
                ));
            }
            Some(Sun::new(
                s.elevation_deg.to_radians(),
                s.azimuth_deg.to_radians(),
                s.angular_diameter_deg.to_radians(),
                s.irradiance_w_m2,
            ))
        }
        None => None,
    };
    let sky = match &desc.sky {
        Some(s) => {
            if let Some(e) = s.irradiance_w_m2
                && !(e >= 0.0 && e.is_finite() && e <= 1e5)
            {
                return Err(ctx.err(
                    "sky.irradiance_w_m2",
                    format!("{e} must be finite, non-negative and at most 1e5 W/m^2"),
                ));
            }
            match s.model {
                crate::description::SkyModel::Uniform => match s.irradiance_w_m2 {
                    Some(e) => Sky::uniform(e),
                    None => {
                        return Err(ctx.err(
                            "sky.irradiance_w_m2",
                            "a uniform sky needs its horizontal irradiance, W/m^2",
                        ));
                    }
                },
                crate::description::SkyModel::Preetham => {
                    let (lo, hi) = crate::sun::sky::PREETHAM_TURBIDITY_RANGE;
                    if !(s.turbidity >= lo && s.turbidity <= hi) {
                        return Err(ctx.err(
                            "sky.turbidity",
                            format!("{} must lie in [{lo}, {hi}] (Preetham's fit)", s.turbidity),
                        ));
                    }
                    let Some(sun) = &sun else {
                        return Err(ctx.err("sky.model", "a Preetham sky needs a `[sun]` for the sun's position"));
                    };
                    Sky::preetham(s.turbidity, sun.to_sun, s.irradiance_w_m2)
                }
            }
        }
        None => Sky::dark(),
    };
    if !time_s.is_finite() {
        return Err(ctx.err("surface.time_s", format!("{time_s} must be finite")));
    }
    let surface = desc.surface.clone().unwrap_or_default();
    let index = WaterIndex {
        water: surface.water_index,
    };
    if let Err(e) = surface.water_index.validate() {
        return Err(ctx.err("surface.water_index", e.to_string()));
    }
    let n_min = (380..=720)
        .step_by(10)
        .map(|l| index.relative(l as f32))
        .fold(f32::INFINITY, f32::min);
    if !(n_min > 1.0) {
        return Err(ctx.err(
            "surface.water_index",
            format!("the water's index must exceed air's over 380–720 nm (relative index {n_min})"),
        ));
    }
    if surface.waves == WavesKind::Flat || flat {
        if desc.surface.is_some() && !flat && surface.waves == WavesKind::Flat && desc.caustics.is_some() {
            return Err(ctx.err(
                "caustics",
                "a flat surface has no caustics; remove `[caustics]` or set `surface.waves`",
            ));
        }
        return Ok(Some(SunSky::new(
            sun,
            sky,
            index,
            surface_z,
            crate::sun::SeaSurface::Flat,
            time_s,
        )));
    }
    if !(surface.wind_m_s > 0.0 && surface.wind_m_s <= 30.0) {
        return Err(ctx.err(
            "surface.wind_m_s",
            format!("{} must lie in (0, 30] m/s", surface.wind_m_s),
        ));
    }
    ctx.finite("surface.wind_direction_deg", &[surface.wind_direction_deg])?;
    ctx.finite("surface.time_s", &[surface.time_s])?;
    if !(surface.tile_m > 0.0 && surface.tile_m <= 1000.0) {
        return Err(ctx.err("surface.tile_m", format!("{} must lie in (0, 1000] m", surface.tile_m)));
    }
    let max_index = match surface.max_wave_index {
        Some(m) if !(1..=waves::MAX_WAVE_INDEX).contains(&m) => {
            return Err(ctx.err(
                "surface.max_wave_index",
                format!("{m} must be between 1 and {}", waves::MAX_WAVE_INDEX),
            ));
        }
        Some(m) => m,
        None => waves::capillary_max_index(surface.tile_m),
    };
    let spectrum = match surface.waves {
        WavesKind::Jonswap => {
            if !(surface.fetch_km > 0.0 && surface.fetch_km <= 10_000.0) {
                return Err(ctx.err(
                    "surface.fetch_km",
                    format!("{} must lie in (0, 10000] km", surface.fetch_km),
                ));
            }
            if !(surface.jonswap_gamma >= 1.0 && surface.jonswap_gamma <= 10.0) {
                return Err(ctx.err(
                    "surface.jonswap_gamma",
                    format!("{} must lie in [1, 10]", surface.jonswap_gamma),
                ));
            }
            waves::WaveSpectrum::Jonswap {
                fetch_m: surface.fetch_km * 1000.0,
                gamma: surface.jonswap_gamma,
            }
        }
        _ => waves::WaveSpectrum::Phillips,
    };
    let c = desc.caustics.clone().unwrap_or_default();
    if !(4..=4096).contains(&c.cells) {
        return Err(ctx.err("caustics.cells", format!("{} must be between 4 and 4096", c.cells)));
    }
    if !(2..=1024).contains(&c.levels) {
        return Err(ctx.err("caustics.levels", format!("{} must be between 2 and 1024", c.levels)));
    }
    if (c.cells as u64).pow(2) * c.levels as u64 > 1 << 27 {
        return Err(ctx.err(
            "caustics.levels",
            format!("{} cells² x {} levels exceeds 2^27 grid cells", c.cells, c.levels),
        ));
    }
    if !(1..=65536).contains(&c.photons_per_cell) {
        return Err(ctx.err(
            "caustics.photons_per_cell",
            format!("{} must be between 1 and 65536", c.photons_per_cell),
        ));
    }
    let z_bottom = match c.depth_m {
        Some(d) => {
            ctx.sizes("caustics.depth_m", &[d])?;
            surface_z - d
        }
        None if lowest_z.is_finite() => lowest_z - 0.05,
        None => surface_z - 10.0,
    };
    let field = waves::WaveField::new(&waves::SeaParams {
        wind_m_s: surface.wind_m_s,
        wind_direction: surface.wind_direction_deg.to_radians(),
        tile_m: surface.tile_m,
        max_index,
        spectrum,
        seed: surface.wave_seed,
    });
    let settings = CausticSettings {
        cells: c.cells as usize,
        levels: c.levels as usize,
        photons_per_cell: c.photons_per_cell,
        seed: surface.wave_seed ^ 0xca05_71c5,
    };
    Ok(Some(SunSky::with_waves(
        sun, sky, index, surface_z, field, time_s, z_bottom, &settings,
    )))
}

/// Sets the sun, sky and sea surface of a scene built from `desc` to surface time `time_s`
/// (seconds); `flat` replaces any waves by the flat mean surface (the same sun, sky and mean
/// irradiance, no caustics). A scene without `[sun]` or `[sky]` is left as it is.
pub fn set_surface(
    desc: &SceneDescription,
    path: &Path,
    scene: &mut Scene,
    time_s: f32,
    flat: bool,
) -> Result<(), RenderError> {
    if scene.sun_sky.is_none() {
        return Ok(());
    }
    let lowest_z = scene
        .geometry
        .meshes
        .iter()
        .flat_map(|m| m.positions.iter())
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min);
    scene.sun_sky = sun_sky(desc, path, lowest_z, time_s, flat)?;
    Ok(())
}

/// Whether a scene's sea surface has waves (and so a flicker-free truth that differs from it).
pub fn has_waves(scene: &Scene) -> bool {
    scene
        .sun_sky
        .as_ref()
        .is_some_and(|s| matches!(s.surface, crate::sun::SeaSurface::Waves { .. }))
}

/// Replaces the waves of a scene's sea surface by the flat mean surface at the description's
/// surface time, to render a frame's flicker-free truth. Returns whether there were waves to
/// replace (a scene without them is left as it is).
pub fn make_flicker_free(desc: &SceneDescription, path: &Path, scene: &mut Scene) -> Result<bool, RenderError> {
    if !has_waves(scene) {
        return Ok(false);
    }
    let time_s = desc.surface.as_ref().map_or(0.0, |s| s.time_s);
    set_surface(desc, path, scene, time_s, true)?;
    Ok(true)
}
