//! The generator: renders the frames of a spec (or of one shard of it) into a folder.
//!
//! Layout: every frame's files are `NAME.exr`, `NAME.png`, `NAME.json` (docs/contracts.md's frame
//! contract), plus `NAME.truth.json` and the camera exports (`NAME.opencv.yaml`,
//! `NAME.opencv.json`, `NAME.colmap-cameras.txt`, `NAME.kalibr.yaml`, `NAME.ros.yaml`) when the spec has a
//! calibration target, and `NAME.truth.json` (poses, registration) when it has a trajectory.
//! The whole run writes `manifest.json`; shard K of N writes its frames (those with
//! `index mod N = K − 1`) into the same folder and lists them in `manifest-K-of-N.json`, so the
//! union of the shards' files is the full run's and merging is concatenating the frame lists.
//!
//! Crash safety: each file is written to a temporary name and renamed; the manifest is rewritten
//! (temporary + rename) after each frame, listing only frames whose files are all in place. With
//! `resume`, frames listed with matching checksums are skipped, listed frames whose files are
//! damaged are rendered again, and temporary files left by a killed run of this shard are removed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use turbid_core::camera::{Camera, Pose};
use turbid_core::image::write_atomically;

use super::DatasetError;
use super::frame::FramePlan;
use super::manifest::{FileRecord, FrameRecord, MANIFEST_FORMAT, Manifest, ShardRecord};
use super::spec::DatasetPlan;
use super::truth::{board_corners, plane_homography};
use crate::build::{build_scene, make_flicker_free};
use crate::output::{PoseRecord, write_frame};
use crate::render::{RenderOptions, render};

/// Shard `index` of `count` (1-based): the frames with `frame index mod count = index − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1 to `count`.
    pub index: u32,
    /// Number of shards, at least 1.
    pub count: u32,
}

/// A shard that is not `K/N` with 1 ≤ K ≤ N.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ShardParseError(String);

impl Shard {
    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Self, ShardParseError> {
        let err = |m: String| ShardParseError(m);
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| err(format!("'{s}' is not K/N (e.g. 2/4)")))?;
        let k: u32 = k
            .trim()
            .parse()
            .map_err(|_| err(format!("shard number '{k}' is not a whole number")))?;
        let n: u32 = n
            .trim()
            .parse()
            .map_err(|_| err(format!("shard count '{n}' is not a whole number")))?;
        if n == 0 || k == 0 || k > n {
            return Err(err(format!("shard {k}/{n}: need 1 <= K <= N")));
        }
        Ok(Self { index: k, count: n })
    }

    /// Whether frame `i` belongs to this shard.
    pub fn contains(&self, i: u64) -> bool {
        i % self.count as u64 == (self.index - 1) as u64
    }
}

/// How to generate.
#[derive(Clone, Debug)]
pub struct GenerateOptions {
    /// The dataset folder (created if missing).
    pub out: PathBuf,
    /// Only this shard; `None`: every frame.
    pub shard: Option<Shard>,
    /// Continue a run: skip finished frames instead of refusing a folder that has a manifest.
    pub resume: bool,
    /// Render threads (`None`: one per core); the output does not depend on it.
    pub threads: Option<usize>,
    /// Show a progress bar with ETA (drawn only on a terminal).
    pub progress: bool,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct GenerateReport {
    /// The manifest written.
    pub manifest: PathBuf,
    /// Frames rendered by this run.
    pub rendered: u64,
    /// Frames found finished and skipped.
    pub skipped: u64,
    /// Listed frames whose files were damaged, rendered again.
    pub repaired: u64,
    /// Wall-clock seconds of this run.
    pub seconds: f64,
}

/// The manifest's file name for a shard.
pub fn manifest_name(shard: Option<Shard>) -> String {
    match shard {
        None => "manifest.json".into(),
        Some(s) => format!("manifest-{}-of-{}.json", s.index, s.count),
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DatasetError + '_ {
    move |e| DatasetError::Io {
        path: path.to_path_buf(),
        source: e,
    }
}

/// Renders the frames of `plan` that `options` ask for and are not finished.
pub fn generate(plan: &DatasetPlan, options: &GenerateOptions) -> Result<GenerateReport, DatasetError> {
    let start = Instant::now();
    let dir = &options.out;
    if options.threads == Some(0) {
        return Err(DatasetError::Output {
            dir: dir.clone(),
            message: "threads must be at least 1".into(),
        });
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    // Held until this function returns; the operating system drops it if the process dies.
    let _lock = lock_folder(dir, &manifest_name(options.shard))?;
    let manifest_path = dir.join(manifest_name(options.shard));
    let wanted: Vec<u64> = (0..plan.count())
        .filter(|i| options.shard.is_none_or(|s| s.contains(*i)))
        .collect();
    let shard_record = options.shard.map(|s| ShardRecord {
        index: s.index,
        count: s.count,
    });

    let mut manifest = if manifest_path.is_file() {
        if !options.resume {
            return Err(DatasetError::Output {
                dir: dir.clone(),
                message: format!(
                    "{} exists: pass --resume to continue that run, or choose another --out",
                    manifest_path.display()
                ),
            });
        }
        let m = Manifest::read(&manifest_path)?;
        if m.spec_sha256 != plan.spec_sha256 || m.shard != shard_record || m.count != plan.count() {
            return Err(DatasetError::Output {
                dir: dir.clone(),
                message: format!(
                    "{} belongs to another spec or shard (spec SHA-256 {}, this spec {}): resume with the same \
                     spec and --shard, or choose another --out",
                    manifest_path.display(),
                    m.spec_sha256,
                    plan.spec_sha256
                ),
            });
        }
        m
    } else {
        Manifest {
            format: MANIFEST_FORMAT.into(),
            turbid_version: env!("CARGO_PKG_VERSION").into(),
            spec_file: plan.spec_path.display().to_string(),
            spec_sha256: plan.spec_sha256.clone(),
            spec: plan.spec_text.clone(),
            count: plan.count(),
            shard: shard_record,
            frames: Vec::new(),
        }
    };
    let damaged = manifest.damaged_frames(dir);
    let repaired = damaged.len() as u64;
    manifest
        .frames
        .retain(|f| !damaged.contains(&f.index) && wanted.contains(&f.index));
    if options.resume {
        remove_stale_temporaries(dir, plan, options.shard);
    }
    let done: std::collections::HashSet<u64> = manifest.frames.iter().map(|f| f.index).collect();
    let todo: Vec<u64> = wanted.iter().copied().filter(|i| !done.contains(i)).collect();
    let skipped = (wanted.len() - todo.len()) as u64;
    if repaired > 0 {
        manifest.write_atomically(&manifest_path)?;
    }

    let bar = if options.progress {
        let b = ProgressBar::with_draw_target(Some(todo.len() as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} dataset [{bar:40}] {pos}/{len} frames, {elapsed} elapsed, ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };

    // Frame 0's camera, for registration truth relative to it.
    let mut reference: Option<(Camera, Pose)> = None;
    for &index in &todo {
        let t0 = Instant::now();
        let frame = plan.frame(index);
        let mut scene = build_scene(&frame.description, &plan.scene_path)?;
        let r = &frame.description.render;
        let render_options = RenderOptions::from_section(r, options.threads, false);
        let rendered = render(&scene, &render_options)?;
        write_frame(
            dir,
            &frame.name,
            &rendered,
            &scene,
            &frame.description,
            &plan.scene_path,
            &render_options,
        )?;
        let mut names = vec![
            format!("{}.exr", frame.name),
            format!("{}.png", frame.name),
            format!("{}.json", frame.name),
        ];
        if scene.sensor.is_some_and(|s| s.jpeg_quality.is_some()) {
            names.push(format!("{}.jpg", frame.name));
        }
        // A sequence over waves: the same frame under the flat mean surface, the flicker-free truth.
        if plan.spec.camera.trajectory.as_ref().is_some_and(|t| t.fps.is_some())
            && make_flicker_free(&frame.description, &plan.scene_path, &mut scene)?
        {
            let flat = render(&scene, &render_options)?;
            let flat_name = format!("{}_flat", frame.name);
            write_frame(
                dir,
                &flat_name,
                &flat,
                &scene,
                &frame.description,
                &plan.scene_path,
                &render_options,
            )?;
            names.extend(["exr", "png", "json"].map(|e| format!("{flat_name}.{e}")));
        }
        if plan.spec.camera.trajectory.is_some() && reference.is_none() {
            reference = Some(if index == 0 {
                (scene.camera.clone(), scene.pose)
            } else {
                let s0 = build_scene(&plan.frame(0).description, &plan.scene_path)?;
                (s0.camera, s0.pose)
            });
        }
        names.extend(write_truth(
            dir,
            plan,
            &frame,
            &scene.camera,
            &scene.pose,
            reference.as_ref(),
        )?);
        let files = names
            .iter()
            .map(|n| FileRecord::of(dir, n))
            .collect::<Result<Vec<_>, _>>()?;
        manifest.frames.push(FrameRecord {
            index,
            name: frame.name.clone(),
            seed: frame.seed,
            parameters: frame.parameters.clone(),
            files,
            seconds: t0.elapsed().as_secs_f64(),
        });
        manifest.frames.sort_by_key(|f| f.index);
        manifest.write_atomically(&manifest_path)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if todo.is_empty() && !manifest_path.is_file() {
        manifest.write_atomically(&manifest_path)?;
    }
    Ok(GenerateReport {
        manifest: manifest_path,
        rendered: todo.len() as u64,
        skipped,
        repaired,
        seconds: start.elapsed().as_secs_f64(),
    })
}

fn write_text(dir: &Path, name: &str, text: &str) -> Result<String, DatasetError> {
    let path = dir.join(name);
    write_atomically(&path, |tmp| {
        std::fs::write(tmp, text).map_err(|e| turbid_core::CoreError::Io {
            path: path.clone(),
            source: e,
        })
    })
    .map_err(crate::RenderError::from)?;
    Ok(name.to_string())
}

/// Writes the frame's truth files; returns their names.
fn write_truth(
    dir: &Path,
    plan: &DatasetPlan,
    frame: &FramePlan,
    camera: &Camera,
    pose: &Pose,
    reference: Option<&(Camera, Pose)>,
) -> Result<Vec<String>, DatasetError> {
    let spec = &plan.spec;
    if spec.target.is_none() && spec.camera.trajectory.is_none() && spec.color_checker.is_none() {
        return Ok(Vec::new());
    }
    let mut names = Vec::new();
    let export = |e: Result<String, turbid_core::CoreError>| e.map_err(crate::RenderError::from);
    let mut truth = json!({
        "index": frame.index,
        "name": frame.name,
        "seed": frame.seed,
        "wavelength_nm": super::truth::TRUTH_WAVELENGTH_NM,
        "pixel_convention": "top-left corner of the image is (0, 0); pixel centres at +0.5",
        "camera": camera,
        "pose_world_cam": PoseRecord::new(pose),
    });
    if let Some(c) = &spec.color_checker {
        truth["color_checker"] = json!({
            "size_m": c.size_m(),
            "pose_world_chart_row_major": c.pose().transpose().to_cols_array_2d(),
            "reference": "Ohta 1997 reflectances under CIE D65, CIE 1931 2°; Lab relative to D65",
            "patches": super::chart::chart_patches(c, camera, pose),
        });
    }
    if let Some(t) = &spec.target {
        truth["board"] = json!({
            "squares": t.squares,
            "square_m": t.square_m,
            "inner_corners": [t.squares - 1, t.squares - 1],
            "target": t.target(),
            "pose_world_board_row_major": super::truth::board_pose(t).transpose().to_cols_array_2d(),
        });
        truth["corners"] = json!(board_corners(t, camera, pose));
        let n = &frame.name;
        names.push(write_text(
            dir,
            &format!("{n}.opencv.yaml"),
            &export(turbid_core::camera::export::opencv_yaml(camera))?,
        )?);
        names.push(write_text(
            dir,
            &format!("{n}.opencv.json"),
            &export(turbid_core::camera::export::opencv_json(camera))?,
        )?);
        names.push(write_text(
            dir,
            &format!("{n}.colmap-cameras.txt"),
            &export(turbid_core::camera::export::colmap_cameras_txt(camera, 1))?,
        )?);
        names.push(write_text(
            dir,
            &format!("{n}.kalibr.yaml"),
            &export(turbid_core::camera::export::kalibr_camchain(camera, "cam0"))?,
        )?);
        names.push(write_text(
            dir,
            &format!("{n}.ros.yaml"),
            &export(turbid_core::camera::export::ros_camera_info_yaml(camera, "cam0"))?,
        )?);
    }
    if let (Some(t), Some((c0, p0))) = (&spec.camera.trajectory, reference) {
        let inv = p0.inverse();
        let relative = Pose {
            rotation: inv.rotation * pose.rotation,
            translation: inv.transform_point(pose.translation),
        };
        truth["pose_cam0_cam"] = json!(PoseRecord::new(&relative));
        if let Some(z) = t.registration_plane_z {
            truth["registration"] = json!({
                "plane_z": z,
                "homography_frame0_to_frame_row_major": plane_homography((c0, p0), (camera, pose), z),
            });
        }
    }
    let text = serde_json::to_string_pretty(&truth).map_err(|e| DatasetError::Syntax {
        path: dir.join(&frame.name),
        message: e.to_string(),
    })?;
    names.insert(0, write_text(dir, &format!("{}.truth.json", frame.name), &text)?);
    Ok(names)
}

/// Takes an exclusive lock on `.MANIFEST.lock` in `dir`, so that two runs of one shard cannot
/// write one folder (each would rewrite the manifest without the other's frames). The lock
/// file holds the holder's process id for the message of the run that is refused; the lock
/// itself is the operating system's (`flock`), released when the holder exits or is killed.
fn lock_folder(dir: &Path, manifest: &str) -> Result<std::fs::File, DatasetError> {
    use std::io::Write;
    let path = dir.join(format!(".{manifest}.lock"));
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io(&path))?;
    match file.try_lock() {
        Ok(()) => {
            file.set_len(0).map_err(io(&path))?;
            writeln!(file, "pid {}", std::process::id()).map_err(io(&path))?;
            Ok(file)
        }
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = std::fs::read_to_string(&path).unwrap_or_default();
            let holder = match holder.trim() {
                "" => "a process".to_string(),
                h => h.to_string(),
            };
            Err(DatasetError::Locked {
                dir: dir.to_path_buf(),
                message: format!(
                    "another turbid dataset run ({holder}) is writing {manifest} here (lock {}): wait for it to \
                     finish, or choose another --out",
                    path.display()
                ),
            })
        }
        Err(std::fs::TryLockError::Error(e)) => Err(io(&path)(e)),
    }
}

/// Removes temporary files that a killed run of this shard left: `.PID.NAME.*.tmp*` of its
/// frames and `.MANIFEST.PID.tmp`.
fn remove_stale_temporaries(dir: &Path, plan: &DatasetPlan, shard: Option<Shard>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let manifest = format!(".{}.", manifest_name(shard));
    let prefix = format!("{}-", plan.spec.dataset.name_prefix);
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with('.') || !name.contains(".tmp") {
            continue;
        }
        let ours = name.starts_with(&manifest)
            || name[1..]
                .split_once('.')
                .and_then(|(pid, rest)| pid.parse::<u32>().ok().map(|_| rest))
                .and_then(|rest| rest.split('.').next())
                .and_then(|frame| frame.strip_prefix(&prefix))
                .and_then(|i| i.parse::<u64>().ok())
                .is_some_and(|i| shard.is_none_or(|s| s.contains(i)));
        if ours {
            let _ = std::fs::remove_file(e.path());
        }
    }
}
