//! The guided filter (K. He, J. Sun, X. Tang, "Guided Image Filtering", ECCV 2010 and IEEE TPAMI
//! 35(6), 2013), in O(1) per pixel with box filters.
//!
//! In each (2r+1)² window ω_k the output is a linear function of the guide, q = a_k·I + b_k, with
//! a_k = cov_k(I, p) / (var_k(I) + ε) and b_k = p̄_k − a_k·Ī_k; the per-pixel output averages the
//! coefficients of every window covering the pixel: q_i = ā_i·I_i + b̄_i (Algorithm 1 of the
//! TPAMI paper). With a colour guide, a_k is a 3-vector: a_k = (Σ_k + εU)⁻¹ cov_k(I, p) (Eq. 14).
//! Windows are clipped at the borders, as in the authors' MATLAB code (`boxfilter(·)./N`).
//!
//! Both versions make two streaming passes ([`crate::box_filter`]): the first box-filters I, p,
//! I·p and I·I (computed row by row, never stored) and turns their means into a, b; the second
//! box-filters a, b and forms q.

use rayon::prelude::*;

use crate::box_filter::stream_box;

/// Guided filter of `p` with a one-channel guide `guide` (both `w` × `h`), radius `r`,
/// regularisation `eps`.
pub fn guided_filter_gray(guide: &[f32], p: &[f32], w: usize, h: usize, r: usize, eps: f32) -> Vec<f32> {
    guided_filter_gray_with(w, h, r, eps, |y, gi, pi| {
        gi.copy_from_slice(&guide[y * w..(y + 1) * w]);
        pi.copy_from_slice(&p[y * w..(y + 1) * w]);
    })
}

/// [`guided_filter_gray`] whose guide and input rows `fill(y, guide_row, p_row)` writes.
pub fn guided_filter_gray_with<F>(w: usize, h: usize, r: usize, eps: f32, fill: F) -> Vec<f32>
where
    F: Fn(usize, &mut [f32], &mut [f32]) + Sync,
{
    let mut q = vec![0.0f32; w * h];
    let fill = &fill;
    gray_mean_coefficients(w, h, r, eps, fill, &mut [&mut q], |y, m, outs| {
        let mut gr = vec![0.0f32; w];
        let mut pr = vec![0.0f32; w];
        fill(y, &mut gr, &mut pr);
        for ((o, (&a, &b)), &g) in outs[0].iter_mut().zip(m[0].iter().zip(m[1])).zip(&gr) {
            *o = a * g + b;
        }
    });
    q
}

/// The two passes of the one-channel guided filter: box means of I, p, I·I, I·p give a, b per
/// window (Eqs. 5–6 of the TPAMI paper); their box means ā, b̄ for each output row are handed to
/// `emit(y, [ā, b̄], outs)`.
fn gray_mean_coefficients<F, E>(w: usize, h: usize, r: usize, eps: f32, fill: &F, planes: &mut [&mut [f32]], emit: E)
where
    F: Fn(usize, &mut [f32], &mut [f32]) + Sync,
    E: Fn(usize, &[&[f32]], &mut [&mut [f32]]) + Sync,
{
    let n = w * h;
    let mut a = vec![0.0f32; n];
    let mut b = vec![0.0f32; n];
    stream_box(
        w,
        h,
        r,
        4,
        &mut [&mut a, &mut b],
        |y, rows| {
            let [ri, rp, rii, rip] = rows else {
                unreachable!("four quantity rows")
            };
            fill(y, ri, rp);
            crate::util::dispatch(GrayProducts {
                guide: &ri[..w],
                p: &rp[..w],
                out: [&mut rii[..w], &mut rip[..w]],
            });
        },
        |_, m, outs| {
            let [ao, bo] = outs else {
                unreachable!("two coefficient planes")
            };
            crate::util::dispatch(GraySolve {
                m: std::array::from_fn(|i| &m[i][..w]),
                out: [&mut ao[..w], &mut bo[..w]],
                eps,
            });
        },
    );
    stream_box(
        w,
        h,
        r,
        2,
        planes,
        |y, rows| {
            rows[0].copy_from_slice(&a[y * w..(y + 1) * w]);
            rows[1].copy_from_slice(&b[y * w..(y + 1) * w]);
        },
        emit,
    );
}

/// Guided filter of `p` with a three-channel guide (`guide[c]` each `w` × `h`).
pub fn guided_filter_color(guide: [&[f32]; 3], p: &[f32], w: usize, h: usize, r: usize, eps: f32) -> Vec<f32> {
    guided_filter_color_with(w, h, r, eps, |y, g, pr| {
        for c in 0..3 {
            g[c].copy_from_slice(&guide[c][y * w..(y + 1) * w]);
        }
        pr.copy_from_slice(&p[y * w..(y + 1) * w]);
    })
}

/// [`guided_filter_color`] whose guide rows (three) and input row `fill(y, guide_rows, p_row)` writes.
pub fn guided_filter_color_with<F>(w: usize, h: usize, r: usize, eps: f32, fill: F) -> Vec<f32>
where
    F: Fn(usize, &mut [Vec<f32>], &mut [f32]) + Sync,
{
    let mut q = vec![0.0f32; w * h];
    let fill = &fill;
    color_mean_coefficients(w, h, r, eps, fill, &mut [&mut q], |y, m, outs| {
        let mut g = vec![vec![0.0f32; w], vec![0.0f32; w], vec![0.0f32; w]];
        let mut pr = vec![0.0f32; w];
        fill(y, &mut g, &mut pr);
        let (g0, g1, g2) = (&g[0][..w], &g[1][..w], &g[2][..w]);
        let (m0, m1, m2, m3) = (&m[0][..w], &m[1][..w], &m[2][..w], &m[3][..w]);
        let o = &mut outs[0][..w];
        for x in 0..w {
            o[x] = m0[x] * g0[x] + m1[x] * g1[x] + m2[x] * g2[x] + m3[x];
        }
    });
    q
}

/// The two passes of the colour-guide guided filter: box means of I (3), p, I·p (3) and the
/// six distinct I_c·I_d give a = (Σ + εU)⁻¹ cov(I, p) and b per window (Eqs. 14–15); their box
/// means ā (3), b̄ for each output row are handed to `emit(y, [ā_R, ā_G, ā_B, b̄], outs)`.
fn color_mean_coefficients<F, E>(w: usize, h: usize, r: usize, eps: f32, fill: &F, planes: &mut [&mut [f32]], emit: E)
where
    F: Fn(usize, &mut [Vec<f32>], &mut [f32]) + Sync,
    E: Fn(usize, &[&[f32]], &mut [&mut [f32]]) + Sync,
{
    let n = w * h;
    let mut ar = vec![0.0f32; n];
    let mut ag = vec![0.0f32; n];
    let mut ab = vec![0.0f32; n];
    let mut b = vec![0.0f32; n];
    // Quantities: 0..3 I_c, 3 p, 4..7 I_c·p, 7..13 I_rr, I_rg, I_rb, I_gg, I_gb, I_bb.
    stream_box(
        w,
        h,
        r,
        13,
        &mut [&mut ar, &mut ag, &mut ab, &mut b],
        |y, rows| {
            let (g, rest) = rows.split_at_mut(3);
            let (pr, rest) = rest.split_at_mut(1);
            fill(y, g, &mut pr[0]);
            let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = rest else {
                unreachable!("nine product rows")
            };
            crate::util::dispatch(ColorProducts {
                guide: [&g[0][..w], &g[1][..w], &g[2][..w]],
                p: &pr[0][..w],
                out: [q0, q1, q2, q3, q4, q5, q6, q7, q8].map(|q| &mut q[..w]),
            });
        },
        |_, m, outs| {
            let [o0, o1, o2, o3] = outs else {
                unreachable!("four coefficient planes")
            };
            crate::util::dispatch(ColorSolve {
                m: std::array::from_fn(|i| &m[i][..w]),
                out: [&mut o0[..w], &mut o1[..w], &mut o2[..w], &mut o3[..w]],
                eps,
            });
        },
    );
    stream_box(
        w,
        h,
        r,
        4,
        planes,
        |y, rows| {
            let s = y * w..(y + 1) * w;
            rows[0].copy_from_slice(&ar[s.clone()]);
            rows[1].copy_from_slice(&ag[s.clone()]);
            rows[2].copy_from_slice(&ab[s.clone()]);
            rows[3].copy_from_slice(&b[s]);
        },
        emit,
    );
}

/// The product rows I·I and I·p of the grey guided filter's first pass, as a task compiled
/// once per instruction set.
struct GrayProducts<'a> {
    guide: &'a [f32],
    p: &'a [f32],
    out: [&'a mut [f32]; 2],
}

impl pulp::WithSimd for GrayProducts<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let [ii, ip] = self.out;
        let w = ii.len();
        let (ip, iv, pv) = (&mut ip[..w], &self.guide[..w], &self.p[..w]);
        for x in 0..w {
            ii[x] = iv[x] * iv[x];
            ip[x] = iv[x] * pv[x];
        }
    }
}

/// One row of the grey guided filter's coefficients from the window means of I, p, I·I, I·p:
/// a = cov(I, p)/(var(I) + ε), b = p̄ − a·Ī (Eqs. 5–6), as a task compiled once per
/// instruction set.
struct GraySolve<'a> {
    m: [&'a [f32]; 4],
    out: [&'a mut [f32]; 2],
    eps: f32,
}

impl pulp::WithSimd for GraySolve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let eps = self.eps;
        let [ao, bo] = self.out;
        let w = ao.len();
        let bo = &mut bo[..w];
        let [mi, mp, mii, mip] = self.m.map(|r| &r[..w]);
        for x in 0..w {
            let var = mii[x] - mi[x] * mi[x];
            let cov = mip[x] - mi[x] * mp[x];
            // var + ε > 0 in exact arithmetic; f32 cancellation of a huge mean can break it
            // (see the colour form): fall back to a = 0, b = p̄.
            let av = if var + eps > 0.0 { cov / (var + eps) } else { 0.0 };
            let av = if av.is_finite() { av } else { 0.0 };
            ao[x] = av;
            bo[x] = mp[x] - av * mi[x];
        }
    }
}

/// The nine product rows of the colour guided filter's first pass (I_c·p, then I_rr, I_rg,
/// I_rb, I_gg, I_gb, I_bb), as a task compiled once per instruction set.
struct ColorProducts<'a> {
    guide: [&'a [f32]; 3],
    p: &'a [f32],
    out: [&'a mut [f32]; 9],
}

impl pulp::WithSimd for ColorProducts<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let [ir, ig, ib] = self.guide;
        let w = ir.len();
        let (ig, ib, pv) = (&ig[..w], &ib[..w], &self.p[..w]);
        let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = self.out;
        let (q0, q1, q2, q3, q4) = (&mut q0[..w], &mut q1[..w], &mut q2[..w], &mut q3[..w], &mut q4[..w]);
        let (q5, q6, q7, q8) = (&mut q5[..w], &mut q6[..w], &mut q7[..w], &mut q8[..w]);
        for x in 0..w {
            q0[x] = ir[x] * pv[x];
            q1[x] = ig[x] * pv[x];
            q2[x] = ib[x] * pv[x];
            q3[x] = ir[x] * ir[x];
            q4[x] = ir[x] * ig[x];
            q5[x] = ir[x] * ib[x];
            q6[x] = ig[x] * ig[x];
            q7[x] = ig[x] * ib[x];
            q8[x] = ib[x] * ib[x];
        }
    }
}

/// One row of the colour guided filter's coefficients from the 13 window means (I_c, p,
/// I_c·p, the six I_c·I_d): a = (Σ + εU)⁻¹ cov(I, p) by cofactors, b = p̄ − a·Ī (Eqs. 14–15),
/// as a task compiled once per instruction set (IEEE operations only, so the same bits on
/// every one).
struct ColorSolve<'a> {
    m: [&'a [f32]; 13],
    out: [&'a mut [f32]; 4],
    eps: f32,
}

impl pulp::WithSimd for ColorSolve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let eps = self.eps;
        let [o0, o1, o2, o3] = self.out;
        let w = o0.len();
        let (o1, o2, o3) = (&mut o1[..w], &mut o2[..w], &mut o3[..w]);
        let m: [&[f32]; 13] = self.m.map(|r| &r[..w]);
        for x in 0..w {
            let (mr, mg, mb, mp) = (m[0][x], m[1][x], m[2][x], m[3][x]);
            let cr = m[4][x] - mr * mp;
            let cg = m[5][x] - mg * mp;
            let cb = m[6][x] - mb * mp;
            let srr = m[7][x] - mr * mr + eps;
            let srg = m[8][x] - mr * mg;
            let srb = m[9][x] - mr * mb;
            let sgg = m[10][x] - mg * mg + eps;
            let sgb = m[11][x] - mg * mb;
            let sbb = m[12][x] - mb * mb + eps;
            // Inverse of the symmetric 3×3 by cofactors.
            let i00 = sgg * sbb - sgb * sgb;
            let i01 = srb * sgb - srg * sbb;
            let i02 = srg * sgb - srb * sgg;
            let i11 = srr * sbb - srb * srb;
            let i12 = srb * srg - srr * sgb;
            let i22 = srr * sgg - srg * srg;
            let det = srr * i00 + srg * i01 + srb * i02;
            let inv = 1.0 / det;
            let a0 = (i00 * cr + i01 * cg + i02 * cb) * inv;
            let a1 = (i01 * cr + i11 * cg + i12 * cb) * inv;
            let a2 = (i02 * cr + i12 * cg + i22 * cb) * inv;
            // Σ + εI is positive definite, so det > 0 in exact arithmetic; with a guide of
            // very unequal values in one window (a firefly of 10⁴ among values near 1) the
            // f32 means lose the small eigenvalues and det can reach 0 or below. Such a
            // window falls back to a = 0, b = p̄ (the solution for ε → ∞) instead of
            // spreading ∞ and NaN through the second box filter's running sums. (Selects,
            // not a branch, so the loop vectorises.)
            let ok = det > 0.0 && (a0 + a1 + a2).is_finite();
            let (a0, a1, a2) = if ok { (a0, a1, a2) } else { (0.0, 0.0, 0.0) };
            o0[x] = a0;
            o1[x] = a1;
            o2[x] = a2;
            o3[x] = mp - a0 * mr - a1 * mg - a2 * mb;
        }
    }
}

/// Index of the full-resolution sample that low-resolution pixel `j` takes (nearest-neighbour
/// subsampling by `s`: the pixel nearest the centre of its s × s block, as MATLAB's
/// `imresize(·, 1/s, 'nearest')` in the authors' code picks).
#[inline]
fn sample_index(j: usize, s: usize, n: usize) -> usize {
    (j * s + s / 2).min(n - 1)
}

/// Linear-interpolation table from `nl` samples at j·s + ⌊s/2⌋ to `n` positions: for each
/// position, (lower sample, upper sample, weight of the upper), clamped at the ends.
fn upsample_table(n: usize, nl: usize, s: usize) -> Vec<(u32, u32, f32)> {
    (0..n)
        .map(|x| {
            let u = (x as f32 - (s / 2) as f32) / s as f32;
            let j0 = (u.floor().max(0.0) as usize).min(nl - 1);
            let j1 = (j0 + 1).min(nl - 1);
            let f = (u - j0 as f32).clamp(0.0, 1.0);
            (j0 as u32, j1 as u32, if j1 == j0 { 0.0 } else { f })
        })
        .collect()
}

/// Linear interpolation of the samples `t` (sample j at j·s + ⌊s/2⌋) to every position of
/// `out`, clamped at the ends: between samples j and j + 1 the s positions get
/// t_j + (t_(j+1) − t_j)·k/s, k = 0..s (a fixed pattern of weights, so the loop vectorises).
#[inline(always)]
fn upsample_line(t: &[f32], out: &mut [f32], s: usize) {
    let (n, nl, h) = (out.len(), t.len(), s / 2);
    let first = h.min(n);
    out[..first].fill(t[0]);
    let inv = 1.0 / s as f32;
    let mut x = first;
    let mut j0 = 0;
    if s == 4 {
        // The ratio of the defaults, unrolled: the same weights k/4 as the general loop.
        let full = ((n - first) / 4).min(nl - 1);
        for (o4, t2) in out[first..first + 4 * full].chunks_exact_mut(4).zip(t.windows(2)) {
            let (a, d) = (t2[0], t2[1] - t2[0]);
            o4[0] = a + d * 0.0;
            o4[1] = a + d * 0.25;
            o4[2] = a + d * 0.5;
            o4[3] = a + d * 0.75;
        }
        x = first + 4 * full;
        j0 = full;
    }
    for j in j0..nl - 1 {
        if x >= n {
            break;
        }
        let (a, d) = (t[j], t[j + 1] - t[j]);
        let end = (x + s).min(n);
        for (k, o) in out[x..end].iter_mut().enumerate() {
            *o = a + d * (k as f32 * inv);
        }
        x = end;
    }
    if x < n {
        out[x..].fill(t[nl - 1]);
    }
}

/// The fast guided filter (K. He, J. Sun, "Fast Guided Filter", arXiv:1505.00996, 2015): the
/// guide and the input are subsampled by `s` (nearest neighbour), the mean coefficients ā, b̄
/// are computed at the low resolution with radius r/s, upsampled bilinearly, and the output is
/// q = ā·I + b̄ with the full-resolution guide I. O(N/s²) for the box filters, O(N) for the
/// final combination. With s = 1 it is the exact guided filter.
///
/// The authors' code suggests s between r/4 and r; their examples use s = 4. The difference
/// from the exact filter is not bounded in general (it is an approximation of ā, b̄, which
/// are smooth: box means of box means); the tests state the difference observed on
/// dark-channel transmission maps.
#[derive(Clone, Debug)]
pub struct FastCoefficients {
    /// Subsampling ratio.
    pub s: usize,
    /// Full-resolution width.
    pub w: usize,
    /// Full-resolution height.
    pub h: usize,
    /// Low-resolution width ⌈w/s⌉.
    pub wl: usize,
    /// Low-resolution height ⌈h/s⌉.
    pub hl: usize,
    /// ā (one plane per guide channel), then b̄, at the low resolution.
    pub planes: Vec<Vec<f32>>,
    ys: Vec<(u32, u32, f32)>,
}

/// The radius at the low resolution: r/s rounded, at least 1.
pub fn subsampled_radius(r: usize, s: usize) -> usize {
    ((r as f64 / s.max(1) as f64).round() as usize).max(1)
}

impl FastCoefficients {
    /// Low-resolution size for a `w` × `h` image and ratio `s`.
    pub fn low_size(w: usize, h: usize, s: usize) -> (usize, usize) {
        (w.div_ceil(s.max(1)), h.div_ceil(s.max(1)))
    }

    /// The plane `src` (`w` × `h`) subsampled by `s` (nearest neighbour).
    pub fn subsample(src: &[f32], w: usize, h: usize, s: usize) -> Vec<f32> {
        let (wl, hl) = Self::low_size(w, h, s);
        let mut out = vec![0.0f32; wl * hl];
        out.par_chunks_mut(wl.max(1)).enumerate().for_each(|(j, row)| {
            let y = sample_index(j, s.max(1), h);
            Self::subsample_row(&src[y * w..(y + 1) * w], row, s);
        });
        out
    }

    /// One row `src` (`w` samples) subsampled by `s` into `out` (⌈w/s⌉ samples), as
    /// [`FastCoefficients::subsample`] samples each row.
    #[inline]
    pub fn subsample_row(src: &[f32], out: &mut [f32], s: usize) {
        let (w, s) = (src.len(), s.max(1));
        // Columns i with i·s + ⌊s/2⌋ inside the row; the rest take the last column.
        let inside = if w > s / 2 {
            ((w - 1 - s / 2) / s + 1).min(out.len())
        } else {
            0
        };
        let (head, tail) = out.split_at_mut(inside);
        if inside > 0 {
            for (o, &v) in head.iter_mut().zip(src[s / 2..].iter().step_by(s)) {
                *o = v;
            }
        }
        tail.fill(src[w - 1]);
    }

    /// Full-resolution sample index of low-resolution pixel (i, j): (x, y).
    pub fn sample_position(i: usize, j: usize, w: usize, h: usize, s: usize) -> (usize, usize) {
        (sample_index(i, s, w), sample_index(j, s, h))
    }

    fn new(w: usize, h: usize, s: usize, planes: Vec<Vec<f32>>) -> Self {
        let (wl, hl) = Self::low_size(w, h, s);
        Self {
            s,
            w,
            h,
            wl,
            hl,
            planes,
            ys: upsample_table(h, hl, s),
        }
    }

    /// Coefficients for a one-channel guide from the subsampled guide and input (each
    /// `wl` × `hl`, see [`FastCoefficients::subsample`]); `r` is the full-resolution radius.
    pub fn gray(guide_low: &[f32], p_low: &[f32], w: usize, h: usize, s: usize, r: usize, eps: f32) -> Self {
        let wl = Self::low_size(w, h, s).0;
        Self::gray_with(w, h, s, r, eps, |y, gi, pi| {
            gi.copy_from_slice(&guide_low[y * wl..(y + 1) * wl]);
            pi.copy_from_slice(&p_low[y * wl..(y + 1) * wl]);
        })
    }

    /// [`FastCoefficients::gray`] whose low-resolution guide and input rows `fill(j, guide_row,
    /// p_row)` writes.
    pub fn gray_with<F>(w: usize, h: usize, s: usize, r: usize, eps: f32, fill: F) -> Self
    where
        F: Fn(usize, &mut [f32], &mut [f32]) + Sync,
    {
        let (wl, hl) = Self::low_size(w, h, s);
        let mut a = vec![0.0f32; wl * hl];
        let mut b = vec![0.0f32; wl * hl];
        gray_mean_coefficients(
            wl,
            hl,
            subsampled_radius(r, s),
            eps,
            &fill,
            &mut [&mut a, &mut b],
            |_, m, o| {
                o[0].copy_from_slice(m[0]);
                o[1].copy_from_slice(m[1]);
            },
        );
        Self::new(w, h, s, vec![a, b])
    }

    /// Coefficients for a colour guide from the subsampled guide planes and input.
    pub fn color(guide_low: [&[f32]; 3], p_low: &[f32], w: usize, h: usize, s: usize, r: usize, eps: f32) -> Self {
        let wl = Self::low_size(w, h, s).0;
        Self::color_with(w, h, s, r, eps, |y, g, pi| {
            for c in 0..3 {
                g[c].copy_from_slice(&guide_low[c][y * wl..(y + 1) * wl]);
            }
            pi.copy_from_slice(&p_low[y * wl..(y + 1) * wl]);
        })
    }

    /// [`FastCoefficients::color`] whose low-resolution guide rows (three) and input row
    /// `fill(j, guide_rows, p_row)` writes.
    pub fn color_with<F>(w: usize, h: usize, s: usize, r: usize, eps: f32, fill: F) -> Self
    where
        F: Fn(usize, &mut [Vec<f32>], &mut [f32]) + Sync,
    {
        let (wl, hl) = Self::low_size(w, h, s);
        let mut planes: Vec<Vec<f32>> = (0..4).map(|_| vec![0.0f32; wl * hl]).collect();
        {
            let [p0, p1, p2, p3] = &mut planes[..] else {
                unreachable!("four planes")
            };
            color_mean_coefficients(
                wl,
                hl,
                subsampled_radius(r, s),
                eps,
                &fill,
                &mut [p0, p1, p2, p3],
                |_, m, o| {
                    for c in 0..4 {
                        o[c].copy_from_slice(m[c]);
                    }
                },
            );
        }
        Self::new(w, h, s, planes)
    }

    /// The upsampled coefficient rows at full-resolution row `y`: `rows[c]` (each `w` long) for
    /// every plane; `tmp` is scratch of one low-resolution row per plane.
    #[inline(always)]
    pub fn upsample_row(&self, y: usize, rows: &mut [Vec<f32>], tmp: &mut [Vec<f32>]) {
        let (j0, j1, fy) = self.ys[y];
        let (j0, j1) = (j0 as usize * self.wl, j1 as usize * self.wl);
        let gy = 1.0 - fy;
        for ((plane, row), t) in self.planes.iter().zip(rows.iter_mut()).zip(tmp.iter_mut()) {
            let t = &mut t[..self.wl];
            for ((tv, &a), &b) in t.iter_mut().zip(&plane[j0..j0 + self.wl]).zip(&plane[j1..j1 + self.wl]) {
                *tv = a * gy + b * fy;
            }
            upsample_line(t, &mut row[..self.w], self.s);
        }
    }

    /// Scratch for [`FastCoefficients::upsample_row`]: (rows, tmp).
    pub fn scratch(&self) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
        (
            self.planes.iter().map(|_| vec![0.0f32; self.w]).collect(),
            self.planes.iter().map(|_| vec![0.0f32; self.wl]).collect(),
        )
    }
}

/// The fast guided filter of `p` with a one-channel guide (see [`FastCoefficients`]).
pub fn fast_guided_filter_gray(guide: &[f32], p: &[f32], w: usize, h: usize, r: usize, eps: f32, s: usize) -> Vec<f32> {
    let gl = FastCoefficients::subsample(guide, w, h, s);
    let pl = FastCoefficients::subsample(p, w, h, s);
    let co = FastCoefficients::gray(&gl, &pl, w, h, s, r, eps);
    let mut q = vec![0.0f32; w * h];
    q.par_chunks_mut(w).enumerate().for_each_init(
        || co.scratch(),
        |(rows, tmp), (y, qr)| {
            co.upsample_row(y, rows, tmp);
            for ((o, (&a, &b)), &g) in qr
                .iter_mut()
                .zip(rows[0].iter().zip(&rows[1]))
                .zip(&guide[y * w..(y + 1) * w])
            {
                *o = a * g + b;
            }
        },
    );
    q
}

/// The fast guided filter of `p` with a three-channel guide (see [`FastCoefficients`]).
pub fn fast_guided_filter_color(
    guide: [&[f32]; 3],
    p: &[f32],
    w: usize,
    h: usize,
    r: usize,
    eps: f32,
    s: usize,
) -> Vec<f32> {
    let gl = guide.map(|g| FastCoefficients::subsample(g, w, h, s));
    let pl = FastCoefficients::subsample(p, w, h, s);
    let co = FastCoefficients::color([&gl[0], &gl[1], &gl[2]], &pl, w, h, s, r, eps);
    let mut q = vec![0.0f32; w * h];
    q.par_chunks_mut(w).enumerate().for_each_init(
        || co.scratch(),
        |(rows, tmp), (y, qr)| {
            co.upsample_row(y, rows, tmp);
            let s = y * w..(y + 1) * w;
            let (g0, g1, g2) = (&guide[0][s.clone()], &guide[1][s.clone()], &guide[2][s]);
            for x in 0..w {
                qr[x] = rows[0][x] * g0[x] + rows[1][x] * g1[x] + rows[2][x] * g2[x] + rows[3][x];
            }
        },
    );
    q
}

/// The definition in f64, for tests: windows summed pixel by pixel, one-channel guide.
pub fn guided_filter_gray_naive(guide: &[f32], p: &[f32], w: usize, h: usize, r: usize, eps: f64) -> Vec<f32> {
    let win = |x: usize, y: usize| {
        (
            x.saturating_sub(r),
            (x + r).min(w - 1),
            y.saturating_sub(r),
            (y + r).min(h - 1),
        )
    };
    let mut a = vec![0.0f64; w * h];
    let mut b = vec![0.0f64; w * h];
    for y in 0..h {
        for x in 0..w {
            let (x0, x1, y0, y1) = win(x, y);
            let (mut si, mut sp, mut sii, mut sip, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    let (iv, pv) = (guide[yy * w + xx] as f64, p[yy * w + xx] as f64);
                    si += iv;
                    sp += pv;
                    sii += iv * iv;
                    sip += iv * pv;
                    n += 1.0;
                }
            }
            let (mi, mp) = (si / n, sp / n);
            let av = (sip / n - mi * mp) / (sii / n - mi * mi + eps);
            a[y * w + x] = av;
            b[y * w + x] = mp - av * mi;
        }
    }
    let mut q = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (x0, x1, y0, y1) = win(x, y);
            let (mut sa, mut sb, mut n) = (0.0, 0.0, 0.0);
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    sa += a[yy * w + xx];
                    sb += b[yy * w + xx];
                    n += 1.0;
                }
            }
            q[y * w + x] = (sa / n * guide[y * w + x] as f64 + sb / n) as f32;
        }
    }
    q
}

/// The definition in f64, for tests: colour guide, the 3×3 system solved per window.
pub fn guided_filter_color_naive(guide: [&[f32]; 3], p: &[f32], w: usize, h: usize, r: usize, eps: f64) -> Vec<f32> {
    let win = |x: usize, y: usize| {
        (
            x.saturating_sub(r),
            (x + r).min(w - 1),
            y.saturating_sub(r),
            (y + r).min(h - 1),
        )
    };
    let mut coef = vec![[0.0f64; 4]; w * h];
    for y in 0..h {
        for x in 0..w {
            let (x0, x1, y0, y1) = win(x, y);
            let mut mi = [0.0f64; 3];
            let mut mp = 0.0;
            let mut mip = [0.0f64; 3];
            let mut mii = [[0.0f64; 3]; 3];
            let mut n = 0.0;
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    let i = yy * w + xx;
                    let iv = [guide[0][i] as f64, guide[1][i] as f64, guide[2][i] as f64];
                    let pv = p[i] as f64;
                    for c in 0..3 {
                        mi[c] += iv[c];
                        mip[c] += iv[c] * pv;
                        for d in 0..3 {
                            mii[c][d] += iv[c] * iv[d];
                        }
                    }
                    mp += pv;
                    n += 1.0;
                }
            }
            mp /= n;
            let mut s = [[0.0f64; 3]; 3];
            let mut cv = [0.0f64; 3];
            for c in 0..3 {
                mi[c] /= n;
            }
            for c in 0..3 {
                cv[c] = mip[c] / n - mi[c] * mp;
                for d in 0..3 {
                    s[c][d] = mii[c][d] / n - mi[c] * mi[d] + if c == d { eps } else { 0.0 };
                }
            }
            let a = solve3(s, cv);
            coef[y * w + x] = [a[0], a[1], a[2], mp - a[0] * mi[0] - a[1] * mi[1] - a[2] * mi[2]];
        }
    }
    let mut q = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (x0, x1, y0, y1) = win(x, y);
            let mut m = [0.0f64; 4];
            let mut n = 0.0;
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    for (mc, cc) in m.iter_mut().zip(coef[yy * w + xx]) {
                        *mc += cc;
                    }
                    n += 1.0;
                }
            }
            let i = y * w + x;
            q[i] =
                ((m[0] * guide[0][i] as f64 + m[1] * guide[1][i] as f64 + m[2] * guide[2][i] as f64 + m[3]) / n) as f32;
        }
    }
    q
}

/// Solves the 3×3 system `m · x = v` by Gaussian elimination with partial pivoting.
fn solve3(mut m: [[f64; 3]; 3], mut v: [f64; 3]) -> [f64; 3] {
    for c in 0..3 {
        let piv = (c + 1..3).fold(c, |best, r| if m[r][c].abs() > m[best][c].abs() { r } else { best });
        m.swap(c, piv);
        v.swap(c, piv);
        for rr in c + 1..3 {
            let f = m[rr][c] / m[c][c];
            for cc in c..3 {
                m[rr][cc] -= f * m[c][cc];
            }
            v[rr] -= f * v[c];
        }
    }
    let mut x = [0.0f64; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|k| m[c][k] * x[k]).sum();
        x[c] = (v[c] - s) / m[c][c];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::Rng;

    fn max_err(a: &[f32], b: &[f32]) -> f32 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
    }

    #[test]
    fn gray_guided_filter_equals_the_definition() {
        let mut rng = Rng::new(11);
        for &(w, h, r, eps) in &[
            (31, 17, 2, 1e-3f32),
            (40, 29, 5, 1e-2),
            (12, 33, 8, 1e-3),
            (7, 5, 10, 1e-1),
        ] {
            let g: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            let p: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            let fast = guided_filter_gray(&g, &p, w, h, r, eps);
            let slow = guided_filter_gray_naive(&g, &p, w, h, r, eps as f64);
            let e = max_err(&fast, &slow);
            assert!(e <= 1e-5, "{w}x{h} r={r} eps={eps}: {e}");
        }
    }

    #[test]
    fn color_guided_filter_equals_the_definition() {
        let mut rng = Rng::new(12);
        for &(w, h, r, eps) in &[(31, 17, 2, 1e-3f32), (25, 29, 6, 1e-2), (9, 14, 9, 1e-3)] {
            let gs: Vec<Vec<f32>> = (0..3).map(|_| (0..w * h).map(|_| rng.f32()).collect()).collect();
            let p: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
            let guide = [gs[0].as_slice(), gs[1].as_slice(), gs[2].as_slice()];
            let fast = guided_filter_color(guide, &p, w, h, r, eps);
            let slow = guided_filter_color_naive(guide, &p, w, h, r, eps as f64);
            let e = max_err(&fast, &slow);
            assert!(e <= 1e-5, "{w}x{h} r={r} eps={eps}: {e}");
        }
    }

    /// The unrolled s = 4 upsampling equals the general loop (and the clamped ends).
    #[test]
    fn upsampling_by_4_equals_the_general_loop() {
        let mut rng = Rng::new(14);
        for (nl, n) in [(1usize, 3usize), (5, 17), (5, 20), (6, 22), (480, 1920)] {
            let t: Vec<f32> = (0..nl).map(|_| rng.f32()).collect();
            let mut fast = vec![0.0f32; n];
            upsample_line(&t, &mut fast, 4);
            let slow: Vec<f32> = (0..n)
                .map(|x| {
                    let u = (x as f32 - 2.0) / 4.0;
                    let j0 = (u.floor().max(0.0) as usize).min(nl - 1);
                    let j1 = (j0 + 1).min(nl - 1);
                    let k = x as f32 - 2.0 - 4.0 * j0 as f32;
                    if u < 0.0 || j1 == j0 {
                        t[j0]
                    } else {
                        t[j0] + (t[j1] - t[j0]) * (k * 0.25)
                    }
                })
                .collect();
            assert_eq!(fast, slow, "nl={nl} n={n}");
        }
    }

    /// A row subsampled by `subsample_row` takes, at low-resolution column i, the sample
    /// `sample_index(i, s, w)` (clamped at the end of the row), for rows shorter than s/2,
    /// rows whose last samples clamp, and s = 1.
    #[test]
    fn subsample_row_takes_the_sample_index_of_each_column() {
        for w in 1usize..=23 {
            let src: Vec<f32> = (0..w).map(|x| x as f32 + 0.5).collect();
            for s in 1..=6 {
                let wl = w.div_ceil(s);
                let mut out = vec![f32::NAN; wl];
                FastCoefficients::subsample_row(&src, &mut out, s);
                let expect: Vec<f32> = (0..wl).map(|i| src[sample_index(i, s, w)]).collect();
                assert_eq!(out, expect, "w={w} s={s}");
            }
        }
    }

    /// With s = 1 the fast filter is the exact one (same passes, identity resampling).
    #[test]
    fn fast_guided_filter_at_s_1_is_the_exact_filter() {
        let mut rng = Rng::new(13);
        let (w, h, r, eps) = (37, 26, 4, 1e-3f32);
        let gs: Vec<Vec<f32>> = (0..3).map(|_| (0..w * h).map(|_| rng.f32()).collect()).collect();
        let p: Vec<f32> = (0..w * h).map(|_| rng.f32()).collect();
        let guide = [gs[0].as_slice(), gs[1].as_slice(), gs[2].as_slice()];
        assert_eq!(
            fast_guided_filter_color(guide, &p, w, h, r, eps, 1),
            guided_filter_color(guide, &p, w, h, r, eps)
        );
        assert_eq!(
            fast_guided_filter_gray(&gs[0], &p, w, h, r, eps, 1),
            guided_filter_gray(&gs[0], &p, w, h, r, eps)
        );
    }

    #[test]
    fn guided_filter_with_itself_as_guide_preserves_a_step_edge() {
        let (w, h) = (40, 10);
        let img: Vec<f32> = (0..w * h).map(|i| if i % w < 20 { 0.1 } else { 0.9 }).collect();
        let q = guided_filter_gray(&img, &img, w, h, 4, 1e-4);
        assert!((q[5 * w + 15] - 0.1).abs() < 0.01 && (q[5 * w + 24] - 0.9).abs() < 0.01);
    }
}
