//! Light sources: point, spot and directional lights with emission spectra, and area lights
//! (emissive triangles).
//!
//! Units: a point or spot light's `intensity` I₀ is in W/sr (luminance-weighted, see
//! [`crate::illuminant`]); its spectral intensity is I(λ) = I₀ S(λ) with S normalised. A
//! directional light's `irradiance` E is in W/m² on a surface facing it. An emitter's `radiance`
//! is in W/(m² sr). The spot profile is pbrt-v4's: I(θ) = I₀ smoothstep(cos θ_outer, cos θ_inner, cos θ).
//!
//! [`cone_interval`] gives the part of a ray segment inside a spot's outer cone (where it can be
//! lit at all), to which the integrator restricts equiangular sampling.
//!
//! [`sampling`]: the scene's light set for next-event estimation, the uniform choice of one of
//! its entries, and the sample of each kind of light from a shading point.

pub mod sampling;

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use crate::sampling::Frame;
use crate::spectrum::Spectrum;

/// A light with a position or direction (the delta lights). A closed list, matched per shadow ray.
#[derive(Clone, Debug)]
pub enum Light {
    /// An isotropic point light.
    Point {
        /// Position, metres.
        position: Vec3,
        /// Intensity I₀, W/sr.
        intensity: f32,
        /// Normalised emission spectrum.
        spectrum: Spectrum,
    },
    /// A spot light: a point light whose intensity falls off smoothly outside a cone.
    Spot {
        /// Position, metres.
        position: Vec3,
        /// Unit axis of the beam.
        axis: Vec3,
        /// Intensity on the axis I₀, W/sr.
        intensity: f32,
        /// cos of the half-angle inside which the intensity is I₀.
        cos_inner: f32,
        /// cos of the half-angle outside which the intensity is 0.
        cos_outer: f32,
        /// Normalised emission spectrum.
        spectrum: Spectrum,
    },
    /// Light arriving from one direction (the sun), entering the water at its surface.
    Directional {
        /// Unit direction the light travels in.
        direction: Vec3,
        /// Irradiance on a surface facing the light, at the water surface, W/m².
        irradiance: f32,
        /// Normalised emission spectrum.
        spectrum: Spectrum,
    },
}

/// smoothstep(e0, e1, x) = 3s² − 2s³ with s = clamp((x − e0)/(e1 − e0), 0, 1).
#[inline]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    if e1 <= e0 {
        return if x >= e1 { 1.0 } else { 0.0 };
    }
    let s = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

impl Light {
    /// The position of a point or spot light.
    pub fn position(&self) -> Option<Vec3> {
        match self {
            Light::Point { position, .. } | Light::Spot { position, .. } => Some(*position),
            Light::Directional { .. } => None,
        }
    }

    /// The normalised spectrum.
    pub fn spectrum(&self) -> &Spectrum {
        match self {
            Light::Point { spectrum, .. } | Light::Spot { spectrum, .. } | Light::Directional { spectrum, .. } => {
                spectrum
            }
        }
    }

    /// The scalar intensity (W/sr) a point or spot light emits along unit direction `w` (from the
    /// light outward); the irradiance for a directional light.
    #[inline]
    pub fn scalar_emission(&self, w: Vec3) -> f32 {
        match self {
            Light::Point { intensity, .. } => *intensity,
            Light::Spot {
                axis,
                intensity,
                cos_inner,
                cos_outer,
                ..
            } => intensity * smoothstep(*cos_outer, *cos_inner, axis.dot(w)),
            Light::Directional { irradiance, .. } => *irradiance,
        }
    }

    /// Total emitted power Φ of a point or spot light, W (∫ I dω).
    pub fn power(&self) -> f32 {
        match self {
            Light::Point { intensity, .. } => 4.0 * PI * intensity,
            Light::Spot {
                intensity,
                cos_inner,
                cos_outer,
                ..
            } => 2.0 * PI * intensity * spot_profile_mass(*cos_inner, *cos_outer),
            Light::Directional { .. } => f32::INFINITY,
        }
    }

    /// Checks the parameters: positions within [`crate::check::MAX_COORDINATE_M`] of the
    /// origin, powers in [0, [`crate::check::MAX_POWER`]].
    pub fn validate(&self) -> Result<(), LightError> {
        let coordinate = crate::check::Interval::coordinate();
        let placed = |p: &Vec3| p.to_array().iter().all(|&c| coordinate.contains(c as f64));
        let (v, what) = match self {
            Light::Point {
                intensity, position, ..
            } => {
                if !placed(position) {
                    return Err(LightError::Position(*position));
                }
                (*intensity, "intensity")
            }
            Light::Spot {
                intensity,
                cos_inner,
                cos_outer,
                axis,
                position,
                ..
            } => {
                if !(cos_inner >= cos_outer) {
                    return Err(LightError::Cone);
                }
                if !(*cos_outer > -1.0 && *cos_inner <= 1.0 && axis.is_finite()) {
                    return Err(LightError::ConeRange);
                }
                if !placed(position) {
                    return Err(LightError::Position(*position));
                }
                (*intensity, "intensity")
            }
            Light::Directional {
                irradiance, direction, ..
            } => {
                if !direction.is_finite() || direction.length_squared() == 0.0 {
                    return Err(LightError::Direction);
                }
                (*irradiance, "irradiance")
            }
        };
        crate::check::Interval::power()
            .check(v as f64)
            .map_err(|source| LightError::Power { what, source })
    }
}

/// What is wrong with a [`Light`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LightError {
    /// The position is not finite or too far from the origin.
    #[error("position {0} must be finite and within {max} m of the origin", max = crate::check::MAX_COORDINATE_M)]
    Position(Vec3),
    /// The inner cone is wider than the outer one.
    #[error("inner cone angle must not exceed the outer one")]
    Cone,
    /// A cone angle out of [0, 180) degrees, or a non-finite axis.
    #[error("cone angles must lie in [0, 180) degrees and the axis must be finite")]
    ConeRange,
    /// A directional light without a direction.
    #[error("direction must be a finite non-zero vector")]
    Direction,
    /// The intensity or irradiance out of range.
    #[error("{what}: {source}")]
    Power {
        /// `intensity` or `irradiance`.
        what: &'static str,
        /// The value and its range.
        source: crate::check::OutOfRange,
    },
}

/// ∫ smoothstep(c_o, c_i, c) dc over c ∈ [−1, 1] = (1 − c_i) + (c_i − c_o)/2.
#[inline]
pub fn spot_profile_mass(cos_inner: f32, cos_outer: f32) -> f32 {
    (1.0 - cos_inner) + 0.5 * (cos_inner - cos_outer)
}

/// Samples an emission direction of a spot light proportionally to its intensity profile (for
/// light tracing): cos θ from the profile's inverse CDF (constant on [c_i, 1], smoothstep on
/// [c_o, c_i], the quartic CDF inverted by Newton–bisection), φ uniform. Returns (direction, pdf per sr).
pub fn sample_spot_emission(axis: Vec3, cos_inner: f32, cos_outer: f32, u: Vec2) -> (Vec3, f32) {
    let mass = spot_profile_mass(cos_inner, cos_outer);
    let flat = 1.0 - cos_inner;
    let v = u.x * mass;
    let cos = if v < flat || cos_inner <= cos_outer {
        1.0 - v.min(flat)
    } else {
        // On the ramp, with s = (c − c_o)/(c_i − c_o): mass above c is
        // flat + (c_i − c_o)(1/2 − s³ + s⁴/2). Solve for s with Newton, bracketed in [0, 1].
        let w = cos_inner - cos_outer;
        let target = 0.5 - (v - flat) / w; // = s³ − s⁴/2
        let (mut lo, mut hi, mut s) = (0.0f32, 1.0f32, 0.5f32);
        for _ in 0..40 {
            let f = s * s * s - 0.5 * s * s * s * s - target;
            if f > 0.0 {
                hi = s
            } else {
                lo = s
            }
            let df = 3.0 * s * s - 2.0 * s * s * s;
            let next = if df > 1e-8 { s - f / df } else { 0.5 * (lo + hi) };
            s = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
            if (hi - lo) < 1e-7 {
                break;
            }
        }
        cos_outer + s * w
    };
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let dir = Frame::from_normal(axis).to_world(Vec3::new(sin * phi.cos(), sin * phi.sin(), cos));
    let pdf = smoothstep(cos_outer, cos_inner, cos) / (2.0 * PI * mass);
    (dir, pdf)
}

/// The part of the segment `origin + t dir`, t ∈ [`t_min`, `t_max`] (unit `dir`, `t_max` may be
/// ∞), that lies inside the convex cone of half-angle acos(`cos_angle`) about the unit `axis`
/// with its apex at `apex`: {x : axis·(x − apex) ≥ cos_angle |x − apex|}. A line meets a convex
/// cone in one interval (possibly empty or unbounded), found from the quadratic
/// g(t) = (axis·u)² − cos²|u|², u = origin − apex + t dir: g ≥ 0 holds on the double cone, and the
/// piece with axis·u ≥ 0 is the forward nappe. Each end r is moved out by (1 + |origin − apex| +
/// |r|)·2⁻¹² so that rounding never cuts off part of the cone (the caller samples a superset).
///
/// `None` when the segment misses the cone. Only for `cos_angle` > 0 (half-angles below 90°, the
/// cone is convex); for wider cones the whole segment is returned.
#[inline]
pub fn cone_interval(
    origin: Vec3,
    dir: Vec3,
    apex: Vec3,
    axis: Vec3,
    cos_angle: f32,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32)> {
    if !(t_max > t_min) {
        return None;
    }
    if !(cos_angle > 0.0) {
        return Some((t_min, t_max));
    }
    // In f64: the quadratic's coefficients cancel for rays near the cone's surface.
    let (w, d, a) = ((origin - apex).as_dvec3(), dir.as_dvec3(), axis.as_dvec3());
    let k2 = f64::from(cos_angle) * f64::from(cos_angle);
    let (da, wa) = (d.dot(a), w.dot(a));
    let qa = da * da - k2 * d.dot(d);
    let half_b = wa * da - k2 * w.dot(d);
    let qc = wa * wa - k2 * w.dot(w);
    let disc = (half_b * half_b - qa * qc).max(0.0);
    // The roots by the stable form q = −(b/2 + sign(b/2)·√disc): t = q/A and C/q.
    let q = -(half_b + disc.sqrt().copysign(half_b));
    let (lo, hi) = if qa.abs() < 1e-12 {
        // The ray is parallel to the cone's surface: g is linear, one root C / (−2·b/2).
        if half_b == 0.0 {
            return Some((t_min, t_max));
        }
        let r = -qc / (2.0 * half_b);
        // The forward nappe lies on the side where axis·u grows.
        if da > 0.0 {
            (r, f64::INFINITY)
        } else {
            (f64::NEG_INFINITY, r)
        }
    } else {
        let (r1, r2) = {
            let x = q / qa;
            let y = if q != 0.0 { qc / q } else { x };
            (x.min(y), x.max(y))
        };
        if qa > 0.0 {
            // Steeper than the cone: the line crosses both nappes, (−∞, r1] and [r2, ∞).
            if da > 0.0 {
                (r2, f64::INFINITY)
            } else {
                (f64::NEG_INFINITY, r1)
            }
        } else {
            // Shallower: inside [r1, r2] of one nappe, or missing the cone.
            if half_b * half_b - qa * qc < 0.0 || wa + 0.5 * (r1 + r2) * da < 0.0 {
                return None;
            }
            (r1, r2)
        }
    };
    let margin = |t: f64| (1.0 + w.length() + t.abs()) * (1.0 / 4096.0);
    let lo = (lo - margin(lo)).max(f64::from(t_min)) as f32;
    let hi = (hi + margin(hi)).min(f64::from(t_max)) as f32;
    (hi > lo).then_some((lo, hi))
}

/// An emitting surface's emission: radiance (W m⁻² sr⁻¹) times a normalised spectrum, from the
/// front face only unless `two_sided`.
#[derive(Clone, Debug)]
pub struct Emission {
    /// Radiance, W/(m² sr).
    pub radiance: f32,
    /// Normalised spectrum.
    pub spectrum: Spectrum,
    /// Whether both faces emit.
    pub two_sided: bool,
}

/// Every emissive triangle of the scene, sampled uniformly by area.
#[derive(Clone, Debug, Default)]
pub struct AreaLights {
    /// (mesh, triangle) of each emissive triangle.
    pub triangles: Vec<(u32, u32)>,
    /// Cumulative areas, m².
    pub cdf: Vec<f32>,
    /// Total area, m².
    pub total_area: f32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::chi_square_sphere;

    #[test]
    fn spot_emission_sampling_matches_its_pdf() {
        let axis = Vec3::new(0.2, -0.3, 0.9).normalize();
        let (ci, co) = (25f32.to_radians().cos(), 40f32.to_radians().cos());
        chi_square_sphere(
            |u| sample_spot_emission(axis, ci, co, u).0,
            |w| smoothstep(co, ci, axis.dot(w)) / (2.0 * PI * spot_profile_mass(ci, co)),
            31,
        );
    }

    #[test]
    fn spot_power_matches_quadrature_of_its_profile() {
        let (ci, co) = (20f32.to_radians().cos(), 35f32.to_radians().cos());
        let spot = Light::Spot {
            position: Vec3::ZERO,
            axis: Vec3::Z,
            intensity: 3.0,
            cos_inner: ci,
            cos_outer: co,
            spectrum: Spectrum::constant(1.0),
        };
        let n = 100_000;
        let q: f64 = (0..n)
            .map(|i| {
                let c = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
                3.0 * smoothstep(co, ci, c as f32) as f64 * 2.0 * std::f64::consts::PI * 2.0 / n as f64
            })
            .sum();
        assert!((spot.power() as f64 / q - 1.0).abs() < 1e-4, "{} vs {q}", spot.power());
    }

    #[test]
    fn the_cone_interval_matches_brute_force_membership_along_random_rays() {
        // Random rays (origins around the apex, some within 1 mm of it and some behind the light),
        // random cones of 5°–85°: every point of the segment inside the cone (by the definition,
        // in f64) lies in the interval, and every point of the interval shrunk by its margin is
        // inside. 2001 points per ray.
        use crate::rng::Sampler;
        use crate::sampling::uniform_sphere;
        let mut s = Sampler::new(11, 0, 0);
        let (mut inside_rays, mut missing_rays, mut unbounded) = (0, 0, 0);
        for i in 0..4000 {
            let apex = Vec3::new(0.3, -0.2, 0.5);
            let axis = uniform_sphere(s.next_2d());
            let half_angle = (5.0 + 80.0 * s.next_f32()).to_radians();
            let cos_angle = half_angle.cos();
            let dir = uniform_sphere(s.next_2d());
            let radius = match i % 4 {
                0 => 1e-3,
                1 => 0.3,
                _ => 3.0,
            };
            let mut origin = apex + radius * s.next_f32() * uniform_sphere(s.next_2d());
            if i % 5 == 0 {
                // Behind the light: the ray starts on the far side of the apex from the beam.
                origin = apex - axis * (0.5 + s.next_f32()) + 0.2 * uniform_sphere(s.next_2d());
            }
            let t_max = if i % 7 == 0 {
                f32::INFINITY
            } else {
                0.5 + 6.0 * s.next_f32()
            };
            let t_end = if t_max.is_finite() { t_max } else { 50.0 };
            let inside = |t: f32| {
                let u = (origin + t * dir - apex).as_dvec3();
                axis.as_dvec3().dot(u) >= f64::from(cos_angle) * u.length()
            };
            let interval = cone_interval(origin, dir, apex, axis, cos_angle, 0.0, t_max);
            let n = 2000;
            let ts = (0..=n).map(|k| (t_end * k as f32 / n as f32).min(t_end));
            match interval {
                None => {
                    missing_rays += 1;
                    for t in ts {
                        assert!(!inside(t), "ray {i}: t = {t} inside but no interval");
                    }
                }
                Some((lo, hi)) => {
                    inside_rays += 1;
                    unbounded += usize::from(hi.is_infinite());
                    assert!(lo >= 0.0 && hi <= t_max && lo < hi, "ray {i}: [{lo}, {hi}]");
                    let margin = |t: f32| (1.0 + (origin - apex).length() + t.abs()) / 4096.0 * 1.01;
                    for t in ts {
                        if inside(t) {
                            assert!(t >= lo && t <= hi, "ray {i}: t = {t} inside, interval [{lo}, {hi}]");
                        } else if t > lo + margin(lo) && t < hi - margin(hi) {
                            panic!("ray {i}: t = {t} outside the cone, in the interval [{lo}, {hi}]");
                        }
                    }
                }
            }
        }
        // The rays exercise every case.
        assert!(
            inside_rays > 500 && missing_rays > 500 && unbounded > 20,
            "{inside_rays} {missing_rays} {unbounded}"
        );
        // Wide cones are returned whole; a ray through the apex along the axis is inside everywhere.
        assert_eq!(
            cone_interval(Vec3::ZERO, Vec3::X, Vec3::ZERO, Vec3::Z, -0.1, 0.0, 2.0),
            Some((0.0, 2.0))
        );
        let (lo, hi) = cone_interval(Vec3::new(0.0, 0.0, -1.0), Vec3::Z, Vec3::ZERO, Vec3::Z, 0.9, 0.0, 3.0).unwrap();
        assert!((lo - 1.0).abs() < 1e-3 && hi == 3.0, "[{lo}, {hi}]");
    }

    #[test]
    fn negative_power_is_rejected() {
        let l = Light::Point {
            position: Vec3::ZERO,
            intensity: -1.0,
            spectrum: Spectrum::constant(1.0),
        };
        assert!(l.validate().is_err());
    }
}
