//! Planning a cluster run: the shards of a dataset (which frames, how many) and an estimate of the
//! core-hours it will take, from a short calibration render.
//!
//! Shard K of N owns the frames with `index mod N = K − 1`, so shard sizes differ by at most one
//! frame: `⌈(count − K + 1) / N⌉`.
//!
//! The estimate: one frame (or a few, evenly spaced over the dataset) is built, rendered at a
//! reduced resolution `(W / d) × (H / d)` (at least 8 × 8 pixels) and `s` samples per pixel on
//! **one thread**, and written (EXR, PNG, sidecar and
//! their SHA-256) to a temporary folder. A path tracer's pixel loop costs the same per camera path
//! on average, so the render time is scaled by the ratio of camera paths,
//! `(W · H · spp) / (w · h · s)`; writing and hashing scale with the pixel count, `(W · H) / (w · h)`;
//! building the scene (meshes, BVH) does not depend on either and is taken as measured:
//!
//! Core time is the process's CPU time (user + system, every thread, from Linux's
//! `/proc/self/stat`), so other work on a shared machine (a login node) does not inflate it; where
//! that file does not exist it is the wall-clock time of the single render thread. Each step is
//! repeated (same work) until it has used a quarter of a second (the render) or an eighth (build,
//! writing) of core time, and its mean is taken: the clock ticks every 10 ms.
//!
//! `core-seconds per frame = t_build + t_render · (W·H·spp)/(w·h·s) + t_write · (W·H)/(w·h)`
//!
//! and `core-hours = Σ over frames / 3600` (the mean over the calibration frames times the frame
//! count). A task given C threads takes about `core-hours / C` hours when the pixel loop dominates
//! (it is parallel; the build and the writing mostly are not). Frames whose cost differs from the
//! calibrated ones (longer paths in more turbid water, more geometry) make the estimate differ:
//! calibrate more frames (`frames`) for a spec with strong variation.

use std::path::PathBuf;
use std::time::Instant;

use super::DatasetError;
use super::generate::Shard;
use super::manifest::FileRecord;
use super::spec::DatasetPlan;
use crate::build::{Overrides, apply_overrides, build_scene};
use crate::output::write_frame;
use crate::render::{RenderOptions, render};

/// The calibration render is repeated until this much core time has passed (seconds; the build
/// and the writing until half of it)…
pub const MIN_TIMED_SECONDS: f64 = 0.25;
/// …or this many times.
pub const MAX_REPEATS: u32 = 32;

/// One shard of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardPlan {
    /// The shard.
    pub shard: Shard,
    /// Frames it renders.
    pub frames: u64,
    /// Its first and last frame index (`None` for a shard with no frames: more shards than frames).
    pub first_last: Option<(u64, u64)>,
}

/// The shards of a dataset of `count` frames split `shards` ways.
pub fn shard_plans(count: u64, shards: u32) -> Result<Vec<ShardPlan>, DatasetError> {
    if shards == 0 {
        return Err(DatasetError::Output {
            dir: PathBuf::from("."),
            message: "the number of shards must be at least 1".into(),
        });
    }
    let n = shards as u64;
    Ok((1..=shards)
        .map(|k| {
            let shard = Shard {
                index: k,
                count: shards,
            };
            let first = (k - 1) as u64;
            let frames = if count > first { (count - first).div_ceil(n) } else { 0 };
            ShardPlan {
                shard,
                frames,
                first_last: (frames > 0).then(|| (first, first + (frames - 1) * n)),
            }
        })
        .collect())
}

/// How to calibrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CalibrationSettings {
    /// The resolution is divided by this (at least 1; the image stays at least 8 × 8).
    pub divisor: u32,
    /// Samples per pixel of the calibration (at most the dataset's).
    pub spp: u32,
    /// Frames to calibrate on, evenly spaced over the dataset (at least 1).
    pub frames: u32,
}

impl Default for CalibrationSettings {
    /// A quarter of the resolution each way, 4 spp, one frame.
    fn default() -> Self {
        Self {
            divisor: 4,
            spp: 4,
            frames: 1,
        }
    }
}

/// One calibration render and its timings (core seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationSample {
    /// The frame.
    pub index: u64,
    /// Calibration resolution and spp.
    pub resolution: [u32; 2],
    /// Calibration samples per pixel.
    pub spp: u32,
    /// The dataset's resolution for this frame.
    pub full_resolution: [u32; 2],
    /// The dataset's samples per pixel for this frame.
    pub full_spp: u32,
    /// Building the scene (not scaled).
    pub build_seconds: f64,
    /// The pixel loop (scaled by camera paths).
    pub render_seconds: f64,
    /// Writing and hashing the files (scaled by pixels).
    pub write_seconds: f64,
    /// Whether the times are CPU time (`/proc/self/stat`) rather than wall-clock time.
    pub cpu_time: bool,
}

/// CPU seconds (user + system) this process has used, in all its threads, living and exited:
/// fields 14 and 15 of Linux's `/proc/self/stat`, in USER_HZ (100 ticks per second). `None` where
/// the file does not exist.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count from after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<u64>().ok());
    Some((ticks(11)? + ticks(12)?) as f64 / 100.0)
}

/// Core time since a start: CPU time where the system reports it, else wall-clock time.
struct CoreClock {
    wall: Instant,
    cpu: Option<f64>,
}

impl CoreClock {
    fn start() -> Self {
        Self {
            wall: Instant::now(),
            cpu: process_cpu_seconds(),
        }
    }

    fn seconds(&self) -> f64 {
        match (self.cpu, process_cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => self.wall.elapsed().as_secs_f64(),
        }
    }
}

impl CalibrationSample {
    /// Full-size camera paths over calibration camera paths.
    pub fn path_ratio(&self) -> f64 {
        let p = |r: [u32; 2], s: u32| r[0] as f64 * r[1] as f64 * s as f64;
        p(self.full_resolution, self.full_spp) / p(self.resolution, self.spp)
    }

    /// Full-size pixels over calibration pixels.
    pub fn pixel_ratio(&self) -> f64 {
        let p = |r: [u32; 2]| r[0] as f64 * r[1] as f64;
        p(self.full_resolution) / p(self.resolution)
    }

    /// The estimated core-seconds of the full-size frame (module documentation).
    pub fn frame_core_seconds(&self) -> f64 {
        self.build_seconds + self.render_seconds * self.path_ratio() + self.write_seconds * self.pixel_ratio()
    }
}

/// The plan of a run: shards and the estimated cost.
#[derive(Clone, Debug)]
pub struct CostEstimate {
    /// The shards with their estimated core-hours.
    pub shards: Vec<(ShardPlan, f64)>,
    /// The calibration renders.
    pub samples: Vec<CalibrationSample>,
    /// Mean estimated core-seconds per frame.
    pub frame_core_seconds: f64,
    /// Estimated core-hours of the whole dataset.
    pub total_core_hours: f64,
}

/// Runs `step` until it has used `min_seconds` of core time (or [`MAX_REPEATS`] times, or twenty
/// times `min_seconds` of wall-clock time on a starved machine): a step of a few milliseconds is
/// too short for a clock of 10 ms ticks. Returns its last result and its mean core seconds.
fn timed<T>(min_seconds: f64, mut step: impl FnMut() -> Result<T, DatasetError>) -> Result<(T, f64), DatasetError> {
    let clock = CoreClock::start();
    let mut repeats = 0u32;
    loop {
        let value = step()?;
        repeats += 1;
        let used = clock.seconds();
        if used >= min_seconds || repeats >= MAX_REPEATS || clock.wall.elapsed().as_secs_f64() >= 20.0 * min_seconds {
            return Ok((value, used / repeats as f64));
        }
    }
}

/// The calibration resolution for a frame of `full` pixels.
fn reduced(full: [u32; 2], divisor: u32) -> [u32; 2] {
    let d = divisor.max(1);
    [(full[0] / d).max(8).min(full[0]), (full[1] / d).max(8).min(full[1])]
}

/// Renders the calibration frames and returns their timings.
pub fn calibrate(plan: &DatasetPlan, settings: &CalibrationSettings) -> Result<Vec<CalibrationSample>, DatasetError> {
    let n = plan.count();
    let k = (settings.frames.max(1) as u64).min(n);
    let scratch = std::env::temp_dir().join(format!("turbid-plan-{}", std::process::id()));
    let result = (0..k)
        .map(|j| {
            let index = j * n / k;
            let frame = plan.frame(index);
            let mut desc = frame.description.clone();
            let full_resolution = desc.render.resolution;
            let full_spp = desc.render.spp;
            let resolution = reduced(full_resolution, settings.divisor);
            let spp = settings.spp.clamp(1, full_spp.max(1));
            apply_overrides(
                &mut desc,
                &Overrides {
                    resolution: Some(resolution),
                    spp: Some(spp),
                    seed: None,
                },
            );
            let (scene, build_seconds) = timed(MIN_TIMED_SECONDS / 2.0, || Ok(build_scene(&desc, &plan.scene_path)?))?;
            let r = &desc.render;
            let options = RenderOptions::from_section(r, Some(1), false);
            let (rendered, render_seconds) = timed(MIN_TIMED_SECONDS, || {
                render(&scene, &options).map_err(DatasetError::from)
            })?;
            let ((), write_seconds) = timed(MIN_TIMED_SECONDS / 2.0, || {
                let paths = write_frame(
                    &scratch,
                    &frame.name,
                    &rendered,
                    &scene,
                    &desc,
                    &plan.scene_path,
                    &options,
                )?;
                for p in [&paths.exr, &paths.png, &paths.json] {
                    let name = p
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    FileRecord::of(&scratch, &name)?;
                }
                Ok(())
            })?;
            Ok(CalibrationSample {
                cpu_time: process_cpu_seconds().is_some(),
                index,
                resolution,
                spp,
                full_resolution,
                full_spp,
                build_seconds,
                render_seconds,
                write_seconds,
            })
        })
        .collect();
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

/// The shards of `plan` split `shards` ways and their estimated cost from `samples`.
pub fn estimate_from_samples(
    plan_count: u64,
    shards: u32,
    samples: Vec<CalibrationSample>,
) -> Result<CostEstimate, DatasetError> {
    let list = shard_plans(plan_count, shards)?;
    let per_frame = if samples.is_empty() {
        0.0
    } else {
        samples.iter().map(CalibrationSample::frame_core_seconds).sum::<f64>() / samples.len() as f64
    };
    Ok(CostEstimate {
        shards: list
            .into_iter()
            .map(|s| (s, s.frames as f64 * per_frame / 3600.0))
            .collect(),
        samples,
        frame_core_seconds: per_frame,
        total_core_hours: plan_count as f64 * per_frame / 3600.0,
    })
}

/// Calibrates on `plan` and estimates the cost of a run in `shards` shards.
pub fn estimate_cost(
    plan: &DatasetPlan,
    shards: u32,
    settings: &CalibrationSettings,
) -> Result<CostEstimate, DatasetError> {
    shard_plans(plan.count(), shards)?;
    estimate_from_samples(plan.count(), shards, calibrate(plan, settings)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_frame_once_and_differ_by_at_most_one() {
        for (count, shards) in [(10u64, 4u32), (4, 4), (3, 5), (1000, 7), (1, 1)] {
            let plans = shard_plans(count, shards).unwrap();
            assert_eq!(plans.len(), shards as usize);
            assert_eq!(plans.iter().map(|p| p.frames).sum::<u64>(), count);
            // Brute force: count the indices each shard contains.
            for p in &plans {
                let owned: Vec<u64> = (0..count).filter(|i| p.shard.contains(*i)).collect();
                assert_eq!(owned.len() as u64, p.frames, "{count} frames, shard {:?}", p.shard);
                assert_eq!(p.first_last, owned.first().zip(owned.last()).map(|(a, b)| (*a, *b)));
            }
            let (lo, hi) = (
                plans.iter().map(|p| p.frames).min().unwrap(),
                plans.iter().map(|p| p.frames).max().unwrap(),
            );
            assert!(hi - lo <= 1);
        }
        // 10 frames, 4 shards: 0,4,8 | 1,5,9 | 2,6 | 3,7.
        let p = shard_plans(10, 4).unwrap();
        assert_eq!(p.iter().map(|s| s.frames).collect::<Vec<_>>(), [3, 3, 2, 2]);
        assert_eq!(p[1].first_last, Some((1, 9)));
        assert!(shard_plans(10, 0).is_err());
        assert_eq!(shard_plans(3, 5).unwrap()[4].first_last, None);
    }

    #[test]
    fn the_estimate_scales_render_by_paths_and_writing_by_pixels() {
        // 640×480 at 64 spp calibrated at 160×120 at 4 spp: 16× the pixels, 256× the paths.
        let s = CalibrationSample {
            index: 0,
            resolution: [160, 120],
            spp: 4,
            full_resolution: [640, 480],
            full_spp: 64,
            build_seconds: 0.5,
            render_seconds: 0.25,
            write_seconds: 0.125,
            cpu_time: true,
        };
        assert_eq!(s.path_ratio(), 256.0);
        assert_eq!(s.pixel_ratio(), 16.0);
        assert_eq!(s.frame_core_seconds(), 0.5 + 64.0 + 2.0);
        let e = estimate_from_samples(
            36,
            4,
            vec![
                s,
                CalibrationSample {
                    build_seconds: 1.5,
                    ..s
                },
            ],
        )
        .unwrap();
        // Frames of 66.5 and 67.5 core-s: the mean.
        assert_eq!(e.frame_core_seconds, 67.0);
        assert!((e.total_core_hours - 36.0 * 67.0 / 3600.0).abs() < 1e-12);
        assert!((e.shards[0].1 - 9.0 * 67.0 / 3600.0).abs() < 1e-12);
    }

    #[test]
    fn process_cpu_time_counts_the_work_of_exited_threads() {
        let Some(t0) = process_cpu_seconds() else { return };
        // About 0.3 s of arithmetic on a thread that then exits.
        std::thread::spawn(|| {
            let start = Instant::now();
            let mut x = 1u64;
            while start.elapsed().as_secs_f64() < 0.3 {
                for _ in 0..10_000 {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                }
            }
            std::hint::black_box(x);
        })
        .join()
        .unwrap();
        let used = process_cpu_seconds().unwrap() - t0;
        // At least the share of the 0.3 s the thread got on a loaded machine (> 0.02 s); a clock
        // that forgot exited threads would see next to nothing.
        assert!(used > 0.02, "{used}");
    }

    #[test]
    fn the_calibration_resolution_is_reduced_but_never_below_8_pixels() {
        assert_eq!(reduced([640, 480], 4), [160, 120]);
        assert_eq!(reduced([20, 12], 4), [8, 8]);
        assert_eq!(reduced([6, 40], 4), [6, 10]);
        assert_eq!(reduced([64, 48], 0), [64, 48]);
    }
}
