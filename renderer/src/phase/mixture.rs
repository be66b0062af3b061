//! The phase function of natural water: molecular (pure-water) and particle scattering mixed in
//! proportion to their scattering coefficients (Mobley 1994, *Light and Water*, Eq. 3.9):
//!
//! p(θ; λ) = (b_w(λ)/b(λ)) p_w(θ) + (b_p(λ)/b(λ)) p_p(θ),  b = b_w + b_p,
//!
//! with p_w the pure-water function ([`super::pure_water`]) and p_p a [`ParticlePhase`]. The
//! molecular fraction f_w(λ) = b_w/b is tabulated over wavelength, so the value differs at each of
//! a path's four wavelengths. Sampling picks the molecular component with probability f_w(λ_hero)
//! and samples it exactly; the pdf is the hero wavelength's mixture density
//! f_w(λ₀) p_w + (1 − f_w(λ₀)) p_p — exactly the density the sampler draws from, as MIS needs.

use serde::{Deserialize, Serialize};

use super::{ParticlePhase, PolarSample, ScatterAngle, pure_water};
use crate::spectrum::{PiecewiseLinear, SampledSpectrum, SampledWavelengths};
use glam::Vec4;

/// f_w(λ) p_w + (1 − f_w(λ)) p_p.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterMixture {
    /// The molecular fraction f_w(λ) = b_w(λ)/b(λ) ∈ [0, 1] (wavelengths in nm).
    pub molecular_fraction: PiecewiseLinear,
    /// The particle phase function.
    pub particle: ParticlePhase,
}

impl WaterMixture {
    /// f_w at `lambda` nm, clamped to [0, 1].
    #[inline]
    pub fn molecular_fraction_at(&self, lambda: f32) -> f32 {
        self.molecular_fraction.eval(lambda).clamp(0.0, 1.0)
    }

    /// The mixture's value at one wavelength.
    #[inline]
    pub fn eval_at(&self, lambda: f32, a: ScatterAngle) -> f32 {
        let f = self.molecular_fraction_at(lambda);
        f * pure_water::eval(a.cos) + (1.0 - f) * self.particle.eval_angle(a)
    }

    /// The values at a path's four wavelengths.
    #[inline]
    pub fn eval(&self, wl: &SampledWavelengths, a: ScatterAngle) -> SampledSpectrum {
        let pw = pure_water::eval(a.cos);
        let pp = self.particle.eval_angle(a);
        let f = Vec4::from_array(wl.lambda.to_array().map(|l| self.molecular_fraction_at(l)));
        f * pw + (Vec4::ONE - f) * pp
    }

    /// Samples the polar angle at the hero wavelength `lambda` (the component choice rescales `u`).
    #[inline]
    pub fn sample_polar(&self, lambda: f32, u: f32) -> PolarSample {
        let f = self.molecular_fraction_at(lambda);
        if u < f {
            PolarSample::from_cos(pure_water::sample_cos((u / f).min(1.0)))
        } else {
            self.particle
                .sample_polar(((u - f) / (1.0 - f).max(f32::MIN_POSITIVE)).clamp(0.0, 1.0))
        }
    }

    /// Mean cosine at `lambda`: (1 − f_w) ⟨cos⟩_p (pure water's is 0).
    pub fn mean_cosine_at(&self, lambda: f32) -> f32 {
        (1.0 - self.molecular_fraction_at(lambda)) * self.particle.mean_cosine()
    }

    /// Backscatter fraction at `lambda`: f_w/2 + (1 − f_w) B_p.
    pub fn backscatter_fraction_at(&self, lambda: f32) -> f32 {
        let f = self.molecular_fraction_at(lambda);
        0.5 * f + (1.0 - f) * self.particle.backscatter_fraction()
    }

    /// Checks the fraction table and the particle function.
    pub fn validate(&self) -> Result<(), super::PhaseError> {
        self.molecular_fraction.validate()?;
        if self.molecular_fraction.values.iter().any(|v| !(0.0..=1.0).contains(v)) {
            return Err(super::PhaseError::MolecularFraction);
        }
        self.particle.validate()
    }
}
