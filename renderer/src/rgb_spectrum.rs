//! Lifting linear-sRGB reflectances (textures, albedo colours) to reflectance spectra.
//!
//! Method: Mallett & Yuksel 2019, "Spectral Primary Decomposition for Rendering with sRGB
//! Reflectance" (EGSR). A reflectance (r, g, b) becomes ρ(λ) = r b_r(λ) + g b_g(λ) + b b_b(λ)
//! with three non-negative basis spectra that sum to 1 at every wavelength, so ρ ∈ [0, 1] for any
//! rgb ∈ [0, 1]³ (energy conserving: no reflectance above 1), and each basis seen under D65 has
//! the colour of its sRGB primary, so the lift round-trips. The basis
//! (`renderer/data/srgb_basis.csv`, 5 nm) was computed by `renderer/tools/srgb_basis.py` from the
//! CIE tables as the smoothest basis meeting those constraints.

use std::sync::OnceLock;

use glam::{Vec3, Vec4};

use crate::spectrum::{LAMBDA_MIN, SampledSpectrum, SampledWavelengths};

const BASIS_CSV: &str = include_str!("../data/srgb_basis.csv");
const STEP_NM: f32 = 5.0;

fn basis() -> &'static [Vec3] {
    static BASIS: OnceLock<Vec<Vec3>> = OnceLock::new();
    BASIS.get_or_init(|| {
        crate::tables::rows(BASIS_CSV)
            .map(|r| Vec3::new(r[1] as f32, r[2] as f32, r[3] as f32))
            .collect()
    })
}

/// (b_r, b_g, b_b) at `lambda` nm, linearly interpolated, clamped to the table's ends.
#[inline]
pub fn basis_at(lambda: f32) -> Vec3 {
    basis_in(basis(), lambda)
}

/// [`basis_at`] in the table `b` (looked up once for several wavelengths).
#[inline(always)]
fn basis_in(b: &[Vec3], lambda: f32) -> Vec3 {
    let x = ((lambda - LAMBDA_MIN) / STEP_NM).max(0.0);
    let i = (x as usize).min(b.len() - 2);
    let f = (x - i as f32).min(1.0);
    b[i] * (1.0 - f) + b[i + 1] * f
}

/// ρ(λ) of the linear-sRGB reflectance `rgb` (components clamped to [0, 1]).
#[inline]
pub fn reflectance(rgb: Vec3, lambda: f32) -> f32 {
    rgb.clamp(Vec3::ZERO, Vec3::ONE).dot(basis_at(lambda))
}

/// The basis at the four wavelengths of a path, precomputed once per path.
#[derive(Clone, Copy, Debug)]
pub struct RgbBasis {
    r: Vec4,
    g: Vec4,
    b: Vec4,
}

impl RgbBasis {
    /// The basis at `wl`.
    #[inline]
    pub fn new(wl: &SampledWavelengths) -> Self {
        let b = basis();
        let v: [Vec3; 4] = std::array::from_fn(|i| basis_in(b, wl.lambda[i]));
        Self {
            r: Vec4::new(v[0].x, v[1].x, v[2].x, v[3].x),
            g: Vec4::new(v[0].y, v[1].y, v[2].y, v[3].y),
            b: Vec4::new(v[0].z, v[1].z, v[2].z, v[3].z),
        }
    }

    /// ρ at the path's wavelengths for a linear-sRGB reflectance.
    #[inline]
    pub fn reflectance(&self, rgb: Vec3) -> SampledSpectrum {
        let c = rgb.clamp(Vec3::ZERO, Vec3::ONE);
        self.r * c.x + self.g * c.y + self.b * c.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cie;
    use crate::illuminant;

    /// Linear sRGB of a reflectance under D65, by quadrature at 1 nm.
    fn srgb_under_d65(rgb: Vec3) -> Vec3 {
        let d65 = illuminant::d65();
        let (mut xyz, mut yw) = (Vec3::ZERO, 0.0);
        let mut l = crate::spectrum::LAMBDA_MIN;
        while l <= crate::spectrum::LAMBDA_MAX {
            let e = d65.eval(l);
            xyz += cie::xyz_bar(l) * e * reflectance(rgb, l);
            yw += cie::xyz_bar(l).y * e;
            l += 1.0;
        }
        turbid_core::color::xyz_to_linear_srgb(xyz / yw)
    }

    #[test]
    fn lifted_reflectances_round_trip_under_d65() {
        for rgb in [
            Vec3::ONE,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.2, 0.5, 0.8),
            Vec3::new(0.9, 0.6, 0.1),
            Vec3::splat(0.18),
        ] {
            let back = srgb_under_d65(rgb);
            assert!((back - rgb).abs().max_element() < 3e-3, "{rgb:?} -> {back:?}");
        }
    }

    #[test]
    fn lifted_reflectances_never_exceed_one_or_go_negative() {
        let mut l = LAMBDA_MIN;
        while l <= crate::spectrum::LAMBDA_MAX {
            let b = basis_at(l);
            assert!(
                b.min_element() >= 0.0 && (b.x + b.y + b.z - 1.0).abs() < 1e-5,
                "{l} {b:?}"
            );
            assert!(reflectance(Vec3::ONE, l) <= 1.0 + 1e-6);
            l += 0.5;
        }
    }
}
