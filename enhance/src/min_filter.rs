//! The 2-D minimum (erosion) filter over a (2r+1)×(2r+1) square in O(1) per pixel: the van Herk /
//! Gil–Werman algorithm (M. van Herk, "A fast algorithm for local minimum and maximum filters on
//! rectangular and octagonal kernels", Pattern Recognition Letters 13, 1992; J. Gil and M. Werman,
//! "Computing 2-D min, median, and max filters", IEEE TPAMI 15, 1993).
//!
//! Separable: a vertical and a horizontal 1-D pass. In 1-D the signal is cut into blocks of
//! k = 2r+1 samples; within each block a prefix minimum `g` and a suffix minimum `h` are kept, and
//! the minimum over any window of k samples, which straddles at most two blocks, is
//! `min(h[start], g[end])`: three comparisons per sample whatever r is.
//!
//! The window is clipped at the image borders (samples outside count as +∞), which is what
//! He et al.'s dark channel and MATLAB's `imerode` on a padded image compute.
//!
//! How it runs: the vertical pass comes first, on the rows the caller's `fill` writes (so a
//! per-pixel minimum over channels costs no plane of its own), by van Herk's recurrences on
//! whole rows as vectors; each row it produces goes straight through the horizontal pass into
//! the output, so no intermediate plane is written. Bands of whole blocks of 2r+1 rows run in
//! parallel, each keeping two blocks of filled rows in cache. The horizontal pass uses van
//! Herk's recurrences for windows wider than 32 samples; up to 32 (He et al.'s 15, for
//! instance) it takes the window minimum by doubling, m_2s(x) = min(m_s(x), m_s(x + s)), and
//! two overlapping spans of the largest power of two ≤ 2r+1: ⌊log₂(2r+1)⌋ + 1 ≤ 5 minima a
//! sample on contiguous samples, which vectorise, against van Herk's three scalar ones (so the
//! work per pixel stays bounded whatever r). The loops are compiled for AVX-512 and AVX2 as well as the
//! portable baseline and chosen at run time ([`pulp`]). Minima are exact, so the result is the
//! same bit for bit whatever the banding, the thread count or the instruction set.

use rayon::prelude::*;

/// The minimum of `src` over the (2r+1)² window around each pixel, clipped at the borders.
pub fn min_filter(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    assert_eq!(src.len(), w * h, "plane size");
    min_filter_with(w, h, r, |y, row| row.copy_from_slice(&src[y * w..(y + 1) * w]))
}

/// [`min_filter`] of the plane whose row `y` `fill(y, row)` writes (so a per-pixel minimum over
/// channels, or a division by the veiling light, needs no plane of its own).
pub fn min_filter_with<F>(w: usize, h: usize, r: usize, fill: F) -> Vec<f32>
where
    F: Fn(usize, &mut [f32]) + Sync,
{
    let mut out = vec![0.0f32; w * h];
    min_filter_into(w, h, r, fill, &mut out, |_, _| ());
    out
}

/// What writes row `y` of the plane a min filter takes ([`min_filter_into`]): any
/// `Fn(usize, &mut [f32])`, or a type whose method is always inlined into the filter's loops
/// (and so compiled for the instruction set they are dispatched to).
pub trait RowFill: Sync {
    /// Writes row `y` (`row.len()` samples).
    fn fill_row(&self, y: usize, row: &mut [f32]);
}

impl<F: Fn(usize, &mut [f32]) + Sync> RowFill for F {
    #[inline(always)]
    fn fill_row(&self, y: usize, row: &mut [f32]) {
        self(y, row)
    }
}

/// [`min_filter_with`] into `out` (`w` × `h`). Each finished output row goes through
/// `post(y, row)`, which may change it in place (nothing reads it again); what `post` returns
/// for each row is returned (so, for instance, row maxima cost no pass of their own).
///
/// The vertical pass runs first, on the rows `fill` writes, and each of its rows goes straight
/// through the horizontal pass into `out`: no intermediate plane. Bands of whole blocks of
/// 2r+1 output rows run in parallel; each keeps two blocks of filled rows (the block whose
/// suffix minima it takes and the next, whose prefix minima it runs), about 2·(2r+1)·w
/// samples, so the working set stays in cache.
pub fn min_filter_into<F, P, T>(w: usize, h: usize, r: usize, fill: F, out: &mut [f32], post: P) -> Vec<T>
where
    F: RowFill,
    P: Fn(usize, &mut [f32]) -> T + Sync,
    T: Send + Default + Clone,
{
    assert!(out.len() == w * h, "plane size");
    let mut per_row = vec![T::default(); h];
    if w == 0 || h == 0 {
        return per_row;
    }
    let k = 2 * r + 1;
    // Padded row q of the vertical pass is input row q − r (+∞ outside); output row y is the
    // minimum of padded rows y..y + k, which straddle block ⌊y/k⌋ and the next. NaN samples
    // are replaced by +∞ where a running minimum starts (so `min_nn` skips them, as
    // `f32::min` does).
    let threads = rayon::current_num_threads().max(1);
    let band = h.div_ceil(k).div_ceil(threads * 2).max(1) * k;
    out.par_chunks_mut(band * w)
        .zip(per_row.par_chunks_mut(band))
        .enumerate()
        .for_each(|(bi, (ob, pv))| {
            // Compiled for the best instruction set the CPU has (AVX-512 or AVX2 where present), chosen at
            // run time; minima are exact, so every choice gives the same result.
            crate::util::dispatch(MinFilterBand {
                w,
                h,
                r,
                y0: bi * band,
                fill: &fill,
                post: &post,
                out: ob,
                per_row: pv,
            });
        });
    per_row
}

/// The smaller of `a` and `b` for operands that are never NaN (the running minima start at
/// +∞ and only ever take a smaller sample): one `minps` where `f32::min` needs three
/// instructions to handle NaN.
#[inline(always)]
fn min_nn(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// One band of output rows of [`min_filter_into`], from row `y0` (a multiple of 2r+1), as a
/// task [`pulp::Arch::dispatch`] compiles once per instruction set (the loops are inlined into
/// each copy).
struct MinFilterBand<'a, F, P, T> {
    w: usize,
    h: usize,
    r: usize,
    y0: usize,
    fill: &'a F,
    post: &'a P,
    out: &'a mut [f32],
    per_row: &'a mut [T],
}

impl<F, P, T> pulp::WithSimd for MinFilterBand<'_, F, P, T>
where
    F: RowFill,
    P: Fn(usize, &mut [f32]) -> T,
{
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let MinFilterBand {
            w,
            h,
            r,
            y0,
            fill,
            post,
            out: ob,
            per_row: pv,
        } = self;
        let k = 2 * r + 1;
        let y1 = y0 + ob.len() / w;
        let mut cur = vec![0.0f32; k * w];
        let mut nxt = vec![0.0f32; k * w];
        let mut gcur = vec![0.0f32; w];
        let mut row = HorizontalPass::new(w, r);
        let b0 = y0 / k;
        for (o, c) in cur.chunks_exact_mut(w).enumerate() {
            load_padded_row(fill, h, r, b0 * k + o, c, o == k - 1);
        }
        for b in b0..=(y1 - 1) / k {
            // Suffix minima of block b, in place.
            for o in (0..k - 1).rev() {
                let (lo, hi) = cur.split_at_mut((o + 1) * w);
                // The row itself (which may hold NaN) first, the running minimum second.
                for (d, &c) in lo[o * w..].iter_mut().zip(&hi[..w]) {
                    *d = min_nn(*d, c);
                }
            }
            for o in 0..k {
                let y = b * k + o;
                if y >= y1 {
                    break;
                }
                let v = row.input();
                if o == 0 {
                    v.copy_from_slice(&cur[..w]);
                } else {
                    // Prefix minima of block b + 1, one row further each output row.
                    let nrow = &mut nxt[(o - 1) * w..o * w];
                    load_padded_row(fill, h, r, (b + 1) * k + o - 1, nrow, o == 1);
                    if o == 1 {
                        gcur.copy_from_slice(nrow);
                    } else {
                        min_into(&mut gcur, nrow);
                    }
                    for ((d, &a), &c) in v.iter_mut().zip(&cur[o * w..(o + 1) * w]).zip(&gcur) {
                        *d = min_nn(a, c);
                    }
                }
                let dst = &mut ob[(y - y0) * w..(y - y0 + 1) * w];
                row.run(dst);
                pv[y - y0] = post(y, dst);
            }
            if (b + 1) * k < y1 {
                // Block b + 1 is the next block's: complete it and take it as current.
                load_padded_row(fill, h, r, (b + 1) * k + k - 1, &mut nxt[(k - 1) * w..], true);
                std::mem::swap(&mut cur, &mut nxt);
            }
        }
    }
}

/// Padded row q of the vertical pass: input row q − r from `fill` (+∞ outside the image), its
/// NaN samples replaced by +∞ if a running minimum starts from it (`start`), so that
/// [`min_nn`] skips them as `f32::min` does.
#[inline(always)]
fn load_padded_row<F: RowFill>(fill: &F, h: usize, r: usize, q: usize, row: &mut [f32], start: bool) {
    if q >= r && q - r < h {
        fill.fill_row(q - r, row);
        if start {
            for v in row.iter_mut() {
                if v.is_nan() {
                    *v = f32::INFINITY;
                }
            }
        }
    } else {
        row.fill(f32::INFINITY);
    }
}

/// `acc[x] = min(src[x], acc[x])`, NaN in `src` skipped (the running minimum `acc` never is).
#[inline(always)]
fn min_into(acc: &mut [f32], src: &[f32]) {
    for (a, &s) in acc.iter_mut().zip(src) {
        *a = min_nn(s, *a);
    }
}

/// `dst[x] = min(src[x], src[x + s])`.
#[inline(always)]
fn shifted_min(src: &[f32], dst: &mut [f32], s: usize) {
    let n = dst.len();
    for ((d, &a), &b) in dst.iter_mut().zip(&src[..n]).zip(&src[s..s + n]) {
        *d = min_nn(a, b);
    }
}

/// Windows of up to this many samples take the horizontal pass by doubling (⌊log₂ k⌋ + 1 ≤ 5
/// minima of shifted contiguous samples, which vectorise); wider ones van Herk's recurrences
/// (three comparisons a sample, but scalar).
const DOUBLING_MAX_WINDOW: usize = 32;

/// The horizontal pass of one row: the minimum over the k = 2r+1 samples centred on each
/// sample, +∞ outside the row. The (NaN-free) row is written into [`HorizontalPass::input`].
struct HorizontalPass {
    w: usize,
    k: usize,
    /// The row with r samples of +∞ on the left and at least r on the right.
    ext: Vec<f32>,
    a: Vec<f32>,
    b: Vec<f32>,
}

impl HorizontalPass {
    #[inline(always)]
    fn new(w: usize, r: usize) -> Self {
        let k = 2 * r + 1;
        // Van Herk works on whole groups of four blocks covering [0, w + k − 1).
        let len = if k <= DOUBLING_MAX_WINDOW {
            w + k - 1
        } else {
            (w + k - 1).div_ceil(k).div_ceil(4) * 4 * k
        };
        Self {
            w,
            k,
            ext: vec![f32::INFINITY; len],
            a: vec![0.0; len],
            b: vec![0.0; len],
        }
    }

    /// The row to filter (`w` samples).
    #[inline(always)]
    fn input(&mut self) -> &mut [f32] {
        let r = self.k / 2;
        &mut self.ext[r..r + self.w]
    }

    /// The filtered row into `dst` (`w` samples).
    #[inline(always)]
    fn run(&mut self, dst: &mut [f32]) {
        let (w, k) = (self.w, self.k);
        if k > DOUBLING_MAX_WINDOW {
            vhgw_row(&self.ext, &mut self.a, &mut self.b, k);
            for ((o, &a), &c) in dst.iter_mut().zip(&self.b[..w]).zip(&self.a[k - 1..k - 1 + w]) {
                *o = min_nn(a, c);
            }
            return;
        }
        // m_s(x), the minimum of the s samples from x: m_2s(x) = min(m_s(x), m_s(x + s)); the
        // window of k is covered by two spans of the largest power of two ≤ k.
        let span = 1usize << (usize::BITS - 1 - k.leading_zeros());
        let mut len = w + k - 1;
        let mut s = 1;
        if s < span {
            shifted_min(&self.ext[..len], &mut self.a[..len - 1], 1);
            len -= 1;
            s = 2;
        }
        let (mut src, mut tgt) = (&mut self.a, &mut self.b);
        while s < span {
            shifted_min(&src[..len], &mut tgt[..len - s], s);
            len -= s;
            s *= 2;
            std::mem::swap(&mut src, &mut tgt);
        }
        let last: &[f32] = if span == 1 { &self.ext } else { src };
        shifted_min(&last[..len], dst, k - span);
    }
}

/// Block prefix (`g`) and suffix (`hs`) minima of the padded row `ext` for blocks of `k`
/// (`ext.len()` a multiple of 4k): four blocks at a time, their eight recurrences in lockstep.
/// A NaN sample is skipped (it fails the comparison), as `f32::min` skips it.
fn vhgw_row(ext: &[f32], g: &mut [f32], hs: &mut [f32], k: usize) {
    for ((e4, g4), h4) in ext
        .chunks_exact(4 * k)
        .zip(g.chunks_exact_mut(4 * k))
        .zip(hs.chunks_exact_mut(4 * k))
    {
        let (e0, e) = e4.split_at(k);
        let (e1, e) = e.split_at(k);
        let (e2, e3) = e.split_at(k);
        let (g0, gr) = g4.split_at_mut(k);
        let (g1, gr) = gr.split_at_mut(k);
        let (g2, g3) = gr.split_at_mut(k);
        let (h0, hr) = h4.split_at_mut(k);
        let (h1, hr) = hr.split_at_mut(k);
        let (h2, h3) = hr.split_at_mut(k);
        let (e3, g3, h3) = (&e3[..k], &mut g3[..k], &mut h3[..k]);
        let mut gm = [f32::INFINITY; 4];
        let mut hm = [f32::INFINITY; 4];
        for q in 0..k {
            gm[0] = min_nn(e0[q], gm[0]);
            gm[1] = min_nn(e1[q], gm[1]);
            gm[2] = min_nn(e2[q], gm[2]);
            gm[3] = min_nn(e3[q], gm[3]);
            g0[q] = gm[0];
            g1[q] = gm[1];
            g2[q] = gm[2];
            g3[q] = gm[3];
        }
        for q in (0..k).rev() {
            hm[0] = min_nn(e0[q], hm[0]);
            hm[1] = min_nn(e1[q], hm[1]);
            hm[2] = min_nn(e2[q], hm[2]);
            hm[3] = min_nn(e3[q], hm[3]);
            h0[q] = hm[0];
            h1[q] = hm[1];
            h2[q] = hm[2];
            h3[q] = hm[3];
        }
    }
}

/// The definition, for tests: the minimum over the clipped window, pixel by pixel.
pub fn min_filter_naive(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut m = f32::INFINITY;
            for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                for xx in x.saturating_sub(r)..=(x + r).min(w - 1) {
                    m = m.min(src[yy * w + xx]);
                }
            }
            out[y * w + x] = m;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::Rng;

    #[test]
    fn min_filter_equals_the_definition_exactly_including_borders() {
        let mut rng = Rng::new(3);
        for &(w, h, r) in &[
            (1, 1, 0),
            (1, 1, 3),
            (5, 1, 2),
            (1, 7, 2),
            (37, 23, 0),
            (37, 23, 1),
            (37, 23, 7),
            (64, 33, 7),
            (20, 19, 12),
            (9, 30, 25),
            // Doubling up to 2r+1 = 32 (31: spans of 16), van Herk from 33; several bands.
            (70, 130, 15),
            (50, 140, 16),
            (301, 200, 7),
            (33, 64, 3),
        ] {
            let src: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            assert_eq!(
                min_filter(&src, w, h, r),
                min_filter_naive(&src, w, h, r),
                "{w}x{h} r={r}"
            );
        }
        // NaN samples are skipped, as `f32::min` skips them; an all-NaN window gives +∞.
        for (w, h, r) in [(29, 17, 3), (29, 90, 3), (40, 70, 17)] {
            let mut src: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            for i in (0..w * h).step_by(7) {
                src[i] = f32::NAN;
            }
            src[..2 * w].fill(f32::NAN);
            let (fast, slow) = (min_filter(&src, w, h, r), min_filter_naive(&src, w, h, r));
            assert!(fast.iter().zip(&slow).all(|(a, b)| a == b), "NaN samples {w}x{h} r={r}");
        }
        let all_nan = vec![f32::NAN; 12];
        assert_eq!(min_filter(&all_nan, 4, 3, 1), vec![f32::INFINITY; 12]);
    }

    /// The bands depend on the thread count; the result does not, bit for bit.
    #[test]
    fn min_filter_is_identical_for_any_thread_count() {
        let mut rng = Rng::new(4);
        let (w, h) = (123, 317);
        let src: Vec<f32> = (0..w * h).map(|_| rng.f32() - 0.5).collect();
        for r in [2, 7, 20] {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool");
                pool.install(|| min_filter(&src, w, h, r))
            };
            let (a, b) = (run(1), run(3));
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "r={r}");
        }
    }
}
