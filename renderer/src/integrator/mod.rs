//! Volumetric path tracing of the radiative transfer equation, with exact ground-truth layers.
//!
//! The integrator computes the radiance that reaches the camera through homogeneous, chromatic
//! water (absorption σ_a, scattering σ_s and a phase function, all per wavelength) from point,
//! spot and directional lights, emissive surfaces, and the sun and sky above a sea surface
//! ([`crate::sun`]), reflected by diffuse surfaces and refracted by clear dielectrics. Along
//! each camera ray to its first surface at distance t_s, the radiance splits exactly into
//!
//! ```text
//! L = T(t_s) L_o(x_s)  +  ∫₀^{t_s} T(t) σ_s L_s(t) dt          T(t) = exp(−σ_t t)
//!     └── direct D ──┘    └──────── backscatter B ────────┘
//! ```
//!
//! with L_o the radiance leaving the surface toward the camera (the clean image J) and L_s the
//! in-scattered radiance (Veach 1997; Novák et al. 2018, "Monte Carlo Methods for Volumetric
//! Light Transport Simulation", CGF 37(2)). [`Integrator::camera_sample`] estimates both terms on
//! every camera sample, splitting the first segment: D = T(t_s)·J holds per sample and per
//! wavelength, and B is sampled with a distance drawn in [0, t_s) from the truncated exponential
//! of σ_t. Every later segment uses free-flight sampling. In chromatic water σ_t differs per
//! wavelength: distances are drawn at one of the four wavelengths and weighted by the balance
//! heuristic over all four (the one-sample spectral MIS of Wilkie et al. 2014, as in pbrt-v4's
//! volumetric path tracer), which is unbiased at every wavelength.
//!
//! # The path loop
//!
//! `radiance_from` continues a path from its first vertex in one loop, in the manner of pbrt-v4's
//! `VolPathIntegrator::Li`: scatter at the vertex (next-event estimation and a new direction),
//! Russian roulette, trace the next segment, scatter in the water on it or pass through, then the
//! water surface from below or the next surface and its emission. Each kind of vertex scatters
//! in a helper of its own (`scatter`, [`medium_nee`]):
//!
//! - Diffuse surface: NEE toward one light, then a bounce from the cosine / glow-lobe mixture.
//! - Dielectric: reflection or refraction, chosen in proportion to Fresnel (radiance scaled by
//!   1/η² across the interface).
//! - Medium vertex: a new direction from the phase / glow-lobe mixture; the NEE of a medium point
//!   is taken with the segment it lies on.
//! - Water surface from below: light from above for purely specular chains, and the Fresnel
//!   reflection back into the water; [`crate::sun`] states why I = D + B and D = J·t still hold.
//!
//! # Light sampling
//!
//! Next-event estimation samples every entry of the scene's [`LightSet`] (one chosen uniformly in
//! scenes with many): each delta light, all emissive triangles as one entry, and the sun and the
//! sky, so a lamp pair adds no selection noise. Area lights are combined with
//! BSDF and phase sampling by the power heuristic, the light's density including its selection
//! probability; delta lights, the sun and the sky are sampled by NEE alone (only a purely
//! specular chain from the camera also sees the sun and the sky through the surface). On every
//! medium segment single scattering toward each light is estimated at the distance-sampled
//! point and, for point and spot lights, at an equiangular point drawn with a density ∝ p(θ)/r²,
//! combined by the power heuristic and restricted to a spot's lit cone ([`medium_nee`]). This is
//! the backscatter that dominates underwater images with artificial light.
//!
//! # Forward glow
//!
//! In a forward-scattering medium a surface is lit also by a lamp's forward-scattered halo, which
//! arrives from directions within a few degrees of the lamp, where the phase function is large.
//! Cosine and phase sampling rarely find those directions, so diffuse and medium vertices draw
//! their directions from mixtures with lobes shaped like each light's glow, weighted by the
//! mixture's marginal density ([`glow`]).
//!
//! # Russian roulette and splitting
//!
//! After `rr_depth` vertices a path survives with q = min(0.95, max β · g), where g is the
//! product over the path's vertices of (the density its direction was drawn with) / (the density
//! of plain cosine or phase sampling): 1 in scenes without glow lobes, which are scenes with no
//! point, spot or directional light and no sun. A lobe-drawn direction toward a light has a small
//! β *because* the glow it will collect is large; roulette on the throughput alone (pbrt-v4 and
//! Mitsuba use β · η²) would end most such paths and multiply the survivors' large
//! contributions by 1/β. With g the survival is that of the same path without the lobes, as in
//! adjoint-driven roulette (Vorba & Křivánek 2016, survival ∝ throughput × expected radiance),
//! the lobes' density ratio standing in for the radiance. Roulette on paths of a few vertices
//! still costs more variance than the time it saves in lamp-lit water, so the scene files'
//! default `rr_depth` is the default `max_depth`, 8 ([`crate::description`]).
//!
//! The counterpart, splitting, runs at medium vertices near a point or spot light, whose glow
//! ∝ σ_s I / R makes their next segment's NEE noisy: such a vertex estimates that NEE on n ∝
//! σ_s / R segments, each weighted 1/n ([`medium_nee`]).
//!
//! # Modules
//!
//! - [`glow`]: the glow lobes and the direction mixtures of diffuse and medium vertices.
//! - [`medium_nee`]: NEE on medium segments (distance-sampled and equiangular) and its splitting.
//! - `scatter`: the per-vertex scattering of the path loop and the NEE at diffuse surfaces.
//! - [`crate::light::sampling`]: the light set, light selection and the sample of each kind of
//!   light.
//! - [`crate::phase_equiangular`]: phase-weighted equiangular distances and the angle tables.
//!
//! # Settings
//!
//! | setting | meaning |
//! |---|---|
//! | [`IntegratorSettings::max_depth`] | the most scattering vertices (surface or medium) on a path; 1 is single scattering |
//! | [`IntegratorSettings::rr_depth`] | the vertices after which Russian roulette starts |
//! | [`IntegratorSettings::equiangular`] | whether medium NEE toward point and spot lights also samples equiangularly |
//!
//! The builders `with_*` and `without_*` change a strategy without changing the expectation, for
//! tests and benchmarks. The measurements that chose each strategy and its parameters are in
//! `docs/measurements.md`.

pub mod glow;
pub mod medium_nee;
pub mod photon;
mod scatter;

use std::cell::Cell;

use glam::{Vec3, Vec4};

pub use medium_nee::{DEFAULT_MEDIUM_NEE, MediumNee};
pub use photon::{Estimator, PhotonEstimate, PhotonMap};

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
    /// How light that scattered more than once is estimated ([`photon`]).
    #[serde(default)]
    pub estimator: Estimator,
}

/// The scene file's defaults (`[render]` in scenes/README.md): 8 vertices, roulette only past
/// them, equiangular sampling on.
impl Default for IntegratorSettings {
    fn default() -> Self {
        Self {
            max_depth: 8,
            rr_depth: 8,
            equiangular: true,
            estimator: Estimator::Paths,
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
    /// The photon estimate, on the samples that gathered one ([`photon`]).
    pub photons: Option<PhotonEstimate>,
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
    /// [`Self::with_plain_sampling`].
    plain_sampling: bool,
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
            plain_sampling: false,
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

    /// The same integrator as it sampled before scrambled Sobol points, visible wavelengths and
    /// NEE toward every light: independent random numbers, uniform wavelengths, one light entry
    /// per NEE chosen uniformly. The same expectation, more variance; for tests and benchmarks.
    pub fn with_plain_sampling(mut self) -> Self {
        self.lights = self
            .lights
            .with_selection(crate::light::sampling::LightSelection::Uniform);
        self.plain_sampling = true;
        self
    }

    /// Whether [`Self::with_plain_sampling`] was asked for: the renderer then draws a pixel's
    /// samples from [`Sampler::new`] with uniform wavelengths.
    pub fn plain_sampling(&self) -> bool {
        self.plain_sampling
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
        self.camera_sample_gathering(origin, dir, wl, sampler, rays, None)
    }

    /// Whether the settings ask for photon maps ([`photon`]).
    pub fn uses_photons(&self) -> bool {
        matches!(self.settings.estimator, Estimator::Photons { .. })
    }

    /// [`Self::camera_sample`], with the photon estimator: with [`Estimator::Photons`] a sample
    /// whose first vertex is diffuse or in the water ends there after its NEE, and adds the
    /// photon estimate of J (and D) from `photons` when given; the renderer adds B's
    /// ([`photon::splat`]).
    pub fn camera_sample_gathering(
        &self,
        origin: Vec3,
        dir: Vec3,
        wl: SampledWavelengths,
        sampler: &mut Sampler,
        rays: &Cell<u64>,
        photons: Option<&PhotonMap>,
    ) -> CameraSample {
        let scene = self.scene;
        let photon_mode = self.uses_photons();
        let mut estimate = PhotonEstimate::default();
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
            // With photons, a diffuse first vertex takes its NEE only (depth = max_depth ends the path).
            let diffuse = self.diffuse_texture(&h).filter(|_| photon_mode);
            let depth = if diffuse.is_some() { self.settings.max_depth } else { 1 };
            clean += self.radiance_from(Vertex::Surface(h, Some(albedo)), Vec4::ONE, depth, dir, &mut ctx);
            if let (Some(texture), Some(map)) = (diffuse, photons) {
                let max_index = self.settings.max_depth - 1;
                (estimate.clean, estimate.direct) = map.surface_estimate(&h, texture, albedo, h.t, max_index);
            }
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

        // Backscatter: in-scattering along [0, t_s), forced to scatter before the surface. Its
        // subpath draws from the leading (Sobol) dimensions too, in a stream of its own.
        ctx.sampler.begin_subpath(1);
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
                // With photons, only a scattering point in the camera's near field continues.
                let near = match self.settings.estimator {
                    Estimator::Photons {
                        radius,
                        backscatter: true,
                        ..
                    } => photon::NEAR_FIELD_RADII * radius,
                    _ => f32::INFINITY,
                };
                if self.settings.max_depth > 1 && t < near {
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
        if photons.is_some() && photon_mode {
            out.photons = Some(estimate);
        }
        out
    }

    /// The reflectance texture of a diffuse surface hit (`None` for a dielectric).
    fn diffuse_texture(&self, h: &SurfaceHit) -> Option<&crate::texture::Texture> {
        let m = &self.scene.geometry.meshes[h.mesh as usize];
        match &self.scene.materials[m.material] {
            Material::Diffuse { albedo } => Some(albedo),
            Material::Dielectric { .. } => None,
        }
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
