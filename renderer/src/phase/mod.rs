//! Phase functions: the angular distribution of scattered light in a medium.
//!
//! Convention: the scattering angle θ is the angle between the direction light travels before
//! (`dir_in`) and after (`dir_out`) the event, so cos θ = 1 is straight on (forward scattering).
//! Every phase function is normalised, ∫ p dω = 1 over the sphere.
//!
//! The value is a [`SampledSpectrum`] so that chromatic phase functions (the [`mixture`] of
//! molecular and particle scattering weighted per wavelength) fit the same interface; the
//! sampling pdf is the one of the hero wavelength's distribution (`wl.lambda.x`).
//!
//! Variants: isotropic; Henyey–Greenstein (here); [`two_term_hg`]; [`fournier_forand`];
//! [`tabulated`] (Petzold 1972 measured VSFs); [`pure_water`] (Morel 1974); [`mixture`].
//! Ocean phase functions peak sharply forward, so angles are computed from the two directions
//! as sin²(θ/2) = |ω_out − ω_in|²/4 ([`ScatterAngle`]), exact where 1 − cos θ underflows in f32.

pub mod fournier_forand;
pub mod mixture;
pub mod pure_water;
pub mod tabulated;
pub mod two_term_hg;

use glam::{Vec2, Vec3, Vec4};
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

use crate::sampling::{Frame, uniform_sphere};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

pub use fournier_forand::FournierForand;
pub use mixture::WaterMixture;
pub use tabulated::TabulatedPhase;
pub use two_term_hg::TwoTermHenyeyGreenstein;

/// A phase function. A closed list: the integrator matches on it per event (no dynamic dispatch).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PhaseFunction {
    /// Isotropic scattering, p = 1/(4π).
    Isotropic,
    /// Henyey & Greenstein 1941 (Astrophys. J. 93, 70):
    /// p(cos θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2}); mean cosine g.
    HenyeyGreenstein {
        /// Asymmetry parameter (mean cosine), in (−1, 1).
        g: f32,
    },
    /// Two-term Henyey–Greenstein, α HG(g₁) + (1 − α) HG(g₂) ([`two_term_hg`]).
    TwoTermHenyeyGreenstein(TwoTermHenyeyGreenstein),
    /// Fournier & Forand's particle phase function, set by its backscatter fraction ([`fournier_forand`]).
    FournierForand(FournierForand),
    /// A measured volume scattering function (Petzold 1972) normalised and tabulated ([`tabulated`]).
    Petzold(TabulatedPhase),
    /// Pure (sea) water, p = 0.06225 (1 + 0.835 cos²θ) (Morel 1974; [`pure_water`]).
    PureWater,
    /// Molecular + particle scattering weighted per wavelength by b_w/b and b_p/b ([`mixture`]).
    WaterMixture(WaterMixture),
}

/// A particle phase function: the wavelength-independent, single-lobe families used as the particle
/// component of a [`WaterMixture`] (a separate enum so the mixture is not recursive).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ParticlePhase {
    /// Henyey–Greenstein with mean cosine `g`.
    HenyeyGreenstein {
        /// Asymmetry parameter, in (−1, 1).
        g: f32,
    },
    /// Two-term Henyey–Greenstein.
    TwoTermHenyeyGreenstein(TwoTermHenyeyGreenstein),
    /// Fournier–Forand.
    FournierForand(FournierForand),
    /// Petzold's measured VSF.
    Petzold(TabulatedPhase),
}

/// The scattering angle between two unit directions, as cos θ and sin²(θ/2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatterAngle {
    /// cos θ.
    pub cos: f32,
    /// sin²(θ/2) = (1 − cos θ)/2, computed as |ω_out − ω_in|²/4 so that it keeps its precision
    /// at the tiny angles of the forward peak.
    pub sin2_half: f32,
}

impl ScatterAngle {
    /// The angle between `dir_in` and `dir_out` (both unit).
    #[inline]
    pub fn between(dir_in: Vec3, dir_out: Vec3) -> Self {
        let d = dir_out - dir_in;
        Self {
            cos: dir_in.dot(dir_out).clamp(-1.0, 1.0),
            sin2_half: (0.25 * d.length_squared()).clamp(0.0, 1.0),
        }
    }

    /// The angle with cos θ = `cos` (for quadrature in cos θ).
    #[inline]
    pub fn from_cos(cos: f32) -> Self {
        Self {
            cos,
            sin2_half: (0.5 * (1.0 - cos)).clamp(0.0, 1.0),
        }
    }

    /// The angle θ in radians.
    #[inline]
    pub fn theta(&self) -> f32 {
        (2.0 * self.sin2_half.sqrt().min(1.0).asin()).min(PI)
    }
}

/// A sampled polar angle: cos θ and sin θ (given separately so tiny angles keep their precision).
#[derive(Clone, Copy, Debug)]
pub struct PolarSample {
    /// cos θ.
    pub cos: f32,
    /// sin θ ≥ 0.
    pub sin: f32,
}

impl PolarSample {
    /// From sin²(θ/2): cos θ = 1 − 2s, sin θ = 2 √(s (1 − s)).
    #[inline]
    pub fn from_sin2_half(s: f64) -> Self {
        let s = s.clamp(0.0, 1.0);
        Self {
            cos: (1.0 - 2.0 * s) as f32,
            sin: (2.0 * (s * (1.0 - s)).sqrt()) as f32,
        }
    }

    /// From cos θ.
    #[inline]
    pub fn from_cos(cos: f32) -> Self {
        let cos = cos.clamp(-1.0, 1.0);
        Self {
            cos,
            sin: (1.0 - cos * cos).max(0.0).sqrt(),
        }
    }
}

/// A sampled scattering direction.
#[derive(Clone, Copy, Debug)]
pub struct PhaseSample {
    /// The new direction of travel (unit).
    pub dir_out: Vec3,
    /// The phase function's value at the path's wavelengths.
    pub value: SampledSpectrum,
    /// The pdf per steradian of having sampled `dir_out`.
    pub pdf: f32,
}

/// HG at cos θ.
#[inline]
pub fn henyey_greenstein(cos_theta: f32, g: f32) -> f32 {
    let denom = 1.0 + g * g - 2.0 * g * cos_theta;
    (1.0 - g * g) / (4.0 * PI * denom * denom.max(1e-12).sqrt())
}

/// Samples cos θ of HG by inverting its CDF.
#[inline]
pub fn sample_henyey_greenstein_cos(g: f32, u: f32) -> f32 {
    if g.abs() < 1e-3 {
        return 1.0 - 2.0 * u;
    }
    let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
}

/// The direction making angle acos(`cos_theta`) with `axis` at azimuth 2π`u_phi`.
#[inline]
pub fn direction_around(axis: Vec3, cos_theta: f32, u_phi: f32) -> Vec3 {
    let sin = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u_phi;
    Frame::from_normal(axis).to_world(Vec3::new(sin * phi.cos(), sin * phi.sin(), cos_theta))
}

/// The direction making polar angle θ (given as cos, sin) with `axis` at azimuth 2π`u_phi`.
#[inline]
pub fn direction_around_polar(axis: Vec3, polar: PolarSample, u_phi: f32) -> Vec3 {
    let phi = 2.0 * PI * u_phi;
    Frame::from_normal(axis).to_world(Vec3::new(polar.sin * phi.cos(), polar.sin * phi.sin(), polar.cos))
}

impl ParticlePhase {
    /// The value per steradian at the angle `a`.
    #[inline]
    pub fn eval_angle(&self, a: ScatterAngle) -> f32 {
        match self {
            ParticlePhase::HenyeyGreenstein { g } => henyey_greenstein(a.cos, *g),
            ParticlePhase::TwoTermHenyeyGreenstein(p) => p.eval(a.cos),
            ParticlePhase::FournierForand(p) => p.eval(a.sin2_half),
            ParticlePhase::Petzold(p) => p.eval(a),
        }
    }

    /// Samples the polar angle from one uniform number `u` (a two-lobe choice rescales it).
    #[inline]
    pub fn sample_polar(&self, u: f32) -> PolarSample {
        match self {
            ParticlePhase::HenyeyGreenstein { g } => PolarSample::from_cos(sample_henyey_greenstein_cos(*g, u)),
            ParticlePhase::TwoTermHenyeyGreenstein(p) => PolarSample::from_cos(p.sample_cos(u)),
            ParticlePhase::FournierForand(p) => p.sample_polar(u),
            ParticlePhase::Petzold(p) => p.sample_polar(u),
        }
    }

    /// The mean cosine ⟨cos θ⟩.
    pub fn mean_cosine(&self) -> f32 {
        match self {
            ParticlePhase::HenyeyGreenstein { g } => *g,
            ParticlePhase::TwoTermHenyeyGreenstein(p) => p.mean_cosine(),
            ParticlePhase::FournierForand(p) => p.mean_cosine(),
            ParticlePhase::Petzold(p) => p.mean_cosine(),
        }
    }

    /// The backscatter fraction ∫ over the back hemisphere of p dω.
    pub fn backscatter_fraction(&self) -> f32 {
        match self {
            ParticlePhase::FournierForand(p) => p.backscatter_fraction(),
            ParticlePhase::Petzold(p) => p.backscatter_fraction(),
            _ => quadrature_backscatter(|a| self.eval_angle(a)) as f32,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), PhaseError> {
        match self {
            ParticlePhase::HenyeyGreenstein { g } => validate_hg(*g),
            ParticlePhase::TwoTermHenyeyGreenstein(p) => p.validate(),
            ParticlePhase::FournierForand(_) | ParticlePhase::Petzold(_) => Ok(()),
        }
    }

    /// The same function as a [`PhaseFunction`].
    pub fn to_phase_function(&self) -> PhaseFunction {
        match self {
            ParticlePhase::HenyeyGreenstein { g } => PhaseFunction::HenyeyGreenstein { g: *g },
            ParticlePhase::TwoTermHenyeyGreenstein(p) => PhaseFunction::TwoTermHenyeyGreenstein(p.clone()),
            ParticlePhase::FournierForand(p) => PhaseFunction::FournierForand(p.clone()),
            ParticlePhase::Petzold(p) => PhaseFunction::Petzold(p.clone()),
        }
    }
}

fn validate_hg(g: f32) -> Result<(), PhaseError> {
    if hg_g_range().contains(g as f64) {
        Ok(())
    } else {
        Err(PhaseError::HenyeyGreenstein { key: "g", g })
    }
}

/// Where a Henyey–Greenstein g may lie: [−[`crate::check::MAX_HG_G`], [`crate::check::MAX_HG_G`]].
pub fn hg_g_range() -> crate::check::Interval {
    crate::check::Interval::closed(-crate::check::MAX_HG_G, crate::check::MAX_HG_G)
}

/// What is wrong with a phase function's parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PhaseError {
    /// A Henyey–Greenstein asymmetry out of range.
    #[error(
        "Henyey-Greenstein {key} = {g} must lie in [-{max}, {max}]",
        max = crate::check::MAX_HG_G
    )]
    HenyeyGreenstein {
        /// `g`, `g_forward` or `g_backward`.
        key: &'static str,
        /// The value.
        g: f32,
    },
    /// A two-term weight out of [0, 1].
    #[error("two-term HG weight = {0} must lie in [0, 1]")]
    Weight(f32),
    /// No Junge slope gives this Fournier–Forand backscatter fraction.
    #[error("Fournier-Forand backscatter_fraction = {b} must lie in ({lo:.5}, {hi:.4}) (Junge slope 3..5, n = 1.10)")]
    BackscatterFraction {
        /// The value asked for.
        b: f64,
        /// The smallest fraction reachable.
        lo: f64,
        /// The largest fraction reachable.
        hi: f64,
    },
    /// An unknown Petzold station.
    #[error("unknown Petzold station '{station}' (one of {known})")]
    UnknownStation {
        /// The name given.
        station: String,
        /// The stations known, comma-separated.
        known: String,
    },
    /// The embedded Petzold table lacks a station's column.
    #[error("Petzold table lacks column {0}")]
    MissingColumn(String),
    /// A molecular fraction out of [0, 1].
    #[error("the molecular fraction b_w/b must lie in [0, 1]")]
    MolecularFraction,
    /// The molecular fraction's table is malformed.
    #[error(transparent)]
    Spectrum(#[from] crate::spectrum::SpectrumError),
}

/// ∫_{θ>π/2} p dω by a midpoint rule in cos θ (200 000 cells).
pub fn quadrature_backscatter(p: impl Fn(ScatterAngle) -> f32) -> f64 {
    let n = 200_000;
    let h = 1.0 / n as f64;
    (0..n)
        .map(|i| p(ScatterAngle::from_cos((-1.0 + (i as f64 + 0.5) * h) as f32)) as f64)
        .sum::<f64>()
        * 2.0
        * std::f64::consts::PI
        * h
}

impl PhaseFunction {
    /// The value at the four wavelengths `wl` for light travelling `dir_in` scattered into `dir_out`.
    #[inline]
    pub fn eval(&self, wl: &SampledWavelengths, dir_in: Vec3, dir_out: Vec3) -> SampledSpectrum {
        let a = ScatterAngle::between(dir_in, dir_out);
        match self {
            PhaseFunction::WaterMixture(m) => m.eval(wl, a),
            _ => Vec4::splat(self.eval_achromatic(a)),
        }
    }

    /// The value of a wavelength-independent phase function at angle `a` (for the mixture: the
    /// value at 550 nm).
    #[inline]
    pub fn eval_achromatic(&self, a: ScatterAngle) -> f32 {
        match self {
            PhaseFunction::Isotropic => 1.0 / (4.0 * PI),
            PhaseFunction::HenyeyGreenstein { g } => henyey_greenstein(a.cos, *g),
            PhaseFunction::TwoTermHenyeyGreenstein(p) => p.eval(a.cos),
            PhaseFunction::FournierForand(p) => p.eval(a.sin2_half),
            PhaseFunction::Petzold(p) => p.eval(a),
            PhaseFunction::PureWater => pure_water::eval(a.cos),
            PhaseFunction::WaterMixture(m) => m.eval_at(550.0, a),
        }
    }

    /// The pdf per steradian with which [`PhaseFunction::sample`] picks `dir_out` (the hero
    /// wavelength's density for the mixture).
    #[inline]
    pub fn pdf(&self, wl: &SampledWavelengths, dir_in: Vec3, dir_out: Vec3) -> f32 {
        let a = ScatterAngle::between(dir_in, dir_out);
        match self {
            PhaseFunction::WaterMixture(m) => m.eval_at(wl.lambda.x, a),
            _ => self.eval_achromatic(a),
        }
    }

    /// Samples a new direction of travel.
    #[inline]
    pub fn sample(&self, wl: &SampledWavelengths, dir_in: Vec3, u: Vec2) -> PhaseSample {
        let polar = match self {
            PhaseFunction::Isotropic => {
                let dir_out = uniform_sphere(u);
                return PhaseSample {
                    dir_out,
                    value: Vec4::splat(1.0 / (4.0 * PI)),
                    pdf: 1.0 / (4.0 * PI),
                };
            }
            PhaseFunction::HenyeyGreenstein { g } => PolarSample::from_cos(sample_henyey_greenstein_cos(*g, u.x)),
            PhaseFunction::TwoTermHenyeyGreenstein(p) => PolarSample::from_cos(p.sample_cos(u.x)),
            PhaseFunction::FournierForand(p) => p.sample_polar(u.x),
            PhaseFunction::Petzold(p) => p.sample_polar(u.x),
            PhaseFunction::PureWater => PolarSample::from_cos(pure_water::sample_cos(u.x)),
            PhaseFunction::WaterMixture(m) => m.sample_polar(wl.lambda.x, u.x),
        };
        let dir_out = direction_around_polar(dir_in, polar, u.y);
        let (value, pdf) = self.eval_and_pdf(wl, dir_in, dir_out);
        PhaseSample { dir_out, value, pdf }
    }

    /// [`PhaseFunction::eval`] and [`PhaseFunction::pdf`] together, the angle and (for a
    /// wavelength-independent function) the value computed once.
    #[inline]
    pub fn eval_and_pdf(&self, wl: &SampledWavelengths, dir_in: Vec3, dir_out: Vec3) -> (SampledSpectrum, f32) {
        let a = ScatterAngle::between(dir_in, dir_out);
        match self {
            PhaseFunction::WaterMixture(m) => (m.eval(wl, a), m.eval_at(wl.lambda.x, a)),
            _ => {
                let p = self.eval_achromatic(a);
                (Vec4::splat(p), p)
            }
        }
    }

    /// The mean cosine ⟨cos θ⟩ (for the mixture: at 550 nm).
    pub fn mean_cosine(&self) -> f32 {
        match self {
            PhaseFunction::Isotropic | PhaseFunction::PureWater => 0.0,
            PhaseFunction::HenyeyGreenstein { g } => *g,
            PhaseFunction::TwoTermHenyeyGreenstein(p) => p.mean_cosine(),
            PhaseFunction::FournierForand(p) => p.mean_cosine(),
            PhaseFunction::Petzold(p) => p.mean_cosine(),
            PhaseFunction::WaterMixture(m) => m.mean_cosine_at(550.0),
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), PhaseError> {
        match self {
            PhaseFunction::Isotropic | PhaseFunction::PureWater => Ok(()),
            PhaseFunction::HenyeyGreenstein { g } => validate_hg(*g),
            PhaseFunction::TwoTermHenyeyGreenstein(p) => p.validate(),
            PhaseFunction::FournierForand(_) | PhaseFunction::Petzold(_) => Ok(()),
            PhaseFunction::WaterMixture(m) => m.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::chi_square_sphere;

    fn integrate(f: impl Fn(f32) -> f32) -> (f64, f64) {
        // Midpoint rule in cos θ with 200 000 cells (error ~1e-9 for smooth p).
        let n = 200_000;
        let (mut norm, mut mean) = (0.0f64, 0.0f64);
        for i in 0..n {
            let c = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            let p = f(c as f32) as f64 * 2.0 * std::f64::consts::PI * (2.0 / n as f64);
            norm += p;
            mean += p * c;
        }
        (norm, mean)
    }

    /// ∫ p dω, ⟨cos θ⟩ and ∫_{θ>π/2} p dω by the midpoint rule in ln θ from 1e-12 rad to π
    /// (2 000 000 cells), for the sharply forward-peaked ocean functions. The forward 1e-12 rad
    /// carries < 1e-6 of the total for every function here (p grows at most like θ^{-1.6}).
    fn integrate_log_theta(p: impl Fn(ScatterAngle) -> f32) -> (f64, f64, f64) {
        let n = 2_000_000;
        let (t0, t1) = (1e-12f64.ln(), std::f64::consts::PI.ln());
        let h = (t1 - t0) / n as f64;
        let (mut norm, mut mean, mut back) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let theta = (t0 + (i as f64 + 0.5) * h).exp();
            let s = (0.5 * theta).sin();
            let a = ScatterAngle {
                cos: theta.cos() as f32,
                sin2_half: (s * s) as f32,
            };
            let w = p(a) as f64 * 2.0 * std::f64::consts::PI * theta.sin() * theta * h;
            norm += w;
            mean += w * theta.cos();
            if theta > 0.5 * std::f64::consts::PI {
                back += w;
            }
        }
        (norm, mean / norm, back / norm)
    }

    fn dir_in() -> Vec3 {
        Vec3::new(0.3, -0.5, 0.8).normalize()
    }

    fn wl() -> SampledWavelengths {
        SampledWavelengths::fixed([450.0, 535.0, 620.0, 705.0])
    }

    /// Chi-square of the sampled directions against the pdf for sharply forward-peaked functions,
    /// which the uniform (cos θ, φ) grid of [`chi_square_sphere`] cannot integrate: cells in
    /// (θ, φ) about `dir_in`, θ log-spaced from 1e-3 rad to 0.3 rad (24 cells) then 20 linear
    /// cells to π, 8 cells in φ; expected counts by a 64-point midpoint rule in θ of
    /// pdf · 2π sin θ at each φ cell's centre. The innermost cap θ < 1e-3 rad (below which f32
    /// directions no longer resolve the angle) gets the remainder. 400 000 samples, fixed seed,
    /// p-value threshold 1e-3 (testing::assert_chi_square).
    fn chi_square_peaked(p: &PhaseFunction, seed: u64) {
        use std::f64::consts::PI as PI64;
        let (d, w) = (dir_in(), wl());
        let frame = Frame::from_normal(d);
        let mut edges = vec![0.0f64];
        for k in 0..=24 {
            edges.push(1e-3 * (300.0f64).powf(k as f64 / 24.0));
        }
        for k in 1..=20 {
            edges.push(0.3 + (PI64 - 0.3) * k as f64 / 20.0);
        }
        let (nt, np) = (edges.len() - 1, 8usize);
        let n = 400_000;
        let mut observed = vec![0.0f64; nt * np];
        let mut s = crate::rng::Sampler::new(seed, 2, 0);
        for _ in 0..n {
            let o = frame.to_local(p.sample(&w, d, s.next_2d()).dir_out);
            let theta = ScatterAngle::between(Vec3::Z, o.normalize()).theta() as f64;
            let phi = (o.y as f64).atan2(o.x as f64).rem_euclid(2.0 * PI64);
            let i = (edges.partition_point(|&e| e <= theta).max(1) - 1).min(nt - 1);
            let j = ((phi / (2.0 * PI64) * np as f64) as usize).min(np - 1);
            observed[i * np + j] += 1.0;
        }
        let mut expected = vec![0.0f64; nt * np];
        for i in 1..nt {
            for j in 0..np {
                let phi = 2.0 * PI64 * (j as f64 + 0.5) / np as f64;
                let m = 64;
                let mut acc = 0.0;
                for k in 0..m {
                    let t = edges[i] + (edges[i + 1] - edges[i]) * (k as f64 + 0.5) / m as f64;
                    let local = Vec3::new(
                        (t.sin() * phi.cos()) as f32,
                        (t.sin() * phi.sin()) as f32,
                        t.cos() as f32,
                    );
                    acc += p.pdf(&w, d, frame.to_world(local)) as f64 * t.sin() * (edges[i + 1] - edges[i]) / m as f64;
                }
                expected[i * np + j] = acc * 2.0 * PI64 / np as f64 * n as f64;
            }
        }
        let rest: f64 = expected.iter().sum();
        for e in expected.iter_mut().take(np) {
            *e = (n as f64 - rest) / np as f64;
        }
        crate::testing::assert_chi_square(&observed, &expected);
    }

    fn check_sampling(p: &PhaseFunction, seed: u64) {
        let (d, w) = (dir_in(), wl());
        let peaked = matches!(
            p,
            PhaseFunction::FournierForand(_) | PhaseFunction::Petzold(_) | PhaseFunction::WaterMixture(_)
        );
        if peaked {
            chi_square_peaked(p, seed);
        } else {
            chi_square_sphere(|u| p.sample(&w, d, u).dir_out, |o| p.pdf(&w, d, o), seed);
        }
        // The returned value and pdf are those of eval / pdf at the sampled direction.
        let s = p.sample(&w, d, Vec2::new(0.37, 0.81));
        assert_eq!(s.pdf, p.pdf(&w, d, s.dir_out));
        assert_eq!(s.value, p.eval(&w, d, s.dir_out));
    }

    #[test]
    fn henyey_greenstein_is_normalised_with_mean_cosine_g() {
        for g in [-0.5f32, 0.0, 0.3, 0.8, 0.95] {
            let (norm, mean) = integrate(|c| henyey_greenstein(c, g));
            assert!((norm - 1.0).abs() < 1e-4, "g={g}: {norm}");
            assert!((mean - g as f64).abs() < 1e-3, "g={g}: {mean}");
        }
    }

    #[test]
    fn henyey_greenstein_sampling_matches_its_pdf() {
        for (i, g) in [-0.4f32, 0.0, 0.7].into_iter().enumerate() {
            check_sampling(&PhaseFunction::HenyeyGreenstein { g }, 20 + i as u64);
        }
    }

    #[test]
    fn two_term_hg_is_normalised_with_its_mean_cosine_and_sampled_exactly() {
        // Haltrin 2002's two-term HG fit to Petzold's average particle: α = 0.9832, g₁ = 0.9245, g₂ = −0.2 ...
        // here a generic two-lobe case: mean cosine α g₁ + (1 − α) g₂ = 0.9·0.8 + 0.1·(−0.5) = 0.67.
        let t = TwoTermHenyeyGreenstein {
            weight: 0.9,
            g_forward: 0.8,
            g_backward: -0.5,
        };
        let (norm, mean) = integrate(|c| t.eval(c));
        assert!((norm - 1.0).abs() < 1e-4, "{norm}");
        assert!((mean - 0.67).abs() < 1e-3, "{mean}");
        assert!((t.mean_cosine() - 0.67).abs() < 1e-6);
        check_sampling(&PhaseFunction::TwoTermHenyeyGreenstein(t), 31);
    }

    #[test]
    fn pure_water_matches_morel_and_is_sampled_exactly() {
        // Mobley 1994 Eq. 3.29: p = 0.06225 (1 + 0.835 cos²θ).
        for c in [-1.0f32, -0.3, 0.0, 0.5, 1.0] {
            let published = 0.06225 * (1.0 + 0.835 * c * c);
            assert!((pure_water::eval(c) / published - 1.0).abs() < 1e-4, "{c}");
        }
        let (norm, mean) = integrate(pure_water::eval);
        assert!((norm - 1.0).abs() < 1e-4 && mean.abs() < 1e-6, "{norm} {mean}");
        // The Cardano inverse is the inverse of the CDF (analytic).
        for u in [0.0f32, 0.1, 0.5, 0.77, 1.0] {
            let m = pure_water::sample_cos(u) as f64;
            let f = (m + 1.0 + pure_water::DELTA * (m * m * m + 1.0) / 3.0) / (2.0 * (1.0 + pure_water::DELTA / 3.0));
            assert!((f - u as f64).abs() < 1e-6, "{u}: {f}");
        }
        check_sampling(&PhaseFunction::PureWater, 41);
    }

    fn ff(b: f64) -> FournierForand {
        FournierForand::from_backscatter_fraction(b).unwrap()
    }

    #[test]
    fn fournier_forand_reproduces_mobley_2002() {
        // Mobley, Sundman & Boss 2002: n = 1.10, μ = 3.5835 gives B = 0.0183 (Petzold's average particle).
        let f = ff(0.0183);
        assert!((f.junge_slope() - 3.5835).abs() < 2e-3, "{}", f.junge_slope());
        for b in [0.01, 0.0183, 0.05] {
            let f = ff(b);
            let (norm, mean, back) = integrate_log_theta(|a| f.eval(a.sin2_half));
            // Below θ = 1e-12 rad the quadrature stops; that cap's mass (0.3 % at B = 0.01, where p
            // grows like θ^-1.8) is taken from the closed-form CDF at sin²(θ/2) = 2.5e-25.
            let norm = norm + f.cdf(2.5e-25);
            assert!((norm - 1.0).abs() < 1e-4, "B={b}: {norm}");
            // The backscatter fraction by quadrature of the closed form equals its parameter.
            assert!((back - b).abs() < 1e-4 * b.max(0.01) * 10.0, "B={b}: {back}");
            // The CDF-based mean cosine equals the quadrature of p.
            assert!(
                (f.mean_cosine() as f64 - mean).abs() < 5e-4,
                "B={b}: {} vs {mean}",
                f.mean_cosine()
            );
            // The CDF is the integral of p: F(π/2) = 1 − B.
            assert!((f.cdf(0.5) - (1.0 - b)).abs() < 1e-9);
        }
        // With B = 0.0183 the mean cosine is that of Petzold's average particle function, ≈ 0.92
        // (Mobley 1994 Table 3.10 gives 0.924 for it).
        assert!(
            (ff(0.0183).mean_cosine() - 0.924).abs() < 0.01,
            "{}",
            ff(0.0183).mean_cosine()
        );
        assert!(FournierForand::from_backscatter_fraction(0.9).is_err());
        assert!(FournierForand::from_backscatter_fraction(-0.1).is_err());
    }

    #[test]
    fn fournier_forand_sampling_matches_its_pdf() {
        for (i, b) in [0.0183, 0.08].into_iter().enumerate() {
            check_sampling(&PhaseFunction::FournierForand(ff(b)), 150 + i as u64);
        }
    }

    #[test]
    fn petzold_tables_reproduce_the_report() {
        for &(name, b, _, bs) in &tabulated::PETZOLD_STATIONS {
            let t = TabulatedPhase::petzold(name).unwrap();
            // The table's own ∫β dω equals the report's b (< 0.5 %, data README).
            assert!((t.table_scattering_coefficient() / b - 1.0).abs() < 0.012, "{name}");
            let (norm, mean, back) = integrate_log_theta(|a| t.eval(a));
            assert!((norm - 1.0).abs() < 1e-4, "{name}: {norm}");
            assert!((mean - t.mean_cosine() as f64).abs() < 1e-4, "{name}: {mean}");
            // Backscatter fraction vs the report's B/S (2 figures).
            assert!((back - bs).abs() < 0.0015, "{name}: B = {back} vs {bs}");
        }
        // San Diego Harbor NUC 2200: mean cosine ≈ 0.92 (Petzold's table: ≈ 0.92).
        let h = TabulatedPhase::petzold("nuc-2200").unwrap();
        assert!((h.mean_cosine() - 0.92).abs() < 0.005, "{}", h.mean_cosine());
        assert!(TabulatedPhase::petzold("nowhere").is_err());
    }

    #[test]
    fn petzold_sampling_matches_its_pdf() {
        for (i, s) in ["NUC_2200", "AUTEC_8"].into_iter().enumerate() {
            check_sampling(
                &PhaseFunction::Petzold(TabulatedPhase::petzold(s).unwrap()),
                60 + i as u64,
            );
        }
    }

    fn mixture() -> WaterMixture {
        WaterMixture {
            molecular_fraction: crate::spectrum::PiecewiseLinear::new(vec![400.0, 700.0], vec![0.6, 0.1]).unwrap(),
            particle: ParticlePhase::FournierForand(ff(0.0183)),
        }
    }

    #[test]
    fn the_mixture_weights_each_wavelength_and_its_mis_pdf_is_its_sampling_density() {
        let m = mixture();
        let p = PhaseFunction::WaterMixture(m.clone());
        let (w, d) = (wl(), dir_in());
        // Value per wavelength = f_w(λ) p_w + (1 − f_w(λ)) p_p with f_w linear 0.6 → 0.1.
        let o = Vec3::new(0.0, 0.6, -0.8).normalize();
        let a = ScatterAngle::between(d, o);
        let (pw, pp) = (pure_water::eval(a.cos), m.particle.eval_angle(a));
        let v = p.eval(&w, d, o);
        for k in 0..4 {
            let f = 0.6 - 0.5 * (w.lambda[k].min(700.0) - 400.0) / 300.0;
            assert!((v[k] - (f * pw + (1.0 - f) * pp)).abs() < 1e-6 * v[k].max(1e-3), "{k}");
        }
        // Histogram (chi-square) of the sampled directions against the pdf used in MIS.
        check_sampling(&p, 70);
        // The pdf is the hero wavelength's mixture, normalised at every wavelength.
        for lambda in [400.0f32, 550.0, 700.0] {
            let (norm, mean, _) = integrate_log_theta(|a| m.eval_at(lambda, a));
            assert!((norm - 1.0).abs() < 1e-4, "{lambda}: {norm}");
            assert!((mean - m.mean_cosine_at(lambda) as f64).abs() < 1e-3, "{lambda}");
        }
        let bad = WaterMixture {
            molecular_fraction: crate::spectrum::PiecewiseLinear::new(vec![400.0], vec![1.5]).unwrap(),
            ..m
        };
        assert!(PhaseFunction::WaterMixture(bad).validate().is_err());
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert!(PhaseFunction::HenyeyGreenstein { g: 1.0 }.validate().is_err());
        assert!(PhaseFunction::HenyeyGreenstein { g: f32::NAN }.validate().is_err());
        let t = TwoTermHenyeyGreenstein {
            weight: 1.2,
            g_forward: 0.5,
            g_backward: -0.3,
        };
        assert!(t.validate().is_err());
    }

    #[test]
    fn scene_file_forms_parse() {
        let p: PhaseFunction = toml::from_str("type = \"fournier-forand\"\nbackscatter_fraction = 0.0183").unwrap();
        assert!(matches!(p, PhaseFunction::FournierForand(_)));
        let p: PhaseFunction = toml::from_str("type = \"petzold\"\nstation = \"NUC_2200\"").unwrap();
        assert!(matches!(p, PhaseFunction::Petzold(_)));
        assert!(toml::from_str::<PhaseFunction>("type = \"petzold\"\nstation = \"X\"").is_err());
        assert!(toml::from_str::<PhaseFunction>("type = \"fournier-forand\"\nbackscatter_fraction = 2").is_err());
    }
}
