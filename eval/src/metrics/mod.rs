//! The metrics, one per module, and the [`Metric`] registry.
//!
//! | module | metric | reference |
//! |---|---|---|
//! | [`psnr`] | peak signal-to-noise ratio | 10 log10(R² / MSE) |
//! | [`ssim`] | structural similarity | Wang, Bovik, Sheikh, Simoncelli 2004 |
//! | [`ciede2000`] | ΔE00, image mean and per colour-checker patch | Sharma, Wu, Dalal 2005 |
//! | [`angular`] | angular error of an illuminant estimate | Hordley & Finlayson 2006 |
//! | [`transmission`] | RMSE of a transmission map | — |
//! | [`backscatter`] | relative L2 error of backscatter / veiling light | — |
//! | [`uiqm`] | UIQM (paper and FUnIE-GAN variants) | Panetta, Gao, Agaian 2016 |
//! | [`uciqe`] | UCIQE (paper and JOU-UIP variants) | Yang & Sowmya 2015 |
//! | [`reflectance`] | PSNR and ΔE00 against the reflectance ρ after one exposure scalar | — |
//! | [`calibration`] | reprojection RMS, parameter errors, ray angle, multi-depth re-projection | issue 6 |

pub mod angular;
pub mod backscatter;
pub mod calibration;
pub mod checker;
pub mod ciede2000;
pub mod color;
pub mod psnr;
pub mod reflectance;
mod registry;
pub mod ssim;
pub mod transmission;
pub mod uciqe;
pub mod uiqm;

pub use registry::{CalibrationScore, Direction, Metric, MetricInputs, direction_of};

use turbid_core::Image;
use turbid_core::color::{quantize_u8, srgb_encode};

use crate::EvalError;

/// Which values of an image a metric scores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// The linear samples as stored.
    Linear,
    /// The sRGB-encoded values in [0, 1] (IEC 61966-2-1 curve of [`turbid_core::color::srgb_encode`];
    /// linear values outside [0, 1] are clamped first), not quantised.
    Srgb,
    /// The 8-bit sRGB code values a camera or PNG would store, as `k / 255` in [0, 1]
    /// (encoded, clamped, rounded to nearest).
    Srgb8,
}

impl Encoding {
    /// Applies the encoding to one linear sample.
    #[inline]
    pub fn apply(self, linear: f32) -> f64 {
        match self {
            Encoding::Linear => linear as f64,
            Encoding::Srgb => srgb_encode(linear) as f64,
            Encoding::Srgb8 => quantize_u8(srgb_encode(linear)) as f64 / 255.0,
        }
    }
}

/// The `R`, `G`, `B` planes of an image, encoded, as `f64`; errors on a missing channel, an empty
/// image or a non-finite sample.
pub(crate) fn rgb_planes(img: &Image, encoding: Encoding, what: &str) -> Result<[Vec<f64>; 3], EvalError> {
    check_nonempty(img, what)?;
    let mut out: [Vec<f64>; 3] = Default::default();
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        let plane = img
            .plane(name)
            .ok_or_else(|| EvalError::MissingChannel(format!("{what} has no channel '{name}'")))?;
        check_finite(plane, what)?;
        out[c] = plane.iter().map(|&v| encoding.apply(v)).collect();
    }
    Ok(out)
}

/// The `R`, `G`, `B` planes of an image as 8-bit sRGB code values (0..=255), as `f64`.
pub(crate) fn rgb_planes_srgb8(img: &Image, what: &str) -> Result<[Vec<f64>; 3], EvalError> {
    let mut p = rgb_planes(img, Encoding::Srgb8, what)?;
    for plane in &mut p {
        for v in plane.iter_mut() {
            *v = (*v * 255.0).round();
        }
    }
    Ok(p)
}

pub(crate) fn check_nonempty(img: &Image, what: &str) -> Result<(), EvalError> {
    if img.width() == 0 || img.height() == 0 {
        return Err(EvalError::Empty(format!("{what} is {}x{}", img.width(), img.height())));
    }
    Ok(())
}

pub(crate) fn check_finite(v: &[f32], what: &str) -> Result<(), EvalError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(EvalError::NonFinite(format!("{what}: sample {i} is {}", v[i]))),
        None => Ok(()),
    }
}

pub(crate) fn check_same_size(a: &Image, b: &Image, what: &str) -> Result<(), EvalError> {
    if a.width() != b.width() || a.height() != b.height() {
        return Err(EvalError::SizeMismatch(format!(
            "{what}: {}x{} vs {}x{}",
            a.width(),
            a.height(),
            b.width(),
            b.height()
        )));
    }
    Ok(())
}

pub(crate) fn check_mask(mask: Option<&[bool]>, len: usize, what: &str) -> Result<(), EvalError> {
    if let Some(m) = mask {
        if m.len() != len {
            return Err(EvalError::SizeMismatch(format!(
                "{what}: mask has {} entries, the image {len} pixels",
                m.len()
            )));
        }
        if !m.iter().any(|&x| x) {
            return Err(EvalError::Empty(format!("{what}: the mask selects no pixel")));
        }
    }
    Ok(())
}

/// Whether pixel `i` is selected by an optional mask (no mask selects every pixel).
#[inline]
pub(crate) fn selected(mask: Option<&[bool]>, i: usize) -> bool {
    mask.is_none_or(|m| m[i])
}

#[cfg(test)]
mod tests {
    use super::*;
    use turbid_core::color::srgb_decode;

    #[test]
    fn every_8bit_code_survives_decode_then_srgb8() {
        // A PNG read by turbid-core is decoded to linear f32; Srgb8 must give back its codes.
        for k in 0..=255u8 {
            let v = Encoding::Srgb8.apply(srgb_decode(k as f32 / 255.0));
            assert_eq!(v, k as f64 / 255.0, "code {k}");
        }
    }
}
