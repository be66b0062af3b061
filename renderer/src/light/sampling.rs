//! Light selection and light sampling for next-event estimation.
//!
//! A [`LightSet`] is built once per scene. Its entries are each delta light (point, spot,
//! directional), all emissive triangles as one entry, and the sun and the sky when the scene has
//! a [`SunSky`]. Next-event estimation takes every entry, or one chosen uniformly in scenes with
//! more than [`ALL_LIGHTS_MAX_ENTRIES`] ([`LightSet::nee_entries`], selection pdf
//! [`LightSet::select_pdf`]), and samples a connection to each from the shading point
//! (`LightSet::sample`): a direction, a distance, the incident radiance attenuated by the water
//! and tested by a shadow ray, and a solid-angle pdf (∞ for delta lights and for the sun and the
//! sky, whose samples already carry their weight).

use std::cell::Cell;

use glam::{Vec3, Vec4};

use super::Light;
use crate::accel::ray_epsilon;
use crate::medium::MediumCoefficients;
use crate::rng::Sampler;
use crate::sampling::uniform_index;
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, SpectrumLookup};
use crate::sun::SunSky;

/// How many delta lights' spectra a path evaluates once at its wavelengths ([`LightSpectra`]).
pub(crate) const CACHED_LIGHTS: usize = 8;

/// The spectra of the first [`CACHED_LIGHTS`] delta lights at a path's wavelengths (0 beyond the
/// scene's lights).
pub(crate) type LightSpectra = [SampledSpectrum; CACHED_LIGHTS];

/// One entry of light selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightEntry {
    /// The delta light `scene.lights[i]`: point, spot or directional.
    Delta(usize),
    /// Every emissive triangle, as one entry sampled by area.
    Area,
    /// The sun's beam refracted into the water.
    Sun,
    /// The sky seen through Snell's window.
    Sky,
}

/// The most entries for which every NEE samples all of them ([`LightSelection::All`]).
pub const ALL_LIGHTS_MAX_ENTRIES: usize = 8;

/// How next-event estimation chooses the entries it samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightSelection {
    /// Every entry, each with probability 1: one shadow ray per entry, no selection noise. A
    /// lamp pair's uniform choice made one lamp's light arrive at twice its value half the time,
    /// and the glow a bounce was drawn toward came from the other lamp half the time.
    All,
    /// One entry chosen uniformly, with probability 1 / the number of entries.
    Uniform,
}

/// The entries that light selection chooses among, uniformly, in this order: each delta light,
/// the area lights (when there are emissive triangles), the sun and the sky (when the scene has
/// a [`SunSky`]).
pub struct LightSet<'s> {
    scene: &'s Scene,
    entries: Vec<LightEntry>,
    /// How next-event estimation chooses among the entries.
    selection: LightSelection,
    /// The probability that an NEE samples a given entry: 1 for [`LightSelection::All`], else
    /// 1 / the number of entries (0 without any).
    select_pdf: f32,
    /// The spectra of the first [`CACHED_LIGHTS`] delta lights, prepared for per-path lookups.
    spectra: Vec<SpectrumLookup>,
}

/// A sampled light connection: the radiance (or intensity / r² and irradiance for delta lights)
/// arriving at the shading point, its direction, distance, and the solid-angle pdf (∞ for delta
/// lights, the sun and the sky).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightSample {
    /// Unit direction toward the light.
    pub wi: Vec3,
    /// Distance to the light (the shadow ray's length).
    pub dist: f32,
    /// Incident radiance, attenuated by the water.
    pub li: SampledSpectrum,
    /// Solid-angle pdf of `wi`, without the selection probability.
    pub pdf: f32,
}

/// What light sampling needs of the path at a shading point.
pub(crate) struct LightQuery<'a> {
    /// The path's wavelengths.
    pub wl: &'a SampledWavelengths,
    /// The water's coefficients at them.
    pub coeffs: &'a MediumCoefficients,
    /// Whether the point lies inside a clear object (no water between it and the light).
    pub in_clear: bool,
    /// The delta lights' spectra at `wl` ([`LightSet::path_spectra`]).
    pub light_spectra: &'a LightSpectra,
    /// The path's random stream.
    pub sampler: &'a mut Sampler,
    /// Counts the shadow rays traced.
    pub rays: &'a Cell<u64>,
}

impl<'s> LightSet<'s> {
    /// The light set of `scene`.
    pub fn new(scene: &'s Scene) -> Self {
        let mut entries: Vec<LightEntry> = (0..scene.lights.len()).map(LightEntry::Delta).collect();
        if !scene.area_lights.triangles.is_empty() {
            entries.push(LightEntry::Area);
        }
        if scene.sun_sky.is_some() {
            entries.extend([LightEntry::Sun, LightEntry::Sky]);
        }
        let n = entries.len();
        let selection = if n <= ALL_LIGHTS_MAX_ENTRIES {
            LightSelection::All
        } else {
            LightSelection::Uniform
        };
        Self {
            scene,
            entries,
            selection,
            select_pdf: Self::select_pdf_of(selection, n),
            spectra: scene
                .lights
                .iter()
                .take(CACHED_LIGHTS)
                .map(|l| SpectrumLookup::new(l.spectrum()))
                .collect(),
        }
    }

    fn select_pdf_of(selection: LightSelection, n: usize) -> f32 {
        match (selection, n) {
            (_, 0) => 0.0,
            (LightSelection::All, _) => 1.0,
            (LightSelection::Uniform, n) => 1.0 / n as f32,
        }
    }

    /// The same set with selection `selection` (default: [`LightSelection::All`] up to
    /// [`ALL_LIGHTS_MAX_ENTRIES`] entries): the same expectation; for tests and benchmarks.
    pub fn with_selection(mut self, selection: LightSelection) -> Self {
        self.selection = selection;
        self.select_pdf = Self::select_pdf_of(selection, self.entries.len());
        self
    }

    /// How NEE chooses entries.
    pub fn selection(&self) -> LightSelection {
        self.selection
    }

    /// The entries one NEE samples, given a uniform u ∈ [0, 1) that is drawn either way (so the
    /// random stream does not depend on the selection): all of them, or the one u picks.
    #[inline]
    pub fn nee_entries(&self, u: f32) -> &[LightEntry] {
        match self.selection {
            LightSelection::All => &self.entries,
            LightSelection::Uniform if self.entries.is_empty() => &[],
            LightSelection::Uniform => std::slice::from_ref(&self.entries[uniform_index(u, self.entries.len())]),
        }
    }

    /// The entries, in selection order.
    pub fn entries(&self) -> &[LightEntry] {
        &self.entries
    }

    /// How many entries there are.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there is no light at all.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The probability that an NEE samples any one entry: 1 when it samples all, else
    /// 1 / [`Self::len`] (0 for an empty set).
    #[inline]
    pub fn select_pdf(&self) -> f32 {
        self.select_pdf
    }

    /// The solid-angle density with which light sampling picks a point of an area light at
    /// distance `dist` whose normal makes a cosine `cos_l` with the direction to it, selection
    /// included: the light's density in the MIS weight of an emitter that a path hits.
    #[inline]
    pub(crate) fn area_pdf(&self, dist: f32, cos_l: f32) -> f32 {
        self.select_pdf / self.scene.area_lights.total_area * dist * dist / cos_l.max(1e-8)
    }

    /// The delta light of `entry`, if it is one.
    #[inline]
    pub fn delta_light(&self, entry: LightEntry) -> Option<&'s Light> {
        match entry {
            LightEntry::Delta(i) => Some(&self.scene.lights[i]),
            _ => None,
        }
    }

    /// The spectra of the first [`CACHED_LIGHTS`] delta lights at `wl`, evaluated once per path.
    #[inline]
    pub(crate) fn path_spectra(&self, wl: &SampledWavelengths) -> LightSpectra {
        std::array::from_fn(|i| self.spectra.get(i).map_or(Vec4::ZERO, |l| l.sample(wl)))
    }

    /// Delta light `i`'s spectrum at the path's wavelengths.
    #[inline]
    fn light_spectrum(i: usize, light: &Light, q: &LightQuery) -> SampledSpectrum {
        if i < CACHED_LIGHTS {
            q.light_spectra[i]
        } else {
            light.spectrum().sample(q.wl)
        }
    }

    /// Samples `entry` from `x`: direction, distance, unoccluded and attenuated incident radiance
    /// (or I/r² and E for delta lights) and pdf. `None` if occluded or dark. An area-light sample
    /// draws three numbers from the path's stream, a sky sample two, the others none.
    pub(crate) fn sample(&self, entry: LightEntry, x: Vec3, q: &mut LightQuery) -> Option<LightSample> {
        let scene = self.scene;
        let in_medium = !q.in_clear;
        let sample = match entry {
            LightEntry::Sun | LightEntry::Sky => return self.sample_sun_sky(scene.sun_sky.as_ref()?, entry, x, q),
            LightEntry::Delta(i) => match &scene.lights[i] {
                light @ (Light::Point { position, .. } | Light::Spot { position, .. }) => {
                    let d = *position - x;
                    let dist = d.length();
                    let wi = d / dist;
                    let intensity = light.scalar_emission(-wi);
                    if !(intensity > 0.0) {
                        return None;
                    }
                    LightSample {
                        wi,
                        dist,
                        li: Self::light_spectrum(i, light, q) * (intensity / (dist * dist)),
                        pdf: f32::INFINITY,
                    }
                }
                light @ Light::Directional { direction, .. } => {
                    let wi = -*direction;
                    let dist = scene.medium.exit_distance(x, wi);
                    LightSample {
                        wi,
                        dist,
                        li: Self::light_spectrum(i, light, q) * light.scalar_emission(wi),
                        pdf: f32::INFINITY,
                    }
                }
            },
            LightEntry::Area => {
                // A triangle by area, then a point uniform on it.
                let al = &scene.area_lights;
                let u = q.sampler.next_f32() * al.total_area;
                let k = al.cdf.partition_point(|&c| c < u).min(al.triangles.len() - 1);
                let (mesh, tri) = al.triangles[k];
                let [a, b, c] = scene.triangle(mesh, tri);
                let uv = q.sampler.next_2d();
                let su = uv.x.sqrt();
                let p = a * (1.0 - su) + b * (su * (1.0 - uv.y)) + c * (su * uv.y);
                let ng = (b - a).cross(c - a).normalize();
                let d = p - x;
                let dist = d.length();
                let wi = d / dist;
                let cos_l = -ng.dot(wi);
                let e = &scene.emissions[scene.geometry.meshes[mesh as usize].emission?];
                if !(cos_l > 0.0 || e.two_sided) || cos_l == 0.0 {
                    return None;
                }
                let pdf = dist * dist / (cos_l.abs() * al.total_area);
                LightSample {
                    wi,
                    dist: dist * (1.0 - 1e-4),
                    li: e.spectrum.sample(q.wl) * e.radiance,
                    pdf,
                }
            }
        };
        // A light at infinity is dark through unbounded water.
        if in_medium && !sample.dist.is_finite() && q.coeffs.sigma_t.max_element() > 0.0 {
            return None;
        }
        q.rays.set(q.rays.get() + 1);
        let eps = ray_epsilon(x);
        if scene.geometry.occluded(x, sample.wi, eps, sample.dist) {
            return None;
        }
        let t = if in_medium {
            q.coeffs.transmittance(sample.dist)
        } else {
            Vec4::ONE
        };
        Some(LightSample {
            li: sample.li * t,
            ..sample
        })
    }

    /// The sun or the sky from `x` under the surface: a delta-like sample (pdf ∞, the sky's
    /// radiance already divided by its direction pdf), shadowed and attenuated.
    fn sample_sun_sky(&self, ss: &SunSky, entry: LightEntry, x: Vec3, q: &mut LightQuery) -> Option<LightSample> {
        let s = if entry == LightEntry::Sun {
            ss.sun_sample(x, q.wl)?
        } else {
            ss.sky_sample(x, q.wl, q.sampler.next_2d())?
        };
        if s.li.max_element() <= 0.0 {
            return None;
        }
        q.rays.set(q.rays.get() + 1);
        if self.scene.geometry.occluded(x, s.wi, ray_epsilon(x), s.dist) {
            return None;
        }
        let t = if q.in_clear {
            Vec4::ONE
        } else {
            q.coeffs.transmittance(s.dist)
        };
        Some(LightSample {
            wi: s.wi,
            dist: s.dist,
            li: s.li * t,
            pdf: f32::INFINITY,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::Geometry;
    use crate::material::Material;
    use crate::medium::HomogeneousMedium;
    use crate::mesh::TriangleMesh;
    use crate::spectrum::Spectrum;
    use crate::texture::Texture;
    use turbid_core::camera::{Camera, Pose};

    /// The entries come in selection order (delta lights, area, sun, sky) and a uniform pick maps
    /// each equal share of [0, 1) to one entry.
    #[test]
    fn entries_are_picked_uniformly_in_order() {
        let mut rect = TriangleMesh::rectangle(0.0, 0.0, 1.0, 0.5, 0.5, 0);
        rect.emission = Some(0);
        let lamp = Light::Point {
            position: Vec3::Z,
            intensity: 1.0,
            spectrum: Spectrum::constant(1.0),
        };
        let scene = Scene::new(
            Geometry::new(vec![rect]),
            vec![Material::Diffuse {
                albedo: Texture::Constant(Vec3::splat(0.5)),
            }],
            vec![crate::light::Emission {
                radiance: 1.0,
                spectrum: Spectrum::constant(1.0),
                two_sided: false,
            }],
            vec![lamp.clone(), lamp],
            HomogeneousMedium::vacuum(),
            Camera::pinhole_from_fov(8, 8, 1.0).unwrap(),
            Pose::IDENTITY,
        );
        let set = LightSet::new(&scene);
        assert_eq!(
            set.entries(),
            [LightEntry::Delta(0), LightEntry::Delta(1), LightEntry::Area]
        );
        // Three entries: every NEE samples all of them.
        assert_eq!(set.selection(), LightSelection::All);
        assert_eq!(set.select_pdf(), 1.0);
        assert_eq!(set.nee_entries(0.7), set.entries());
        let set = set.with_selection(LightSelection::Uniform);
        assert_eq!(set.select_pdf(), 1.0 / 3.0);
        assert_eq!(set.nee_entries(0.5), [LightEntry::Delta(1)]);
        assert_eq!(set.nee_entries(0.0), [LightEntry::Delta(0)]);
        assert_eq!(set.nee_entries(0.999_999_94), [LightEntry::Area]);
        assert!(set.delta_light(LightEntry::Area).is_none());
    }
}
