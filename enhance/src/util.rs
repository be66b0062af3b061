//! Small shared helpers: RGB plane access, runtime instruction-set dispatch, fast
//! transcendental approximations, histograms, deterministic sums.

use rayon::prelude::*;
use turbid_core::Image;

use crate::error::{EnhanceError, Result};

/// The three `R`, `G`, `B` planes of an image, or an error naming what is missing.
pub fn rgb_planes(img: &Image) -> Result<[&[f32]; 3]> {
    let get = |n: &str| {
        img.plane(n).ok_or_else(|| {
            EnhanceError::Shape(format!(
                "expected an image with R, G, B channels, got {} channel(s): {}",
                img.channel_count(),
                img.channel_names().join(", ")
            ))
        })
    };
    if img.pixel_count() == 0 {
        return Err(EnhanceError::Shape("the image is empty".into()));
    }
    Ok([get("R")?, get("G")?, get("B")?])
}

/// An `R,G,B` image from three planes of `w * h` samples.
pub fn rgb_image(w: usize, h: usize, planes: [Vec<f32>; 3]) -> Image {
    let [r, g, b] = planes;
    Image::from_planes(w, h, vec![("R".into(), r), ("G".into(), g), ("B".into(), b)])
        .expect("three planes of w*h samples")
}

/// A one-channel image named `name`.
pub fn mono_image(w: usize, h: usize, name: &str, plane: Vec<f32>) -> Image {
    Image::from_planes(w, h, vec![(name.into(), plane)]).expect("one plane of w*h samples")
}

/// A plane of `n` zeros (`T::default()`), cleared by all of rayon's threads: a full-resolution
/// output plane is 2–8 MB, and clearing it on one thread (what `vec![0.0; n]` does when the
/// allocator reuses memory) leaves the other cores idle for a millisecond or more.
pub fn cleared_plane<T: Copy + Default + Send + Sync>(n: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    v.par_extend(rayon::iter::repeat_n(T::default(), n));
    v
}

/// Runs `op` compiled for the widest instruction set this CPU offers (AVX-512, x86-64-v4, or
/// AVX2, x86-64-v3, where present) by `pulp`'s safe runtime dispatch, else as built (SSE2 on
/// x86-64). `op`'s
/// `with_simd` and everything it calls must be `#[inline(always)]` so that its loops are
/// vectorised for that set. Results are the same on every path: Rust never fuses a multiply and
/// an add, and every operation used is exactly rounded.
#[inline(always)]
pub fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
    #[cfg(test)]
    if FORCE_BASELINE.load(std::sync::atomic::Ordering::Relaxed) {
        return pulp::Simd::vectorize(pulp::Scalar::new(), op);
    }
    pulp::Arch::new().dispatch(op)
}

/// Tests set this to run every [`dispatch`] on the baseline path, to compare it with the
/// dispatched one.
#[cfg(test)]
pub static FORCE_BASELINE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `f` on the baseline path and on the dispatched one, each in a 1-thread and a 3-thread pool:
/// the four results, which must be equal.
#[cfg(test)]
pub fn on_every_path<R: Send>(f: impl Fn() -> R + Sync) -> [R; 4] {
    use std::sync::atomic::Ordering::Relaxed;
    let pool = |k| rayon::ThreadPoolBuilder::new().num_threads(k).build().unwrap();
    let (p1, p3) = (pool(1), pool(3));
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    FORCE_BASELINE.store(true, Relaxed);
    let a = p1.install(&f);
    let b = p3.install(&f);
    FORCE_BASELINE.store(false, Relaxed);
    [a, b, p1.install(&f), p3.install(&f)]
}

/// Rows per parallel task for a `w`-wide image: about 64 Ki samples, at least one row.
#[inline]
pub fn rows_per_task(w: usize) -> usize {
    (65_536 / w.max(1)).max(1)
}

/// Natural logarithm, branch-free, to about 2e-7 relative error for normal positive `x`
/// (zero, negative and subnormal inputs give a large negative number, never NaN).
#[inline(always)]
pub fn fast_ln(x: f32) -> f32 {
    let x = x.max(1e-30);
    let bits = x.to_bits();
    // Split x = m · 2^e with m in [sqrt(1/2), sqrt(2)).
    let e0 = ((bits >> 23) & 0xff) as i32 - 127;
    let mbits = (bits & 0x007f_ffff) | 0x3f80_0000;
    let m0 = f32::from_bits(mbits);
    let big = m0 > std::f32::consts::SQRT_2;
    let m = if big { m0 * 0.5 } else { m0 };
    let e = (e0 + big as i32) as f32;
    // ln(m) = 2 atanh(s), s = (m-1)/(m+1), |s| < 0.1716.
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let p = 2.0 + s2 * (0.666_666_7 + s2 * (0.4 + s2 * (0.285_714_3 + s2 * 0.222_222_2)));
    s * p + e * std::f32::consts::LN_2
}

/// e^x, branch-free, to about 2e-7 relative error for |x| < 80 (clamped outside).
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    let k = (x * std::f32::consts::LOG2_E).round();
    // Cody–Waite: ln 2 split in a part exact in f32 times small integers and a remainder.
    let r = (x - k * 0.693_145_75) - k * 1.428_606_8e-6;
    // e^r for |r| <= ln2/2, degree-6 Taylor.
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let scale = f32::from_bits(((k as i32 + 127) as u32) << 23);
    p * scale
}

/// Cube root for x ≥ 0 (negative x is treated as 0), to about 1e-7 relative error.
#[inline(always)]
pub fn fast_cbrt(x: f32) -> f32 {
    let xs = x.max(1e-30);
    // Bit-level initial guess (~3%), then Halley then Newton: y ← y·(y³ + 2x)/(2y³ + x),
    // y ← (2y + x/y²)/3. Branch-free so loops over it vectorise.
    let mut y = f32::from_bits(xs.to_bits() / 3 + 0x2a51_19f2);
    let y3 = y * y * y;
    y *= (y3 + 2.0 * xs) / (2.0 * y3 + xs);
    y = (2.0 * y + xs / (y * y)) * (1.0 / 3.0);
    if x > 0.0 { y } else { 0.0 }
}

/// x^(−1/3) for x > 0, division-free (bit-level first guess, three Newton steps
/// y ← y·(4 − x·y³)/3), to about 2e-7 relative error for x in [1e-30, 1e30] (x is clamped to
/// that range).
#[inline(always)]
pub fn fast_inv_cbrt(x: f32) -> f32 {
    let x = x.clamp(1e-30, 1e30);
    let mut y = f32::from_bits(0x54a2_fa8c - x.to_bits() / 3);
    for _ in 0..3 {
        let y3 = y * y * y;
        y *= (4.0 - x * y3) * (1.0 / 3.0);
    }
    y
}

/// ⌊v⌋ for 0 ≤ v < 2²², exactly, in float operations only (so loops over it vectorise
/// without the saturating float-to-integer conversion): v + 2²³ − 2²³ is v rounded to the
/// nearest integer (ties to even), one less if that is above v.
#[inline(always)]
pub fn floor_small(v: f32) -> f32 {
    const BIG: f32 = 8_388_608.0;
    let r = (v + BIG) - BIG;
    if r > v { r - 1.0 } else { r }
}

/// round(v) (halves away from zero, as `f32::round`) for 0 ≤ v < 2²², exactly: v − ⌊v⌋ is
/// exact in that range.
#[inline(always)]
pub fn round_nonneg(v: f32) -> f32 {
    let t = floor_small(v);
    if v - t >= 0.5 { t + 1.0 } else { t }
}

/// The integer value of an integral `f` in [0, 2²²) from the mantissa of f + 2²³ (no
/// float-to-integer conversion).
#[inline(always)]
pub fn small_int(f: f32) -> u32 {
    (f + 8_388_608.0).to_bits() & 0x007f_ffff
}

/// Cube root for x ≥ 0 by [`fast_inv_cbrt`]: x · (x^(−1/3))², division-free; 0 for x ≤ 0.
#[inline(always)]
pub fn fast_cbrt_nodiv(x: f32) -> f32 {
    let r = fast_inv_cbrt(x);
    if x > 0.0 { x * r * r } else { 0.0 }
}

/// A histogram-based quantile estimator over a plane (parallel). `qs` are fractions in [0, 1];
/// the answers are accurate to (max − min)/bins.
pub fn quantiles(data: &[f32], qs: &[f32], bins: usize) -> Vec<f32> {
    quantiles_and_bin_width(data, qs, bins).0
}

/// [`quantiles`], and the width of a histogram bin ((max − min) / bins).
pub fn quantiles_and_bin_width(data: &[f32], qs: &[f32], bins: usize) -> (Vec<f32>, f32) {
    let (lo, hi) = data
        .par_chunks(65_536)
        .map(|c| {
            // Plain comparisons (NaN never wins them) so the loop vectorises; infinities are
            // dropped afterwards by the finiteness check of the result.
            let (mut a, mut b) = ([f32::INFINITY; 8], [f32::NEG_INFINITY; 8]);
            let mut it = c.chunks_exact(8);
            for ch in &mut it {
                for l in 0..8 {
                    let v = if ch[l].is_finite() { ch[l] } else { f32::NAN };
                    a[l] = if v < a[l] { v } else { a[l] };
                    b[l] = if v > b[l] { v } else { b[l] };
                }
            }
            let mut lo = a.iter().copied().fold(f32::INFINITY, f32::min);
            let mut hi = b.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            for &v in it.remainder() {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            (lo, hi)
        })
        .reduce(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        );
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        let v = if lo.is_finite() { lo } else { 0.0 };
        return (qs.iter().map(|_| v).collect(), 0.0);
    }
    let scale = bins as f32 / (hi - lo);
    let hist = data
        .par_chunks(65_536)
        .map(|c| {
            let mut h = vec![0u32; bins];
            for &v in c {
                // NaN and ±∞ fail the range test; `as usize` saturates.
                if v >= lo && v <= hi {
                    let b = (((v - lo) * scale) as usize).min(bins - 1);
                    h[b] += 1;
                }
            }
            h
        })
        .reduce(
            || vec![0u32; bins],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        );
    let total: u64 = hist.iter().map(|&c| c as u64).sum();
    let values = qs
        .iter()
        .map(|&q| {
            let target = (q.clamp(0.0, 1.0) as f64 * total as f64).round() as u64;
            let mut acc = 0u64;
            for (i, &c) in hist.iter().enumerate() {
                acc += c as u64;
                if acc >= target.max(1) {
                    // Centre of the bin.
                    return lo + (i as f32 + 0.5) / scale;
                }
            }
            hi
        })
        .collect();
    (values, (hi - lo) / bins as f32)
}

/// Mean of a plane in f64 (parallel; the same at any thread count).
pub fn mean(data: &[f32]) -> f64 {
    if data.is_empty() {
        return 0.0;
    }
    // Per-block sums added in order: the same at any thread count.
    let parts: Vec<f64> = data.par_chunks(65_536).map(sum_f64).collect();
    parts.iter().sum::<f64>() / data.len() as f64
}

/// Sum of a slice: 16 f32 lanes over blocks of 4096 (vectorisable), blocks added in f64, so
/// the relative error stays about 1e-6 whatever the length.
#[inline(always)]
pub fn sum_f64(c: &[f32]) -> f64 {
    let mut total = 0.0f64;
    for block in c.chunks(4096) {
        let mut a = [0.0f32; 16];
        let mut it = block.chunks_exact(16);
        for ch in &mut it {
            for l in 0..16 {
                a[l] += ch[l];
            }
        }
        total += a.iter().map(|&v| v as f64).sum::<f64>() + it.remainder().iter().map(|&v| v as f64).sum::<f64>();
    }
    total
}

/// Linear-sRGB relative luminance (BT.709 weights).
#[inline(always)]
pub fn luminance(r: f32, g: f32, b: f32) -> f32 {
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_math_is_accurate() {
        let mut x = 1e-6f32;
        while x < 1e6 {
            let l = fast_ln(x);
            assert!((l - x.ln()).abs() < 2e-6 * x.ln().abs().max(1.0), "ln {x}: {l}");
            let c = fast_cbrt(x);
            assert!((c / x.cbrt() - 1.0).abs() < 1e-6, "cbrt {x}: {c}");
            x *= 1.37;
        }
        let mut x = -30.0f32;
        while x < 30.0 {
            let e = fast_exp(x);
            assert!((e / x.exp() - 1.0).abs() < 1e-6, "exp {x}: {e}");
            x += 0.173;
        }
        assert_eq!(fast_cbrt(0.0), 0.0);
        let mut x = 1e-30f32;
        while x < 1e30 {
            let ic = fast_inv_cbrt(x) as f64;
            let exact = (x as f64).powf(-1.0 / 3.0);
            assert!((ic / exact - 1.0).abs() < 1e-6, "inv cbrt {x}: {ic}");
            let c2 = fast_cbrt_nodiv(x) as f64;
            assert!(
                (c2 / (x as f64).cbrt() - 1.0).abs() < 1e-6,
                "cbrt (no division) {x}: {c2}"
            );
            x *= 1.0731;
        }
        assert_eq!(fast_cbrt_nodiv(0.0), 0.0);
        assert!(fast_ln(0.0) < -60.0);
        // floor_small, round_nonneg, small_int are floor, round, `as u32` on [0, 2²²): every
        // half, its neighbours, a sweep.
        let check = |u: f32| {
            assert_eq!(floor_small(u), u.floor(), "floor {u}");
            assert_eq!(round_nonneg(u), u.round(), "round {u}");
            assert_eq!(small_int(u.floor()), u.floor() as u32, "int {u}");
        };
        for i in 0..600u32 {
            let v = i as f32 * 0.5;
            check(v);
            check(f32::from_bits(v.to_bits() + 1));
            if v > 0.0 {
                check(f32::from_bits(v.to_bits() - 1));
            }
        }
        let mut v = 1e-3f32;
        while v < 4.19e6 {
            check(v);
            v *= 1.0013;
        }
    }

    #[test]
    fn quantiles_of_a_ramp() {
        let d: Vec<f32> = (0..10_000).map(|i| i as f32 / 9999.0).collect();
        let q = quantiles(&d, &[0.01, 0.5, 0.99], 4096);
        assert!(
            (q[0] - 0.01).abs() < 1e-3 && (q[1] - 0.5).abs() < 1e-3 && (q[2] - 0.99).abs() < 1e-3,
            "{q:?}"
        );
    }
}
