//! A ray-space kernel estimate of backscatter (`render.backscatter_kernel`).
//!
//! B of a pixel is the in-scattered radiance integrated along its camera ray up to the first
//! surface, ∫₀^{t_s} T(t) σ_s L_s(t) dt. In water lit by lamps L_s is smooth in space, so B
//! changes slowly with the ray's direction and quickly only where t_s does (silhouettes). The
//! estimate averages the path-traced B over the pixels within a radius r whose pixel-centre rays
//! end at the same range (within [`RANGE_TOLERANCE`] of it, or none of them at a surface):
//!
//! ```text
//! B̂_p = Σ_q k(|p − q| / r) g(t_q / t_p) B_q / Σ_q k g,    k(u) = 1 − u² (u < 1),
//! g(ρ) = 1 − ((ρ − 1) / τ)² (|ρ − 1| < τ)
//! ```
//!
//! It is a density estimate in the space of camera rays, as a photon map's is in 3D space: its
//! variance falls with the number of pixels in the kernel and its bias, the curvature of B over
//! r pixels, with r². The radius is r up to [`FIXED_RADIUS_SPP`] samples per pixel, so that below
//! it the noise falls as 1/N like the path tracer's and times to a noise target extrapolate as
//! theirs do; beyond it the radius shrinks as r (N₀ / N)^{1/6} (the exponent that balances a 2D
//! kernel's r² bias against its 1 / (N r²) variance), so the estimate is consistent: more samples
//! give a sharper kernel and the path tracer's B in the limit. D, J and t are not touched, so
//! D = J·t and I = D + B hold exactly. Measured bias and noise are in
//! docs/measurements.md ("Backscatter kernel").

use glam::Vec3;

use crate::film::PixelValue;

/// The largest relative range difference τ at which a neighbour still counts: B changes by
/// about σ_t Δt e^{−σ_t t} relative to itself when the range moves by Δt, well under a percent at
/// τ = 3 % in the waters of the presets.
pub const RANGE_TOLERANCE: f32 = 0.03;

/// The samples per pixel up to which the kernel keeps its radius, N₀.
pub const FIXED_RADIUS_SPP: u32 = 1024;

/// The kernel radius in pixels at `spp` samples per pixel for a scene's radius `radius`: that
/// radius up to [`FIXED_RADIUS_SPP`], then shrinking as spp^(−1/6).
pub fn radius_at(radius: f32, spp: u32) -> f32 {
    radius * (FIXED_RADIUS_SPP as f32 / spp.max(FIXED_RADIUS_SPP) as f32).powf(1.0 / 6.0)
}

/// The weight of a neighbour at range `t_q` for a pixel at range `t_p` (∞ where the pixel-centre
/// ray meets no surface).
fn range_weight(t_p: f32, t_q: f32) -> f32 {
    match (t_p.is_finite(), t_q.is_finite()) {
        (false, false) => 1.0,
        (true, true) if t_p > 0.0 => {
            let u = (t_q / t_p - 1.0) / RANGE_TOLERANCE;
            (1.0 - u * u).max(0.0)
        }
        _ => 0.0,
    }
}

/// The kernel estimate of B (module doc) of a `width`-wide row-major image's pixels, in place,
/// with radius `radius` pixels. Each pixel's sum runs in a fixed order, so the result does not
/// depend on the thread count.
pub fn smooth_backscatter(width: usize, pixels: &mut [PixelValue], radius: f32) {
    use rayon::prelude::*;
    if width == 0 || !(radius > 1.0) {
        return;
    }
    let height = pixels.len() / width;
    let reach = radius.ceil() as isize - 1;
    let source: Vec<(Vec3, f32)> = pixels.iter().map(|p| (p.backscatter, p.range)).collect();
    pixels.par_iter_mut().enumerate().for_each(|(i, pixel)| {
        let (x, y) = ((i % width) as isize, (i / width) as isize);
        let t_p = source[i].1;
        let (mut sum, mut weights) = (Vec3::ZERO, 0.0f32);
        for qy in (y - reach).max(0)..=(y + reach).min(height as isize - 1) {
            for qx in (x - reach).max(0)..=(x + reach).min(width as isize - 1) {
                let d2 = ((qx - x).pow(2) + (qy - y).pow(2)) as f32;
                let k = 1.0 - d2 / (radius * radius);
                if k <= 0.0 {
                    continue;
                }
                let (b, t_q) = source[qy as usize * width + qx as usize];
                let w = k * range_weight(t_p, t_q);
                if w > 0.0 {
                    sum += w * b;
                    weights += w;
                }
            }
        }
        // The pixel itself has weight 1 unless its range is not positive; then it keeps its own B.
        pixel.backscatter = if weights > 0.0 { sum / weights } else { source[i].0 };
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(b: f32, range: f32) -> PixelValue {
        PixelValue {
            direct: Vec3::ZERO,
            backscatter: Vec3::splat(b),
            clean: Vec3::ZERO,
            transmission: Vec3::ONE,
            albedo: Vec3::ZERO,
            normal: Vec3::Z,
            range,
        }
    }

    /// A B that is linear across the image is kept exactly away from the borders (a symmetric
    /// kernel has no first-order bias), and a step in B at a step in range is not blurred.
    #[test]
    fn linear_backscatter_is_kept_and_silhouettes_stay_sharp() {
        let (w, h) = (24usize, 16usize);
        let mut img: Vec<PixelValue> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                if x < 12.0 {
                    pixel(0.1 + 0.01 * x + 0.02 * y, 3.0)
                } else {
                    pixel(2.0, 1.0)
                }
            })
            .collect();
        let before: Vec<f32> = img.iter().map(|p| p.backscatter.x).collect();
        smooth_backscatter(w, &mut img, 3.5);
        for y in 3..h - 3 {
            for x in 3..9 {
                let i = y * w + x;
                assert!((img[i].backscatter.x - before[i]).abs() < 1e-5, "pixel ({x}, {y})");
            }
            for x in 12..w {
                assert_eq!(img[y * w + x].backscatter.x, 2.0, "pixel ({x}, {y}) took the far side");
            }
        }
    }

    /// Independent noise of unit variance falls by the kernel's effective number of pixels,
    /// (Σ k)² / Σ k² = 84.5 for r = 6 (computed from the weights), within 12 % over 480 × 480 pixels (about 2000 independent
    /// kernel areas: a standard error of 3 %).
    #[test]
    fn noise_falls_by_the_kernels_effective_pixel_count() {
        let (w, r) = (512usize, 6.0f32);
        let mut rng = crate::rng::Sampler::new(9, 0, 0);
        let mut img: Vec<PixelValue> = (0..w * w).map(|_| pixel(rng.next_f32() * 12f32.sqrt(), 2.0)).collect();
        smooth_backscatter(w, &mut img, r);
        let (mut s1, mut s2) = (0.0f64, 0.0f64);
        for dy in -6i32..=6 {
            for dx in -6i32..=6 {
                let k = (1.0 - (dx * dx + dy * dy) as f64 / 36.0).max(0.0);
                s1 += k;
                s2 += k * k;
            }
        }
        let expected_var = s2 / (s1 * s1);
        let inner: Vec<f64> = (16..w - 16)
            .flat_map(|y| (16..w - 16).map(move |x| (x, y)))
            .map(|(x, y)| img[y * w + x].backscatter.x as f64)
            .collect();
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        let var = inner.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (inner.len() - 1) as f64;
        assert!(
            (var / expected_var - 1.0).abs() < 0.12,
            "variance {var:.5}, expected {expected_var:.5}"
        );
    }

    /// A pixel at range 0 (which no neighbour matches) keeps its own B instead of 0 / 0.
    #[test]
    fn a_pixel_without_a_positive_range_keeps_its_own_backscatter() {
        let mut img = vec![pixel(1.0, 2.0), pixel(0.5, 0.0), pixel(1.0, 2.0)];
        smooth_backscatter(3, &mut img, 2.5);
        assert_eq!(img[1].backscatter.x, 0.5);
        assert_eq!(img[0].backscatter.x, 1.0);
    }

    #[test]
    fn radius_is_fixed_then_shrinks_as_the_sixth_root_of_the_samples() {
        assert_eq!(radius_at(4.0, 1), 4.0);
        assert_eq!(radius_at(4.0, FIXED_RADIUS_SPP), 4.0);
        assert!((radius_at(4.0, 64 * FIXED_RADIUS_SPP) - 4.0 / 2.0).abs() < 1e-5);
    }
}
