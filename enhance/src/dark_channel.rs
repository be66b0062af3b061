//! Dark channel prior dehazing (K. He, J. Sun, X. Tang, "Single Image Haze Removal Using Dark
//! Channel Prior", CVPR 2009 and IEEE TPAMI 33(12), 2011), with the transmission refined by the
//! guided filter (He, Sun, Tang, "Guided Image Filtering", ECCV 2010 / TPAMI 2013) in place of
//! soft matting, as the guided-filter paper proposes.
//!
//! Model: I = J·t + A·(1 − t). Steps and defaults (the papers'):
//! - dark channel: min over a 15×15 patch (`patch = 15`) and over R, G, B, by the O(1)
//!   van Herk/Gil–Werman min filter ([`crate::min_filter`]);
//! - veiling (atmospheric) light A: among the 0.1% brightest dark-channel pixels (`top = 0.001`),
//!   the one of highest intensity R+G+B in I (found exactly from the maxima of 64-pixel blocks,
//!   which the dark channel's pass records as it writes each row: [`veiling_light_blocks`]);
//! - raw transmission t̃ = 1 − ω·dark(I/A), ω = 0.95 (`omega`);
//! - refinement: guided filter of t̃ guided by I with r = 20, ε = 10⁻³ (`gf_radius`, `gf_eps`):
//!   the values of He, Sun, Tang, "Guided Image Filtering", ECCV 2010, Fig. 10 ("the raw
//!   transmission map is refined by the guided filter (r = 20, ε = 10⁻³)", on a 600 × 400
//!   colour image; checked against the paper's text). The paper gives r in pixels for that
//!   image and does not scale it with image size, so neither do we (He et al.'s 15 × 15 dark
//!   channel patch is likewise fixed); pass a larger `gf_radius` for a proportionally larger
//!   window. Colour guide (`guide = color`, the 3×3 form of the paper's Eq. 14) or the
//!   luminance of I (`guide = gray`);
//! - the refinement uses the fast guided filter (K. He, J. Sun, "Fast Guided Filter",
//!   arXiv:1505.00996, 2015) with subsampling s = 4 (`gf_subsample`; the ratio of the
//!   authors' examples, whose code suggests s between r/4 and r): the coefficients are computed
//!   at 1/4 resolution with radius r/s = 5 and upsampled bilinearly
//!   ([`crate::guided_filter::FastCoefficients`]). Against the exact filter (`gf_subsample =
//!   1`) the refined t differs by at most 0.051 and 0.0018 RMS on the test scene (test
//!   `fast_guided_refinement_stays_close_to_the_exact_one`: bounds 0.08 and 0.003);
//! - recovery J = (I − A) / max(t, t0) + A with t0 = 0.1 (`t0`).
//!
//! The same machinery serves the underwater variants, which change only the channels of the
//! prior: [`crate::udcp`] (G, B) and [`crate::red_channel`] (1 − R, G, B); see [`Prior`].
//!
//! Passes over the full-resolution image in [`dehaze`]: the dark channel (the minimum filter's
//! vertical pass fed straight from R, G, B, its rows going through the horizontal pass into the
//! output, which records the block maxima as it writes each row), the dark channel of I/A
//! (forming t̃ = 1 − ω·dark as each row comes out, and taking the fast guided filter's samples
//! of I and t̃ from the rows it has just read or written, so the subsampling costs no pass over
//! memory), and one fused pass that upsamples ā, b̄, forms t and recovers J. No
//! full-resolution plane is allocated beyond the six returned, and [`dehaze_into`] writes into
//! a caller's planes, so a caller that dehazes image after image of one size allocates and
//! clears none of them. The minimum filters, the guided filter's box filters and coefficient
//! solves and the recovery are compiled for AVX-512 and AVX2 as well as the portable baseline
//! and chosen at run time. Every output is the same bit for bit whatever the thread count (test
//! `dehaze_is_identical_for_any_thread_count_and_into_reused_planes`) and, by construction
//! (exact minima, IEEE arithmetic without fused multiply-adds, sums in a fixed order), whatever
//! the instruction set.
//!
//! Works on the values it is given: linear RGB, where the formation model holds, or the encoded
//! values of an 8-bit image ([`crate::InputSpace`]). The transmission returned is the
//! refined one clamped to [0, 1]; the recovery uses max(t, t0).

use rayon::prelude::*;

use crate::guided_filter::{FastCoefficients, guided_filter_color_with, guided_filter_gray_with};
use crate::min_filter::{RowFill, min_filter_into};
use crate::util::{cleared_plane, luminance};

/// Which channels the prior takes its minimum over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prior {
    /// He et al.: min over R, G, B.
    Dark,
    /// Drews et al. (UDCP): min over G, B only (red is absorbed underwater, so it says nothing
    /// about haze).
    Underwater,
    /// Galdran et al. (red channel): min over 1 − R, G, B.
    Red,
}

/// The guide of the transmission refinement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Guide {
    /// The colour image (3×3 guided filter).
    Color,
    /// The luminance of the image.
    Gray,
}

/// Parameters of prior-based dehazing; [`DehazeParams::default`] holds He et al.'s values.
#[derive(Clone, Copy, Debug)]
pub struct DehazeParams {
    /// Patch side of the dark channel (odd).
    pub patch: usize,
    /// Fraction of haze kept away: t = 1 − ω·dark(I/A).
    pub omega: f32,
    /// Lower bound of t in the recovery.
    pub t0: f32,
    /// Fraction of the brightest dark-channel pixels A is chosen among.
    pub top: f32,
    /// Guided-filter radius; 0 skips the refinement.
    pub gf_radius: usize,
    /// Guided-filter regularisation ε.
    pub gf_eps: f32,
    /// Subsampling ratio s of the fast guided filter (He & Sun 2015); 1 = the exact filter.
    pub gf_subsample: usize,
    /// Guide of the refinement.
    pub guide: Guide,
}

impl Default for DehazeParams {
    fn default() -> Self {
        Self {
            patch: 15,
            omega: 0.95,
            t0: 0.1,
            top: 0.001,
            gf_radius: 20,
            gf_eps: 1e-3,
            gf_subsample: 4,
            guide: Guide::Color,
        }
    }
}

/// What prior-based dehazing estimates and returns.
#[derive(Clone, Debug)]
pub struct Dehazed {
    /// The recovered radiance J, R, G, B planes.
    pub image: [Vec<f32>; 3],
    /// The refined transmission t, in [0, 1].
    pub transmission: Vec<f32>,
    /// The raw transmission 1 − ω·dark(I/A), before refinement.
    pub raw_transmission: Vec<f32>,
    /// The veiling light A (R, G, B).
    pub veiling_light: [f32; 3],
    /// The prior's dark channel of I (the one A is chosen from).
    pub dark_channel: Vec<f32>,
}

/// The per-pixel value the prior minimises, for pixel i, with the channels scaled by `1/a`
/// (and, for the red prior, red replaced by 1 − R scaled by 1/(1 − A_R)).
#[inline(always)]
fn prior_value(prior: Prior, r: f32, g: f32, b: f32, inv: [f32; 3]) -> f32 {
    match prior {
        Prior::Dark => (r * inv[0]).min(g * inv[1]).min(b * inv[2]),
        Prior::Underwater => (g * inv[1]).min(b * inv[2]),
        Prior::Red => ((1.0 - r) * inv[0]).min(g * inv[1]).min(b * inv[2]),
    }
}

/// The prior's dark channel of `rgb` (`w` × `h`) over a `patch` × `patch` window.
pub fn dark_channel(rgb: [&[f32]; 3], w: usize, h: usize, patch: usize, prior: Prior) -> Vec<f32> {
    scaled_dark_channel(rgb, w, h, patch, prior, [1.0; 3])
}

fn scaled_dark_channel(rgb: [&[f32]; 3], w: usize, h: usize, patch: usize, prior: Prior, inv: [f32; 3]) -> Vec<f32> {
    let mut out = cleared_plane::<f32>(w * h);
    scaled_dark_channel_into(rgb, w, h, patch, prior, inv, &mut out, |_, _| ());
    out
}

/// The scaled dark channel into `out`; `post(y, row)` sees (and may
/// change) each finished row and its results per row are returned (see
/// [`min_filter_into`]).
#[allow(clippy::too_many_arguments)]
fn scaled_dark_channel_into<P, T>(
    rgb: [&[f32]; 3],
    w: usize,
    h: usize,
    patch: usize,
    prior: Prior,
    inv: [f32; 3],
    out: &mut [f32],
    post: P,
) -> Vec<T>
where
    P: Fn(usize, &mut [f32]) -> T + Sync,
    T: Send + Default + Clone,
{
    let r = patch / 2;
    min_filter_into(w, h, r, PriorRows { rgb, w, prior, inv }, out, post)
}

/// The per-pixel minimum the prior takes, channels scaled by `inv`, row by row.
struct PriorRows<'a> {
    rgb: [&'a [f32]; 3],
    w: usize,
    prior: Prior,
    inv: [f32; 3],
}

impl RowFill for PriorRows<'_> {
    #[inline(always)]
    fn fill_row(&self, y: usize, row: &mut [f32]) {
        let (rgb, w, prior, inv) = (self.rgb, self.w, self.prior, self.inv);
        let s = y * w..(y + 1) * w;
        let (pr, pg, pb) = (&rgb[0][s.clone()], &rgb[1][s.clone()], &rgb[2][s]);
        let row = &mut row[..w];
        // One loop per prior and no scaling when 1/A = 1, so each loop vectorises.
        match (prior, inv == [1.0; 3]) {
            (Prior::Dark, true) => {
                for x in 0..w {
                    row[x] = pr[x].min(pg[x]).min(pb[x]);
                }
            }
            (Prior::Underwater, true) => {
                for x in 0..w {
                    row[x] = pg[x].min(pb[x]);
                }
            }
            _ => {
                for x in 0..w {
                    row[x] = prior_value(prior, pr[x], pg[x], pb[x], inv);
                }
            }
        }
    }
}

/// Width of the blocks of a row whose maxima [`veiling_light_blocks`] takes.
pub const MAX_BLOCK: usize = 64;

/// The largest non-NaN value of a slice (−∞ if none).
#[inline]
fn slice_max(row: &[f32]) -> f32 {
    let mut m = [f32::NEG_INFINITY; 8];
    let mut it = row.chunks_exact(8);
    for c in &mut it {
        for l in 0..8 {
            // NaN fails the comparison, so it is never taken.
            m[l] = if c[l] > m[l] { c[l] } else { m[l] };
        }
    }
    let mut best = m
        .iter()
        .copied()
        .fold(f32::NEG_INFINITY, |a, b| if b > a { b } else { a });
    for &v in it.remainder() {
        if v > best {
            best = v;
        }
    }
    best
}

/// The maxima (NaN ignored, −∞ if none) of the blocks of [`MAX_BLOCK`] samples of one row,
/// the last block shorter if the row is.
pub fn row_block_maxima(row: &[f32]) -> Vec<f32> {
    row.chunks(MAX_BLOCK).map(slice_max).collect()
}

/// [`row_block_maxima`] of every row of a plane `w` wide, row after row.
pub fn block_maxima(plane: &[f32], w: usize) -> Vec<f32> {
    plane.chunks(w.max(1)).flat_map(row_block_maxima).collect()
}

/// He et al.'s veiling light (the same rule as [`veiling_light`], exactly) for a dark channel
/// `w` wide given with its [`block_maxima`] `bmax`.
///
/// If M is the `keep`-th largest block maximum, at least `keep` pixels are ≥ M (each of those
/// blocks has its maximum), so the `keep`-th largest pixel is ≥ M and the whole top set lies
/// among the pixels ≥ M, in blocks whose maximum is ≥ M: about `keep` blocks to scan instead of
/// the image, and only their pixels ≥ M to rank (by value, ties kept, as [`veiling_light`]).
pub fn veiling_light_blocks(rgb: [&[f32]; 3], dark: &[f32], w: usize, bmax: &[f32], top: f32) -> [f32; 3] {
    let n = dark.len();
    if n == 0 || w == 0 {
        return [0.0; 3];
    }
    let nbx = w.div_ceil(MAX_BLOCK);
    assert!(
        n.is_multiple_of(w) && bmax.len() == n / w * nbx,
        "block maxima of a {w}-wide plane"
    );
    let keep = ((n as f64 * top as f64).ceil() as usize).clamp(1, n);
    let key = |v: f32| if v.is_nan() { f32::NEG_INFINITY } else { v };
    // Selections on integer keys of the IEEE total order (what `total_cmp` compares).
    let theta = if keep <= bmax.len() {
        let mut m: Vec<u32> = bmax.iter().map(|&v| order_key(key(v))).collect();
        order_value(*m.select_nth_unstable_by(keep - 1, |a, b| b.cmp(a)).1)
    } else {
        f32::NEG_INFINITY
    };
    // Candidates as one u64 each: the complement of the value's key (so larger values come
    // first), then the index (lower first among equal values).
    assert!(n <= u32::MAX as usize, "pixel indices fit 32 bits");
    let mut cand: Vec<u64> = Vec::new();
    for (bi, &bm) in bmax.iter().enumerate() {
        if !(key(bm) >= theta) {
            continue;
        }
        let (y, bx) = (bi / nbx, bi % nbx);
        let x0 = y * w + bx * MAX_BLOCK;
        let x1 = (x0 + MAX_BLOCK).min((y + 1) * w);
        for (i, &v) in dark[x0..x1].iter().enumerate() {
            if v >= theta {
                cand.push(((!order_key(v) as u64) << 32) | (x0 + i) as u64);
            }
        }
    }
    let m = keep.min(cand.len());
    let mut best = (f32::NEG_INFINITY, usize::MAX);
    if m > 0 {
        // The m largest values and every pixel tied with the m-th (equal upper halves).
        let last = *cand.select_nth_unstable(m - 1).1 >> 32;
        for &c in cand.iter().filter(|&&c| c >> 32 <= last) {
            let i = (c & 0xffff_ffff) as usize;
            let v = rgb[0][i] + rgb[1][i] + rgb[2][i];
            if v > best.0 || (v == best.0 && i < best.1) {
                best = (v, i);
            }
        }
    }
    let i = if best.1 == usize::MAX { 0 } else { best.1 };
    [rgb[0][i], rgb[1][i], rgb[2][i]]
}

/// Monotone map of an f32 to a u32 (the IEEE total order: negative values below positive).
#[inline(always)]
fn order_key(v: f32) -> u32 {
    let b = v.to_bits();
    if b >> 31 == 1 { !b } else { b | 0x8000_0000 }
}

/// The inverse of [`order_key`].
#[inline(always)]
fn order_value(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & 0x7fff_ffff } else { !k })
}

/// He et al.'s veiling light: among the `top` fraction of pixels with the highest `dark`, the
/// colour of the one with the highest intensity R+G+B (the same rule for every prior). Pixels
/// tied with the smallest value of that set belong to it too: the dark channel's minimum filter
/// makes plateaus, and cutting one by pixel index made A depend on the raster order (on a
/// synthetic haze, a 3.3 dB loss against the same rule with NumPy's order).
///
/// Exact: a histogram of the top 16 bits of each value's order key finds the bin holding the
/// boundary of the top set; every pixel above that bin is in the set, and the largest of the
/// boundary bin's pixels with their ties complete it. Ties in R+G+B go to the lower index. NaN
/// dark values are never chosen.
pub fn veiling_light(rgb: [&[f32]; 3], dark: &[f32], top: f32) -> [f32; 3] {
    let n = dark.len();
    if n == 0 {
        return [0.0; 3];
    }
    let keep = ((n as f64 * top as f64).ceil() as usize).clamp(1, n);
    let chunk = n.div_ceil(rayon::current_num_threads().max(1)).max(1);
    const BINS: usize = 1 << 16;
    let hist = dark
        .par_chunks(chunk)
        .map(|c| {
            let mut h = vec![0u32; BINS];
            for &v in c {
                if !v.is_nan() {
                    h[(order_key(v) >> 16) as usize] += 1;
                }
            }
            h
        })
        .reduce(
            || vec![0u32; BINS],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        );
    // The boundary bin tb: fewer than `keep` pixels above it, at least `keep` from it up.
    let (mut above, mut tb) = (0usize, 0usize);
    for bin in (0..BINS).rev() {
        let c = hist[bin] as usize;
        if above + c >= keep {
            tb = bin;
            break;
        }
        above += c;
    }
    let intensity = |i: usize| rgb[0][i] + rgb[1][i] + rgb[2][i];
    let better = |a: (f32, usize), b: (f32, usize)| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a };
    let none = (f32::NEG_INFINITY, usize::MAX);
    let (best_above, mut boundary) = dark
        .par_chunks(chunk)
        .enumerate()
        .map(|(ci, c)| {
            let mut best = none;
            let mut bnd: Vec<(f32, usize)> = Vec::new();
            for (j, &v) in c.iter().enumerate() {
                if v.is_nan() {
                    continue;
                }
                let bin = (order_key(v) >> 16) as usize;
                if bin > tb {
                    let i = ci * chunk + j;
                    best = better(best, (intensity(i), i));
                } else if bin == tb {
                    bnd.push((v, ci * chunk + j));
                }
            }
            (best, bnd)
        })
        .reduce(
            || (none, Vec::new()),
            |mut a, mut b| {
                a.0 = better(a.0, b.0);
                a.1.append(&mut b.1);
                a
            },
        );
    let m = keep.saturating_sub(above).min(boundary.len());
    let mut best = best_above;
    if m > 0 {
        // The m largest of the boundary bin and every pixel tied with the m-th.
        let theta = *boundary.select_nth_unstable_by(m - 1, |a, b| b.0.total_cmp(&a.0)).1;
        for &(v, i) in &boundary {
            if v.total_cmp(&theta.0).is_ge() {
                best = better(best, (intensity(i), i));
            }
        }
    }
    let i = if best.1 == usize::MAX { 0 } else { best.1 };
    [rgb[0][i], rgb[1][i], rgb[2][i]]
}

/// He et al.'s rule by sorting, for tests.
pub fn veiling_light_naive(rgb: [&[f32]; 3], dark: &[f32], top: f32) -> [f32; 3] {
    let n = dark.len();
    let keep = ((n as f64 * top as f64).ceil() as usize).clamp(1, n);
    let mut idx: Vec<usize> = (0..n).filter(|&i| !dark[i].is_nan()).collect();
    idx.sort_by(|&a, &b| dark[b].total_cmp(&dark[a]).then(a.cmp(&b)));
    let mut best = (f32::NEG_INFINITY, usize::MAX);
    // The top set, with every pixel tied with its smallest member.
    let theta = idx.get(keep.min(idx.len()).wrapping_sub(1)).map(|&i| dark[i]);
    for &i in idx
        .iter()
        .take_while(|&&i| theta.is_some_and(|t| dark[i].total_cmp(&t).is_ge()))
    {
        let v = rgb[0][i] + rgb[1][i] + rgb[2][i];
        if v > best.0 || (v == best.0 && i < best.1) {
            best = (v, i);
        }
    }
    let i = if best.1 == usize::MAX { 0 } else { best.1 };
    [rgb[0][i], rgb[1][i], rgb[2][i]]
}

/// Prior-based dehazing of `rgb` (`w` × `h`, linear): the dark channel, A, t, the guided-filter
/// refinement and the recovery. If `veiling` is given it is used instead of estimating A.
/// Allocates the returned planes; [`dehaze_into`] reuses a caller's.
pub fn dehaze(
    rgb: [&[f32]; 3],
    w: usize,
    h: usize,
    prior: Prior,
    p: &DehazeParams,
    veiling: Option<[f32; 3]>,
) -> Dehazed {
    let mut out = Dehazed {
        image: [Vec::new(), Vec::new(), Vec::new()],
        transmission: Vec::new(),
        raw_transmission: Vec::new(),
        veiling_light: [0.0; 3],
        dark_channel: Vec::new(),
    };
    dehaze_into(rgb, w, h, prior, p, veiling, &mut out);
    out
}

/// [`dehaze`] into the planes of `out`, which are resized to `w·h` samples if they are not that
/// long already and then overwritten: a caller that dehazes frame after frame (or image after
/// image of one size) pays for no allocation and no clearing of the six output planes. The
/// result is the same as [`dehaze`]'s, bit for bit.
pub fn dehaze_into(
    rgb: [&[f32]; 3],
    w: usize,
    h: usize,
    prior: Prior,
    p: &DehazeParams,
    veiling: Option<[f32; 3]>,
    out: &mut Dehazed,
) {
    let n = w * h;
    // Planes of another size are replaced by new ones cleared on every thread
    // ([`cleared_plane`]): a serial clear of six 8 MB planes leaves the other core idle.
    let fit = |v: &mut Vec<f32>| {
        if v.len() != n {
            *v = cleared_plane(n);
        }
    };
    let Dehazed {
        image,
        transmission,
        raw_transmission: raw,
        veiling_light,
        dark_channel: dark,
    } = out;
    for v in image.iter_mut().chain([&mut *transmission, &mut *raw, &mut *dark]) {
        fit(v);
    }
    let maxima = scaled_dark_channel_into(rgb, w, h, p.patch, prior, [1.0; 3], dark, |_, row| {
        row_block_maxima(row)
    });
    let a = veiling.unwrap_or_else(|| veiling_light_blocks(rgb, dark, w, &maxima.concat(), p.top));
    *veiling_light = a;
    let safe = |v: f32| v.max(1e-6);
    let inv = match prior {
        Prior::Red => [1.0 / safe(1.0 - a[0]), 1.0 / safe(a[1]), 1.0 / safe(a[2])],
        _ => [1.0 / safe(a[0]), 1.0 / safe(a[1]), 1.0 / safe(a[2])],
    };
    let omega = p.omega;
    let t0 = p.t0;
    let s = p.gf_subsample.max(1);
    let fast = p.gf_radius > 0 && s > 1;
    // The fast guided filter's samples (rows j·s + ⌊s/2⌋, clamped) of I and t̃ are taken as the
    // raw transmission's pass writes each row, while the row of I (read by the minimum
    // filter a few rows before) is still in cache.
    let (wl, hl) = FastCoefficients::low_size(w, h, s);
    let sample_rows: Vec<usize> = if fast {
        (0..hl)
            .map(|j| FastCoefficients::sample_position(0, j, w, h, s).1)
            .collect()
    } else {
        Vec::new()
    };
    let mut is_sample = vec![false; if fast { h } else { 0 }];
    for &y in &sample_rows {
        is_sample[y] = true;
    }
    // t̃ = 1 − ω·dark(I/A), formed as each row of the minimum comes out.
    let samples = scaled_dark_channel_into(rgb, w, h, p.patch, prior, inv, raw, |y, row| {
        for d in row.iter_mut() {
            *d = 1.0 - omega * *d;
        }
        if fast && is_sample[y] {
            // R, G, B, t̃ of the row, subsampled.
            let mut v = vec![0.0f32; 4 * wl];
            for (c, o) in v.chunks_exact_mut(wl).enumerate() {
                let src = if c < 3 { &rgb[c][y * w..(y + 1) * w] } else { &*row };
                FastCoefficients::subsample_row(src, o, s);
            }
            v
        } else {
            Vec::new()
        }
    });
    let [o0, o1, o2] = image;
    if fast {
        // Fast guided filter: coefficients at 1/s resolution, the upsampling fused with the
        // recovery.
        // Low-resolution row j of R, G, B and t̃: the samples of full-resolution row
        // sample_rows[j].
        let low = |j: usize| {
            let v = &samples[sample_rows[j]];
            let c = |k: usize| &v[k * wl..(k + 1) * wl];
            [c(0), c(1), c(2), c(3)]
        };
        let co = match p.guide {
            Guide::Color => FastCoefficients::color_with(w, h, s, p.gf_radius, p.gf_eps, |j, g, pr| {
                let [r, gg, b, t] = low(j);
                g[0].copy_from_slice(r);
                g[1].copy_from_slice(gg);
                g[2].copy_from_slice(b);
                pr.copy_from_slice(t);
            }),
            Guide::Gray => FastCoefficients::gray_with(w, h, s, p.gf_radius, p.gf_eps, |j, g, pr| {
                // The luminance of the sampled pixel, as the exact filter's guide has it.
                let [r, gg, b, t] = low(j);
                for (o, ((&r, &gg), &b)) in g.iter_mut().zip(r.iter().zip(gg).zip(b)) {
                    *o = luminance(r, gg, b);
                }
                pr.copy_from_slice(t);
            }),
        };
        let chunk = RECOVERY_ROWS * w;
        o0.par_chunks_mut(chunk)
            .zip(o1.par_chunks_mut(chunk))
            .zip(o2.par_chunks_mut(chunk))
            .zip(transmission.par_chunks_mut(chunk))
            .enumerate()
            .for_each_init(
                || co.scratch(),
                |(rows, tmp), (ci, (((c0, c1), c2), tr))| {
                    crate::util::dispatch(Recovery {
                        rgb,
                        w,
                        y0: ci * RECOVERY_ROWS,
                        a,
                        t0,
                        refine: Some(Refinement {
                            co: &co,
                            guide: p.guide,
                            rows,
                            tmp,
                        }),
                        image: [c0, c1, c2],
                        transmission: tr,
                    })
                },
            );
    } else {
        if p.gf_radius == 0 {
            transmission.copy_from_slice(raw);
        } else {
            let raw = &*raw;
            *transmission = match p.guide {
                Guide::Gray => guided_filter_gray_with(w, h, p.gf_radius, p.gf_eps, |y, g, pr| {
                    let s = y * w..(y + 1) * w;
                    for (x, i) in s.clone().enumerate() {
                        g[x] = luminance(rgb[0][i], rgb[1][i], rgb[2][i]);
                    }
                    pr.copy_from_slice(&raw[s]);
                }),
                Guide::Color => guided_filter_color_with(w, h, p.gf_radius, p.gf_eps, |y, g, pr| {
                    let s = y * w..(y + 1) * w;
                    for c in 0..3 {
                        g[c].copy_from_slice(&rgb[c][s.clone()]);
                    }
                    pr.copy_from_slice(&raw[s]);
                }),
            };
        }
        let chunk = RECOVERY_ROWS * w;
        o0.par_chunks_mut(chunk)
            .zip(o1.par_chunks_mut(chunk))
            .zip(o2.par_chunks_mut(chunk))
            .zip(transmission.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(ci, (((c0, c1), c2), tr))| {
                crate::util::dispatch(Recovery {
                    rgb,
                    w,
                    y0: ci * RECOVERY_ROWS,
                    a,
                    t0,
                    refine: None,
                    image: [c0, c1, c2],
                    transmission: tr,
                })
            });
    }
}

/// Rows per task of the recovery pass.
const RECOVERY_ROWS: usize = 8;

/// The last pass over a band of rows from `y0`: the refined transmission (from the fast guided
/// filter's coefficients, upsampled, if `refine` is given; else `transmission` holds it
/// already), the recovery J = (I − A)/max(t, t0) + A, and t clamped to [0, 1]. A task that
/// [`pulp::Arch::dispatch`] compiles once per instruction set; the operations are IEEE ones
/// without contraction, so every instruction set gives the same result.
struct Recovery<'a> {
    rgb: [&'a [f32]; 3],
    w: usize,
    y0: usize,
    a: [f32; 3],
    t0: f32,
    refine: Option<Refinement<'a>>,
    image: [&'a mut [f32]; 3],
    transmission: &'a mut [f32],
}

/// The fast guided filter's coefficients and guide for [`Recovery`], with scratch rows for
/// their upsampling ([`FastCoefficients::scratch`], reused from task to task).
struct Refinement<'a> {
    co: &'a FastCoefficients,
    guide: Guide,
    rows: &'a mut [Vec<f32>],
    tmp: &'a mut [Vec<f32>],
}

impl pulp::WithSimd for Recovery<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Recovery {
            rgb,
            w,
            y0,
            a,
            t0,
            refine,
            image: [c0, c1, c2],
            transmission,
        } = self;
        let mut refine = refine;
        for (j, (((o0, o1), o2), tr)) in c0
            .chunks_exact_mut(w)
            .zip(c1.chunks_exact_mut(w))
            .zip(c2.chunks_exact_mut(w))
            .zip(transmission.chunks_exact_mut(w))
            .enumerate()
        {
            let y = y0 + j;
            let sl = y * w..(y + 1) * w;
            let (ir, ig, ib) = (&rgb[0][sl.clone()], &rgb[1][sl.clone()], &rgb[2][sl]);
            if let Some(Refinement { co, guide, rows, tmp }) = refine.as_mut() {
                co.upsample_row(y, rows, tmp);
                match guide {
                    Guide::Color => {
                        let (a0, a1, a2, b) = (&rows[0][..w], &rows[1][..w], &rows[2][..w], &rows[3][..w]);
                        for x in 0..w {
                            tr[x] = a0[x] * ir[x] + a1[x] * ig[x] + a2[x] * ib[x] + b[x];
                        }
                    }
                    Guide::Gray => {
                        let (a0, b) = (&rows[0][..w], &rows[1][..w]);
                        for x in 0..w {
                            tr[x] = a0[x] * luminance(ir[x], ig[x], ib[x]) + b[x];
                        }
                    }
                }
            }
            let (o0, o1, o2) = (&mut o0[..w], &mut o1[..w], &mut o2[..w]);
            for x in 0..w {
                let t = tr[x];
                let inv_t = 1.0 / t.max(t0);
                o0[x] = (ir[x] - a[0]) * inv_t + a[0];
                o1[x] = (ig[x] - a[1]) * inv_t + a[1];
                o2[x] = (ib[x] - a[2]) * inv_t + a[2];
                tr[x] = t.clamp(0.0, 1.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::min_filter::min_filter_naive;
    use crate::synth::{hazy, natural_texture, psnr, smooth_field};

    /// A hazy image of the fixture texture (seed `seed`) under a smooth transmission in [0.3, 0.9]
    /// of cells `cell` pixels wide (seed `seed + 1`), and its veiling light.
    fn hazy_fixture(w: usize, h: usize, cell: f32, seed: u64) -> ([Vec<f32>; 3], [f32; 3]) {
        let a = [0.80f32, 0.85, 0.90];
        let j = natural_texture(w, h, 0.35, seed);
        (hazy(&j, &smooth_field(w, h, cell, 0.3, 0.9, seed + 1), a), a)
    }

    #[test]
    fn dark_channel_is_the_min_over_channels_and_patch() {
        let (w, h) = (30, 20);
        let [r, g, b] = natural_texture(w, h, 0.4, 1);
        let minc: Vec<f32> = (0..w * h).map(|i| r[i].min(g[i]).min(b[i])).collect();
        assert_eq!(
            dark_channel([&r, &g, &b], w, h, 15, Prior::Dark),
            min_filter_naive(&minc, w, h, 7)
        );
        let mingb: Vec<f32> = (0..w * h).map(|i| g[i].min(b[i])).collect();
        assert_eq!(
            dark_channel([&r, &g, &b], w, h, 5, Prior::Underwater),
            min_filter_naive(&mingb, w, h, 2)
        );
    }

    /// I = J·t + A·(1 − t) from a texture with dark pixels and a smooth t ∈ [0.3, 0.9]: A within
    /// 2%, t RMSE < 0.03 (observed 0.015) against 1 − ω(1 − t) (ω = 0.95 keeps 5% of the haze
    /// by design), J PSNR > 25 dB (observed 27.4 dB; the 5% haze kept and the 2%-albedo "dark"
    /// pixels, which are not quite 0, bound it).
    #[test]
    fn dcp_inverts_the_haze_model_on_synthetic_images() {
        let (w, h) = (320, 240);
        let j = natural_texture(w, h, 0.35, 5);
        let t = smooth_field(w, h, 120.0, 0.3, 0.9, 6);
        let a = [0.80f32, 0.85, 0.90];
        // A sky-like region of t ≈ 0 would make A observable directly; instead, as in real scenes,
        // the haziest pixels have t = 0.3, so A is only seen through haze. Put a small fully
        // hazy patch (t = 0) so "the brightest dark-channel pixel" is A itself.
        let mut t = t;
        for y in 0..12 {
            for x in 0..12 {
                t[y * w + x] = 0.0;
            }
        }
        let img = hazy(&j, &t, a);
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        for (guide, gf_subsample) in [(Guide::Color, 4), (Guide::Gray, 4), (Guide::Color, 1), (Guide::Gray, 1)] {
            let p = DehazeParams {
                guide,
                gf_subsample,
                ..Default::default()
            };
            let out = dehaze(rgb, w, h, Prior::Dark, &p, None);
            for c in 0..3 {
                let rel = (out.veiling_light[c] - a[c]).abs() / a[c];
                assert!(rel < 0.02, "A[{c}] = {} vs {}", out.veiling_light[c], a[c]);
            }
            // t: ω = 0.95 keeps 5% of the haze on purpose, so compare with 1 − ω(1 − t), where
            // the prior holds (away from the t = 0 corner).
            let mut se = 0.0f64;
            let mut n = 0;
            for y in 0..h {
                for x in 0..w {
                    if x < 30 && y < 30 {
                        continue;
                    }
                    let i = y * w + x;
                    let expect = 1.0 - 0.95 * (1.0 - t[i]);
                    se += ((out.transmission[i] - expect) as f64).powi(2);
                    n += 1;
                }
            }
            let rmse = (se / n as f64).sqrt();
            assert!(rmse < 0.03, "{guide:?} s={gf_subsample}: t RMSE {rmse}");
            let jr: Vec<&[f32]> = j.iter().map(|v| v.as_slice()).collect();
            let or: Vec<&[f32]> = out.image.iter().map(|v| v.as_slice()).collect();
            // Score J where t ≥ 0.3 (the whole image but the opaque corner).
            let mask = |v: &[f32]| -> Vec<f32> {
                (0..w * h)
                    .filter(|&i| !((i % w) < 30 && (i / w) < 30))
                    .map(|i| v[i])
                    .collect()
            };
            let jm: Vec<Vec<f32>> = jr.iter().map(|v| mask(v)).collect();
            let om: Vec<Vec<f32>> = or.iter().map(|v| mask(v)).collect();
            let q = psnr(
                &jm.iter().map(|v| v.as_slice()).collect::<Vec<_>>(),
                &om.iter().map(|v| v.as_slice()).collect::<Vec<_>>(),
                1.0,
            );
            assert!(q > 25.0, "{guide:?} s={gf_subsample}: J PSNR {q:.2} dB");
            eprintln!(
                "{guide:?} s={gf_subsample}: A {:?}, t RMSE {rmse:.4}, J PSNR {q:.2} dB",
                out.veiling_light
            );
        }
    }

    /// The integer keys order floats as `total_cmp` does and invert exactly.
    #[test]
    fn order_keys_follow_the_total_order_and_invert() {
        let vals = [
            f32::NEG_INFINITY,
            -1.5,
            -1e-30,
            -0.0,
            0.0,
            1e-30,
            0.25,
            1.0,
            f32::INFINITY,
        ];
        for (i, &a) in vals.iter().enumerate() {
            assert_eq!(order_value(order_key(a)).to_bits(), a.to_bits());
            for &b in &vals[i + 1..] {
                assert!(order_key(a) < order_key(b), "{a} {b}");
            }
        }
    }

    #[test]
    fn veiling_light_is_he_et_al_rule_exactly() {
        let mut rng = crate::synth::Rng::new(21);
        for &(n, top) in &[(1usize, 0.001f32), (10, 0.5), (5000, 0.001), (20_000, 0.01), (777, 1.0)] {
            let rgb: Vec<Vec<f32>> = (0..3).map(|_| (0..n).map(|_| rng.f32()).collect()).collect();
            // Quantised dark values, so the boundary bin holds ties.
            let dark: Vec<f32> = (0..n).map(|_| (rng.f32() * 50.0).floor() / 50.0).collect();
            let planes = [rgb[0].as_slice(), rgb[1].as_slice(), rgb[2].as_slice()];
            assert_eq!(
                veiling_light(planes, &dark, top),
                veiling_light_naive(planes, &dark, top),
                "n={n} top={top}"
            );
        }
    }

    /// A plateau of the dark channel wider than the top set: every pixel of it is a candidate,
    /// so A is the brightest of them, not the brightest of the first few by pixel index.
    #[test]
    fn veiling_light_takes_every_pixel_tied_at_the_top() {
        let (w, h) = (100usize, 10usize);
        let n = w * h;
        let mut dark = vec![0.1f32; n];
        let mut rgb = vec![vec![0.5f32; n]; 3];
        for i in 0..40 {
            dark[500 + i] = 0.8; // a plateau of 40 pixels; the top 0.1 % keeps 1
        }
        for c in &mut rgb {
            c[530] = 0.9;
        }
        let planes = [rgb[0].as_slice(), rgb[1].as_slice(), rgb[2].as_slice()];
        let bmax = block_maxima(&dark, w);
        for a in [
            veiling_light(planes, &dark, 0.001),
            veiling_light_naive(planes, &dark, 0.001),
            veiling_light_blocks(planes, &dark, w, &bmax, 0.001),
        ] {
            assert_eq!(a, [0.9; 3]);
        }
    }

    /// The block-maxima form equals He et al.'s rule by sorting: random and quantised (ties)
    /// dark channels, rows narrower and wider than a block, a real dark channel, a flat one,
    /// NaNs, signed zeros, all NaN.
    #[test]
    fn veiling_light_by_blocks_is_he_et_al_rule_exactly() {
        let mut rng = crate::synth::Rng::new(22);
        let maxima = |d: &[f32], w: usize| block_maxima(d, w);
        for &(w, h, top, levels) in &[
            (1usize, 1usize, 0.001f32, 0.0f32),
            (7, 3, 0.5, 4.0),
            (64, 48, 0.001, 0.0),
            (64, 48, 0.01, 50.0),
            (33, 200, 0.001, 3.0),
            (50, 40, 1.0, 10.0),
            (40, 40, 0.001, 1.0),
            (130, 40, 0.001, 2.0),
            (200, 30, 0.05, 0.0),
            (3, 500, 0.9, 20.0),
        ] {
            let n = w * h;
            let rgb: Vec<Vec<f32>> = (0..3).map(|_| (0..n).map(|_| rng.f32()).collect()).collect();
            let planes = [rgb[0].as_slice(), rgb[1].as_slice(), rgb[2].as_slice()];
            let mut dark: Vec<f32> = (0..n)
                .map(|_| {
                    let v = rng.f32();
                    if levels > 0.0 { (v * levels).floor() / levels } else { v }
                })
                .collect();
            if n > 10 {
                dark[3] = f32::NAN;
                dark[n - 2] = f32::NAN;
                dark[5] = -0.0;
                dark[6] = 0.0;
            }
            assert_eq!(
                veiling_light_blocks(planes, &dark, w, &maxima(&dark, w), top),
                veiling_light_naive(planes, &dark, top),
                "{w}x{h} top={top} levels={levels}"
            );
        }
        let (w, h) = (96, 64);
        let [r, g, b] = natural_texture(w, h, 0.4, 3);
        let rgb = [r.as_slice(), g.as_slice(), b.as_slice()];
        let dark = dark_channel(rgb, w, h, 15, Prior::Dark);
        for top in [0.001f32, 0.01, 0.1] {
            assert_eq!(
                veiling_light_blocks(rgb, &dark, w, &maxima(&dark, w), top),
                veiling_light_naive(rgb, &dark, top),
                "texture top={top}"
            );
        }
        let nan = vec![f32::NAN; w * h];
        assert_eq!(
            veiling_light_blocks(rgb, &nan, w, &maxima(&nan, w), 0.001),
            veiling_light_naive(rgb, &nan, 0.001)
        );
    }

    /// The fast guided filter (s = 4) against the exact one (s = 1) on the refined transmission
    /// of a 640×360 hazy image (He et al.'s r = 20, ε = 10⁻³), both guides. Observed: colour
    /// guide max 0.051, RMS 0.0018; grey guide max 0.017, RMS 0.0016 (the largest differences
    /// sit on texture edges, where ā, b̄ change within an s × s block). Bounds: RMS < 0.003,
    /// max < 0.08 — against the 0.03 t RMSE the DCP test allows.
    #[test]
    fn fast_guided_refinement_stays_close_to_the_exact_one() {
        let (w, h) = (640, 360);
        let (img, a) = hazy_fixture(w, h, 150.0, 7);
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        for guide in [Guide::Color, Guide::Gray] {
            let run = |s| {
                let p = DehazeParams {
                    guide,
                    gf_subsample: s,
                    ..Default::default()
                };
                dehaze(rgb, w, h, Prior::Dark, &p, Some(a))
            };
            let (exact, fast) = (run(1), run(4));
            let (mut max, mut se) = (0.0f32, 0.0f64);
            for (x, y) in exact.transmission.iter().zip(&fast.transmission) {
                max = max.max((x - y).abs());
                se += ((x - y) as f64).powi(2);
            }
            let rms = (se / (w * h) as f64).sqrt();
            eprintln!("{guide:?}: fast vs exact t: max {max:.4}, RMS {rms:.5}");
            assert!(rms < 0.003 && max < 0.08, "{guide:?}: max {max}, RMS {rms}");
        }
    }

    /// The refined transmission of `dehaze` (whose fast guided filter takes its samples of I
    /// and t̃ inside the raw transmission's pass) is, bit for bit, the fast guided filter of
    /// its raw transmission computed from the planes (`fast_guided_filter_color` / `_gray`),
    /// clamped to [0, 1]; on a size whose last sample row and column clamp to the border.
    #[test]
    fn dehaze_refines_with_the_fast_guided_filter_of_its_planes() {
        use crate::guided_filter::{fast_guided_filter_color, fast_guided_filter_gray};
        let (w, h) = (333, 250);
        let (img, _) = hazy_fixture(w, h, 100.0, 12);
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        let lum: Vec<f32> = (0..w * h).map(|i| luminance(rgb[0][i], rgb[1][i], rgb[2][i])).collect();
        for (guide, s) in [(Guide::Color, 4), (Guide::Gray, 4), (Guide::Color, 3), (Guide::Gray, 2)] {
            let p = DehazeParams {
                guide,
                gf_subsample: s,
                ..Default::default()
            };
            let d = dehaze(rgb, w, h, Prior::Dark, &p, None);
            let q = match guide {
                Guide::Color => fast_guided_filter_color(rgb, &d.raw_transmission, w, h, p.gf_radius, p.gf_eps, s),
                Guide::Gray => fast_guided_filter_gray(&lum, &d.raw_transmission, w, h, p.gf_radius, p.gf_eps, s),
            };
            let bad = q
                .iter()
                .zip(&d.transmission)
                .filter(|(q, t)| q.clamp(0.0, 1.0).to_bits() != t.to_bits())
                .count();
            assert_eq!(bad, 0, "{guide:?} s={s}: {bad} samples differ");
        }
    }

    /// A render's firefly (one pixel of 4600 among values near 1, as Jerlov 9C at 8 spp gives)
    /// must not turn the refined transmission into NaN: in f32 the guide's covariance loses its
    /// small eigenvalues in that window, and an unguarded 3×3 solve spread ∞ − ∞ through the
    /// box filter's running sums (two thirds of a 160×120 frame came out NaN). Every guide,
    /// prior and subsampling: every output finite, t in [0, 1].
    #[test]
    fn a_firefly_leaves_every_output_finite() {
        let (w, h) = (160, 120);
        let [mut r, mut g, mut b] = natural_texture(w, h, 0.05, 11);
        for (i, c) in [&mut r, &mut g, &mut b].into_iter().enumerate() {
            for v in c.iter_mut() {
                // A dark, nearly flat scene with some negative noise, as renders have.
                *v = 0.02 + 0.01 * (*v - 0.05) - if i == 0 { 0.003 } else { 0.0 };
            }
        }
        for &(x, y) in &[(98, 14), (3, 60), (159, 119)] {
            r[y * w + x] = 4601.6;
            g[y * w + x] = 1.29;
            b[y * w + x] = 4310.9;
        }
        let rgb = [r.as_slice(), g.as_slice(), b.as_slice()];
        for guide in [Guide::Color, Guide::Gray] {
            for s in [1, 4] {
                for prior in [Prior::Dark, Prior::Underwater, Prior::Red] {
                    let p = DehazeParams {
                        guide,
                        gf_subsample: s,
                        ..Default::default()
                    };
                    let d = dehaze(rgb, w, h, prior, &p, None);
                    let bad = d.transmission.iter().filter(|t| !(**t >= 0.0 && **t <= 1.0)).count();
                    assert_eq!(bad, 0, "{guide:?} s={s} {prior:?}: {bad} samples of t not in [0, 1]");
                    for c in &d.image {
                        assert!(
                            c.iter().all(|v| v.is_finite()),
                            "{guide:?} s={s} {prior:?}: J not finite"
                        );
                    }
                }
            }
        }
    }

    /// Every output plane is the same bit for bit at any thread count (the bands of the passes
    /// depend on it), for both guides, the fast and the exact refinement; and `dehaze_into` on
    /// planes of another call (of another size first) gives what `dehaze` gives.
    #[test]
    fn dehaze_is_identical_for_any_thread_count_and_into_reused_planes() {
        let (w, h) = (333, 251);
        let (img, _) = hazy_fixture(w, h, 100.0, 9);
        let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
        let bits = |d: &Dehazed| -> Vec<u32> {
            d.image
                .iter()
                .chain([&d.transmission, &d.raw_transmission, &d.dark_channel])
                .flat_map(|v| v.iter().map(|x| x.to_bits()))
                .chain(d.veiling_light.iter().map(|x| x.to_bits()))
                .collect()
        };
        for (guide, gf_subsample) in [(Guide::Color, 4), (Guide::Gray, 4), (Guide::Color, 1), (Guide::Gray, 1)] {
            let p = DehazeParams {
                guide,
                gf_subsample,
                ..Default::default()
            };
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool");
                pool.install(|| dehaze(rgb, w, h, Prior::Dark, &p, None))
            };
            let one = bits(&run(1));
            for threads in [2, 3, 7] {
                assert!(
                    one == bits(&run(threads)),
                    "{guide:?} s={gf_subsample}: {threads} threads"
                );
            }
            let mut reused = dehaze(
                [&img[0][..w * 10], &img[1][..w * 10], &img[2][..w * 10]],
                w,
                10,
                Prior::Red,
                &p,
                None,
            );
            dehaze_into(rgb, w, h, Prior::Dark, &p, None, &mut reused);
            assert!(one == bits(&reused), "{guide:?} s={gf_subsample}: into reused planes");
            dehaze_into(rgb, w, h, Prior::Dark, &p, None, &mut reused);
            assert!(one == bits(&reused), "{guide:?} s={gf_subsample}: into its own planes");
        }
    }
}
