//! Volumetric path tracing of the radiative transfer equation with exact ground-truth layers.
//!
//! Estimator (Veach 1997; Novák et al. 2018, "Monte Carlo Methods for Volumetric Light
//! Transport Simulation", CGF 37(2)): along each camera ray to its first surface at distance
//! t_s, the radiance arriving at the camera splits exactly into
//!
//! ```text
//! L = T(t_s) L_o(x_s)  +  ∫₀^{t_s} T(t) σ_s L_s(t) dt          T(t) = exp(−σ_t t)
//!     └── direct D ──┘    └──────── backscatter B ────────┘
//! ```
//!
//! with L_o the radiance leaving the surface toward the camera (the clean image J) and L_s the
//! in-scattered radiance. Turbid estimates both terms on every camera sample ("splitting" the
//! first segment): D = T(t_s)·J holds per sample and per wavelength, and B is sampled with a
//! distance drawn in [0, t_s) from the truncated exponential of σ_t. Every later segment uses
//! free-flight sampling. In chromatic water σ_t differs per wavelength: distances are drawn at
//! one of the four wavelengths and weighted by the balance heuristic over all four (the one-sample
//! spectral MIS of Wilkie et al. 2014, as in pbrt-v4's volumetric path tracer), which is unbiased
//! at every wavelength.
//!
//! Lighting: next-event estimation toward a light chosen uniformly, combined by the power
//! heuristic with BSDF/phase sampling for area lights. In the medium, single scattering from
//! point and spot lights — the backscatter that dominates underwater images with artificial
//! light — is also sampled equiangularly (Kulla & Fajardo 2012) on every segment, and combined
//! with the distance-sampled estimate by the power heuristic ([`MediumNee::Both`], the default).
//! Toward a spot light the equiangular density is restricted to the part of the segment inside
//! the light's outer cone ([`crate::light::cone_interval`], renormalised there, 0 outside, and the
//! same density enters both MIS weights), since the light is dark elsewhere; a segment that misses
//! the cone gets no NEE toward that spot at all. On `tools/mitsuba/scenes/bench-spot.toml` (a
//! hard-edged 22° spot) this halves the RMSE of a 16-spp render (0.117 → 0.066) at 0.7 % fewer
//! instructions per path. One-sample MIS between the two strategies
//! ([`MediumNee::OneSample`]: one shadow ray instead of two, 10 % fewer instructions) has the same
//! expectation but lost at equal time on both spot scenes (figures in `tools/mitsuba/README.md`),
//! so it is an option only. The equiangular angle is drawn uniformly (Kulla & Fajardo) with
//! probability 1/4 and else from the phase function ([`crate::phase_equiangular`]), whose
//! density ∝ p(θ)/r² also cancels the forward peak of water's particle phase functions toward a
//! lamp ahead of the segment.
//!
//! Forward glow: in a forward-scattering medium a diffuse surface is lit not only by a point,
//! spot or directional light itself but by the light's forward-scattered halo, which arrives
//! from directions within a few degrees of the light. Cosine sampling rarely finds those
//! directions and the phase function there is large (HG g = 0.9 peaks at 190× its mean), so
//! these surface → medium → light paths are the fireflies of underwater renders. At a diffuse
//! vertex in scattering water the bounce direction is therefore drawn from a one-sample mixture
//! (Veach 1997 §9.2.4, balance heuristic): with probability 1 − q cosine-weighted, with
//! probability q from a lobe about the direction toward one delta light chosen uniformly; the
//! path weight is f cos / p_mix, p_mix the marginal density over that choice (the cosine density
//! mixed with the mean of every light's lobe), so the estimator stays unbiased for any lobe and
//! each lamp's glow is sampled with a bounded weight whichever lobe was drawn; p_mix is also the
//! BSDF pdf in the MIS of area-light hits. (With the chosen lobe's density alone, a cosine-sampled
//! ray passing the other lamp of a two-lamp rig carried its glow at the cosine density: in the
//! default `spot-seafloor.toml` at 64 spp that made 2.2 % of pixels twice their 5 × 5 median,
//! 1.0 % with the marginal.) For point and spot lights the lobe has the glow's
//! own shape, a density ∝ Q(ψ)/sin ψ with Q(ψ) = ∫_ψ^π p dθ ([`PointGlowLobe`]): the glow is
//! singular like 1/ψ toward the lamp, and with Fournier–Forand particles most of it lies within a
//! milliradian. For directional lights and the sun it is a Henyey–Greenstein lobe (g =
//! [`GLOW_LOBE_G`]). The same glow reaches medium vertices, whose phase-sampled directions know
//! nothing of the lamp: there the new direction comes from a one-sample mixture of the phase
//! function and the point-light lobe (probability [`MEDIUM_GLOW_PROBABILITY`]), weighted p / p_mix.
//! In the demo's colorchecker-ranges frames (Jerlov presets with FF particles, a lamp on the
//! camera, 32 spp) the lobes and the phase-weighted equiangular sampling together took the
//! brightest pixel of `direct` and `backscatter` over the 12 frames from 4660 to 155, and the
//! 99.9th percentile of `backscatter` in the worst frame from 7.7 to 4.9
//! (`tools/mitsuba/exr_stats.py` on the frames before and after).
//!
//! Russian roulette after `rr_depth` vertices survives with q = min(0.95, max β · g), where g is
//! the product over the path's vertices of (the density its direction was drawn with) / (the
//! density of plain cosine or phase sampling): 1 in scenes without glow lobes, which are scenes
//! with no point, spot or directional light and no sun. A lobe-drawn direction toward a light has a
//! small β *because* the glow it will collect is large; roulette on the throughput alone (pbrt-v4
//! and Mitsuba use β · η²) ended most such paths and multiplied the survivors' large contributions
//! by 1/β. With g the survival is that of the same path without the lobes, as in adjoint-driven
//! roulette (Vorba & Křivánek 2016, survival ∝ throughput × expected radiance) with the lobes'
//! density ratio standing in for the radiance. 32-spp RMSE at `rr_depth` 4 against a 512-spp
//! render without roulette (128 × 96): harbour preset 3.11 → 0.57, coastal 1.07 → 0.36,
//! `spot-seafloor.toml` 0.288 → 0.097, `tools/mitsuba/scenes/bench-spot.toml` (256 × 192, its
//! `rr_depth` 3) 0.026 → 0.0072, at 0–15 % more time. Even so, roulette on paths of a few vertices
//! costs more variance than time it saves in lamp-lit water, and the scene files' default
//! `rr_depth` is the default `max_depth`, 8 (measurements in [`crate::description`]).
//!
//! Splitting near lamps: the in-scattered glow of a point or spot light seen from a medium point
//! at distance R is ∝ σ_s I / R, so a medium vertex near a lamp draws its next direction, and
//! with it the glow that segment's NEE collects, from a distribution whose spread grows as σ_s / R.
//! In turbid water such vertices are common (lamps sit beside the camera, where paths start) and
//! their NEE was most of the noise: in the harbour preset 90 % of the squared size of all NEE
//! contributions came from segments starting within 0.5 m of a lamp (a census of one 32-spp
//! render, 128 × 96, by temporary instrumentation). A medium vertex at
//! distance R of the nearest point or spot light therefore splits the NEE of its next segment
//! (splitting, the counterpart of Russian roulette in Arvo & Kirk 1990): it draws
//! n = ⌊κ σ̄_s / R⌋ directions (κ = [`NEE_SPLIT_AREA`], σ̄_s the path's mean scattering
//! coefficient, n ≤ [`MAX_NEE_SPLITS`]), traces a segment along each and adds each segment's NEE
//! with weight 1/n; the path continues along the first, whose NEE also has weight 1/n, so the
//! expectation is unchanged. n ∝ σ_s / R follows the size of the glow estimate (the optimal
//! splitting factor grows as the standard deviation of what is split, at a fixed cost per
//! split); κ was chosen from 0.5 and 0.75 m² and fixed radii of 0.5–3 m by the efficiency
//! (RMSE² × time, 32 spp, 5 seeds, `tools/rmse_vs_reference.py`, the scenes of the paragraph
//! above): harbour preset 1.7–1.8× (RMSE 0.57 → 0.31, the worst seed 0.67 → 0.34), coastal
//! 1.05–1.15× (two runs), and `spot-seafloor.toml` and `bench-spot.toml` 0.97–0.98×: σ̄_s ≈ 0.44
//! and 0.36/m there, so n > 1 only within 0.11 and 0.09 m of a lamp, the RMSE is the same and the
//! few split segments cost 2.2 % and 3.4 % more instructions a path (callgrind, `render_pixel`).
//! A fixed radius of 1.5 m did as well in the harbour but cost the default scene 1.3×.
//!
//! Sun, sky and sea surface ([`crate::sun`]): two more light entries of next-event estimation, and
//! the surface as a Fresnel interface for paths that reach it from below; its module doc states why
//! the layers' identities I = D + B and D = J·t still hold.

use std::cell::Cell;

use glam::{Vec3, Vec4};

use crate::accel::{SurfaceHit, ray_epsilon};
use crate::light::sampling::{LightEntry, LightQuery, LightSet, LightSpectra};
use crate::light::{Light, cone_interval};
use crate::material::{Material, fresnel_dielectric, reflect, refract};
use crate::medium::MediumCoefficients;
use crate::phase::{direction_around, henyey_greenstein, sample_henyey_greenstein_cos};
use crate::phase_equiangular::{DEFAULT_UNIFORM_FRACTION, PhaseEquiangular, PointGlowLobe, ScatterAngleDensity};
use crate::rgb_spectrum::RgbBasis;
use crate::rng::Sampler;
use crate::sampling::{
    Frame, TruncatedExponential, cosine_hemisphere, free_flight_pdf_from_transmittance, power_heuristic,
    sample_free_flight, uniform_index,
};
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, SpectrumLookup};

/// The default medium next-event estimation.
pub const DEFAULT_MEDIUM_NEE: MediumNee = MediumNee::Both;

/// Mean cosine of the lobe that samples a delta light's forward glow from diffuse surfaces.
pub const GLOW_LOBE_G: f32 = 0.85;
/// Probability of sampling the glow lobe instead of the cosine distribution, when there is one.
pub const GLOW_LOBE_PROBABILITY: f32 = 0.5;
/// Probability of sampling a point or spot light's glow lobe instead of the phase function at a
/// medium vertex, when there is one.
pub const MEDIUM_GLOW_PROBABILITY: f32 = 0.25;
/// κ of the NEE splitting near lamps (module doc), m²: a medium vertex at distance R of the
/// nearest point or spot light splits its next segment's NEE into ⌊κ σ̄_s / R⌋ segments.
pub const NEE_SPLIT_AREA: f32 = 0.5;
/// The most segments a medium vertex splits its NEE into.
pub const MAX_NEE_SPLITS: u32 = 16;

/// The lobe mixed with cosine sampling at a diffuse vertex in scattering water, about the
/// direction toward one light.
#[derive(Clone, Copy, Debug)]
enum GlowLobe<'a> {
    /// No lobe: cosine sampling only.
    None,
    /// A Henyey–Greenstein lobe (g = [`GLOW_LOBE_G`]) about the axis: directional lights and the sun.
    HenyeyGreenstein(Vec3),
    /// The shape of a point or spot light's glow ([`PointGlowLobe`]) about the axis.
    Point(Vec3, &'a PointGlowLobe),
}

/// The bounce distribution of a diffuse vertex: cosine-weighted about the shading normal, mixed
/// with the [`GlowLobe`] of one of the vertex's glow lights, chosen uniformly, when there are any.
///
/// The density is the marginal over that choice (Veach 1997 §9.2.4, the balance heuristic over
/// all the lobes): (1 − q) cos/π + q · (1/n) Σₖ lobeₖ. With the chosen light's lobe alone in the
/// denominator the estimator is still unbiased, but a cosine-sampled ray (or one from light 1's
/// lobe) that passes next to light 2 then carries light 2's glow, ∝ 1/(distance of closest
/// approach), at the cosine density: these were the fireflies of two-lamp scenes (the default
/// `spot-seafloor.toml`).
#[derive(Clone, Copy, Debug)]
struct DiffuseSampling<'a> {
    /// The lobe a bounce is drawn from with probability [`GLOW_LOBE_PROBABILITY`].
    lobe: GlowLobe<'a>,
    /// Its index among `candidates`.
    chosen: usize,
    /// Every glow light's lobe at the vertex, for the marginal density.
    candidates: GlowCandidates<'a>,
}

/// The glow lobes of the delta lights (and the sun) as seen from one diffuse vertex.
#[derive(Clone, Copy, Debug)]
struct GlowCandidates<'a> {
    /// The vertex.
    x: Vec3,
    /// The scene's lights.
    lights: &'a [Light],
    /// Indices into `lights` of the glow lights.
    glow_lights: &'a [usize],
    /// The axis of the sun's lobe, when the sun is a candidate after them.
    sun: Option<Vec3>,
    /// The lobe shape of point and spot lights.
    point_glow: &'a PointGlowLobe,
}

impl<'a> GlowCandidates<'a> {
    /// How many candidates there are.
    #[inline]
    fn len(&self) -> usize {
        self.glow_lights.len() + usize::from(self.sun.is_some())
    }

    /// Candidate `k`'s lobe.
    #[inline]
    fn lobe(&self, k: usize) -> GlowLobe<'a> {
        let Some(&light) = self.glow_lights.get(k) else {
            // The sun: its beam refracted into the water.
            return self.sun.map_or(GlowLobe::None, GlowLobe::HenyeyGreenstein);
        };
        match &self.lights[light] {
            Light::Point { position, .. } | Light::Spot { position, .. } => {
                match (*position - self.x).try_normalize() {
                    Some(a) => GlowLobe::Point(a, self.point_glow),
                    None => GlowLobe::None,
                }
            }
            Light::Directional { direction, .. } => GlowLobe::HenyeyGreenstein(-*direction),
        }
    }
}

impl DiffuseSampling<'_> {
    /// The mixture of the cosine density and the lobe's (when there is one).
    #[inline]
    fn mixture(cosine: f32, lobe: f32) -> f32 {
        (1.0 - GLOW_LOBE_PROBABILITY) * cosine + GLOW_LOBE_PROBABILITY * lobe
    }

    /// The density of `wi` given that `lobe` was chosen: the cosine density, mixed with the lobe's.
    #[inline]
    fn component(lobe: GlowLobe, cosine: f32, wi: Vec3) -> f32 {
        match lobe {
            GlowLobe::None => cosine,
            GlowLobe::HenyeyGreenstein(a) => Self::mixture(cosine, henyey_greenstein(wi.dot(a), GLOW_LOBE_G)),
            GlowLobe::Point(a, l) => Self::mixture(cosine, l.pdf(a, wi)),
        }
    }

    /// The marginal density of `wi` over the choice of lobe, the chosen one's component given.
    #[inline]
    fn marginal(&self, cosine: f32, wi: Vec3, chosen: f32) -> f32 {
        let n = self.candidates.len();
        if n <= 1 {
            return chosen;
        }
        let others: f32 = (0..n)
            .filter(|&k| k != self.chosen)
            .map(|k| Self::component(self.candidates.lobe(k), cosine, wi))
            .sum();
        (chosen + others) / n as f32
    }

    /// Solid-angle pdf of `wi` (unit) for shading normal `ns`.
    #[inline]
    fn pdf(&self, ns: Vec3, wi: Vec3) -> f32 {
        let cosine = wi.dot(ns).max(0.0) / std::f32::consts::PI;
        self.marginal(cosine, wi, Self::component(self.lobe, cosine, wi))
    }

    /// A direction and its marginal pdf.
    #[inline]
    fn sample(&self, ns: Vec3, sampler: &mut Sampler) -> (Vec3, f32) {
        let u = sampler.next_2d();
        let lobe = match self.lobe {
            GlowLobe::None => GlowLobe::None,
            lobe if sampler.next_f32() < GLOW_LOBE_PROBABILITY => lobe,
            _ => GlowLobe::None,
        };
        match lobe {
            GlowLobe::Point(a, l) => {
                // The lobe's pdf from the sampled angle (precise next to the axis).
                let (wi, lobe) = l.sample(a, u);
                let cosine = wi.dot(ns).max(0.0) / std::f32::consts::PI;
                (wi, self.marginal(cosine, wi, Self::mixture(cosine, lobe)))
            }
            GlowLobe::HenyeyGreenstein(a) => {
                let wi = direction_around(a, sample_henyey_greenstein_cos(GLOW_LOBE_G, u.x), u.y);
                (wi, self.pdf(ns, wi))
            }
            GlowLobe::None => {
                let wi = Frame::from_normal(ns).to_world(cosine_hemisphere(u));
                (wi, self.pdf(ns, wi))
            }
        }
    }
}

/// Settings of the integrator.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IntegratorSettings {
    /// Maximum number of scattering vertices (surface or medium) on a path; 1 = single scattering.
    pub max_depth: u32,
    /// Vertices after which Russian roulette starts.
    pub rr_depth: u32,
    /// Whether to add equiangular sampling toward point and spot lights (MIS with distance sampling).
    pub equiangular: bool,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        Self {
            max_depth: 16,
            rr_depth: 4,
            equiangular: true,
        }
    }
}

/// What a camera sample returns: the spectral layers and the first surface's attributes.
#[derive(Clone, Copy, Debug, Default)]
pub struct CameraSample {
    /// Radiance of paths whose first vertex is a surface (D).
    pub direct: SampledSpectrum,
    /// Radiance of paths whose first vertex is in the medium (B).
    pub backscatter: SampledSpectrum,
    /// Radiance leaving the first surface toward the camera (J).
    pub clean: SampledSpectrum,
    /// Transmittance along the camera ray to the first surface (0 where it escapes to infinity).
    pub transmittance: SampledSpectrum,
    /// The first surface, if the ray hits one.
    pub first_hit: Option<FirstHit>,
}

/// Attributes of the first surface a camera ray meets.
#[derive(Clone, Copy, Debug)]
pub struct FirstHit {
    /// Distance from the ray origin, metres.
    pub range: f32,
    /// Unit shading normal, world frame.
    pub normal: Vec3,
    /// Reflectance (linear sRGB).
    pub albedo: Vec3,
}

/// A path's per-wavelength state shared by all its segments.
struct PathContext<'a> {
    wl: SampledWavelengths,
    coeffs: MediumCoefficients,
    basis: RgbBasis,
    sampler: &'a mut Sampler,
    rays: &'a Cell<u64>,
    /// Inside a clear dielectric object (no medium).
    in_clear: bool,
    /// The first lights' spectra at the path's wavelengths, evaluated once per path.
    light_spectra: LightSpectra,
    /// Every vertex since the camera was specular (dielectric or the water surface): only such
    /// paths collect the sun and sky through the surface; the others have them by NEE.
    specular_chain: bool,
}

impl PathContext<'_> {
    /// What light sampling needs of the path at its current point.
    #[inline]
    fn light_query(&mut self) -> LightQuery<'_> {
        LightQuery {
            wl: &self.wl,
            coeffs: &self.coeffs,
            in_clear: self.in_clear,
            light_spectra: &self.light_spectra,
            sampler: self.sampler,
            rays: self.rays,
        }
    }
}

// `Surface`: a hit, with the texture's value there ([`crate::texture::Texture::eval`]) when it
// was looked up already. `WaterSurface`: a Fresnel reflection under the water surface at `x`,
// leaving along `dir_out`.
enum Vertex {
    Surface(SurfaceHit, Option<Vec3>),
    Medium { x: Vec3, dir_in: Vec3 },
    WaterSurface { x: Vec3, dir_out: Vec3 },
}

/// How the scattering distance of a medium segment was drawn, for the MIS weight of the
/// equiangular sample against it.
#[derive(Clone, Copy, Debug)]
enum DistanceDensity {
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

/// A direction sampled at a medium vertex ([`Integrator::sample_medium_direction`]).
#[derive(Clone, Copy, Debug)]
struct MediumDirection {
    dir_out: Vec3,
    /// The phase function's value.
    value: SampledSpectrum,
    /// The density of the mixture of phase function and glow lobes the direction was drawn from.
    pdf: f32,
    /// The phase function's own sampling density of the direction.
    phase_pdf: f32,
}

/// A distance-sampled scattering point on a medium segment: distance, transmittance e^{−σ_t t}
/// there, and the density it was drawn with (computed once, used by NEE and the path weight).
#[derive(Clone, Copy, Debug)]
struct ScatterPoint {
    t: f32,
    tr: SampledSpectrum,
    pdf: f32,
}

/// The integrator over one scene.
pub struct Integrator<'s> {
    scene: &'s Scene,
    settings: IntegratorSettings,
    /// The entries of light selection.
    lights: LightSet<'s>,
    /// Indices of the delta lights (point, spot, directional) whose forward glow is sampled.
    glow_lights: Vec<usize>,
    /// Whether the sun's refracted beam is sampled too.
    glow_sun: bool,
    /// Indices of the point and spot lights whose glow is sampled at medium vertices.
    medium_glow_lights: Vec<usize>,
    /// The medium's σ_a and σ_s, prepared for the per-path lookups.
    sigma_a: SpectrumLookup,
    sigma_s: SpectrumLookup,
    /// How medium segments combine distance and equiangular sampling.
    medium_nee: MediumNee,
    /// Whether the equiangular interval toward a spot light is clipped to its outer cone.
    cone_clipping: bool,
    /// The medium's phase function as a density over the scattering angle, for phase-weighted
    /// equiangular sampling ([`PhaseEquiangular`]).
    angle_density: ScatterAngleDensity,
    /// The probability of plain (uniform-angle) equiangular sampling in that mixture.
    equiangular_uniform_fraction: f32,
    /// The glow lobe of point and spot lights at diffuse vertices.
    point_glow: PointGlowLobe,
    /// The positions of the point and spot lights: medium vertices near one split their next
    /// segment's NEE ([`Self::nee_splits`]).
    split_lights: Vec<Vec3>,
}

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

impl<'s> Integrator<'s> {
    /// An integrator for `scene`.
    pub fn new(scene: &'s Scene, settings: IntegratorSettings) -> Self {
        let angle_density = ScatterAngleDensity::new(&scene.medium.phase);
        let point_glow = PointGlowLobe::new(&angle_density);
        Self {
            scene,
            settings,
            lights: LightSet::new(scene),
            glow_lights: (0..scene.lights.len()).collect(),
            medium_glow_lights: (0..scene.lights.len())
                .filter(|&i| scene.lights[i].position().is_some())
                .collect(),
            glow_sun: scene.sun_sky.as_ref().is_some_and(|ss| ss.sun.is_some()),
            sigma_a: SpectrumLookup::new(&scene.medium.sigma_a),
            sigma_s: SpectrumLookup::new(&scene.medium.sigma_s),
            medium_nee: DEFAULT_MEDIUM_NEE,
            cone_clipping: true,
            angle_density,
            equiangular_uniform_fraction: DEFAULT_UNIFORM_FRACTION,
            point_glow,
            split_lights: scene.lights.iter().filter_map(Light::position).collect(),
        }
    }

    /// The same integrator whose equiangular samples toward point and spot lights draw the
    /// scattering angle uniformly with probability `fraction` and from the phase function
    /// otherwise ([`PhaseEquiangular`]; default [`DEFAULT_UNIFORM_FRACTION`]; 1 is plain
    /// equiangular sampling): the same expectation; for tests and benchmarks.
    pub fn with_equiangular_uniform_fraction(mut self, fraction: f32) -> Self {
        self.equiangular_uniform_fraction = fraction.clamp(0.0, 1.0);
        self
    }

    /// The same integrator with medium next-event estimation `medium_nee` (default
    /// [`DEFAULT_MEDIUM_NEE`]): the same expectation; for tests and benchmarks.
    pub fn with_medium_nee(mut self, medium_nee: MediumNee) -> Self {
        self.medium_nee = medium_nee;
        self
    }

    /// The same integrator with equiangular sampling toward spot lights over the whole segment
    /// instead of only its part inside the outer cone: the same expectation, more variance; for
    /// tests and benchmarks.
    pub fn without_cone_clipping(mut self) -> Self {
        self.cone_clipping = false;
        self
    }

    /// The same integrator without forward-glow sampling at diffuse surfaces (plain cosine
    /// sampling): the same expectation, more variance in scattering water; for tests and benchmarks.
    pub fn without_glow_sampling(mut self) -> Self {
        self.glow_lights.clear();
        self.medium_glow_lights.clear();
        self.glow_sun = false;
        self
    }

    /// The same integrator without NEE splitting at medium vertices near lamps (module doc): the
    /// same expectation, more variance in turbid water; for tests and benchmarks.
    pub fn without_nee_splitting(mut self) -> Self {
        self.split_lights.clear();
        self
    }

    /// How many segments a medium vertex at `x` splits its next segment's NEE into: ⌊κ σ̄_s / R⌋
    /// for R the distance to the nearest point or spot light, within [1, [`MAX_NEE_SPLITS`]].
    #[inline]
    fn nee_splits(&self, x: Vec3, ctx: &PathContext) -> u32 {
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

    /// The first surface along a ray in the medium (or in a clear object) and the segment's end:
    /// the hit's distance, else where the ray leaves the water (∞ in a clear object or unbounded water).
    #[inline]
    fn trace_segment(&self, origin: Vec3, dir: Vec3, ctx: &PathContext) -> (Option<SurfaceHit>, f32) {
        let scene = self.scene;
        let exit = if ctx.in_clear {
            f32::INFINITY
        } else {
            scene.medium.exit_distance(origin, dir)
        };
        ctx.rays.set(ctx.rays.get() + 1);
        let hit = scene.geometry.intersect(origin, dir, 0.0, exit);
        (hit, hit.map_or(exit, |h| h.t))
    }

    /// A free-flight scattering point on a medium segment of length `t_seg`, if one falls on it:
    /// the distance drawn from σ_t's hero-mixture density ([`sample_free_flight`]).
    #[inline]
    fn free_flight_point(&self, t_seg: f32, ctx: &mut PathContext) -> Option<ScatterPoint> {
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

    /// The bounce distribution at a diffuse surface point `x`.
    #[inline]
    fn diffuse_sampling(&self, x: Vec3, ctx: &mut PathContext) -> DiffuseSampling<'_> {
        let candidates = GlowCandidates {
            x,
            lights: &self.scene.lights,
            glow_lights: &self.glow_lights,
            // `glow_sun` is set only when there is a sun: its beam refracted into the water.
            sun: self
                .scene
                .sun_sky
                .as_ref()
                .filter(|_| self.glow_sun)
                .map(|ss| -ss.beam_dir),
            point_glow: &self.point_glow,
        };
        let n = candidates.len();
        if n == 0 || ctx.in_clear || !ctx.coeffs.scatters() {
            return DiffuseSampling {
                lobe: GlowLobe::None,
                chosen: 0,
                candidates: GlowCandidates {
                    glow_lights: &[],
                    sun: None,
                    ..candidates
                },
            };
        }
        let chosen = uniform_index(ctx.sampler.next_f32(), n);
        DiffuseSampling {
            lobe: candidates.lobe(chosen),
            chosen,
            candidates,
        }
    }

    /// A new direction of travel at a medium vertex `x` for a path arriving along `dir_in`: the
    /// phase function's own sample, or with probability [`MEDIUM_GLOW_PROBABILITY`] one from the
    /// glow lobe of a point or spot light chosen uniformly among them (the glow that a
    /// phase-sampled direction finds as rarely as a cosine-sampled one does at a surface). The
    /// weight is the phase function over the mixture's marginal density
    /// ([`Self::medium_direction_mixture`], the lobes of all those lights averaged), which NEE
    /// toward area lights uses as well.
    #[inline]
    fn sample_medium_direction(&self, x: Vec3, dir_in: Vec3, ctx: &mut PathContext) -> Option<MediumDirection> {
        let phase = &self.scene.medium.phase;
        let n = self.medium_glow_lights.len();
        let pick = (n > 0).then(|| self.medium_glow_lights[uniform_index(ctx.sampler.next_f32(), n)]);
        let u = ctx.sampler.next_2d();
        let lobe_sample = pick.and_then(|pick| match self.glow_axis(pick, x) {
            Some(axis) if ctx.sampler.next_f32() < MEDIUM_GLOW_PROBABILITY => {
                Some((pick, self.point_glow.sample(axis, u)))
            }
            _ => None,
        });
        let d = match lobe_sample {
            Some((pick, (dir_out, lobe))) => {
                // The chosen lobe's pdf from the sampled angle (precise next to its axis).
                let (value, phase_pdf) = phase.eval_and_pdf(&ctx.wl, dir_in, dir_out);
                let others = self.medium_glow_pdf_sum(x, dir_out, Some(pick));
                MediumDirection {
                    dir_out,
                    value,
                    pdf: self.medium_direction_mixture(phase_pdf, lobe + others),
                    phase_pdf,
                }
            }
            None => {
                // Without glow lights the mixture is the phase function's own density.
                let ps = phase.sample(&ctx.wl, dir_in, u);
                let lobes = self.medium_glow_pdf_sum(x, ps.dir_out, None);
                MediumDirection {
                    dir_out: ps.dir_out,
                    value: ps.value,
                    pdf: self.medium_direction_mixture(ps.pdf, lobes),
                    phase_pdf: ps.pdf,
                }
            }
        };
        (d.pdf > 0.0).then_some(d)
    }

    /// The unit direction from `x` toward point or spot light `light`.
    #[inline]
    fn glow_axis(&self, light: usize, x: Vec3) -> Option<Vec3> {
        (self.scene.lights[light].position()? - x).try_normalize()
    }

    /// Σ over the medium glow lights (but `skip`) of their lobes' pdfs of `wi` from `x`.
    #[inline]
    fn medium_glow_pdf_sum(&self, x: Vec3, wi: Vec3, skip: Option<usize>) -> f32 {
        self.medium_glow_lights
            .iter()
            .filter(|&&i| Some(i) != skip)
            .filter_map(|&i| self.glow_axis(i, x))
            .map(|axis| self.point_glow.pdf(axis, wi))
            .sum()
    }

    /// The density of [`Self::sample_medium_direction`]'s directions given the phase function's
    /// pdf and the sum of the lights' lobe pdfs: (1 − P) p + P · (the lobes' mean), the light
    /// being chosen uniformly. Also the phase-sampling density in the MIS of NEE toward area lights.
    #[inline]
    fn medium_direction_mixture(&self, phase_pdf: f32, lobe_sum: f32) -> f32 {
        match self.medium_glow_lights.len() {
            0 => phase_pdf,
            n => (1.0 - MEDIUM_GLOW_PROBABILITY) * phase_pdf + MEDIUM_GLOW_PROBABILITY * lobe_sum / n as f32,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &IntegratorSettings {
        &self.settings
    }

    /// Estimates the layers for one camera ray (world frame, unit `dir`) at the wavelengths `wl`.
    /// `rays` counts every ray traced (closest-hit and shadow).
    pub fn camera_sample(
        &self,
        origin: Vec3,
        dir: Vec3,
        wl: SampledWavelengths,
        sampler: &mut Sampler,
        rays: &Cell<u64>,
    ) -> CameraSample {
        let scene = self.scene;
        // As `scene.medium.coefficients(&wl)`, by the prepared lookups.
        let (sigma_a, sigma_s) = (self.sigma_a.sample(&wl), self.sigma_s.sample(&wl));
        let coeffs = MediumCoefficients {
            sigma_a,
            sigma_s,
            sigma_t: sigma_a + sigma_s,
        };
        let light_spectra = self.lights.path_spectra(&wl);
        let mut ctx = PathContext {
            wl,
            coeffs,
            basis: RgbBasis::new(&wl),
            sampler,
            rays,
            in_clear: false,
            light_spectra,
            specular_chain: true,
        };
        let (hit, t_seg) = self.trace_segment(origin, dir, &ctx);
        let transmittance = coeffs.transmittance(t_seg);
        let mut out = CameraSample {
            transmittance,
            ..Default::default()
        };

        // Direct: the radiance leaving the first surface, attenuated by T(t_s).
        if let Some(h) = hit {
            // The reflectance at the hit, looked up once for the albedo layer and the first vertex.
            let albedo = self.first_hit_albedo(&h);
            let mut clean = self.emitted(&h, &ctx);
            clean += self.radiance_from(Vertex::Surface(h, Some(albedo)), Vec4::ONE, 1, dir, &mut ctx);
            out.clean = clean;
            out.direct = transmittance * clean;
            out.first_hit = Some(FirstHit {
                range: h.t,
                normal: h.ns,
                albedo,
            });
        } else if t_seg.is_finite()
            && let Some(ss) = &scene.sun_sky
        {
            // The water surface is the first surface: J is the radiance leaving it toward the camera.
            let p = origin + t_seg * dir;
            let ev = ss.from_below(p, dir, &ctx.wl, true, ctx.sampler.next_f32());
            let mut clean = ev.emitted;
            if let Some(r) = ev.reflected {
                let v = Vertex::WaterSurface { x: p, dir_out: r };
                clean += self.radiance_from(v, ev.weight, 1, dir, &mut ctx);
            }
            out.clean = clean;
            out.direct = transmittance * clean;
        }
        ctx.specular_chain = false;

        // Backscatter: in-scattering along [0, t_s), forced to scatter before the surface.
        if coeffs.scatters() {
            let density = TruncatedExponential::new(coeffs.sigma_t, t_seg);
            if let Some(t) = density.sample(ctx.sampler.next_f32(), ctx.sampler.next_f32()) {
                let tr = coeffs.transmittance(t);
                let sp = ScatterPoint {
                    t,
                    tr,
                    pdf: density.pdf_from_transmittance(tr),
                };
                let density = DistanceDensity::Truncated(density);
                let mut b = self.scatter_nee(origin, dir, t_seg, density, Some(sp), Vec4::ONE, 1, &mut ctx);
                if self.settings.max_depth > 1 {
                    let beta = sp.tr * coeffs.sigma_s / sp.pdf;
                    let x = origin + t * dir;
                    b += self.radiance_from(Vertex::Medium { x, dir_in: dir }, beta, 1, dir, &mut ctx);
                }
                out.backscatter = b;
            } else {
                // No wavelength can be sampled (σ_t = 0 at the chosen one): estimate by equiangular alone.
                let density = DistanceDensity::None;
                out.backscatter = self.scatter_nee(origin, dir, t_seg, density, None, Vec4::ONE, 1, &mut ctx);
            }
        }
        out
    }

    /// The reflectance (linear sRGB) of the surface at a hit, for the albedo layer.
    pub fn first_hit_albedo(&self, h: &SurfaceHit) -> Vec3 {
        let m = &self.scene.geometry.meshes[h.mesh as usize];
        match &self.scene.materials[m.material] {
            Material::Diffuse { albedo } => albedo.eval(h.uv, h.p),
            Material::Dielectric { .. } => Vec3::ONE,
        }
    }

    /// Radiance emitted by the surface at `h` toward where the ray came from.
    fn emitted(&self, h: &SurfaceHit, ctx: &PathContext) -> SampledSpectrum {
        let m = &self.scene.geometry.meshes[h.mesh as usize];
        match m.emission {
            Some(e) => {
                let e = &self.scene.emissions[e];
                if h.front_face || e.two_sided {
                    e.spectrum.sample(&ctx.wl) * e.radiance
                } else {
                    Vec4::ZERO
                }
            }
            None => Vec4::ZERO,
        }
    }

    /// Continues a path from a vertex: scatters there, traces on, and returns the radiance it
    /// gathers (already multiplied by `beta`). `depth` counts the vertices so far including `v`.
    fn radiance_from(
        &self,
        mut v: Vertex,
        mut beta: SampledSpectrum,
        mut depth: u32,
        mut ray_dir: Vec3,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        let scene = self.scene;
        let s = &self.settings;
        let mut l = Vec4::ZERO;
        // g of the module doc: Π over the vertices of (the density a direction was drawn with) /
        // (the density of plain cosine or phase sampling), what the glow lobes took out of β in
        // anticipation of a light's glow, given back to Russian roulette below.
        let mut guide = 1.0f32;
        // The weight of the next segment's NEE: 1/n after a vertex that split it n ways.
        let mut nee_share = 1.0f32;
        loop {
            let last = depth >= s.max_depth;
            // Scatter at the vertex: NEE (surfaces; medium vertices had theirs in scatter_nee) and a new direction.
            let (origin, dir, prev_pdf) = match &v {
                Vertex::Surface(h, known_rgb) => {
                    let mesh = &scene.geometry.meshes[h.mesh as usize];
                    match &scene.materials[mesh.material] {
                        Material::Diffuse { albedo } => {
                            ctx.specular_chain = false;
                            let rho = match known_rgb {
                                Some(rgb) => albedo.reflectance_given(*rgb, h.uv, &ctx.basis, &ctx.wl),
                                None => albedo.reflectance(h.uv, h.p, &ctx.basis, &ctx.wl),
                            };
                            let sampling = self.diffuse_sampling(h.p, ctx);
                            l += beta * rho * self.surface_nee(h, &sampling, last, ctx);
                            if last {
                                break;
                            }
                            let (wi, pdf) = sampling.sample(h.ns, ctx.sampler);
                            let cos = wi.dot(h.ns);
                            if wi.dot(h.ng) <= 0.0 || cos <= 0.0 || !(pdf > 0.0) {
                                break;
                            }
                            // f cos / pdf = (ρ/π) cos / p_mix (= ρ for plain cosine sampling).
                            beta *= rho * (cos / (std::f32::consts::PI * pdf));
                            guide *= pdf / (cos / std::f32::consts::PI);
                            (h.p + h.ng * ray_epsilon(h.p), wi, pdf)
                        }
                        Material::Dielectric { ior } => {
                            if last {
                                break;
                            }
                            let eta = if h.front_face { *ior } else { 1.0 / ior };
                            let cos_i = -ray_dir.dot(h.ng);
                            let f = fresnel_dielectric(cos_i, eta);
                            let u = ctx.sampler.next_f32();
                            match refract(ray_dir, h.ng, eta).filter(|_| u >= f) {
                                Some(t) => {
                                    // Radiance is scaled by 1/η² across the interface (Veach 1997 §5.2).
                                    beta /= eta * eta;
                                    ctx.in_clear = h.front_face;
                                    (h.p - h.ng * ray_epsilon(h.p), t, f32::INFINITY)
                                }
                                None => (h.p + h.ng * ray_epsilon(h.p), reflect(ray_dir, h.ng), f32::INFINITY),
                            }
                        }
                    }
                }
                Vertex::Medium { x, dir_in } => {
                    ctx.specular_chain = false;
                    if last {
                        break;
                    }
                    let Some(d) = self.sample_medium_direction(*x, *dir_in, ctx) else {
                        break;
                    };
                    // Splitting near lamps (module doc): n − 1 more segments' NEE, each with 1/n.
                    let splits = self.nee_splits(*x, ctx);
                    if splits > 1 {
                        nee_share = 1.0 / splits as f32;
                        for _ in 1..splits {
                            if let Some(e) = self.sample_medium_direction(*x, *dir_in, ctx) {
                                let beta_e = beta * (e.value / e.pdf) * nee_share;
                                l += self.split_segment_nee(*x, e.dir_out, beta_e, depth, ctx);
                            }
                        }
                    }
                    beta *= d.value / d.pdf;
                    guide *= d.pdf / d.phase_pdf;
                    (*x, d.dir_out, d.pdf)
                }
                Vertex::WaterSurface { x, dir_out } => {
                    if last {
                        break;
                    }
                    (*x - Vec3::Z * ray_epsilon(*x), *dir_out, f32::INFINITY)
                }
            };
            // Russian roulette on the throughput the path would have had without the glow lobes,
            // β · g (module doc); any q in (0, 1] that depends only on the path so far keeps the
            // estimate unbiased. A NaN (β = 0 with g = ∞) ends the path before `min` could hide it.
            if depth >= s.rr_depth {
                let throughput = beta.max_element() * guide;
                if !(throughput > 0.0) {
                    break;
                }
                let q = throughput.min(0.95);
                if ctx.sampler.next_f32() >= q {
                    break;
                }
                beta /= q;
            }
            ray_dir = dir;
            // Trace the next segment. A split vertex is a medium vertex, so the segment after it
            // is in scattering water and its NEE below takes (and resets) `nee_share`.
            let in_medium = !ctx.in_clear;
            debug_assert!(nee_share == 1.0 || (in_medium && ctx.coeffs.scatters()));
            let (hit, t_seg) = self.trace_segment(origin, dir, ctx);
            if in_medium && ctx.coeffs.scatters() {
                let scatter = self.free_flight_point(t_seg, ctx);
                let density = DistanceDensity::FreeFlight(ctx.coeffs.sigma_t);
                l += self.scatter_nee(origin, dir, t_seg, density, scatter, beta * nee_share, depth + 1, ctx);
                nee_share = 1.0;
                if let Some(sp) = scatter {
                    beta *= sp.tr * ctx.coeffs.sigma_s / sp.pdf;
                    v = Vertex::Medium {
                        x: origin + sp.t * dir,
                        dir_in: dir,
                    };
                    depth += 1;
                    continue;
                }
                if t_seg.is_finite() {
                    // T(t_seg) / P̄(pass t_seg), with P̄ = ¼ Σᵢ e^{−σᵢ t_seg}.
                    let tr = ctx.coeffs.transmittance(t_seg);
                    beta *= tr / (0.25 * tr.element_sum());
                }
            } else if in_medium {
                beta *= ctx.coeffs.transmittance(t_seg);
            }
            if hit.is_none()
                && in_medium
                && t_seg.is_finite()
                && let Some(ss) = &scene.sun_sky
            {
                // The path reaches the water surface from below.
                let p = origin + t_seg * dir;
                let ev = ss.from_below(p, dir, &ctx.wl, ctx.specular_chain, ctx.sampler.next_f32());
                l += beta * ev.emitted;
                let Some(r) = ev.reflected else { break };
                beta *= ev.weight;
                v = Vertex::WaterSurface { x: p, dir_out: r };
                depth += 1;
                if beta.max_element() <= 0.0 {
                    break;
                }
                continue;
            }
            let Some(h) = hit else { break };
            // Emission found by BSDF/phase sampling, weighted against light sampling.
            let le = self.emitted(&h, ctx);
            if le.max_element() > 0.0 {
                let w = if prev_pdf.is_infinite() {
                    1.0
                } else {
                    power_heuristic(prev_pdf, self.lights.area_pdf(h.t, h.ng.dot(-dir).abs()))
                };
                l += beta * le * w;
            }
            v = Vertex::Surface(h, None);
            depth += 1;
            if beta.max_element() <= 0.0 {
                break;
            }
        }
        l
    }

    /// In-scattered single-scattering light along a medium segment [0, t_seg) of the ray
    /// `origin + t dir`, multiplied by `beta`: next-event estimation at the distance-sampled
    /// point `scatter` (drawn with `density`), and, for a point or spot light, at an
    /// equiangular point; the two combined by the power heuristic. `depth` is the vertex number
    /// the scattering point would have.
    #[allow(clippy::too_many_arguments)]
    fn scatter_nee(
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
        let entry = self.lights.pick(ctx.sampler.next_f32());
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
        let entry = self.lights.pick(ctx.sampler.next_f32());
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase::PhaseFunction;
    use crate::spectrum::Spectrum;

    /// The bounce distribution of a diffuse vertex beside two lamps and a directional light samples
    /// every lamp's glow with a bounded weight, and its density is the density of its samples.
    ///
    /// Each candidate's lobe is a normalised glow shape, and the marginal density is at least
    /// (q/n) times each lobe, so lobeₖ(ω)/p(ω) ≤ n/q for every sample and every k: the glow of a
    /// lamp the vertex did not choose is not weighted by the cosine density alone. (With the
    /// chosen light's lobe alone as the density — the estimator before — a cosine-sampled ray
    /// next to the other lamp had a weight ∝ 1/ψ, far beyond the bound.) And since ∫ lobeₖ = 1
    /// over the sphere, the mean of lobeₖ/p over the samples is 1, within 4 standard errors
    /// (fixed seed).
    #[test]
    fn diffuse_glow_sampling_bounds_every_lamps_glow() {
        let density = ScatterAngleDensity::new(&PhaseFunction::HenyeyGreenstein { g: 0.9 });
        let point_glow = PointGlowLobe::new(&density);
        let lamp = |position: Vec3| Light::Point {
            position,
            intensity: 1.0,
            spectrum: Spectrum::constant(1.0),
        };
        let lights = [
            lamp(Vec3::new(0.4, 0.0, 0.5)),
            lamp(Vec3::new(-0.3, 0.25, 0.2)),
            Light::Directional {
                direction: Vec3::new(0.2, 0.1, -1.0).normalize(),
                irradiance: 1.0,
                spectrum: Spectrum::constant(1.0),
            },
        ];
        let glow_lights = [0, 1, 2];
        let candidates = GlowCandidates {
            x: Vec3::ZERO,
            lights: &lights,
            glow_lights: &glow_lights,
            sun: None,
            point_glow: &point_glow,
        };
        let n = candidates.len();
        let ns = Vec3::Z;
        // 1 % slack: the pdf of a lobe sample comes from its angle, lobe.pdf from its f32 direction.
        let bound = n as f32 / GLOW_LOBE_PROBABILITY * 1.01;
        let samples = 400_000;
        let mut sampler = Sampler::new(17, 0, 0);
        let mut sums = [0f64; 2];
        let mut squares = [0f64; 2];
        for _ in 0..samples {
            let chosen = uniform_index(sampler.next_f32(), n);
            let sampling = DiffuseSampling {
                lobe: candidates.lobe(chosen),
                chosen,
                candidates,
            };
            let (wi, pdf) = sampling.sample(ns, &mut sampler);
            assert!(pdf > 0.0, "{wi} has density {pdf}");
            let relative = (pdf - sampling.pdf(ns, wi)).abs() / pdf;
            assert!(relative < 0.02, "sample pdf {pdf} vs pdf() at {wi}");
            for k in 0..2 {
                let GlowLobe::Point(axis, lobe) = candidates.lobe(k) else {
                    unreachable!("candidates 0 and 1 are lamps")
                };
                let ratio = lobe.pdf(axis, wi) / pdf;
                assert!(ratio <= bound, "lamp {k}: lobe/p = {ratio} > {bound} at {wi}");
                sums[k] += ratio as f64;
                squares[k] += (ratio as f64).powi(2);
            }
        }
        for k in 0..2 {
            let mean = sums[k] / samples as f64;
            let se = ((squares[k] / samples as f64 - mean * mean) / samples as f64).sqrt();
            assert!((mean - 1.0).abs() < 4.0 * se, "lamp {k}: ∫ lobe = {mean} ± {se}, not 1");
        }
    }
}
