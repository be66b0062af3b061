//! A homogeneous participating medium (the water): spectral absorption σ_a(λ) and scattering
//! σ_s(λ) coefficients in 1/m and a phase function.
//!
//! Radiative transfer (Chandrasekhar 1960): along a ray, radiance is attenuated by the
//! transmittance T(t) = exp(−σ_t t), σ_t = σ_a + σ_s (Beer–Lambert; exact on every segment of a
//! homogeneous medium), and gains in-scattered light σ_s ∫ p L dω at every point.
//! The water fills the half-space below `surface_z` (all space when it is absent).

use glam::{Vec3, Vec4};

use crate::phase::PhaseFunction;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};

/// A homogeneous medium.
#[derive(Clone, Debug)]
pub struct HomogeneousMedium {
    /// Absorption coefficient σ_a(λ), 1/m.
    pub sigma_a: Spectrum,
    /// Scattering coefficient σ_s(λ), 1/m.
    pub sigma_s: Spectrum,
    /// The phase function.
    pub phase: PhaseFunction,
    /// Height (world z, metres) of the water surface; the medium is z < surface_z. `None`: unbounded.
    pub surface_z: Option<f32>,
}

/// A medium's coefficients at the four wavelengths of one path.
#[derive(Clone, Copy, Debug)]
pub struct MediumCoefficients {
    /// σ_a, 1/m.
    pub sigma_a: SampledSpectrum,
    /// σ_s, 1/m.
    pub sigma_s: SampledSpectrum,
    /// σ_t = σ_a + σ_s, 1/m.
    pub sigma_t: SampledSpectrum,
}

impl MediumCoefficients {
    /// The transmittance exp(−σ_t d) over a distance `d` in metres.
    #[inline]
    pub fn transmittance(&self, d: f32) -> SampledSpectrum {
        if d.is_infinite() {
            return Vec4::select(self.sigma_t.cmpgt(Vec4::ZERO), Vec4::ZERO, Vec4::ONE);
        }
        crate::spectrum::exp(-self.sigma_t * d)
    }

    /// Whether any wavelength scatters.
    #[inline]
    pub fn scatters(&self) -> bool {
        self.sigma_s.max_element() > 0.0
    }
}

impl HomogeneousMedium {
    /// Clear vacuum-like medium: nothing absorbs or scatters.
    pub fn vacuum() -> Self {
        Self {
            sigma_a: Spectrum::constant(0.0),
            sigma_s: Spectrum::constant(0.0),
            phase: PhaseFunction::Isotropic,
            surface_z: None,
        }
    }

    /// The coefficients at the wavelengths of a path.
    pub fn coefficients(&self, wl: &SampledWavelengths) -> MediumCoefficients {
        let sigma_a = self.sigma_a.sample(wl);
        let sigma_s = self.sigma_s.sample(wl);
        MediumCoefficients {
            sigma_a,
            sigma_s,
            sigma_t: sigma_a + sigma_s,
        }
    }

    /// The distance along `origin + t dir` at which the ray leaves the water through its surface
    /// (∞ if it never does).
    #[inline]
    pub fn exit_distance(&self, origin: Vec3, dir: Vec3) -> f32 {
        match self.surface_z {
            Some(z) if dir.z > 0.0 => ((z - origin.z) / dir.z).max(0.0),
            _ => f32::INFINITY,
        }
    }

    /// Checks that the coefficients are finite and non-negative and the phase function is valid.
    pub fn validate(&self) -> Result<(), MediumError> {
        for (name, s) in [("absorption", &self.sigma_a), ("scattering", &self.sigma_s)] {
            let (lo, hi) = s.range();
            if !(lo >= 0.0) || !hi.is_finite() {
                return Err(MediumError::Coefficient { name, lo, hi });
            }
        }
        if let Some(z) = self.surface_z
            && !crate::check::Interval::coordinate().contains(z as f64)
        {
            return Err(MediumError::SurfaceZ(z));
        }
        Ok(self.phase.validate()?)
    }
}

/// What is wrong with a [`HomogeneousMedium`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MediumError {
    /// A coefficient is negative, NaN or infinite somewhere.
    #[error("{name} coefficient must be finite and non-negative (range {lo}..{hi} 1/m)")]
    Coefficient {
        /// `absorption` or `scattering`.
        name: &'static str,
        /// Its smallest value, 1/m.
        lo: f32,
        /// Its largest value, 1/m.
        hi: f32,
    },
    /// The surface height is not finite or too far from the origin.
    #[error("surface_z = {0} must be finite and within {max} m of the origin", max = crate::check::MAX_COORDINATE_M)]
    SurfaceZ(f32),
    /// The phase function's parameters are impossible.
    #[error(transparent)]
    Phase(#[from] crate::phase::PhaseError),
}
