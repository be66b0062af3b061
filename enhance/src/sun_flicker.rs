//! Sunlight-flicker removal for sequences (N. Gracias, S. Negahdaripour, L. Neumann, R. Prados,
//! R. Garcia, "A motion compensated filtering approach to remove sunlight flicker in shallow
//! water images", OCEANS 2008).
//!
//! Refracted sunlight makes moving caustics: a multiplicative, low-frequency illumination field
//! over a static scene. For each frame k:
//! 1. the neighbouring frames k − n … k + n (`window = n = 5`, ours) are registered onto frame k
//!    with the homographies (given, or estimated: see below) and resampled bilinearly;
//! 2. their per-pixel temporal median (over the frames that cover the pixel) estimates the
//!    flicker-free image, since each scene point sees the moving caustic at different phases;
//! 3. the difference image between frame k and the median — taken in the log domain, since the
//!    field is multiplicative (so it is the log of the ratio) — of the luminance is low-pass
//!    filtered to give the illumination field (three box passes of radius `radius = 2`, ours,
//!    ≈ a Gaussian of σ ≈ 2.4 px; the paper low-passes with a Gaussian). The median already
//!    removes the texture from the difference, so the filter only has to suppress resampling
//!    and median noise; a wider one also flattens the caustics it should remove (σ = 6 px keeps
//!    only 66% of a 45-px caustic);
//! 4. the field is divided out of every channel of frame k.
//!
//! # Homographies
//! `H[k]` (row-major 3×3) maps pixel coordinates of frame k (x right, y down, pixel centres at
//! (i + ½, j + ½), turbid-core's convention) to a common reference plane; frame j is brought onto
//! frame k by `H[j]⁻¹ · H[k]`. Without homographies, pure translations are estimated
//! ([`estimate_translations`]): coarse-to-fine block matching of consecutive frames on the
//! high-passed log-luminance (so the low-frequency flicker does not bias it), ±4 px per level
//! over a 4-level pyramid, then a parabolic sub-pixel refinement; the translations are chained
//! from frame 0.

use rayon::prelude::*;

use crate::box_filter::box_mean;
use crate::pyramid::{Plane, reduce};

/// A 3×3 homography, row-major.
pub type Homography = [f64; 9];

/// Parameters; see the module doc.
#[derive(Clone, Copy, Debug)]
pub struct FlickerParams {
    /// Frames each side of the current one in the temporal median.
    pub window: usize,
    /// Radius of the box passes of the low-pass filter.
    pub radius: usize,
}

impl Default for FlickerParams {
    fn default() -> Self {
        Self { window: 5, radius: 2 }
    }
}

/// Deflickered frames and the illumination fields removed (1 = none).
#[derive(Clone, Debug)]
pub struct FlickerResult {
    /// The frames, R, G, B each.
    pub frames: Vec<[Vec<f32>; 3]>,
    /// The multiplicative illumination field of each frame.
    pub fields: Vec<Vec<f32>>,
}

/// The identity homography.
pub const IDENTITY: Homography = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

/// A translation by (tx, ty).
pub fn translation(tx: f64, ty: f64) -> Homography {
    [1.0, 0.0, tx, 0.0, 1.0, ty, 0.0, 0.0, 1.0]
}

fn mul(a: &Homography, b: &Homography) -> Homography {
    let mut o = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            o[r * 3 + c] = (0..3).map(|k| a[r * 3 + k] * b[k * 3 + c]).sum();
        }
    }
    o
}

/// Inverse of a homography (None if singular).
pub fn invert(m: &Homography) -> Option<Homography> {
    let det =
        m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
    if det.abs() < 1e-15 || !det.is_finite() {
        return None;
    }
    let inv = [
        m[4] * m[8] - m[5] * m[7],
        m[2] * m[7] - m[1] * m[8],
        m[1] * m[5] - m[2] * m[4],
        m[5] * m[6] - m[3] * m[8],
        m[0] * m[8] - m[2] * m[6],
        m[2] * m[3] - m[0] * m[5],
        m[3] * m[7] - m[4] * m[6],
        m[1] * m[6] - m[0] * m[7],
        m[0] * m[4] - m[1] * m[3],
    ];
    Some(inv.map(|v| v / det))
}

/// Bilinear sample of a plane at continuous pixel coordinates (pixel centres at +0.5); None
/// outside.
#[inline]
fn sample(p: &[f32], w: usize, h: usize, x: f64, y: f64) -> Option<f32> {
    let (fx, fy) = (x - 0.5, y - 0.5);
    if fx < -1e-9 || fy < -1e-9 || fx > (w - 1) as f64 + 1e-9 || fy > (h - 1) as f64 + 1e-9 {
        return None;
    }
    let (x0, y0) = ((fx.floor() as usize).min(w - 1), (fy.floor() as usize).min(h - 1));
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (ax, ay) = ((fx - x0 as f64) as f32, (fy - y0 as f64) as f32);
    let top = p[y0 * w + x0] * (1.0 - ax) + p[y0 * w + x1] * ax;
    let bot = p[y1 * w + x0] * (1.0 - ax) + p[y1 * w + x1] * ax;
    Some(top * (1.0 - ay) + bot * ay)
}

/// Three box passes: ≈ Gaussian low-pass.
fn low_pass(d: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let a = box_mean(d, w, h, r);
    let b = box_mean(&a, w, h, r);
    box_mean(&b, w, h, r)
}

fn log_lum(rgb: [&[f32]; 3]) -> Vec<f32> {
    (0..rgb[0].len())
        .into_par_iter()
        .map(|i| (crate::util::luminance(rgb[0][i], rgb[1][i], rgb[2][i]).max(0.0) + 1e-4).ln())
        .collect()
}

/// Removes sunlight flicker from `frames` (each R, G, B of `w` × `h`) registered by `homs`
/// (one per frame).
pub fn remove_flicker(
    frames: &[[&[f32]; 3]],
    w: usize,
    h: usize,
    homs: &[Homography],
    p: &FlickerParams,
) -> FlickerResult {
    let nf = frames.len();
    assert_eq!(homs.len(), nf, "one homography per frame");
    let logs: Vec<Vec<f32>> = frames.par_iter().map(|f| log_lum(*f)).collect();
    let invs: Vec<Homography> = homs.iter().map(|m| invert(m).unwrap_or(IDENTITY)).collect();
    let mut out_frames = Vec::with_capacity(nf);
    let mut fields = Vec::with_capacity(nf);
    for k in 0..nf {
        let lo = k.saturating_sub(p.window);
        let hi = (k + p.window).min(nf - 1);
        let maps: Vec<Homography> = (lo..=hi).map(|j| mul(&invs[j], &homs[k])).collect();
        // Log-difference of frame k to the temporal median of the registered neighbours.
        let diff: Vec<f32> = (0..w * h)
            .into_par_iter()
            .map_init(
                || Vec::with_capacity(2 * p.window + 1),
                |vals, i| {
                    let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                    vals.clear();
                    for (m, j) in maps.iter().zip(lo..=hi) {
                        if j == k {
                            vals.push(logs[k][i]);
                            continue;
                        }
                        let zq = m[6] * x + m[7] * y + m[8];
                        let xq = (m[0] * x + m[1] * y + m[2]) / zq;
                        let yq = (m[3] * x + m[4] * y + m[5]) / zq;
                        if let Some(v) = sample(&logs[j], w, h, xq, yq) {
                            vals.push(v);
                        }
                    }
                    let mid = vals.len() / 2;
                    vals.select_nth_unstable_by(mid, f32::total_cmp);
                    let med = if vals.len() % 2 == 1 {
                        vals[mid]
                    } else {
                        let lower = vals[..mid].iter().copied().fold(f32::NEG_INFINITY, f32::max);
                        0.5 * (lower + vals[mid])
                    };
                    logs[k][i] - med
                },
            )
            .collect();
        let field_log = low_pass(&diff, w, h, p.radius);
        let inv_field: Vec<f32> = field_log.par_iter().map(|&v| (-v).exp()).collect();
        let f = frames[k];
        out_frames.push([0, 1, 2].map(|c| {
            f[c].par_iter()
                .zip(&inv_field)
                .map(|(a, b)| a * b)
                .collect::<Vec<f32>>()
        }));
        fields.push(field_log.iter().map(|&v| v.exp()).collect());
    }
    FlickerResult {
        frames: out_frames,
        fields,
    }
}

/// High-passed log-luminance used for matching.
fn match_image(rgb: [&[f32]; 3], w: usize, h: usize) -> Vec<f32> {
    let l = log_lum(rgb);
    let b = box_mean(&l, w, h, 4);
    l.iter().zip(&b).map(|(a, b)| a - b).collect()
}

/// Sum of squared differences of `a` and `b` shifted by (dx, dy) (b(x + d) vs a(x)), mean over
/// the overlap.
fn ssd(a: &Plane, b: &Plane, dx: i64, dy: i64) -> f64 {
    let (w, h) = (a.w as i64, a.h as i64);
    let (x0, x1) = (0.max(-dx), w.min(w - dx));
    let (y0, y1) = (0.max(-dy), h.min(h - dy));
    if x1 - x0 < 4 || y1 - y0 < 4 {
        return f64::INFINITY;
    }
    let mut s = 0.0f64;
    for y in y0..y1 {
        let ra = &a.data[(y * w) as usize..((y + 1) * w) as usize];
        let rb = &b.data[((y + dy) * w) as usize..((y + dy + 1) * w) as usize];
        for x in x0..x1 {
            let d = (ra[x as usize] - rb[(x + dx) as usize]) as f64;
            s += d * d;
        }
    }
    s / ((x1 - x0) * (y1 - y0)) as f64
}

/// The translation t with frame_b(x + t) ≈ frame_a(x), coarse to fine.
pub fn estimate_translation(a: [&[f32]; 3], b: [&[f32]; 3], w: usize, h: usize) -> (f64, f64) {
    let mut pa = vec![Plane {
        w,
        h,
        data: match_image(a, w, h),
    }];
    let mut pb = vec![Plane {
        w,
        h,
        data: match_image(b, w, h),
    }];
    while let (Some(la), Some(lb)) = (pa.last(), pb.last()) {
        if pa.len() >= 4 || la.w < 32 || la.h < 32 {
            break;
        }
        let (na, nb) = (reduce(la), reduce(lb));
        pa.push(na);
        pb.push(nb);
    }
    let (mut dx, mut dy) = (0i64, 0i64);
    for lvl in (0..pa.len()).rev() {
        let (cx, cy) = (dx, dy);
        let mut best = (f64::INFINITY, cx, cy);
        for sy in -4..=4 {
            for sx in -4..=4 {
                let c = ssd(&pa[lvl], &pb[lvl], cx + sx, cy + sy);
                if c < best.0 {
                    best = (c, cx + sx, cy + sy);
                }
            }
        }
        dx = best.1;
        dy = best.2;
        if lvl > 0 {
            dx *= 2;
            dy *= 2;
        }
    }
    // Parabolic sub-pixel refinement at the finest level.
    let c0 = ssd(&pa[0], &pb[0], dx, dy);
    let sub = |cm: f64, cp: f64| {
        let den = cm - 2.0 * c0 + cp;
        if den > 1e-12 && cm.is_finite() && cp.is_finite() {
            (0.5 * (cm - cp) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    };
    let fx = sub(ssd(&pa[0], &pb[0], dx - 1, dy), ssd(&pa[0], &pb[0], dx + 1, dy));
    let fy = sub(ssd(&pa[0], &pb[0], dx, dy - 1), ssd(&pa[0], &pb[0], dx, dy + 1));
    (dx as f64 + fx, dy as f64 + fy)
}

/// Homographies (translations) of each frame to frame 0's coordinates, estimated from
/// consecutive pairs.
pub fn estimate_translations(frames: &[[&[f32]; 3]], w: usize, h: usize) -> Vec<Homography> {
    let steps: Vec<(f64, f64)> = (1..frames.len())
        .into_par_iter()
        .map(|k| estimate_translation(frames[k - 1], frames[k], w, h))
        .collect();
    let mut out = vec![IDENTITY];
    let (mut tx, mut ty) = (0.0, 0.0);
    for (sx, sy) in steps {
        // frame_k(x + s) = frame_{k−1}(x): a point at x in frame k − 1 is at x + s in frame k,
        // so frame k's pixel u maps to frame k−1's u − s, and to the reference by the chain.
        tx -= sx;
        ty -= sy;
        out.push(translation(tx, ty));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{natural_texture, psnr};

    type Frames = Vec<[Vec<f32>; 3]>;

    /// A static textured plane seen by a translating camera under a moving caustic field:
    /// (flickering frames, flicker-free frames, offset of each frame in the texture).
    pub(crate) fn flicker_sequence(nf: usize, w: usize, h: usize) -> (Frames, Frames, Vec<(f64, f64)>) {
        let (cw, ch) = (w + 3 * nf + 8, h + 2 * nf + 8);
        let tex = natural_texture(cw, ch, 0.4, 77);
        let mut frames = Vec::new();
        let mut truth = Vec::new();
        let mut offs = Vec::new();
        for k in 0..nf {
            let (ox, oy) = (2 + 3 * k, 3 + 2 * k);
            offs.push((ox as f64, oy as f64));
            let t = k as f32;
            let mut f = [vec![0.0; w * h], vec![0.0; w * h], vec![0.0; w * h]];
            let mut tr = [vec![0.0; w * h], vec![0.0; w * h], vec![0.0; w * h]];
            for y in 0..h {
                for x in 0..w {
                    let (u, v) = ((x + ox) as f32, (y + oy) as f32);
                    // Caustics: two travelling waves, wavelength ~50 px, fast phase drift.
                    let field = 1.0
                        + 0.25 * ((u * 0.7 + v * 0.7) * std::f32::consts::TAU / 50.0 + 1.9 * t).sin()
                        + 0.20 * ((u * -0.5 + v * 0.86) * std::f32::consts::TAU / 43.0 + 2.6 * t).sin();
                    for c in 0..3 {
                        let j = tex[c][(y + oy) * cw + x + ox];
                        tr[c][y * w + x] = j;
                        f[c][y * w + x] = j * field;
                    }
                }
            }
            frames.push(f);
            truth.push(tr);
            offs.last().unwrap();
        }
        (frames, truth, offs)
    }

    /// Mean over the points seen in every frame of the temporal std of luminance.
    fn flicker(frames: &[[Vec<f32>; 3]], offs: &[(f64, f64)], w: usize, h: usize) -> f64 {
        let (mut s, mut n) = (0.0, 0);
        let maxo = offs.last().unwrap();
        for v in (maxo.1 as usize)..(h + offs[0].1 as usize) {
            for u in (maxo.0 as usize)..(w + offs[0].0 as usize) {
                let vals: Vec<f64> = frames
                    .iter()
                    .zip(offs)
                    .map(|(f, o)| {
                        let i = (v - o.1 as usize) * w + (u - o.0 as usize);
                        crate::util::luminance(f[0][i], f[1][i], f[2][i]) as f64
                    })
                    .collect();
                let m = vals.iter().sum::<f64>() / vals.len() as f64;
                s += (vals.iter().map(|x| (x - m).powi(2)).sum::<f64>() / vals.len() as f64).sqrt();
                n += 1;
            }
        }
        s / n as f64
    }

    /// 12 frames, 96×80, translating 3 px right and 2 px down a frame, two travelling caustic
    /// waves (±25% and ±20%, 50 and 43 px): the temporal std of registered luminance drops ≥ 5×
    /// (observed 9.9×) and the frames match the flicker-free truth at PSNR > 31 dB (observed
    /// 33.6 dB, from 20.8 dB).
    #[test]
    fn flicker_removal_reduces_temporal_std_and_keeps_texture() {
        let (nf, w, h) = (12, 96, 80);
        let (frames, truth, offs) = flicker_sequence(nf, w, h);
        let homs: Vec<Homography> = offs.iter().map(|&(x, y)| translation(x, y)).collect();
        let views: Vec<[&[f32]; 3]> = frames.iter().map(|f| [f[0].as_slice(), &f[1], &f[2]]).collect();
        let out = remove_flicker(&views, w, h, &homs, &FlickerParams::default());
        let before = flicker(&frames, &offs, w, h);
        let after = flicker(&out.frames, &offs, w, h);
        let mut q = 0.0;
        let mut q_in = 0.0;
        for k in 0..nf {
            let o = &out.frames[k];
            q += psnr(&[&o[0], &o[1], &o[2]], &[&truth[k][0], &truth[k][1], &truth[k][2]], 1.0);
            let f = &frames[k];
            q_in += psnr(&[&f[0], &f[1], &f[2]], &[&truth[k][0], &truth[k][1], &truth[k][2]], 1.0);
        }
        q /= nf as f64;
        q_in /= nf as f64;
        eprintln!(
            "flicker {before:.4} → {after:.4} ({:.1}×), PSNR vs truth {q_in:.2} → {q:.2} dB",
            before / after
        );
        assert!(before / after >= 5.0, "flicker only reduced {:.2}×", before / after);
        assert!(q > 31.0, "texture PSNR {q:.2} dB");
    }

    #[test]
    fn translations_are_estimated_under_flicker() {
        let (nf, w, h) = (4, 96, 80);
        let (frames, _, offs) = flicker_sequence(nf, w, h);
        let views: Vec<[&[f32]; 3]> = frames.iter().map(|f| [f[0].as_slice(), &f[1], &f[2]]).collect();
        let homs = estimate_translations(&views, w, h);
        for k in 0..nf {
            // Frame k pixel u is canvas u + off_k, frame 0 pixel u − off_0: reference = u + off_k − off_0.
            let (ex, ey) = (offs[k].0 - offs[0].0, offs[k].1 - offs[0].1);
            assert!(
                (homs[k][2] - ex).abs() < 0.25 && (homs[k][5] - ey).abs() < 0.25,
                "frame {k}: {:?} vs ({ex}, {ey})",
                homs[k]
            );
        }
    }
}
