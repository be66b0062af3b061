//! The Fournier–Forand phase function of an ensemble of particles with a hyperbolic (Junge) size
//! distribution of slope μ and real relative index n (Fournier & Forand 1994, Proc. SPIE 2258;
//! exact closed form and CDF: Fournier & Jonasz 1999, Proc. SPIE 3761, "Computer-based underwater
//! imaging analysis"):
//!
//! p(θ) = 1/(4π (1 − δ)² δ^ν) [ν(1 − δ) − (1 − δ^ν) + (δ(1 − δ^ν) − ν(1 − δ)) / sin²(θ/2)]
//!        + (1 − δ₁₈₀^ν) / (16π (δ₁₈₀ − 1) δ₁₈₀^ν) (3 cos²θ − 1),
//!
//! ν = (3 − μ)/2, δ = 4 sin²(θ/2) / (3 (n − 1)²), δ₁₈₀ = δ at θ = π. Its cumulative
//!
//! F(θ) = 2π ∫₀^θ p sin θ' dθ' = [1 − δ^{ν+1} − (1 − δ^ν) sin²(θ/2)] / ((1 − δ) δ^ν)
//!        + (1 − δ₁₈₀^ν) / (8 (δ₁₈₀ − 1) δ₁₈₀^ν) cos θ sin²θ
//!
//! gives the backscatter fraction B = 1 − F(π/2) in closed form (Mobley, Sundman & Boss 2002,
//! Appl. Opt. 41, 1035, Eq. 7). Following Mobley et al. 2002 the function is parameterised by B
//! alone with n = 1.10 fixed; ν is found from B by bisection (μ ∈ (3, 5)). With n = 1.10,
//! μ = 3.5835 gives B = 0.0183, the backscatter fraction of Petzold's average particle phase
//! function (Mobley et al. 2002, Sec. 3).
//!
//! Sampling is exact up to a root-finding tolerance: u = F(θ) is solved for s = sin²(θ/2) by
//! bisection on the exact CDF, bracketed by a 256-entry table of the CDF's inverse computed at
//! construction, to 2⁻²⁶ of the bracket (a 1/256 quantile step); the pdf returned is the exact p.
//! p diverges at θ → 0 like θ^{−2−2ν} (integrable for ν > −1).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::PolarSample;

/// The particles' index relative to water used by the B-parameterisation (Mobley et al. 2002).
pub const RELATIVE_INDEX: f64 = 1.10;

const TABLE: usize = 256;

/// The scene-file form: the backscatter fraction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FournierForandSpec {
    /// Backscatter fraction B = b_b/b of the particles (e.g. 0.0183 for Petzold's average particle).
    pub backscatter_fraction: f32,
}

/// A Fournier–Forand phase function with its derived parameters and sampling table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FournierForandSpec", into = "FournierForandSpec")]
pub struct FournierForand {
    backscatter_fraction: f64,
    nu: f64,
    delta_180: f64,
    /// s = sin²(θ/2) at F = k / TABLE, k = 0..=TABLE.
    inverse: Vec<f64>,
}

impl From<FournierForand> for FournierForandSpec {
    fn from(f: FournierForand) -> Self {
        Self {
            backscatter_fraction: f.backscatter_fraction as f32,
        }
    }
}

impl TryFrom<FournierForandSpec> for FournierForand {
    type Error = super::PhaseError;
    fn try_from(s: FournierForandSpec) -> Result<Self, super::PhaseError> {
        Self::from_backscatter_fraction(s.backscatter_fraction as f64)
    }
}

fn delta_180(n: f64) -> f64 {
    4.0 / (3.0 * (n - 1.0) * (n - 1.0))
}

/// The backscatter fraction of FF with exponent ν and index n (Mobley et al. 2002, Eq. 7).
pub fn backscatter_fraction_of(nu: f64, n: f64) -> f64 {
    let d90 = 0.5 * delta_180(n);
    1.0 - (1.0 - d90.powf(nu + 1.0) - 0.5 * (1.0 - d90.powf(nu))) / ((1.0 - d90) * d90.powf(nu))
}

impl FournierForand {
    /// The FF function with backscatter fraction `b` (n = 1.10); errors if no Junge slope μ in
    /// (3, 5) gives it.
    pub fn from_backscatter_fraction(b: f64) -> Result<Self, super::PhaseError> {
        let d180 = delta_180(RELATIVE_INDEX);
        // B increases with μ (ν decreasing): bisection on ν ∈ (−1, 0).
        let (mut lo, mut hi) = (-0.999_f64, -1e-4_f64);
        let (b_lo, b_hi) = (
            backscatter_fraction_of(hi, RELATIVE_INDEX),
            backscatter_fraction_of(lo, RELATIVE_INDEX),
        );
        if !(b.is_finite() && b > b_lo && b < b_hi) {
            return Err(super::PhaseError::BackscatterFraction { b, lo: b_lo, hi: b_hi });
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if backscatter_fraction_of(mid, RELATIVE_INDEX) > b {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut f = Self {
            backscatter_fraction: b,
            nu: 0.5 * (lo + hi),
            delta_180: d180,
            inverse: Vec::new(),
        };
        let mut inverse = vec![0.0; TABLE + 1];
        inverse[TABLE] = 1.0;
        for (k, s) in inverse.iter_mut().enumerate().take(TABLE).skip(1) {
            *s = f.invert(k as f64 / TABLE as f64, 0.0, 1.0, 200);
        }
        f.inverse = inverse;
        Ok(f)
    }

    /// The Junge slope μ = 3 − 2ν of the particle size distribution.
    pub fn junge_slope(&self) -> f64 {
        3.0 - 2.0 * self.nu
    }

    /// The backscatter fraction B it was built for.
    pub fn backscatter_fraction(&self) -> f32 {
        self.backscatter_fraction as f32
    }

    /// The mean cosine, 1 − 2⟨sin²(θ/2)⟩ = 1 − 2 ∫₀¹ (1 − F) ds in s = sin²(θ/2), by Simpson's rule
    /// on the closed-form CDF (2000 intervals).
    pub fn mean_cosine(&self) -> f32 {
        let n = 2000;
        let h = 1.0 / n as f64;
        let mut acc = 0.0;
        for i in 0..=n {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += w * (1.0 - self.cdf(i as f64 * h));
        }
        (1.0 - 2.0 * acc * h / 3.0) as f32
    }

    /// p per steradian at s = sin²(θ/2).
    #[inline]
    pub fn eval(&self, sin2_half: f32) -> f32 {
        let s = (sin2_half as f64).max(1e-30);
        let d = self.delta_180 * s;
        // The first term has a removable singularity at δ = 1: evaluate beside it and average.
        let first = if (d - 1.0).abs() < 1e-4 {
            let e = 1e-4 / self.delta_180;
            0.5 * (self.first_term(s - e) + self.first_term(s + e))
        } else {
            self.first_term(s)
        };
        let cos = 1.0 - 2.0 * s;
        let d180nu = self.delta_180.powf(self.nu);
        let second = (1.0 - d180nu) / (16.0 * PI * (self.delta_180 - 1.0) * d180nu) * (3.0 * cos * cos - 1.0);
        (first + second) as f32
    }

    fn first_term(&self, s: f64) -> f64 {
        let nu = self.nu;
        let d = self.delta_180 * s;
        let dnu = d.powf(nu);
        (nu * (1.0 - d) - (1.0 - dnu) + (d * (1.0 - dnu) - nu * (1.0 - d)) / s)
            / (4.0 * PI * (1.0 - d) * (1.0 - d) * dnu)
    }

    /// The exact CDF F at s = sin²(θ/2) ∈ [0, 1].
    pub fn cdf(&self, s: f64) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        let d = self.delta_180 * s;
        let main = |s: f64| {
            let d = self.delta_180 * s;
            let dnu = d.powf(self.nu);
            (1.0 - d * dnu - (1.0 - dnu) * s) / ((1.0 - d) * dnu)
        };
        let first = if (d - 1.0).abs() < 1e-6 {
            let e = 1e-6 / self.delta_180;
            0.5 * (main(s - e) + main(s + e))
        } else {
            main(s)
        };
        let cos = 1.0 - 2.0 * s;
        let sin2 = 4.0 * s * (1.0 - s);
        let d180nu = self.delta_180.powf(self.nu);
        (first + (1.0 - d180nu) / (8.0 * (self.delta_180 - 1.0) * d180nu) * cos * sin2).clamp(0.0, 1.0)
    }

    fn invert(&self, u: f64, mut lo: f64, mut hi: f64, iterations: usize) -> f64 {
        for _ in 0..iterations {
            let mid = 0.5 * (lo + hi);
            if self.cdf(mid) < u {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-16 * hi {
                break;
            }
        }
        0.5 * (lo + hi)
    }

    /// Samples the polar angle by inverting the exact CDF.
    #[inline]
    pub fn sample_polar(&self, u: f32) -> PolarSample {
        let u = u as f64;
        let k = ((u * TABLE as f64) as usize).min(TABLE - 1);
        let (lo, hi) = (self.inverse[k], self.inverse[k + 1]);
        PolarSample::from_sin2_half(self.invert(u, lo, hi, 26))
    }
}
