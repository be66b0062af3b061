//! Spectral scattering of natural water: b(λ) = b_w(λ) + b_p(λ)  [1/m].
//!
//! - Pure (fresh) water, Morel 1974 ("Optical properties of pure water and pure sea water", in
//!   *Optical Aspects of Oceanography*, Academic Press) as fitted by Mobley 1994 (*Light and
//!   Water*, Eq. 3.31): b_w(λ) = 0.0014584 (550/λ)^4.34 1/m — 0.00222 1/m at 500 nm (Morel's
//!   table value, Mobley 1994 Table 3.8).
//! - Pure sea water (35–39 ‰): 1.30 times the fresh value (Morel 1974; Mobley 1994 Table 3.8:
//!   0.00288 1/m at 500 nm). At salinity S the factor is taken linear, 1 + 0.30 S/37 (an
//!   interpolation between Morel's two waters, not a fit; Zhang et al. 2009 give the full
//!   temperature–salinity model).
//! - Particles: b_p(λ) = b_p(550) (550/λ)^n, n ≈ 0–2 (n = 1 is the case-1 spectral shape of
//!   Gordon & Morel 1983).
//!
//! Molecular scattering has the phase function of [`crate::phase::pure_water`].

/// b_w at 550 nm of pure fresh water, 1/m (Morel 1974 via Mobley 1994).
pub const FRESH_WATER_B550: f64 = 0.0014584;
/// Spectral exponent of molecular scattering (Morel 1974).
pub const MOLECULAR_EXPONENT: f64 = 4.34;
/// Sea water (35–39 ‰) / fresh water scattering ratio (Morel 1974).
pub const SEA_WATER_RATIO: f64 = 1.30;
/// The salinity (‰ ≈ PSU) of Morel's sea water.
pub const SEA_WATER_SALINITY: f64 = 37.0;

/// Molecular scattering b_w(λ) of water of salinity `salinity_psu` (0: fresh), 1/m.
pub fn molecular(lambda: f32, salinity_psu: f32) -> f32 {
    let fresh = FRESH_WATER_B550 * (550.0 / lambda as f64).powf(MOLECULAR_EXPONENT);
    (fresh * (1.0 + (SEA_WATER_RATIO - 1.0) * salinity_psu as f64 / SEA_WATER_SALINITY)) as f32
}

/// Particle scattering b_p(λ) = b_p(550) (550/λ)^n, 1/m.
pub fn particles(lambda: f32, b550: f32, exponent: f32) -> f32 {
    b550 * (550.0 / lambda).powf(exponent)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn molecular_scattering_matches_morel_1974() {
        // The fresh-water value at 550 nm, and Morel's table at 500 nm (Mobley 1994 Table 3.8).
        assert!((molecular(550.0, 0.0) - 0.0014584).abs() < 1e-9);
        // (the 4.34 power-law fit reproduces Morel's tabulated values to < 1 %).
        assert!(
            (molecular(500.0, 0.0) / 0.00222 - 1.0).abs() < 0.01,
            "{}",
            molecular(500.0, 0.0)
        );
        assert!(
            (molecular(500.0, 37.0) / 0.00288 - 1.0).abs() < 0.01,
            "{}",
            molecular(500.0, 37.0)
        );
        // λ^-4.34: halving the wavelength multiplies b by 2^4.34 = 20.25.
        assert!((molecular(350.0, 0.0) / molecular(700.0, 0.0) - 20.25).abs() < 0.01);
    }

    #[test]
    fn particle_scattering_is_a_power_law() {
        assert_eq!(particles(550.0, 0.3, 1.0), 0.3);
        assert!((particles(440.0, 0.3, 1.0) - 0.375).abs() < 1e-6);
    }
}
