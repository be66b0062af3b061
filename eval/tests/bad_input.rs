//! Every metric answers bad input with an error, never a panic.

use turbid_core::Image;
use turbid_eval::metrics::angular::mean_angular_error_map_deg;
use turbid_eval::metrics::backscatter::{backscatter_relative_l2, veiling_light_relative_error};
use turbid_eval::metrics::checker::ChartPatches;
use turbid_eval::metrics::ciede2000::{PatchRect, mean_ciede2000, patch_ciede2000, patch_ciede2000_lab};
use turbid_eval::metrics::psnr::{psnr, psnr_slices};
use turbid_eval::metrics::ssim::{SsimParams, ssim, ssim_plane};
use turbid_eval::metrics::transmission::{rmse_masked, transmission_rmse};
use turbid_eval::metrics::uciqe::{UciqeVariant, uciqe, uciqe_jou_from_lab8};
use turbid_eval::metrics::uiqm::{UiqmVariant, uiqm};
use turbid_eval::{Encoding, EvalError, Metric, MetricInputs};

fn grey(w: usize, h: usize, v: f32) -> Image {
    Image::from_interleaved_rgb(w, h, &vec![v; 3 * w * h]).unwrap()
}

#[test]
fn size_mismatch() {
    let (a, b) = (grey(16, 16, 0.5), grey(16, 15, 0.5));
    let is_mismatch = |e: EvalError| matches!(e, EvalError::SizeMismatch(_));
    assert!(is_mismatch(psnr(&a, &b, Encoding::Srgb, 1.0).unwrap_err()));
    assert!(is_mismatch(
        ssim(&a, &b, Encoding::Srgb, &SsimParams::wang2004(1.0)).unwrap_err()
    ));
    assert!(is_mismatch(mean_ciede2000(&a, &b).unwrap_err()));
    assert!(is_mismatch(transmission_rmse(&a, &b, None).unwrap_err()));
    assert!(is_mismatch(backscatter_relative_l2(&a, &b, None).unwrap_err()));
    assert!(is_mismatch(mean_angular_error_map_deg(&a, &b, None).unwrap_err()));
    assert!(is_mismatch(psnr_slices(&[0.0; 3], &[0.0; 4], 1.0).unwrap_err()));
    assert!(is_mismatch(
        ssim_plane(&[0.0; 3], &[0.0; 3], 2, 2, &SsimParams::wang2004(1.0)).unwrap_err()
    ));
    assert!(is_mismatch(
        rmse_masked(&[0.0; 3], &[0.0; 3], Some(&[true; 2])).unwrap_err()
    ));
    assert!(is_mismatch(uciqe_jou_from_lab8(&[1, 2], &[1], &[1, 2]).unwrap_err()));
    let p = [PatchRect {
        x: 0,
        y: 0,
        width: 2,
        height: 2,
    }];
    assert!(is_mismatch(patch_ciede2000_lab(&a, &p, &[]).unwrap_err()));
}

#[test]
fn empty_images() {
    let e = Image::new(0, 0, &["R", "G", "B"]);
    let is_empty = |r: EvalError| matches!(r, EvalError::Empty(_));
    assert!(is_empty(psnr(&e, &e, Encoding::Linear, 1.0).unwrap_err()));
    assert!(is_empty(
        ssim(&e, &e, Encoding::Linear, &SsimParams::wang2004(1.0)).unwrap_err()
    ));
    assert!(is_empty(mean_ciede2000(&e, &e).unwrap_err()));
    assert!(is_empty(uiqm(&e, UiqmVariant::Paper).unwrap_err()));
    assert!(is_empty(uciqe(&e, UciqeVariant::Jou).unwrap_err()));
    assert!(is_empty(uciqe(&e, UciqeVariant::Paper).unwrap_err()));
    assert!(is_empty(psnr_slices(&[], &[], 1.0).unwrap_err()));
    assert!(is_empty(rmse_masked(&[], &[], None).unwrap_err()));
}

#[test]
fn nan_samples() {
    let a = grey(16, 16, 0.5);
    let mut b = a.clone();
    b.set(3, 4, 1, f32::NAN);
    let is_nan = |r: EvalError| matches!(r, EvalError::NonFinite(_));
    assert!(is_nan(psnr(&a, &b, Encoding::Srgb, 1.0).unwrap_err()));
    assert!(is_nan(
        ssim(&a, &b, Encoding::Srgb, &SsimParams::wang2004(1.0)).unwrap_err()
    ));
    assert!(is_nan(mean_ciede2000(&a, &b).unwrap_err()));
    assert!(is_nan(uiqm(&b, UiqmVariant::Funie).unwrap_err()));
    assert!(is_nan(uciqe(&b, UciqeVariant::Paper).unwrap_err()));
    assert!(is_nan(uciqe(&b, UciqeVariant::Jou).unwrap_err()));
    assert!(is_nan(transmission_rmse(&a, &b, None).unwrap_err()));
    assert!(is_nan(backscatter_relative_l2(&b, &a, None).unwrap_err()));
    assert!(is_nan(
        veiling_light_relative_error([f64::NAN, 0.0, 0.0], [1.0; 3]).unwrap_err()
    ));
}

#[test]
fn too_small_missing_channels_and_bad_parameters() {
    let small = grey(10, 10, 0.5);
    assert!(matches!(
        ssim(&small, &small, Encoding::Srgb, &SsimParams::wang2004(1.0)),
        Err(EvalError::TooSmall(_))
    ));
    assert!(matches!(
        uiqm(&grey(9, 20, 0.5), UiqmVariant::Funie),
        Err(EvalError::TooSmall(_))
    ));
    let a = grey(16, 16, 0.5);
    assert!(matches!(
        psnr(&a, &a, Encoding::Srgb, 0.0),
        Err(EvalError::InvalidParameter(_))
    ));
    assert!(matches!(
        ssim(&a, &a, Encoding::Srgb, &SsimParams::wang2004(-1.0)),
        Err(EvalError::InvalidParameter(_))
    ));
    let outside = [PatchRect {
        x: 10,
        y: 10,
        width: 8,
        height: 2,
    }];
    assert!(matches!(
        patch_ciede2000(&a, &a, &outside),
        Err(EvalError::InvalidParameter(_))
    ));
    let mono = Image::new(16, 16, &["Y"]);
    assert!(matches!(
        uiqm(&mono, UiqmVariant::Paper),
        Err(EvalError::MissingChannel(_))
    ));
    // Two channels that are neither R, G, B nor a single plane.
    let two = Image::new(16, 16, &["t1", "t2"]);
    assert!(matches!(
        transmission_rmse(&two, &a, None),
        Err(EvalError::MissingChannel(_))
    ));
    // A zero truth makes a relative error undefined.
    assert!(matches!(
        backscatter_relative_l2(&a, &grey(16, 16, 0.0), None),
        Err(EvalError::InvalidParameter(_))
    ));
    assert!(matches!(
        backscatter_relative_l2(&a, &a, Some(&[false; 256])),
        Err(EvalError::Empty(_))
    ));
}

#[test]
fn registry_evaluates_each_metric_from_its_inputs() {
    let a = grey(16, 16, 0.5);
    let b = grey(16, 16, 0.25);
    // Not proportional to `a` (an exposure would make it exact: infinite PSNR).
    let mut rho = grey(16, 16, 0.25);
    rho.plane_at_mut(0)[0] = 0.9;
    let patches = [PatchRect {
        x: 2,
        y: 2,
        width: 4,
        height: 4,
    }];
    // A grey patch (white 9.5's place) and a coloured one, both over the uniform grey image.
    let chart = ChartPatches {
        rects: vec![patches[0]; 2],
        ids: vec![19, 1],
        srgb_d65: vec![[0.25; 3], [0.25, 0.2, 0.1]],
    };
    let inputs = MetricInputs {
        image: Some(&a),
        reference: Some(&b),
        flicker_free: Some(&b),
        transmission_estimate: Some(&a),
        transmission_truth: Some(&b),
        backscatter_estimate: Some(&a),
        backscatter_truth: Some(&b),
        veiling_light_estimate: Some([0.5; 3]),
        veiling_light_truth: Some([0.25; 3]),
        illuminant_estimate: Some([1.0, 1.0, 0.0]),
        illuminant_truth: Some([1.0, 0.0, 0.0]),
        illuminant_map_estimate: Some(&a),
        illuminant_map_truth: Some(&b),
        mask: None,
        chart: Some(&chart),
        patches: Some(&patches),
        reflectance: Some(&rho),
    };
    for m in Metric::ALL {
        let v = m.evaluate(&inputs).unwrap_or_else(|e| panic!("{}: {e}", m.name()));
        assert!(v.is_finite(), "{}: {v}", m.name());
    }
    // Values that follow by hand: transmission RMSE 0.25, backscatter and veiling light relative
    // error 1 (double the truth), angular error 45°, grey images map to grey (ΔE00 = ΔL only).
    let v = |m: Metric| m.evaluate(&inputs).unwrap();
    assert!((v(Metric::TransmissionRmse) - 0.25).abs() < 1e-7);
    assert!((v(Metric::BackscatterRelL2) - 1.0).abs() < 1e-6);
    assert!((v(Metric::VeilingLightRelError) - 1.0).abs() < 1e-12);
    assert!((v(Metric::AngularError) - 45.0).abs() < 1e-9);
    assert!(v(Metric::AngularErrorMap).abs() < 1e-3);
    assert!((v(Metric::Ciede2000) - v(Metric::CheckerCiede2000)).abs() < 1e-9);
    assert_eq!(v(Metric::FlickerFreePsnr), v(Metric::Psnr));
    // The grey image is neutral (0°); scaled to the grey reference it matches that patch exactly,
    // so the mean ΔE00 is half the coloured patch's ΔE00 against grey.
    assert!(v(Metric::CheckerGreyAngularError).abs() < 1e-4);
    let lab = turbid_eval::metrics::color::linear_rgb_to_lab;
    let half = 0.5 * turbid_eval::metrics::ciede2000::ciede2000(lab([0.25; 3]), lab([0.25, 0.2, 0.1]));
    assert!(
        (v(Metric::CheckerCiede2000D65) - half).abs() < 1e-4,
        "{}",
        v(Metric::CheckerCiede2000D65)
    );
}
