//! Colour correction in Ruderman's lαβ space (G. Bianco, M. Muzzupappa, F. Bruno, R. Garcia,
//! L. Neumann, "A new color correction method for underwater imaging", ISPRS Archives XL-5/W5,
//! 2015).
//!
//! Steps (the paper's): RGB → LMS (the matrix of Reinhard et al., "Color transfer between
//! images", IEEE CG&A 2001) → log → lαβ (D. Ruderman, T. Cronin, C. Chiao, JOSA A 15, 1998:
//! l = (L+M+S)/√3, α = (L+M−2S)/√6, β = (L−M)/√2 on the logs); grey world in lαβ, moving the
//! mean of α and β to the white point (α = β = 0) while l is kept; a stretch of the luminance;
//! back to RGB.
//!
//! The stretch is ours (the paper does not fix it): the luminance e^(l/√3) — the geometric mean
//! of L, M, S — is stretched linearly so that its 1st and 99th percentiles (`low = 0.01`,
//! `high = 0.99`) map to 0 and 1, floored at 10⁻⁴; chroma (α, β) is untouched by it.
//!
//! # Why it is fast
//! Subtracting constants from α and β with l fixed is, undone through the logs, a diagonal
//! (von Kries) gain on L, M, S whose product is 1: k_c = exp(μ̄ − μ_c), μ_c the mean of ln c.
//! The luminance stretch is a per-pixel scale of L, M, S. So the output is
//! RGB' = M⁻¹ · diag(k) · M · RGB · s(pixel), computed in two passes: one for the log means and
//! the luminance histogram, one for the output. The log means take no logarithm per pixel
//! (mantissa products and exponent sums: one logarithm per lane per 2¹⁶ pixels, mean of ln c
//! within 7·10⁻⁸ of the exact one), and the output uses a division-free inverse cube root
//! (relative error < 10⁻⁶). This is the same function as the explicit conversion, not an
//! approximation of it; the percentiles are those of a histogram with bins at most 0.0052 wide
//! in ln Y. Both passes are straight-line loops run under [`crate::util::dispatch`] (AVX-512 or
//! AVX2 where the CPU has it, the same bits on every path); the first pass's per-chunk sums are
//! added in chunk order, so the result is the same at any thread count.

use rayon::prelude::*;

use crate::util::{cleared_plane, dispatch, fast_inv_cbrt};

/// RGB → LMS (Reinhard et al. 2001).
pub const RGB_TO_LMS: [[f32; 3]; 3] = [
    [0.3811, 0.5783, 0.0402],
    [0.1967, 0.7244, 0.0782],
    [0.0241, 0.1288, 0.8444],
];

/// Parameters; [`BiancoParams::default`] is the luminance stretch stated in the module doc.
#[derive(Clone, Copy, Debug)]
pub struct BiancoParams {
    /// Percentile of the luminance mapped to black.
    pub low: f32,
    /// Percentile of the luminance mapped to white.
    pub high: f32,
}

impl Default for BiancoParams {
    fn default() -> Self {
        Self { low: 0.01, high: 0.99 }
    }
}

/// The result: the corrected image and the estimates.
#[derive(Clone, Debug)]
pub struct BiancoResult {
    /// Corrected R, G, B.
    pub image: [Vec<f32>; 3],
    /// The illuminant estimate in RGB (the colour whose lαβ chroma was the mean α, β), as a
    /// chromaticity (components summing to 1).
    pub illuminant: [f32; 3],
    /// Mean α and β of the input (what grey world removed).
    pub mean_alpha_beta: [f32; 2],
}

fn invert3(m: [[f32; 3]; 3]) -> [[f32; 3]; 3] {
    let m = m.map(|r| r.map(|v| v as f64));
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let c = |a: usize, b: usize, cc: usize, d: usize| m[a][b] * m[cc][d] - m[a][d] * m[cc][b];
    let inv = [
        [c(1, 1, 2, 2), -c(0, 1, 2, 2), c(0, 1, 1, 2)],
        [-c(1, 0, 2, 2), c(0, 0, 2, 2), -c(0, 0, 1, 2)],
        [c(1, 0, 2, 1), -c(0, 0, 2, 1), c(0, 0, 1, 1)],
    ];
    inv.map(|r| r.map(|v| (v / det) as f32))
}

/// max(a, b) as `f32::max` for a `b` that is never NaN (a NaN `a` gives `b`), in one `maxps`.
#[inline(always)]
fn max_nn(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

#[inline(always)]
fn lms(m: &[[f32; 3]; 3], r: f32, g: f32, b: f32) -> [f32; 3] {
    [
        max_nn(m[0][0] * r + m[0][1] * g + m[0][2] * b, 1e-6),
        max_nn(m[1][0] * r + m[1][1] * g + m[1][2] * b, 1e-6),
        max_nn(m[2][0] * r + m[2][1] * g + m[2][2] * b, 1e-6),
    ]
}

/// lαβ of a linear RGB colour (natural logs; Ruderman's axes).
pub fn rgb_to_lab_ruderman(rgb: [f32; 3]) -> [f32; 3] {
    let [l, m, s] = lms(&RGB_TO_LMS, rgb[0], rgb[1], rgb[2]).map(|v| v.ln());
    [
        (l + m + s) / 3f32.sqrt(),
        (l + m - 2.0 * s) / 6f32.sqrt(),
        (l - m) / 2f32.sqrt(),
    ]
}

/// The luminance histogram is of the f32 bit pattern of L·M·S = Y³ (monotone in Y for
/// positive values): its top 15 bits (exponent and 6 mantissa bits), i.e. 64 bins per octave of
/// Y³ — bins 0.0026 to 0.0052 wide in ln Y — from Y³ = 2⁻⁶⁰ (Y ≈ 9·10⁻⁷; L, M, S are floored at
/// 10⁻⁶) to 2³⁵ (Y ≈ 3300); values outside go to the end bins.
const KEY_SHIFT: u32 = 17;
const KEY_BASE: u32 = (127 - 60) << 6;
const KEY_TOP: u32 = (127 + 35) << 6;
const HIST_BINS: usize = (KEY_TOP - KEY_BASE) as usize;

/// The histogram bin of Y³ (never NaN here: L, M, S are at least 10⁻⁶ or +∞), clamped in float
/// (one `maxps`, one `minps`) so the loop computing it vectorises.
#[inline(always)]
fn y3_bin(y3: f32) -> u32 {
    let lo = f32::from_bits(KEY_BASE << KEY_SHIFT);
    let hi = f32::from_bits((KEY_TOP << KEY_SHIFT) - 1);
    let c = max_nn(y3, lo);
    let c = if c < hi { c } else { hi };
    (c.to_bits() >> KEY_SHIFT) - KEY_BASE
}

/// The Y = (L·M·S)^(1/3) at the centre of histogram bin `bin`.
fn bin_y(bin: usize) -> f32 {
    let bits = ((bin as u32 + KEY_BASE) << KEY_SHIFT) | (1 << (KEY_SHIFT - 1));
    (f32::from_bits(bits) as f64).cbrt() as f32
}

/// Pixels per block of the log sums: 8 lanes × 32 mantissas, each product below 2³³.
const BLOCK: usize = 256;

/// Pixels per parallel task of the first pass (the sums are combined in task order, so the
/// result does not depend on the thread count).
const CHUNK: usize = 1 << 16;

/// Pixels per parallel task of the second pass.
const BLOCK_OUT: usize = 4096;

/// Σ ln L, Σ ln M, Σ ln S and the histogram of Y³ = L·M·S over pixels `s` (the first pass).
///
/// The log sums take no logarithm per pixel: with c = 2^e·μ (μ in [1, 2)), Σ ln c =
/// ln Π μ + (Σ e)·ln 2. The mantissas are multiplied in eight f32 lanes per channel, blocks of
/// 32 factors a lane (each product below 2³³); each block's product is multiplied into the
/// chunk's lane product, whose exponent is then moved to the exponent sum (exact), so one
/// logarithm per lane and chunk is left. That is one f32 rounding (2⁻²⁴ relative) per factor
/// and one per block, so the mean of ln c is within 7·10⁻⁸ of the exact one.
/// One pixel of the first pass into lane `l`: its mantissas multiplied into `prod`, its
/// exponents added to `ex`; returns Y³ = L·M·S.
#[inline(always)]
fn lane(m: &[[f32; 3]; 3], r: f32, g: f32, b: f32, l: usize, prod: &mut [[f32; 8]; 3], ex: &mut [[i32; 8]; 3]) -> f32 {
    let v = lms(m, r, g, b);
    for c in 0..3 {
        let bits = v[c].to_bits();
        ex[c][l] += (bits >> 23) as i32;
        prod[c][l] *= f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    }
    v[0] * v[1] * v[2]
}

/// The first pass over one chunk, for [`dispatch`].
struct Pass1<'a> {
    rgb: [&'a [f32]; 3],
    s: std::ops::Range<usize>,
}

impl pulp::WithSimd for Pass1<'_> {
    type Output = ([f64; 3], Vec<u32>);
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        log_sums_and_histogram(self.rgb, self.s)
    }
}

/// The second pass: the output, RGB' = T · RGB · s(Y).
#[derive(Clone, Copy)]
struct Pass2<'a> {
    rgb: [&'a [f32]; 3],
    /// M⁻¹ diag(k) M.
    t: [[f32; 3]; 3],
    ylo: f32,
    inv_range: f32,
}

/// One block of [`Pass2`], for [`dispatch`].
struct Pass2Block<'a, 'o> {
    p: Pass2<'a>,
    start: usize,
    out: [&'o mut [f32]; 3],
}

impl<'a> Pass2<'a> {
    fn block<'o>(self, start: usize, out: [&'o mut [f32]; 3]) -> Pass2Block<'a, 'o> {
        Pass2Block { p: self, start, out }
    }
}

impl pulp::WithSimd for Pass2Block<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let Pass2 { rgb, t, ylo, inv_range } = self.p;
        let m = RGB_TO_LMS;
        let [c0, c1, c2] = self.out;
        let len = c0.len();
        let (c1, c2) = (&mut c1[..len], &mut c2[..len]);
        let s = self.start..self.start + len;
        let (pr, pg, pb) = (&rgb[0][s.clone()], &rgb[1][s.clone()], &rgb[2][s]);
        // s = max((Y − Y_lo)/(Y_hi − Y_lo), 10⁻⁴) / Y, written with 1/Y (no division).
        for i in 0..len {
            let (r, g, b) = (pr[i], pg[i], pb[i]);
            let v = lms(&m, r, g, b);
            let ry = fast_inv_cbrt(v[0] * v[1] * v[2]);
            let s = max_nn((1.0 - ylo * ry) * inv_range, 1e-4 * ry);
            c0[i] = (t[0][0] * r + t[0][1] * g + t[0][2] * b) * s;
            c1[i] = (t[1][0] * r + t[1][1] * g + t[1][2] * b) * s;
            c2[i] = (t[2][0] * r + t[2][1] * g + t[2][2] * b) * s;
        }
    }
}

#[inline(always)]
fn log_sums_and_histogram(rgb: [&[f32]; 3], s: std::ops::Range<usize>) -> ([f64; 3], Vec<u32>) {
    let m = RGB_TO_LMS;
    let mut h = vec![0u32; HIST_BINS];
    let (pr, pg, pb) = (&rgb[0][s.clone()], &rgb[1][s.clone()], &rgb[2][s.clone()]);
    // The chunk's mantissa products (in [1, 2)) and exponent sums, per channel and lane.
    let mut pacc = [[1.0f32; 8]; 3];
    let mut eacc = [[0i32; 8]; 3];
    let mut y3 = [0.0f32; BLOCK];
    let mut bins = [0u32; BLOCK];
    for ((br, bg), bb) in pr.chunks(BLOCK).zip(pg.chunks(BLOCK)).zip(pb.chunks(BLOCK)) {
        let len = br.len();
        let mut prod = [[1.0f32; 8]; 3];
        let mut ex = [[0i32; 8]; 3];
        let full = len / 8 * 8;
        for (((r8, g8), b8), y8) in br[..full]
            .chunks_exact(8)
            .zip(bg[..full].chunks_exact(8))
            .zip(bb[..full].chunks_exact(8))
            .zip(y3[..full].chunks_exact_mut(8))
        {
            for l in 0..8 {
                y8[l] = lane(&m, r8[l], g8[l], b8[l], l, &mut prod, &mut ex);
            }
        }
        for i in full..len {
            y3[i] = lane(&m, br[i], bg[i], bb[i], 0, &mut prod, &mut ex);
        }
        // Fold the block into the chunk: the product (below 2³⁴) split into its exponent,
        // added to the exponent sum (exact), and its mantissa.
        for c in 0..3 {
            for l in 0..8 {
                let bits = (pacc[c][l] * prod[c][l]).to_bits();
                eacc[c][l] += ex[c][l] + (bits >> 23) as i32 - 127;
                pacc[c][l] = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
            }
        }
        for (k, &v) in bins[..len].iter_mut().zip(&y3[..len]) {
            *k = y3_bin(v);
        }
        for &k in &bins[..len] {
            h[k as usize] += 1;
        }
    }
    let sums = [0, 1, 2].map(|c| {
        let e: i64 = eacc[c].iter().map(|&v| v as i64).sum::<i64>() - 127 * s.len() as i64;
        let lp: f64 = pacc[c].iter().map(|&v| (v as f64).ln()).sum();
        lp + e as f64 * std::f64::consts::LN_2
    });
    (sums, h)
}

/// Bianco et al.'s correction of linear `rgb`.
pub fn bianco(rgb: [&[f32]; 3], p: &BiancoParams) -> BiancoResult {
    let n = rgb[0].len();
    let m = RGB_TO_LMS;
    // Pass 1: sums of ln L, ln M, ln S and the histogram of Y³ = L·M·S, per chunk, combined in
    // chunk order.
    let parts: Vec<([f64; 3], Vec<u32>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|ci| {
            dispatch(Pass1 {
                rgb,
                s: ci * CHUNK..((ci + 1) * CHUNK).min(n),
            })
        })
        .collect();
    let mut sums = [0.0f64; 3];
    let mut hist = vec![0u32; HIST_BINS];
    for (s, h) in &parts {
        for c in 0..3 {
            sums[c] += s[c];
        }
        for (x, y) in hist.iter_mut().zip(h) {
            *x += y;
        }
    }
    drop(parts);
    let mu = sums.map(|s| s / n.max(1) as f64);
    let mbar = (mu[0] + mu[1] + mu[2]) / 3.0;
    let k = mu.map(|v| (mbar - v).exp() as f32);
    // Percentiles of Y from the histogram (bin centres).
    let pct = |q: f32| -> f32 {
        let target = ((q.clamp(0.0, 1.0) as f64) * n as f64).round().max(1.0) as u64;
        let mut acc = 0u64;
        for (i, &c) in hist.iter().enumerate() {
            acc += c as u64;
            if acc >= target {
                return bin_y(i);
            }
        }
        bin_y(HIST_BINS - 1)
    };
    let (ylo, yhi) = (pct(p.low), pct(p.high));
    let inv_range = 1.0 / (yhi - ylo).max(1e-6);
    // The full linear map M⁻¹ diag(k) M.
    let minv = invert3(m);
    let mut t = [[0.0f32; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = (0..3).map(|c| minv[i][c] * k[c] * m[c][j]).sum();
        }
    }
    // Pass 2: the output.
    let mut out = [(); 3].map(|_| cleared_plane::<f32>(n));
    {
        let [o0, o1, o2] = &mut out;
        let op = Pass2 { rgb, t, ylo, inv_range };
        o0.par_chunks_mut(BLOCK_OUT)
            .zip(o1.par_chunks_mut(BLOCK_OUT))
            .zip(o2.par_chunks_mut(BLOCK_OUT))
            .enumerate()
            .for_each(|(bi, ((a, b), c))| dispatch(op.block(bi * BLOCK_OUT, [a, b, c])));
    }
    // The illuminant: the RGB whose LMS is the geometric-mean colour, as a chromaticity.
    let e_lms = mu.map(|v| v.exp() as f32);
    let e_rgb: Vec<f32> = (0..3).map(|i| (0..3).map(|c| minv[i][c] * e_lms[c]).sum()).collect();
    let es: f32 = e_rgb.iter().sum();
    BiancoResult {
        image: out,
        illuminant: [e_rgb[0] / es, e_rgb[1] / es, e_rgb[2] / es],
        mean_alpha_beta: [
            ((mu[0] + mu[1] - 2.0 * mu[2]) / 6f64.sqrt()) as f32,
            ((mu[0] - mu[1]) / 2f64.sqrt()) as f32,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::natural_texture;

    /// Mean α, β (exact logs) of planes.
    fn mean_ab(p: &[Vec<f32>]) -> (f64, f64) {
        let n = p[0].len();
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..n {
            let lab = rgb_to_lab_ruderman([p[0][i], p[1][i], p[2][i]]);
            a += lab[1] as f64;
            b += lab[2] as f64;
        }
        (a / n as f64, b / n as f64)
    }

    #[test]
    fn bianco_moves_mean_chroma_to_the_white_point() {
        let (w, h) = (96, 64);
        let j = natural_texture(w, h, 0.4, 9);
        // A blue-green underwater cast.
        let cast = [0.25f32, 0.8, 1.0];
        let img: Vec<Vec<f32>> = (0..3).map(|c| j[c].iter().map(|v| v * cast[c]).collect()).collect();
        let (a0, b0) = mean_ab(&img);
        assert!(a0.abs() > 0.1 || b0.abs() > 0.1, "the cast has chroma: {a0} {b0}");
        let out = bianco([&img[0], &img[1], &img[2]], &BiancoParams::default());
        let (a1, b1) = mean_ab(&out.image);
        assert!(a1.abs() < 1e-3 && b1.abs() < 1e-3, "mean α, β after: {a1} {b1}");
        assert!((out.mean_alpha_beta[0] as f64 - a0).abs() < 1e-3 && (out.mean_alpha_beta[1] as f64 - b0).abs() < 1e-3);
        // The illuminant estimate is bluish-green: red the smallest.
        assert!(
            out.illuminant[0] < out.illuminant[1] && out.illuminant[0] < out.illuminant[2],
            "{:?}",
            out.illuminant
        );
    }

    #[test]
    fn the_fast_form_equals_the_explicit_lab_round_trip() {
        let (w, h) = (40, 30);
        let j = natural_texture(w, h, 0.3, 4);
        let img: Vec<Vec<f32>> = (0..3)
            .map(|c| j[c].iter().map(|v| v * [0.5, 0.9, 1.0][c]).collect())
            .collect();
        let p = BiancoParams::default();
        let out = bianco([&img[0], &img[1], &img[2]], &p);
        // Explicit: lαβ, subtract the means of α, β, stretch, back.
        let n = w * h;
        let labs: Vec<[f32; 3]> = (0..n)
            .map(|i| rgb_to_lab_ruderman([img[0][i], img[1][i], img[2][i]]))
            .collect();
        let ma = labs.iter().map(|l| l[1] as f64).sum::<f64>() / n as f64;
        let mb = labs.iter().map(|l| l[2] as f64).sum::<f64>() / n as f64;
        let minv = invert3(RGB_TO_LMS);
        let mut max_rel = 0.0f32;
        for i in 0..n {
            let l = labs[i];
            let (a, b) = (l[1] - ma as f32, l[2] - mb as f32);
            let (s3, s6, s2) = (3f32.sqrt(), 6f32.sqrt(), 2f32.sqrt());
            let ll = l[0] / s3 + a / s6 + b / s2;
            let lm = l[0] / s3 + a / s6 - b / s2;
            let ls = l[0] / s3 - 2.0 * a / s6;
            let lmsv = [ll.exp(), lm.exp(), ls.exp()];
            let rgb: Vec<f32> = (0..3).map(|r| (0..3).map(|c| minv[r][c] * lmsv[c]).sum()).collect();
            // Compare chromaticities (the stretch scales all three equally).
            let so: f32 = (0..3).map(|c| out.image[c][i]).sum();
            let se: f32 = rgb.iter().sum();
            for c in 0..3 {
                let d = (out.image[c][i] / so - rgb[c] / se).abs();
                max_rel = max_rel.max(d);
            }
        }
        assert!(max_rel < 1e-4, "{max_rel}");
    }

    /// The same output, bit for bit, on the baseline and the dispatched (AVX-512 or AVX2) paths
    /// and at 1 and 3 threads, on an image of several chunks; and the mean α, β (from the first
    /// pass's log sums without logarithms) within 1e-6 of f64 logarithms of the same LMS.
    #[test]
    fn identical_on_every_path_and_log_means_exact() {
        let (w, h) = (397, 331);
        let j = natural_texture(w, h, 0.4, 3);
        let img: Vec<Vec<f32>> = (0..3)
            .map(|c| j[c].iter().map(|v| v * [0.3, 0.8, 1.0][c]).collect())
            .collect();
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        let runs = crate::util::on_every_path(|| bianco(rgb, &BiancoParams::default()));
        for r in &runs[1..] {
            assert!(r.image == runs[0].image && r.mean_alpha_beta == runs[0].mean_alpha_beta);
        }
        let n = w * h;
        let mut mu = [0.0f64; 3];
        for i in 0..n {
            let v = lms(&RGB_TO_LMS, rgb[0][i], rgb[1][i], rgb[2][i]);
            for c in 0..3 {
                mu[c] += (v[c] as f64).ln() / n as f64;
            }
        }
        let a = (mu[0] + mu[1] - 2.0 * mu[2]) / 6f64.sqrt();
        let b = (mu[0] - mu[1]) / 2f64.sqrt();
        let got = runs[0].mean_alpha_beta;
        assert!(
            (got[0] as f64 - a).abs() < 1e-6 && (got[1] as f64 - b).abs() < 1e-6,
            "{got:?} vs {a} {b}"
        );
    }
}
