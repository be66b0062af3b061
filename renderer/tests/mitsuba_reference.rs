//! Cross-validation against Mitsuba 3: Turbid renders the scenes of `tools/mitsuba/scenes/` and
//! compares them with Mitsuba 3.9 renders of the same scenes (exported by `turbid export mitsuba`,
//! rendered by `tools/mitsuba/render.py` with `llvm_ad_spectral`, committed in
//! `renderer/tests/data/mitsuba/`: mean R, G, B and the estimated variance of that mean per pixel,
//! var.R, var.G, var.B, from 8 independent renders).
//!
//! Turbid renders each scene twice with independent seeds; their mean T and, per pixel, the
//! variance of T estimated as (a − b)²/4. With M and var(M) from the reference:
//!
//! - region test (4×4 grid, per channel): z = (T̄ − M̄) / √(Σ var T + Σ var M)/n must satisfy
//!   |z| < 4 (a two-sided bound with a false-alarm rate of 6e-5 per region and channel for a
//!   Gaussian mean; 16 regions × 3 channels × 5 scenes = 240 tests); and where the region is not
//!   black (channel mean ≥ 5 % of the region's brightest channel and the region ≥ 2 % of the
//!   image's brightest) and the noise allows it (combined σ ≤ 1/3 % of the mean, so that 1 % is
//!   at least 3σ), the relative error |T̄ − M̄|/M̄ must be below 1 %.
//! - per-pixel test: r = Σ (T − M)² / Σ (var T + var M) over every pixel and channel is 1 in
//!   expectation when the two renderers agree pixel by pixel (any bias adds to the numerator);
//!   it must lie in [0.6, 1.5].
//!
//! Set TURBID_SIDE_BY_SIDE=DIR to write side-by-side PNGs (Turbid left, Mitsuba right), and
//! TURBID_MITSUBA_REGIONS=1 to print every region's means and relative noise.

use std::path::{Path, PathBuf};

use turbid_core::Image;
use turbid_render::build::{build_scene, load_description};
use turbid_render::integrator::{Estimator, IntegratorSettings};
use turbid_render::render::{RenderOptions, render};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The integrator settings of a scene's `[render]` section, with `estimator`.
fn settings(desc: &turbid_render::description::SceneDescription, estimator: Estimator) -> IntegratorSettings {
    IntegratorSettings {
        max_depth: desc.render.max_depth,
        rr_depth: desc.render.rr_depth,
        equiangular: desc.render.equiangular,
        estimator,
    }
}

/// The frame `scene` renders with `settings` at `spp` and `seed`.
fn render_seed(scene: &turbid_render::scene::Scene, settings: IntegratorSettings, spp: u32, seed: u64) -> Image {
    render_kernel(scene, settings, spp, seed, None)
}

/// [`render_seed`] with B from the backscatter kernel of radius `kernel` pixels.
fn render_kernel(
    scene: &turbid_render::scene::Scene,
    settings: IntegratorSettings,
    spp: u32,
    seed: u64,
    kernel: Option<f32>,
) -> Image {
    let options = RenderOptions {
        spp,
        seed,
        threads: None,
        integrator: settings,
        progress: false,
        target_noise: None,
        backscatter_kernel: kernel,
    };
    render(scene, &options).unwrap().image
}

struct Comparison {
    max_rel: f64,
    mean_rel: f64,
    checked: usize,
    max_z: f64,
    pixel_ratio: f64,
}

fn compare(name: &str, spp: u32) -> Comparison {
    let scene_path = repo().join(format!("tools/mitsuba/scenes/{name}.toml"));
    let desc = load_description(&scene_path).unwrap();
    let scene = build_scene(&desc, &scene_path).unwrap();
    let settings = settings(&desc, Default::default());
    let (a, b) = (
        render_seed(&scene, settings, spp / 2, 11),
        render_seed(&scene, settings, spp / 2, 12),
    );
    let reference = Image::read_exr(&repo().join(format!("renderer/tests/data/mitsuba/{name}.exr"))).unwrap();
    let (w, h) = (a.width(), a.height());
    assert_eq!(
        (reference.width(), reference.height()),
        (w, h),
        "{name}: reference size"
    );

    let mut t = vec![[0.0f64; 3]; w * h];
    let mut vt = vec![[0.0f64; 3]; w * h];
    let mut m = vec![[0.0f64; 3]; w * h];
    let mut vm = vec![[0.0f64; 3]; w * h];
    for (c, ch) in ["R", "G", "B"].iter().enumerate() {
        let (pa, pb) = (a.plane(ch).unwrap(), b.plane(ch).unwrap());
        let pm = reference.plane(ch).unwrap();
        let pv = reference.plane(&format!("var.{ch}")).unwrap();
        for i in 0..w * h {
            t[i][c] = 0.5 * (pa[i] as f64 + pb[i] as f64);
            vt[i][c] = 0.25 * (pa[i] as f64 - pb[i] as f64).powi(2);
            m[i][c] = pm[i] as f64;
            vm[i][c] = pv[i] as f64;
        }
    }

    if let Ok(dir) = std::env::var("TURBID_SIDE_BY_SIDE") {
        side_by_side(Path::new(&dir), name, w, h, &t, &m);
    }

    // Region statistics.
    let mut regions = Vec::new();
    for ry in 0..4 {
        for rx in 0..4 {
            let (mut st, mut sm, mut sv) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
            let (mut svt, mut svm) = ([0.0f64; 3], [0.0f64; 3]);
            let mut n = 0.0;
            for y in ry * h / 4..(ry + 1) * h / 4 {
                for x in rx * w / 4..(rx + 1) * w / 4 {
                    let i = y * w + x;
                    for c in 0..3 {
                        st[c] += t[i][c];
                        sm[c] += m[i][c];
                        sv[c] += vt[i][c] + vm[i][c];
                        svt[c] += vt[i][c];
                        svm[c] += vm[i][c];
                    }
                    n += 1.0;
                }
            }
            if std::env::var_os("TURBID_MITSUBA_REGIONS").is_some() {
                println!(
                    "{name} region {}: Turbid {:?} Mitsuba {:?} rel.sigma Turbid {:?} Mitsuba {:?}",
                    ry * 4 + rx,
                    st.map(|v| (v / n * 1e4).round() / 1e4),
                    sm.map(|v| (v / n * 1e4).round() / 1e4),
                    [0, 1, 2].map(|c| (svt[c].sqrt() / st[c].abs() * 1e4).round() / 1e4),
                    [0, 1, 2].map(|c| (svm[c].sqrt() / sm[c].abs() * 1e4).round() / 1e4)
                );
            }
            regions.push((st.map(|v| v / n), sm.map(|v| v / n), sv.map(|v| v.sqrt() / n)));
        }
    }
    let brightest = regions
        .iter()
        .map(|r| r.1.iter().cloned().fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let (mut max_rel, mut sum_rel, mut checked, mut max_z) = (0.0f64, 0.0f64, 0usize, 0.0f64);
    let (mut lit_max_rel, mut lit_count) = (0.0f64, 0usize);
    for (k, (mt, mm, sigma)) in regions.iter().enumerate() {
        let peak = mm.iter().cloned().fold(0.0, f64::max);
        for c in 0..3 {
            // The two renderers' colour matching (CIE tables; 380–720 nm here, 360–830 nm in
            // Mitsuba) differ at the 0.1 % level in X, Y and Z. A channel that is a small difference
            // of them (R of blue-green water, 1 % of G) inherits that as an absolute error, so
            // 0.1 % of the region's brightest channel is added to σ as a systematic floor.
            let sigma_c = (sigma[c].powi(2) + (1e-3 * peak).powi(2)).sqrt();
            let z = if sigma_c > 0.0 { (mt[c] - mm[c]) / sigma_c } else { 0.0 };
            assert!(
                z.abs() < 4.0,
                "{name}: region {k} channel {c}: Turbid {} vs Mitsuba {} is {z:.2} sigma ({})",
                mt[c],
                mm[c],
                sigma_c
            );
            max_z = max_z.max(z.abs());
            let lit = mm[c] >= 0.05 * peak && peak >= 0.02 * brightest && mm[c] > 0.0;
            if lit {
                lit_max_rel = lit_max_rel.max((mt[c] - mm[c]).abs() / mm[c]);
                lit_count += 1;
            }
            if lit && sigma[c] <= 0.01 / 3.0 * mm[c] {
                let rel = (mt[c] - mm[c]).abs() / mm[c];
                assert!(
                    rel < 0.01,
                    "{name}: region {k} channel {c}: Turbid {} vs Mitsuba {}: {:.3} % apart",
                    mt[c],
                    mm[c],
                    rel * 100.0
                );
                max_rel = max_rel.max(rel);
                sum_rel += rel;
                checked += 1;
            }
        }
    }

    // Per-pixel residuals against the estimated noise.
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for i in 0..w * h {
        for c in 0..3 {
            num += (t[i][c] - m[i][c]).powi(2);
            den += vt[i][c] + vm[i][c];
        }
    }
    let pixel_ratio = num / den;
    assert!(
        (0.6..=1.5).contains(&pixel_ratio),
        "{name}: per-pixel squared differences are {pixel_ratio:.3} x the estimated noise"
    );
    let out = Comparison {
        max_rel,
        mean_rel: if checked > 0 { sum_rel / checked as f64 } else { 0.0 },
        checked,
        max_z,
        pixel_ratio,
    };
    println!(
        "{name}: {lit_count} lit region-channels, largest relative difference {:.3} %; {} with sigma <= 1/3 % within 1 %: max {:.3} %, mean {:.3} %; max |z| {:.2}; per-pixel ratio {:.3}",
        lit_max_rel * 100.0,
        out.checked,
        out.max_rel * 100.0,
        out.mean_rel * 100.0,
        out.max_z,
        out.pixel_ratio
    );
    out
}

fn side_by_side(dir: &Path, name: &str, w: usize, h: usize, t: &[[f64; 3]], m: &[[f64; 3]]) {
    let mut values: Vec<f64> = m.iter().map(|p| p[0].max(p[1]).max(p[2])).collect();
    values.sort_by(|a, b| a.total_cmp(b));
    let exposure = 0.9 / values[(values.len() * 99) / 100].max(1e-12);
    let mut rgb = vec![0.0f32; 2 * w * h * 3];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                rgb[(y * 2 * w + x) * 3 + c] = (t[y * w + x][c] * exposure) as f32;
                rgb[(y * 2 * w + w + x) * 3 + c] = (m[y * w + x][c] * exposure) as f32;
            }
        }
    }
    let _ = std::fs::create_dir_all(dir);
    let img = Image::from_interleaved_rgb(2 * w, h, &rgb).unwrap();
    img.write_png(&dir.join(format!("{name}.png"))).unwrap();
}

#[test]
fn absorbing_water_matches_mitsuba() {
    compare("absorbing", 1024);
}

#[test]
fn spot_light_over_a_textured_plane_matches_mitsuba() {
    compare("spot-textured", 1024);
}

#[test]
fn directional_light_into_a_slab_matches_mitsuba() {
    compare("directional-slab", 1024);
}

#[test]
fn henyey_greenstein_water_matches_mitsuba() {
    compare("hg", 1024);
}

#[test]
fn petzold_water_matches_mitsuba() {
    compare("petzold", 1024);
}

/// The photon estimator (`render.estimator = "photons"`, r = 0.1 m) on the scene with multiply
/// scattered lamp light (`spot-multiple.toml`, three vertices; its reference has 131072 spp):
/// per 4 × 4 region and channel, the mean of 4 seeds at 64 spp is within 4
/// standard errors (its seeds' spread combined with the reference's) plus the kernel's bias
/// allowance of 3 % of the reference's mean (tests/photons.rs states the same against the path
/// tracer); and so is the same estimate with B from the backscatter kernel (r = 4 px),
/// whose blur moves region means only at the regions' edges.
#[test]
fn the_photon_estimate_matches_mitsuba_within_its_kernel_bias() {
    for (name, kernel) in [("spot-multiple", None), ("spot-multiple", Some(4.0))] {
        let scene_path = repo().join(format!("tools/mitsuba/scenes/{name}.toml"));
        let desc = load_description(&scene_path).unwrap();
        let scene = build_scene(&desc, &scene_path).unwrap();
        let photons = Estimator::Photons {
            photons: 100_000,
            radius: 0.1,
            backscatter: true,
        };
        let settings = settings(&desc, photons);
        let images: Vec<Image> = (21..25)
            .map(|seed| render_kernel(&scene, settings, 64, seed, kernel))
            .collect();
        let reference = Image::read_exr(&repo().join(format!("renderer/tests/data/mitsuba/{name}.exr"))).unwrap();
        let (w, h) = (reference.width(), reference.height());
        for ch in ["R", "G", "B"] {
            let pm = reference.plane(ch).unwrap();
            let pv = reference.plane(&format!("var.{ch}")).unwrap();
            for ry in 0..4 {
                for rx in 0..4 {
                    let pixels: Vec<usize> = (ry * h / 4..(ry + 1) * h / 4)
                        .flat_map(|y| (rx * w / 4..(rx + 1) * w / 4).map(move |x| y * w + x))
                        .collect();
                    let n = pixels.len() as f64;
                    let mean_of = |p: &[f32]| pixels.iter().map(|&i| p[i] as f64).sum::<f64>() / n;
                    let seeds: Vec<f64> = images.iter().map(|img| mean_of(img.plane(ch).unwrap())).collect();
                    let t = seeds.iter().sum::<f64>() / 4.0;
                    let var_t = seeds.iter().map(|s| (s - t).powi(2)).sum::<f64>() / 3.0 / 4.0;
                    let m = mean_of(pm);
                    let var_m = pixels.iter().map(|&i| pv[i] as f64).sum::<f64>() / (n * n);
                    let bound = 4.0 * (var_t + var_m).sqrt() + 0.03 * m.abs();
                    assert!(
                        (t - m).abs() <= bound,
                        "{name}, kernel {kernel:?}: region {} channel {ch}: photons {t} vs Mitsuba {m} (bound {bound})",
                        ry * 4 + rx
                    );
                }
            }
        }
    }
}
