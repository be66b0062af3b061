//! Rendering a frame: pixels in parallel (rayon, one row per task), each from its own
//! counter-based random stream, so the image is bit-identical for any thread count.

use std::cell::Cell;
use std::time::Instant;

use glam::{DVec2, Vec3};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use turbid_core::Image;
use turbid_core::camera::{Housing, Pose};

use crate::RenderError;
use crate::backscatter_kernel::{radius_at, smooth_backscatter};
use crate::film::{PixelAccumulator, PixelValue, SpectralResponse, frame_image};
use crate::integrator::photon::BATCH_SAMPLES;
use crate::integrator::photon::splat::PixelRays;
use crate::integrator::{Estimator, Integrator, IntegratorSettings, PhotonMap};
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
    /// Render until the estimated relative noise of I and of the clean layer is at most this
    /// (`spp` is then the cap): passes of doubling spp, the noise estimated from the two
    /// independent halves of the samples ([`estimate_noise`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_noise: Option<f32>,
    /// Estimate B by the ray-space kernel of [`crate::backscatter_kernel`] with this radius in
    /// pixels (up to 1024 spp, then shrinking); `None` keeps each pixel's own path-traced B.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backscatter_kernel: Option<f32>,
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
                estimator: r.estimator(),
            },
            progress,
            target_noise: r.target_noise,
            backscatter_kernel: r.backscatter_kernel,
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
                estimator: Estimator::Paths,
            },
            progress: false,
            target_noise: None,
            backscatter_kernel: None,
        }
    }
}

/// The scene file's defaults ([`crate::description::RenderSection::default`]) on every core,
/// without a progress bar.
impl Default for RenderOptions {
    fn default() -> Self {
        Self::from_section(&crate::description::RenderSection::default(), None, false)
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
    /// Samples per pixel rendered (`spp`, or fewer when a noise target was met first).
    #[serde(default)]
    pub spp: u32,
    /// The relative noise ρ of I and of the clean layer estimated from the two halves of the
    /// samples ([`estimate_noise`]); absent below 2 spp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<FrameNoise>,
    /// Photons traced ([`crate::integrator::photon`]; 0 for the path tracer).
    #[serde(default)]
    pub photons: u64,
}

/// A frame's relative noise: ρ = sqrt(mean_p (Y_a − Y_b)² / 2) / mean_p Y of the luminance of two
/// independent half-sample images, divided by √2 for the whole frame (module doc of
/// `turbid_eval::quality`, which measures the same between two seeds).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameNoise {
    /// ρ of I = D + B.
    pub image: f64,
    /// ρ of the clean layer J.
    pub clean: f64,
}

/// The noise of a frame from the two halves of its samples (`halves[p] = [a, b]` per pixel, rows
/// `width` wide), each half's B estimated as the frame's is (`backscatter_kernel`'s radius at `spp`).
pub fn estimate_noise(
    halves: &[[PixelAccumulator; 2]],
    response: &SpectralResponse,
    width: usize,
    kernel: Option<(f32, u32)>,
) -> Option<FrameNoise> {
    if halves.iter().any(|[a, b]| a.samples() == 0 || b.samples() == 0) {
        return None;
    }
    let half = |k: usize| {
        let mut pixels: Vec<PixelValue> = halves.iter().map(|h| h[k].finish(response)).collect();
        if let Some((radius, spp)) = kernel {
            smooth_backscatter(width, &mut pixels, radius_at(radius, spp));
        }
        pixels
    };
    let (a, b) = (half(0), half(1));
    let luminance = |v: Vec3| 0.2126 * v.x as f64 + 0.7152 * v.y as f64 + 0.0722 * v.z as f64;
    let mut sums = [[0.0f64; 2]; 2];
    for (a, b) in a.iter().zip(&b) {
        for (k, (ya, yb)) in [
            (luminance(a.direct + a.backscatter), luminance(b.direct + b.backscatter)),
            (luminance(a.clean), luminance(b.clean)),
        ]
        .into_iter()
        .enumerate()
        {
            sums[k][0] += 0.5 * (ya - yb).powi(2);
            sums[k][1] += 0.5 * (ya + yb);
        }
    }
    // One half's ρ over √2: the whole frame averages both.
    let rho = |[msd, mean]: [f64; 2]| {
        if mean > 0.0 {
            (msd / mean.powi(2) * halves.len() as f64).sqrt() / std::f64::consts::SQRT_2
        } else {
            0.0
        }
    };
    let rho = |s| if halves.is_empty() { 0.0 } else { rho(s) };
    Some(FrameNoise {
        image: rho(sums[0]),
        clean: rho(sums[1]),
    })
}

/// A rendered frame: the multi-layer image and its statistics.
pub struct RenderedFrame {
    /// Channels as in [`crate::film::FRAME_CHANNELS`].
    pub image: Image,
    /// Statistics.
    pub stats: RenderStats,
}

/// Renders `scene` with `options`.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<RenderedFrame, RenderError> {
    render_with(scene, options, &Integrator::new(scene, options.integrator))
}

/// Renders `scene` with `options` by `integrator` (an [`Integrator`] of the same scene whose
/// sampling strategies were changed from the defaults; `options.integrator` is not read).
pub fn render_with(
    scene: &Scene,
    options: &RenderOptions,
    integrator: &Integrator,
) -> Result<RenderedFrame, RenderError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = options.threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build()?;
    let (w, h_px) = (scene.camera.width as usize, scene.camera.height as usize);
    let response = match &scene.sensor {
        Some(sensor) => SpectralResponse::from_sensitivity(&sensor.sensitivity).map_err(RenderError::Sensor)?,
        None => SpectralResponse::Cie1931,
    };
    let bar = if options.progress {
        let b = ProgressBar::with_draw_target(Some(h_px as u64), ProgressDrawTarget::stderr());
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
    // Per pixel, the accumulators of the two independent halves of its samples (even and odd
    // sample numbers), kept across passes: the image at N spp is the same however many passes
    // rendered it.
    let mut halves = vec![[PixelAccumulator::default(); 2]; w * h_px];
    let mut rays = 0;
    let mut done = 0u32;
    let mut noise = None;
    let mut photons_traced = 0u64;
    for pass_end in pass_ends(options) {
        // With photons, each batch of samples traces its own two maps first (module doc of
        // `integrator::photon`); the path tracer renders the pass at once.
        let batches = batch_ends(integrator.settings().estimator, done, pass_end);
        bar.set_length((h_px * batches.len()) as u64);
        bar.set_position(0);
        let mut start = done;
        for end in batches {
            let (maps, traced) = photon_maps(scene, integrator, &response, options, start / BATCH_SAMPLES, &pool);
            photons_traced += traced;
            let batch_rays: u64 = pool.install(|| {
                halves
                    .par_chunks_mut(w.max(1))
                    .enumerate()
                    .map(|(y, row)| {
                        let rays = Cell::new(0u64);
                        for (x, acc) in row.iter_mut().enumerate() {
                            let pixel = PixelJob {
                                x,
                                y,
                                samples: start..end,
                            };
                            render_pixel(scene, integrator, &response, options, pixel, maps.as_ref(), acc, &rays);
                        }
                        bar.inc(1);
                        rays.get()
                    })
                    .sum()
            });
            rays += batch_rays;
            start = end;
        }
        done = pass_end;
        let kernel = options.backscatter_kernel.map(|r| (r, pass_end));
        noise = pool.install(|| estimate_noise(&halves, &response, w, kernel));
        if let (Some(target), Some(n)) = (options.target_noise, noise)
            && n.image.max(n.clean) <= target as f64
        {
            break;
        }
    }
    bar.finish_and_clear();
    let mut pixels: Vec<PixelValue> = halves.iter().map(|[a, b]| a.merged(b).finish(&response)).collect();
    if let Some(radius) = options.backscatter_kernel {
        pool.install(|| smooth_backscatter(w, &mut pixels, radius_at(radius, done)));
    }
    let seconds = start.elapsed().as_secs_f64();
    let stats = RenderStats {
        paths: (w * h_px) as u64 * done as u64,
        rays,
        seconds,
        threads,
        spp: done,
        noise,
        photons: photons_traced,
    };
    Ok(RenderedFrame {
        image: frame_image(w, h_px, &pixels),
        stats,
    })
}

/// The sample counts at which passes end: `spp` in one pass, or with a noise target doubling
/// from 8 (or `spp` if less) up to the cap `spp`.
fn pass_ends(options: &RenderOptions) -> Vec<u32> {
    let cap = options.spp;
    if options.target_noise.is_none() || cap <= 8 {
        return vec![cap];
    }
    let mut ends = Vec::new();
    let mut n = 8u32;
    while n < cap {
        ends.push(n);
        n = n.saturating_mul(2);
    }
    ends.push(cap);
    ends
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

/// The camera ray through `pixel` at `pose`, in the world frame (`None` where the optics have none).
pub(crate) fn world_ray(scene: &Scene, pose: &Pose, pixel: DVec2, lambda: f32) -> Option<(Vec3, Vec3)> {
    let ray = scene.camera.back_project(pixel, lambda as f64)?;
    let o = pose.transform_point(ray.origin);
    let d = pose.transform_vector(ray.direction).normalize();
    Some((o.as_vec3(), d.as_vec3()))
}

/// Sample `s` of pixel (x, y): its random stream (after the camera's numbers), its wavelengths
/// and its camera ray (world frame; `None` where the optics have none).
fn sample_ray(
    scene: &Scene,
    integrator: &Integrator,
    options: &RenderOptions,
    x: usize,
    y: usize,
    s: u32,
) -> (Sampler, SampledWavelengths, Option<(Vec3, Vec3)>) {
    let pixel_index = (y * scene.camera.width as usize + x) as u64;
    let (mut sampler, mut wl) = if integrator.plain_sampling() {
        let mut sampler = Sampler::new(options.seed, pixel_index, s as u64);
        let wl = SampledWavelengths::sample_uniform(sampler.next_f32());
        (sampler, wl)
    } else {
        let mut sampler = Sampler::pixel_sample(options.seed, pixel_index, s as u64);
        let wl = SampledWavelengths::sample_visible(sampler.next_f32());
        (sampler, wl)
    };
    // A dispersive port refracts each wavelength differently: only the hero wavelength keeps its ray.
    if housing_is_dispersive(&scene.camera.housing) {
        wl.terminate_secondary();
    }
    let jitter = sampler.next_2d();
    let pixel = DVec2::new(x as f64 + jitter.x as f64, y as f64 + jitter.y as f64);
    // The time of this path within its row's exposure: rolling shutter and motion blur.
    let exposure = scene.camera.shutter.row_exposure_interval(y as u32);
    let pose = scene.trajectory.pose_at(exposure.at(sampler.next_f32() as f64));
    let ray = world_ray(scene, &pose, pixel, wl.lambda.x);
    (sampler, wl, ray)
}

/// Where the renders of the samples `done..pass_end` end: at once for the path tracer, at every
/// batch of [`BATCH_SAMPLES`] with photons.
fn batch_ends(estimator: Estimator, done: u32, pass_end: u32) -> Vec<u32> {
    match estimator {
        Estimator::Paths => vec![pass_end],
        Estimator::Photons { .. } => {
            let mut ends = Vec::new();
            let mut end = done;
            while end < pass_end {
                end = ((end / BATCH_SAMPLES + 1) * BATCH_SAMPLES).min(pass_end);
                ends.push(end);
            }
            ends
        }
    }
}

/// The two photon maps of sample batch `batch` (one per half), each with the B it splatted per
/// pixel when B takes photons, and the photons traced; `None` for the path tracer.
fn photon_maps(
    scene: &Scene,
    integrator: &Integrator,
    response: &SpectralResponse,
    options: &RenderOptions,
    batch: u32,
    pool: &rayon::ThreadPool,
) -> (Option<[HalfMap; 2]>, u64) {
    let Estimator::Photons {
        photons,
        radius,
        backscatter,
    } = integrator.settings().estimator
    else {
        return (None, 0);
    };
    let (w, h_px) = (scene.camera.width as usize, scene.camera.height as usize);
    let half = photons.div_ceil(2);
    let max_depth = integrator.settings().max_depth;
    let t0 = Instant::now();
    let maps = pool.install(|| {
        [0u64, 1].map(|h| {
            let seed = photon_seed(options.seed, batch, h);
            let map = PhotonMap::build(scene, response, max_depth, half, radius, backscatter, seed);
            if !backscatter {
                return (map, Vec::new());
            }
            // The rays of the sample of this half that gathers.
            let s = batch * BATCH_SAMPLES + h as u32;
            let rays = (0..w * h_px)
                .into_par_iter()
                .map(|i| sample_ray(scene, integrator, options, i % w, i / w, s).2)
                .collect();
            let b = map.splat_backscatter(scene, &PixelRays::new(scene, rays));
            (map, b)
        })
    });
    log::debug!("batch {batch}: photon maps in {:.2} s", t0.elapsed().as_secs_f64());
    (Some(maps), 2 * half as u64)
}

/// The random stream of photon map `half` (0 or 1) of sample batch `batch`.
fn photon_seed(seed: u64, batch: u32, half: u64) -> u64 {
    seed ^ 0x5851_f42d_4c95_7f2d_u64.wrapping_mul(2 * batch as u64 + half + 1)
}

/// Of every batch of samples, the first this many (one of each half) gather photons: the photon
/// estimate varies little with the sample's position in the pixel, so more gathers cost time
/// without lowering the noise much.
const GATHER_SAMPLES: u32 = 2;

/// One half's photon map of a batch, and the B it splatted per pixel.
type HalfMap = (PhotonMap, Vec<Vec3>);

/// A pixel and the range of its samples to render.
struct PixelJob {
    x: usize,
    y: usize,
    samples: std::ops::Range<u32>,
}

/// Adds samples `samples` of pixel (x, y) to its two half accumulators (even and odd sample
/// numbers); the pixel-centre attributes are set with the first sample. With photon maps (one per
/// half) the first [`GATHER_SAMPLES`] of each batch gather from them.
#[allow(clippy::too_many_arguments)]
fn render_pixel(
    scene: &Scene,
    integrator: &Integrator,
    response: &SpectralResponse,
    options: &RenderOptions,
    PixelJob { x, y, samples }: PixelJob,
    maps: Option<&[HalfMap; 2]>,
    halves: &mut [PixelAccumulator; 2],
    rays: &Cell<u64>,
) {
    let pixel_index = (y * scene.camera.width as usize + x) as u64;
    let exposure = scene.camera.shutter.row_exposure_interval(y as u32);
    if samples.start == 0 {
        // Exact first-surface attributes from the ray through the pixel centre at mid-exposure.
        let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        let mid_pose = scene.trajectory.pose_at(exposure.mid_s());
        if let Some((o, d)) = world_ray(scene, &mid_pose, centre, 550.0) {
            let exit = scene.medium.exit_distance(o, d);
            let hit = scene.geometry.intersect(o, d, 0.0, exit);
            let first = hit.map(|h| crate::integrator::FirstHit {
                range: h.t,
                normal: h.ns,
                albedo: integrator.first_hit_albedo(&h),
            });
            halves[0].set_centre(first);
            halves[1].set_centre(first);
        }
    }
    for s in samples {
        let acc = &mut halves[(s % 2) as usize];
        let (mut sampler, wl, ray) = sample_ray(scene, integrator, options, x, y, s);
        let gather = maps
            .filter(|_| s % BATCH_SAMPLES < GATHER_SAMPLES)
            .map(|m| &m[(s % 2) as usize]);
        let splatted = gather.map(|(_, b)| b.get(pixel_index as usize).copied().unwrap_or_default());
        let mut sample = match ray {
            Some((o, d)) => integrator.camera_sample_gathering(o, d, wl, &mut sampler, rays, gather.map(|(m, _)| m)),
            None => crate::integrator::CameraSample {
                photons: gather.map(|_| Default::default()),
                ..Default::default()
            },
        };
        if let (Some(p), Some(b)) = (&mut sample.photons, splatted) {
            p.backscatter = b;
        }
        acc.add(response, &wl, &sample);
    }
}
