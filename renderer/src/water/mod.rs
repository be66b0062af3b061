//! Water optics: the inherent optical properties (IOPs) of natural waters — absorption a(λ),
//! scattering b(λ) and the phase function — from measured constituents or from published water
//! types, and the diffuse attenuation Kd they imply.
//!
//! - [`absorption`]: a = a_w + a_ph(Chl) + a_CDOM + a_NAP (Pope & Fry 1997, Bricaud et al. 1998).
//! - [`scattering`]: b = b_w + b_p (Morel 1974).
//! - [`presets`]: Jerlov types as IOPs (Solonenko & Mobley 2015) and named waters.
//! - The refractive index of sea water (Quan & Fry 1995) is turbid-core's
//!   `refractive_index::water_quan_fry`, shared with the camera ports.
//! - [`kd`]: a Monte Carlo photon tracer of a plane-parallel ocean giving E_d(z) and Kd.
//!
//! A [`WaterIops`] is tabulated on [`GRID`] (380–720 nm at 2.5 nm) and turns into the renderer's
//! [`HomogeneousMedium`]. Its phase function is the [`WaterMixture`] of molecular and particle
//! scattering weighted by b_w(λ)/b(λ) per wavelength.

pub mod absorption;
pub mod kd;
pub mod presets;
pub mod scattering;

use serde::{Deserialize, Serialize};

use crate::medium::HomogeneousMedium;
use crate::phase::{FournierForand, ParticlePhase, PhaseFunction, WaterMixture};
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN, PiecewiseLinear, Spectrum};

/// The wavelength grid of tabulated IOPs: 380–720 nm at 2.5 nm (the Pope & Fry grid), nm.
pub fn grid() -> Vec<f32> {
    let n = ((LAMBDA_MAX - LAMBDA_MIN) / GRID_STEP_NM) as usize;
    (0..=n).map(|i| LAMBDA_MIN + i as f32 * GRID_STEP_NM).collect()
}

/// Spacing of [`grid`], nm.
pub const GRID_STEP_NM: f32 = 2.5;
/// A description of the grid for docs.
pub const GRID: &str = "380-720 nm at 2.5 nm";

/// The backscatter fraction of Petzold's average particle phase function (Mobley et al. 2002),
/// used for the particles of the Jerlov presets and as the default particle phase.
pub const PETZOLD_AVERAGE_BACKSCATTER: f64 = 0.0183;

/// The default particle phase function: Fournier–Forand with B = 0.0183.
pub fn default_particle_phase() -> ParticlePhase {
    // 0.0183 lies inside the FF range, so construction cannot fail; fall back to HG 0.924 regardless.
    FournierForand::from_backscatter_fraction(PETZOLD_AVERAGE_BACKSCATTER)
        .map(ParticlePhase::FournierForand)
        .unwrap_or(ParticlePhase::HenyeyGreenstein { g: 0.924 })
}

/// A water's inherent optical properties.
#[derive(Clone, Debug, PartialEq)]
pub struct WaterIops {
    /// What the water is (preset name or "constituents").
    pub name: String,
    /// Absorption a(λ), 1/m.
    pub absorption: PiecewiseLinear,
    /// Total scattering b(λ), 1/m.
    pub scattering: PiecewiseLinear,
    /// The phase function.
    pub phase: PhaseFunction,
}

impl WaterIops {
    /// a(λ), 1/m.
    pub fn a(&self, lambda: f32) -> f32 {
        self.absorption.eval(lambda)
    }

    /// b(λ), 1/m.
    pub fn b(&self, lambda: f32) -> f32 {
        self.scattering.eval(lambda)
    }

    /// Beam attenuation c = a + b, 1/m.
    pub fn c(&self, lambda: f32) -> f32 {
        self.a(lambda) + self.b(lambda)
    }

    /// Single-scattering albedo ω₀ = b/c.
    pub fn albedo(&self, lambda: f32) -> f32 {
        let c = self.c(lambda);
        if c > 0.0 { self.b(lambda) / c } else { 0.0 }
    }

    /// The medium filling the scene below `surface_z`.
    pub fn to_medium(&self, surface_z: Option<f32>) -> HomogeneousMedium {
        HomogeneousMedium {
            sigma_a: Spectrum::Tabulated(self.absorption.clone()),
            sigma_s: Spectrum::Tabulated(self.scattering.clone()),
            phase: self.phase.clone(),
            surface_z,
        }
    }
}

/// The effective beam attenuation of the camera's linear-sRGB channels over a path of `d` metres:
///
/// c_k(d) = −(1/d) ln( ∫ S(λ) r̄_k(λ) e^{−c(λ) d} dλ / ∫ S(λ) r̄_k(λ) dλ ),  k = R, G, B,
///
/// with S the CIE D65 illuminant and r̄_k the linear-sRGB channel responses, r̄ = max(0, M (x̄, ȳ, z̄))
/// (the IEC 61966-2-1 XYZ → linear-sRGB matrix applied to the CIE 1931 2° observer, negative lobes
/// clipped so that every weight is a physical, non-negative sensitivity), integrated over
/// 380–720 nm at 1 nm. It is the attenuation a D65-lit white seen through d metres of water
/// shows in each channel of an ideal sRGB camera (it depends on d because c varies within a channel).
pub fn channel_attenuation(iops: &WaterIops, d: f32) -> [f32; 3] {
    let d65 = crate::illuminant::d65();
    let (mut num, mut den) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
    let mut l = LAMBDA_MIN;
    while l <= LAMBDA_MAX {
        let r = turbid_core::color::xyz_to_linear_srgb(crate::cie::xyz_bar(l))
            .max(glam::Vec3::ZERO)
            .as_dvec3()
            * d65.eval(l) as f64;
        den += r;
        num += r * (-(iops.c(l) as f64) * d as f64).exp();
        l += 1.0;
    }
    let c = -(num / den).map(f64::ln) / d as f64;
    [c.x as f32, c.y as f32, c.z as f32]
}

/// The mixture phase for total scattering `b` of which `b_w` is molecular.
pub fn mixture_phase(b: &PiecewiseLinear, b_w: impl Fn(f32) -> f32, particle: ParticlePhase) -> PhaseFunction {
    let values = b
        .wavelengths
        .iter()
        .zip(&b.values)
        .map(|(&l, &bt)| if bt > 0.0 { (b_w(l) / bt).clamp(0.0, 1.0) } else { 1.0 })
        .collect();
    PhaseFunction::WaterMixture(WaterMixture {
        molecular_fraction: PiecewiseLinear {
            wavelengths: b.wavelengths.clone(),
            values,
        },
        particle,
    })
}

/// A water described by its constituents (all concentrations ≥ 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Constituents {
    /// Chlorophyll-a concentration, mg/m³ (Bricaud et al. 1998 phytoplankton absorption).
    pub chlorophyll_mg_m3: f32,
    /// CDOM absorption at 440 nm, 1/m.
    pub cdom_440_per_m: f32,
    /// CDOM spectral slope, 1/nm.
    pub cdom_slope_per_nm: f32,
    /// Non-algal particle absorption at 440 nm, 1/m.
    pub nap_440_per_m: f32,
    /// NAP spectral slope, 1/nm.
    pub nap_slope_per_nm: f32,
    /// Particle scattering at 550 nm, 1/m.
    pub particles_b550_per_m: f32,
    /// Particle scattering exponent n in (550/λ)^n.
    pub particles_exponent: f32,
    /// Salinity, PSU (0 fresh, 35 ocean): scales molecular scattering.
    pub salinity_psu: f32,
    /// The particles' phase function.
    pub particle_phase: ParticlePhase,
}

impl Default for Constituents {
    fn default() -> Self {
        Self {
            chlorophyll_mg_m3: 0.0,
            cdom_440_per_m: 0.0,
            cdom_slope_per_nm: absorption::CDOM_SLOPE_PER_NM as f32,
            nap_440_per_m: 0.0,
            nap_slope_per_nm: absorption::NAP_SLOPE_PER_NM as f32,
            particles_b550_per_m: 0.0,
            particles_exponent: 1.0,
            salinity_psu: 35.0,
            particle_phase: default_particle_phase(),
        }
    }
}

impl Constituents {
    /// Checks the values; the error names the offending key.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let checks = [
            ("chlorophyll_mg_m3", self.chlorophyll_mg_m3, 0.0, 100.0),
            ("cdom_440_per_m", self.cdom_440_per_m, 0.0, 50.0),
            ("cdom_slope_per_nm", self.cdom_slope_per_nm, 0.0, 0.05),
            ("nap_440_per_m", self.nap_440_per_m, 0.0, 50.0),
            ("nap_slope_per_nm", self.nap_slope_per_nm, 0.0, 0.05),
            ("particles_b550_per_m", self.particles_b550_per_m, 0.0, 100.0),
            ("particles_exponent", self.particles_exponent, -1.0, 4.0),
            ("salinity_psu", self.salinity_psu, 0.0, 45.0),
        ];
        for (key, v, lo, hi) in checks {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err((key.into(), format!("{v} must lie in [{lo}, {hi}]")));
            }
        }
        self.particle_phase
            .validate()
            .map_err(|e| ("particle_phase".into(), e.to_string()))
    }

    /// The IOPs on [`grid`].
    pub fn iops(&self) -> WaterIops {
        let w = grid();
        let a = w
            .iter()
            .map(|&l| {
                absorption::pure_water(l)
                    + absorption::phytoplankton(l, self.chlorophyll_mg_m3)
                    + absorption::exponential_440(l, self.cdom_440_per_m, self.cdom_slope_per_nm)
                    + absorption::exponential_440(l, self.nap_440_per_m, self.nap_slope_per_nm)
            })
            .collect();
        let s = self.salinity_psu;
        let b = PiecewiseLinear {
            wavelengths: w.clone(),
            values: w
                .iter()
                .map(|&l| {
                    scattering::molecular(l, s)
                        + scattering::particles(l, self.particles_b550_per_m, self.particles_exponent)
                })
                .collect(),
        };
        let phase = mixture_phase(&b, |l| scattering::molecular(l, s), self.particle_phase.clone());
        WaterIops {
            name: "constituents".into(),
            absorption: PiecewiseLinear {
                wavelengths: w,
                values: a,
            },
            scattering: b,
            phase,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constituents_add_up() {
        let c = Constituents {
            chlorophyll_mg_m3: 1.0,
            cdom_440_per_m: 0.05,
            nap_440_per_m: 0.02,
            particles_b550_per_m: 0.3,
            ..Default::default()
        };
        let w = c.iops();
        // At 440 nm: a_w 0.00635 (Pope & Fry) + 0.0378 (Bricaud, Chl = 1) + 0.05 + 0.02.
        let expect = 0.00635 + 0.0378 + 0.05 + 0.02;
        assert!((w.a(440.0) - expect).abs() < 3e-4, "{}", w.a(440.0));
        // b(550) = 1.3 × 0.0014584 × 35/37 scaling + 0.3.
        let bw = 0.0014584 * (1.0 + 0.3 * 35.0 / 37.0);
        assert!((w.b(550.0) - (bw + 0.3)).abs() < 1e-6);
        assert!(w.phase.validate().is_ok());
        // Pure water has molecular fraction 1: the mixture is the pure-water function.
        let pure = Constituents::default().iops();
        if let PhaseFunction::WaterMixture(m) = &pure.phase {
            assert_eq!(m.molecular_fraction_at(500.0), 1.0);
        } else {
            panic!("not a mixture");
        }
    }

    #[test]
    fn channel_attenuation_of_a_grey_water_is_its_attenuation_and_blue_water_passes_blue() {
        let grey = WaterIops {
            name: "grey".into(),
            absorption: PiecewiseLinear::new(vec![400.0], vec![0.3]).unwrap(),
            scattering: PiecewiseLinear::new(vec![400.0], vec![0.2]).unwrap(),
            phase: PhaseFunction::Isotropic,
        };
        for c in channel_attenuation(&grey, 3.0) {
            assert!((c - 0.5).abs() < 1e-5, "{c}");
        }
        // Clear ocean water absorbs red most: c_R > c_G > c_B.
        let [r, g, b] = channel_attenuation(&presets::by_name("clear-ocean").unwrap(), 5.0);
        assert!(r > g && g > b, "{r} {g} {b}");
    }

    #[test]
    fn negative_concentrations_are_rejected_by_key() {
        let c = Constituents {
            chlorophyll_mg_m3: -1.0,
            ..Default::default()
        };
        assert_eq!(c.validate().unwrap_err().0, "chlorophyll_mg_m3");
        let c = Constituents {
            nap_440_per_m: f32::NAN,
            ..Default::default()
        };
        assert_eq!(c.validate().unwrap_err().0, "nap_440_per_m");
    }
}
