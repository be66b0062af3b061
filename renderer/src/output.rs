//! Writing a rendered frame (the frame contract of docs/contracts.md): `NAME.exr` (all layers, f32),
//! `NAME.png` (the 8-bit image as the camera stores it) and `NAME.json` (every parameter needed to
//! reproduce and to score the frame). The files are written under temporary names
//! (`.NAME.PID.partial.EXT`) and renamed into place together once all are written, the sidecar
//! last, so a failed or killed write never leaves a new EXR beside an old PNG and JSON;
//! temporaries that a killed process left for `NAME` are removed first.

use std::path::{Path, PathBuf};

use serde::Serialize;
use turbid_core::camera::{Camera, Pose};
use turbid_core::image::write_atomically;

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
    let written = write_staged(&staged, &staged_jpg, frame, scene, desc, scene_file, options);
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
/// left in `dir`.
fn remove_stale_partials(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix('.') else { continue };
        let pid = if let Some(after) = rest.strip_prefix(name).and_then(|r| r.strip_prefix('.')) {
            // `.NAME.PID.partial.EXT`
            after
                .split_once('.')
                .filter(|(_, tail)| tail.starts_with("partial."))
                .and_then(|(pid, _)| pid.parse::<u32>().ok())
        } else {
            // `.PID.NAME.EXT.tmp.EXT` (a single file written atomically)
            rest.split_once('.')
                .filter(|(_, tail)| tail.starts_with(&format!("{name}.")) && tail.contains(".tmp"))
                .and_then(|(pid, _)| pid.parse::<u32>().ok())
        };
        if pid.is_some_and(|p| !process_alive(p)) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Writes the frame's files under the `staged` names; returns whether a JPEG was written.
fn write_staged(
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
    let exposure = desc.render.exposure;
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let mut beauty = frame.image.rgb_layer("")?;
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
