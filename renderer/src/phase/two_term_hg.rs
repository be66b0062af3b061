//! Two-term Henyey–Greenstein phase function (Kattawar 1975, J. Quant. Spectrosc. Radiat.
//! Transfer 15, 839; Haltrin 2002, Appl. Opt. 41, 1022 for ocean fits):
//!
//! p(cos θ) = α HG(cos θ; g₁) + (1 − α) HG(cos θ; g₂),
//!
//! a forward lobe g₁ > 0 and a backward lobe g₂ < 0 reproduce the backscatter that a single HG
//! misses. Mean cosine α g₁ + (1 − α) g₂. Sampled exactly: the lobe with probability α, then the
//! lobe's inverse CDF; the pdf is the mixture density itself.

use serde::{Deserialize, Serialize};

use super::{henyey_greenstein, sample_henyey_greenstein_cos};

/// α HG(g_forward) + (1 − α) HG(g_backward).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoTermHenyeyGreenstein {
    /// Weight α ∈ [0, 1] of the first lobe.
    pub weight: f32,
    /// Asymmetry g₁ ∈ (−1, 1) of the first (usually forward) lobe.
    pub g_forward: f32,
    /// Asymmetry g₂ ∈ (−1, 1) of the second (usually backward) lobe.
    pub g_backward: f32,
}

impl TwoTermHenyeyGreenstein {
    /// p(cos θ) per steradian.
    #[inline]
    pub fn eval(&self, cos: f32) -> f32 {
        self.weight * henyey_greenstein(cos, self.g_forward)
            + (1.0 - self.weight) * henyey_greenstein(cos, self.g_backward)
    }

    /// Samples cos θ from one uniform number (the lobe choice rescales `u`).
    #[inline]
    pub fn sample_cos(&self, u: f32) -> f32 {
        if u < self.weight {
            sample_henyey_greenstein_cos(self.g_forward, (u / self.weight).min(1.0))
        } else {
            let v = (u - self.weight) / (1.0 - self.weight).max(f32::MIN_POSITIVE);
            sample_henyey_greenstein_cos(self.g_backward, v.clamp(0.0, 1.0))
        }
    }

    /// Mean cosine α g₁ + (1 − α) g₂.
    pub fn mean_cosine(&self) -> f32 {
        self.weight * self.g_forward + (1.0 - self.weight) * self.g_backward
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), super::PhaseError> {
        if !(0.0..=1.0).contains(&self.weight) {
            return Err(super::PhaseError::Weight(self.weight));
        }
        for (key, g) in [("g_forward", self.g_forward), ("g_backward", self.g_backward)] {
            if !super::hg_g_range().contains(g as f64) {
                return Err(super::PhaseError::HenyeyGreenstein { key, g });
            }
        }
        Ok(())
    }
}
