//! Photons of the sun and the sky, entering the water through a flat sea surface.
//!
//! Sunlight and skylight enter the water everywhere; only the light that reaches what the camera
//! sees is wanted. Photons therefore start on a rectangle of the surface above the camera's
//! footprint, the first surface hits of a grid of pixel-centre rays:
//!
//! - Sun: the footprint moved up the refracted beam to the surface. A photon travels along the
//!   beam with flux E⊥ S(λ) T(θ_a) cos θ_a · A / N per unit of the sun's spectrum S, the
//!   horizontal irradiance of [`SunSky::sun_sample`] times the rectangle's area over the photons.
//! - Sky: the footprint widened by the radius of Snell's window at its depth, where the sky can
//!   reach it from. A photon's direction is the sky's next-event sample (cosine-weighted in the
//!   window), with flux (L cos θ / pdf) · A / N per unit of the sky's spectrum.
//!
//! Both rectangles are widened by half the water depth above the footprint for light that
//! scattered sideways into view. Light that enters farther away and still reaches the footprint
//! is missing: a bias, measured against the path tracer in `docs/measurements.md` ("Photons of
//! the sun and the sky"). Under waves the sun's light is focused into caustics, which this
//! emission does not model, so the scene builder refuses photons with a wavy surface.

use glam::{DVec2, Vec2, Vec3, Vec4};

use super::nodes::{GROUPS, NodeSpectrum};
use crate::scene::Scene;
use crate::spectrum::{SampledWavelengths, Spectrum};
use crate::sun::SunSky;
use crate::sun::surface::exit_from_below;

/// Pixel-centre rays per image axis that find the camera's footprint.
const FOOTPRINT_RAYS: usize = 32;

/// The sky's next-event samples that estimate its power (for the choice among emitters).
const POWER_SAMPLES: usize = 64;

/// What a rectangle of the surface emits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkyLight {
    /// The sun's beam.
    Sun,
    /// The sky, through Snell's window.
    Sky,
}

/// One emitter of photons: the sun or the sky through a rectangle of the surface.
#[derive(Clone, Debug)]
pub struct SkyEmitter {
    /// The sun or the sky.
    pub light: SkyLight,
    lo: Vec2,
    hi: Vec2,
    z: f32,
    /// The mean flux over the nodes, W per unit of the spectrum, for the choice among emitters.
    pub power: f32,
}

impl SkyEmitter {
    /// The sun's and the sky's emitters of `scene` (none without a sun, a sky or a footprint).
    pub fn for_scene(scene: &Scene, groups: &[SampledWavelengths; GROUPS]) -> Vec<SkyEmitter> {
        let Some(ss) = &scene.sun_sky else { return Vec::new() };
        let Some((lo, hi, floor_z)) = footprint(scene, ss.surface_z) else {
            return Vec::new();
        };
        let depth = ss.surface_z - floor_z;
        let margin = Vec2::splat(0.5 * depth);
        let z = ss.surface_z - 1e-4 * (1.0 + ss.surface_z.abs());
        let mut out = Vec::new();
        if ss.sun.is_some() {
            // The beam's horizontal offset between the surface and the footprint's depth.
            let d = ss.beam_dir;
            let shift = -Vec2::new(d.x, d.y) * (depth / -d.z);
            let (lo, hi) = (lo.min(lo + shift) - margin, hi.max(hi + shift) + margin);
            out.push(SkyEmitter::new(SkyLight::Sun, lo, hi, z, ss, groups));
        }
        if ss.sky.radiance > 0.0 {
            let window = ss.window_sin2().sqrt();
            let reach = Vec2::splat(depth * window / (1.0 - window * window).max(1e-6).sqrt());
            out.push(SkyEmitter::new(
                SkyLight::Sky,
                lo - reach - margin,
                hi + reach + margin,
                z,
                ss,
                groups,
            ));
        }
        out.retain(|e| e.power > 0.0 && e.power.is_finite());
        out
    }

    fn new(light: SkyLight, lo: Vec2, hi: Vec2, z: f32, ss: &SunSky, groups: &[SampledWavelengths; GROUPS]) -> Self {
        let mut e = Self {
            light,
            lo,
            hi,
            z,
            power: 0.0,
        };
        let n = match light {
            SkyLight::Sun => 1,
            SkyLight::Sky => POWER_SAMPLES,
        };
        let k = (n as f32).sqrt().ceil() as usize;
        let mut sum = 0.0;
        for i in 0..n {
            let u = Vec2::new(((i % k) as f32 + 0.5) / k as f32, ((i / k) as f32 + 0.5) / k as f32);
            if let Some((_, _, flux)) = e.emit(ss, groups, Vec2::splat(0.5), u) {
                sum += flux.mean();
            }
        }
        e.power = sum / n as f32;
        e
    }

    /// The spectrum that the flux of [`Self::emit`] is per unit of.
    pub fn spectrum<'a>(&self, ss: &'a SunSky) -> Option<&'a Spectrum> {
        match self.light {
            SkyLight::Sun => ss.sun.as_ref().map(|s| &s.spectrum),
            SkyLight::Sky => Some(&ss.sky.spectrum),
        }
    }

    /// A photon from uniform `u_pos` (its place on the rectangle) and `u_dir` (the sky's
    /// direction): its origin, direction of travel and flux per unit of [`Self::spectrum`], for
    /// the whole rectangle (the caller divides by the photon count).
    pub fn emit(
        &self,
        ss: &SunSky,
        groups: &[SampledWavelengths; GROUPS],
        u_pos: Vec2,
        u_dir: Vec2,
    ) -> Option<(Vec3, Vec3, NodeSpectrum)> {
        let xy = self.lo + (self.hi - self.lo) * u_pos;
        let area = (self.hi - self.lo).x * (self.hi - self.lo).y;
        let pos = Vec3::new(xy.x, xy.y, self.z);
        let spectrum = self.spectrum(ss)?;
        let mut dir = Vec3::ZERO;
        let mut flux = NodeSpectrum::ZERO;
        for (g, wl) in groups.iter().enumerate() {
            let sample = match self.light {
                SkyLight::Sun => ss.sun_sample(pos, wl)?,
                SkyLight::Sky => ss.sky_sample(pos, wl, u_dir)?,
            };
            // The samples' radiance includes the spectrum; photons carry it apart.
            let s = spectrum.sample(wl);
            let per_unit = Vec4::select(s.cmpgt(Vec4::ZERO), sample.li / s, Vec4::ZERO);
            flux.0[g] = per_unit * sample.wi.z * area;
            dir = -sample.wi;
        }
        (flux.max_element() > 0.0).then_some((pos, dir, flux))
    }
}

/// The Fresnel reflectance at the nodes of light travelling along `dir` (upward) that meets the
/// flat surface from below (1 outside Snell's window).
pub fn reflectance_from_below(ss: &SunSky, dir: Vec3, groups: &[SampledWavelengths; GROUPS]) -> NodeSpectrum {
    NodeSpectrum::from_groups(groups, |wl| {
        Vec4::from_array(
            wl.lambda
                .to_array()
                .map(|l| 1.0 - exit_from_below(dir, Vec3::Z, ss.index.relative(l)).0),
        )
    })
}

/// The horizontal bounds and the lowest height of the first surface hits below `surface_z` of
/// a grid of the camera's pixel-centre rays at the frame start.
fn footprint(scene: &Scene, surface_z: f32) -> Option<(Vec2, Vec2, f32)> {
    let (w, h) = (scene.camera.width as f64, scene.camera.height as f64);
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    let mut floor = f32::INFINITY;
    for i in 0..FOOTPRINT_RAYS {
        for j in 0..FOOTPRINT_RAYS {
            let pixel = DVec2::new(
                (i as f64 + 0.5) / FOOTPRINT_RAYS as f64 * w,
                (j as f64 + 0.5) / FOOTPRINT_RAYS as f64 * h,
            );
            let Some((o, d)) = crate::render::world_ray(scene, &scene.pose, pixel, 550.0) else {
                continue;
            };
            let Some(hit) = scene.geometry.intersect(o, d, 0.0, scene.medium.exit_distance(o, d)) else {
                continue;
            };
            if hit.p.z < surface_z {
                lo = lo.min(Vec2::new(hit.p.x, hit.p.y));
                hi = hi.max(Vec2::new(hit.p.x, hit.p.y));
                floor = floor.min(hit.p.z);
            }
        }
    }
    floor.is_finite().then_some((lo, hi, floor))
}
