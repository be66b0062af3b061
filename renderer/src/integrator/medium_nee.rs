//! Next-event estimation on medium segments: single scattering toward the lights along every
//! segment a path traces through scattering water, and its splitting near lamps.
//!
//! On a segment [0, t_seg) of the ray o + t ω, `Integrator::scatter_nee` takes the light entries
//! of [`crate::light::sampling::LightSet::nee_entries`] and estimates ∫ T(t) σ_s L_s(t) dt toward each at the
//! distance-sampled scattering point (the truncated exponential of the camera segment, free
//! flight on later ones) and, for a point or spot light, at an equiangular point drawn with
//! [`crate::phase_equiangular::PhaseEquiangular`] (Kulla & Fajardo 2012, the
//! angle drawn uniformly with probability [`crate::phase_equiangular::DEFAULT_UNIFORM_FRACTION`]
//! and else from the phase function, whose density ∝ p(θ)/r² also cancels the forward peak of
//! water's particle phase functions toward a lamp ahead of the segment). [`MediumNee`] says how
//! the two combine: both, by the power heuristic (the default), or one of them per segment by the
//! balance heuristic (one shadow ray instead of two, but more noise at equal time, so an option
//! only). Toward a spot light the equiangular density is restricted to the part of
//! the segment inside the light's outer cone ([`crate::light::cone_interval`], renormalised there
//! and 0 outside, the same density in both MIS weights): the light is dark elsewhere, and a
//! segment that misses the cone gets no NEE toward that spot.
//!
//! Splitting near lamps: the in-scattered glow of a point or spot light seen from a medium point
//! at distance R is ∝ σ_s I / R, so a medium vertex near a lamp draws its next direction, and with
//! it the glow that segment's NEE collects, from a distribution whose spread grows as σ_s / R.
//! Lamps sit beside the camera, where paths start, so in turbid water such vertices are common. A
//! medium vertex at distance R of the nearest point or spot light therefore splits the NEE of its
//! next segment (splitting, the counterpart of Russian roulette; Arvo & Kirk 1990): it draws
//! n = ⌊κ σ̄_s / R⌋ directions (κ = [`NEE_SPLIT_AREA`], σ̄_s the path's mean scattering
//! coefficient, n ≤ [`MAX_NEE_SPLITS`]), traces a segment along each and adds each segment's NEE
//! with weight 1/n; the path continues along the first, whose NEE also has weight 1/n, so the
//! expectation is unchanged. n ∝ σ_s / R follows the size of the glow estimate: the optimal
//! splitting factor grows as the standard deviation of what is split, at a fixed cost per split.

use glam::{Vec3, Vec4};

use super::scatter::PathState;
use super::{Integrator, PathContext};
use crate::light::Light;
use crate::light::cone_interval;
use crate::light::sampling::LightEntry;
use crate::phase_equiangular::PhaseEquiangular;
use crate::sampling::{TruncatedExponential, free_flight_pdf_from_transmittance, power_heuristic, sample_free_flight};
use crate::spectrum::SampledSpectrum;

/// The default medium next-event estimation.
pub const DEFAULT_MEDIUM_NEE: MediumNee = MediumNee::Both;

/// κ of the NEE splitting near lamps (module doc), m²: a medium vertex at distance R of the
/// nearest point or spot light splits its next segment's NEE into ⌊κ σ̄_s / R⌋ segments.
pub const NEE_SPLIT_AREA: f32 = 0.5;
/// The most segments a medium vertex splits its NEE into.
pub const MAX_NEE_SPLITS: u32 = 16;

/// How next-event estimation on a medium segment combines the distance-sampled point with an
/// equiangular point toward a point or spot light (when equiangular sampling is on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MediumNee {
    /// NEE at both points, combined by the power heuristic: two shadow rays per segment.
    Both,
    /// One of the two per segment (one-sample MIS, Veach 1997 §9.2.4): the equiangular point with
    /// probability `equiangular_probability`, else the distance-sampled one, weighted by the
    /// balance heuristic over both densities. One shadow ray per segment; 1 samples
    /// equiangularly only (distance sampling then serves only lights without equiangular sampling).
    OneSample {
        /// Probability of the equiangular strategy, in [0, 1].
        equiangular_probability: f32,
    },
}

/// How the scattering distance of a medium segment was drawn, for the MIS weight of the
/// equiangular sample against it.
#[derive(Clone, Copy, Debug)]
pub(super) enum DistanceDensity {
    /// The truncated exponential of the camera segment.
    Truncated(TruncatedExponential),
    /// Free flight (the later segments), of σ_t.
    FreeFlight(SampledSpectrum),
    /// No distance could be drawn (σ_t = 0 at the chosen wavelength): density 0.
    None,
}

impl DistanceDensity {
    /// The density of a distance whose transmittance is `tr` (e^{−σ_t t}, as the integrator has it).
    #[inline]
    fn pdf(&self, tr: SampledSpectrum) -> f32 {
        match self {
            DistanceDensity::Truncated(d) => d.pdf_from_transmittance(tr),
            DistanceDensity::FreeFlight(sigma_t) => free_flight_pdf_from_transmittance(*sigma_t, tr),
            DistanceDensity::None => 0.0,
        }
    }
}

/// A distance-sampled scattering point on a medium segment: distance, transmittance e^{−σ_t t}
/// there, and the density it was drawn with (computed once, used by NEE and the path weight).
#[derive(Clone, Copy, Debug)]
pub(super) struct ScatterPoint {
    pub t: f32,
    pub tr: SampledSpectrum,
    pub pdf: f32,
}

impl Integrator<'_> {
    /// How many segments a medium vertex at `x` splits its next segment's NEE into: ⌊κ σ̄_s / R⌋
    /// for R the distance to the nearest point or spot light, within [1, [`MAX_NEE_SPLITS`]].
    #[inline]
    pub(super) fn nee_splits(&self, x: Vec3, ctx: &PathContext) -> u32 {
        if self.split_lights.is_empty() {
            return 1;
        }
        let r0 = NEE_SPLIT_AREA * 0.25 * ctx.coeffs.sigma_s.element_sum();
        let r2 = self
            .split_lights
            .iter()
            .map(|p| (*p - x).length_squared())
            .fold(f32::INFINITY, f32::min);
        if !(r2 < r0 * r0) {
            return 1;
        }
        // r0 / R > 1 here; the cast saturates (R = 0 gives u32::MAX before the clamp).
        ((r0 / r2.sqrt()) as u32).clamp(1, MAX_NEE_SPLITS)
    }

    /// Splitting near lamps at medium vertex `x` (vertex number `depth`, reached along `dir_in`):
    /// with n = [`Self::nee_splits`] > 1, the NEE of n − 1 more segments along directions of their
    /// own, each weighted 1/n, and `path.nee_share` = 1/n for the segment the path continues on.
    #[inline]
    pub(super) fn split_nee(&self, x: Vec3, dir_in: Vec3, depth: u32, path: &mut PathState, ctx: &mut PathContext) {
        let splits = self.nee_splits(x, ctx);
        if splits > 1 {
            path.nee_share = 1.0 / splits as f32;
            for _ in 1..splits {
                if let Some(e) = self.sample_medium_direction(x, dir_in, ctx) {
                    let beta_e = path.beta * (e.value / e.pdf) * path.nee_share;
                    path.l += self.split_segment_nee(x, e.dir_out, beta_e, depth, ctx);
                }
            }
        }
    }

    /// The NEE of one extra segment of a split medium vertex `x` (vertex number `depth`) along
    /// `dir`, multiplied by `beta` (the path's throughput after scattering there, times 1/n).
    fn split_segment_nee(
        &self,
        x: Vec3,
        dir: Vec3,
        beta: SampledSpectrum,
        depth: u32,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        let (_, t_seg) = self.trace_segment(x, dir, ctx);
        let scatter = self.free_flight_point(t_seg, ctx);
        let density = DistanceDensity::FreeFlight(ctx.coeffs.sigma_t);
        self.scatter_nee(x, dir, t_seg, density, scatter, beta, depth + 1, ctx)
    }

    /// A free-flight scattering point on a medium segment of length `t_seg`, if one falls on it:
    /// the distance drawn from σ_t's hero-mixture density ([`sample_free_flight`]).
    #[inline]
    pub(super) fn free_flight_point(&self, t_seg: f32, ctx: &mut PathContext) -> Option<ScatterPoint> {
        let sigma_t = ctx.coeffs.sigma_t;
        let t = sample_free_flight(sigma_t, ctx.sampler.next_f32(), ctx.sampler.next_f32());
        (t < t_seg).then(|| {
            let tr = ctx.coeffs.transmittance(t);
            ScatterPoint {
                t,
                tr,
                pdf: free_flight_pdf_from_transmittance(sigma_t, tr),
            }
        })
    }

    /// In-scattered single-scattering light along a medium segment [0, t_seg) of the ray
    /// `origin + t dir`, multiplied by `beta`: next-event estimation at the distance-sampled
    /// point `scatter` (drawn with `density`), and, for a point or spot light, at an
    /// equiangular point; the two combined by the power heuristic. `depth` is the vertex number
    /// the scattering point would have.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn scatter_nee(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_seg: f32,
        density: DistanceDensity,
        scatter: Option<ScatterPoint>,
        beta: SampledSpectrum,
        depth: u32,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        if self.lights.is_empty() || depth > self.settings.max_depth {
            return Vec4::ZERO;
        }
        let last = depth >= self.settings.max_depth;
        let u = ctx.sampler.next_f32();
        let mut l = Vec4::ZERO;
        for &entry in self.lights.nee_entries(u) {
            l += self.scatter_nee_entry(entry, origin, dir, t_seg, density, scatter, beta, last, ctx);
        }
        l
    }

    /// [`Self::scatter_nee`] toward one light entry.
    #[allow(clippy::too_many_arguments)]
    fn scatter_nee_entry(
        &self,
        entry: LightEntry,
        origin: Vec3,
        dir: Vec3,
        t_seg: f32,
        density: DistanceDensity,
        scatter: Option<ScatterPoint>,
        beta: SampledSpectrum,
        last: bool,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        let equiangular_on = |a: f32, b: f32, light: Vec3| {
            PhaseEquiangular::new(
                origin,
                dir,
                light,
                a,
                b,
                &self.angle_density,
                self.equiangular_uniform_fraction,
            )
        };
        let equiangular = match self.lights.delta_light(entry) {
            Some(Light::Point { position, .. }) if self.settings.equiangular => equiangular_on(0.0, t_seg, *position),
            Some(Light::Spot {
                position,
                axis,
                cos_outer,
                ..
            }) if self.settings.equiangular => {
                if self.cone_clipping {
                    // The spot is dark outside its outer cone: sample only the lit part of the segment.
                    let Some((a, b)) = cone_interval(origin, dir, *position, *axis, *cos_outer, 0.0, t_seg) else {
                        return Vec4::ZERO;
                    };
                    equiangular_on(a, b, *position)
                } else {
                    equiangular_on(0.0, t_seg, *position)
                }
            }
            _ => None,
        };
        let coeffs = ctx.coeffs;
        let mut l = Vec4::ZERO;
        match self.medium_nee {
            MediumNee::Both => {
                if let Some(sp) = scatter {
                    let p_d = sp.pdf;
                    let w = equiangular
                        .as_ref()
                        .map_or(1.0, |eq| power_heuristic(p_d, eq.pdf(sp.t)));
                    let x = origin + sp.t * dir;
                    let ld = self.light_nee_medium(entry, x, dir, last, ctx);
                    l += beta * sp.tr * coeffs.sigma_s * ld * (w / p_d);
                }
                if let Some(eq) = equiangular {
                    let t = eq.sample(ctx.sampler.next_f32());
                    if t > 0.0 && t < t_seg {
                        let p_e = eq.density(t);
                        let tr = coeffs.transmittance(t);
                        let w = power_heuristic(p_e, density.pdf(tr));
                        let x = origin + t * dir;
                        let ld = self.light_nee_medium(entry, x, dir, last, ctx);
                        l += beta * tr * coeffs.sigma_s * ld * (w / p_e);
                    }
                }
            }
            MediumNee::OneSample {
                equiangular_probability,
            } => {
                // One strategy per segment, chosen with probability c_e (equiangular) or 1 − c_e
                // (the distance sample), weighted by the balance heuristic over both:
                // f / (c_e p_e + (1 − c_e) p_d).
                let c_e = match (&equiangular, &density) {
                    (None, _) => 0.0,
                    (Some(_), DistanceDensity::None) => 1.0,
                    (Some(_), _) => equiangular_probability,
                };
                let pick_equiangular = c_e >= 1.0 || (c_e > 0.0 && ctx.sampler.next_f32() < c_e);
                if pick_equiangular {
                    if let Some(eq) = equiangular {
                        let t = eq.sample(ctx.sampler.next_f32());
                        if t > 0.0 && t < t_seg {
                            let tr = coeffs.transmittance(t);
                            let p = c_e * eq.density(t) + (1.0 - c_e) * density.pdf(tr);
                            let x = origin + t * dir;
                            let ld = self.light_nee_medium(entry, x, dir, last, ctx);
                            l += beta * tr * coeffs.sigma_s * ld * (1.0 / p);
                        }
                    }
                } else if let Some(sp) = scatter {
                    let p_e = equiangular.as_ref().map_or(0.0, |eq| eq.pdf(sp.t));
                    let p = (1.0 - c_e) * sp.pdf + c_e * p_e;
                    let x = origin + sp.t * dir;
                    let ld = self.light_nee_medium(entry, x, dir, last, ctx);
                    l += beta * sp.tr * coeffs.sigma_s * ld * (1.0 / p);
                }
            }
        }
        l
    }

    /// NEE from a medium point toward light `entry`: phase × incident light / selection pdf,
    /// MIS-weighted against phase sampling for area lights (weight 1 on the path's last vertex).
    #[inline]
    fn light_nee_medium(
        &self,
        entry: LightEntry,
        x: Vec3,
        dir_in: Vec3,
        last: bool,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        let Some(ls) = self.lights.sample(entry, x, &mut ctx.light_query()) else {
            return Vec4::ZERO;
        };
        let phase = &self.scene.medium.phase;
        let f = phase.eval(&ctx.wl, dir_in, ls.wi);
        let select_pdf = self.lights.select_pdf();
        let w = if ls.pdf.is_infinite() || last {
            1.0
        } else {
            // Against the direction sampling of a medium vertex, lobes included.
            let p_dir = self.medium_direction_mixture(
                phase.pdf(&ctx.wl, dir_in, ls.wi),
                self.medium_glow_pdf_sum(x, ls.wi, None),
            );
            power_heuristic(ls.pdf * select_pdf, p_dir)
        };
        let p = if ls.pdf.is_infinite() { 1.0 } else { ls.pdf };
        f * ls.li * (w / (p * select_pdf))
    }
}
