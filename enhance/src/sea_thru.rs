//! Sea-thru (D. Akkaynak, T. Treibitz, "Sea-thru: A Method for Removing Water From Underwater
//! Images", CVPR 2019), with a given range map (metres; the renderer's `Z` layer).
//!
//! Revised formation model: I_c = J_c·e^(−β_c^D(z)·z) + B_c^∞·(1 − e^(−β_c^B·z)), with a
//! range-dependent attenuation β^D for the direct signal and a different β^B for backscatter.
//! Steps and defaults (the paper's unless marked):
//! 1. **Backscatter**: the range is cut into 10 even bins (`bins = 10`); in each, the darkest 1%
//!    of pixels (by R+G+B, `dark_fraction = 0.01`) are taken as backscatter plus a little direct
//!    signal; per channel, the paper's B^∞(1 − e^(−β^B z)) + J′·e^(−β^D′ z) is fitted to them
//!    (bounded least squares, B^∞, J′ ∈ [0, 1], β^B, β^D′ ∈ [0, 5], several starts). The
//!    paper calls J′·e^(−β^D′ z) a residual that behaves like the direct signal (the dark
//!    pixels are not truly black); it leaves open what is then subtracted. Our choices:
//!    - The backscatter is the formation model's term only, B̂(z) = B^∞(1 − e^(−β^B z)), and
//!      D = I − B̂(z) (floored at 0). The residual is the dark pixels' own direct signal and
//!      stays in D: subtracting it sets the darkest object of each range to zero.
//!    - B̂ may not exceed a dark pixel (a penalty, weight 100, on B̂(z_i) − I_i > 0): the dark
//!      pixels are an overestimate of backscatter (D ≥ 0), and a least-squares curve through
//!      range bins whose darkest pixels are bright sand otherwise passes above the one bin that
//!      holds a black object.
//!    - The two terms are not identifiable when the dark pixels vary little with range (clear
//!      water, or saturated backscatter). Backscatter alone (J′ = 0), then the residual alone
//!      (B^∞ = 0), is taken if its rms misfit is at most 1.25 × the two-term fit's plus 5% of
//!      the dark pixels' mean; else the two-term fit. Backscatter first, as the paper assumes
//!      that dark pixels are backscatter; the residual alone wins where a black object (a
//!      chart's black patch) at one range is darker than the sand of every other bin, i.e.
//!      where the darkest pixels are not backscatter: in clear water without shadows, where
//!      B̂ is then 0 and Sea-thru is near identity for tiny attenuation.
//! 2. **Illuminant** by local space average colour (Ebner & Hansen's LSAC as the paper uses it):
//!    a_c ← p·D_c + (1 − p)·a′_c with a′ the mean of a over the 4-neighbours that lie on the same
//!    surface (|Δz| ≤ ε, ε = 1% of the range span, ours), p = 0.01 (`p`), iterated
//!    (`lsac_iters = 400`, from a 10-pixel box average, ours, to speed convergence);
//!    Ê_c = f·a_c, f = 2 (`f`).
//! 3. **Attenuation**: coarse β̃^D = −ln(Ê)/z per pixel, then the paper's two-term model
//!    β^D(z) = a·e^(b z) + c·e^(d z) fitted (a, c ≥ 0, b, d ≤ 0) over up to 4000 pixels. The paper
//!    minimises the range reconstruction error ‖z − ẑ‖, ẑ = −ln Ê / β^D(z); we minimise the
//!    equivalent log-illuminant error ‖ln Ê + β^D(z)·z‖ (= β^D·‖z − ẑ‖), because the former is
//!    biased towards large β^D by the noise in Ê (dividing that noise by β^D shrinks it): on
//!    the test images the paper's form overestimates β^D by 20–120%.
//! 4. **Recovery**: J_c = D_c·e^(β_c^D(z)·z).
//!
//! Pixels with a non-finite or non-positive range (sky) keep I and are excluded from the fits.

use rayon::prelude::*;

use crate::box_filter::box_mean;
use crate::fit::levenberg_marquardt;

/// Parameters; [`SeaThruParams::default`] holds the values in the module doc.
#[derive(Clone, Copy, Debug)]
pub struct SeaThruParams {
    /// Range bins of the backscatter search.
    pub bins: usize,
    /// Fraction of darkest pixels per bin.
    pub dark_fraction: f32,
    /// LSAC update weight p.
    pub p: f32,
    /// LSAC iterations.
    pub lsac_iters: usize,
    /// Illuminant scale f.
    pub f: f32,
}

impl Default for SeaThruParams {
    fn default() -> Self {
        Self {
            bins: 10,
            dark_fraction: 0.01,
            p: 0.01,
            lsac_iters: 400,
            f: 2.0,
        }
    }
}

/// Everything Sea-thru estimates.
#[derive(Clone, Debug)]
pub struct SeaThruResult {
    /// Recovered J, R, G, B.
    pub image: [Vec<f32>; 3],
    /// Backscatter B̂_c(z) = B^∞(1 − e^(−β^B z)) per pixel.
    pub backscatter: [Vec<f32>; 3],
    /// Illuminant map Ê_c.
    pub illuminant: [Vec<f32>; 3],
    /// Attenuation β_c^D(z) per pixel (1/m).
    pub attenuation: [Vec<f32>; 3],
    /// Direct-signal transmission e^(−β_c^D(z) z).
    pub transmission: [Vec<f32>; 3],
    /// Fitted B^∞ per channel.
    pub veiling_light: [f32; 3],
    /// Fitted β^B per channel.
    pub beta_b: [f32; 3],
    /// Fitted residual direct signal (J′, β^D′) of the dark pixels per channel (not subtracted).
    pub dark_residual: [[f32; 2]; 3],
    /// Fitted (a, b, c, d) of β^D(z) per channel.
    pub beta_d_coeffs: [[f32; 4]; 3],
}

/// The backscatter model.
fn bs_model(p: &[f64; 4], z: f64) -> f64 {
    p[0] * (1.0 - (-p[1] * z).exp()) + p[2] * (-p[3] * z).exp()
}

/// The backscatter term B^∞(1 − e^(−β^B z)) of the fitted model, i.e. without the dark pixels'
/// residual direct signal J′·e^(−β^D′ z).
fn bs_term(p: &[f64; 4], z: f64) -> f64 {
    p[0] * (1.0 - (-p[1] * z).exp())
}

/// Weight of the penalty on a backscatter term above a dark pixel (B ≤ I, see [`fit_backscatter`]).
const ABOVE_DARK_WEIGHT: f64 = 100.0;
/// A one-term explanation of the dark pixels is taken when its rms misfit is at most
/// (1 + this) times the two-term fit's, plus [`SIMPLER_FIT_SLACK`] times the dark pixels' mean.
const SIMPLER_FIT_TOLERANCE: f64 = 0.25;
/// See [`SIMPLER_FIT_TOLERANCE`].
const SIMPLER_FIT_SLACK: f64 = 0.05;

/// Best of several bounded Levenberg–Marquardt starts of `model` (whose backscatter term is
/// `bs`) to `points`, with the above-dark penalty; returns the parameters and the cost.
fn fit_dark<const P: usize>(
    points: &[(f64, f64)],
    starts: &[[f64; P]],
    lo: [f64; P],
    hi: [f64; P],
    model: impl Fn(&[f64; P], f64) -> f64 + Copy,
    bs: impl Fn(&[f64; P], f64) -> f64 + Copy,
) -> ([f64; P], f64) {
    let n = points.len();
    let mut best = (lo, f64::INFINITY);
    for &p0 in starts {
        let r = levenberg_marquardt(p0, lo, hi, 2 * n, |p, r| {
            for (i, &(z, v)) in points.iter().enumerate() {
                r[i] = model(p, z) - v;
                r[n + i] = ABOVE_DARK_WEIGHT * (bs(p, z) - v).max(0.0);
            }
        });
        if r.1 < best.1 {
            best = r;
        }
    }
    best
}

/// Fits the backscatter model B̂(z) = B^∞(1 − e^(−β^B z)) + J′·e^(−β^D′ z) to the dark pixels
/// (z, value) of one channel; returns (B^∞, β^B, J′, β^D′). See the module doc, step 1: the
/// backscatter term is kept at or below every dark pixel, and of the three explanations of the
/// dark pixels (backscatter alone, J′ = 0; residual direct signal alone, B^∞ = 0; both) the
/// first whose rms misfit is at most 1.25 times the two-term fit's plus 5 % of the dark pixels'
/// mean is taken.
pub fn fit_backscatter(points: &[(f64, f64)]) -> [f64; 4] {
    let vmax = points.iter().map(|p| p.1).fold(0.0, f64::max).clamp(0.01, 1.0);
    let (bbs, bds) = ([0.1, 0.5, 1.0, 2.5], [0.1, 1.0, 3.0]);
    let mut starts4 = Vec::new();
    for &bb in &bbs {
        for &bd in &bds {
            starts4.push([vmax, bb, 0.01, bd]);
            starts4.push([0.01, bb, vmax, bd]);
        }
    }
    let full = fit_dark(points, &starts4, [0.0; 4], [1.0, 5.0, 1.0, 5.0], bs_model, bs_term);
    let starts_b: Vec<[f64; 2]> = bbs.iter().map(|&bb| [vmax, bb]).collect();
    // Backscatter alone: the model is its own backscatter term.
    let backscatter_only = |p: &[f64; 2], z: f64| p[0] * (1.0 - (-p[1] * z).exp());
    let back = fit_dark(
        points,
        &starts_b,
        [0.0; 2],
        [1.0, 5.0],
        backscatter_only,
        backscatter_only,
    );
    let starts_d: Vec<[f64; 2]> = bds.iter().map(|&bd| [vmax, bd]).chain([[vmax, 0.0]]).collect();
    let direct = fit_dark(
        points,
        &starts_d,
        [0.0; 2],
        [1.0, 5.0],
        |p, z| p[0] * (-p[1] * z).exp(),
        |_, _| 0.0,
    );
    let n = points.len().max(1) as f64;
    let rms = |cost: f64| (cost / n).sqrt();
    let mean = points.iter().map(|p| p.1).sum::<f64>() / n;
    let lim = (1.0 + SIMPLER_FIT_TOLERANCE) * rms(full.1) + SIMPLER_FIT_SLACK * mean;
    let pick = if rms(back.1) <= lim {
        [back.0[0], back.0[1], 0.0, 0.0]
    } else if rms(direct.1) <= lim {
        [0.0, 0.0, direct.0[0], direct.0[1]]
    } else {
        full.0
    };
    log::debug!(
        "backscatter fit: two-term {:?} rms {:.5}, backscatter only {:?} rms {:.5}, \
         direct only {:?} rms {:.5}, limit {lim:.5} -> {pick:?}",
        full.0,
        rms(full.1),
        back.0,
        rms(back.1),
        direct.0,
        rms(direct.1)
    );
    pick
}

fn beta_model(p: &[f64; 4], z: f64) -> f64 {
    p[0] * (p[1] * z).exp() + p[2] * (p[3] * z).exp()
}

/// Sea-thru of linear `rgb` (`w` × `h`) with range `z` (metres).
pub fn sea_thru(rgb: [&[f32]; 3], z: &[f32], w: usize, h: usize, prm: &SeaThruParams) -> SeaThruResult {
    let n = w * h;
    let valid = |v: f32| v.is_finite() && v > 0.0;
    let (zmin, zmax) = z
        .iter()
        .filter(|v| valid(**v))
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let zspan = (zmax - zmin).max(1e-6);
    // 1. Darkest pixels per range bin.
    let bins = prm.bins.max(1);
    let mut per_bin: Vec<Vec<(f32, usize)>> = vec![Vec::new(); bins];
    for i in 0..n {
        if valid(z[i]) {
            let b = (((z[i] - zmin) / zspan * bins as f32) as usize).min(bins - 1);
            per_bin[b].push((rgb[0][i] + rgb[1][i] + rgb[2][i], i));
        }
    }
    let mut pts: [Vec<(f64, f64)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for b in per_bin.iter_mut() {
        if b.is_empty() {
            continue;
        }
        let k = ((b.len() as f32 * prm.dark_fraction).ceil() as usize).clamp(1, b.len());
        b.select_nth_unstable_by(k - 1, |x, y| x.0.total_cmp(&y.0));
        for &(_, i) in &b[..k] {
            for c in 0..3 {
                pts[c].push((z[i] as f64, rgb[c][i] as f64));
            }
        }
    }
    let bs: Vec<[f64; 4]> = (0..3).into_par_iter().map(|c| fit_backscatter(&pts[c])).collect();
    let backscatter: [Vec<f32>; 3] = [0, 1, 2].map(|c| {
        z.par_iter()
            .map(|&zz| {
                if valid(zz) {
                    bs_term(&bs[c], zz as f64) as f32
                } else {
                    0.0
                }
            })
            .collect()
    });
    let direct: [Vec<f32>; 3] = [0, 1, 2].map(|c| {
        (0..n)
            .into_par_iter()
            .map(|i| (rgb[c][i] - backscatter[c][i]).max(0.0))
            .collect()
    });
    // 2. LSAC.
    let eps = 0.01 * zspan;
    let illuminant: [Vec<f32>; 3] = [0, 1, 2].map(|c| {
        let d = &direct[c];
        let mut a = box_mean(d, w, h, 10);
        let mut next = vec![0.0f32; n];
        let p = prm.p;
        for _ in 0..prm.lsac_iters {
            next.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
                for x in 0..w {
                    let i = y * w + x;
                    let zi = z[i];
                    let mut s = 0.0f32;
                    let mut cnt = 0u32;
                    let mut take = |j: usize| {
                        if (z[j] - zi).abs() <= eps || !(valid(z[j]) && valid(zi)) {
                            s += a[j];
                            cnt += 1;
                        }
                    };
                    if x > 0 {
                        take(i - 1);
                    }
                    if x + 1 < w {
                        take(i + 1);
                    }
                    if y > 0 {
                        take(i - w);
                    }
                    if y + 1 < h {
                        take(i + w);
                    }
                    let ap = if cnt > 0 { s / cnt as f32 } else { a[i] };
                    row[x] = p * d[i] + (1.0 - p) * ap;
                }
            });
            std::mem::swap(&mut a, &mut next);
        }
        a.iter().map(|v| v * prm.f).collect()
    });
    // 3. β_D(z) fit per channel on a subsample.
    let step = (n / 4000).max(1);
    let sample: Vec<usize> = (0..n).step_by(step).filter(|&i| valid(z[i])).collect();
    let coeffs: Vec<[f64; 4]> = (0..3)
        .into_par_iter()
        .map(|c| {
            let data: Vec<(f64, f64)> = sample
                .iter()
                .filter_map(|&i| {
                    let e = illuminant[c][i] as f64;
                    (e > 1e-6).then(|| (z[i] as f64, -e.ln()))
                })
                .collect();
            if data.is_empty() {
                return [0.0; 4];
            }
            // Coarse estimate: median of −ln Ê / z.
            let mut coarse: Vec<f64> = data.iter().map(|&(zz, l)| l / zz).collect();
            coarse.sort_by(f64::total_cmp);
            let med = coarse[coarse.len() / 2].max(1e-3);
            log::debug!(
                "channel {c}: coarse beta_D median {med}, quartiles {} {}",
                coarse[coarse.len() / 4],
                coarse[3 * coarse.len() / 4]
            );
            let lo = [0.0, -5.0, 0.0, -5.0];
            let hi = [10.0, 0.0, 10.0, 0.0];
            let mut best = ([med, 0.0, 0.0, 0.0], f64::INFINITY);
            for &(b0, d0) in &[(0.0, 0.0), (-0.1, -1.0), (-0.5, -2.0)] {
                let p0 = [med * 0.7, b0, med * 0.3, d0];
                let r = levenberg_marquardt(p0, lo, hi, data.len(), |p, r| {
                    for (k, &(zz, l)) in data.iter().enumerate() {
                        r[k] = l - beta_model(p, zz) * zz;
                    }
                });
                if r.1 < best.1 {
                    best = r;
                }
            }
            log::debug!("channel {c}: fit {:?} cost {}", best.0, best.1);
            best.0
        })
        .collect();
    let attenuation: [Vec<f32>; 3] = [0, 1, 2].map(|c| {
        z.par_iter()
            .map(|&zz| {
                if valid(zz) {
                    beta_model(&coeffs[c], zz as f64).max(0.0) as f32
                } else {
                    0.0
                }
            })
            .collect()
    });
    let transmission: [Vec<f32>; 3] = [0, 1, 2].map(|c| {
        (0..n)
            .into_par_iter()
            .map(|i| {
                if valid(z[i]) {
                    (-attenuation[c][i] * z[i]).exp()
                } else {
                    1.0
                }
            })
            .collect()
    });
    let image: [Vec<f32>; 3] = [0, 1, 2].map(|c| {
        (0..n)
            .into_par_iter()
            .map(|i| {
                if valid(z[i]) {
                    direct[c][i] / transmission[c][i].max(1e-6)
                } else {
                    rgb[c][i]
                }
            })
            .collect()
    });
    SeaThruResult {
        image,
        backscatter,
        illuminant,
        attenuation,
        transmission,
        veiling_light: [0, 1, 2].map(|c| bs[c][0] as f32),
        beta_b: [0, 1, 2].map(|c| bs[c][1] as f32),
        dark_residual: [0, 1, 2].map(|c| [bs[c][2] as f32, bs[c][3] as f32]),
        beta_d_coeffs: [0, 1, 2].map(|c| coeffs[c].map(|v| v as f32)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{Rng, fractal_noise, natural_texture_scaled, psnr};

    /// Sea-thru with default parameters on the image of Sea-thru's formation model per channel,
    /// I = J e^{−β_D z} + B∞ (1 − e^{−β_B z}): the result, its PSNR against J and the input's.
    fn recover(
        j: &[Vec<f32>],
        z: &[f32],
        w: usize,
        h: usize,
        beta_d: [f32; 3],
        beta_b: [f32; 3],
        binf: [f32; 3],
    ) -> (SeaThruResult, f64, f64) {
        let img: Vec<Vec<f32>> = (0..3)
            .map(|c| {
                j[c].iter()
                    .zip(z)
                    .map(|(&jc, &zi)| jc * (-beta_d[c] * zi).exp() + binf[c] * (1.0 - (-beta_b[c] * zi).exp()))
                    .collect()
            })
            .collect();
        let out = sea_thru([&img[0], &img[1], &img[2]], z, w, h, &SeaThruParams::default());
        let truth = [j[0].as_slice(), j[1].as_slice(), j[2].as_slice()];
        let q = psnr(&[&out.image[0], &out.image[1], &out.image[2]], &truth, 1.0);
        let q_in = psnr(&[&img[0], &img[1], &img[2]], &truth, 1.0);
        (out, q, q_in)
    }

    /// Formation-model image, range 2–9 m, β_D = (0.40, 0.12, 0.08), β_B = (0.55, 0.30, 0.25),
    /// B^∞ = (0.08, 0.25, 0.35): J PSNR > 28 dB (observed 32.4 dB, 31.4 dB when the dark pixels'
    /// residual was subtracted too; the input is at 11 dB), B^∞ within 0.03 (observed within 0.001).
    #[test]
    fn sea_thru_recovers_j_when_beta_d_differs_from_beta_b() {
        let (w, h) = (160, 120);
        // Sea-thru's illuminant assumes the local average reflectance is about 1/f = 0.5 at the
        // LSAC scale (~10 px): a texture whose largest features are 8 px.
        let j = natural_texture_scaled(w, h, 0.5, 8.0, 21);
        // A seafloor seen obliquely: range from 2 m (bottom rows) to 9 m (top rows), plus a bump.
        let z: Vec<f32> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                9.0 - 7.0 * y / (h - 1) as f32 + 0.3 * (x / 20.0).sin()
            })
            .collect();
        let beta_d = [0.40f32, 0.12, 0.08];
        let beta_b = [0.55f32, 0.30, 0.25];
        let binf = [0.08f32, 0.25, 0.35];
        let (out, q, q_in) = recover(&j, &z, w, h, beta_d, beta_b, binf);
        eprintln!(
            "Sea-thru: PSNR {q:.2} dB (input {q_in:.2}), B∞ {:?}, β_B {:?}, β_D(5 m) {:?}",
            out.veiling_light,
            out.beta_b,
            [0, 1, 2].map(|c| beta_model(&out.beta_d_coeffs[c].map(|v| v as f64), 5.0))
        );
        assert!(q > 28.0, "Sea-thru J PSNR {q:.2} dB");
        for c in 0..3 {
            assert!(
                (out.veiling_light[c] - binf[c]).abs() < 0.03,
                "B∞[{c}] {:?}",
                out.veiling_light
            );
        }
    }

    /// Angle in degrees between an RGB mean and the neutral axis (1, 1, 1).
    fn angle_to_neutral(m: [f64; 3]) -> f64 {
        let n = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        ((m[0] + m[1] + m[2]) / (n * 3f64.sqrt()))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    /// The failing regime of the demo's colorchecker-ranges frame 8 (Jerlov IB, chart at 1.6 m):
    /// clear water (β_D = (0.15, 0.06, 0.04), β_B = (0.20, 0.08, 0.06), B^∞ = (0.02, 0.05,
    /// 0.06)), a sandy floor without shadows (albedo 0.2–0.8, mean 0.5, so the darkest pixels of
    /// a range bin are mostly direct signal) from 2.6 m (top) to 1.4 m (bottom), and a chart
    /// facing the camera at 1.60 m: six grey patches (0.90 … 0.031, the ColorChecker's greys)
    /// under six colour patches that average grey. The darkest pixels of the chart's range bin
    /// are its black patch. Formation model I = J·e^(−β_D z) + B^∞(1 − e^(−β_B z)).
    /// Bounds: every grey patch's recovered mean is non-zero and within 3° of neutral (the
    /// scorer's ψ; observed 0.7–1.4°, black 0.038 for 0.031), and J's PSNR > 30 dB (observed
    /// 33.6 dB; input 21.2 dB). Before the fix the backscatter fit took the sand's darkest
    /// pixels for backscatter (B^∞ ≈ 0.5): greys 3.5 and 2 came out exactly 0, grey 5 at 9.5°,
    /// PSNR 15.4 dB.
    #[test]
    fn sea_thru_keeps_the_black_patch_in_clear_water() {
        let (w, h) = (160, 120);
        let mut rng = Rng::new(7);
        let mut j: [Vec<f32>; 3] = [0, 1, 2].map(|_| {
            fractal_noise(w, h, 8.0, &mut rng)
                .into_iter()
                .map(|v| ((v - 0.5) * 2.5 + 0.5).clamp(0.2, 0.8))
                .collect()
        });
        for p in j.iter_mut() {
            let m = p.iter().map(|&v| v as f64).sum::<f64>() / p.len() as f64;
            p.iter_mut().for_each(|v| *v *= (0.5 / m) as f32);
        }
        let mut z: Vec<f32> = (0..w * h)
            .map(|i| 2.6 - 1.2 * (i / w) as f32 / (h - 1) as f32)
            .collect();
        // The chart: 6 × 2 patches of 8 × 8 pixels, colours on top, greys below.
        let greys = [0.90f32, 0.59, 0.36, 0.19, 0.09, 0.031];
        let colours = [
            [0.6f32, 0.2, 0.2],
            [0.2, 0.6, 0.6],
            [0.2, 0.6, 0.2],
            [0.6, 0.2, 0.6],
            [0.2, 0.2, 0.6],
            [0.6, 0.6, 0.2],
        ];
        let (cx, cy) = (56, 52);
        for y in cy..cy + 16 {
            for x in cx..cx + 48 {
                let (k, i) = ((x - cx) / 8, y * w + x);
                let c = if y < cy + 8 { colours[k] } else { [greys[k]; 3] };
                for ch in 0..3 {
                    j[ch][i] = c[ch];
                }
                z[i] = 1.60;
            }
        }
        let beta_d = [0.15f32, 0.06, 0.04];
        let beta_b = [0.20f32, 0.08, 0.06];
        let binf = [0.02f32, 0.05, 0.06];
        let (out, q, q_in) = recover(&j, &z, w, h, beta_d, beta_b, binf);
        // Each grey patch's mean over its inner 4 × 4 pixels.
        let means: Vec<[f64; 3]> = (0..6)
            .map(|k| {
                [0, 1, 2].map(|c| {
                    let mut s = 0.0;
                    for y in cy + 10..cy + 14 {
                        for x in cx + 8 * k + 2..cx + 8 * k + 6 {
                            s += out.image[c][y * w + x] as f64;
                        }
                    }
                    s / 16.0
                })
            })
            .collect();
        let psi: Vec<f64> = means.iter().map(|&m| angle_to_neutral(m)).collect();
        eprintln!(
            "Sea-thru, clear water: PSNR {q:.2} dB (input {q_in:.2}), greys {means:.4?}, ψ {psi:.2?}, \
             B∞ {:?}, β_B {:?}",
            out.veiling_light, out.beta_b
        );
        for (k, m) in means.iter().enumerate() {
            assert!(m.iter().all(|&v| v > 0.0), "grey {k}: {m:?}");
            assert!(psi[k] < 3.0, "grey {k}: ψ {:.2}° ({m:?})", psi[k]);
        }
        assert!(q > 30.0, "Sea-thru J PSNR {q:.2} dB");
    }
}
