//! The fixed wavelengths at which photons carry their throughput, and the quadrature that turns
//! a throughput known at them into the image's three channels.
//!
//! A photon's path is shared by every wavelength, so its throughput is a smooth function of λ
//! (exponentials of the water's coefficients, reflectances lifted from RGB, the phase function).
//! It is kept at [`NODES`] evenly spaced nodes over the rendered range and read as the piecewise
//! linear function through them. The lamp's emission spectrum, which may have narrow lines (an
//! LED's blue pump), is not part of it: [`NodeWeights`] integrates the response × the emission
//! spectrum against each node's hat function at 1 nm, so the channels are exact for any emission
//! spectrum and the photon estimate carries no wavelength-sampling noise.

use glam::{Vec3, Vec4};

use crate::film::SpectralResponse;
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN, SampledWavelengths, Spectrum};

/// Number of wavelength nodes.
pub const NODES: usize = 16;
/// The nodes in groups of four, the width of a [`crate::spectrum::SampledSpectrum`].
pub const GROUPS: usize = NODES / 4;

/// Node spacing, nm.
fn spacing() -> f32 {
    (LAMBDA_MAX - LAMBDA_MIN) / (NODES - 1) as f32
}

/// The wavelength of node `k`, nm.
pub fn node_lambda(k: usize) -> f32 {
    LAMBDA_MIN + k as f32 * spacing()
}

/// The nodes as four groups of fixed wavelengths, to evaluate the scene's spectra with the
/// functions that take a path's four wavelengths.
pub fn node_groups() -> [SampledWavelengths; GROUPS] {
    std::array::from_fn(|g| SampledWavelengths::fixed(std::array::from_fn(|i| node_lambda(4 * g + i))))
}

/// Values at the [`NODES`] nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeSpectrum(pub [Vec4; GROUPS]);

impl NodeSpectrum {
    /// Zero at every node.
    pub const ZERO: Self = Self([Vec4::ZERO; GROUPS]);

    /// `v` at every node.
    #[inline]
    pub fn splat(v: f32) -> Self {
        Self([Vec4::splat(v); GROUPS])
    }

    /// The values of `f` at each group of [`node_groups`].
    #[inline]
    pub fn from_groups(groups: &[SampledWavelengths; GROUPS], mut f: impl FnMut(&SampledWavelengths) -> Vec4) -> Self {
        Self(std::array::from_fn(|g| f(&groups[g])))
    }

    /// The largest value.
    #[inline]
    pub fn max_element(&self) -> f32 {
        self.0.iter().fold(f32::NEG_INFINITY, |m, v| m.max(v.max_element()))
    }

    /// The mean over the nodes.
    #[inline]
    pub fn mean(&self) -> f32 {
        self.0.iter().map(|v| v.element_sum()).sum::<f32>() / NODES as f32
    }

    /// e^(−σ d) at every node.
    #[inline]
    pub fn transmittance(sigma_t: &NodeSpectrum, d: f32) -> Self {
        Self(std::array::from_fn(|g| crate::spectrum::exp(-sigma_t.0[g] * d)))
    }
}

impl std::ops::Mul for NodeSpectrum {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self(std::array::from_fn(|g| self.0[g] * o.0[g]))
    }
}

impl std::ops::Mul<f32> for NodeSpectrum {
    type Output = Self;
    #[inline]
    fn mul(self, s: f32) -> Self {
        Self(self.0.map(|v| v * s))
    }
}

impl std::ops::Div<f32> for NodeSpectrum {
    type Output = Self;
    #[inline]
    fn div(self, s: f32) -> Self {
        self * (1.0 / s)
    }
}

impl std::ops::MulAssign for NodeSpectrum {
    #[inline]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl std::ops::MulAssign<f32> for NodeSpectrum {
    #[inline]
    fn mul_assign(&mut self, s: f32) {
        *self = *self * s;
    }
}

impl std::ops::AddAssign for NodeSpectrum {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        for g in 0..GROUPS {
            self.0[g] += o.0[g];
        }
    }
}

/// The three-channel value of a node throughput lit by one emission spectrum S:
/// cᵢ = Σₖ wᵢₖ τₖ with wᵢₖ = ∫ rᵢ(λ) S(λ) hatₖ(λ) dλ (rᵢ the response of channel i, hatₖ the
/// piecewise linear basis function of node k), by the trapezoidal rule at 1 nm.
#[derive(Clone, Copy, Debug)]
pub struct NodeWeights([NodeSpectrum; 3]);

impl NodeWeights {
    /// The weights of `response` for light of spectrum `emission`.
    pub fn new(response: &SpectralResponse, emission: &Spectrum) -> Self {
        let mut w = [[0.0f32; NODES]; 3];
        let steps = (LAMBDA_MAX - LAMBDA_MIN).round() as usize;
        for i in 0..=steps {
            let lambda = LAMBDA_MIN + i as f32;
            let trapezoid = if i == 0 || i == steps { 0.5 } else { 1.0 };
            let r = response.at(lambda) * (emission.eval(lambda) * trapezoid);
            let x = (lambda - LAMBDA_MIN) / spacing();
            let k = (x as usize).min(NODES - 2);
            let f = x - k as f32;
            for (c, wc) in w.iter_mut().enumerate() {
                wc[k] += r[c] * (1.0 - f);
                wc[k + 1] += r[c] * f;
            }
        }
        Self(w.map(|wc| NodeSpectrum(std::array::from_fn(|g| Vec4::from_slice(&wc[4 * g..4 * g + 4])))))
    }

    /// The channels of throughput `tau`.
    #[inline]
    pub fn apply(&self, tau: &NodeSpectrum) -> Vec3 {
        let dot = |w: &NodeSpectrum| (0..GROUPS).map(|g| w.0[g].dot(tau.0[g])).sum::<f32>();
        Vec3::new(dot(&self.0[0]), dot(&self.0[1]), dot(&self.0[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant throughput of 1 under a constant emission of 1 gives ∫ r dλ, the response of an
    /// equal-energy spectrum (Y = 1 by the CIE normalisation).
    #[test]
    fn unit_throughput_gives_the_equal_energy_response() {
        let w = NodeWeights::new(&SpectralResponse::Cie1931, &Spectrum::constant(1.0));
        let c = w.apply(&NodeSpectrum::splat(1.0));
        assert!((c.y - 1.0).abs() < 2e-3, "Y = {}", c.y);
    }

    /// A throughput linear in λ is represented exactly: the node quadrature equals the 1-nm sum
    /// of r(λ) S(λ) τ(λ) computed directly.
    #[test]
    fn linear_throughput_is_exact() {
        let s = Spectrum::constant(1.0);
        let w = NodeWeights::new(&SpectralResponse::Cie1931, &s);
        let tau = |l: f32| 0.2 + (l - LAMBDA_MIN) / (LAMBDA_MAX - LAMBDA_MIN);
        let nodes = NodeSpectrum(std::array::from_fn(|g| {
            Vec4::from_array(std::array::from_fn(|i| tau(node_lambda(4 * g + i))))
        }));
        let c = w.apply(&nodes);
        let mut direct = Vec3::ZERO;
        for i in 0..=340 {
            let l = LAMBDA_MIN + i as f32;
            let tr = if i == 0 || i == 340 { 0.5 } else { 1.0 };
            direct += SpectralResponse::Cie1931.at(l) * tau(l) * tr;
        }
        assert!(
            (c - direct).abs().max_element() < 1e-4 * direct.max_element(),
            "{c} vs {direct}"
        );
    }
}
