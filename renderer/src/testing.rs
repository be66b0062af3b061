//! Statistical test harness shared by every sampler's test (as Mitsuba's `chi2` module):
//! Pearson's chi-square goodness-of-fit of a sampling routine against its claimed pdf.
//!
//! Bins whose expected count is below 5 are pooled (Cochran's rule); the statistic is compared
//! with the chi-square distribution through the Wilson–Hilferty normal approximation, and a test
//! fails when its p-value is below 1e-3 (fixed seeds, so a passing test passes every time).
//!
//! Also the frame helpers the image-level tests share: the default scene at a test size and a
//! layer's luminance.

use glam::{Vec2, Vec3};

use crate::rng::Sampler;

const SAMPLES: usize = 400_000;
const SIGNIFICANCE: f64 = 1e-3;

/// Chi-square test of a direction sampler `sample(u)` against `pdf(ω)` (per steradian), on a
/// 20 × 40 grid in (cos θ, φ); expected counts integrated by a 12 × 12 midpoint rule per cell.
pub fn chi_square_sphere(mut sample: impl FnMut(Vec2) -> Vec3, pdf: impl Fn(Vec3) -> f32, seed: u64) {
    let (nt, np) = (20usize, 40usize);
    let mut observed = vec![0f64; nt * np];
    let mut s = Sampler::new(seed, 0, 0);
    for _ in 0..SAMPLES {
        let w = sample(s.next_2d());
        let cos = w.z.clamp(-1.0, 1.0);
        let phi = w.y.atan2(w.x).rem_euclid(2.0 * std::f32::consts::PI);
        let i = (((cos + 1.0) * 0.5 * nt as f32) as usize).min(nt - 1);
        let j = ((phi / (2.0 * std::f32::consts::PI) * np as f32) as usize).min(np - 1);
        observed[i * np + j] += 1.0;
    }
    let mut expected = vec![0f64; nt * np];
    let sub = 12;
    for i in 0..nt {
        for j in 0..np {
            let mut acc = 0.0;
            for a in 0..sub {
                for b in 0..sub {
                    let cos = -1.0 + 2.0 * (i as f64 + (a as f64 + 0.5) / sub as f64) / nt as f64;
                    let phi = 2.0 * std::f64::consts::PI * (j as f64 + (b as f64 + 0.5) / sub as f64) / np as f64;
                    let r = (1.0 - cos * cos).max(0.0).sqrt();
                    let w = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, cos as f32);
                    acc += pdf(w) as f64;
                }
            }
            let cell = (2.0 / nt as f64) * (2.0 * std::f64::consts::PI / np as f64);
            expected[i * np + j] = acc / (sub * sub) as f64 * cell * SAMPLES as f64;
        }
    }
    assert_chi_square(&observed, &expected);
}

/// Chi-square test of a 1-D sampler `sample(u)` on [a, b] against `pdf(x)`, on 50 bins.
pub fn chi_square_1d(mut sample: impl FnMut(f32) -> f32, pdf: impl Fn(f32) -> f32, a: f32, b: f32, seed: u64) {
    let n = 50usize;
    let mut observed = vec![0f64; n];
    let mut s = Sampler::new(seed, 1, 0);
    for _ in 0..SAMPLES {
        let x = sample(s.next_f32());
        assert!(x >= a && x <= b, "sample {x} outside [{a}, {b}]");
        observed[(((x - a) / (b - a) * n as f32) as usize).min(n - 1)] += 1.0;
    }
    let expected: Vec<f64> = (0..n)
        .map(|i| {
            let h = (b - a) as f64 / n as f64;
            let m = 16;
            (0..m)
                .map(|k| pdf(a + (h * (i as f64 + (k as f64 + 0.5) / m as f64)) as f32) as f64)
                .sum::<f64>()
                / m as f64
                * h
                * SAMPLES as f64
        })
        .collect();
    assert_chi_square(&observed, &expected);
}

/// ∫ₐᵇ f by the composite Simpson rule on `n` (even) intervals, in f64: the reference
/// quadrature of tests.
pub fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    assert!(
        n >= 2 && n.is_multiple_of(2),
        "Simpson's rule needs an even number of intervals, not {n}"
    );
    let h = (b - a) / n as f64;
    let inner: f64 = (1..n)
        .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * h / 3.0
}

/// Pools cells with expected < 5, then fails if the chi-square p-value is below the significance.
pub fn assert_chi_square(observed: &[f64], expected: &[f64]) {
    let total_expected: f64 = expected.iter().sum();
    let total_observed: f64 = observed.iter().sum();
    assert!(
        (total_expected / total_observed - 1.0).abs() < 0.02,
        "the pdf integrates to {} of the samples' mass, not 1",
        total_expected / total_observed
    );
    let (mut chi2, mut dof) = (0.0, 0usize);
    let (mut pool_o, mut pool_e, mut outside) = (0.0, 0.0, 0.0);
    for (&o, &e) in observed.iter().zip(expected) {
        if e < 5.0 {
            pool_o += o;
            pool_e += e;
            if e == 0.0 {
                outside += o;
            }
            continue;
        }
        chi2 += (o - e).powi(2) / e;
        dof += 1;
    }
    // Cells whose quadrature points all have pdf 0 may still be grazed by the support's edge;
    // more than 1e-4 of the samples there means the sampler leaves the support.
    assert!(
        outside <= 1e-4 * total_observed,
        "{outside} samples fell where the pdf is zero"
    );
    if pool_e >= 5.0 {
        chi2 += (pool_o - pool_e).powi(2) / pool_e;
        dof += 1;
    }
    let k = (dof.max(2) - 1) as f64;
    // Wilson–Hilferty: (χ²/k)^(1/3) is approximately normal with mean 1 − 2/(9k), variance 2/(9k).
    let z = ((chi2 / k).cbrt() - (1.0 - 2.0 / (9.0 * k))) / (2.0 / (9.0 * k)).sqrt();
    let p = 0.5 * erfc(z / std::f64::consts::SQRT_2);
    assert!(
        p > SIGNIFICANCE,
        "chi-square {chi2:.1} with {k} degrees of freedom: p = {p:.2e}"
    );
}

/// The complementary error function (Numerical Recipes' Chebyshev fit, |error| < 1.2e-7).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The default scene (`scenes/spot-seafloor.toml`) at `width` × `height`, and its description.
pub fn default_scene(width: u32, height: u32) -> (crate::description::SceneDescription, crate::scene::Scene) {
    use crate::build::{Overrides, apply_overrides, build_scene, load_description};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/spot-seafloor.toml");
    let mut desc = load_description(&path).expect("the default scene loads");
    apply_overrides(
        &mut desc,
        &Overrides {
            resolution: Some([width, height]),
            spp: None,
            seed: None,
        },
    );
    let scene = build_scene(&desc, &path).expect("the default scene builds");
    (desc, scene)
}

/// The Rec. 709 luminance of layer `prefix` (`""` for I, `"clean."`, ...) per pixel.
pub fn layer_luminance(img: &turbid_core::Image, prefix: &str) -> Vec<f64> {
    let p = |c: &str| img.plane(&format!("{prefix}{c}")).expect("the frame has the layer");
    let (r, g, b) = (p("R"), p("G"), p("B"));
    (0..r.len())
        .map(|i| 0.2126 * r[i] as f64 + 0.7152 * g[i] as f64 + 0.0722 * b[i] as f64)
        .collect()
}

/// Per `size` × `size` region of frames `width` pixels wide, the mean over `images` (renders of
/// independent seeds) of the region's mean luminance of layer `prefix`, and its standard error
/// from the images' spread; regions in row-major order.
pub fn region_means(images: &[turbid_core::Image], prefix: &str, width: usize, size: usize) -> Vec<(f64, f64)> {
    let height = images.first().map_or(0, |img| img.height());
    let (cols, rows) = (width / size, height / size);
    let per_seed: Vec<Vec<f64>> = images
        .iter()
        .map(|img| {
            let mut sums = vec![0.0; cols * rows];
            for (i, v) in layer_luminance(img, prefix).iter().enumerate() {
                let (x, y) = (i % width / size, i / width / size);
                if x < cols && y < rows {
                    sums[y * cols + x] += v / (size * size) as f64;
                }
            }
            sums
        })
        .collect();
    let k = per_seed.len() as f64;
    (0..cols * rows)
        .map(|r| {
            let m = per_seed.iter().map(|s| s[r]).sum::<f64>() / k;
            let var = per_seed.iter().map(|s| (s[r] - m).powi(2)).sum::<f64>() / (k - 1.0);
            (m, (var / k).sqrt())
        })
        .collect()
}

/// ρ of layer `prefix` between two renders of independent seeds: sqrt(mean (Y_a − Y_b)² / 2) over
/// the mean of (Y_a + Y_b) / 2, as `turbid bench --quality` computes it.
pub fn two_seed_rho(a: &turbid_core::Image, b: &turbid_core::Image, prefix: &str) -> f64 {
    let (a, b) = (layer_luminance(a, prefix), layer_luminance(b, prefix));
    let msd = a.iter().zip(&b).map(|(x, y)| 0.5 * (x - y).powi(2)).sum::<f64>() / a.len() as f64;
    let mean = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).sum::<f64>() / a.len() as f64;
    msd.sqrt() / mean
}
