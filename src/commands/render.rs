//! `turbid render SCENE --out DIR [--spp N] [--seed S] [--threads N] [--resolution WxH]
//! [--frames N --fps F]`.
//!
//! With `--frames`, a sequence: frame k is rendered at time t_k = k / fps with the camera on its
//! trajectory (`camera.motion`) at t_k and the sea surface at `surface.time_s` + t_k. Each frame
//! writes `NAME_kkkk.{exr,png,json}`, and — when the scene has a sun or sky — the flicker-free
//! truth `NAME_kkkk_flat.{exr,png,json}` (the same frame under the flat mean surface: the waves
//! only redistribute the transmitted light, so its mean irradiance is the same). `sequence.json`
//! holds the registration truth: every frame's pose `T_world_cam` and, for the plane
//! z = `plane_z` (the seafloor's mean height), the pinhole homography from the plane to the image
//! and from frame 0's image to frame k's. `NAME_preview.gif` is an animated preview at the
//! sequence's frame rate: each frame's PNG beside its flicker-free truth.

use std::path::PathBuf;

use anyhow::Context;
use turbid_render::build::{Overrides, apply_overrides, build_scene, load_description};
use turbid_render::output::write_frame;
use turbid_render::render::{RenderOptions, render};

/// Arguments of `turbid render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML; keys in scenes/README.md).
    pub scene: PathBuf,
    /// Output folder; created if missing. Receives NAME.exr, NAME.png and NAME.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Samples per pixel (overrides `render.spp`).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Random seed (overrides `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: one per core). The output does not depend on it.
    #[arg(long, value_parser = super::parse_threads)]
    pub threads: Option<usize>,
    /// Image size as WIDTHxHEIGHT (overrides `render.resolution`; the field of view is kept).
    #[arg(long, value_parser = parse_resolution)]
    pub resolution: Option<[u32; 2]>,
    /// Base name of the output files (default: the scene file's stem): a file name, not a path.
    #[arg(long, value_parser = parse_name)]
    pub name: Option<String>,
    /// Render a sequence of this many frames (with flicker-free truth and registration truth).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Frames per second of a sequence.
    #[arg(long, default_value_t = 24.0)]
    pub fps: f64,
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_resolution(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("width '{w}' is not a whole number"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("height '{h}' is not a whole number"))?;
    if w == 0 || h == 0 {
        return Err(format!("resolution {w}x{h} has no pixels"));
    }
    Ok([w, h])
}

/// Parses `--name`: a base name that stays inside `--out` (no separators, not `.` or `..`, no
/// leading dot, which would hide the files and collide with the temporaries).
pub fn parse_name(s: &str) -> Result<String, String> {
    if s.is_empty() || s.starts_with('.') || s.contains(['/', '\\', '\0']) || s.len() > 200 {
        return Err(format!(
            "'{s}' is not a file base name: no '/', '\\' or leading '.', at most 200 bytes"
        ));
    }
    Ok(s.to_string())
}

/// Fails unless `out` is a folder or does not exist yet (checked before rendering).
pub fn check_out_folder(out: &std::path::Path) -> anyhow::Result<()> {
    if out.exists() && !out.is_dir() {
        anyhow::bail!("--out {}: exists and is not a folder", out.display());
    }
    Ok(())
}

/// Renders the scene and writes the frame.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    check_out_folder(&args.out)?;
    let mut desc = load_description(&args.scene)?;
    apply_overrides(
        &mut desc,
        &Overrides {
            resolution: args.resolution,
            spp: args.spp,
            seed: args.seed,
        },
    );
    let scene = build_scene(&desc, &args.scene)?;
    if let Some(frames) = args.frames {
        return sequence::run(args, &desc, scene, frames);
    }
    let r = &desc.render;
    let options = RenderOptions::from_section(r, args.threads, true);
    let name = base_name(args);
    refuse_overwriting_scene(args, &name)?;
    let frame = render(&scene, &options).map_err(anyhow::Error::msg)?;
    let paths = write_frame(&args.out, &name, &frame, &scene, &desc, &args.scene, &options)
        .with_context(|| format!("writing the frame into {}", args.out.display()))?;
    let s = frame.stats;
    println!(
        "rendered {}x{} at {} spp in {:.2} s ({:.3} Mpaths/s, {:.3} Mrays/s, {} threads)",
        scene.camera.width,
        scene.camera.height,
        options.spp,
        s.seconds,
        s.paths as f64 / s.seconds / 1e6,
        s.rays as f64 / s.seconds / 1e6,
        s.threads
    );
    println!(
        "wrote {}, {}, {}",
        paths.exr.display(),
        paths.png.display(),
        paths.json.display()
    );
    Ok(())
}

/// Fails if one of the output files would replace the scene file itself.
fn refuse_overwriting_scene(args: &RenderArgs, name: &str) -> anyhow::Result<()> {
    let scene = std::fs::canonicalize(&args.scene).with_context(|| format!("{}", args.scene.display()))?;
    for ext in ["exr", "png", "json", "jpg"] {
        let out = args.out.join(format!("{name}.{ext}"));
        if std::fs::canonicalize(&out).is_ok_and(|o| o == scene) {
            anyhow::bail!(
                "{}: the output {} would overwrite the scene file",
                args.scene.display(),
                out.display()
            );
        }
    }
    Ok(())
}

/// The output files' base name: `--name` or the scene file's stem.
fn base_name(args: &RenderArgs) -> String {
    match &args.name {
        Some(n) => n.clone(),
        None => args
            .scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "frame".into()),
    }
}

/// Sequences: frames along the trajectory over an evolving surface, with their truths.
mod sequence {
    use anyhow::Context;
    use glam::{DMat3, DVec3};
    use serde::Serialize;
    use turbid_core::camera::{Keyframe, Pose, Trajectory};
    use turbid_render::description::SceneDescription;
    use turbid_render::output::{PoseRecord, write_frame};
    use turbid_render::render::{RenderOptions, render};
    use turbid_render::scene::Scene;

    use super::RenderArgs;

    /// The registration truth of one frame.
    #[derive(Serialize)]
    struct FrameRecord {
        index: u32,
        time_s: f64,
        files: Vec<String>,
        flat_files: Vec<String>,
        pose: PoseRecord,
        /// Plane z = plane_z (world x, y, 1) → pixel (Turbid's convention), row-major, H₂₂ = 1.
        plane_to_image: [[f64; 3]; 3],
        /// Frame 0's pixels → this frame's pixels for points of the plane, row-major.
        from_frame0: [[f64; 3]; 3],
        render_seconds: f64,
    }

    #[derive(Serialize)]
    struct SequenceRecord {
        scene_file: String,
        frames: u32,
        fps: f64,
        /// Height of the plane of the homographies, metres (mean of the geometry's vertices).
        plane_z: f64,
        /// Whether the homographies are exact: a pinhole lens and no housing (else they are the
        /// undistorted pinhole's and only the poses are exact).
        homographies_exact: bool,
        frame_records: Vec<FrameRecord>,
    }

    /// The trajectory seen from a frame starting at `t`: its time 0 is the sequence's time `t`.
    pub fn shifted(trajectory: &Trajectory, t: f64) -> Trajectory {
        match trajectory {
            Trajectory::Static { pose } => Trajectory::Static { pose: *pose },
            Trajectory::ConstantVelocity {
                linear_velocity_m_s,
                angular_velocity_rad_s,
                ..
            } => Trajectory::ConstantVelocity {
                pose: trajectory.pose_at(t),
                time_s: 0.0,
                linear_velocity_m_s: *linear_velocity_m_s,
                angular_velocity_rad_s: *angular_velocity_rad_s,
            },
            Trajectory::Keyframes { keyframes } => Trajectory::Keyframes {
                keyframes: keyframes
                    .iter()
                    .map(|k| Keyframe {
                        time_s: k.time_s - t,
                        pose: k.pose,
                    })
                    .collect(),
            },
        }
    }

    /// K [r1 r2 (z0 e3 − t)] in camera coordinates: the homography of the plane z = z0.
    pub fn plane_homography(scene: &Scene, pose: &Pose, z0: f64) -> DMat3 {
        let k = scene.camera.intrinsics;
        let kmat = DMat3::from_cols(
            DVec3::new(k.fx, 0.0, 0.0),
            DVec3::new(0.0, k.fy, 0.0),
            DVec3::new(k.cx, k.cy, 1.0),
        );
        let rt = DMat3::from_quat(pose.rotation).transpose();
        let c3 = rt * (DVec3::new(0.0, 0.0, z0) - pose.translation);
        let h = kmat * DMat3::from_cols(rt * DVec3::X, rt * DVec3::Y, c3);
        h * (1.0 / h.z_axis.z)
    }

    fn rows(m: DMat3) -> [[f64; 3]; 3] {
        let t = m.transpose();
        [t.x_axis.to_array(), t.y_axis.to_array(), t.z_axis.to_array()]
    }

    pub fn run(args: &RenderArgs, desc: &SceneDescription, mut scene: Scene, frames: u32) -> anyhow::Result<()> {
        if frames == 0 || frames > 100_000 {
            anyhow::bail!("--frames {frames} must be between 1 and 100000");
        }
        if !(args.fps > 0.0 && args.fps.is_finite()) {
            anyhow::bail!("--fps {} must be a positive number", args.fps);
        }
        let r = &desc.render;
        let options = RenderOptions::from_section(r, args.threads, true);
        let name = super::base_name(args);
        let (mut sum, mut count, mut lowest) = (0.0f64, 0usize, f32::INFINITY);
        for m in &scene.geometry.meshes {
            for p in &m.positions {
                sum += p.z as f64;
                count += 1;
                lowest = lowest.min(p.z);
            }
        }
        let plane_z = if count > 0 { sum / count as f64 } else { 0.0 };
        let surface_t0 = desc.surface.as_ref().map_or(0.0, |s| s.time_s) as f64;
        let trajectory = scene.trajectory.clone();
        let homographies_exact = matches!(scene.camera.lens, turbid_core::camera::Lens::Pinhole)
            && matches!(scene.camera.housing, turbid_core::camera::Housing::None);
        let mut records = Vec::new();
        let mut preview = Vec::new();
        let mut h0_inv = DMat3::IDENTITY;
        for k in 0..frames {
            let t = k as f64 / args.fps;
            scene.trajectory = shifted(&trajectory, t);
            scene.pose = scene.trajectory.pose_at(0.0);
            let frame_name = format!("{name}_{k:04}");
            let files = |n: &str| vec![format!("{n}.exr"), format!("{n}.png"), format!("{n}.json")];
            let start = std::time::Instant::now();
            let mut flat_files = Vec::new();
            if scene.sun_sky.is_some() {
                scene.sun_sky =
                    turbid_render::build::sun_sky(desc, &args.scene, lowest, (surface_t0 + t) as f32, false)?;
            }
            let frame = render(&scene, &options).map_err(anyhow::Error::msg)?;
            write_frame(&args.out, &frame_name, &frame, &scene, desc, &args.scene, &options)
                .with_context(|| format!("writing frame {k} into {}", args.out.display()))?;
            if scene.sun_sky.is_some() {
                scene.sun_sky =
                    turbid_render::build::sun_sky(desc, &args.scene, lowest, (surface_t0 + t) as f32, true)?;
                let flat = render(&scene, &options).map_err(anyhow::Error::msg)?;
                let flat_name = format!("{frame_name}_flat");
                write_frame(&args.out, &flat_name, &flat, &scene, desc, &args.scene, &options)
                    .with_context(|| format!("writing the flicker-free truth of frame {k}"))?;
                flat_files = files(&flat_name);
            }
            preview.push(preview_frame(&args.out, &files(&frame_name)[1], flat_files.get(1))?);
            let h = plane_homography(&scene, &scene.pose, plane_z);
            if k == 0 {
                h0_inv = h.inverse();
            }
            let from0 = h * h0_inv;
            let from0 = from0 * (1.0 / from0.z_axis.z);
            let seconds = start.elapsed().as_secs_f64();
            println!(
                "frame {}/{frames} (t = {t:.3} s) in {seconds:.2} s ({:.2} s for the frame itself)",
                k + 1,
                frame.stats.seconds
            );
            records.push(FrameRecord {
                index: k,
                time_s: t,
                files: files(&frame_name),
                flat_files,
                pose: PoseRecord::new(&scene.pose),
                plane_to_image: rows(h),
                from_frame0: rows(from0),
                render_seconds: frame.stats.seconds,
            });
        }
        let record = SequenceRecord {
            scene_file: args.scene.display().to_string(),
            frames,
            fps: args.fps,
            plane_z,
            homographies_exact,
            frame_records: records,
        };
        let path = args.out.join("sequence.json");
        std::fs::write(&path, serde_json::to_string_pretty(&record)?)
            .with_context(|| format!("writing {}", path.display()))?;
        let gif = args.out.join(format!("{name}_preview.gif"));
        if let Some(first) = preview.first() {
            let (w, h) = (first.width() as usize, first.height() as usize);
            let rgb: Vec<Vec<u8>> = preview.into_iter().map(|p| p.into_raw()).collect();
            let frame_ms = (1000.0 / args.fps).round().clamp(20.0, 60_000.0) as u32;
            turbid_core::image::write_animated_gif(&gif, w, h, &rgb, frame_ms)
                .with_context(|| format!("writing the animated preview {}", gif.display()))?;
        }
        println!("wrote {frames} frames, {} and {}", path.display(), gif.display());
        Ok(())
    }

    /// One frame of the animated preview: the frame's PNG, and beside it (after a 4-pixel black
    /// gap) its flicker-free truth where there is one.
    fn preview_frame(dir: &std::path::Path, png: &str, flat_png: Option<&String>) -> anyhow::Result<image::RgbImage> {
        let read = |f: &str| -> anyhow::Result<image::RgbImage> {
            let p = dir.join(f);
            Ok(image::open(&p)
                .with_context(|| format!("reading back {} for the preview", p.display()))?
                .to_rgb8())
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
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"
[render]
resolution = [24, 16]
spp = 2
max_depth = 2
[camera]
position = [0.0, -0.5, 1.2]
look_at = [0.0, 0.3, 0.0]
fov_deg = 60.0
motion = { linear_velocity_m_s = [0.2, 0.1, 0.0], angular_velocity_deg_s = [0.0, 0.0, 3.0] }
[water]
preset = "clear-ocean"
surface_z = 2.0
[sun]
elevation_deg = 65.0
[sky]
irradiance_w_m2 = 100.0
[surface]
waves = "phillips"
[caustics]
cells = 64
levels = 4
photons_per_cell = 1
[[objects]]
shape = { type = "rectangle", center = [0.0, 0.0, 0.0], size = [6.0, 6.0] }
material = { type = "checkerboard", a = [0.8, 0.8, 0.8], b = [0.2, 0.2, 0.2], squares = 6.0 }
"#;

    /// The sequence command end to end: frames, flicker-free truths and registration truth, with
    /// the homography checked against turbid-core's projection of plane points.
    #[test]
    fn a_tiny_sequence_writes_frames_truths_and_registration() {
        let dir = tempfile::tempdir().expect("tempdir");
        let scene_path = dir.path().join("tiny.toml");
        std::fs::write(&scene_path, TINY).expect("write scene");
        let out = dir.path().join("seq");
        let args = RenderArgs {
            scene: scene_path.clone(),
            out: out.clone(),
            spp: None,
            seed: None,
            threads: Some(2),
            resolution: None,
            name: None,
            frames: Some(3),
            fps: 10.0,
        };
        run(&args).expect("sequence renders");
        // The animated preview: three frames, each the frame beside its flicker-free truth.
        let gif = std::fs::File::open(out.join("tiny_preview.gif")).expect("preview written");
        let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(gif)).expect("a GIF");
        let frames = image::AnimationDecoder::into_frames(decoder)
            .collect_frames()
            .expect("frames decode");
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[0].buffer().dimensions(), (2 * 24 + 4, 16));
        assert_eq!(frames[0].delay().numer_denom_ms(), (100, 1));
        for k in 0..3 {
            for suffix in ["", "_flat"] {
                for ext in ["exr", "png", "json"] {
                    let f = out.join(format!("tiny_{k:04}{suffix}.{ext}"));
                    assert!(f.is_file(), "{} missing", f.display());
                }
            }
        }
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("sequence.json")).expect("json")).expect("parses");
        let recs = j["frame_records"].as_array().expect("frames");
        assert_eq!(recs.len(), 3);
        // The flat truth differs from the wavy frame (caustics) but has the same mean brightness.
        let a = turbid_core::Image::read(&out.join("tiny_0002.exr")).expect("exr");
        let b = turbid_core::Image::read(&out.join("tiny_0002_flat.exr")).expect("exr");
        let (pa, pb) = (a.plane("clean.G").expect("clean"), b.plane("clean.G").expect("clean"));
        assert!(pa.iter().zip(pb).any(|(x, y)| (x - y).abs() > 1e-3 * y.abs().max(1e-6)));
        // Homography from frame 0 to frame 2 against projecting plane points with each frame's pose.
        let desc = turbid_render::build::load_description(&scene_path).expect("desc");
        let scene = turbid_render::build::build_scene(&desc, &scene_path).expect("scene");
        let h: Vec<f64> = recs[2]["from_frame0"]
            .as_array()
            .expect("rows")
            .iter()
            .flat_map(|r| {
                r.as_array()
                    .expect("row")
                    .iter()
                    .map(|v| v.as_f64().expect("num"))
                    .collect::<Vec<_>>()
            })
            .collect();
        let plane_z = j["plane_z"].as_f64().expect("plane");
        let (p0, p2) = (scene.trajectory.pose_at(0.0), scene.trajectory.pose_at(0.2));
        for (x, y) in [(0.1, 0.2), (-0.4, 0.6), (0.3, -0.1)] {
            let w = glam::DVec3::new(x, y, plane_z);
            let project = |p: &turbid_core::camera::Pose| {
                let c = p.rotation.inverse() * (w - p.translation);
                scene.camera.project(c, 550.0).expect("visible")
            };
            let (u0, u2) = (project(&p0), project(&p2));
            let v = [
                h[0] * u0.x + h[1] * u0.y + h[2],
                h[3] * u0.x + h[4] * u0.y + h[5],
                h[6] * u0.x + h[7] * u0.y + h[8],
            ];
            let mapped = glam::DVec2::new(v[0] / v[2], v[1] / v[2]);
            assert!((mapped - u2).length() < 1e-6, "{mapped} vs {u2}");
        }
    }

    #[test]
    fn bad_sequence_arguments_are_errors() {
        let dir = tempfile::tempdir().expect("tempdir");
        let scene_path = dir.path().join("tiny.toml");
        std::fs::write(&scene_path, TINY).expect("write scene");
        let mut args = RenderArgs {
            scene: scene_path,
            out: dir.path().join("o"),
            spp: None,
            seed: None,
            threads: Some(1),
            resolution: None,
            name: None,
            frames: Some(0),
            fps: 10.0,
        };
        assert!(run(&args).is_err());
        args.frames = Some(2);
        args.fps = -1.0;
        assert!(run(&args).is_err());
    }
}
