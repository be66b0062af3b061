//! The 2-D minimum (erosion) filter over a (2r+1)×(2r+1) square in O(1) per pixel: the van Herk /
//! Gil–Werman algorithm (M. van Herk, "A fast algorithm for local minimum and maximum filters on
//! rectangular and octagonal kernels", Pattern Recognition Letters 13, 1992; J. Gil and M. Werman,
//! "Computing 2-D min, median, and max filters", IEEE TPAMI 15, 1993).
//!
//! Separable: a horizontal then a vertical 1-D pass. In 1-D the signal is cut into blocks of
//! k = 2r+1 samples; within each block a prefix minimum `g` and a suffix minimum `h` are kept, and
//! the minimum over any window of k samples, which straddles at most two blocks, is
//! `min(h[start], g[end])`: three comparisons per sample whatever r is.
//!
//! The window is clipped at the image borders (samples outside count as +∞), which is what
//! He et al.'s dark channel and MATLAB's `imerode` on a padded image compute.
//!
//! Work per pixel: the horizontal pass runs the prefix and suffix recurrences of four blocks at
//! once (eight independent min chains, so the loop is bound by throughput, not by the latency
//! of one chain) on a row that the caller's `fill` writes straight into the padded buffer (so a
//! per-pixel minimum over channels costs no plane of its own); the vertical pass works on whole
//! rows as vectors. Both are split over threads by bands of rows. Minima are exact, so the
//! result is the same bit for bit whatever the banding or the thread count.

use rayon::prelude::*;

/// Rows per task of the horizontal pass.
const ROWS_PER_TASK: usize = 8;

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
    let mut tmp = vec![0.0f32; w * h];
    let mut out = vec![0.0f32; w * h];
    min_filter_into(w, h, r, fill, &mut tmp, &mut out, |_, _| ());
    out
}

/// [`min_filter_with`] into `out` (`w` × `h`), with `tmp` (`w` × `h`, overwritten) as the
/// scratch plane of the horizontal pass. Each finished output row goes through `post(y, row)`,
/// which may change it in place (the vertical pass no longer reads it); what `post` returns for
/// each row is returned (so, for instance, row maxima cost no pass of their own).
pub fn min_filter_into<F, P, T>(
    w: usize,
    h: usize,
    r: usize,
    fill: F,
    tmp: &mut [f32],
    out: &mut [f32],
    post: P,
) -> Vec<T>
where
    F: Fn(usize, &mut [f32]) + Sync,
    P: Fn(usize, &mut [f32]) -> T + Sync,
    T: Send + Default + Clone,
{
    assert!(tmp.len() == w * h && out.len() == w * h, "plane sizes");
    let mut per_row = vec![T::default(); h];
    if w == 0 || h == 0 {
        return per_row;
    }
    let k = 2 * r + 1;
    // Padded row: r samples of +∞, the row, +∞ up to whole blocks covering [0, w + k − 1).
    let len = (w + k - 1).div_ceil(k).div_ceil(4) * 4 * k;
    tmp.par_chunks_mut(ROWS_PER_TASK * w).enumerate().for_each_init(
        || (vec![f32::INFINITY; len], vec![0.0f32; len], vec![0.0f32; len]),
        |(ext, g, hs), (ti, rows)| {
            for (j, o) in rows.chunks_exact_mut(w).enumerate() {
                fill(ti * ROWS_PER_TASK + j, &mut ext[r..r + w]);
                vhgw_row(ext, g, hs, k);
                for ((ov, &a), &b) in o.iter_mut().zip(&hs[..w]).zip(&g[k - 1..k - 1 + w]) {
                    *ov = min_nn(a, b);
                }
            }
        },
    );
    // Vertical pass on whole rows.
    let inf = vec![f32::INFINITY; w];
    let tmp = &*tmp;
    // Padded row q (the input row q − r, +∞ outside).
    let frow = |q: usize| -> &[f32] {
        if q >= r && q < r + h {
            &tmp[(q - r) * w..(q - r + 1) * w]
        } else {
            &inf
        }
    };
    let threads = rayon::current_num_threads().max(1);
    let band = h.div_ceil(threads * 2).max(k).min(h);
    out.par_chunks_mut(band * w)
        .zip(per_row.par_chunks_mut(band))
        .enumerate()
        .for_each(|(bi, (ob, pv))| {
            let y0 = bi * band;
            let y1 = y0 + ob.len() / w;
            let mut hbuf = vec![0.0f32; k * w];
            let mut gcur = vec![0.0f32; w];
            for b in y0 / k..=(y1 - 1) / k {
                let base = b * k;
                // Suffix minima of block b.
                hbuf[(k - 1) * w..].copy_from_slice(frow(base + k - 1));
                for o in (0..k - 1).rev() {
                    let (lo, hi) = hbuf.split_at_mut((o + 1) * w);
                    let f = frow(base + o);
                    for ((d, &a), &c) in lo[o * w..].iter_mut().zip(f).zip(&hi[..w]) {
                        *d = min_nn(a, c);
                    }
                }
                for o in 0..k {
                    let y = base + o;
                    if o == 1 {
                        gcur.copy_from_slice(frow(base + k));
                    } else if o > 1 {
                        for (gv, &f) in gcur.iter_mut().zip(frow(base + k + o - 1)) {
                            *gv = min_nn(*gv, f);
                        }
                    }
                    if y < y0 || y >= y1 {
                        continue;
                    }
                    let dst = &mut ob[(y - y0) * w..(y - y0 + 1) * w];
                    let hrow = &hbuf[o * w..(o + 1) * w];
                    if o == 0 {
                        dst.copy_from_slice(hrow);
                    } else {
                        for ((d, &a), &c) in dst.iter_mut().zip(hrow).zip(&gcur) {
                            *d = min_nn(a, c);
                        }
                    }
                    pv[y - y0] = post(y, dst);
                }
            }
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
        ] {
            let src: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            assert_eq!(
                min_filter(&src, w, h, r),
                min_filter_naive(&src, w, h, r),
                "{w}x{h} r={r}"
            );
        }
        // NaN samples are skipped, as `f32::min` skips them; an all-NaN window gives +∞.
        let (w, h, r) = (29, 17, 3);
        let mut src: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
        for i in (0..w * h).step_by(7) {
            src[i] = f32::NAN;
        }
        src[..2 * w].fill(f32::NAN);
        let (fast, slow) = (min_filter(&src, w, h, r), min_filter_naive(&src, w, h, r));
        assert!(fast.iter().zip(&slow).all(|(a, b)| a == b), "NaN samples");
        let all_nan = vec![f32::NAN; 12];
        assert_eq!(min_filter(&all_nan, 4, 3, 1), vec![f32::INFINITY; 12]);
    }
}
