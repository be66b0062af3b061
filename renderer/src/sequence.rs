//! Sequences: frames along the camera's trajectory over an evolving sea surface, with their
//! flicker-free and registration truths.
//!
//! Frame k is rendered at time t_k = k / fps with the camera on its trajectory
//! (`camera.motion`) at t_k and the sea surface at `surface.time_s` + t_k. Each frame writes
//! `NAME_kkkk.{exr,png,json}`, and — when the sea surface has waves — the flicker-free truth
//! `NAME_kkkk_flat.{exr,png,json}` (the same frame under the flat mean surface: the waves only
//! redistribute the transmitted light, so its mean irradiance is the same;
//! [`crate::build::set_surface`], as datasets use). `sequence.json` holds the registration
//! truth: every frame's pose `T_world_cam` and, for the plane z = `plane_z` (the mean height of
//! the geometry's vertices), the pinhole homography from the plane to the image and from frame
//! 0's image to frame k's ([`crate::dataset::truth::plane_to_image`]). `NAME_preview.gif` is an
//! animated preview at the sequence's frame rate: each frame's PNG beside its flicker-free truth.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DMat3;
use serde::Serialize;
use turbid_core::camera::{Housing, Lens};

use crate::RenderError;
use crate::build::{has_waves, set_surface};
use crate::dataset::truth::{pinhole_homography, plane_to_image, row_major};
use crate::description::SceneDescription;
use crate::output::{PoseRecord, write_frame};
use crate::render::{RenderOptions, render};
use crate::scene::Scene;

/// The most frames of one sequence.
pub const MAX_FRAMES: u32 = 100_000;

/// What to render: how many frames at which rate, into which folder, under which base name.
#[derive(Clone, Debug)]
pub struct SequenceOptions {
    /// Number of frames, 1 to [`MAX_FRAMES`].
    pub frames: u32,
    /// Frames per second, positive.
    pub fps: f64,
    /// Output folder.
    pub out: PathBuf,
    /// Base name of the files (`NAME_kkkk.*`).
    pub name: String,
}

/// The registration truth of one frame.
#[derive(Clone, Debug, Serialize)]
pub struct FrameRecord {
    /// Frame number, from 0.
    pub index: u32,
    /// Time of the frame in the sequence, seconds.
    pub time_s: f64,
    /// The frame's files (EXR, PNG, JSON).
    pub files: Vec<String>,
    /// The flicker-free truth's files (empty without waves).
    pub flat_files: Vec<String>,
    /// The camera's pose at the frame.
    pub pose: PoseRecord,
    /// Plane z = plane_z (world x, y, 1) → pixel (Turbid's convention), row-major, H₂₂ = 1.
    pub plane_to_image: [[f64; 3]; 3],
    /// Frame 0's pixels → this frame's pixels for points of the plane, row-major.
    pub from_frame0: [[f64; 3]; 3],
    /// Seconds the frame's pixel loop took.
    pub render_seconds: f64,
}

/// `sequence.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SequenceRecord {
    /// The scene file.
    pub scene_file: String,
    /// Number of frames.
    pub frames: u32,
    /// Frames per second.
    pub fps: f64,
    /// Height of the plane of the homographies, metres (mean of the geometry's vertices).
    pub plane_z: f64,
    /// Whether the homographies are exact: a pinhole lens and no housing (else they are the
    /// undistorted pinhole's and only the poses are exact).
    pub homographies_exact: bool,
    /// One record per frame.
    pub frame_records: Vec<FrameRecord>,
}

/// Renders the sequence of `scene` (built from `desc`, read from `scene_file`) and writes its
/// frames, truths, `sequence.json` and preview. `progress` is called after each frame with its
/// record and the seconds the frame took in all.
pub fn render_sequence(
    desc: &SceneDescription,
    scene_file: &Path,
    mut scene: Scene,
    options: &RenderOptions,
    sequence: &SequenceOptions,
    mut progress: impl FnMut(&FrameRecord, f64),
) -> Result<SequenceRecord, RenderError> {
    let frames = sequence.frames;
    if !(1..=MAX_FRAMES).contains(&frames) {
        return Err(RenderError::Option {
            option: "--frames",
            message: format!("{frames} must be between 1 and {MAX_FRAMES}"),
        });
    }
    if !(sequence.fps > 0.0 && sequence.fps.is_finite()) {
        return Err(RenderError::Option {
            option: "--fps",
            message: format!("{} must be a positive number", sequence.fps),
        });
    }
    let (out, name) = (&sequence.out, &sequence.name);
    let positions = scene.geometry.meshes.iter().flat_map(|m| m.positions.iter());
    let (sum, count) = positions.fold((0.0f64, 0usize), |(s, n), p| (s + p.z as f64, n + 1));
    let plane_z = if count > 0 { sum / count as f64 } else { 0.0 };
    let surface_t0 = desc.surface.as_ref().map_or(0.0, |s| s.time_s) as f64;
    let trajectory = scene.trajectory.clone();
    let waves = has_waves(&scene);
    let homographies_exact =
        matches!(scene.camera.lens, Lens::Pinhole) && matches!(scene.camera.housing, Housing::None);
    let files = |n: &str| vec![format!("{n}.exr"), format!("{n}.png"), format!("{n}.json")];
    let mut records = Vec::new();
    let mut preview = Vec::new();
    let mut h0 = DMat3::IDENTITY;
    for k in 0..frames {
        let start = Instant::now();
        let t = k as f64 / sequence.fps;
        scene.trajectory = trajectory.shifted(t);
        scene.pose = scene.trajectory.pose_at(0.0);
        let surface_t = (surface_t0 + t) as f32;
        let frame_name = format!("{name}_{k:04}");

        // The frame, then its flicker-free truth under the flat mean surface.
        set_surface(desc, scene_file, &mut scene, surface_t, false)?;
        let frame = render(&scene, options)?;
        write_frame(out, &frame_name, &frame, &scene, desc, scene_file, options)?;
        let mut flat_files = Vec::new();
        if waves {
            set_surface(desc, scene_file, &mut scene, surface_t, true)?;
            let flat = render(&scene, options)?;
            let flat_name = format!("{frame_name}_flat");
            write_frame(out, &flat_name, &flat, &scene, desc, scene_file, options)?;
            flat_files = files(&flat_name);
        }
        preview.push(preview_frame(out, &files(&frame_name)[1], flat_files.get(1))?);

        // Registration truth.
        let h = plane_to_image(&scene.camera, &scene.pose, plane_z);
        if k == 0 {
            h0 = h;
        }
        let record = FrameRecord {
            index: k,
            time_s: t,
            files: files(&frame_name),
            flat_files,
            pose: PoseRecord::new(&scene.pose),
            plane_to_image: row_major(h),
            from_frame0: row_major(pinhole_homography(h0, h)),
            render_seconds: frame.stats.seconds,
        };
        progress(&record, start.elapsed().as_secs_f64());
        records.push(record);
    }
    let record = SequenceRecord {
        scene_file: scene_file.display().to_string(),
        frames,
        fps: sequence.fps,
        plane_z,
        homographies_exact,
        frame_records: records,
    };
    let path = out.join("sequence.json");
    let written = serde_json::to_string_pretty(&record)
        .map_err(std::io::Error::other)
        .and_then(|text| std::fs::write(&path, text));
    written.map_err(|source| RenderError::Io { path, source })?;
    write_preview(&out.join(format!("{name}_preview.gif")), preview, sequence.fps)?;
    Ok(record)
}

/// One frame of the animated preview: the frame's PNG, and beside it (after a 4-pixel black
/// gap) its flicker-free truth where there is one.
fn preview_frame(dir: &Path, png: &str, flat_png: Option<&String>) -> Result<image::RgbImage, RenderError> {
    let read = |f: &str| -> Result<image::RgbImage, RenderError> {
        let path = dir.join(f);
        let image = image::open(&path).map_err(|e| RenderError::Io {
            path,
            source: std::io::Error::other(e),
        })?;
        Ok(image.to_rgb8())
    };
    let frame = read(png)?;
    let Some(flat) = flat_png else {
        return Ok(frame);
    };
    let flat = read(flat)?;
    const GAP: u32 = 4;
    let (w, h) = frame.dimensions();
    let mut both = image::RgbImage::new(2 * w + GAP, h);
    image::imageops::replace(&mut both, &frame, 0, 0);
    image::imageops::replace(&mut both, &flat, (w + GAP) as i64, 0);
    Ok(both)
}

/// Writes the animated preview at the sequence's rate (a frame shown 20 ms to 60 s).
fn write_preview(gif: &Path, preview: Vec<image::RgbImage>, fps: f64) -> Result<(), RenderError> {
    let Some(first) = preview.first() else {
        return Ok(());
    };
    let (w, h) = (first.width() as usize, first.height() as usize);
    let rgb: Vec<Vec<u8>> = preview.into_iter().map(|p| p.into_raw()).collect();
    let frame_ms = (1000.0 / fps).round().clamp(20.0, 60_000.0) as u32;
    turbid_core::image::write_animated_gif(gif, w, h, &rgb, frame_ms)?;
    Ok(())
}
