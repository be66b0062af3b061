//! Sampling routines and their pdfs: directions (cosine-weighted hemisphere, uniform sphere and
//! cone), distances in a homogeneous medium (exponential, with spectral MIS over the path's
//! wavelengths), equiangular distances toward a point light (Kulla & Fajardo 2012), and the
//! multiple-importance-sampling heuristics (Veach 1997, ch. 9).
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

/// Equiangular sampling of a distance along a ray segment toward a point (Kulla & Fajardo 2012,
/// "Importance Sampling Techniques for Path Tracing in Participating Media", EGSR): with Δ the
/// distance along the ray to the point's foot and D the point's distance from the ray,
/// p(t) = D / ((θ_b − θ_a)(D² + (t − Δ)²)) on [t_min, t_max], which cancels the 1/r² of the light.
/// The interval may be any part of a segment (the integrator clips it to a spot light's cone); the
/// density is 0 outside it.
#[derive(Clone, Copy, Debug)]
pub struct Equiangular {
    delta: f32,
    d: f32,
    theta_a: f32,
    theta_b: f32,
    t_min: f32,
    t_max: f32,
}

impl Equiangular {
    /// The distribution along `origin + t dir` (unit `dir`) for `t` in [t_min, t_max] toward `light`.
    /// `None` when the light lies on the ray's line (D = 0), where it does not exist.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3, light: Vec3, t_min: f32, t_max: f32) -> Option<Self> {
        let delta = (light - origin).dot(dir);
        let d = (light - origin - delta * dir).length();
        if !(d > 1e-7) || !(t_max > t_min) {
            return None;
        }
        let theta_a = atan((t_min - delta) / d);
        let theta_b = if t_max.is_finite() {
            atan((t_max - delta) / d)
        } else {
            FRAC_PI_2
        };
        (theta_b > theta_a).then_some(Self {
            delta,
            d,
            theta_a,
            theta_b,
            t_min,
            t_max,
        })
    }

    /// A distance from u ∈ [0, 1).
    #[inline]
    pub fn sample(&self, u: f32) -> f32 {
        let theta = self.theta_a + u * (self.theta_b - self.theta_a);
        self.delta + self.d * tan(theta)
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
        self.d / ((self.theta_b - self.theta_a) * (self.d * self.d + x * x))
    }
}

/// arctan x (Cephes `atanf`, Moshier 1989): reduction to |x| ≤ tan(π/8) by the identities at π/4
/// and π/2, then an odd degree-9 polynomial; relative error below 2⁻²¹. Equiangular sampling's
/// angles (libm's `atanf` is a call and several times slower).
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

/// tan x for |x| < π/2 (Cephes `tanf`, Moshier 1989): reduction by multiples of π/4 in three
/// parts (Cody & Waite), a degree-13 odd polynomial, and −1/tan for the upper octant; relative
/// error below 2⁻²⁰ except within 2⁻²⁰ of ±π/2.
#[inline]
fn tan(x: f32) -> f32 {
    const DP1: f32 = 0.785_156_25;
    const DP2: f32 = 2.418_756_5e-4;
    const DP3: f32 = 3.774_895e-8;
    let a = x.abs();
    let mut j = (a * (4.0 / PI)) as u32;
    if j & 1 == 1 {
        j += 1;
    }
    let y = j as f32;
    let z = ((a - y * DP1) - y * DP2) - y * DP3;
    let zz = z * z;
    let t = if a > 1e-4 {
        let mut p = 9.385_402e-3;
        for c in [
            3.119_922_3e-3,
            2.443_013_6e-2,
            5.341_128e-2,
            1.333_88e-1,
            3.333_315_7e-1,
        ] {
            p = p * zz + c;
        }
        p * zz * z + z
    } else {
        z
    };
    let t = if j & 2 == 2 { -1.0 / t } else { t };
    t.copysign(x)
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
    fn equiangular_matches_its_pdf() {
        let eq = Equiangular::new(Vec3::ZERO, Vec3::X, Vec3::new(1.5, 0.4, 0.0), 0.0, 5.0).unwrap();
        chi_square_1d(|u| eq.sample(u), |t| eq.pdf(t), 0.0, 5.0, 13);
        let open = Equiangular::new(Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.5, 0.3), 0.0, f32::INFINITY).unwrap();
        // On an unbounded segment, test the distribution on [0, 20] (it carries most mass there).
        let mass: f32 = {
            let n = 20000;
            (0..n)
                .map(|i| open.pdf(20.0 * (i as f32 + 0.5) / n as f32) * 20.0 / n as f32)
                .sum()
        };
        assert!(mass > 0.9 && mass < 1.0, "{mass}");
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
    fn the_equiangular_trigonometry_matches_double_precision() {
        // atan over ±1e4 and tan over (−π/2, π/2) on fine grids against f64.
        let (mut worst_atan, mut worst_tan) = (0.0f64, 0.0f64);
        let mut x = 1e-6f32;
        while x < 1e4 {
            for v in [x, -x] {
                let want = (v as f64).atan();
                worst_atan = worst_atan.max(((atan(v) as f64 - want) / want).abs());
            }
            x *= 1.001;
        }
        let n = 200_000;
        for i in 1..n {
            let th = (-FRAC_PI_2 + PI * i as f32 / n as f32) * (1.0 - 1e-6);
            let want = (th as f64).tan();
            worst_tan = worst_tan.max(((tan(th) as f64 - want) / want).abs());
        }
        assert!(worst_atan < 4.8e-7, "atan: {worst_atan:e}");
        assert!(worst_tan < 9.6e-7, "tan: {worst_tan:e}");
        assert_eq!((atan(0.0), tan(0.0)), (0.0, 0.0));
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
