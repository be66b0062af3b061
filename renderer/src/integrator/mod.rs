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

pub mod glow;
pub mod medium_nee;
mod scatter;

use std::cell::Cell;

use glam::{Vec3, Vec4};

pub use medium_nee::{DEFAULT_MEDIUM_NEE, MediumNee};

use crate::accel::SurfaceHit;
use crate::light::Light;
use crate::light::sampling::{LightQuery, LightSet, LightSpectra};
use crate::material::Material;
use crate::medium::MediumCoefficients;
use crate::phase_equiangular::{DEFAULT_UNIFORM_FRACTION, ScatterAngleDensity};
use crate::rgb_spectrum::RgbBasis;
use crate::rng::Sampler;
use crate::sampling::{TruncatedExponential, power_heuristic};
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, SpectrumLookup};
use glow::PointGlowLobe;
use medium_nee::{DistanceDensity, ScatterPoint};
use scatter::{Bounce, PathState};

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
    /// equiangular sampling ([`crate::phase_equiangular::PhaseEquiangular`]).
    angle_density: ScatterAngleDensity,
    /// The probability of plain (uniform-angle) equiangular sampling in that mixture.
    equiangular_uniform_fraction: f32,
    /// The glow lobe of point and spot lights at diffuse vertices.
    point_glow: PointGlowLobe,
    /// The positions of the point and spot lights: medium vertices near one split their next
    /// segment's NEE ([`Self::nee_splits`]).
    split_lights: Vec<Vec3>,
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
    /// otherwise ([`crate::phase_equiangular::PhaseEquiangular`]; default
    /// [`DEFAULT_UNIFORM_FRACTION`]; 1 is plain equiangular sampling): the same expectation; for
    /// tests and benchmarks.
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

    /// The same integrator without NEE splitting at medium vertices near lamps ([`medium_nee`]):
    /// the same expectation, more variance in turbid water; for tests and benchmarks.
    pub fn without_nee_splitting(mut self) -> Self {
        self.split_lights.clear();
        self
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

    /// Continues a path from a vertex: scatters there, traces on, and returns the radiance it
    /// gathers (already multiplied by `beta`). `depth` counts the vertices so far including `v`.
    fn radiance_from(
        &self,
        mut v: Vertex,
        beta: SampledSpectrum,
        mut depth: u32,
        mut ray_dir: Vec3,
        ctx: &mut PathContext,
    ) -> SampledSpectrum {
        let s = &self.settings;
        let mut path = PathState::new(beta);
        loop {
            let last = depth >= s.max_depth;
            // Scatter at the vertex: NEE at a surface (a medium vertex had its NEE with the
            // segment it lies on) and the next direction, unless the path ends here.
            let bounce = match &v {
                Vertex::Surface(h, known_rgb) => self.scatter_surface(h, *known_rgb, ray_dir, last, &mut path, ctx),
                Vertex::Medium { x, dir_in } => self.scatter_medium(*x, *dir_in, depth, last, &mut path, ctx),
                Vertex::WaterSurface { x, dir_out } => scatter::leave_water_surface(*x, *dir_out, last),
            };
            let Some(Bounce {
                origin,
                dir,
                pdf: prev_pdf,
            }) = bounce
            else {
                break;
            };

            // Russian roulette on β · g.
            if depth >= s.rr_depth && !path.survives_roulette(ctx.sampler) {
                break;
            }
            ray_dir = dir;

            // Trace the next segment. A split vertex is a medium vertex, so the segment after it
            // is in scattering water and its NEE below takes (and resets) `nee_share`.
            let in_medium = !ctx.in_clear;
            debug_assert!(path.nee_share == 1.0 || (in_medium && ctx.coeffs.scatters()));
            let (hit, t_seg) = self.trace_segment(origin, dir, ctx);

            // Scatter in the water (free flight, with the segment's NEE) or pass through it.
            if in_medium && ctx.coeffs.scatters() {
                let scatter = self.free_flight_point(t_seg, ctx);
                let density = DistanceDensity::FreeFlight(ctx.coeffs.sigma_t);
                let beta_nee = path.beta * path.nee_share;
                path.l += self.scatter_nee(origin, dir, t_seg, density, scatter, beta_nee, depth + 1, ctx);
                path.nee_share = 1.0;
                if let Some(sp) = scatter {
                    path.beta *= sp.tr * ctx.coeffs.sigma_s / sp.pdf;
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
                    path.beta *= tr / (0.25 * tr.element_sum());
                }
            } else if in_medium {
                path.beta *= ctx.coeffs.transmittance(t_seg);
            }

            if hit.is_none()
                && in_medium
                && t_seg.is_finite()
                && let Some(ss) = &self.scene.sun_sky
            {
                // Reach the water surface from below: light from above (specular chains only)
                // and the Fresnel reflection back into the water.
                let p = origin + t_seg * dir;
                let ev = ss.from_below(p, dir, &ctx.wl, ctx.specular_chain, ctx.sampler.next_f32());
                path.l += path.beta * ev.emitted;
                let Some(r) = ev.reflected else { break };
                path.beta *= ev.weight;
                v = Vertex::WaterSurface { x: p, dir_out: r };
            } else {
                // Hit a surface, or leave the scene.
                let Some(h) = hit else { break };
                // Emission found by BSDF/phase sampling, weighted against light sampling.
                let le = self.emitted(&h, ctx);
                if le.max_element() > 0.0 {
                    let w = if prev_pdf.is_infinite() {
                        1.0
                    } else {
                        power_heuristic(prev_pdf, self.lights.area_pdf(h.t, h.ng.dot(-dir).abs()))
                    };
                    path.l += path.beta * le * w;
                }
                v = Vertex::Surface(h, None);
            }
            depth += 1;
            if path.beta.max_element() <= 0.0 {
                break;
            }
        }
        path.l
    }
}
