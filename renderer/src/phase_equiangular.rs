//! Equiangular sampling weighted by the phase function: a distance along a medium segment for
//! next-event estimation toward a point or spot light, drawn with a density proportional to
//! p(θ)/r² instead of 1/r² alone.
//!
//! Single scattering of a point light of intensity I at L into a ray x(t) = o + t ω, t ∈ [a, b]:
//!
//!   L_s = ∫ σ_s T(t) p(θ(t)) I T(r(t)) / r(t)² dt,
//!
//! with θ(t) the scattering angle between ω and the direction from x(t) to L, and r = |L − x(t)|.
//! With Δ the foot of L on the ray and D its distance from the ray, cot θ = (Δ − t)/D, so
//! dθ/dt = D/r². Equiangular sampling (Kulla & Fajardo 2012, "Importance Sampling Techniques for
//! Path Tracing in Participating Media", EGSR) draws θ uniformly on [θ_a, θ_b]: its density
//! p(t) = D/((θ_b − θ_a) r²) cancels the 1/r² but leaves p(θ) in the weight. Water's particle
//! phase functions are forward peaked (Fournier–Forand with B = 0.018 reaches about 10⁵ sr⁻¹
//! within 0.1° of forward, against a mean of 1/(4π)), so a segment that heads toward the lamp — a
//! ray leaving the seafloor back toward a camera-mounted light — gets weights 10⁵ times their
//! mean: the fireflies of turbid-water renders.
//!
//! Drawing θ instead from a density q(θ) ∝ p(θ) on [θ_a, θ_b] (the same change of variables, with
//! the phase function as the angular density; cf. the angular parametrisation of Georgiev et al.
//! 2013, "Joint Importance Sampling of Low-Order Volumetric Scattering", ACM TOG 32(6)) gives
//!
//!   p(t) = q(θ(t)) D / (Q r²),  Q = ∫_{θ_a}^{θ_b} q dθ,
//!
//! which cancels both factors. q is tabulated once per scene ([`ScatterAngleDensity`]: cells
//! regular in √θ, so that they are 10⁻⁵ rad wide in the forward peak; each holds the phase
//! function's mean over the cell, at 550 nm for the spectral water mixture). Where the phase
//! function differs from q (other wavelengths of the mixture, the spot's falloff, the
//! transmittances), a defensive mixture keeps the weight bounded: with probability
//! `uniform_fraction` θ is drawn uniformly as in plain equiangular sampling, and the density is the
//! mixture's. A fraction of 1 is plain equiangular sampling.
//!
//! The same change of variables gives the shape of a point light's forward-scattered glow seen
//! from a point, which the integrator samples at diffuse and medium vertices on this module's
//! cells ([`crate::integrator::glow::PointGlowLobe`]).

use std::f32::consts::{FRAC_PI_2, PI};

use glam::Vec3;

use crate::phase::{PhaseFunction, ScatterAngle};
use crate::sampling::atan;

/// Cells of [`ScatterAngleDensity`].
pub(crate) const CELLS: usize = 2048;

/// The default probability of the uniform (plain equiangular) component.
pub const DEFAULT_UNIFORM_FRACTION: f32 = 0.25;

/// A phase function as a piecewise-constant density over the scattering angle θ ∈ [0, π] (per
/// radian, not per steradian: no sin θ factor), with its running integral for inversion. Cell k
/// covers θ ∈ [π (k/K)², π ((k+1)/K)²].
#[derive(Clone, Debug)]
pub struct ScatterAngleDensity {
    /// The mean of p(θ) over each cell.
    pub(crate) q: Vec<f32>,
    /// ∫₀^{θ_k} q dθ at each cell edge (K + 1 values).
    pub(crate) cdf: Vec<f64>,
    /// Where the search of [`Self::invert`] starts: for G equal steps c_g = g · cdf_K / G of the
    /// integral, the number of edges with cdf ≤ c_g (G + 1 values; empty if the cdf is not finite
    /// and non-decreasing).
    guide: Vec<u32>,
    /// G / cdf_K.
    guide_scale: f64,
}

/// Steps of [`ScatterAngleDensity`]'s search guide.
const GUIDE_STEPS: usize = 1024;

/// θ at cell edge `k`.
#[inline]
pub(crate) fn edge(k: usize) -> f64 {
    let s = k as f64 / CELLS as f64;
    std::f64::consts::PI * s * s
}

/// The cell holding θ.
#[inline]
pub(crate) fn cell(theta: f32) -> usize {
    // The scaled root is never NaN or negative (max maps NaN to 0), so the saturating i32
    // conversion gives the same index as one to usize, in fewer instructions.
    (((theta * (1.0 / PI)).max(0.0).sqrt() * CELLS as f32) as i32).min(CELLS as i32 - 1) as usize
}

/// A bound on the relative error of [`angle_estimate`] against libm's `atan2f`, with a wide
/// margin: both are within a few units in the last place (2⁻²² relative, 2.4·10⁻⁷) of the true
/// angle; the test `angle_cells_match_atan2f` measures the largest difference.
const ANGLE_ESTIMATE_TOLERANCE: f32 = 1e-5;

/// atan2(y, x) for y ≥ 0 by the polynomial [`atan`] of y/|x|, in [0, π] (NaN for 0/0 and ∞/∞).
#[inline]
fn angle_estimate(y: f32, x: f32) -> f32 {
    let a = atan(y / x.abs());
    if x.is_sign_negative() { PI - a } else { a }
}

/// The cell edges as `cell` rounds them: entry k (1 ≤ k < K) is the smallest f32 θ with
/// `cell(θ)` ≥ k; entry 0 is −∞ and entry K is +∞. `cell` is monotone (each of its steps is), so
/// `cell(θ)` = k exactly when entry k ≤ θ < entry k + 1.
fn cell_thresholds() -> &'static [f32] {
    static THRESHOLDS: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    THRESHOLDS.get_or_init(|| {
        let mut t = vec![f32::NEG_INFINITY; CELLS + 1];
        for (k, tk) in t.iter_mut().enumerate().take(CELLS).skip(1) {
            // Bisection over the bit patterns of non-negative floats (ordered as the values).
            let (mut lo, mut hi) = (0u32, 4.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if cell(f32::from_bits(mid)) >= k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *tk = f32::from_bits(lo);
        }
        t[CELLS] = f32::INFINITY;
        t
    })
}

/// `cell(y.atan2(x))` for y ≥ 0, without the libm call where it is decided already: when
/// [`angle_estimate`] ± its error bound lies within one cell ([`cell_thresholds`]), the angle libm
/// would return lies in that cell too. Elsewhere (about 1 % of directions, those within 10⁻⁵
/// relative of a cell edge, and NaN estimates) `atan2f` itself decides. The estimate's special
/// cases agree with `atan2f` within the bound: x = ±0 gives π/2, y = 0 gives 0 or π, an
/// overflowing y/x π/2, an underflowing one 0 or π.
#[inline]
pub(crate) fn angle_cell(y: f32, x: f32) -> usize {
    let a = angle_estimate(y, x);
    let e = ANGLE_ESTIMATE_TOLERANCE * a + 1e-12;
    let k = cell(a);
    let t = cell_thresholds();
    if t[k] <= a - e && a + e < t[k + 1] {
        return k;
    }
    cell(y.atan2(x))
}

impl ScatterAngleDensity {
    /// The density of `phase` (at 550 nm for the water mixture: [`PhaseFunction::eval_achromatic`]).
    pub fn new(phase: &PhaseFunction) -> Self {
        Self::from_fn(|a| phase.eval_achromatic(a))
    }

    /// The density of a phase function given as a function of the scattering angle. Each cell's
    /// mean is an 8-point Gauss–Legendre quadrature over the cell.
    fn from_fn(p: impl Fn(ScatterAngle) -> f32) -> Self {
        // Gauss–Legendre nodes and weights on [−1, 1] (Abramowitz & Stegun 25.4.30).
        const X: [f64; 4] = [
            0.183_434_642_495_650,
            0.525_532_409_916_329,
            0.796_666_477_413_627,
            0.960_289_856_497_536,
        ];
        const W: [f64; 4] = [
            0.362_683_783_378_362,
            0.313_706_645_877_887,
            0.222_381_034_453_374,
            0.101_228_536_290_376,
        ];
        let mut q = Vec::with_capacity(CELLS);
        let mut cdf = Vec::with_capacity(CELLS + 1);
        cdf.push(0.0);
        for k in 0..CELLS {
            let (lo, hi) = (edge(k), edge(k + 1));
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let at = |theta: f64| {
                let s = (0.5 * theta).sin();
                let a = ScatterAngle {
                    cos: theta.cos() as f32,
                    sin2_half: (s * s) as f32,
                };
                f64::from(p(a).max(0.0))
            };
            let mean = X
                .iter()
                .zip(W)
                .map(|(&x, w)| w * (at(mid - half * x) + at(mid + half * x)))
                .sum::<f64>()
                * 0.5;
            q.push(mean as f32);
            cdf.push(cdf[k] + mean * (hi - lo));
        }
        Self::from_cells(q, cdf)
    }

    /// The density of cell means `q` with running integral `cdf`, and its search guide.
    pub(crate) fn from_cells(q: Vec<f32>, cdf: Vec<f64>) -> Self {
        let total = cdf[CELLS];
        let sorted = cdf.iter().all(|c| c.is_finite()) && cdf.windows(2).all(|w| w[0] <= w[1]);
        let (guide, guide_scale) = if sorted && total > 0.0 {
            let guide = (0..=GUIDE_STEPS)
                .map(|g| cdf.partition_point(|&x| x <= g as f64 * total / GUIDE_STEPS as f64) as u32)
                .collect();
            (guide, GUIDE_STEPS as f64 / total)
        } else {
            (Vec::new(), 0.0)
        };
        Self {
            q,
            cdf,
            guide,
            guide_scale,
        }
    }

    /// `self.cdf.partition_point(|&x| x <= c)` (the number of edges with cdf ≤ c), searching only
    /// between two guide entries when they bracket it (cdf\[lo − 1\] ≤ c < cdf\[hi\]: the cdf does
    /// not decrease, so the partition point lies in [lo, hi]), else the whole table.
    #[inline]
    fn partition(&self, c: f64) -> usize {
        if !self.guide.is_empty() {
            // NaN and negative c go to step 0, which the bracket test then rejects or accepts.
            let g = ((c * self.guide_scale) as usize).min(GUIDE_STEPS - 1);
            let (lo, hi) = (self.guide[g] as usize, self.guide[g + 1] as usize);
            let above_lo = lo == 0 || self.cdf[lo - 1] <= c;
            let below_hi = hi >= self.cdf.len() || self.cdf[hi] > c;
            if above_lo && below_hi {
                return lo + self.cdf[lo..hi].partition_point(|&x| x <= c);
            }
        }
        self.cdf.partition_point(|&x| x <= c)
    }

    /// q(θ) per radian.
    #[inline]
    pub fn density(&self, theta: f32) -> f32 {
        self.q[cell(theta)]
    }

    /// ∫₀^θ q dθ'.
    #[inline]
    pub fn integral(&self, theta: f32) -> f64 {
        let k = cell(theta);
        self.cdf[k] + f64::from(self.q[k]) * (f64::from(theta) - edge(k))
    }

    /// The angle whose [`Self::integral`] is `c` (clamped to [0, π]).
    #[inline]
    pub fn invert(&self, c: f64) -> f32 {
        self.invert_in_cell(c).1 as f32
    }

    /// [`Self::invert`] in f64, with the cell the angle lies in.
    #[inline]
    pub(crate) fn invert_in_cell(&self, c: f64) -> (usize, f64) {
        let k = self.partition(c).clamp(1, CELLS) - 1;
        let (lo, hi) = (edge(k), edge(k + 1));
        let q = f64::from(self.q[k]);
        let theta = if q > 0.0 { lo + (c - self.cdf[k]) / q } else { lo };
        (k, theta.clamp(lo, hi))
    }
}

/// The scattering angle at distance `t` on a ray whose light has foot `delta` and distance `d`:
/// atan2(D, Δ − t), in (0, π), accurate at the tiny angles of the forward peak.
#[inline]
fn angle_at(delta: f32, d: f32, t: f32) -> f32 {
    let x = delta - t;
    if x > 0.0 {
        atan(d / x)
    } else if x < 0.0 {
        PI - atan(d / -x)
    } else {
        FRAC_PI_2
    }
}

/// The distance distribution on one segment toward one light: the mixture of plain equiangular
/// sampling (probability `uniform_fraction`) and phase-weighted equiangular sampling.
#[derive(Clone, Copy, Debug)]
pub struct PhaseEquiangular<'a> {
    table: &'a ScatterAngleDensity,
    delta: f32,
    d: f32,
    theta_a: f32,
    theta_b: f32,
    /// ∫₀^{θ_a} q and ∫_{θ_a}^{θ_b} q.
    c_a: f64,
    c_span: f64,
    /// Mixture weights over θ: m/(θ_b − θ_a) and (1 − m)/Q.
    uniform_density: f32,
    phase_scale: f32,
    uniform_fraction: f32,
    t_min: f32,
    t_max: f32,
}

impl<'a> PhaseEquiangular<'a> {
    /// The distribution along `origin + t dir` (unit `dir`) for `t` in [t_min, t_max] toward
    /// `light`, with the phase function's angular density `table`. `None` when the light lies on
    /// the ray's line (D = 0) or the interval is empty.
    #[inline]
    pub fn new(
        origin: Vec3,
        dir: Vec3,
        light: Vec3,
        t_min: f32,
        t_max: f32,
        table: &'a ScatterAngleDensity,
        uniform_fraction: f32,
    ) -> Option<Self> {
        let delta = (light - origin).dot(dir);
        let d = (light - origin - delta * dir).length();
        if !(d > 1e-7) || !(t_max > t_min) {
            return None;
        }
        let theta_a = angle_at(delta, d, t_min);
        let theta_b = if t_max.is_finite() {
            angle_at(delta, d, t_max)
        } else {
            PI
        };
        if !(theta_b > theta_a) {
            return None;
        }
        let c_a = table.integral(theta_a);
        let c_span = table.integral(theta_b) - c_a;
        let m = if c_span > 0.0 {
            uniform_fraction.clamp(0.0, 1.0)
        } else {
            1.0
        };
        Some(Self {
            table,
            delta,
            d,
            theta_a,
            theta_b,
            c_a,
            c_span,
            uniform_density: m / (theta_b - theta_a),
            phase_scale: if m < 1.0 {
                ((1.0 - m) as f64 / c_span) as f32
            } else {
                0.0
            },
            uniform_fraction: m,
            t_min,
            t_max,
        })
    }

    /// A distance from u ∈ [0, 1).
    #[inline]
    pub fn sample(&self, u: f32) -> f32 {
        let m = self.uniform_fraction;
        let theta = if u < m {
            self.theta_a + (u / m) * (self.theta_b - self.theta_a)
        } else {
            let v = f64::from((u - m) / (1.0 - m));
            self.table.invert(self.c_a + v * self.c_span)
        };
        let theta = theta.clamp(self.theta_a, self.theta_b);
        // cot θ = (Δ − t)/D.
        let (s, c) = theta.sin_cos();
        self.delta - self.d * (c / s)
    }

    /// The pdf at distance `t` (1/m): 0 outside [t_min, t_max].
    #[inline]
    pub fn pdf(&self, t: f32) -> f32 {
        if !(t >= self.t_min && t <= self.t_max) {
            return 0.0;
        }
        self.density(t)
    }

    /// The density's formula at `t`, without the interval test: for the distances
    /// [`Self::sample`] returns (inside the interval up to rounding).
    #[inline]
    pub fn density(&self, t: f32) -> f32 {
        let x = t - self.delta;
        let jacobian = self.d / (self.d * self.d + x * x);
        let angular = if self.phase_scale > 0.0 {
            let theta = angle_at(self.delta, self.d, t).clamp(self.theta_a, self.theta_b);
            self.uniform_density + self.phase_scale * self.table.density(theta)
        } else {
            self.uniform_density
        };
        angular * jacobian
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase::{FournierForand, henyey_greenstein};
    use crate::testing::{assert_chi_square, simpson};

    /// q integrates to ∫ p dθ: against an independent adaptive Simpson quadrature of HG over θ
    /// (the analytic ∫ p sin θ dθ over the sphere = 1/(2π) checks the solid-angle normalisation
    /// of the same cells).
    #[test]
    fn the_table_integrates_the_phase_function() {
        let g = 0.8;
        let table = ScatterAngleDensity::new(&PhaseFunction::HenyeyGreenstein { g });
        // Reference ∫₀^π p dθ by composite Simpson on 200 000 intervals in f64.
        let p = |t: f64| {
            let (g, c) = (g as f64, t.cos());
            (1.0 - g * g) / (4.0 * std::f64::consts::PI * (1.0 + g * g - 2.0 * g * c).powf(1.5))
        };
        let reference = simpson(p, 0.0, std::f64::consts::PI, 200_000);
        let total = table.integral(PI);
        assert!((total - reference).abs() < 1e-5 * reference, "{total} vs {reference}");
        // Solid-angle normalisation: Σ q_k ∫ sin θ over the cell ≈ 1/(2π).
        let sphere: f64 = (0..CELLS)
            .map(|k| f64::from(table.q[k]) * (edge(k).cos() - edge(k + 1).cos()))
            .sum();
        assert!((sphere - 0.5 / std::f64::consts::PI).abs() < 1e-4, "{sphere}");
        // Cell values are the phase function's means: at a cell centre within the curvature error.
        for theta in [0.01f32, 0.3, 1.5, 3.0] {
            let q = table.density(theta);
            let exact = henyey_greenstein(theta.cos(), g);
            assert!((q - exact).abs() < 5e-3 * exact, "θ = {theta}: {q} vs {exact}");
        }
    }

    /// The guided search finds the same cell as a binary search of the whole table, for integrals
    /// at and next to every cell edge, random ones, and out of range (negative, beyond the total,
    /// NaN), in the forward-peaked FF table and in the glow lobe's (whose first cells are empty).
    #[test]
    fn the_guided_search_is_the_full_search() {
        let ff = FournierForand::from_backscatter_fraction(0.0183).unwrap();
        let table = ScatterAngleDensity::new(&PhaseFunction::FournierForand(ff));
        let lobe = crate::integrator::glow::PointGlowLobe::new(&table);
        let mut s = crate::rng::Sampler::new(4, 0, 0);
        for t in [&table, lobe.angle_density()] {
            assert!(!t.guide.is_empty());
            let total = t.cdf[CELLS];
            let mut cs: Vec<f64> = vec![-1.0, 0.0, total, 2.0 * total, f64::NAN, f64::INFINITY];
            for &c in &t.cdf {
                cs.extend([c, c.next_down(), c.next_up()]);
            }
            for g in 0..=GUIDE_STEPS {
                let c = g as f64 * total / GUIDE_STEPS as f64;
                cs.extend([c, c.next_down(), c.next_up()]);
            }
            cs.extend((0..100_000).map(|_| f64::from(s.next_f32()) * total));
            for c in cs {
                assert_eq!(t.partition(c), t.cdf.partition_point(|&x| x <= c), "c = {c}");
            }
        }
    }

    /// Inversion is the inverse of the running integral, including inside the forward peak.
    #[test]
    fn invert_undoes_integral() {
        let ff = FournierForand::from_backscatter_fraction(0.0183).unwrap();
        let table = ScatterAngleDensity::new(&PhaseFunction::FournierForand(ff));
        for theta in [1e-5f32, 1e-4, 1e-3, 0.02, 0.5, 2.0, 3.1] {
            let back = table.invert(table.integral(theta));
            assert!((back - theta).abs() <= 1e-6 * theta.max(1e-3), "{theta} → {back}");
        }
        // The forward peak: q at 0.1° is over 10³ times q at 90°.
        assert!(table.density(0.1f32.to_radians()) > 1e3 * table.density(FRAC_PI_2));
    }

    /// The sampled distances follow the stated density: chi-square over 64 equal-probability bins
    /// of the density's own CDF (by quadrature), 400 000 samples, for several segments (the
    /// light ahead, beside, behind; finite and unbounded), each mixture weight and a
    /// forward-peaked phase function; [`crate::testing::assert_chi_square`] (p > 10⁻³). The
    /// shared `chi_square_1d` bins uniformly in t, which cannot resolve the peak near θ_a.
    #[test]
    fn samples_follow_the_density() {
        let ff = FournierForand::from_backscatter_fraction(0.0183).unwrap();
        let table = ScatterAngleDensity::new(&PhaseFunction::FournierForand(ff));
        let cases = [
            (Vec3::new(0.0, 0.02, 3.0), 0.0, 5.0),
            (Vec3::new(0.0, 0.3, 1.0), 0.0, f32::INFINITY),
            (Vec3::new(0.1, 0.0, -0.5), 0.2, 4.0),
            (Vec3::new(0.0, 0.001, 0.8), 0.0, 0.79),
        ];
        let mut rng = crate::rng::Sampler::new(7, 0, 0);
        for (light, t0, t1) in cases {
            for m in [0.0, 0.5, 1.0] {
                let eq = PhaseEquiangular::new(Vec3::ZERO, Vec3::Z, light, t0, t1, &table, m).unwrap();
                let n = 400_000;
                let mut samples: Vec<f32> = (0..n).map(|_| eq.sample(rng.next_f32())).collect();
                samples.sort_by(f32::total_cmp);
                assert!(
                    samples[0] >= t0 - 1e-4 && samples[n - 1] <= t1 * (1.0 + 1e-5),
                    "{light} m {m}"
                );
                // The density integrates to 1 over the interval (on θ, where it is smooth).
                let (ta, tb) = (eq.theta_a as f64, eq.theta_b as f64);
                let pdf_theta = |th: f64| {
                    let t = eq.delta as f64 - eq.d as f64 / th.tan();
                    let x = t - eq.delta as f64;
                    eq.density(t as f32) as f64 * (eq.d as f64 * eq.d as f64 + x * x) / eq.d as f64
                };
                // CDF by the midpoint rule on a θ grid that is cubically finer toward θ_a, where a
                // forward-peaked density is steepest (it is piecewise constant on q's cells).
                let steps = 200_000;
                let at = |i: usize| ta + (tb - ta) * (i as f64 / steps as f64).powi(3);
                let mut grid = Vec::with_capacity(steps + 1);
                let mut acc = 0.0;
                grid.push((ta, 0.0));
                for i in 0..steps {
                    let (a, b) = (at(i), at(i + 1));
                    acc += pdf_theta(0.5 * (a + b)) * (b - a);
                    grid.push((b, acc));
                }
                assert!((acc - 1.0).abs() < 2e-3, "{light} m {m}: ∫ = {acc}");
                let bins = 64;
                let mut counts = vec![0usize; bins];
                for s in &samples {
                    let th = angle_at(eq.delta, eq.d, *s).clamp(eq.theta_a, eq.theta_b) as f64;
                    let k = grid.partition_point(|g| g.0 < th).min(steps);
                    let c = grid[k].1 / acc;
                    counts[((c * bins as f64) as usize).min(bins - 1)] += 1;
                }
                let observed: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
                assert_chi_square(&observed, &vec![n as f64 / bins as f64; bins]);
            }
        }
    }

    /// [`angle_cell`] is the cell of libm's `atan2f` for every pair tried: random directions, and
    /// angles at every cell edge and a few floats either side (where the estimate must defer to
    /// libm), at several scales of (y, x). The estimate's largest relative difference from `atan2f`
    /// stays 10 times below the tolerance, and most pairs are decided without libm.
    #[test]
    fn angle_cells_match_atan2f() {
        let mut pairs = Vec::new();
        let mut s = crate::rng::Sampler::new(3, 0, 0);
        for _ in 0..200_000 {
            let a = crate::sampling::uniform_sphere(s.next_2d());
            let w = crate::sampling::uniform_sphere(s.next_2d());
            pairs.push((a.cross(w).length(), a.dot(w)));
        }
        for k in 1..CELLS {
            let theta = edge(k) as f32;
            for d in -3i32..=3 {
                let t = f32::from_bits(theta.to_bits().wrapping_add_signed(d));
                let (y, x) = (t.sin(), t.cos());
                for scale in [1.0f32, 0.37, 3.1] {
                    pairs.push((y * scale, x * scale));
                }
            }
        }
        let big = f32::MAX;
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-30,
            -1e-30,
            1e-45,
            big,
            -big,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for x in specials {
            for y in [0.0, 1.0, 1e-30, 1e-45, big, f32::INFINITY, f32::NAN] {
                pairs.push((y, x));
            }
            pairs.push((1.0, f32::NAN));
        }
        let (mut worst, mut decided) = (0.0f32, 0usize);
        for &(y, x) in &pairs {
            let exact = y.atan2(x);
            assert_eq!(angle_cell(y, x), cell(exact), "atan2({y}, {x}) = {exact}");
            if y > 0.0 && x != 0.0 && exact > 1e-30 {
                worst = worst.max((angle_estimate(y, x) - exact).abs() / exact);
                let a = angle_estimate(y, x);
                let e = ANGLE_ESTIMATE_TOLERANCE * a + 1e-12;
                decided += usize::from(cell(a - e) == cell(a + e));
            }
        }
        // The thresholds are the edges of `cell`'s steps.
        let t = cell_thresholds();
        for (k, &tk) in t.iter().enumerate().take(CELLS).skip(1) {
            assert!(cell(tk) == k && cell(tk.next_down()) == k - 1, "edge {k}: {tk}");
        }
        assert!(
            worst < 0.1 * ANGLE_ESTIMATE_TOLERANCE,
            "largest relative difference {worst:e}"
        );
        assert!(decided > 200_000 * 9 / 10, "{decided} of {} decided", pairs.len());
    }
}
