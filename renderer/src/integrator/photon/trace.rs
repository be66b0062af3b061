//! Tracing photons from the point and spot lights, the sun and the sky through the water.
//!
//! A photon leaves an emitter chosen in proportion to its power: a lamp, in a direction drawn
//! from its intensity profile, with flux I(ω) / (p(ω) P(lamp) N) per unit of the lamp's emission
//! spectrum, or the sun or the sky through a rectangle of the surface ([`super::sky`]). In scattering water it flies a distance drawn at one of the [`NODES`] wavelengths
//! chosen uniformly and is weighted by the balance heuristic over all of them (the one-sample
//! spectral MIS the camera paths use); it scatters by the phase function, reflects from diffuse
//! surfaces about the geometric normal with the weight ρ cos θ_s / cos θ_g that makes the
//! transport the adjoint of the path tracer's shading-normal BRDF, and reflects or refracts at
//! clear dielectrics by Fresnel; under the sea surface it is reflected back with weight R(λ),
//! as a camera path is. The photon's i-th interaction (from 0) is stored when
//! 1 ≤ i < max_depth: the camera's own next-event estimation has the lamp's unscattered light
//! (i = 0), and a path of i + 1 vertices is the longest the path tracer would trace.

use rayon::prelude::*;

use super::map::Photon;
use super::nodes::{NODES, NodeSpectrum, node_groups};
use super::sky::{SkyEmitter, reflectance_from_below};
use crate::accel::ray_epsilon;
use crate::light::{Light, sample_spot_emission};
use crate::material::{Material, fresnel_dielectric, reflect, refract};
use crate::rgb_spectrum::RgbBasis;
use crate::rng::Sampler;
use crate::sampling::{Frame, cosine_hemisphere, uniform_sphere};
use crate::scene::Scene;
use glam::Vec3;

/// Photons traced by one task.
const CHUNK: usize = 4096;

/// The photons of one map: on surfaces and in the water.
pub struct Traced {
    pub surface: Vec<Photon>,
    pub water: Vec<Photon>,
}

/// What the tracer needs of the scene at the nodes.
pub struct Tracer<'s> {
    pub scene: &'s Scene,
    pub max_depth: u32,
    /// The emitters with their emission spectrum's index, and the cumulative power
    /// distribution over them.
    pub emitters: Vec<(Emitter, u16)>,
    pub cdf: Vec<f32>,
    pub sigma_s: NodeSpectrum,
    pub sigma_t: NodeSpectrum,
    /// Whether water interactions are stored.
    pub water: bool,
}

/// Where photons start.
pub enum Emitter {
    /// A point or spot light: its index into `scene.lights`.
    Lamp(usize),
    /// The sun or the sky through the surface.
    Sky(SkyEmitter),
}

impl Tracer<'_> {
    /// Traces `count` photons from the stream `seed`, in parallel, deterministically.
    pub fn trace(&self, count: usize, seed: u64) -> Traced {
        let chunks = count.div_ceil(CHUNK);
        let parts: Vec<Traced> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let mut out = Traced {
                    surface: Vec::new(),
                    water: Vec::new(),
                };
                for i in c * CHUNK..((c + 1) * CHUNK).min(count) {
                    self.trace_one(count, Sampler::new(seed, i as u64, 0), &mut out);
                }
                out
            })
            .collect();
        let mut all = Traced {
            surface: Vec::with_capacity(parts.iter().map(|p| p.surface.len()).sum()),
            water: Vec::with_capacity(parts.iter().map(|p| p.water.len()).sum()),
        };
        for p in parts {
            all.surface.extend(p.surface);
            all.water.extend(p.water);
        }
        all
    }

    /// One photon of `count`.
    fn trace_one(&self, count: usize, mut s: Sampler, out: &mut Traced) {
        let scene = self.scene;
        let total = *self.cdf.last().unwrap_or(&0.0);
        if !(total > 0.0) {
            return;
        }
        let u = s.next_f32() * total;
        let pick = self.cdf.partition_point(|&c| c <= u).min(self.emitters.len() - 1);
        let (emitter, spectrum) = &self.emitters[pick];
        let spectrum = *spectrum;
        let p_pick = (self.cdf[pick] - if pick > 0 { self.cdf[pick - 1] } else { 0.0 }) / total;
        let groups = node_groups();
        let Some((mut pos, mut dir, mut beta)) = (match emitter {
            Emitter::Lamp(i) => emit_lamp(&scene.lights[*i], p_pick, count, &mut s),
            Emitter::Sky(e) => {
                let (u_pos, u_dir) = (s.next_2d(), s.next_2d());
                let emitted = scene.sun_sky.as_ref().and_then(|ss| e.emit(ss, &groups, u_pos, u_dir));
                emitted.map(|(p, d, flux)| (p, d, flux / (p_pick * count as f32)))
            }
        }) else {
            return;
        };
        let beta0 = beta.max_element();
        let scatters = self.sigma_s.max_element() > 0.0;
        let mut in_clear = false;
        for i in 0..self.max_depth {
            let store = i >= 1;
            let last = i + 1 >= self.max_depth;
            let exit = if in_clear {
                f32::INFINITY
            } else {
                scene.medium.exit_distance(pos, dir)
            };
            let hit = scene.geometry.intersect(pos, dir, 0.0, exit);
            let t_seg = hit.map_or(exit, |h| h.t);

            // Fly through the water: scatter on the segment or pass it.
            if !in_clear && scatters {
                let k = ((s.next_f32() * NODES as f32) as usize).min(NODES - 1);
                let sigma = self.sigma_t.0[k / 4][k % 4];
                let d = if sigma > 0.0 {
                    -(1.0 - s.next_f32()).ln() / sigma
                } else {
                    f32::INFINITY
                };
                if d < t_seg {
                    let tr = NodeSpectrum::transmittance(&self.sigma_t, d);
                    beta *= tr / (self.sigma_t * tr).mean();
                    let x = pos + d * dir;
                    if store && self.water {
                        out.water.push(Photon {
                            p: x,
                            dir,
                            spectrum,
                            index: i as u16,
                            beta,
                        });
                    }
                    if last {
                        return;
                    }
                    let phase = &scene.medium.phase;
                    let ps = phase.sample(&groups[0], dir, s.next_2d());
                    if !(ps.pdf > 0.0) {
                        return;
                    }
                    let value = if matches!(phase, crate::phase::PhaseFunction::WaterMixture(_)) {
                        NodeSpectrum::from_groups(&groups, |wl| phase.eval(wl, dir, ps.dir_out))
                    } else {
                        NodeSpectrum::splat(ps.value.x)
                    };
                    beta *= self.sigma_s * value / ps.pdf;
                    pos = x;
                    dir = ps.dir_out;
                    if !self.survives(&mut beta, beta0, i, &mut s) {
                        return;
                    }
                    continue;
                }
                if t_seg.is_finite() {
                    let tr = NodeSpectrum::transmittance(&self.sigma_t, t_seg);
                    beta *= tr / tr.mean();
                }
            } else if !in_clear && t_seg.is_finite() {
                beta *= NodeSpectrum::transmittance(&self.sigma_t, t_seg);
            }
            let Some(h) = hit else {
                // Under the sea surface: the Fresnel reflection continues (the rest leaves).
                let Some(ss) = scene
                    .sun_sky
                    .as_ref()
                    .filter(|_| !in_clear && t_seg.is_finite() && !last)
                else {
                    return;
                };
                beta *= reflectance_from_below(ss, dir, &groups);
                pos += t_seg * dir - Vec3::Z * ray_epsilon(pos);
                dir = Vec3::new(dir.x, dir.y, -dir.z);
                if !self.survives(&mut beta, beta0, i, &mut s) {
                    return;
                }
                continue;
            };

            // Interact with the surface.
            let mesh = &scene.geometry.meshes[h.mesh as usize];
            match &scene.materials[mesh.material] {
                Material::Diffuse { albedo } => {
                    let (cos_g, cos_s) = (-dir.dot(h.ng), -dir.dot(h.ns));
                    if !(cos_s > 0.0 && cos_g > 0.0) {
                        return;
                    }
                    let flux = beta * (cos_s / cos_g);
                    if store {
                        out.surface.push(Photon {
                            p: h.p,
                            dir: h.ng,
                            spectrum,
                            index: i as u16,
                            beta: flux,
                        });
                    }
                    if last {
                        return;
                    }
                    let rgb = albedo.eval(h.uv, h.p);
                    let rho = NodeSpectrum::from_groups(&groups, |wl| {
                        albedo.reflectance_given(rgb, h.uv, &RgbBasis::new(wl), wl)
                    });
                    beta = flux * rho;
                    dir = Frame::from_normal(h.ng).to_world(cosine_hemisphere(s.next_2d()));
                    pos = h.p + h.ng * ray_epsilon(h.p);
                }
                Material::Dielectric { ior } => {
                    if last {
                        return;
                    }
                    let eta = if h.front_face { *ior } else { 1.0 / ior };
                    let f = fresnel_dielectric(-dir.dot(h.ng), eta);
                    match refract(dir, h.ng, eta).filter(|_| s.next_f32() >= f) {
                        Some(t) => {
                            in_clear = h.front_face;
                            pos = h.p - h.ng * ray_epsilon(h.p);
                            dir = t;
                        }
                        None => {
                            pos = h.p + h.ng * ray_epsilon(h.p);
                            dir = reflect(dir, h.ng);
                        }
                    }
                }
            }
            if !self.survives(&mut beta, beta0, i, &mut s) {
                return;
            }
        }
    }

    /// Russian roulette after the second interaction on the throughput relative to the photon's
    /// start: survival q = min(0.95, max β / β₀), the survivor's β divided by q.
    fn survives(&self, beta: &mut NodeSpectrum, beta0: f32, i: u32, s: &mut Sampler) -> bool {
        if i < 2 {
            return true;
        }
        let q = (beta.max_element() / beta0).min(0.95);
        if !(q > 0.0) || s.next_f32() >= q {
            return false;
        }
        *beta = *beta / q;
        true
    }
}

/// A photon of `light`, chosen with probability `p_pick`, of `count`: its position, a direction
/// from the intensity profile and the flux I(ω) / (p(ω) p_pick count).
fn emit_lamp(light: &Light, p_pick: f32, count: usize, s: &mut Sampler) -> Option<(Vec3, Vec3, NodeSpectrum)> {
    let u = s.next_2d();
    let (dir, pdf) = match light {
        Light::Spot {
            axis,
            cos_inner,
            cos_outer,
            ..
        } => sample_spot_emission(*axis, *cos_inner, *cos_outer, u),
        _ => (uniform_sphere(u), 1.0 / (4.0 * std::f32::consts::PI)),
    };
    let intensity = light.scalar_emission(dir);
    if !(intensity > 0.0 && pdf > 0.0) {
        return None;
    }
    Some((
        light.position()?,
        dir,
        NodeSpectrum::splat(intensity / (pdf * p_pick * count as f32)),
    ))
}
