//! Sampling the forward glow of lamps and the sun: the direction mixtures of diffuse and medium
//! vertices.
//!
//! In a forward-scattering medium a surface is lit not only by a point, spot or directional
//! light itself but by the light's forward-scattered halo, which arrives from directions within a
//! few degrees of the light. A ray from x, at distance R from a point light of intensity I, at
//! angle ψ to the direction of the light passes it at D = R sin ψ, and the scattering angle θ
//! runs from ψ (at x) to π, so without attenuation (the change of variables of
//! [`crate::phase_equiangular`])
//!
//! ```text
//! L_glow(ψ) = σ_s I Q(ψ) / (R sin ψ),     Q(ψ) = ∫_ψ^π p(θ) dθ,
//! ```
//!
//! singular like 1/ψ toward the light, and more so where the phase function is peaked (HG with
//! g = 0.9 peaks at 190 times its mean; with Fournier–Forand particles most of the glow lies
//! within a milliradian). Cosine and phase sampling rarely find those directions, and the paths
//! surface → medium → light that do are the fireflies of underwater renders. So:
//!
//! - [`PointGlowLobe`] draws directions about the direction toward a point or spot light with a
//!   solid-angle density ∝ Q(ψ)/sin ψ, so that L_glow/pdf is bounded by 1/R.
//! - At a diffuse vertex in scattering water the bounce comes from a one-sample mixture
//!   (`DiffuseSampling`; Veach 1997 §9.2.4): with probability 1 − q cosine-weighted, with
//!   probability q = [`GLOW_LOBE_PROBABILITY`] from the lobe of one glow light chosen uniformly
//!   (the point-light lobe for point and spot lights, a Henyey–Greenstein lobe of g =
//!   [`GLOW_LOBE_G`] for directional lights and the sun's refracted beam). The weight is
//!   f cos / p_mix with p_mix the marginal density over that choice, the balance heuristic over
//!   every light's lobe: each lamp's glow is then sampled with a bounded weight whichever lobe
//!   was drawn. p_mix is also the BSDF density in the MIS of area-light hits.
//! - At a medium vertex the new direction comes from the phase function, or with probability
//!   [`MEDIUM_GLOW_PROBABILITY`] from the lobe of a point or spot light or the sun chosen uniformly
//!   (`Integrator::sample_medium_direction`), weighted by the phase function over the
//!   mixture's marginal density, which NEE toward area lights uses as its phase-sampling density.
//!
//! Each drawn direction's p_mix / (cosine or phase density) enters Russian roulette as the factor
//! g ([`super`]).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::{Integrator, PathContext};
use crate::light::Light;
use crate::phase::{
    PolarSample, direction_around, direction_around_polar, henyey_greenstein, sample_henyey_greenstein_cos,
};
use crate::phase_equiangular::{CELLS, ScatterAngleDensity, angle_cell, cell, edge};
use crate::rng::Sampler;
use crate::sampling::{Frame, cosine_hemisphere, uniform_index};
use crate::spectrum::SampledSpectrum;

/// Mean cosine of the lobe that samples a delta light's forward glow from diffuse surfaces.
pub const GLOW_LOBE_G: f32 = 0.85;
/// Probability of sampling the glow lobe instead of the cosine distribution, when there is one.
pub const GLOW_LOBE_PROBABILITY: f32 = 0.5;
/// Probability of sampling a point or spot light's glow lobe instead of the phase function at a
/// medium vertex, when there is one.
pub const MEDIUM_GLOW_PROBABILITY: f32 = 0.25;

/// The lobe mixed with cosine sampling at a diffuse vertex in scattering water, about the
/// direction toward one light.
#[derive(Clone, Copy, Debug)]
pub(super) enum GlowLobe<'a> {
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
/// approach), at the cosine density: the fireflies of scenes with two lamps, such as the default
/// `spot-seafloor.toml` (figures in `docs/measurements.md`).
#[derive(Clone, Copy, Debug)]
pub(super) struct DiffuseSampling<'a> {
    /// The lobe a bounce is drawn from with probability [`GLOW_LOBE_PROBABILITY`].
    lobe: GlowLobe<'a>,
    /// Its index among `candidates`.
    chosen: usize,
    /// Every glow light's lobe at the vertex, for the marginal density.
    candidates: GlowCandidates<'a>,
}

/// The glow lobes of the delta lights (and the sun) as seen from one diffuse vertex.
#[derive(Clone, Copy, Debug)]
pub(super) struct GlowCandidates<'a> {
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
    pub(super) fn pdf(&self, ns: Vec3, wi: Vec3) -> f32 {
        let cosine = wi.dot(ns).max(0.0) / std::f32::consts::PI;
        self.marginal(cosine, wi, Self::component(self.lobe, cosine, wi))
    }

    /// A direction and its marginal pdf.
    #[inline]
    pub(super) fn sample(&self, ns: Vec3, sampler: &mut Sampler) -> (Vec3, f32) {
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

/// A direction sampled at a medium vertex ([`Integrator::sample_medium_direction`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct MediumDirection {
    /// The new direction of travel.
    pub dir_out: Vec3,
    /// The phase function's value.
    pub value: SampledSpectrum,
    /// The density of the mixture of phase function and glow lobes the direction was drawn from.
    pub pdf: f32,
    /// The phase function's own sampling density of the direction.
    pub phase_pdf: f32,
}

impl Integrator<'_> {
    /// The bounce distribution at a diffuse surface point `x`.
    #[inline]
    pub(super) fn diffuse_sampling(&self, x: Vec3, ctx: &mut PathContext) -> DiffuseSampling<'_> {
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
    /// glow lobe of a candidate chosen uniformly: each point or spot light, then the sun's
    /// refracted beam (a Henyey–Greenstein lobe of g = [`GLOW_LOBE_G`] toward the sun). These
    /// are the glows that a phase-sampled direction finds as rarely as a cosine-sampled one does
    /// at a surface: toward the sun, the next segment's NEE weighs a direction by the phase
    /// function's forward peak. The weight is the phase function over the mixture's marginal
    /// density ([`Self::medium_direction_mixture`], the candidates' lobes averaged), which NEE
    /// toward area lights uses as well.
    #[inline]
    pub(super) fn sample_medium_direction(
        &self,
        x: Vec3,
        dir_in: Vec3,
        ctx: &mut PathContext,
    ) -> Option<MediumDirection> {
        let phase = &self.scene.medium.phase;
        let n = self.medium_glow_candidates();
        let pick = (n > 0).then(|| uniform_index(ctx.sampler.next_f32(), n));
        let u = ctx.sampler.next_2d();
        let lobe_sample = pick.and_then(|pick| match self.medium_glow_axis(pick, x) {
            Some(axis) if ctx.sampler.next_f32() < MEDIUM_GLOW_PROBABILITY => {
                Some((pick, self.medium_glow_sample(pick, axis, u)))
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

    /// The number of glow candidates of medium vertices: the point and spot lights, and the sun.
    #[inline]
    fn medium_glow_candidates(&self) -> usize {
        self.medium_glow_lights.len() + usize::from(self.medium_sun_axis().is_some())
    }

    /// The unit direction toward the sun through the flat surface, when its glow is sampled.
    #[inline]
    fn medium_sun_axis(&self) -> Option<Vec3> {
        self.scene
            .sun_sky
            .as_ref()
            .filter(|_| self.glow_sun)
            .map(|ss| -ss.beam_dir)
    }

    /// The axis of medium glow candidate `k` at `x`: toward the point or spot light, or the sun.
    #[inline]
    fn medium_glow_axis(&self, k: usize, x: Vec3) -> Option<Vec3> {
        match self.medium_glow_lights.get(k) {
            Some(&light) => (self.scene.lights[light].position()? - x).try_normalize(),
            None => self.medium_sun_axis(),
        }
    }

    /// A direction from candidate `k`'s lobe about `axis`, and its pdf.
    #[inline]
    fn medium_glow_sample(&self, k: usize, axis: Vec3, u: Vec2) -> (Vec3, f32) {
        if k < self.medium_glow_lights.len() {
            return self.point_glow.sample(axis, u);
        }
        let wi = direction_around(axis, sample_henyey_greenstein_cos(GLOW_LOBE_G, u.x), u.y);
        (wi, henyey_greenstein(wi.dot(axis), GLOW_LOBE_G))
    }

    /// Σ over the medium glow candidates (but `skip`) of their lobes' pdfs of `wi` from `x`.
    #[inline]
    pub(super) fn medium_glow_pdf_sum(&self, x: Vec3, wi: Vec3, skip: Option<usize>) -> f32 {
        (0..self.medium_glow_candidates())
            .filter(|&k| Some(k) != skip)
            .filter_map(|k| Some((k, self.medium_glow_axis(k, x)?)))
            .map(|(k, axis)| match k < self.medium_glow_lights.len() {
                true => self.point_glow.pdf(axis, wi),
                false => henyey_greenstein(wi.dot(axis), GLOW_LOBE_G),
            })
            .sum()
    }

    /// The density of [`Self::sample_medium_direction`]'s directions given the phase function's
    /// pdf and the sum of the candidates' lobe pdfs: (1 − P) p + P · (the lobes' mean), the
    /// candidate being chosen uniformly. Also the phase-sampling density in the MIS of NEE toward
    /// area lights.
    #[inline]
    pub(super) fn medium_direction_mixture(&self, phase_pdf: f32, lobe_sum: f32) -> f32 {
        match self.medium_glow_candidates() {
            0 => phase_pdf,
            n => (1.0 - MEDIUM_GLOW_PROBABILITY) * phase_pdf + MEDIUM_GLOW_PROBABILITY * lobe_sum / n as f32,
        }
    }
}

/// The cells of [`PointGlowLobe`] that end within this angle of the light (rad) get no samples.
/// A ray that passes a lamp R away at angle ψ misses it by R ψ, which f32 geometry does not resolve
/// below about 10⁻⁵ R; such a ray runs into the 1/r² singularity at the lamp with no equiangular
/// sample to share it (Fournier–Forand puts about 6 % of a lamp's glow there; drawn from the lobe,
/// these directions give a render's largest contributions, see `docs/measurements.md`). They are
/// left to the cosine or phase strategy of the mixture.
pub const GLOW_MIN_ANGLE: f64 = 1e-5;

/// Directions around the direction toward a point light with a solid-angle density ∝ Q(ψ)/sin ψ,
/// Q(ψ) = ∫_ψ^π p(θ) dθ: the shape of the light's forward-scattered glow seen from a point (module
/// doc), zero within [`GLOW_MIN_ANGLE`] of the axis. Piecewise constant in ψ on the cells of
/// [`ScatterAngleDensity`].
#[derive(Clone, Debug)]
pub struct PointGlowLobe {
    /// The density in ψ: the mean of Q over each cell divided by ∫₀^π Q dψ, and its running
    /// integral from 0 to 1.
    psi: ScatterAngleDensity,
}

impl PointGlowLobe {
    /// The lobe of the phase function whose angular density is `density`.
    pub fn new(density: &ScatterAngleDensity) -> Self {
        let total = density.cdf[CELLS];
        // Q at the cell edges, and its exact cell means (Q is linear within a cell).
        let q_edge = |k: usize| total - density.cdf[k];
        let mut g = Vec::with_capacity(CELLS);
        let mut cdf = Vec::with_capacity(CELLS + 1);
        cdf.push(0.0);
        for k in 0..CELLS {
            let mean = if edge(k + 1) <= GLOW_MIN_ANGLE {
                0.0
            } else {
                0.5 * (q_edge(k) + q_edge(k + 1))
            };
            g.push(mean);
            cdf.push(cdf[k] + mean * (edge(k + 1) - edge(k)));
        }
        let z = cdf[CELLS];
        Self {
            psi: ScatterAngleDensity::from_cells(
                g.iter().map(|&v| (v / z) as f32).collect(),
                cdf.iter().map(|&v| v / z).collect(),
            ),
        }
    }

    /// A direction about the unit `axis` from u ∈ [0, 1)², and its pdf (from the sampled angle,
    /// which is more precise than [`Self::pdf`] of the direction within 10⁻⁶ rad of the axis).
    #[inline]
    pub fn sample(&self, axis: Vec3, u: Vec2) -> (Vec3, f32) {
        let (k, psi) = self.psi.invert_in_cell(f64::from(u.x));
        let (sin, cos) = psi.sin_cos();
        let wi = direction_around_polar(
            axis,
            PolarSample {
                cos: cos as f32,
                sin: sin as f32,
            },
            u.y,
        );
        (wi, self.cell_pdf(k, sin as f32))
    }

    /// The solid-angle pdf of `wi` (unit) about the unit `axis`.
    #[inline]
    pub fn pdf(&self, axis: Vec3, wi: Vec3) -> f32 {
        // sin ψ = |axis × wi| and ψ = atan2(sin, cos): precise both near 0 and near π.
        // The density only needs the cell of ψ ([`angle_cell`], the same as `pdf_at`'s).
        let sin = axis.cross(wi).length();
        self.cell_pdf(angle_cell(sin, axis.dot(wi)), sin)
    }

    /// The solid-angle pdf of a direction in angle cell `k`, given sin ψ: q_k / (2π sin ψ).
    #[inline]
    fn cell_pdf(&self, k: usize, sin_psi: f32) -> f32 {
        self.psi.q[k] / (2.0 * PI * sin_psi.max(1e-12))
    }

    /// The lobe's density in ψ, for the tests of its table.
    #[cfg(test)]
    pub(crate) fn angle_density(&self) -> &ScatterAngleDensity {
        &self.psi
    }

    /// The solid-angle pdf at angle `psi` from the axis, given sin ψ.
    #[inline]
    pub fn pdf_at(&self, psi: f32, sin_psi: f32) -> f32 {
        self.cell_pdf(cell(psi), sin_psi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase::{FournierForand, PhaseFunction, ScatterAngle};
    use crate::spectrum::Spectrum;
    use crate::testing::assert_chi_square;

    /// The bounce distribution of a diffuse vertex beside two lamps and a directional light samples
    /// every lamp's glow with a bounded weight, and its density is the density of its samples.
    ///
    /// Each candidate's lobe is a normalised glow shape, and the marginal density is at least
    /// (q/n) times each lobe, so lobeₖ(ω)/p(ω) ≤ n/q for every sample and every k: the glow of a
    /// lamp the vertex did not choose is not weighted by the cosine density alone. (With the
    /// chosen light's lobe alone as the density, a cosine-sampled ray next to the other lamp would
    /// have a weight ∝ 1/ψ, far beyond the bound.) And since ∫ lobeₖ = 1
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

    /// The glow lobe's samples follow its pdf: chi-square over 64 bins regular in √(ψ/π) (which
    /// resolves the peak) × 4 in azimuth, 256 000 samples, the expected counts by the midpoint
    /// rule of the pdf in f64 angles on 1000 sub-cells a bin; and the pdf integrates to 1 over
    /// the sphere; [`crate::testing::assert_chi_square`] (p > 10⁻³). The shared
    /// `chi_square_sphere` bins uniformly in cos ψ, which puts the lobe's peak in one bin.
    #[test]
    fn the_glow_lobe_samples_its_pdf() {
        let ff = FournierForand::from_backscatter_fraction(0.0183).unwrap();
        for phase in [
            PhaseFunction::FournierForand(ff),
            PhaseFunction::HenyeyGreenstein { g: 0.8 },
            PhaseFunction::Isotropic,
        ] {
            let lobe = PointGlowLobe::new(&ScatterAngleDensity::new(&phase));
            let axis = Vec3::new(0.3, -0.5, 0.81).normalize();
            let frame = crate::sampling::Frame::from_normal(axis);
            let (nb, na) = (64usize, 4usize);
            let n = 256_000;
            let mut counts = vec![0usize; nb * na];
            let mut rng = crate::rng::Sampler::new(3, 0, 0);
            for _ in 0..n {
                let (w, pdf) = lobe.sample(axis, rng.next_2d());
                assert!((w.length() - 1.0).abs() < 1e-4);
                let by_direction = lobe.pdf(axis, w);
                let psi = ScatterAngle::between(axis, w).theta();
                if psi > 1e-4 {
                    // Equal up to rounding, which may move ψ across a cell edge: the direction's
                    // pdf lies within 2 % of the range of the neighbouring cells' values.
                    let k = cell(psi);
                    let near = &lobe.psi.q[k.saturating_sub(1)..(k + 2).min(CELLS)];
                    let (lo, hi) = near.iter().fold((f32::MAX, 0f32), |(a, b), &v| (a.min(v), b.max(v)));
                    let (lo, hi) = (lo / lobe.psi.q[k], hi / lobe.psi.q[k]);
                    let r = by_direction / pdf;
                    assert!(r >= 0.98 * lo && r <= 1.02 * hi, "ψ = {psi}: {pdf} vs {by_direction}");
                }
                let psi = ScatterAngle::between(axis, w).theta();
                let b = (((psi / PI).sqrt() * nb as f32) as usize).min(nb - 1);
                let l = frame.to_local(w);
                let phi = l.y.atan2(l.x) + PI;
                let a = ((phi / (2.0 * PI) * na as f32) as usize).min(na - 1);
                counts[b * na + a] += 1;
            }
            // ∫ pdf sin ψ dψ dφ per ψ bin, with the pdf at exact angles (ScatterAngle from f64).
            let pdf_at = |psi: f64| lobe.pdf_at(psi as f32, psi.sin() as f32) as f64;
            let sub = 1000;
            let mut total = 0.0;
            let mut expected = vec![0f64; nb];
            for (b, e) in expected.iter_mut().enumerate() {
                for i in 0..sub {
                    let s = (b * sub + i) as f64 / (nb * sub) as f64;
                    let s1 = (b * sub + i + 1) as f64 / (nb * sub) as f64;
                    let (p0, p1) = (std::f64::consts::PI * s * s, std::f64::consts::PI * s1 * s1);
                    // cos p0 − cos p1, without cancellation at tiny angles.
                    let band = 2.0 * (0.5 * (p0 + p1)).sin() * (0.5 * (p1 - p0)).sin();
                    *e += pdf_at(0.5 * (p0 + p1)) * 2.0 * std::f64::consts::PI * band;
                }
                total += *e;
            }
            assert!(
                (total - 1.0).abs() < 1e-3,
                "{}: ∫ pdf dω = {total}",
                phase.mean_cosine()
            );
            let observed: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
            let expected: Vec<f64> = (0..nb * na)
                .map(|k| expected[k / na] / total / na as f64 * n as f64)
                .collect();
            assert_chi_square(&observed, &expected);
            // The pdf of a direction agrees with that of its angle down to 10⁻⁴ rad.
            for psi in [1e-4f32, 1e-3, 0.1, 1.0, 3.0] {
                let w = frame.to_world(Vec3::new(psi.sin(), 0.0, psi.cos()));
                let (a, b) = (lobe.pdf(axis, w) as f64, pdf_at(psi as f64));
                assert!(
                    (a - b).abs() < 0.02 * b,
                    "{}: ψ = {psi}: {a} vs {b}",
                    phase.mean_cosine()
                );
            }
        }
    }
}
