//! Scattering at the vertices of a path: the per-kind blocks of the path loop
//! ([`Integrator::radiance_from`]), and next-event estimation at diffuse surfaces.
//!
//! A diffuse vertex takes one NEE sample toward a light entry chosen uniformly (weighted by the
//! power heuristic against its own bounce density for area lights) and bounces from the cosine /
//! glow-lobe mixture ([`DiffuseSampling`]); a dielectric reflects or refracts in proportion to
//! Fresnel; a medium vertex draws its next direction from the phase / glow-lobe mixture and
//! splits its next segment's NEE near a lamp ([`super::medium_nee`]); a Fresnel reflection under
//! the water surface continues along the reflected direction. [`PathState::survives_roulette`]
//! is the path's Russian roulette.

use glam::{Vec3, Vec4};

use super::{Integrator, PathContext};
use crate::accel::{SurfaceHit, ray_epsilon};
use crate::light::sampling::LightEntry;
use crate::material::{Material, fresnel_dielectric, reflect, refract};
use crate::rng::Sampler;
use crate::sampling::power_heuristic;
use crate::spectrum::SampledSpectrum;
use crate::texture::Texture;

use super::glow::DiffuseSampling;

/// Where a path goes on from a vertex: the next segment's origin and direction, and the density
/// the direction was drawn with (∞ for a specular one), for the MIS weight of an emitter it hits.
pub(super) struct Bounce {
    pub origin: Vec3,
    pub dir: Vec3,
    pub pdf: f32,
}

/// What a path carries from vertex to vertex.
pub(super) struct PathState {
    /// The radiance gathered so far (already multiplied by the throughput).
    pub l: SampledSpectrum,
    /// The throughput β.
    pub beta: SampledSpectrum,
    /// g of the integrator's module doc: Π over the vertices of (the density a direction was
    /// drawn with) / (the density of plain cosine or phase sampling), what the glow lobes took out
    /// of β in anticipation of a light's glow, given back to Russian roulette.
    pub guide: f32,
    /// The weight of the next segment's NEE: 1/n after a vertex that split it n ways.
    pub nee_share: f32,
}

impl PathState {
    /// A path with throughput `beta` and nothing gathered yet.
    #[inline]
    pub fn new(beta: SampledSpectrum) -> Self {
        Self {
            l: Vec4::ZERO,
            beta,
            guide: 1.0,
            nee_share: 1.0,
        }
    }

    /// Russian roulette on the throughput the path would have had without the glow lobes, β · g
    /// (the integrator's module doc): survival with q = min(0.95, max β · g), the survivor's β
    /// divided by q. Any q in (0, 1] that depends only on the path so far keeps the estimate
    /// unbiased. A NaN (β = 0 with g = ∞) ends the path before `min` could hide it.
    #[inline]
    pub fn survives_roulette(&mut self, sampler: &mut Sampler) -> bool {
        let throughput = self.beta.max_element() * self.guide;
        if !(throughput > 0.0) {
            return false;
        }
        let q = throughput.min(0.95);
        if sampler.next_f32() >= q {
            return false;
        }
        self.beta /= q;
        true
    }
}

/// The bounce at a Fresnel reflection under the water surface at `x`, leaving along `dir_out`.
#[inline]
pub(super) fn leave_water_surface(x: Vec3, dir_out: Vec3, last: bool) -> Option<Bounce> {
    if last {
        return None;
    }
    Some(Bounce {
        origin: x - Vec3::Z * ray_epsilon(x),
        dir: dir_out,
        pdf: f32::INFINITY,
    })
}

impl Integrator<'_> {
    /// Scatters at a surface hit `h` reached along `ray_dir` (its reflectance `known_rgb` when it
    /// was looked up already): NEE and a new direction at a diffuse surface, reflection or
    /// refraction at a dielectric. `None` ends the path.
    #[inline]
    pub(super) fn scatter_surface(
        &self,
        h: &SurfaceHit,
        known_rgb: Option<Vec3>,
        ray_dir: Vec3,
        last: bool,
        path: &mut PathState,
        ctx: &mut PathContext,
    ) -> Option<Bounce> {
        let mesh = &self.scene.geometry.meshes[h.mesh as usize];
        match &self.scene.materials[mesh.material] {
            Material::Diffuse { albedo } => self.scatter_diffuse(h, albedo, known_rgb, last, path, ctx),
            Material::Dielectric { ior } => self.scatter_dielectric(h, *ior, ray_dir, last, path, ctx),
        }
    }

    /// Scatter at a diffuse surface: NEE, then a bounce from the cosine / glow-lobe mixture
    /// ([`DiffuseSampling`]).
    #[inline]
    fn scatter_diffuse(
        &self,
        h: &SurfaceHit,
        albedo: &Texture,
        known_rgb: Option<Vec3>,
        last: bool,
        path: &mut PathState,
        ctx: &mut PathContext,
    ) -> Option<Bounce> {
        ctx.specular_chain = false;
        let rho = match known_rgb {
            Some(rgb) => albedo.reflectance_given(rgb, h.uv, &ctx.basis, &ctx.wl),
            None => albedo.reflectance(h.uv, h.p, &ctx.basis, &ctx.wl),
        };
        let sampling = self.diffuse_sampling(h.p, ctx);
        path.l += path.beta * rho * self.surface_nee(h, &sampling, last, ctx);
        if last {
            return None;
        }
        let (wi, pdf) = sampling.sample(h.ns, ctx.sampler);
        let cos = wi.dot(h.ns);
        if wi.dot(h.ng) <= 0.0 || cos <= 0.0 || !(pdf > 0.0) {
            return None;
        }
        // f cos / pdf = (ρ/π) cos / p_mix (= ρ for plain cosine sampling).
        path.beta *= rho * (cos / (std::f32::consts::PI * pdf));
        path.guide *= pdf / (cos / std::f32::consts::PI);
        Some(Bounce {
            origin: h.p + h.ng * ray_epsilon(h.p),
            dir: wi,
            pdf,
        })
    }

    /// Reflect or refract at a dielectric, chosen in proportion to Fresnel.
    #[inline]
    fn scatter_dielectric(
        &self,
        h: &SurfaceHit,
        ior: f32,
        ray_dir: Vec3,
        last: bool,
        path: &mut PathState,
        ctx: &mut PathContext,
    ) -> Option<Bounce> {
        if last {
            return None;
        }
        let eta = if h.front_face { ior } else { 1.0 / ior };
        let cos_i = -ray_dir.dot(h.ng);
        let f = fresnel_dielectric(cos_i, eta);
        let u = ctx.sampler.next_f32();
        Some(match refract(ray_dir, h.ng, eta).filter(|_| u >= f) {
            Some(t) => {
                // Radiance is scaled by 1/η² across the interface (Veach 1997 §5.2).
                path.beta /= eta * eta;
                ctx.in_clear = h.front_face;
                Bounce {
                    origin: h.p - h.ng * ray_epsilon(h.p),
                    dir: t,
                    pdf: f32::INFINITY,
                }
            }
            None => Bounce {
                origin: h.p + h.ng * ray_epsilon(h.p),
                dir: reflect(ray_dir, h.ng),
                pdf: f32::INFINITY,
            },
        })
    }

    /// Scatter at a medium vertex `x` (vertex number `depth`) reached along `dir_in`: a new
    /// direction from the phase / glow-lobe mixture, with the next segment's NEE split near a lamp.
    #[inline]
    pub(super) fn scatter_medium(
        &self,
        x: Vec3,
        dir_in: Vec3,
        depth: u32,
        last: bool,
        path: &mut PathState,
        ctx: &mut PathContext,
    ) -> Option<Bounce> {
        ctx.specular_chain = false;
        if last {
            return None;
        }
        let d = self.sample_medium_direction(x, dir_in, ctx)?;
        self.split_nee(x, dir_in, depth, path, ctx);
        path.beta *= d.value / d.pdf;
        path.guide *= d.pdf / d.phase_pdf;
        Some(Bounce {
            origin: x,
            dir: d.dir_out,
            pdf: d.pdf,
        })
    }

    /// NEE from a diffuse surface point: (1/π) cos × incident light / pdf (the caller multiplies by ρ).
    fn surface_nee(
        &self,
        h: &SurfaceHit,
        sampling: &DiffuseSampling,
        last: bool,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        if self.lights.is_empty() {
            return Vec4::ZERO;
        }
        let u = ctx.sampler.next_f32();
        let mut l = Vec4::ZERO;
        for &entry in self.lights.nee_entries(u) {
            l += self.surface_nee_entry(entry, h, sampling, last, ctx);
        }
        l
    }

    /// [`Self::surface_nee`] toward one light entry.
    fn surface_nee_entry(
        &self,
        entry: LightEntry,
        h: &SurfaceHit,
        sampling: &DiffuseSampling,
        last: bool,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        let x = h.p + h.ng * ray_epsilon(h.p);
        let Some(ls) = self.lights.sample(entry, x, &mut ctx.light_query()) else {
            return Vec4::ZERO;
        };
        if ls.wi.dot(h.ng) <= 0.0 {
            return Vec4::ZERO;
        }
        let cos = ls.wi.dot(h.ns).max(0.0);
        let bsdf_pdf = sampling.pdf(h.ns, ls.wi);
        let select_pdf = self.lights.select_pdf();
        let w = if ls.pdf.is_infinite() || last {
            1.0
        } else {
            // The light's pdf includes its selection probability, as the emitter-hit weight does.
            power_heuristic(ls.pdf * select_pdf, bsdf_pdf)
        };
        let p = if ls.pdf.is_infinite() { 1.0 } else { ls.pdf };
        ls.li * (cos / std::f32::consts::PI * w / (p * select_pdf))
    }
}
