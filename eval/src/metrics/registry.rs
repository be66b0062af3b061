//! The metric registry: every metric's name, direction and evaluation, for the harness and the
//! regression gate.

use turbid_core::Image;

use super::Encoding;
use super::angular::{angular_error_deg, mean_angular_error_map_deg};
use super::backscatter::{backscatter_relative_l2, veiling_light_relative_error};
use super::ciede2000::{PatchRect, mean_ciede2000, patch_ciede2000};
use super::psnr::psnr;
use super::reflectance::exposed_surface_pixels;
use super::ssim::{SsimParams, ssim};
use super::transmission::transmission_rmse;
use super::uciqe::{UciqeVariant, uciqe};
use super::uiqm::{UiqmVariant, uiqm};
use crate::EvalError;

/// Whether a larger or a smaller value of a metric is better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Larger is better (PSNR, SSIM, UIQM, UCIQE).
    HigherIsBetter,
    /// Smaller is better (errors and colour differences).
    LowerIsBetter,
}

impl Direction {
    /// `"higher"` or `"lower"`, the form reports and tolerance files use.
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::HigherIsBetter => "higher",
            Direction::LowerIsBetter => "lower",
        }
    }

    /// Whether `current` is worse than `baseline` by more than `tolerance` (≥ 0) in this direction.
    pub fn is_worse(self, baseline: f64, current: f64, tolerance: f64) -> bool {
        match self {
            Direction::HigherIsBetter => current < baseline - tolerance,
            Direction::LowerIsBetter => current > baseline + tolerance,
        }
    }
}

/// What a metric may need; each metric reads only its own fields and reports a missing one as
/// [`EvalError::MissingInput`]. Images are linear RGB (`R`, `G`, `B`).
#[derive(Clone, Copy, Debug, Default)]
pub struct MetricInputs<'a> {
    /// The image under test (an algorithm's output, e.g. the restored J).
    pub image: Option<&'a Image>,
    /// The ground truth for `image` (e.g. the `clean` layer).
    pub reference: Option<&'a Image>,
    /// A sequence frame's flicker-free truth: the same degraded frame under the flat mean sea
    /// surface (`NAME_flat.exr`'s `R,G,B`).
    pub flicker_free: Option<&'a Image>,
    /// An estimated transmission map (`R`, `G`, `B` or one channel).
    pub transmission_estimate: Option<&'a Image>,
    /// The true transmission (the `transmission` layer).
    pub transmission_truth: Option<&'a Image>,
    /// An estimated backscatter image.
    pub backscatter_estimate: Option<&'a Image>,
    /// The true backscatter (the `backscatter` layer).
    pub backscatter_truth: Option<&'a Image>,
    /// An estimated veiling light A (linear RGB).
    pub veiling_light_estimate: Option<[f64; 3]>,
    /// The true veiling light.
    pub veiling_light_truth: Option<[f64; 3]>,
    /// An estimated illuminant: one RGB vector ...
    pub illuminant_estimate: Option<[f64; 3]>,
    /// ... and the true one.
    pub illuminant_truth: Option<[f64; 3]>,
    /// A spatially varying illuminant estimate (an RGB image) ...
    pub illuminant_map_estimate: Option<&'a Image>,
    /// ... and the true one.
    pub illuminant_map_truth: Option<&'a Image>,
    /// Pixels to score (row-major, one per pixel) for the masked metrics; `None` scores all.
    pub mask: Option<&'a [bool]>,
    /// A colour checker's visible patches and reference colours, for
    /// [`Metric::CheckerCiede2000D65`] and [`Metric::CheckerGreyAngularError`].
    pub chart: Option<&'a super::checker::ChartPatches>,
    /// Colour-checker patches in `image` and `reference` for [`Metric::CheckerCiede2000`].
    pub patches: Option<&'a [PatchRect]>,
    /// The surface's reflectance under a white, uniform illuminant (the `albedo` layer), for
    /// [`Metric::ReflectancePsnr`] and [`Metric::ReflectanceCiede2000`].
    pub reflectance: Option<&'a Image>,
}

/// Every metric Turbid scores, by the name reports and the regression gate use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Metric {
    /// `psnr`: PSNR in dB of `image` vs `reference`, on sRGB-encoded values, data range 1.
    Psnr,
    /// `psnr_flicker_free`: PSNR in dB of `image` vs `flicker_free`, sRGB-encoded, data range 1:
    /// how close a sun-flicker removal comes to the frame without flicker (its other degradations,
    /// haze and colour, are in both and cancel).
    FlickerFreePsnr,
    /// `ssim`: mean over R, G, B of SSIM (Wang 2004) of `image` vs `reference`, sRGB-encoded, data range 1.
    Ssim,
    /// `ciede2000`: mean ΔE00 over the pixels of `image` vs `reference`.
    Ciede2000,
    /// `psnr_reflectance`: PSNR in dB, sRGB-encoded, data range 1, of `image` times one
    /// least-squares exposure vs `reflectance` over the `mask` pixels (all without a mask;
    /// [`super::reflectance`]).
    ReflectancePsnr,
    /// `ciede2000_reflectance`: mean ΔE00 of the same pixels.
    ReflectanceCiede2000,
    /// `checker_ciede2000`: mean over `patches` of the patch ΔE00 of `image` vs `reference`.
    CheckerCiede2000,
    /// `checker_ciede2000_d65`: mean ΔE00 of the chart's patches against their D65 reference
    /// CIELAB, exposure normalised on the grey patches ([`super::checker`]).
    CheckerCiede2000D65,
    /// `checker_grey_angular_error`: mean degrees between the grey patches and neutral.
    CheckerGreyAngularError,
    /// `angular_error`: degrees between `illuminant_estimate` and `illuminant_truth`.
    AngularError,
    /// `angular_error_map`: mean per-pixel degrees between the illuminant maps (masked).
    AngularErrorMap,
    /// `transmission_rmse`: RMSE over channels of the transmission estimate (masked).
    TransmissionRmse,
    /// `backscatter_rel_l2`: mean over channels of the backscatter relative L2 error (masked).
    BackscatterRelL2,
    /// `veiling_light_rel_error`: mean over channels of the veiling light relative error.
    VeilingLightRelError,
    /// `uiqm:paper` or `uiqm:funie` of `image`.
    Uiqm(UiqmVariant),
    /// `uciqe:paper` or `uciqe:jou` of `image`.
    Uciqe(UciqeVariant),
}

impl Metric {
    /// Every metric, in the order reports list them.
    pub const ALL: [Metric; 18] = [
        Metric::Psnr,
        Metric::FlickerFreePsnr,
        Metric::Ssim,
        Metric::Ciede2000,
        Metric::ReflectancePsnr,
        Metric::ReflectanceCiede2000,
        Metric::CheckerCiede2000,
        Metric::CheckerCiede2000D65,
        Metric::CheckerGreyAngularError,
        Metric::AngularError,
        Metric::AngularErrorMap,
        Metric::TransmissionRmse,
        Metric::BackscatterRelL2,
        Metric::VeilingLightRelError,
        Metric::Uiqm(UiqmVariant::Paper),
        Metric::Uiqm(UiqmVariant::Funie),
        Metric::Uciqe(UciqeVariant::Paper),
        Metric::Uciqe(UciqeVariant::Jou),
    ];

    /// The stable name (`"psnr"`, `"uiqm:funie"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Metric::Psnr => "psnr",
            Metric::FlickerFreePsnr => "psnr_flicker_free",
            Metric::Ssim => "ssim",
            Metric::Ciede2000 => "ciede2000",
            Metric::ReflectancePsnr => "psnr_reflectance",
            Metric::ReflectanceCiede2000 => "ciede2000_reflectance",
            Metric::CheckerCiede2000 => "checker_ciede2000",
            Metric::CheckerCiede2000D65 => "checker_ciede2000_d65",
            Metric::CheckerGreyAngularError => "checker_grey_angular_error",
            Metric::AngularError => "angular_error",
            Metric::AngularErrorMap => "angular_error_map",
            Metric::TransmissionRmse => "transmission_rmse",
            Metric::BackscatterRelL2 => "backscatter_rel_l2",
            Metric::VeilingLightRelError => "veiling_light_rel_error",
            Metric::Uiqm(UiqmVariant::Paper) => "uiqm:paper",
            Metric::Uiqm(UiqmVariant::Funie) => "uiqm:funie",
            Metric::Uciqe(UciqeVariant::Paper) => "uciqe:paper",
            Metric::Uciqe(UciqeVariant::Jou) => "uciqe:jou",
        }
    }

    /// The metric with this name.
    pub fn from_name(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether higher or lower is better.
    pub fn direction(self) -> Direction {
        match self {
            Metric::Psnr
            | Metric::FlickerFreePsnr
            | Metric::ReflectancePsnr
            | Metric::Ssim
            | Metric::Uiqm(_)
            | Metric::Uciqe(_) => Direction::HigherIsBetter,
            _ => Direction::LowerIsBetter,
        }
    }

    /// The unit of the value (`"dB"`, `"deg"`, `""` for unitless).
    pub fn unit(self) -> &'static str {
        match self {
            Metric::Psnr | Metric::FlickerFreePsnr | Metric::ReflectancePsnr => "dB",
            Metric::AngularError | Metric::AngularErrorMap | Metric::CheckerGreyAngularError => "deg",
            Metric::Ciede2000
            | Metric::ReflectanceCiede2000
            | Metric::CheckerCiede2000
            | Metric::CheckerCiede2000D65 => "ΔE00",
            _ => "",
        }
    }

    /// What a full-reference metric compares against, as the report's column titles say it:
    /// `J` (the clean layer), `ρ` (the reflectance), `flicker-free`, `chart`; `None` for the
    /// no-reference metrics and the estimate errors.
    pub fn reference(self) -> Option<&'static str> {
        match self {
            Metric::Psnr | Metric::Ssim | Metric::Ciede2000 => Some("J"),
            Metric::ReflectancePsnr | Metric::ReflectanceCiede2000 => Some("ρ"),
            Metric::FlickerFreePsnr => Some("flicker-free"),
            Metric::CheckerCiede2000 | Metric::CheckerCiede2000D65 | Metric::CheckerGreyAngularError => Some("chart"),
            _ => None,
        }
    }

    /// Whether the metric needs no ground truth (it scores `image` alone).
    pub fn is_no_reference(self) -> bool {
        matches!(self, Metric::Uiqm(_) | Metric::Uciqe(_))
    }

    /// Computes the metric's value from `inputs`.
    pub fn evaluate(self, inputs: &MetricInputs<'_>) -> Result<f64, EvalError> {
        fn need<'b>(metric: Metric, v: Option<&'b Image>, input: &'static str) -> Result<&'b Image, EvalError> {
            v.ok_or(EvalError::MissingInput {
                metric: metric.name().into(),
                input,
            })
        }
        let need = |v, input| need(self, v, input);
        let need3 = |v: Option<[f64; 3]>, input: &'static str| {
            v.ok_or(EvalError::MissingInput {
                metric: self.name().into(),
                input,
            })
        };
        match self {
            Metric::Psnr => psnr(
                need(inputs.image, "image")?,
                need(inputs.reference, "reference")?,
                Encoding::Srgb,
                1.0,
            ),
            Metric::FlickerFreePsnr => psnr(
                need(inputs.image, "image")?,
                need(inputs.flicker_free, "flicker_free")?,
                Encoding::Srgb,
                1.0,
            ),
            Metric::Ssim => Ok(ssim(
                need(inputs.image, "image")?,
                need(inputs.reference, "reference")?,
                Encoding::Srgb,
                &SsimParams::wang2004(1.0),
            )?
            .mean),
            Metric::Ciede2000 => mean_ciede2000(need(inputs.image, "image")?, need(inputs.reference, "reference")?),
            Metric::ReflectancePsnr | Metric::ReflectanceCiede2000 => {
                let image = need(inputs.image, "image")?;
                let all = vec![true; image.pixel_count()];
                let (a, b) = exposed_surface_pixels(
                    image,
                    need(inputs.reflectance, "reflectance")?,
                    inputs.mask.unwrap_or(&all),
                )?;
                if self == Metric::ReflectancePsnr {
                    psnr(&a, &b, Encoding::Srgb, 1.0)
                } else {
                    mean_ciede2000(&a, &b)
                }
            }
            Metric::CheckerCiede2000D65 | Metric::CheckerGreyAngularError => {
                let chart = inputs.chart.ok_or(EvalError::MissingInput {
                    metric: self.name().into(),
                    input: "chart",
                })?;
                let image = need(inputs.image, "image")?;
                if self == Metric::CheckerCiede2000D65 {
                    super::checker::checker_ciede2000_d65(image, chart)
                } else {
                    super::checker::checker_grey_angular_error(image, chart)
                }
            }
            Metric::CheckerCiede2000 => {
                let patches = inputs.patches.ok_or(EvalError::MissingInput {
                    metric: self.name().into(),
                    input: "patches",
                })?;
                let d = patch_ciede2000(
                    need(inputs.image, "image")?,
                    need(inputs.reference, "reference")?,
                    patches,
                )?;
                Ok(d.iter().sum::<f64>() / d.len() as f64)
            }
            Metric::AngularError => angular_error_deg(
                need3(inputs.illuminant_estimate, "illuminant_estimate")?,
                need3(inputs.illuminant_truth, "illuminant_truth")?,
            ),
            Metric::AngularErrorMap => mean_angular_error_map_deg(
                need(inputs.illuminant_map_estimate, "illuminant_map_estimate")?,
                need(inputs.illuminant_map_truth, "illuminant_map_truth")?,
                inputs.mask,
            ),
            Metric::TransmissionRmse => Ok(transmission_rmse(
                need(inputs.transmission_estimate, "transmission_estimate")?,
                need(inputs.transmission_truth, "transmission_truth")?,
                inputs.mask,
            )?
            .overall),
            Metric::BackscatterRelL2 => Ok(backscatter_relative_l2(
                need(inputs.backscatter_estimate, "backscatter_estimate")?,
                need(inputs.backscatter_truth, "backscatter_truth")?,
                inputs.mask,
            )?
            .mean),
            Metric::VeilingLightRelError => Ok(veiling_light_relative_error(
                need3(inputs.veiling_light_estimate, "veiling_light_estimate")?,
                need3(inputs.veiling_light_truth, "veiling_light_truth")?,
            )?
            .mean),
            Metric::Uiqm(v) => Ok(uiqm(need(inputs.image, "image")?, v)?.uiqm),
            Metric::Uciqe(v) => Ok(uciqe(need(inputs.image, "image")?, v)?.uciqe),
        }
    }
}

/// The scores of calibration methods that results files and the regression gate hold besides
/// the image [`Metric`]s (see [`super::calibration`]); all are errors, lower is better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CalibrationScore {
    /// `rms_px`: RMS reprojection error on the calibration views, pixels.
    RmsPx,
    /// `reprojection_px`: mean multi-depth re-projection error at one depth, pixels.
    ReprojectionPx,
    /// `parameter_abs_error`: |estimate − truth| of one camera parameter (its own unit).
    ParameterAbsError,
    /// `detection_rms_px`: RMS distance of detected target corners to the exact corner pixels.
    DetectionRmsPx,
}

impl CalibrationScore {
    /// Every calibration score.
    pub const ALL: [CalibrationScore; 4] = [
        CalibrationScore::RmsPx,
        CalibrationScore::ReprojectionPx,
        CalibrationScore::ParameterAbsError,
        CalibrationScore::DetectionRmsPx,
    ];

    /// The stable name.
    pub fn name(self) -> &'static str {
        match self {
            CalibrationScore::RmsPx => "rms_px",
            CalibrationScore::ReprojectionPx => "reprojection_px",
            CalibrationScore::ParameterAbsError => "parameter_abs_error",
            CalibrationScore::DetectionRmsPx => "detection_rms_px",
        }
    }

    /// The score of this name.
    pub fn from_name(name: &str) -> Option<CalibrationScore> {
        CalibrationScore::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Lower is better for every calibration score.
    pub fn direction(self) -> Direction {
        Direction::LowerIsBetter
    }
}

/// The direction of any score name a results file holds: an image [`Metric`] or a
/// [`CalibrationScore`]; `None` for an unknown name.
pub fn direction_of(name: &str) -> Option<Direction> {
    Metric::from_name(name)
        .map(Metric::direction)
        .or_else(|| CalibrationScore::from_name(name).map(CalibrationScore::direction))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for m in Metric::ALL {
            assert_eq!(Metric::from_name(m.name()), Some(m));
        }
        let mut names: Vec<_> = Metric::ALL.iter().map(|m| m.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Metric::ALL.len());
        assert_eq!(Metric::from_name("uiqm"), None);
        for c in CalibrationScore::ALL {
            assert_eq!(CalibrationScore::from_name(c.name()), Some(c));
            assert_eq!(Metric::from_name(c.name()), None, "{} is both", c.name());
        }
        assert_eq!(direction_of("psnr"), Some(Direction::HigherIsBetter));
        assert_eq!(direction_of("reprojection_px"), Some(Direction::LowerIsBetter));
        assert_eq!(direction_of("seconds"), None);
    }

    #[test]
    fn directions_and_the_worse_test() {
        assert_eq!(Metric::Psnr.direction(), Direction::HigherIsBetter);
        assert_eq!(Metric::Ciede2000.direction(), Direction::LowerIsBetter);
        assert!(Direction::HigherIsBetter.is_worse(30.0, 29.0, 0.5));
        assert!(!Direction::HigherIsBetter.is_worse(30.0, 29.6, 0.5));
        assert!(Direction::LowerIsBetter.is_worse(1.0, 1.2, 0.1));
        assert!(!Direction::LowerIsBetter.is_worse(1.0, 0.5, 0.0));
    }

    #[test]
    fn missing_inputs_are_named() {
        let e = Metric::TransmissionRmse.evaluate(&MetricInputs::default()).unwrap_err();
        assert_eq!(
            e,
            EvalError::MissingInput {
                metric: "transmission_rmse".into(),
                input: "transmission_estimate"
            }
        );
    }
}
