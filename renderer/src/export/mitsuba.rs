//! Export of a Turbid scene as a Mitsuba 3 scene (XML + binary PLY meshes + EXR textures), for
//! cross-validation of the renderer against an independent implementation.
//!
//! What is exported, and how each Turbid convention maps onto Mitsuba's (Mitsuba 3 plugin
//! documentation, <https://mitsuba.readthedocs.io/en/stable/src/generated/plugins.html>):
//!
//! | Turbid | Mitsuba 3 | notes |
//! |---|---|---|
//! | built triangle meshes (seafloor, rocks, boxes, spheres, files) | `ply` shapes | positions, vertex normals, uv; the triangles *after* [`crate::build`] |
//! | the water (z < `surface_z`, or everywhere) | `homogeneous` medium inside a `cube` with a `null` BSDF | σ_t(λ) and albedo σ_s/σ_t as `spectrum` tables at 1 nm; the cube is [`MitsubaOptions::water_extent_m`] across |
//! | camera in the water | `perspective` sensor with the medium attached, `near_clip` 1e-4 m | `fov_axis = "x"` from f_x; box pixel filter |
//! | every opaque surface | `exterior` = `interior` = the water | so paths leaving it, on either side, are in the water |
//! | Lambertian ρ from linear sRGB | `diffuse` in `twosided`, ρ(λ) = r b_r + g b_g + b b_b | the Mallett–Yuksel basis of [`crate::rgb_spectrum`], written as a spectrum: exact |
//! | checkerboard | `checkerboard` texture, colours as spectra | `to_uv` scaled by `squares / 2` |
//! | image texture | `bitmap` (linear EXR, rows flipped: Mitsuba's v = 0 is the first row) | Mitsuba lifts RGB by Jakob & Hanika 2019: equal to Turbid only for grey texels (listed) |
//! | procedural seafloor albedo | per-vertex colours (`mesh_attribute`) | approximate (listed) |
//! | smooth dielectric | `dielectric`, `int_ior` = relative index, `ext_ior` = 1 | clear interior |
//! | point / spot / directional / area | `point` / `spot` / `directional` / `area` | spectra are the normalised ones × the intensity (W/sr), irradiance (W/m²) or radiance (W/(m² sr)) |
//! | HG, two-term HG | `hg`, `blendphase` of two `hg` | exact |
//! | Petzold, Fournier–Forand, pure water | `tabphase` on a regular grid in cos θ | node values are the mass of each node's cell, so the table keeps the function's mass to half a cell |
//! | water mixture (per-wavelength weights) | `blendphase` with the weight at 550 nm | approximate (listed) |
//! | `max_depth` vertices, `rr_depth` | `volpath` `max_depth` + 1, `rr_depth` + 1 | Mitsuba counts the camera segment as depth 1; its roulette survives with β · η², Turbid's with β · g (glow lobes, `integrator`): same expectation, different noise |
//!
//! Spectra are written over Turbid's range 380–720 nm and are zero outside it, so that Mitsuba,
//! which samples 360–830 nm, integrates the same band; both normalise XYZ by ∫ȳ (106.86 vs
//! 106.84 over 380–720 nm: 0.02 %).
//!
//! Anything that cannot be expressed is listed in [`MitsubaExport::unsupported`], printed by the
//! CLI and written as an XML comment at the top of the scene — never silently dropped.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec2, Vec3};

use crate::build::{build_scene, load_description};
use crate::description::SceneDescription;
use crate::error::RenderError;
use crate::light::Light;
use crate::material::Material;
use crate::phase::{PhaseFunction, ScatterAngle};
use crate::scene::Scene;
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN};
use crate::texture::Texture;

use super::ply::ply;

/// What can go wrong exporting a scene.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The scene file could not be read or built.
    #[error(transparent)]
    Scene(#[from] RenderError),
    /// An output file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A texture image could not be written.
    #[error("{path}: {message}")]
    Texture {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The output path has no file name.
    #[error("{0}: the output must be a file name such as scene.xml")]
    OutputName(PathBuf),
}

/// Export settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MitsubaOptions {
    /// Half-extent of the water cube around the camera, metres (its top is `surface_z` when the
    /// water has a surface). Turbid's water is unbounded; beyond this distance nothing is seen.
    pub water_extent_m: f32,
    /// Nodes of a `tabphase` table, regularly spaced in cos θ over [−1, 1].
    pub phase_nodes: usize,
    /// Wavelength step of the exported spectra, nm.
    pub spectrum_step_nm: f32,
}

impl Default for MitsubaOptions {
    fn default() -> Self {
        Self {
            water_extent_m: 1000.0,
            phase_nodes: 32769,
            spectrum_step_nm: 1.0,
        }
    }
}

/// A file the scene refers to, written beside the XML.
#[derive(Clone, Debug)]
pub struct ExportedFile {
    /// File name (relative to the XML's folder).
    pub name: String,
    /// Contents.
    pub contents: ExportedContents,
}

/// The contents of an exported file.
#[derive(Clone, Debug)]
pub enum ExportedContents {
    /// Raw bytes (PLY).
    Bytes(Vec<u8>),
    /// A linear RGB texture, written as EXR.
    Image(turbid_core::Image),
}

/// A scene in Mitsuba 3's format.
#[derive(Clone, Debug)]
pub struct MitsubaExport {
    /// The XML scene. `$spp`, `$width`, `$height` and `$max_depth` are parameters with the scene's
    /// values as defaults (`mitsuba.load_file(path, spp=...)` overrides them).
    pub xml: String,
    /// Meshes and textures the XML refers to.
    pub files: Vec<ExportedFile>,
    /// What Turbid models that the Mitsuba scene does not, or only approximately.
    pub unsupported: Vec<String>,
}

/// Loads and builds `scene_path`, exports it and writes the XML to `out_xml` with its meshes and
/// textures beside it (named after the XML's stem). Returns the export (with its list of
/// unsupported features).
pub fn write_mitsuba(
    scene_path: &Path,
    out_xml: &Path,
    options: &MitsubaOptions,
) -> Result<MitsubaExport, ExportError> {
    let desc = load_description(scene_path)?;
    let scene = build_scene(&desc, scene_path)?;
    let stem = out_xml
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .ok_or_else(|| ExportError::OutputName(out_xml.to_path_buf()))?
        .to_string();
    let export = export_mitsuba(&desc, &scene, &stem, options);
    let dir = out_xml.parent().map(Path::to_path_buf).unwrap_or_default();
    if !dir.as_os_str().is_empty() {
        std::fs::create_dir_all(&dir).map_err(|e| ExportError::Io {
            path: dir.clone(),
            source: e,
        })?;
    }
    for f in &export.files {
        let path = dir.join(&f.name);
        match &f.contents {
            ExportedContents::Bytes(b) => {
                std::fs::write(&path, b).map_err(|e| ExportError::Io { path, source: e })?;
            }
            ExportedContents::Image(img) => img.write_exr(&path).map_err(|e| ExportError::Texture {
                path: path.clone(),
                message: e.to_string(),
            })?,
        }
    }
    std::fs::write(out_xml, &export.xml).map_err(|e| ExportError::Io {
        path: out_xml.to_path_buf(),
        source: e,
    })?;
    Ok(export)
}

/// Exports a built scene (`desc` is the description it was built from; `stem` names the files).
pub fn export_mitsuba(desc: &SceneDescription, scene: &Scene, stem: &str, options: &MitsubaOptions) -> MitsubaExport {
    let mut w = Writer {
        body: String::new(),
        files: Vec::new(),
        unsupported: Vec::new(),
        options: *options,
        stem: stem.to_string(),
    };
    w.description_limits(desc, scene);
    w.integrator(desc);
    w.medium(scene);
    w.sensor(desc, scene);
    w.lights(scene);
    w.shapes(scene);

    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    let _ = writeln!(
        xml,
        "<!-- Exported by turbid {} from a Turbid scene (turbid export mitsuba). -->",
        env!("CARGO_PKG_VERSION")
    );
    if w.unsupported.is_empty() {
        xml.push_str("<!-- Everything in the Turbid scene is expressed below. -->\n");
    } else {
        xml.push_str("<!-- Not expressed, or only approximately:\n");
        for u in &w.unsupported {
            let _ = writeln!(xml, "  - {}", u.replace("--", "- -"));
        }
        xml.push_str("-->\n");
    }
    let [width, height] = [scene.camera.width, scene.camera.height];
    let _ = writeln!(xml, "<scene version=\"3.0.0\">");
    let _ = writeln!(xml, "    <default name=\"spp\" value=\"{}\"/>", desc.render.spp);
    let _ = writeln!(xml, "    <default name=\"width\" value=\"{width}\"/>");
    let _ = writeln!(xml, "    <default name=\"height\" value=\"{height}\"/>");
    let _ = writeln!(
        xml,
        "    <default name=\"max_depth\" value=\"{}\"/>",
        desc.render.max_depth + 1
    );
    xml.push_str(&w.body);
    xml.push_str("</scene>\n");
    MitsubaExport {
        xml,
        files: w.files,
        unsupported: w.unsupported,
    }
}

struct Writer {
    body: String,
    files: Vec<ExportedFile>,
    unsupported: Vec<String>,
    options: MitsubaOptions,
    stem: String,
}

/// `x, y, z` for XML attributes.
fn v3(v: Vec3) -> String {
    format!("{}, {}, {}", v.x, v.y, v.z)
}

impl Writer {
    fn note(&mut self, s: impl Into<String>) {
        self.unsupported.push(s.into());
    }

    /// A spectrum as Mitsuba's `λ:value` list over [380, 720] nm, zero outside.
    fn spectrum(&self, f: impl Fn(f32) -> f32) -> String {
        self.spectrum_list(f, false)
    }

    /// A spectrum as Mitsuba's `λ:value` list over [380, 720] nm, either zero outside or (`extend`)
    /// constant beyond the ends, from 360 to 830 nm.
    fn spectrum_list(&self, f: impl Fn(f32) -> f32, extend: bool) -> String {
        let step = self.options.spectrum_step_nm.max(0.1);
        let n = ((LAMBDA_MAX - LAMBDA_MIN) / step).round() as usize;
        let mut s = if extend {
            format!("360:{:e}", f(LAMBDA_MIN).max(0.0))
        } else {
            format!("360:0, {}:0", LAMBDA_MIN - 0.01)
        };
        for i in 0..=n {
            let l = (LAMBDA_MIN + i as f32 * step).min(LAMBDA_MAX);
            let _ = write!(s, ", {l}:{:e}", f(l).max(0.0));
        }
        if extend {
            let _ = write!(s, ", 830:{:e}", f(LAMBDA_MAX).max(0.0));
        } else {
            let _ = write!(s, ", {}:0, 830:0", LAMBDA_MAX + 0.01);
        }
        s
    }

    /// A `<spectrum>` element named `name` (or `<float ... value="0"/>` where the spectrum is zero
    /// everywhere, since Mitsuba cannot build a distribution of an all-zero table).
    fn spectrum_element(&self, name: &str, f: impl Fn(f32) -> f32) -> String {
        let zero = (0..=340).all(|i| f(LAMBDA_MIN + i as f32) <= 0.0);
        if zero {
            format!("<float name=\"{name}\" value=\"0\"/>")
        } else {
            format!("<spectrum name=\"{name}\" value=\"{}\"/>", self.spectrum(f))
        }
    }

    fn description_limits(&mut self, desc: &SceneDescription, scene: &Scene) {
        let c = &desc.camera;
        if c.lens != turbid_core::camera::Lens::Pinhole {
            self.note(
                "camera.lens: lens distortion (Mitsuba's perspective sensor is an ideal pinhole); exported without it",
            );
        }
        if c.housing != turbid_core::camera::Housing::None {
            self.note("camera.housing: the port's refraction is not exported; the pinhole is placed in the water");
        }
        if c.motion.is_some() {
            self.note("camera.motion: motion blur is not exported; the pose at the frame start is used");
        }
        if c.shutter.rolling || c.shutter.line_delay_s != 0.0 {
            self.note("camera.shutter: the rolling shutter is not exported");
        }
        if c.sensor.is_some() {
            self.note("camera.sensor: sensor noise, quantisation and spectral sensitivities are not exported (Mitsuba's film writes linear sRGB from the CIE 1931 observer)");
        }
        let k = scene.camera.intrinsics;
        let (w, h) = (scene.camera.width as f64, scene.camera.height as f64);
        if (k.fx - k.fy).abs() > 1e-9 * k.fx.abs() {
            self.note(format!(
                "camera.intrinsics: fx = {} differs from fy = {}; Mitsuba's perspective sensor has square pixels (fx used)",
                k.fx, k.fy
            ));
        }
        if (k.cx - 0.5 * w).abs() > 1e-6 || (k.cy - 0.5 * h).abs() > 1e-6 {
            self.note(format!(
                "camera.intrinsics: the principal point ({}, {}) is not the image centre ({}, {}); exported centred",
                k.cx,
                k.cy,
                0.5 * w,
                0.5 * h
            ));
        }
        if let Some(z) = scene.medium.surface_z {
            let above = scene
                .geometry
                .meshes
                .iter()
                .flat_map(|m| m.positions.iter())
                .any(|p| p.z > z);
            if above {
                self.note(format!(
                    "geometry above the water surface (z > {z}): Turbid never sees it (rays end at the surface); Mitsuba sees it through the surface"
                ));
            }
        }
    }

    fn integrator(&mut self, desc: &SceneDescription) {
        let r = &desc.render;
        let _ = writeln!(
            self.body,
            "    <!-- Turbid counts scattering vertices (max_depth {}); Mitsuba counts path segments: +1. -->",
            r.max_depth
        );
        let _ = writeln!(self.body, "    <integrator type=\"volpath\">");
        let _ = writeln!(self.body, "        <integer name=\"max_depth\" value=\"$max_depth\"/>");
        let _ = writeln!(
            self.body,
            "        <integer name=\"rr_depth\" value=\"{}\"/>",
            r.rr_depth + 1
        );
        let _ = writeln!(self.body, "    </integrator>");
    }

    fn medium(&mut self, scene: &Scene) {
        let m = &scene.medium;
        let sigma_t = |l: f32| m.sigma_a.eval(l) + m.sigma_s.eval(l);
        let albedo = |l: f32| {
            let t = sigma_t(l);
            if t > 0.0 {
                (m.sigma_s.eval(l) / t).clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        // The medium's coefficients stay constant beyond 380–720 nm (where nothing emits):
        // Mitsuba's volpath turns a wavelength with σ_t = 0 in a chromatic medium into NaN.
        let min_sigma_t = (0..=340)
            .map(|i| sigma_t(LAMBDA_MIN + i as f32))
            .fold(f32::INFINITY, f32::min);
        let st = if min_sigma_t > 0.0 {
            format!(
                "<spectrum name=\"sigma_t\" value=\"{}\"/>",
                self.spectrum_list(sigma_t, true)
            )
        } else {
            let max = (0..=340).map(|i| sigma_t(LAMBDA_MIN + i as f32)).fold(0.0, f32::max);
            if max > 0.0 {
                self.note("the water's sigma_t is zero at some wavelengths: Mitsuba's volpath gives NaN for such a chromatic medium");
            }
            self.spectrum_element("sigma_t", sigma_t)
        };
        let zero_albedo = (0..=340).all(|i| albedo(LAMBDA_MIN + i as f32) <= 0.0);
        let al = if zero_albedo {
            "<float name=\"albedo\" value=\"0\"/>".to_string()
        } else {
            format!(
                "<spectrum name=\"albedo\" value=\"{}\"/>",
                self.spectrum_list(albedo, true)
            )
        };
        let phase = self.phase(&m.phase, 2);
        let _ = writeln!(self.body, "    <medium type=\"homogeneous\" id=\"water\">");
        let _ = writeln!(self.body, "        {st}");
        let _ = writeln!(self.body, "        {al}");
        self.body.push_str(&phase);
        let _ = writeln!(self.body, "    </medium>");

        // The water's boundary: a cube with a null interface, the water inside.
        let l = self.options.water_extent_m;
        let centre = scene.pose.translation.as_vec3();
        let top = m.surface_z.unwrap_or(centre.z + l);
        let bottom = centre.z - l;
        if min_sigma_t * l < 15.0 {
            self.note(format!(
                "the unbounded water is a cube {l} m from the camera: with sigma_t down to {min_sigma_t:.4} 1/m, exp(-sigma_t L) = {:.1e} of the light beyond it is missing",
                (-min_sigma_t * l).exp()
            ));
        }
        let _ = writeln!(
            self.body,
            "    <!-- The water: z < {top} (the surface), bounded by a null interface. -->"
        );
        let _ = writeln!(self.body, "    <shape type=\"cube\">");
        let _ = writeln!(self.body, "        <transform name=\"to_world\">");
        let _ = writeln!(
            self.body,
            "            <scale value=\"{}, {}, {}\"/>",
            l,
            l,
            0.5 * (top - bottom)
        );
        let _ = writeln!(
            self.body,
            "            <translate value=\"{}, {}, {}\"/>",
            centre.x,
            centre.y,
            0.5 * (top + bottom)
        );
        let _ = writeln!(self.body, "        </transform>");
        let _ = writeln!(self.body, "        <bsdf type=\"null\"/>");
        let _ = writeln!(self.body, "        <ref name=\"interior\" id=\"water\"/>");
        let _ = writeln!(self.body, "    </shape>");
    }

    /// The XML of a phase function, indented by `indent` levels.
    fn phase(&mut self, p: &PhaseFunction, indent: usize) -> String {
        let pad = "    ".repeat(indent);
        match p {
            PhaseFunction::Isotropic => format!("{pad}<phase type=\"isotropic\"/>\n"),
            PhaseFunction::HenyeyGreenstein { g } => {
                format!("{pad}<phase type=\"hg\">\n{pad}    <float name=\"g\" value=\"{g}\"/>\n{pad}</phase>\n")
            }
            PhaseFunction::TwoTermHenyeyGreenstein(t) => {
                // Mitsuba's blendphase is (1 − w) phase₁ + w phase₂.
                format!(
                    "{pad}<phase type=\"blendphase\">\n{pad}    <float name=\"weight\" value=\"{}\"/>\n{pad}    <phase type=\"hg\"><float name=\"g\" value=\"{}\"/></phase>\n{pad}    <phase type=\"hg\"><float name=\"g\" value=\"{}\"/></phase>\n{pad}</phase>\n",
                    1.0 - t.weight,
                    t.g_forward,
                    t.g_backward
                )
            }
            PhaseFunction::FournierForand(_) | PhaseFunction::Petzold(_) | PhaseFunction::PureWater => {
                let values = tabulate_phase(|a| p.eval_achromatic(a), self.options.phase_nodes);
                let list: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
                format!(
                    "{pad}<!-- {} tabulated at {} nodes in cos theta (each node holds its cell's mass). -->\n{pad}<phase type=\"tabphase\">\n{pad}    <string name=\"values\" value=\"{}\"/>\n{pad}</phase>\n",
                    phase_name(p),
                    values.len(),
                    list.join(", ")
                )
            }
            PhaseFunction::WaterMixture(m) => {
                let f550 = m.molecular_fraction_at(550.0);
                let (lo, hi) = (0..=340)
                    .map(|i| m.molecular_fraction_at(LAMBDA_MIN + i as f32))
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), f| (a.min(f), b.max(f)));
                self.note(format!(
                    "water phase: the molecular/particle mixture weight varies with wavelength ({lo:.3} to {hi:.3}); Mitsuba's blendphase takes one weight, the value at 550 nm ({f550:.3})"
                ));
                let particle = self.phase(&m.particle.to_phase_function(), indent + 1);
                let water = self.phase(&PhaseFunction::PureWater, indent + 1);
                format!(
                    "{pad}<phase type=\"blendphase\">\n{pad}    <float name=\"weight\" value=\"{f550}\"/>\n{particle}{water}{pad}</phase>\n"
                )
            }
        }
    }

    fn sensor(&mut self, desc: &SceneDescription, scene: &Scene) {
        let pose = &scene.pose;
        let origin = pose.translation;
        let forward = pose.transform_vector(DVec3::Z);
        let up = -pose.transform_vector(DVec3::Y);
        let target = origin + forward;
        let k = scene.camera.intrinsics;
        let fov = (2.0 * (0.5 * scene.camera.width as f64 / k.fx).atan()).to_degrees();
        let b = &mut self.body;
        let _ = writeln!(b, "    <sensor type=\"perspective\">");
        let _ = writeln!(b, "        <string name=\"fov_axis\" value=\"x\"/>");
        let _ = writeln!(b, "        <float name=\"fov\" value=\"{fov}\"/>");
        let _ = writeln!(
            b,
            "        <!-- Tiny near clip: the water in front of the camera scatters light too. -->"
        );
        let _ = writeln!(b, "        <float name=\"near_clip\" value=\"1e-4\"/>");
        let _ = writeln!(b, "        <float name=\"far_clip\" value=\"1e7\"/>");
        let _ = writeln!(b, "        <transform name=\"to_world\">");
        let _ = writeln!(
            b,
            "            <lookat origin=\"{}, {}, {}\" target=\"{}, {}, {}\" up=\"{}, {}, {}\"/>",
            origin.x, origin.y, origin.z, target.x, target.y, target.z, up.x, up.y, up.z
        );
        let _ = writeln!(b, "        </transform>");
        let _ = writeln!(b, "        <ref name=\"medium\" id=\"water\"/>");
        let _ = writeln!(b, "        <sampler type=\"independent\">");
        let _ = writeln!(b, "            <integer name=\"sample_count\" value=\"$spp\"/>");
        let _ = writeln!(b, "            <integer name=\"seed\" value=\"{}\"/>", desc.render.seed);
        let _ = writeln!(b, "        </sampler>");
        let _ = writeln!(b, "        <film type=\"hdrfilm\">");
        let _ = writeln!(b, "            <integer name=\"width\" value=\"$width\"/>");
        let _ = writeln!(b, "            <integer name=\"height\" value=\"$height\"/>");
        let _ = writeln!(b, "            <string name=\"pixel_format\" value=\"rgb\"/>");
        let _ = writeln!(b, "            <rfilter type=\"box\"/>");
        let _ = writeln!(b, "        </film>");
        let _ = writeln!(b, "    </sensor>");
    }

    fn lights(&mut self, scene: &Scene) {
        for (i, light) in scene.lights.iter().enumerate() {
            match light {
                Light::Point {
                    position,
                    intensity,
                    spectrum,
                } => {
                    let s = self.spectrum(|l| intensity * spectrum.eval(l));
                    let b = &mut self.body;
                    let _ = writeln!(b, "    <!-- lights[{i}]: point, {intensity} W/sr. -->");
                    let _ = writeln!(b, "    <emitter type=\"point\">");
                    let _ = writeln!(b, "        <point name=\"position\" value=\"{}\"/>", v3(*position));
                    let _ = writeln!(b, "        <spectrum name=\"intensity\" value=\"{s}\"/>");
                    let _ = writeln!(b, "        <ref id=\"water\"/>");
                    let _ = writeln!(b, "    </emitter>");
                }
                Light::Spot {
                    position,
                    axis,
                    intensity,
                    cos_inner,
                    cos_outer,
                    spectrum,
                } => {
                    let inner = cos_inner.clamp(-1.0, 1.0).acos().to_degrees();
                    let outer = cos_outer.clamp(-1.0, 1.0).acos().to_degrees();
                    if outer > inner {
                        let diff = spot_profile_difference(*cos_inner, *cos_outer);
                        self.note(format!(
                            "lights[{i}]: spot falloff between {inner:.3} and {outer:.3} degrees is a smoothstep in cos theta in Turbid and linear in theta in Mitsuba (largest difference {diff:.3} of the peak intensity); equal inner and outer angles agree exactly"
                        ));
                    }
                    let s = self.spectrum(|l| intensity * spectrum.eval(l));
                    let up = if axis.cross(Vec3::Z).length() > 1e-3 {
                        Vec3::Z
                    } else {
                        Vec3::X
                    };
                    let b = &mut self.body;
                    let _ = writeln!(
                        b,
                        "    <!-- lights[{i}]: spot, {intensity} W/sr on the axis, full to {inner} deg, dark beyond {outer} deg. -->"
                    );
                    let _ = writeln!(b, "    <emitter type=\"spot\">");
                    let _ = writeln!(b, "        <transform name=\"to_world\">");
                    let _ = writeln!(
                        b,
                        "            <lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>",
                        v3(*position),
                        v3(*position + *axis),
                        v3(up)
                    );
                    let _ = writeln!(b, "        </transform>");
                    let _ = writeln!(b, "        <float name=\"cutoff_angle\" value=\"{outer}\"/>");
                    let _ = writeln!(b, "        <float name=\"beam_width\" value=\"{inner}\"/>");
                    let _ = writeln!(b, "        <spectrum name=\"intensity\" value=\"{s}\"/>");
                    let _ = writeln!(b, "        <ref id=\"water\"/>");
                    let _ = writeln!(b, "    </emitter>");
                }
                Light::Directional {
                    direction,
                    irradiance,
                    spectrum,
                } => {
                    let s = self.spectrum(|l| irradiance * spectrum.eval(l));
                    let b = &mut self.body;
                    let _ = writeln!(
                        b,
                        "    <!-- lights[{i}]: directional, {irradiance} W/m2 just below the surface (refraction already applied in Turbid's direction). -->"
                    );
                    let _ = writeln!(b, "    <emitter type=\"directional\">");
                    let _ = writeln!(b, "        <vector name=\"direction\" value=\"{}\"/>", v3(*direction));
                    let _ = writeln!(b, "        <spectrum name=\"irradiance\" value=\"{s}\"/>");
                    let _ = writeln!(b, "    </emitter>");
                }
            }
        }
    }

    fn shapes(&mut self, scene: &Scene) {
        let mut seafloor_meshes = Vec::new();
        for (i, mesh) in scene.geometry.meshes.iter().enumerate() {
            if mesh.indices.is_empty() {
                continue;
            }
            let material = &scene.materials[mesh.material];
            let mut vertex_colours = None;
            let bsdf = match material {
                Material::Diffuse { albedo } => {
                    // The ColorChecker's measured spectra have no Mitsuba equivalent: export its
                    // D65 colours as a bitmap (Mitsuba lifts it to spectra its own way) and say so.
                    let chart;
                    let albedo = if let Texture::ColorChecker = albedo {
                        self.note(format!(
                            "mesh {i}: the ColorChecker's measured spectra are exported as its D65 sRGB bitmap"
                        ));
                        let (w, h) = (600, 400);
                        let c = crate::color_checker::ColorChecker::get();
                        let texels = (0..w * h)
                            .map(|k| {
                                let uv = Vec2::new(
                                    ((k % w) as f32 + 0.5) / w as f32,
                                    1.0 - ((k / w) as f32 + 0.5) / h as f32,
                                );
                                c.srgb_at(uv)
                            })
                            .collect();
                        chart = Texture::Image(crate::texture::ImageTexture {
                            width: w,
                            height: h,
                            texels,
                        });
                        &chart
                    } else {
                        albedo
                    };
                    let reflectance = match albedo {
                        Texture::Constant(c) => {
                            let c = *c;
                            self.spectrum_element("reflectance", |l| crate::rgb_spectrum::reflectance(c, l))
                        }
                        Texture::Checkerboard { a, b, squares } => {
                            let (a, b) = (*a, *b);
                            if mesh.uvs.is_none() {
                                self.note(format!(
                                    "mesh {i}: a checkerboard on a mesh without texture coordinates"
                                ));
                            }
                            let sa = self.spectrum_element("color0", |l| crate::rgb_spectrum::reflectance(a, l));
                            let sb = self.spectrum_element("color1", |l| crate::rgb_spectrum::reflectance(b, l));
                            format!(
                                "<texture type=\"checkerboard\" name=\"reflectance\">\n                {sa}\n                {sb}\n                <transform name=\"to_uv\"><scale x=\"{s}\" y=\"{s}\"/></transform>\n            </texture>",
                                s = 0.5 * squares
                            )
                        }
                        Texture::Image(img) => {
                            let name = format!("{}_texture{i}.exr", self.file_stem());
                            let grey = img
                                .texels
                                .iter()
                                .all(|t| (t.x - t.y).abs() < 1e-4 && (t.y - t.z).abs() < 1e-4);
                            if !grey {
                                self.note(format!(
                                    "mesh {i}: a colour texture; Mitsuba lifts RGB to spectra by Jakob & Hanika 2019, Turbid by Mallett & Yuksel 2019 (equal for grey texels only)"
                                ));
                            }
                            if mesh.uvs.is_none() {
                                self.note(format!(
                                    "mesh {i}: an image texture on a mesh without texture coordinates"
                                ));
                            }
                            // Mitsuba's bitmap puts v = 0 at the file's first row, Turbid at the
                            // image's bottom row: write the rows bottom-up.
                            let mut rgb = Vec::with_capacity(img.texels.len() * 3);
                            for row in img.texels.chunks_exact(img.width.max(1)).rev() {
                                for t in row {
                                    rgb.extend_from_slice(&[t.x, t.y, t.z]);
                                }
                            }
                            match turbid_core::Image::from_interleaved_rgb(img.width, img.height, &rgb) {
                                Ok(image) => self.files.push(ExportedFile {
                                    name: name.clone(),
                                    contents: ExportedContents::Image(image),
                                }),
                                Err(e) => self.note(format!("mesh {i}: its texture could not be written: {e}")),
                            }
                            format!(
                                "<texture type=\"bitmap\" name=\"reflectance\">\n                <string name=\"filename\" value=\"{name}\"/>\n                <string name=\"filter_type\" value=\"bilinear\"/>\n                <string name=\"wrap_mode\" value=\"repeat\"/>\n            </texture>"
                            )
                        }
                        // Replaced by its bitmap above.
                        Texture::ColorChecker => self.spectrum_element("reflectance", |_| 0.18),
                        Texture::Seafloor { .. } => {
                            seafloor_meshes.push(i);
                            let colours: Vec<Vec3> = mesh
                                .positions
                                .iter()
                                .enumerate()
                                .map(|(k, p)| {
                                    let uv = mesh.uvs.as_ref().map_or(Vec2::ZERO, |u| u[k]);
                                    albedo.eval(uv, *p)
                                })
                                .collect();
                            vertex_colours = Some(colours);
                            "<texture type=\"mesh_attribute\" name=\"reflectance\">\n                <string name=\"name\" value=\"vertex_color\"/>\n            </texture>".to_string()
                        }
                    };
                    format!(
                        "<bsdf type=\"twosided\">\n            <bsdf type=\"diffuse\">\n            {reflectance}\n            </bsdf>\n        </bsdf>"
                    )
                }
                Material::Dielectric { ior } => format!(
                    "<bsdf type=\"dielectric\">\n            <float name=\"int_ior\" value=\"{ior}\"/>\n            <float name=\"ext_ior\" value=\"1\"/>\n        </bsdf>"
                ),
            };
            let name = format!("{}_mesh{i}.ply", self.file_stem());
            self.files.push(ExportedFile {
                name: name.clone(),
                contents: ExportedContents::Bytes(ply(mesh, vertex_colours.as_deref())),
            });
            let emitter = match mesh.emission {
                Some(e) => {
                    let em = &scene.emissions[e];
                    if em.two_sided {
                        self.note(format!(
                            "mesh {i}: two-sided emission; Mitsuba's area emitter emits from the front face only"
                        ));
                    }
                    let (r, spec) = (em.radiance, em.spectrum.clone());
                    let s = self.spectrum(|l| r * spec.eval(l));
                    format!(
                        "        <emitter type=\"area\">\n            <spectrum name=\"radiance\" value=\"{s}\"/>\n        </emitter>\n"
                    )
                }
                None => String::new(),
            };
            let interior = match material {
                Material::Dielectric { .. } => "",
                Material::Diffuse { .. } => "        <ref name=\"interior\" id=\"water\"/>\n",
            };
            let b = &mut self.body;
            let _ = writeln!(b, "    <shape type=\"ply\">");
            let _ = writeln!(b, "        <string name=\"filename\" value=\"{name}\"/>");
            let _ = writeln!(b, "        {bsdf}");
            b.push_str(&emitter);
            let _ = writeln!(b, "        <ref name=\"exterior\" id=\"water\"/>");
            b.push_str(interior);
            let _ = writeln!(b, "    </shape>");
        }
        if !seafloor_meshes.is_empty() {
            let list: Vec<String> = seafloor_meshes.iter().map(|i| i.to_string()).collect();
            self.note(format!(
                "meshes {}: the procedural seafloor albedo is exported as per-vertex colours (interpolated across triangles, lifted to spectra by Mitsuba's RGB model)",
                list.join(", ")
            ));
        }
    }

    fn file_stem(&self) -> String {
        self.stem.clone()
    }
}

fn phase_name(p: &PhaseFunction) -> &'static str {
    match p {
        PhaseFunction::FournierForand(_) => "Fournier-Forand",
        PhaseFunction::Petzold(_) => "Petzold",
        PhaseFunction::PureWater => "pure water",
        _ => "phase function",
    }
}

/// The largest difference, as a fraction of the peak, between Turbid's smoothstep-in-cos θ spot
/// profile and Mitsuba's linear-in-θ one with the same inner and outer angles.
pub fn spot_profile_difference(cos_inner: f32, cos_outer: f32) -> f32 {
    let (ti, to) = (cos_inner.acos(), cos_outer.acos());
    (0..=1000)
        .map(|k| {
            let t = ti + (to - ti) * k as f32 / 1000.0;
            let turbid = crate::light::smoothstep(cos_outer, cos_inner, t.cos());
            let mitsuba = if to > ti {
                ((to - t) / (to - ti)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (turbid - mitsuba).abs()
        })
        .fold(0.0, f32::max)
}

/// Values of a phase function p(cos θ) on `n` nodes regularly spaced in cos θ over [−1, 1], for
/// Mitsuba's `tabphase` (which interpolates linearly and normalises): node i holds the mean of
/// p over its cell [μᵢ − h/2, μᵢ + h/2] (half cells at the ends), so that the trapezoidal mass
/// of the table equals the function's mass and no mass moves by more than half a cell — what
/// matters for the sharply forward-peaked Petzold and Fournier–Forand functions, whose forward
/// cell holds a large share of the scattering.
pub fn tabulate_phase(p: impl Fn(ScatterAngle) -> f32, n: usize) -> Vec<f64> {
    let n = n.max(3);
    let h = 2.0 / (n - 1) as f64;
    // ∫ p dμ over [μ_a, μ_b] as ∫ p sin θ dθ over [θ(μ_b), θ(μ_a)], by Gauss–Legendre in θ (8
    // points), or in ln θ near θ = 0 where Petzold and FF are singular.
    let at = |theta: f64| {
        let s = (0.5 * theta).sin();
        p(ScatterAngle {
            cos: theta.cos() as f32,
            sin2_half: (s * s) as f32,
        }) as f64
    };
    const GX: [f64; 8] = [
        -0.960_289_856_497_536,
        -0.796_666_477_413_627,
        -0.525_532_409_916_329,
        -0.183_434_642_495_650,
        0.183_434_642_495_650,
        0.525_532_409_916_329,
        0.796_666_477_413_627,
        0.960_289_856_497_536,
    ];
    const GW: [f64; 8] = [
        0.101_228_536_290_376,
        0.222_381_034_453_374,
        0.313_706_645_877_887,
        0.362_683_783_378_362,
        0.362_683_783_378_362,
        0.313_706_645_877_887,
        0.222_381_034_453_374,
        0.101_228_536_290_376,
    ];
    let mass = |mu_a: f64, mu_b: f64| -> f64 {
        let (t0, t1) = (mu_b.clamp(-1.0, 1.0).acos(), mu_a.clamp(-1.0, 1.0).acos());
        if t0 <= 0.0 {
            // Near the forward direction: substitute θ = e^x, 400 midpoints in x from 1e-10 rad.
            let (x0, x1) = (1e-10f64.ln(), t1.ln());
            let m = 400;
            let dx = (x1 - x0) / m as f64;
            (0..m)
                .map(|k| {
                    let th = (x0 + (k as f64 + 0.5) * dx).exp();
                    at(th) * th.sin() * th * dx
                })
                .sum()
        } else {
            let (c, r) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
            GX.iter()
                .zip(GW)
                .map(|(x, w)| {
                    let th = c + r * x;
                    w * at(th) * th.sin() * r
                })
                .sum()
        }
    };
    (0..n)
        .map(|i| {
            let mu = -1.0 + i as f64 * h;
            let (a, b) = ((mu - 0.5 * h).max(-1.0), (mu + 0.5 * h).min(1.0));
            mass(a, b) / (b - a)
        })
        .collect()
}
