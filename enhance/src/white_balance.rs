//! White balance by a global illuminant estimate, three classics:
//! - **grey world** (G. Buchsbaum, "A spatial processor model for object colour perception",
//!   J. Franklin Institute 310, 1980): the illuminant is the mean colour, e_c = mean(I_c);
//! - **white patch / max-RGB** (E. Land, J. McCann, "Lightness and Retinex theory", JOSA 61,
//!   1971): the illuminant is the per-channel maximum, e_c = max(I_c) (`percentile = 1`; a lower
//!   percentile makes it robust to clipped speculars);
//! - **shades of grey** (G. Finlayson, E. Trezzi, "Shades of Gray and Colour Constancy",
//!   CIC 2004): the Minkowski p-norm mean, e_c = (mean(I_c^p))^(1/p), p = 6 (the paper's best).
//!
//! Shades of grey is grey world at p = 1 and white patch at p = ∞. The correction is von Kries:
//! J_c = I_c · ē / e_c with ē = (e_R + e_G + e_B)/3, so the mean brightness is kept. The
//! illuminant returned by the harness is e's chromaticity (components summing to 1).
//!
//! [`grey_world_u8`] is grey world on 8-bit planes (the `uint8` form OpenCV users time):
//! exact integer means, outputs min(round(I·g), 255) through a table of byte pairs.

use rayon::prelude::*;

use crate::util::{cleared_plane, dispatch};

/// Per-channel gains `ē / e_c` for an illuminant estimate `e`.
pub fn gains(e: [f64; 3]) -> [f32; 3] {
    let m = (e[0] + e[1] + e[2]) / 3.0;
    e.map(|v| if v > 0.0 { (m / v) as f32 } else { 1.0 })
}

/// The grey-world illuminant: the mean of each channel (one parallel pass over the three
/// planes; sums in f32 blocks added in f64, relative error about 1e-6). The blocks' sums are
/// added in order, so the result does not depend on the thread count.
pub fn grey_world_illuminant(rgb: [&[f32]; 3]) -> [f64; 3] {
    let n = rgb[0].len();
    if n == 0 {
        return [0.0; 3];
    }
    let chunk = 1 << 16;
    let parts: Vec<[f64; 3]> = (0..n.div_ceil(chunk))
        .into_par_iter()
        .map(|ci| {
            let r = ci * chunk..((ci + 1) * chunk).min(n);
            rgb.map(|p| dispatch(PlaneSum(&p[r.clone()])))
        })
        .collect();
    let mut s = [0.0f64; 3];
    for p in &parts {
        for c in 0..3 {
            s[c] += p[c];
        }
    }
    s.map(|v| v / n as f64)
}

/// [`crate::util::sum_f64`] of a slice, for [`dispatch`].
struct PlaneSum<'a>(&'a [f32]);

impl pulp::WithSimd for PlaneSum<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
        crate::util::sum_f64(self.0)
    }
}

/// Grey-world white balance: the balanced copy of the planes and the illuminant (mean colour).
pub fn grey_world(rgb: [&[f32]; 3]) -> ([Vec<f32>; 3], [f64; 3]) {
    let e = grey_world_illuminant(rgb);
    (apply_gains(rgb, gains(e)), e)
}

/// The shades-of-grey illuminant, (mean(I_c^p))^(1/p), for p ≥ 1.
pub fn shades_of_grey_illuminant(rgb: [&[f32]; 3], p: f32) -> [f64; 3] {
    if p == 1.0 {
        return grey_world_illuminant(rgb);
    }
    rgb.map(|pl| {
        // Per-block sums added in order: the same at any thread count.
        let parts: Vec<f64> = pl
            .par_chunks(65_536)
            .map(|c| c.iter().map(|&v| (v.max(0.0) as f64).powf(p as f64)).sum::<f64>())
            .collect();
        let s: f64 = parts.iter().sum();
        (s / pl.len().max(1) as f64).powf(1.0 / p as f64)
    })
}

/// The white-patch illuminant: the `percentile` quantile of each channel (1 = the maximum).
pub fn white_patch_illuminant(rgb: [&[f32]; 3], percentile: f32) -> [f64; 3] {
    rgb.map(|pl| {
        if percentile >= 1.0 {
            pl.par_iter().copied().reduce(|| f32::NEG_INFINITY, f32::max) as f64
        } else {
            crate::util::quantiles(pl, &[percentile], 4096)[0] as f64
        }
    })
}

/// Applies gains to copies of the planes (one parallel pass over each plane, written straight
/// into the new planes: no zero-filled allocation first).
pub fn apply_gains(rgb: [&[f32]; 3], g: [f32; 3]) -> [Vec<f32>; 3] {
    let mut out: [Vec<f32>; 3] = Default::default();
    for (c, o) in out.iter_mut().enumerate() {
        let k = g[c];
        rgb[c]
            .par_iter()
            .with_min_len(1 << 15)
            .map(move |&v| v * k)
            .collect_into_vec(o);
    }
    out
}

/// Grey-world white balance of 8-bit planes (the form OpenCV users time on `uint8` images):
/// the illuminant e_c is the exact mean of each channel (integer sums), the gains are
/// [`gains`]`(e)` and each output is min(round(I_c · g_c), 255) (`f32` product, halves away
/// from zero), computed as min((I_c·m_c + 2¹⁵) >> 16, 255) with a 16-bit fixed-point gain m_c
/// checked to reproduce the 256-entry table of that definition exactly (vectorised integer
/// arithmetic), or, for the ~0.1 % of gains none reproduces, looked up two samples at a time in a
/// 2¹⁶-entry table built from the 256-entry one. One read pass over the planes for the means, one read and one write
/// pass for the output. Returns the balanced planes and the illuminant (mean colour,
/// in 8-bit units).
pub fn grey_world_u8(rgb: [&[u8]; 3]) -> ([Vec<u8>; 3], [f64; 3]) {
    let n = rgb[0].len();
    assert!(rgb.iter().all(|p| p.len() == n), "planes of one size");
    if n == 0 {
        return (Default::default(), [0.0; 3]);
    }
    let chunk = 1 << 16;
    // Blocks of 2¹⁶ samples: each sum is below 2¹⁶ · 255 < 2³² (exact in any order).
    let sums = (0..n.div_ceil(chunk))
        .into_par_iter()
        .map(|ci| {
            let r = ci * chunk..((ci + 1) * chunk).min(n);
            rgb.map(|p| dispatch(ByteSum(&p[r.clone()])) as u64)
        })
        .reduce(|| [0u64; 3], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]);
    let e = sums.map(|s| s as f64 / n as f64);
    let g = gains(e);
    let mut out = [(); 3].map(|_| cleared_plane::<u8>(n));
    for (c, o) in out.iter_mut().enumerate() {
        let lut: [u8; 256] = std::array::from_fn(|v| (v as f32 * g[c]).round().min(255.0) as u8);
        scale_bytes(rgb[c], o, &lut, fixed_point_gain(&lut, g[c]));
    }
    (out, e)
}

/// `dst[i] = lut[src[i]]`, in parallel blocks: by the fixed-point gain `m` where one reproduces
/// the table ([`fixed_point_gain`]: integer arithmetic the compiler vectorises, 16 samples a step
/// with AVX-512), else by look-ups of two samples at a time in the table of byte pairs.
fn scale_bytes(src: &[u8], dst: &mut [u8], lut: &[u8; 256], m: Option<u32>) {
    const BLOCK: usize = 1 << 16;
    let blocks = dst.par_chunks_mut(BLOCK).zip(src.par_chunks(BLOCK));
    match m {
        Some(m) => blocks.for_each(|(dst, src)| dispatch(ScaleBytes { src, dst, m })),
        None => {
            let pair = byte_pair_table(lut);
            blocks.for_each(|(dst, src)| {
                // Four samples a step: one 4-byte load, two pair look-ups, one store.
                let mut di = dst.chunks_exact_mut(4);
                let mut si = src.chunks_exact(4);
                for (d, s) in (&mut di).zip(&mut si) {
                    let v = u32::from_le_bytes([s[0], s[1], s[2], s[3]]);
                    let lo = pair[(v & 0xffff) as usize] as u32;
                    let hi = pair[(v >> 16) as usize] as u32;
                    d.copy_from_slice(&(lo | hi << 16).to_le_bytes());
                }
                for (d, &s) in di.into_remainder().iter_mut().zip(si.remainder()) {
                    *d = lut[s as usize];
                }
            });
        }
    }
}

/// A 16-bit fixed-point form m of the gain `g` with min((s·m + 2¹⁵) >> 16, 255) = `lut[s]` for
/// every byte s, if one of round(g·2¹⁶) and its four neighbours reproduces the table exactly;
/// checked on all 256 inputs, so the fixed-point path gives the table's bytes by construction.
/// None (use the table) for the rare gains where the f32 product s·g rounds to the other side
/// of a half (about 0.1 % of gains in [0.2, 6]), and for g outside [0, 255) or NaN.
fn fixed_point_gain(lut: &[u8; 256], g: f32) -> Option<u32> {
    if !(0.0..255.0).contains(&g) {
        return None;
    }
    let m0 = (f64::from(g) * 65536.0).round() as i64;
    [m0, m0 - 1, m0 + 1, m0 - 2, m0 + 2].into_iter().find_map(|m| {
        let m = u32::try_from(m)
            .ok()
            .filter(|&m| u64::from(m) * 255 + 32768 < 1 << 32)?;
        (0..256u32)
            .all(|s| ((s * m + 32768) >> 16).min(255) as u8 == lut[s as usize])
            .then_some(m)
    })
}

/// The output of every pair of bytes (a little-endian u16 in, u16 out) from the 256-entry table,
/// so the scalar look-up loop handles two samples a look-up.
fn byte_pair_table(lut: &[u8; 256]) -> Vec<u16> {
    let mut t = Vec::with_capacity(1 << 16);
    for &hi in lut {
        let h = (hi as u16) << 8;
        t.extend(lut.iter().map(|&v| v as u16 | h));
    }
    t
}

/// min((s·m + 2¹⁵) >> 16, 255) of every byte s ([`fixed_point_gain`]), for [`dispatch`]: a
/// straight-line integer loop the compiler vectorises.
struct ScaleBytes<'a> {
    src: &'a [u8],
    dst: &'a mut [u8],
    m: u32,
}

impl pulp::WithSimd for ScaleBytes<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let m = self.m;
        for (d, &s) in self.dst.iter_mut().zip(self.src) {
            *d = ((s as u32 * m + 32768) >> 16).min(255) as u8;
        }
    }
}

/// Σ of bytes (below 2³² for the block sizes used), for [`dispatch`].
struct ByteSum<'a>(&'a [u8]);

impl pulp::WithSimd for ByteSum<'_> {
    type Output = u32;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> u32 {
        self.0.iter().map(|&v| v as u32).sum()
    }
}

/// Applies gains in place (one parallel pass over each plane).
pub fn apply_gains_in_place(rgb: [&mut [f32]; 3], g: [f32; 3]) {
    for (c, pl) in rgb.into_iter().enumerate() {
        let k = g[c];
        pl.par_chunks_mut(65_536)
            .for_each(|ch| ch.iter_mut().for_each(|v| *v *= k));
    }
}

/// The chromaticity (components summing to 1) of an illuminant estimate.
pub fn chromaticity(e: [f64; 3]) -> [f32; 3] {
    let s = e[0] + e[1] + e[2];
    if s > 0.0 {
        e.map(|v| (v / s) as f32)
    } else {
        [1.0 / 3.0; 3]
    }
}

/// Grey-world white balance in place; returns the illuminant estimate (mean colour).
pub fn grey_world_in_place(rgb: [&mut [f32]; 3]) -> [f64; 3] {
    let e = grey_world_illuminant([&*rgb[0], &*rgb[1], &*rgb[2]]);
    apply_gains_in_place(rgb, gains(e));
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::natural_texture;

    #[test]
    fn grey_world_neutralises_a_cast() {
        let (w, h) = (64, 48);
        let j = natural_texture(w, h, 0.4, 2);
        let cast = [0.4f32, 0.9, 1.1];
        let img: Vec<Vec<f32>> = (0..3).map(|c| j[c].iter().map(|v| v * cast[c]).collect()).collect();
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        let e = grey_world_illuminant(rgb);
        let out = apply_gains(rgb, gains(e));
        let m = [0, 1, 2].map(|c| crate::util::mean(&out[c]));
        let grey = (m[0] + m[1] + m[2]) / 3.0;
        for c in 0..3 {
            assert!(((m[c] - grey) / grey).abs() < 1e-5, "{m:?}");
        }
        // The illuminant chromaticity is the cast's (the texture's means are equal).
        let ch = chromaticity(e);
        let cs: f32 = cast.iter().sum();
        for c in 0..3 {
            assert!((ch[c] - cast[c] / cs).abs() < 0.01, "{ch:?}");
        }
    }

    /// The 8-bit form: the illuminant is the exact mean, every output is min(round(I·g), 255)
    /// with the returned illuminant's gains, the cast is removed (channel means equal within
    /// the 0.5 of rounding), and it agrees with the f32 form on the same values within one
    /// level (the f32 means carry ~1e-6 relative rounding, which can move a half).
    #[test]
    fn grey_world_u8_neutralises_a_cast_and_matches_its_definition() {
        // An odd number of samples: the last one goes through the single-byte table.
        let (w, h) = (301, 201);
        let j = natural_texture(w, h, 0.4, 2);
        let cast = [0.35f32, 0.7, 0.9];
        let img: Vec<Vec<u8>> = (0..3)
            .map(|c| {
                j[c].iter()
                    .map(|v| (v * cast[c] * 255.0).round().min(255.0) as u8)
                    .collect()
            })
            .collect();
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        let (out, e) = grey_world_u8(rgb);
        let n = w * h;
        for c in 0..3 {
            let exact = img[c].iter().map(|&v| v as f64).sum::<f64>() / n as f64;
            assert_eq!(e[c], exact);
        }
        let g = gains(e);
        let mut clipped = 0;
        for c in 0..3 {
            for i in 0..n {
                let want = (img[c][i] as f32 * g[c]).round().min(255.0) as u8;
                assert_eq!(out[c][i], want, "channel {c} pixel {i}");
                clipped += (want == 255) as usize;
            }
        }
        assert!(clipped < n / 100, "{clipped} clipped samples");
        let m: Vec<f64> = out
            .iter()
            .map(|p| p.iter().map(|&v| v as f64).sum::<f64>() / n as f64)
            .collect();
        let grey = (m[0] + m[1] + m[2]) / 3.0;
        for c in 0..3 {
            assert!((m[c] - grey).abs() < 0.6, "{m:?}");
        }
        let f: Vec<Vec<f32>> = img.iter().map(|p| p.iter().map(|&v| v as f32).collect()).collect();
        let (fo, _) = grey_world([f[0].as_slice(), f[1].as_slice(), f[2].as_slice()]);
        for c in 0..3 {
            for i in 0..n {
                let d = (out[c][i] as f32 - fo[c][i].round().min(255.0)).abs();
                assert!(d <= 1.0, "channel {c} pixel {i}: {} vs {}", out[c][i], fo[c][i]);
            }
        }
    }

    /// The fixed-point gain, where one is found, gives min(round(s·g), 255) (the definition, in
    /// f32) for every byte s; it is found for nearly every gain; and both application paths
    /// (fixed point and the byte-pair table) give the definition on a plane of every byte value.
    #[test]
    fn u8_gains_by_fixed_point_and_by_table_match_the_definition() {
        let definition = |s: u32, g: f32| (s as f32 * g).round().min(255.0) as u8;
        let (mut found, mut missing) = (0, 0);
        let mut missing_gain = None;
        for k in 0..20_000 {
            let g = 0.05 + 20.0 * (k as f32 + 0.5) / 20_000.0;
            let lut: [u8; 256] = std::array::from_fn(|s| definition(s as u32, g));
            match fixed_point_gain(&lut, g) {
                Some(m) => {
                    found += 1;
                    for s in 0..256u32 {
                        assert_eq!(
                            ((s * m + 32768) >> 16).min(255) as u8,
                            definition(s, g),
                            "g = {g}, s = {s}"
                        );
                    }
                }
                None => {
                    missing += 1;
                    missing_gain.get_or_insert(g);
                }
            }
        }
        assert!(
            missing * 100 < found,
            "{missing} of {} gains without a fixed-point form",
            found + missing
        );
        assert!(fixed_point_gain(&[255; 256], f32::INFINITY).is_none());
        // Every byte value, an odd length (the table path's single-byte tail), several blocks.
        let src: Vec<u8> = (0..(3 << 16) + 7).map(|i| (i * 37 % 256) as u8).collect();
        for g in [0.37f32, 1.0, 2.6, missing_gain.unwrap_or(3.3)] {
            let lut: [u8; 256] = std::array::from_fn(|s| definition(s as u32, g));
            let want: Vec<u8> = src.iter().map(|&s| definition(s as u32, g)).collect();
            let mut by_table = vec![0; src.len()];
            scale_bytes(&src, &mut by_table, &lut, None);
            assert!(by_table == want, "table, g = {g}");
            if let Some(m) = fixed_point_gain(&lut, g) {
                let mut by_fixed = vec![0; src.len()];
                scale_bytes(&src, &mut by_fixed, &lut, Some(m));
                assert!(by_fixed == want, "fixed point, g = {g}");
            }
        }
    }

    #[test]
    fn shades_of_grey_spans_grey_world_and_max_rgb() {
        let d: Vec<f32> = (0..1000).map(|i| i as f32 / 999.0).collect();
        let rgb = [d.as_slice(), d.as_slice(), d.as_slice()];
        assert!((shades_of_grey_illuminant(rgb, 1.0)[0] - 0.5).abs() < 1e-6);
        let e6 = shades_of_grey_illuminant(rgb, 6.0)[0];
        let e_inf = white_patch_illuminant(rgb, 1.0)[0];
        assert!(e6 > 0.5 && e6 < e_inf && (e_inf - 1.0).abs() < 1e-9);
        // (∫ x^6)^(1/6) = 7^(-1/6).
        assert!((e6 - 7f64.powf(-1.0 / 6.0)).abs() < 2e-3, "{e6}");
    }

    /// Grey world (f32 out of place and in place, u8) gives the same bits on the baseline and
    /// the dispatched paths and at 1 and 3 threads, on planes of several blocks.
    #[test]
    fn grey_world_identical_on_every_path() {
        let (w, h) = (401, 333);
        let j = natural_texture(w, h, 0.4, 7);
        let rgb = [j[0].as_slice(), j[1].as_slice(), j[2].as_slice()];
        let runs = crate::util::on_every_path(|| {
            let (o, e) = grey_world(rgb);
            let mut p = [j[0].clone(), j[1].clone(), j[2].clone()];
            let [a, b, c] = &mut p;
            let e2 = grey_world_in_place([a, b, c]);
            (o, e, p, e2)
        });
        for r in &runs[1..] {
            assert!(*r == runs[0]);
        }
        assert!(runs[0].0 == runs[0].2 && runs[0].1 == runs[0].3);
        let b: Vec<Vec<u8>> = j
            .iter()
            .map(|p| p.iter().map(|&v| (v * 300.0).min(255.0) as u8).collect())
            .collect();
        let runs = crate::util::on_every_path(|| grey_world_u8([&b[0], &b[1], &b[2]]));
        for r in &runs[1..] {
            assert!(*r == runs[0]);
        }
    }
}
