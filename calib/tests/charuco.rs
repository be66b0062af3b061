//! Coded-board detection on synthetic images made by exact ray casting through core's camera:
//! whole and partial views, an underwater look, failure in turbid water, Zhang's method on
//! partial views that each see a different subset of the corners, and boards of OpenCV's
//! dictionaries (4 × 4 to 6 × 6 bits), which are decoded with their own bit count.

mod common;

use common::{Look, render_pattern};
use glam::{DVec2, DVec3};
use turbid_calib::charuco::detect_charuco;
use turbid_calib::detect::{DetectOptions, DetectionFailure};
use turbid_calib::target::{CharucoBoard, Dictionary, Target};
use turbid_calib::{BoardPose, Model, zhang};
use turbid_core::camera::{BrownConrady, Camera, Lens};

fn camera() -> Camera {
    Camera::pinhole_from_fov(320, 240, 60f64.to_radians())
        .unwrap()
        .with_lens(Lens::BrownConrady(BrownConrady::new(-0.08, 0.01, 0.0, 0.0, 0.0)))
}

fn board() -> CharucoBoard {
    CharucoBoard::new(6, 5, 0.04, 0.028).unwrap()
}

fn pattern(b: CharucoBoard) -> impl Fn(f64, f64) -> Option<f32> {
    let t = Target::Charuco(b);
    let (x1, y1) = (b.squares_x as f64 * b.square_m, b.squares_y as f64 * b.square_m);
    move |x, y| (x > -0.01 && y > -0.01 && x < x1 + 0.01 && y < y1 + 0.01).then(|| t.reflectance_at(x, y))
}

fn clear() -> Look {
    Look {
        dark: [0.05; 3],
        light: [0.9; 3],
        background: [0.3; 3],
        blur_sigma: 0.0,
        noise: 0.0,
    }
}

/// (number of corners, max error px) of one view, checking every corner against the truth.
fn check(cam: &Camera, pose: &BoardPose, look: &Look, seed: u64) -> (usize, f64, usize) {
    check_board(board(), cam, pose, look, seed)
}

fn check_board(b: CharucoBoard, cam: &Camera, pose: &BoardPose, look: &Look, seed: u64) -> (usize, f64, usize) {
    let img = render_pattern(cam, pose, &pattern(b), look, seed);
    let d = detect_charuco(&img, &b, &DetectOptions::default()).unwrap();
    let mut worst: f64 = 0.0;
    for (id, p) in &d.corners {
        let t = cam.project(pose.transform_point(b.corner_point(*id)), 550.0).unwrap();
        worst = worst.max((*p - t).length());
    }
    (d.corners.len(), worst, d.markers.len())
}

fn whole() -> BoardPose {
    BoardPose {
        rotation: DVec3::new(0.3, -0.35, 0.1),
        translation: DVec3::new(-0.12, -0.1, 0.45),
    }
}

#[test]
fn whole_board_all_corners_identified_within_a_tenth_of_a_pixel() {
    let (n, e, m) = check(&camera(), &whole(), &clear(), 1);
    eprintln!("whole board, clear: {n}/20 corners, {m}/15 markers, max error {e:.4} px");
    assert_eq!(n, 20);
    assert!(e < 0.1, "{e}");
    let look = Look {
        dark: [0.02, 0.12, 0.18],
        light: [0.08, 0.38, 0.45],
        background: [0.05, 0.25, 0.3],
        blur_sigma: 0.7,
        noise: 0.01,
    };
    let (n, e, m) = check(&camera(), &whole(), &look, 2);
    eprintln!("whole board, underwater look: {n}/20 corners, {m}/15 markers, max error {e:.4} px");
    assert!(n >= 16, "{n}");
    // Noise-limited: 1 % noise on a contrast of 0.3.
    assert!(e < 0.15, "{e}");
}

#[test]
fn boards_of_opencv_dictionaries_are_decoded_with_their_bit_count() {
    let look = Look {
        dark: [0.02, 0.12, 0.18],
        light: [0.08, 0.38, 0.45],
        background: [0.05, 0.25, 0.3],
        blur_sigma: 0.7,
        noise: 0.01,
    };
    // A 640 × 480 view: 8 × 8 cells of a 6 × 6-bit marker need ≥ 3 px each. Pinhole, so that
    // the renders are quick (the lens is exercised by the tests above).
    let cam = Camera::pinhole_from_fov(640, 480, 60f64.to_radians()).unwrap();
    for (k, name) in ["DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_APRILTAG_36h11"]
        .iter()
        .enumerate()
    {
        let d = Dictionary::from_name(name).unwrap();
        let b = CharucoBoard::with_dictionary(6, 5, 0.04, 0.03, d).unwrap();
        let (n, e, m) = check_board(b, &cam, &whole(), &clear(), 20 + k as u64);
        eprintln!("{name}, clear: {n}/20 corners, {m}/15 markers, max error {e:.4} px");
        assert_eq!((n, m), (20, 15), "{name}");
        assert!(e < 0.1, "{name}: {e}");
        let (n, e, m) = check_board(b, &cam, &whole(), &look, 30 + k as u64);
        eprintln!("{name}, underwater look: {n}/20 corners, {m}/15 markers, max error {e:.4} px");
        assert!(n >= 16, "{name}: {n}");
        assert!(e < 0.15, "{name}: {e}");
        // Read as Turbid's own dictionary, the 4 x 4 board gives no usable detection (a stray
        // marker may decode within 2 bits, but not enough to identify 4 corners).
        if k > 0 {
            continue;
        }
        let img = render_pattern(&cam, &whole(), &pattern(b), &clear(), 40 + k as u64);
        let other = CharucoBoard {
            dictionary: Dictionary::TURBID_4X4,
            ..b
        };
        let r = detect_charuco(&img, &other, &DetectOptions::default());
        eprintln!("{name} read as turbid-4x4: {:?}", r.as_ref().map(|d| d.markers.len()));
        assert!(r.is_err() || r.is_ok_and(|d| d.markers.len() <= 1), "{name}");
    }
}

/// Views that each cut the board with the image border: each sees a different subset.
fn partial_poses() -> Vec<BoardPose> {
    (0..6)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 6.0;
            BoardPose {
                rotation: DVec3::new(0.35 * a.cos(), 0.35 * a.sin(), 0.2 * (a * 2.0).sin()),
                translation: DVec3::new(-0.12 + 0.2 * a.cos(), -0.1 + 0.15 * a.sin(), 0.4),
            }
        })
        .collect()
}

#[test]
fn partial_views_are_identified_and_calibrate_with_zhang() {
    let cam = camera();
    let b = board();
    let mut views = Vec::new();
    let mut subsets = Vec::new();
    for (k, pose) in partial_poses().iter().enumerate() {
        let img = render_pattern(&cam, pose, &pattern(b), &clear(), 10 + k as u64);
        let d = detect_charuco(&img, &b, &DetectOptions::default()).unwrap();
        for (id, p) in &d.corners {
            let t = cam.project(pose.transform_point(b.corner_point(*id)), 550.0).unwrap();
            assert!((*p - t).length() < 0.1, "view {k} corner {id}: {p:?} vs {t:?}");
        }
        let ids: Vec<usize> = d.corners.iter().map(|c| c.0).collect();
        eprintln!("partial view {k}: {} corners {ids:?}", ids.len());
        assert!(ids.len() >= 6 && ids.len() < 20, "view {k}: {} corners", ids.len());
        subsets.push(ids);
        views.push(d.view(&b));
    }
    assert!(subsets.windows(2).any(|w| w[0] != w[1]));
    let cal = zhang::calibrate(&views, 320, 240, Model::BrownConradyNoK3).unwrap();
    let fx = cal.camera.intrinsics.fx;
    eprintln!(
        "Zhang on partial views: rms {:.4} px, fx {fx:.3} (truth {:.3})",
        cal.rms_px, cam.intrinsics.fx
    );
    assert!(cal.rms_px < 0.1);
    assert!((fx / cam.intrinsics.fx - 1.0).abs() < 0.01);
}

#[test]
fn turbid_water_and_a_blank_image_report_failure() {
    let turbid = Look {
        dark: [0.30, 0.35, 0.36],
        light: [0.31, 0.36, 0.37],
        background: [0.305; 3],
        blur_sigma: 2.0,
        noise: 0.02,
    };
    let img = render_pattern(&camera(), &whole(), &pattern(board()), &turbid, 3);
    let r = detect_charuco(&img, &board(), &DetectOptions::default());
    eprintln!("turbid: {r:?}");
    assert!(matches!(
        r,
        Err(DetectionFailure::NoMarkers { .. }) | Err(DetectionFailure::TooFewCorners { .. })
    ));
    let far = BoardPose {
        rotation: DVec3::ZERO,
        translation: DVec3::new(2.0, 0.0, 0.5),
    };
    let img = render_pattern(&camera(), &far, &pattern(board()), &clear(), 4);
    assert!(matches!(
        detect_charuco(&img, &board(), &DetectOptions::default()),
        Err(DetectionFailure::NoContrast) | Err(DetectionFailure::NoMarkers { .. })
    ));
    let _ = DVec2::ZERO;
}
