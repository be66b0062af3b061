//! Writing a rendered frame (the frame contract of docs/contracts.md): `NAME.exr` (all layers, f32),
//! `NAME.png` (the 8-bit image as the camera stores it) and `NAME.json` (every parameter needed to
//! reproduce and to score the frame). The files are written under temporary names
//! (`.NAME.PID.partial.EXT`) and renamed into place together once all are written, the sidecar
//! last, so a failed write never leaves a new EXR beside an old PNG and JSON; temporaries that a
//! killed process left for `NAME` are removed first. The sidecar records each image file's size
//! and SHA-256 (`files`): a process killed between two renames leaves files that disagree with
//! the sidecar, which [`verify_frame`] reports.

use std::path::{Path, PathBuf};

use serde::Serialize;
use turbid_core::camera::{Camera, Pose};
use turbid_core::image::write_atomically;

use crate::dataset::FileRecord;
use crate::dataset::manifest::sha256_file;
use crate::description::SceneDescription;
use crate::error::RenderError;
use crate::film::FRAME_CHANNELS;
use crate::phase::PhaseFunction;
use crate::render::{RenderOptions, RenderStats, RenderedFrame};
use crate::scene::Scene;
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN};

/// The JSON sidecar of a frame.
#[derive(Serialize)]
pub struct FrameMetadata<'a> {
    /// Turbid's version.
    pub turbid_version: &'static str,
    /// The scene file.
    pub scene_file: String,
    /// Channels of the EXR and what they hold.
    pub channels: Vec<&'static str>,
    /// The exact camera (intrinsics in pixels; Turbid's pixel convention, see turbid-core).
    pub camera: &'a Camera,
    /// The camera pose `T_world_cam`.
    pub pose: PoseRecord,
    /// Water optical properties at 10 nm steps.
    pub water: WaterRecord,
    /// Render options (spp, seed, integrator).
    pub options: &'a RenderOptions,
    /// Statistics and timing.
    pub stats: RenderStats,
    /// Paths per second.
    pub paths_per_second: f64,
    /// Exposure multiplier applied for the PNG.
    pub png_exposure: f32,
    /// The camera's motion.
    pub trajectory: &'a turbid_core::camera::Trajectory,
    /// The sensor, if the stored image was simulated.
    pub sensor: Option<&'a turbid_core::sensor::Sensor>,
    /// The noise parameters the sensor used (gain, read noise, seed), if any.
    pub sensor_noise: Option<turbid_core::sensor::NoiseParameters>,
    /// The full scene description as parsed.
    pub scene: &'a SceneDescription,
    /// The image files written with this sidecar, with their sizes and SHA-256.
    pub files: Vec<FileRecord>,
}

/// A pose in the sidecar.
#[derive(Clone, Debug, Serialize)]
pub struct PoseRecord {
    /// Rotation camera → world as a quaternion (x, y, z, w).
    pub rotation_xyzw: [f64; 4],
    /// Camera centre in the world, metres.
    pub translation: [f64; 3],
    /// The 4×4 matrix `T_world_cam`, row-major.
    pub matrix_row_major: [[f64; 4]; 4],
}

impl PoseRecord {
    /// From a pose.
    pub fn new(p: &Pose) -> Self {
        let m = glam::DMat4::from_rotation_translation(p.rotation, p.translation).transpose();
        Self {
            rotation_xyzw: p.rotation.to_array(),
            translation: p.translation.to_array(),
            matrix_row_major: [
                m.x_axis.to_array(),
                m.y_axis.to_array(),
                m.z_axis.to_array(),
                m.w_axis.to_array(),
            ],
        }
    }
}

/// Water IOPs tabulated for the sidecar.
#[derive(Serialize)]
pub struct WaterRecord {
    /// Wavelengths, nm.
    pub wavelength_nm: Vec<f32>,
    /// Absorption a(λ), 1/m.
    pub absorption_per_m: Vec<f32>,
    /// Scattering b(λ), 1/m.
    pub scattering_per_m: Vec<f32>,
    /// Phase function.
    pub phase: PhaseFunction,
    /// Water surface height, metres (world z), if any.
    pub surface_z: Option<f32>,
}

/// Paths of the three files of a frame.
pub struct FramePaths {
    /// Multi-layer EXR.
    pub exr: PathBuf,
    /// 8-bit PNG.
    pub png: PathBuf,
    /// JSON sidecar.
    pub json: PathBuf,
}

/// Writes `NAME.exr`, `NAME.png` and `NAME.json` into `dir` (created if missing).
pub fn write_frame(
    dir: &Path,
    name: &str,
    frame: &RenderedFrame,
    scene: &Scene,
    desc: &SceneDescription,
    scene_file: &Path,
    options: &RenderOptions,
) -> Result<FramePaths, RenderError> {
    std::fs::create_dir_all(dir).map_err(|e| RenderError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    remove_stale_partials(dir, name);
    let paths = FramePaths {
        exr: dir.join(format!("{name}.exr")),
        png: dir.join(format!("{name}.png")),
        json: dir.join(format!("{name}.json")),
    };
    let jpg = dir.join(format!("{name}.jpg"));
    let staged = FramePaths {
        exr: partial_path(dir, name, "exr"),
        png: partial_path(dir, name, "png"),
        json: partial_path(dir, name, "json"),
    };
    let staged_jpg = partial_path(dir, name, "jpg");
    let written = write_staged(name, &staged, &staged_jpg, frame, scene, desc, scene_file, options);
    let renamed = written.and_then(|has_jpg| {
        let mut moves = vec![(&staged.exr, &paths.exr), (&staged.png, &paths.png)];
        if has_jpg {
            moves.push((&staged_jpg, &jpg));
        }
        moves.push((&staged.json, &paths.json));
        for (from, to) in moves {
            std::fs::rename(from, to).map_err(|e| RenderError::Io {
                path: to.clone(),
                source: e,
            })?;
        }
        Ok(())
    });
    if renamed.is_err() {
        for p in [&staged.exr, &staged.png, &staged.json, &staged_jpg] {
            let _ = std::fs::remove_file(p);
        }
    }
    renamed.map(|()| paths)
}

/// The temporary name of `NAME.EXT` in `dir` while this process writes it.
fn partial_path(dir: &Path, name: &str, ext: &str) -> PathBuf {
    dir.join(format!(".{name}.{}.partial.{ext}", std::process::id()))
}

/// Whether process `pid` may still be running (and so own its temporaries). Where `/proc` does
/// not exist, only this process counts as running.
fn process_alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes `.NAME.PID.partial.*` and `.PID.NAME.*.tmp*` files that a process no longer running
/// left in `dir`, including the atomic writer's temporaries of staged files
/// (`.PID..NAME.PID.partial.EXT.tmp.EXT`).
fn remove_stale_partials(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        if stale_owner(&file, name).is_some_and(|p| !process_alive(p)) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The process id in a temporary file name of frame `name`, if `file` is one.
fn stale_owner(file: &str, name: &str) -> Option<u32> {
    let rest = file.strip_prefix('.')?;
    if let Some(after) = rest.strip_prefix(name).and_then(|r| r.strip_prefix('.')) {
        // `.NAME.PID.partial.EXT`
        let (pid, tail) = after.split_once('.')?;
        return tail.starts_with("partial.").then(|| pid.parse().ok()).flatten();
    }
    // `.PID.FILE.tmp.EXT`, a file written atomically, where FILE is `NAME.EXT` or a staged name.
    let (pid, inner) = rest.split_once('.')?;
    let pid = pid.parse().ok()?;
    let ours = inner.contains(".tmp") && (inner.starts_with(&format!("{name}.")) || stale_owner(inner, name).is_some());
    ours.then_some(pid)
}

/// The exposure that maps the 99th percentile of the per-pixel larger luminance of `beauty`
/// (I) and `clean` (J) to `target`, so that neither the stored image nor the clean reference
/// clips; `None` for a frame without light.
fn auto_exposure(beauty: &turbid_core::Image, clean: &turbid_core::Image, target: f32) -> Option<f32> {
    let luminance = |img: &turbid_core::Image, i: usize| {
        0.2126 * img.plane_at(0)[i] + 0.7152 * img.plane_at(1)[i] + 0.0722 * img.plane_at(2)[i]
    };
    let mut y: Vec<f32> = (0..beauty.pixel_count())
        .map(|i| luminance(beauty, i).max(luminance(clean, i)))
        .filter(|v| v.is_finite())
        .collect();
    if y.is_empty() {
        return None;
    }
    let k = ((y.len() - 1) as f64 * 0.99).round() as usize;
    let (_, p99, _) = y.select_nth_unstable_by(k, f32::total_cmp);
    (*p99 > 0.0).then(|| target / *p99)
}

/// Writes the frame's files under the `staged` names; returns whether a JPEG was written.
fn write_staged(
    name: &str,
    paths: &FramePaths,
    jpg: &Path,
    frame: &RenderedFrame,
    scene: &Scene,
    desc: &SceneDescription,
    scene_file: &Path,
    options: &RenderOptions,
) -> Result<bool, RenderError> {
    frame.image.write_exr(&paths.exr)?;
    // The stored image: the radiance arriving at the port, times the port's Fresnel transmittance
    // at each pixel centre and `render.exposure`, through the sensor if one is given.
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let mut beauty = frame.image.rgb_layer("")?;
    let exposure = match desc.render.auto_exposure {
        Some(target) => {
            auto_exposure(&beauty, &frame.image.rgb_layer("clean")?, target).unwrap_or(desc.render.exposure)
        }
        None => desc.render.exposure,
    };
    let port = !matches!(scene.camera.housing, turbid_core::camera::Housing::None);
    for y in 0..h {
        for x in 0..w {
            let f = if port {
                let centre = glam::DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                scene
                    .camera
                    .back_project(centre, 550.0)
                    .map_or(0.0, |r| r.transmittance) as f32
            } else {
                1.0
            };
            for c in 0..3 {
                let v = beauty.get(x, y, c);
                beauty.set(x, y, c, v * f * exposure);
            }
        }
    }
    let mut noise = None;
    let mut has_jpg = false;
    match &scene.sensor {
        Some(sensor) => {
            let out = turbid_core::sensor::apply_sensor(&beauty, sensor, &scene.camera, options.seed)?;
            turbid_core::image::write_png_rgb8(&paths.png, w, h, &out.stored_srgb8)?;
            if let Some(jpeg) = &out.jpeg {
                write_atomically(jpg, |tmp| {
                    std::fs::write(tmp, jpeg).map_err(|e| turbid_core::CoreError::Io {
                        path: jpg.to_path_buf(),
                        source: e,
                    })
                })?;
                has_jpg = true;
            }
            noise = Some(out.noise);
        }
        None => beauty.write_png(&paths.png)?,
    }
    let mut files = Vec::new();
    for (staged, ext) in [(paths.exr.as_path(), "exr"), (paths.png.as_path(), "png"), (jpg, "jpg")] {
        if ext == "jpg" && !has_jpg {
            continue;
        }
        files.push(record_of(staged, &format!("{name}.{ext}"))?);
    }
    let wavelengths: Vec<f32> = (0..)
        .map(|i| LAMBDA_MIN + 10.0 * i as f32)
        .take_while(|l| *l <= LAMBDA_MAX)
        .collect();
    let meta = FrameMetadata {
        turbid_version: env!("CARGO_PKG_VERSION"),
        scene_file: scene_file.display().to_string(),
        channels: FRAME_CHANNELS.to_vec(),
        camera: &scene.camera,
        pose: PoseRecord::new(&scene.pose),
        water: WaterRecord {
            absorption_per_m: wavelengths.iter().map(|&l| scene.medium.sigma_a.eval(l)).collect(),
            scattering_per_m: wavelengths.iter().map(|&l| scene.medium.sigma_s.eval(l)).collect(),
            wavelength_nm: wavelengths,
            phase: scene.medium.phase.clone(),
            surface_z: scene.medium.surface_z,
        },
        options,
        stats: frame.stats,
        paths_per_second: frame.stats.paths as f64 / frame.stats.seconds.max(1e-9),
        png_exposure: exposure,
        trajectory: &scene.trajectory,
        sensor: scene.sensor.as_ref(),
        sensor_noise: noise,
        scene: desc,
        files,
    };
    let json = serde_json::to_string_pretty(&meta).map_err(|e| RenderError::Syntax {
        path: paths.json.clone(),
        message: e.to_string(),
    })?;
    write_atomically(&paths.json, |tmp| {
        std::fs::write(tmp, &json).map_err(|e| turbid_core::CoreError::Io {
            path: paths.json.clone(),
            source: e,
        })
    })?;
    Ok(has_jpg)
}

/// The size and SHA-256 of the file at `path`, recorded under the name `name`.
fn record_of(path: &Path, name: &str) -> Result<FileRecord, RenderError> {
    let (sha256, bytes) = sha256_file(path).map_err(|e| match e {
        crate::dataset::DatasetError::Io { path, source } => RenderError::Io { path, source },
        other => RenderError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(other.to_string()),
        },
    })?;
    Ok(FileRecord {
        path: name.to_string(),
        bytes,
        sha256,
    })
}

/// Checks that the files of frame `name` in `dir` are those its sidecar `NAME.json` lists (size
/// and SHA-256). A mismatch means that a write was interrupted between two renames, or that a
/// file was changed since; the error names the file.
pub fn verify_frame(dir: &Path, name: &str) -> Result<(), RenderError> {
    let json = dir.join(format!("{name}.json"));
    let syntax = |message: String| RenderError::Syntax {
        path: json.clone(),
        message,
    };
    let text = std::fs::read_to_string(&json).map_err(|e| RenderError::Io {
        path: json.clone(),
        source: e,
    })?;
    let sidecar: serde_json::Value = serde_json::from_str(&text).map_err(|e| syntax(e.to_string()))?;
    let files: Vec<FileRecord> =
        serde_json::from_value(sidecar["files"].clone()).map_err(|e| syntax(format!("key `files`: {e}")))?;
    for f in files {
        let path = dir.join(&f.path);
        let found = record_of(&path, &f.path)?;
        if found != f {
            return Err(syntax(format!(
                "`files`: {} has {} bytes, SHA-256 {}, but the sidecar lists {} bytes, {} \
                 (an interrupted write or a changed file: render the frame again)",
                path.display(),
                found.bytes,
                found.sha256,
                f.bytes,
                f.sha256
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::stale_owner;

    #[test]
    fn temporaries_of_a_frame_are_recognised_and_others_are_not() {
        for (file, owner) in [
            (".s.17.partial.exr", Some(17)),
            (".17.s.json.tmp.json", Some(17)),
            (".17..s.17.partial.exr.tmp.exr", Some(17)),
            (".17.s2.exr.tmp.exr", None),
            (".s2.17.partial.exr", None),
            (".17.other.exr.tmp.exr", None),
            (".s.17.exr", None),
            ("s.exr", None),
        ] {
            assert_eq!(stale_owner(file, "s"), owner, "{file}");
        }
    }
}
