//! Contrast-limited adaptive histogram equalisation (K. Zuiderveld, "Contrast Limited Adaptive
//! Histogram Equalization", Graphics Gems IV, 1994) with OpenCV's semantics (`cv::CLAHE`), on
//! the L channel of CIELAB.
//!
//! OpenCV's rules, reproduced exactly by [`clahe_u8`]:
//! - the image is cut into `tiles_x` × `tiles_y` tiles; if its size is not a multiple of the
//!   grid it is first padded at the right and bottom by reflection (`BORDER_REFLECT_101`) to the
//!   next multiple, for the histograms only;
//! - each tile's 256-bin histogram is clipped at `max(⌊clip · tile_area / 256⌋, 1)`, the
//!   excess spread evenly over all bins and the remainder one count per bin at a regular
//!   stride from bin 0; the LUT is the cumulative histogram times 255 / tile_area, rounded;
//! - each pixel blends the LUTs of the four nearest tile centres bilinearly (tile centres at
//!   (i + ½)·tile size; clamped at the borders), rounded to 8 bits.
//!
//! Defaults: tile grid 8×8 (OpenCV's default), clip limit 2.0 (the value used throughout
//! OpenCV's own CLAHE tutorial; OpenCV's constructor default is 40, which barely clips).
//!
//! [`clahe_lab`] applies this to linear RGB: L* (D65) is scaled to [0, 255] as OpenCV's 8-bit
//! Lab does; histograms are of L rounded to integers (what OpenCV would see), but the LUTs are
//! kept in float and interpolated linearly between bins, so a float image gets no 8-bit banding
//! (on integer L the result equals [`clahe_u8`] before its final rounding). a*, b* are kept.
//! L above 100 (HDR input) is clamped to the top of the LUT.

use rayon::prelude::*;

use crate::util::{cleared_plane, dispatch, fast_cbrt_nodiv, floor_small, round_nonneg, small_int};

/// Parameters; [`ClaheParams::default`] is 8×8 tiles, clip 2.0.
#[derive(Clone, Copy, Debug)]
pub struct ClaheParams {
    /// OpenCV's `clipLimit` (0 disables clipping: plain AHE).
    pub clip: f32,
    /// Tiles across.
    pub tiles_x: usize,
    /// Tiles down.
    pub tiles_y: usize,
}

impl Default for ClaheParams {
    fn default() -> Self {
        Self {
            clip: 2.0,
            tiles_x: 8,
            tiles_y: 8,
        }
    }
}

const BINS: usize = 256;

/// Reflect-101 index into [0, n).
#[inline]
fn reflect101(i: usize, n: usize) -> usize {
    if n == 1 {
        0
    } else if i < n {
        i
    } else {
        let p = 2 * (n - 1);
        let m = i % p;
        if m < n { m } else { p - m }
    }
}

/// Tile geometry as OpenCV computes it: (tile width, tile height).
fn tile_size(w: usize, h: usize, p: &ClaheParams) -> (usize, usize) {
    let pw = if w.is_multiple_of(p.tiles_x) {
        w
    } else {
        w + p.tiles_x - w % p.tiles_x
    };
    let ph = if h.is_multiple_of(p.tiles_y) {
        h
    } else {
        h + p.tiles_y - h % p.tiles_y
    };
    (pw / p.tiles_x, ph / p.tiles_y)
}

/// Per-tile LUTs (float, unrounded: cumulative clipped histogram × 255 / area), from a bin
/// index per pixel (`bins`, each < 256).
fn tile_luts(bins: &[u8], w: usize, h: usize, p: &ClaheParams) -> Vec<[f32; BINS]> {
    let (tw, th) = tile_size(w, h, p);
    let area = tw * th;
    let clip_abs = if p.clip > 0.0 {
        ((p.clip as f64 * area as f64 / BINS as f64) as usize).max(1)
    } else {
        0
    };
    let lut_scale = (BINS - 1) as f32 / area as f32;
    (0..p.tiles_x * p.tiles_y)
        .into_par_iter()
        .map(|t| {
            let (tx, ty) = (t % p.tiles_x, t / p.tiles_x);
            let mut hist = [0usize; BINS];
            for yy in ty * th..(ty + 1) * th {
                let y = reflect101(yy, h);
                let row = &bins[y * w..(y + 1) * w];
                let x0 = tx * tw;
                if x0 + tw <= w {
                    for &b in &row[x0..x0 + tw] {
                        hist[b as usize] += 1;
                    }
                } else {
                    for xx in x0..x0 + tw {
                        hist[row[reflect101(xx, w)] as usize] += 1;
                    }
                }
            }
            if clip_abs > 0 {
                let mut clipped = 0usize;
                for v in hist.iter_mut() {
                    if *v > clip_abs {
                        clipped += *v - clip_abs;
                        *v = clip_abs;
                    }
                }
                let batch = clipped / BINS;
                let mut residual = clipped - batch * BINS;
                for v in hist.iter_mut() {
                    *v += batch;
                }
                if let Some(step) = BINS.checked_div(residual) {
                    let step = step.max(1);
                    let mut i = 0;
                    while i < BINS && residual > 0 {
                        hist[i] += 1;
                        i += step;
                        residual -= 1;
                    }
                }
            }
            let mut lut = [0.0f32; BINS];
            let mut sum = 0usize;
            for i in 0..BINS {
                sum += hist[i];
                lut[i] = sum as f32 * lut_scale;
            }
            lut
        })
        .collect()
}

/// Interpolation weights along one axis: for each coordinate, (tile 1, tile 2, weight of 2).
fn axis_weights(n: usize, tile: usize, tiles: usize) -> Vec<(usize, usize, f32)> {
    let inv = 1.0f32 / tile as f32;
    (0..n)
        .map(|i| {
            let f = i as f32 * inv - 0.5;
            let t1 = f.floor() as i64;
            let a = f - t1 as f32;
            let t2 = t1 + 1;
            (t1.max(0) as usize, (t2.min(tiles as i64 - 1)) as usize, a)
        })
        .collect()
}

/// OpenCV's CLAHE of an 8-bit plane, bit for bit (`cv::createCLAHE(clip, (tx, ty))->apply`).
pub fn clahe_u8(src: &[u8], w: usize, h: usize, p: &ClaheParams) -> Vec<u8> {
    assert_eq!(src.len(), w * h);
    let luts = tile_luts(src, w, h, p);
    // OpenCV rounds the LUT to 8 bits (cvRound: half to even).
    let luts: Vec<[f32; BINS]> = luts
        .iter()
        .map(|l| l.map(|v| (v.round_ties_even()).clamp(0.0, 255.0)))
        .collect();
    let (tw, th) = tile_size(w, h, p);
    let xs = axis_weights(w, tw, p.tiles_x);
    let ys = axis_weights(h, th, p.tiles_y);
    let mut out = cleared_plane::<u8>(w * h);
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let (ty1, ty2, ya) = ys[y];
        let ya1 = 1.0 - ya;
        for (x, o) in row.iter_mut().enumerate() {
            let (tx1, tx2, xa) = xs[x];
            let xa1 = 1.0 - xa;
            let v = src[y * w + x] as usize;
            let l11 = luts[ty1 * p.tiles_x + tx1][v];
            let l12 = luts[ty1 * p.tiles_x + tx2][v];
            let l21 = luts[ty2 * p.tiles_x + tx1][v];
            let l22 = luts[ty2 * p.tiles_x + tx2][v];
            let res = (l11 * xa1 + l12 * xa) * ya1 + (l21 * xa1 + l22 * xa) * ya;
            *o = res.round_ties_even().clamp(0.0, 255.0) as u8;
        }
    });
    out
}

/// CLAHE of a float plane of values in [0, 255] (OpenCV's 8-bit scale): histograms of the
/// rounded values, LUTs in float, linear between bins. Returns values in [0, 255].
pub fn clahe_f32(v: &[f32], w: usize, h: usize, p: &ClaheParams) -> Vec<f32> {
    let bins: Vec<u8> = v
        .par_iter()
        .map(|&x| small_int(round_nonneg(x.clamp(0.0, 255.0))) as u8)
        .collect();
    let luts = tile_luts(&bins, w, h, p);
    let mut out = cleared_plane::<f32>(w * h);
    apply_luts(v, w, h, p, &luts, |_, _, val| val, &mut out);
    out
}

/// Interpolates the tile LUTs at each value of `v` and hands (index, original, new) to `emit`.
fn apply_luts<E>(v: &[f32], w: usize, h: usize, p: &ClaheParams, luts: &[[f32; BINS]], emit: E, out: &mut [f32])
where
    E: Fn(usize, f32, f32) -> f32 + Sync,
{
    let (tw, th) = tile_size(w, h, p);
    let xs = axis_weights(w, tw, p.tiles_x);
    let ys = axis_weights(h, th, p.tiles_y);
    out.par_chunks_mut(w).enumerate().for_each_init(
        || vec![[0.0f32; BINS]; p.tiles_x],
        |rowluts, (y, row)| {
            // The vertical blend is the same for the whole row: blend each tile column's two
            // LUTs once, then each pixel blends two LUTs horizontally.
            let (ty1, ty2, ya) = ys[y];
            let ya1 = 1.0 - ya;
            for (tx, rl) in rowluts.iter_mut().enumerate() {
                let (l1, l2) = (&luts[ty1 * p.tiles_x + tx], &luts[ty2 * p.tiles_x + tx]);
                for b in 0..BINS {
                    rl[b] = l1[b] * ya1 + l2[b] * ya;
                }
            }
            for (x, o) in row.iter_mut().enumerate() {
                let (tx1, tx2, xa) = xs[x];
                let val = v[y * w + x].clamp(0.0, 255.0);
                let i0 = (val as usize).min(BINS - 2);
                let f = val - i0 as f32;
                let look = |l: &[f32; BINS]| l[i0] + (l[i0 + 1] - l[i0]) * f;
                let res = look(&rowluts[tx1]) * (1.0 - xa) + look(&rowluts[tx2]) * xa;
                *o = emit(y * w + x, val, res);
            }
        },
    );
}

const XN: f32 = 0.95047;
const ZN: f32 = 1.08883;
const EPS_LAB: f32 = 216.0 / 24389.0;
const KAPPA_LAB: f32 = 24389.0 / 27.0;

/// CIELAB's f, branch-free (both sides computed, one selected) so loops over it vectorise.
#[inline(always)]
fn lab_f(t: f32) -> f32 {
    let c = fast_cbrt_nodiv(t);
    let l = (KAPPA_LAB * t + 16.0) * (1.0 / 116.0);
    if t > EPS_LAB { c } else { l }
}

#[inline(always)]
fn lab_finv(f: f32) -> f32 {
    let f3 = f * f * f;
    let l = (116.0 * f - 16.0) * (1.0 / KAPPA_LAB);
    if f3 > EPS_LAB { f3 } else { l }
}

/// CLAHE on L* of linear sRGB (D65), a* and b* kept. Returns R, G, B.
///
/// Two passes over the image: the first keeps only the 8-bit bin of each pixel's L* (for the
/// tile histograms); the second recomputes L*, interpolates the tile LUTs and converts back,
/// row by row, with the per-pixel colour conversions in vectorisable loops and the LUT look-ups
/// in a loop of their own. Bins and LUT indices are taken with exact float floor/round
/// ([`crate::util::floor_small`], [`crate::util::round_nonneg`]) rather than `f32::round`
/// (a library call on x86-64 without SSE4.1) and saturating `as` conversions, which keep those
/// loops from vectorising; the results are the same. Both passes run row by row under
/// [`crate::util::dispatch`] (AVX-512 or AVX2 where the CPU has it; the same bits on every path
/// and at any thread count).
pub fn clahe_lab(rgb: [&[f32]; 3], w: usize, h: usize, p: &ClaheParams) -> [Vec<f32>; 3] {
    let n = w * h;
    let fwd = turbid_core::color::LINEAR_SRGB_TO_XYZ.to_cols_array();
    let mut bins = cleared_plane::<u8>(n);
    bins.par_chunks_mut(w).enumerate().for_each(|(y, bc)| {
        let s = y * w..(y + 1) * w;
        dispatch(BinRow {
            rgb: [&rgb[0][s.clone()], &rgb[1][s.clone()], &rgb[2][s]],
            fwd: &fwd,
            out: bc,
        })
    });
    let luts = tile_luts(&bins, w, h, p);
    drop(bins);
    let (tw, th) = tile_size(w, h, p);
    let xs = axis_weights(w, tw, p.tiles_x);
    let ys = axis_weights(h, th, p.tiles_y);
    // Runs of columns between the same two tile centres: (first, end, tile 1, tile 2).
    let mut segs: Vec<(usize, usize, usize, usize)> = Vec::new();
    for (x, &(t1, t2, _)) in xs.iter().enumerate() {
        match segs.last_mut() {
            Some(sg) if sg.2 == t1 && sg.3 == t2 => sg.1 = x + 1,
            _ => segs.push((x, x + 1, t1, t2)),
        }
    }
    let xa: Vec<f32> = xs.iter().map(|t| t.2).collect();
    let m = turbid_core::color::XYZ_TO_LINEAR_SRGB.to_cols_array();
    let mut out = [(); 3].map(|_| cleared_plane::<f32>(n));
    let [o0, o1, o2] = &mut out;
    o0.par_chunks_mut(w)
        .zip(o1.par_chunks_mut(w))
        .zip(o2.par_chunks_mut(w))
        .enumerate()
        .for_each_init(
            || LabRowScratch {
                rowluts: vec![[[0.0f32; 2]; BINS]; p.tiles_x],
                f: [(); 4].map(|_| vec![0.0f32; w]),
                g: [(); 2].map(|_| vec![[0.0f32; 2]; w]),
                ix: vec![0u32; w],
            },
            |scratch, (y, ((c0, c1), c2))| {
                let s = y * w..(y + 1) * w;
                dispatch(LabRow {
                    rgb: [&rgb[0][s.clone()], &rgb[1][s.clone()], &rgb[2][s]],
                    fwd: &fwd,
                    m: &m,
                    luts: &luts,
                    tiles_x: p.tiles_x,
                    yw: ys[y],
                    segs: &segs,
                    xa: &xa,
                    scratch,
                    out: [c0, c1, c2],
                })
            },
        );
    out
}

/// Pass 1 of [`clahe_lab`] over one row: the 8-bit bin of each pixel's L*, for [`dispatch`].
struct BinRow<'a> {
    rgb: [&'a [f32]; 3],
    fwd: &'a [f32; 9],
    out: &'a mut [u8],
}

impl pulp::WithSimd for BinRow<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let (fwd, bc) = (self.fwd, self.out);
        let w = bc.len();
        let [pr, pg, pb] = self.rgb.map(|p| &p[..w]);
        for x in 0..w {
            let yy = fwd[1] * pr[x] + fwd[4] * pg[x] + fwd[7] * pb[x];
            // L* on OpenCV's 8-bit scale (L · 255/100).
            let v = (116.0 * lab_f(yy) - 16.0) * 2.55;
            bc[x] = small_int(round_nonneg(v.clamp(0.0, 255.0))) as u8;
        }
    }
}

/// Per-task scratch rows of [`LabRow`].
struct LabRowScratch {
    /// The row's LUT of each tile column, entry i holding bins i and i + 1 (the last bin
    /// repeated), so one 8-byte load fetches both.
    rowluts: Vec<[[f32; 2]; BINS]>,
    /// f_x, f_y, f_z and L* (then its fraction between bins, then the new L*).
    f: [Vec<f32>; 4],
    /// The two LUT entry pairs of each pixel (tile 1, tile 2).
    g: [Vec<[f32; 2]>; 2],
    /// The bin of each pixel.
    ix: Vec<u32>,
}

/// Pass 2 of [`clahe_lab`] over one row, for [`dispatch`].
struct LabRow<'a> {
    rgb: [&'a [f32]; 3],
    fwd: &'a [f32; 9],
    m: &'a [f32; 9],
    luts: &'a [[f32; BINS]],
    tiles_x: usize,
    /// The row's (tile 1, tile 2, weight of 2).
    yw: (usize, usize, f32),
    segs: &'a [(usize, usize, usize, usize)],
    xa: &'a [f32],
    scratch: &'a mut LabRowScratch,
    out: [&'a mut [f32]; 3],
}

impl pulp::WithSimd for LabRow<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let LabRow {
            rgb,
            fwd,
            m,
            luts,
            tiles_x,
            yw: (ty1, ty2, ya),
            segs,
            xa,
            scratch,
            out: [c0, c1, c2],
        } = self;
        let w = c0.len();
        let (c1, c2) = (&mut c1[..w], &mut c2[..w]);
        let [pr, pg, pb] = rgb.map(|p| &p[..w]);
        let LabRowScratch {
            rowluts,
            f: [fx, fy, fz, lv],
            g: [ga, gb],
            ix,
        } = scratch;
        let (fx, fy, fz, lv) = (&mut fx[..w], &mut fy[..w], &mut fz[..w], &mut lv[..w]);
        let ix = &mut ix[..w];
        // f_x, f_y, f_z, L* (8-bit scale, clamped to the LUT), its bin and fraction.
        for x in 0..w {
            let (r, g, b) = (pr[x], pg[x], pb[x]);
            let xx = fwd[0] * r + fwd[3] * g + fwd[6] * b;
            let yy = fwd[1] * r + fwd[4] * g + fwd[7] * b;
            let zz = fwd[2] * r + fwd[5] * g + fwd[8] * b;
            fx[x] = lab_f(xx * (1.0 / XN));
            fy[x] = lab_f(yy);
            fz[x] = lab_f(zz * (1.0 / ZN));
            let val = ((116.0 * fy[x] - 16.0) * 2.55).clamp(0.0, 255.0);
            let i0 = floor_small(val).min((BINS - 2) as f32);
            ix[x] = small_int(i0);
            lv[x] = val - i0;
        }
        // The vertical blend is the same for the whole row: blend each tile column's two LUTs
        // once, then each pixel blends two LUTs horizontally.
        let ya1 = 1.0 - ya;
        for (tx, rl) in rowluts.iter_mut().enumerate() {
            let (l1, l2) = (&luts[ty1 * tiles_x + tx], &luts[ty2 * tiles_x + tx]);
            let mut blend = [0.0f32; BINS + 1];
            for b in 0..BINS {
                blend[b] = l1[b] * ya1 + l2[b] * ya;
            }
            blend[BINS] = blend[BINS - 1];
            for b in 0..BINS {
                rl[b] = [blend[b], blend[b + 1]];
            }
        }
        // The look-ups alone (scalar), run by run of the same two tiles.
        for &(x0, x1, t1, t2) in segs {
            let (l1, l2) = (&rowluts[t1], &rowluts[t2]);
            let it = ix[x0..x1].iter().zip(&mut ga[x0..x1]).zip(&mut gb[x0..x1]);
            for ((&i, a), b) in it {
                let i = (i & 0xff) as usize;
                *a = l1[i];
                *b = l2[i];
            }
        }
        // The interpolation (vectorised): linear between bins, then between tiles.
        let (ga, gb, xa) = (&ga[..w], &gb[..w], &xa[..w]);
        for x in 0..w {
            let f = lv[x];
            let a = ga[x][0] + (ga[x][1] - ga[x][0]) * f;
            let b = gb[x][0] + (gb[x][1] - gb[x][0]) * f;
            lv[x] = a + (b - a) * xa[x];
        }
        // Back to RGB with a*, b* kept: f_x and f_z move with f_y.
        for x in 0..w {
            let fy_new = (lv[x] * (1.0 / 2.55) + 16.0) * (1.0 / 116.0);
            let d = fy_new - fy[x];
            let (xn, yn, zn) = (XN * lab_finv(fx[x] + d), lab_finv(fy_new), ZN * lab_finv(fz[x] + d));
            c0[x] = m[0] * xn + m[3] * yn + m[6] * zn;
            c1[x] = m[1] * xn + m[4] * yn + m[7] * zn;
            c2[x] = m[2] * xn + m[5] * yn + m[8] * zn;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::Rng;

    #[test]
    fn float_clahe_matches_8_bit_clahe_on_integer_input() {
        let (w, h) = (53, 41);
        let mut rng = Rng::new(5);
        let src: Vec<u8> = (0..w * h)
            .map(|i| (((i % w) as f32 * 2.0 + rng.f32() * 60.0) as usize).min(255) as u8)
            .collect();
        let p = ClaheParams::default();
        let a = clahe_u8(&src, w, h, &p);
        let f: Vec<f32> = src.iter().map(|&v| v as f32).collect();
        let b = clahe_f32(&f, w, h, &p);
        for i in 0..w * h {
            assert!((a[i] as f32 - b[i]).abs() <= 1.0, "{i}: {} vs {}", a[i], b[i]);
        }
    }

    #[test]
    fn clahe_lab_keeps_chroma_and_raises_contrast() {
        let (w, h) = (64, 64);
        let mut rng = Rng::new(8);
        // Low-contrast bluish image.
        let base: Vec<f32> = (0..w * h).map(|_| 0.2 + 0.05 * rng.f32()).collect();
        let rgb = [
            base.iter().map(|v| v * 0.5).collect::<Vec<_>>(),
            base.clone(),
            base.iter().map(|v| v * 1.2).collect::<Vec<_>>(),
        ];
        let out = clahe_lab([&rgb[0], &rgb[1], &rgb[2]], w, h, &ClaheParams::default());
        let std = |p: &[f32]| {
            let m = p.iter().sum::<f32>() / p.len() as f32;
            (p.iter().map(|v| (v - m).powi(2)).sum::<f32>() / p.len() as f32).sqrt()
        };
        assert!(std(&out[1]) > 2.0 * std(&rgb[1]));
        for i in (0..w * h).step_by(97) {
            let a = turbid_core::color::linear_srgb_to_lab(glam_vec(rgb[0][i], rgb[1][i], rgb[2][i]));
            let b = turbid_core::color::linear_srgb_to_lab(glam_vec(out[0][i], out[1][i], out[2][i]));
            assert!((a[1] - b[1]).abs() < 0.05 && (a[2] - b[2]).abs() < 0.05, "{a:?} {b:?}");
        }
    }

    fn glam_vec(r: f32, g: f32, b: f32) -> glam::Vec3 {
        glam::Vec3::new(r, g, b)
    }

    /// The same output, bit for bit, on the baseline and the dispatched (AVX-512 or AVX2) paths
    /// and at 1 and 3 threads.
    #[test]
    fn clahe_lab_identical_on_every_path() {
        let (w, h) = (203, 157);
        let j = crate::synth::natural_texture(w, h, 0.4, 6);
        let rgb = [j[0].as_slice(), j[1].as_slice(), j[2].as_slice()];
        let p = ClaheParams::default();
        let runs = crate::util::on_every_path(|| clahe_lab(rgb, w, h, &p));
        for r in &runs[1..] {
            assert!(*r == runs[0]);
        }
    }
}
