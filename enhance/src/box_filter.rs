//! The box (moving-average) filter in O(1) per pixel, and the streaming engine the guided filter
//! shares.
//!
//! The mean over the (2r+1)×(2r+1) window centred on each pixel, the window clipped at the image
//! borders and the mean taken over the pixels inside (exactly He et al.'s `boxfilter(I, r) ./ N`,
//! "Guided Image Filtering", ECCV 2010 / TPAMI 2013, whose O(1) box filter this is).
//!
//! # How it is fast
//! Rows are processed in bands of a fixed height (at least 48 rows and four windows), in
//! parallel. In a band, column sums over the
//! 2r+1 rows of the window are kept (the entering row added and the leaving row subtracted,
//! vectorised along the row), and each output row is a running sum along its column sums,
//! computed for four quantities at once so the four add chains pipeline; the differences it adds
//! and the scaling of its sums run as separate vectorised loops, leaving only the chain itself
//! serial. Column sums and running sums are `f64`, so the result is the exact window mean to
//! within f32 rounding of the inputs and the output. Each band is compiled for AVX-512 and AVX2
//! as well as the baseline and chosen at run time ([`crate::util::dispatch`]); the operations
//! and their order are the same on every path, so are the bits.
//!
//! The engine takes the *quantities* to filter row by row from a closure (so `I·p` or `I·I` are
//! never stored as planes) and hands the window means of each output row to another closure,
//! which is how the guided filter runs in two passes over the image.

use rayon::prelude::*;

/// Least rows per band of [`stream_box`].
const BAND_ROWS: usize = 48;

/// Box-filter mean of `src` (`w` × `h`, row-major) over a (2r+1)² window clipped at the borders.
pub fn box_mean(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    assert_eq!(src.len(), w * h, "plane size");
    let mut out = vec![0.0f32; w * h];
    stream_box(
        w,
        h,
        r,
        1,
        &mut [&mut out],
        |y, rows| rows[0].copy_from_slice(&src[y * w..(y + 1) * w]),
        |_, means, outs| outs[0].copy_from_slice(means[0]),
    );
    out
}

/// The definition, in f64, for tests: the mean over the clipped window, summed pixel by pixel.
pub fn box_mean_naive(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (y0, y1) = (y.saturating_sub(r), (y + r).min(h - 1));
            let (x0, x1) = (x.saturating_sub(r), (x + r).min(w - 1));
            let mut s = 0.0f64;
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    s += src[yy * w + xx] as f64;
                }
            }
            out[y * w + x] = (s / ((y1 - y0 + 1) * (x1 - x0 + 1)) as f64) as f32;
        }
    }
    out
}

/// The streaming box filter.
///
/// For every source row `y`, `fill(y, rows)` writes `k` quantity rows (each `w` long). For every
/// output row `y`, `emit(y, means, outs)` receives the `k` window-mean rows (`w` long) and writes row `y`
/// of each output plane into `outs` (one `w`-long slice per plane in `planes`).
///
/// Per band of rows: column sums over the 2r+1 rows of the window (`f64`, updated by adding the
/// entering row and subtracting the leaving one, which `fill` writes again rather than keeping a
/// ring of rows), then a horizontal running sum along each row of column sums, four quantities
/// at a time so that four independent add chains pipeline.
pub(crate) fn stream_box<F, G>(w: usize, h: usize, r: usize, k: usize, planes: &mut [&mut [f32]], fill: F, emit: G)
where
    F: Fn(usize, &mut [Vec<f32>]) + Sync,
    G: Fn(usize, &[&[f32]], &mut [&mut [f32]]) + Sync,
{
    if w == 0 || h == 0 {
        return;
    }
    for p in planes.iter() {
        assert_eq!(p.len(), w * h, "output plane size");
    }
    // Bands of a fixed height, whatever the thread count: a band's column sums start from their
    // definition at its first row and are updated from there, so their rounding depends on
    // where bands start, and the result must not depend on the thread count. Never much
    // thinner than the window (each band starts by summing 2r+1 rows).
    let band = BAND_ROWS.max(4 * (2 * r + 1)).min(h).max(1);
    let n_bands = h.div_ceil(band);
    let mut per_band: Vec<Vec<&mut [f32]>> = (0..n_bands).map(|_| Vec::with_capacity(planes.len())).collect();
    for p in planes.iter_mut() {
        for (i, c) in p.chunks_mut(band * w).enumerate() {
            per_band[i].push(c);
        }
    }
    // 1 / (horizontal count) per column.
    let inv_cx: Vec<f64> = (0..w)
        .map(|x| 1.0 / (((x + r).min(w - 1) - x.saturating_sub(r) + 1) as f64))
        .collect();
    // Column sums are kept padded with r + 1 zeros on each side, so the horizontal running sum
    // needs no border cases: s(x) = s(x − 1) + c[x + 2r + 1] − c[x] in padded indices.
    let wp = w + 2 * r + 2;
    // Running-sum tasks (quantity, first column, end column), in groups of four that run in
    // lockstep: whole rows for the first 4·⌊k/4⌋ quantities, each remaining quantity's row cut
    // into four segments.
    let mut tasks: Vec<(usize, usize, usize)> = (0..k / 4 * 4).map(|q| (q, 0, w)).collect();
    let seg = w.div_ceil(4);
    for q in k / 4 * 4..k {
        for j in 0..4 {
            let (xa, xb) = ((j * seg).min(w), ((j + 1) * seg).min(w));
            if xa < xb {
                tasks.push((q, xa, xb));
            }
        }
    }
    let (inv_cx, tasks) = (&inv_cx[..], &tasks[..]);
    let (fill, emit) = (&fill, &emit);
    per_band.into_par_iter().enumerate().for_each(|(bi, outs)| {
        // Compiled for the best instruction set the CPU has, chosen at run time; the operations
        // are IEEE ones in a fixed order, so every choice gives the same result.
        crate::util::dispatch(BoxBand {
            w,
            h,
            r,
            k,
            y0: bi * band,
            band,
            wp,
            inv_cx,
            tasks,
            fill,
            emit,
            outs,
        })
    });
}

/// One band of rows of [`stream_box`], from row `y0`, as a task [`pulp::Arch::dispatch`]
/// compiles once per instruction set (the column sums and the running sums; `fill` and `emit`
/// dispatch their own loops).
struct BoxBand<'a, 'o, F, G> {
    w: usize,
    h: usize,
    r: usize,
    k: usize,
    y0: usize,
    band: usize,
    wp: usize,
    inv_cx: &'a [f64],
    tasks: &'a [(usize, usize, usize)],
    fill: &'a F,
    emit: &'a G,
    outs: Vec<&'o mut [f32]>,
}

impl<F, G> pulp::WithSimd for BoxBand<'_, '_, F, G>
where
    F: Fn(usize, &mut [Vec<f32>]) + Sync,
    G: Fn(usize, &[&[f32]], &mut [&mut [f32]]) + Sync,
{
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let BoxBand {
            w,
            h,
            r,
            k,
            y0,
            band,
            wp,
            inv_cx,
            tasks,
            fill,
            emit,
            mut outs,
        } = self;
        let y1 = (y0 + band).min(h);
        let mut enter: Vec<Vec<f32>> = (0..k).map(|_| vec![0.0; w]).collect();
        let mut leave: Vec<Vec<f32>> = (0..k).map(|_| vec![0.0; w]).collect();
        let mut col = vec![0.0f64; k * wp];
        let mut means = vec![0.0f32; k * w];
        let mut scale = vec![0.0f64; w];
        // Scratch of the running sums: four rows of w.
        let mut run = vec![0.0f64; 4 * w];
        for ys in y0.saturating_sub(r)..(y0 + r + 1).min(h) {
            fill(ys, &mut enter);
            for q in 0..k {
                for (c, &v) in col[q * wp + r + 1..q * wp + r + 1 + w].iter_mut().zip(&enter[q]) {
                    *c += v as f64;
                }
            }
        }
        for y in y0..y1 {
            if y > y0 {
                let (add, sub) = (y + r < h, y > r);
                if add {
                    fill(y + r, &mut enter);
                }
                if sub {
                    fill(y - r - 1, &mut leave);
                }
                for q in 0..k {
                    let c = &mut col[q * wp + r + 1..q * wp + r + 1 + w];
                    match (add, sub) {
                        (true, true) => {
                            for ((c, &a), &b) in c.iter_mut().zip(&enter[q]).zip(&leave[q]) {
                                *c += a as f64 - b as f64;
                            }
                        }
                        (true, false) => {
                            for (c, &a) in c.iter_mut().zip(&enter[q]) {
                                *c += a as f64;
                            }
                        }
                        (false, true) => {
                            for (c, &b) in c.iter_mut().zip(&leave[q]) {
                                *c -= b as f64;
                            }
                        }
                        (false, false) => {}
                    }
                }
            }
            let cy = (y + r).min(h - 1) - y.saturating_sub(r) + 1;
            let inv_cy = 1.0 / cy as f64;
            for (s, &ix) in scale.iter_mut().zip(inv_cx) {
                *s = ix * inv_cy;
            }
            for group in tasks.chunks(4) {
                if let [t0, t1, t2, t3] = *group {
                    let ts = [t0, t1, t2, t3];
                    let len = ts.iter().map(|t| t.2 - t.1).min().unwrap_or(0);
                    let outs4 = split4(&mut means, ts.map(|(q, xa, xb)| (q * w + xa, q * w + xb)));
                    let cs = ts.map(|(q, _, _)| &col[q * wp..(q + 1) * wp]);
                    let starts = ts.map(|t| t.1);
                    let [o0, o1, o2, o3] = outs4;
                    let (o0, r0) = o0.split_at_mut(len);
                    let (o1, r1) = o1.split_at_mut(len);
                    let (o2, r2) = o2.split_at_mut(len);
                    let (o3, r3) = o3.split_at_mut(len);
                    let s = hrun4(cs, starts, r, &scale, [o0, o1, o2, o3], &mut run);
                    for (l, rest) in [r0, r1, r2, r3].into_iter().enumerate() {
                        let xa = starts[l] + len;
                        hrun1(cs[l], xa, s[l], r, &scale, rest, &mut run);
                    }
                } else {
                    for &(q, xa, xb) in group {
                        let c = &col[q * wp..(q + 1) * wp];
                        let s0 = c[xa..xa + 2 * r + 1].iter().sum();
                        hrun1(c, xa, s0, r, &scale, &mut means[q * w + xa..q * w + xb], &mut run);
                    }
                }
            }
            let off = (y - y0) * w;
            let mut rows: Vec<&mut [f32]> = outs.iter_mut().map(|o| &mut o[off..off + w]).collect();
            let mrows: Vec<&[f32]> = means.chunks_exact(w).collect();
            emit(y, &mrows, &mut rows);
        }
    }
}

/// Four disjoint sub-slices `buf[a..b]` for ascending, non-overlapping ranges.
#[inline(always)]
fn split4(buf: &mut [f32], ranges: [(usize, usize); 4]) -> [&mut [f32]; 4] {
    let mut out: [&mut [f32]; 4] = Default::default();
    let mut rest = buf;
    let mut base = 0;
    for (o, (a, b)) in out.iter_mut().zip(ranges) {
        let (_, tail) = std::mem::take(&mut rest).split_at_mut(a - base);
        let (mid, tail) = tail.split_at_mut(b - a);
        *o = mid;
        rest = tail;
        base = b;
    }
    out
}

/// Window sums along a padded row of column sums `c` (length w + 2r + 2) from column `xa` on,
/// `out.len()` of them, times `scale`; `s` is the window sum at column xa − 1. `run` is
/// scratch of at least `out.len()` samples.
///
/// Three loops, each the same operations in the same order as one loop: the differences
/// c[x + 2r + 1] − c[x] (vectorised), the running sum over them (the one chain of
/// dependent additions), the scaling (vectorised).
#[inline(always)]
fn hrun1(c: &[f64], xa: usize, mut s: f64, r: usize, scale: &[f64], out: &mut [f32], run: &mut [f64]) {
    let n = out.len();
    let (add, sub) = (&c[xa + 2 * r + 1..xa + 2 * r + 1 + n], &c[xa..xa + n]);
    let run = &mut run[..n];
    for ((d, &a), &b) in run.iter_mut().zip(add).zip(sub) {
        *d = a - b;
    }
    for d in run.iter_mut() {
        s += *d;
        *d = s;
    }
    for ((o, &v), &k) in out.iter_mut().zip(&*run).zip(&scale[xa..xa + n]) {
        *o = (v * k) as f32;
    }
}

/// [`hrun1`] for four rows (or row segments starting at `xa[l]`) at once, the four running sums
/// in lockstep (four independent add chains); the window sums start from their definition.
/// Returns the sums reached, for the caller to go on from. `run` is scratch of at least
/// 4·`out[0].len()` samples.
#[inline(always)]
fn hrun4(c: [&[f64]; 4], xa: [usize; 4], r: usize, scale: &[f64], out: [&mut [f32]; 4], run: &mut [f64]) -> [f64; 4] {
    let n = out[0].len();
    let mut s = [0.0f64; 4];
    for l in 0..4 {
        s[l] = c[l][xa[l]..xa[l] + 2 * r + 1].iter().sum();
    }
    let (r0, rest) = run.split_at_mut(n);
    let (r1, rest) = rest.split_at_mut(n);
    let (r2, rest) = rest.split_at_mut(n);
    let r3 = &mut rest[..n];
    let mut runs = [r0, r1, r2, r3];
    for (l, d) in runs.iter_mut().enumerate() {
        let (add, sub) = (&c[l][xa[l] + 2 * r + 1..xa[l] + 2 * r + 1 + n], &c[l][xa[l]..xa[l] + n]);
        for ((d, &a), &b) in d.iter_mut().zip(add).zip(sub) {
            *d = a - b;
        }
    }
    {
        let [d0, d1, d2, d3] = &mut runs;
        let (d1, d2, d3) = (&mut d1[..n], &mut d2[..n], &mut d3[..n]);
        for x in 0..n {
            s[0] += d0[x];
            s[1] += d1[x];
            s[2] += d2[x];
            s[3] += d3[x];
            d0[x] = s[0];
            d1[x] = s[1];
            d2[x] = s[2];
            d3[x] = s[3];
        }
    }
    for ((o, d), &x0) in out.into_iter().zip(&runs).zip(&xa) {
        for ((o, &v), &k) in o[..n].iter_mut().zip(&d[..]).zip(&scale[x0..x0 + n]) {
            *o = (v * k) as f32;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::Rng;

    #[test]
    fn box_mean_equals_the_definition_including_borders() {
        let mut rng = Rng::new(7);
        for &(w, h, r) in &[
            (1, 1, 0),
            (1, 9, 2),
            (13, 1, 3),
            (37, 23, 0),
            (37, 23, 1),
            (37, 23, 5),
            (40, 31, 19),
            (17, 12, 40),
        ] {
            let src: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            let fast = box_mean(&src, w, h, r);
            let slow = box_mean_naive(&src, w, h, r);
            let err = fast
                .iter()
                .zip(&slow)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(err <= 1e-6, "{w}x{h} r={r}: max error {err}");
        }
    }

    /// The bands do not depend on the thread count, so neither do the column sums' roundings.
    #[test]
    fn box_mean_is_identical_for_any_thread_count() {
        let mut rng = Rng::new(8);
        let (w, h) = (97, 401);
        let src: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
        for r in [1, 5, 20] {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool");
                pool.install(|| box_mean(&src, w, h, r))
            };
            let (a, b) = (run(1), run(3));
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "r={r}");
        }
    }
}
