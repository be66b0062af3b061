//! Rendering a frame: pixels in parallel (rayon, one row per task), each from its own
//! counter-based random stream, so the image is bit-identical for any thread count.

use std::cell::Cell;
use std::time::Instant;

use glam::{DVec2, Vec3};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use turbid_core::Image;
use turbid_core::camera::{Housing, Pose};

use crate::film::{PixelAccumulator, PixelValue, SpectralResponse, frame_image};
use crate::integrator::{Integrator, IntegratorSettings};
use crate::rng::Sampler;
use crate::scene::Scene;
use crate::spectrum::SampledWavelengths;

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderOptions {
    /// Samples (camera paths) per pixel.
    pub spp: u32,
    /// The seed of every random number.
    pub seed: u64,
    /// Worker threads; `None` = one per core. Not part of the sidecar's reproducible options,
    /// since the image does not depend on it (the thread count used is in the statistics).
    #[serde(skip)]
    pub threads: Option<usize>,
    /// Integrator settings.
    pub integrator: IntegratorSettings,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
}

impl RenderOptions {
    /// The options a scene file's `[render]` section asks for (spp, seed, depth, Russian
    /// roulette, equiangular sampling), on `threads` threads, with or without a progress bar.
    pub fn from_section(r: &crate::description::RenderSection, threads: Option<usize>, progress: bool) -> Self {
        Self {
            spp: r.spp,
            seed: r.seed,
            threads,
            integrator: IntegratorSettings {
                max_depth: r.max_depth,
                rr_depth: r.rr_depth,
                equiangular: r.equiangular,
            },
            progress,
        }
    }

    /// A quick look: 16 spp, 6 bounces.
    pub const fn preview() -> Self {
        Self {
            spp: 16,
            seed: 0,
            threads: None,
            integrator: IntegratorSettings {
                max_depth: 6,
                rr_depth: 3,
                equiangular: true,
            },
            progress: false,
        }
    }

    /// Final quality: 256 spp, 16 bounces.
    pub const fn final_quality() -> Self {
        Self {
            spp: 256,
            seed: 0,
            threads: None,
            integrator: IntegratorSettings {
                max_depth: 16,
                rr_depth: 4,
                equiangular: true,
            },
            progress: false,
        }
    }
}

/// What a render measured.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RenderStats {
    /// Camera paths traced.
    pub paths: u64,
    /// Rays traced: camera, extension and shadow rays.
    pub rays: u64,
    /// Wall-clock seconds of the pixel loop.
    pub seconds: f64,
    /// Threads used.
    pub threads: usize,
}

/// A rendered frame: the multi-layer image and its statistics.
pub struct RenderedFrame {
    /// Channels as in [`crate::film::FRAME_CHANNELS`].
    pub image: Image,
    /// Statistics.
    pub stats: RenderStats,
}

/// Renders `scene` with `options`.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<RenderedFrame, String> {
    render_with(scene, options, &Integrator::new(scene, options.integrator))
}

/// Renders `scene` with `options` by `integrator` (an [`Integrator`] of the same scene whose
/// sampling strategies were changed from the defaults; `options.integrator` is not read).
pub fn render_with(scene: &Scene, options: &RenderOptions, integrator: &Integrator) -> Result<RenderedFrame, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = options.threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder
        .build()
        .map_err(|e| format!("could not start the render threads: {e}"))?;
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let response = match &scene.sensor {
        Some(sensor) => SpectralResponse::from_sensitivity(&sensor.sensitivity).map_err(|e| e.to_string())?,
        None => SpectralResponse::Cie1931,
    };
    let bar = if options.progress {
        let b = ProgressBar::with_draw_target(Some(h as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} rows, {elapsed} elapsed, ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let start = Instant::now();
    let threads = pool.current_num_threads();
    let rows: Vec<(Vec<PixelValue>, u64)> = pool.install(|| {
        (0..h)
            .into_par_iter()
            .map(|y| {
                let rays = Cell::new(0u64);
                let row = (0..w)
                    .map(|x| render_pixel(scene, integrator, &response, options, x, y, &rays))
                    .collect();
                bar.inc(1);
                (row, rays.get())
            })
            .collect()
    });
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    let mut pixels = Vec::with_capacity(w * h);
    let mut rays = 0;
    for (row, r) in rows {
        pixels.extend(row);
        rays += r;
    }
    let stats = RenderStats {
        paths: (w * h) as u64 * options.spp as u64,
        rays,
        seconds,
        threads,
    };
    Ok(RenderedFrame {
        image: frame_image(w, h, &pixels),
        stats,
    })
}

/// Whether a housing's refraction depends on the wavelength (any index that is not a constant).
pub fn housing_is_dispersive(housing: &Housing) -> bool {
    use turbid_core::refractive_index::RefractiveIndex as N;
    let varies = |n: &N| !matches!(n, N::Constant { .. } | N::Air);
    match housing {
        Housing::None => false,
        Housing::FlatPort(p) => varies(&p.glass) || varies(&p.water) || varies(&p.air),
        Housing::DomePort(p) => varies(&p.glass) || varies(&p.water) || varies(&p.air),
    }
}

fn world_ray(scene: &Scene, pose: &Pose, pixel: DVec2, lambda: f32) -> Option<(Vec3, Vec3)> {
    let ray = scene.camera.back_project(pixel, lambda as f64)?;
    let o = pose.transform_point(ray.origin);
    let d = pose.transform_vector(ray.direction).normalize();
    Some((o.as_vec3(), d.as_vec3()))
}

fn render_pixel(
    scene: &Scene,
    integrator: &Integrator,
    response: &SpectralResponse,
    options: &RenderOptions,
    x: usize,
    y: usize,
    rays: &Cell<u64>,
) -> PixelValue {
    let pixel_index = (y * scene.camera.width as usize + x) as u64;
    let mut acc = PixelAccumulator::default();
    let exposure = scene.camera.shutter.row_exposure_interval(y as u32);
    // Exact first-surface attributes from the ray through the pixel centre at mid-exposure.
    let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
    let mid_pose = scene.trajectory.pose_at(exposure.mid_s());
    if let Some((o, d)) = world_ray(scene, &mid_pose, centre, 550.0) {
        let exit = scene.medium.exit_distance(o, d);
        let hit = scene.geometry.intersect(o, d, 0.0, exit);
        acc.set_centre(hit.map(|h| crate::integrator::FirstHit {
            range: h.t,
            normal: h.ns,
            albedo: integrator.first_hit_albedo(&h),
        }));
    }
    // A dispersive port refracts each wavelength differently: only the hero wavelength keeps its ray.
    let dispersive = housing_is_dispersive(&scene.camera.housing);
    for s in 0..options.spp {
        let mut sampler = Sampler::new(options.seed, pixel_index, s as u64);
        let mut wl = SampledWavelengths::sample_uniform(sampler.next_f32());
        if dispersive {
            wl.terminate_secondary();
        }
        let jitter = sampler.next_2d();
        let pixel = DVec2::new(x as f64 + jitter.x as f64, y as f64 + jitter.y as f64);
        // The time of this path within its row's exposure: rolling shutter and motion blur.
        let pose = scene.trajectory.pose_at(exposure.at(sampler.next_f32() as f64));
        let Some((o, d)) = world_ray(scene, &pose, pixel, wl.lambda.x) else {
            acc.add(response, &wl, &Default::default());
            continue;
        };
        let sample = integrator.camera_sample(o, d, wl, &mut sampler, rays);
        acc.add(response, &wl, &sample);
    }
    acc.finish(response)
}
