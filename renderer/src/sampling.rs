//! Sampling routines and their pdfs: directions (cosine-weighted hemisphere, uniform sphere and
//! cone), distances in a homogeneous medium (exponential, with spectral MIS over the path's
//! wavelengths), and the multiple-importance-sampling heuristics (Veach 1997, ch. 9). Equiangular
//! distances toward a point light are in [`crate::phase_equiangular`].
//!
//! Every routine has a chi-square test against its pdf in this file's tests or in `testing`.

use glam::{Vec2, Vec3, Vec4};

use std::f32::consts::{FRAC_PI_2, PI};

/// An orthonormal frame around a unit normal (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited", JCGT 6(1)).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent.
    pub t: Vec3,
    /// The normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame whose third axis is the unit vector `n`.
    #[inline]
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Self { s, t, n }
    }

    /// Local (x, y, z) → world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }

    /// World → local.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }
}

/// Cosine-weighted direction on the hemisphere z > 0 (Malley's method: a uniform disk point,
/// Shirley & Chiu's concentric map, lifted to the hemisphere). pdf = cos θ / π.
#[inline]
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// The pdf of [`cosine_hemisphere`] per steradian.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) / PI
}

/// Shirley & Chiu 1997 concentric map of the unit square onto the unit disk.
#[inline]
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, (PI / 4.0) * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - (PI / 4.0) * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Uniform direction on the sphere. pdf = 1 / (4π).
#[inline]
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Uniform direction in the cone of half-angle acos(`cos_max`) around +z. pdf = 1/(2π(1 − cos_max)).
#[inline]
pub fn uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A distance sampled in a homogeneous medium with spectral MIS.
#[derive(Clone, Copy, Debug)]
pub struct DistanceSample {
    /// The distance, metres.
    pub t: f32,
    /// The balance-heuristic pdf p̄(t) = ¼ Σᵢ pᵢ(t) of the sampled distance, 1/m.
    pub pdf: f32,
}

/// The truncated exponential of σ_t on [0, `t_max`) with spectral MIS over the path's four
/// wavelengths (the one-sample MIS of Wilkie et al. 2014 / pbrt-v4 over wavelengths), with its
/// per-wavelength normalisations 1 − e^{−σᵢ t_max} computed once per segment:
/// pᵢ(t) = σᵢ e^{−σᵢ t} / (1 − e^{−σᵢ t_max}), and the density of a sample is p̄ = ¼ Σᵢ pᵢ.
#[derive(Clone, Copy, Debug)]
pub struct TruncatedExponential {
    sigma_t: Vec4,
    t_max: f32,
    /// 1 − e^{−σᵢ t_max}.
    norm: Vec4,
    /// σᵢ / (1 − e^{−σᵢ t_max}), 0 where σᵢ = 0.
    scale: Vec4,
}

impl TruncatedExponential {
    /// The distribution of σ_t on [0, `t_max`).
    #[inline]
    pub fn new(sigma_t: Vec4, t_max: f32) -> Self {
        // 1 − e^{−σ t_max}, exact for small arguments.
        let norm = -crate::spectrum::exp_m1(-sigma_t * t_max);
        let scale = Vec4::select(sigma_t.cmpgt(Vec4::ZERO), sigma_t / norm, Vec4::ZERO);
        Self {
            sigma_t,
            t_max,
            norm,
            scale,
        }
    }

    /// A distance drawn at the wavelength chosen by `u_channel`, by the inverse CDF
    /// t = −ln(1 − u (1 − e^{−σ t_max})) / σ. `None` if that wavelength does not interact.
    #[inline]
    pub fn sample(&self, u_channel: f32, u: f32) -> Option<f32> {
        let c = ((u_channel * 4.0) as usize).min(3);
        let s = self.sigma_t[c];
        if !(s > 0.0) {
            return None;
        }
        let t = -(-u * self.norm[c]).ln_1p() / s;
        Some(t.min(self.t_max * (1.0 - f32::EPSILON)))
    }

    /// The density p̄(t) given the transmittance `tr` = e^{−σ_t t} at the four wavelengths (the
    /// integrator has it already for the same distance).
    #[inline]
    pub fn pdf_from_transmittance(&self, tr: Vec4) -> f32 {
        0.25 * (self.scale * tr).element_sum()
    }

    /// The density p̄(t) at distance `t`.
    #[inline]
    pub fn pdf(&self, t: f32) -> f32 {
        self.pdf_from_transmittance(crate::spectrum::exp(-self.sigma_t * t))
    }
}

/// Samples a distance in [0, `t_max`) of [`TruncatedExponential`] (σ_t, `t_max`) at the
/// wavelength chosen by `u_channel`; the returned pdf is the mean of the four pᵢ, which makes
/// `f(t)/pdf` unbiased at every wavelength. `None` if that wavelength cannot scatter.
#[inline]
pub fn sample_truncated_exponential(sigma_t: Vec4, t_max: f32, u_channel: f32, u: f32) -> Option<DistanceSample> {
    let d = TruncatedExponential::new(sigma_t, t_max);
    let t = d.sample(u_channel, u)?;
    Some(DistanceSample { t, pdf: d.pdf(t) })
}

/// The spectral-MIS pdf of [`sample_truncated_exponential`] at distance `t`.
#[inline]
pub fn truncated_exponential_pdf(sigma_t: Vec4, t_max: f32, t: f32) -> f32 {
    TruncatedExponential::new(sigma_t, t_max).pdf(t)
}

/// Samples a free-flight distance of the (untruncated) exponential of σ_t at a wavelength chosen
/// by `u_channel`; ∞ if that wavelength does not interact. Its scatter density is
/// [`free_flight_pdf`] and its probability of passing a distance d is [`free_flight_survival`].
#[inline]
pub fn sample_free_flight(sigma_t: Vec4, u_channel: f32, u: f32) -> f32 {
    let c = ((u_channel * 4.0) as usize).min(3);
    let s = sigma_t[c];
    // 1 − u is exact for the sampler's u (multiples of 2⁻²⁴), so ln(1 − u) is as accurate as ln_1p(−u).
    if s > 0.0 { -(1.0 - u).ln() / s } else { f32::INFINITY }
}

/// The spectral-MIS density ¼ Σᵢ σᵢ e^{−σᵢ t} of a free-flight sample at `t`.
#[inline]
pub fn free_flight_pdf(sigma_t: Vec4, t: f32) -> f32 {
    free_flight_pdf_from_transmittance(sigma_t, crate::spectrum::exp(-sigma_t * t))
}

/// [`free_flight_pdf`] given the transmittance `tr` = e^{−σ_t t} at the distance: ¼ Σᵢ σᵢ trᵢ.
#[inline]
pub fn free_flight_pdf_from_transmittance(sigma_t: Vec4, tr: Vec4) -> f32 {
    0.25 * (sigma_t * tr).element_sum()
}

/// The spectral-MIS probability ¼ Σᵢ e^{−σᵢ d} that a free-flight sample passes `d`.
#[inline]
pub fn free_flight_survival(sigma_t: Vec4, d: f32) -> f32 {
    0.25 * crate::spectrum::exp(-sigma_t * d).element_sum()
}

/// arctan x (Cephes `atanf`, Moshier 1989): reduction to |x| ≤ tan(π/8) by the identities at π/4
/// and π/2, then an odd degree-9 polynomial; relative error below 2⁻²¹. Equiangular sampling's
/// angles ([`crate::phase_equiangular`]; libm's `atanf` is a call and several times slower).
#[inline]
pub(crate) fn atan(x: f32) -> f32 {
    use std::f32::consts::FRAC_PI_4;
    let a = x.abs();
    let (base, r) = if a > 2.414_213_6 {
        (FRAC_PI_2, -1.0 / a)
    } else if a > 0.414_213_57 {
        (FRAC_PI_4, (a - 1.0) / (a + 1.0))
    } else {
        (0.0, a)
    };
    let z = r * r;
    let p = (((8.053_744_5e-2 * z - 1.387_768_6e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * r + r;
    (base + p).copysign(x)
}

/// A uniform choice among `n` ≥ 1 from u ∈ [0, 1): ⌊u n⌋ clamped to n − 1, which is 0 for n = 1
/// without the arithmetic (the caller still draws u, so the random stream is the same).
#[inline(always)]
pub fn uniform_index(u: f32, n: usize) -> usize {
    if n == 1 {
        0
    } else {
        ((u * n as f32) as usize).min(n - 1)
    }
}

/// Veach's power heuristic (β = 2) weight of a sample of pdf `f` against one of pdf `g`.
#[inline]
pub fn power_heuristic(f: f32, g: f32) -> f32 {
    let (f2, g2) = (f * f, g * g);
    if f2 + g2 == 0.0 {
        return 0.0;
    }
    if f2.is_infinite() {
        return 1.0;
    }
    f2 / (f2 + g2)
}

/// Veach's balance heuristic weight of a sample of pdf `f` against one of pdf `g`.
#[inline]
pub fn balance_heuristic(f: f32, g: f32) -> f32 {
    if f + g == 0.0 { 0.0 } else { f / (f + g) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Sampler;
    use crate::testing::{chi_square_1d, chi_square_sphere};

    #[test]
    fn cosine_hemisphere_matches_its_pdf() {
        chi_square_sphere(cosine_hemisphere, |w| cosine_hemisphere_pdf(w.z), 11);
    }

    #[test]
    fn uniform_cone_matches_its_pdf() {
        let cos_max = 0.6f32;
        chi_square_sphere(
            |u| uniform_cone(u, cos_max),
            |w| {
                if w.z >= cos_max {
                    1.0 / (2.0 * PI * (1.0 - cos_max))
                } else {
                    0.0
                }
            },
            12,
        );
    }

    #[test]
    fn spectral_truncated_exponential_matches_its_mixture_pdf() {
        let sigma = Vec4::new(0.3, 0.8, 2.0, 0.05);
        let mut s = Sampler::new(3, 0, 0);
        chi_square_1d(
            |u| sample_truncated_exponential(sigma, 4.0, s.next_f32(), u).unwrap().t,
            |t| truncated_exponential_pdf(sigma, 4.0, t),
            0.0,
            4.0,
            14,
        );
    }

    #[test]
    fn free_flight_pdf_and_survival_are_consistent() {
        // ∫0^d p̄(t) dt + P̄(d) = 1 for any d (trapezoidal quadrature).
        let sigma = Vec4::new(0.3, 0.8, 2.0, 0.0);
        for d in [0.1f32, 1.0, 5.0] {
            let n = 10_000;
            let h = d / n as f32;
            let integral: f32 = (0..n).map(|i| free_flight_pdf(sigma, (i as f32 + 0.5) * h) * h).sum();
            assert!((integral + free_flight_survival(sigma, d) - 1.0).abs() < 1e-4, "{d}");
        }
    }

    #[test]
    fn the_equiangular_arctangent_matches_double_precision() {
        // atan over ±1e4 on a fine grid against f64.
        let mut worst_atan = 0.0f64;
        let mut x = 1e-6f32;
        while x < 1e4 {
            for v in [x, -x] {
                let want = (v as f64).atan();
                worst_atan = worst_atan.max(((atan(v) as f64 - want) / want).abs());
            }
            x *= 1.001;
        }
        assert!(worst_atan < 4.8e-7, "atan: {worst_atan:e}");
        assert_eq!(atan(0.0), 0.0);
        assert_eq!(atan(f32::INFINITY), FRAC_PI_2);
    }

    #[test]
    fn mis_weights_sum_to_one() {
        for (f, g) in [(0.3f32, 0.7f32), (1e-6, 5.0), (2.0, 2.0), (0.0, 1.0)] {
            assert!((power_heuristic(f, g) + power_heuristic(g, f) - 1.0).abs() < 1e-6);
            assert!((balance_heuristic(f, g) + balance_heuristic(g, f) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn frames_are_orthonormal() {
        let mut s = Sampler::new(1, 1, 1);
        for _ in 0..100 {
            let n = uniform_sphere(s.next_2d());
            let f = Frame::from_normal(n);
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5 && f.t.dot(n).abs() < 1e-5);
            let v = uniform_sphere(s.next_2d());
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }
}
