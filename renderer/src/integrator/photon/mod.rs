//! Photon mapping of the lamps' multiply scattered light (Jensen & Christensen 1998,
//! "Efficient Simulation of Light Transport in Scenes with Participating Media using Photon
//! Maps"; the beam radiance estimate of Jarosz et al. 2008).
//!
//! # What it estimates
//!
//! In lamp-lit water most of the noise of the path tracer is in light that scattered two or more
//! times (`docs/measurements.md`, "Where a lamp-lit frame's noise is"): a camera path finds the
//! glow around a lamp and the lamp's forward-scattered beam only by chance. Photons traced from
//! the lamps go where that light goes. With [`Estimator::Photons`], a camera sample whose first
//! vertex is a diffuse surface keeps the path tracer's next-event estimation of the lamps'
//! unscattered light there and takes the rest of J from the photons on surfaces:
//!
//! ```text
//! J(x) = NEE(x) + ρ(x)/π Σ_p K(|x − x_p|) Φ_p                    (photons on surfaces)
//! B    = NEE along [0, t_s) + Σ_p K(d⊥) T(t_p) σ_s p(θ_p) Φ_p     (photons in the water, optional)
//! ```
//!
//! with K the 2D Epanechnikov kernel of radius r ([`map`]) and photons stored only from their
//! second interaction on, up to the path tracer's `max_depth` ([`trace`]). B's multiply scattered
//! light is path traced unless `backscatter` is set; then it comes from water photons, t_p and d⊥
//! being a photon's distance along and from the camera ray (the beam radiance estimate, summed by
//! splatting the photons onto the image, [`splat`]), except within [`NEAR_FIELD_RADII`] r of the
//! camera, where every ray would share the same few photons and the path tracer continues. A
//! sample whose first surface is a clear dielectric is path traced in full. Light from the sun,
//! the sky, area and directional lights is not in the photons, so the estimator is for scenes lit
//! by point and spot lights only (the scene builder refuses others).
//!
//! # Bias and noise
//!
//! The kernel blurs the multiply scattered light over r: the estimate is biased by that blur and
//! consistent (the bias vanishes as r → 0). Indirect lamp light is smooth on the scale of the
//! default r = 0.1 m, so the blur is small; the measured bias and the noise at equal time are in
//! `docs/measurements.md` ("Photon maps"). The path tracer ([`Estimator::Paths`], the default)
//! stays the unbiased reference. On surfaces the photons converge far faster than paths (J's time
//! to 2 % noise falls 98× in the default scene); in the water they do not, because the forward
//! peak of the phase function weighs the few photons that travel toward the camera heavily
//! (p(0°) / p(180°) ≈ 7000 at g = 0.9), which is why B's photons are optional. Each batch of 8 samples
//! per pixel traces its own pair of photon maps (one for the even samples, one for the odd, so the
//! two halves of a render stay independent and their difference still measures all the noise),
//! so more samples also mean more photons, and a noise target ([`crate::render`]) converges.
//! Photons carry their throughput at 16 wavelength nodes and the lamp's spectrum is applied by
//! quadrature ([`nodes`]), so their part of the image has no wavelength noise.

pub mod map;
pub mod nodes;
pub mod sky;
pub mod splat;
mod trace;

use glam::Vec3;

use crate::accel::SurfaceHit;
use crate::film::SpectralResponse;
use crate::light::Light;
use crate::phase::PhaseFunction;
use crate::rgb_spectrum::RgbBasis;
use crate::scene::Scene;
use crate::spectrum::{SampledWavelengths, Spectrum, SpectrumLookup};
use crate::texture::Texture;
use map::{MAX_SPECTRA, PhotonGrid, channels};
use nodes::{GROUPS, NodeSpectrum, NodeWeights, node_groups};
use sky::SkyEmitter;
use trace::Emitter;

/// The camera's near field in kernel radii: photons are not used within this distance of the
/// camera along its rays, where every ray passes within r of the same photons (their estimate
/// would be one shared, noisy value); the path tracer estimates that stretch instead.
pub const NEAR_FIELD_RADII: f32 = 4.0;

/// Samples per pixel that share one pair of photon maps.
pub const BATCH_SAMPLES: u32 = 8;

/// How the integrator estimates light that scattered more than once.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Estimator {
    /// Path tracing: unbiased.
    #[default]
    Paths,
    /// Photon maps of the lamps' light (module doc): biased by the kernel's blur, consistent.
    Photons {
        /// Photons traced per batch of [`BATCH_SAMPLES`] samples per pixel (half for each map).
        photons: u32,
        /// The kernel radius r, metres.
        radius: f32,
        /// Whether B's multiply scattered light comes from water photons too (else from paths).
        backscatter: bool,
    },
}

/// Why a scene cannot be rendered with photons.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PhotonError {
    /// A light that photons do not carry.
    #[error(
        "photons carry the light of point and spot lights and of a sun and sky over a flat surface only; this scene has {0}"
    )]
    Unsupported(&'static str),
    /// Too many emission spectra.
    #[error("photons carry at most {MAX_SPECTRA} distinct lamp spectra; this scene has {0}")]
    Spectra(usize),
}

/// Checks that `scene` is lit by point and spot lights and a sun and sky over a flat surface
/// only, with at most [`MAX_SPECTRA`] spectra among them.
pub fn check_scene(scene: &Scene) -> Result<(), PhotonError> {
    if scene.lights.iter().any(|l| matches!(l, Light::Directional { .. })) {
        return Err(PhotonError::Unsupported("a directional light"));
    }
    if scene
        .sun_sky
        .as_ref()
        .is_some_and(|ss| !matches!(ss.surface, crate::sun::SeaSurface::Flat))
    {
        return Err(PhotonError::Unsupported("a sun or sky over a wavy surface"));
    }
    if !scene.area_lights.triangles.is_empty() {
        return Err(PhotonError::Unsupported("emissive surfaces"));
    }
    let n = emission_spectra(scene, &[]).0.len();
    if n > MAX_SPECTRA {
        return Err(PhotonError::Spectra(n));
    }
    Ok(())
}

/// The distinct spectra of the lights and of `sky` (the sun's and the sky's emitters), and
/// each one's index among them: the lights' first, then the emitters'.
fn emission_spectra(scene: &Scene, sky: &[SkyEmitter]) -> (Vec<Spectrum>, Vec<u32>) {
    let mut spectra: Vec<Spectrum> = Vec::new();
    let mut index = Vec::new();
    let sky_spectra = sky
        .iter()
        .filter_map(|e| scene.sun_sky.as_ref().and_then(|ss| e.spectrum(ss)));
    for s in scene.lights.iter().map(Light::spectrum).chain(sky_spectra) {
        let i = spectra.iter().position(|x| x == s).unwrap_or_else(|| {
            spectra.push(s.clone());
            spectra.len() - 1
        });
        index.push(i as u32);
    }
    (spectra, index)
}

/// The camera-side estimates of one gather, in the response's channels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhotonEstimate {
    /// Photon part of D.
    pub direct: Vec3,
    /// Photon part of B.
    pub backscatter: Vec3,
    /// Photon part of J.
    pub clean: Vec3,
}

/// One photon map: the photons of one batch's half, and what reading them needs.
pub struct PhotonMap {
    surface: PhotonGrid,
    water: Vec<map::Photon>,
    /// The kernel radius, metres.
    radius: f32,
    /// Per emission spectrum, the channel weights of its nodes.
    weights: Vec<NodeWeights>,
    sigma_s: NodeSpectrum,
    sigma_t: NodeSpectrum,
    groups: [SampledWavelengths; GROUPS],
    bases: [RgbBasis; GROUPS],
    phase: PhaseFunction,
    chromatic_phase: bool,
}

impl PhotonMap {
    /// Traces `photons` photons of `scene` from the random stream `seed` and bins them with
    /// kernel radius `radius`, keeping the water photons if `water`; `response` is the film's,
    /// `max_depth` the path tracer's.
    pub fn build(
        scene: &Scene,
        response: &SpectralResponse,
        max_depth: u32,
        photons: u32,
        radius: f32,
        water: bool,
        seed: u64,
    ) -> Self {
        let groups = node_groups();
        let at_nodes = |s: &Spectrum| {
            let lookup = SpectrumLookup::new(s);
            NodeSpectrum::from_groups(&groups, |wl| lookup.sample(wl))
        };
        let (sigma_a, sigma_s) = (at_nodes(&scene.medium.sigma_a), at_nodes(&scene.medium.sigma_s));
        let mut sigma_t = sigma_s;
        for g in 0..GROUPS {
            sigma_t.0[g] += sigma_a.0[g];
        }
        let sky = SkyEmitter::for_scene(scene, &groups);
        let (spectra, spectrum_of) = emission_spectra(scene, &sky);
        let mut emitters = Vec::new();
        let mut cdf = Vec::new();
        let mut acc = 0.0;
        for (i, l) in scene.lights.iter().enumerate() {
            let power = l.power();
            if l.position().is_some() && power > 0.0 && power.is_finite() {
                acc += power;
                emitters.push((Emitter::Lamp(i), spectrum_of[i] as u16));
                cdf.push(acc);
            }
        }
        for (k, e) in sky.into_iter().enumerate() {
            acc += e.power;
            emitters.push((Emitter::Sky(e), spectrum_of[scene.lights.len() + k] as u16));
            cdf.push(acc);
        }
        let tracer = trace::Tracer {
            scene,
            max_depth,
            emitters,
            cdf,
            sigma_s,
            sigma_t,
            water,
        };
        let traced = tracer.trace(photons as usize, seed);
        log::debug!(
            "photon map: {} on surfaces, {} in the water",
            traced.surface.len(),
            traced.water.len()
        );
        Self {
            surface: PhotonGrid::new(traced.surface, radius, 2.0),
            water: traced.water,
            radius,
            weights: spectra.iter().map(|s| NodeWeights::new(response, s)).collect(),
            sigma_s,
            sigma_t,
            groups,
            bases: groups.map(|wl| RgbBasis::new(&wl)),
            phase: scene.medium.phase.clone(),
            chromatic_phase: matches!(scene.medium.phase, PhaseFunction::WaterMixture(_)),
        }
    }

    /// J and D at a camera ray's first surface `h` (diffuse with reflectance `albedo`, whose
    /// value there is `rgb`), `t_s` from the camera, from photons of index ≤ `max_index`.
    pub fn surface_estimate(
        &self,
        h: &SurfaceHit,
        albedo: &Texture,
        rgb: Vec3,
        t_s: f32,
        max_index: u32,
    ) -> (Vec3, Vec3) {
        let sum = self.surface.irradiance(h.p, h.ng, max_index);
        let rho = NodeSpectrum(std::array::from_fn(|g| {
            albedo.reflectance_given(rgb, h.uv, &self.bases[g], &self.groups[g])
        })) * std::f32::consts::FRAC_1_PI;
        let tr = NodeSpectrum::transmittance(&self.sigma_t, t_s);
        let clean = channels(&sum, &self.weights, |s| *s * rho);
        let direct = channels(&sum, &self.weights, |s| *s * rho * tr);
        (clean, direct)
    }

    /// Where the camera's near field ends along a ray ([`NEAR_FIELD_RADII`]), metres.
    pub fn near_field(&self) -> f32 {
        NEAR_FIELD_RADII * self.radius
    }

    /// What water photon `ph` sends back along rays near `o + t d` (unit `d`), before the
    /// kernel: σ_s p(θ) T(t) β in the response's channels with θ between its direction and −d′
    /// and t its distance along the ray d′, as c₀(p(θ′) / p̂) − (t′ − t) c₁(p(θ′) / p̂): the
    /// transmittance to first order in the change of distance (below (σ_t r)²/2, 0.1 % at
    /// σ_t r = 0.05) and the phase function exact per ray (for a wavelength-dependent one, its
    /// change with the angle at 550 nm). Returns (c₀, c₁, t, p̂).
    fn toward(&self, ph: &map::Photon, o: Vec3, d: Vec3) -> (Vec3, Vec3, f32, f32) {
        let t = (ph.p - o).dot(d).max(0.0);
        let mut tau = NodeSpectrum::transmittance(&self.sigma_t, t) * self.sigma_s * ph.beta;
        let p_hat = if self.chromatic_phase {
            tau *= NodeSpectrum::from_groups(&self.groups, |wl| self.phase.eval(wl, ph.dir, -d));
            self.phase_at_550(ph.dir, -d)
        } else {
            1.0
        };
        let w = &self.weights[ph.spectrum as usize];
        (w.apply(&tau), w.apply(&(tau * self.sigma_t)), t, p_hat)
    }

    /// The phase function between `dir_in` and `dir_out` (at 550 nm if it depends on λ).
    #[inline]
    fn phase_at_550(&self, dir_in: Vec3, dir_out: Vec3) -> f32 {
        self.phase
            .eval_achromatic(crate::phase::ScatterAngle::between(dir_in, dir_out))
    }
}
