//! Target detection on images rendered by Turbid itself, scored against the dataset truth
//! (turbid-core's exact forward projection through the flat port at 550 nm): every detected
//! point within 0.1 px of its projected truth in clear water; in very turbid water the
//! detectors report failure rather than wrong points.
//!
//! The frames come from the shipped presets (scenes/datasets/calib-{charuco,circles,flatport}.toml),
//! rendered small (their own resolution, 64–96 spp; the clear-water images are nearly noise-free:
//! direct light from a point source on a Lambertian board).

use std::path::Path;

use turbid_calib::charuco::detect_charuco;
use turbid_calib::circles::detect_circle_grid;
use turbid_calib::detect::{DetectOptions, detect_checkerboard};
use turbid_calib::target::{Checkerboard, Target};
use turbid_core::Image;
use turbid_render::build::build_scene;
use turbid_render::dataset::DatasetPlan;
use turbid_render::dataset::truth::{CornerTruth, board_corners};
use turbid_render::description::SpectrumSpec;
use turbid_render::integrator::IntegratorSettings;
use turbid_render::render::{RenderOptions, render};

/// Samples per pixel of the clear-water frames. The renderer's pixel estimate of an edge's
/// coverage p has a Monte Carlo σ of √(p(1 − p)/spp) (0.125 at 16 spp), which moves a corner
/// fitted over a few edge pixels by several hundredths of a pixel: 64 spp keep the worst of a
/// few dozen corners below 0.1 px.
const SPP: u32 = 64;

struct Rendered {
    image: Image,
    truth: Vec<CornerTruth>,
    target: turbid_render::dataset::spec::TargetSection,
}

/// Frame `index` of preset `name`, at `spp`, optionally in turbid water (absorption,
/// scattering, 1/m).
fn frame(name: &str, index: u64, spp: u32, turbid: Option<(f32, f32)>) -> Rendered {
    let spec = format!("{}/scenes/datasets/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let plan = DatasetPlan::load(Path::new(&spec)).unwrap();
    let target = plan.spec.target.clone().unwrap();
    let mut frame = plan.frame(index);
    frame.description.render.spp = spp;
    if let Some((a, b)) = turbid {
        frame.description.water.absorption = Some(SpectrumSpec::Constant(a));
        frame.description.water.scattering = Some(SpectrumSpec::Constant(b));
    }
    let scene = build_scene(&frame.description, &plan.scene_path).unwrap();
    let options = RenderOptions {
        spp,
        seed: frame.description.render.seed,
        threads: None,
        integrator: IntegratorSettings {
            max_depth: if turbid.is_some() { 3 } else { 1 },
            rr_depth: 8,
            equiangular: turbid.is_some(),
            ..Default::default()
        },
        progress: false,
        target_noise: None,
        backscatter_kernel: None,
    };
    let image = render(&scene, &options).unwrap().image;
    let truth = board_corners(&target, &scene.camera, &scene.pose);
    Rendered { image, truth, target }
}

fn pixel(t: &CornerTruth) -> [f64; 2] {
    t.pixel.expect("the truth projects")
}

#[test]
fn coded_board_corners_within_a_tenth_of_a_pixel_in_clear_water_and_failure_when_turbid() {
    let Some(Target::Charuco(board)) = frame("calib-charuco", 0, 1, None).target.target() else {
        panic!("calib-charuco is a coded board");
    };
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for index in [0, 3] {
        let r = frame("calib-charuco", index, SPP, None);
        let d = detect_charuco(&r.image, &board, &DetectOptions::default()).unwrap();
        for (id, p) in &d.corners {
            let t = pixel(&r.truth[*id]);
            let e = ((p.x - t[0]).powi(2) + (p.y - t[1]).powi(2)).sqrt();
            assert!(
                e < 0.1,
                "frame {index} corner {id}: detected {p:?}, truth {t:?}, {e:.3} px"
            );
            worst = worst.max(e);
        }
        count += d.corners.len();
        assert!(d.corners.len() >= 12, "frame {index}: {} corners", d.corners.len());
    }
    eprintln!("coded board, clear water: {count} corners in 2 frames, max |detected − truth| = {worst:.4} px");
    // Very turbid: b = 6/m, a = 1/m over ~0.8 m.
    let r = frame("calib-charuco", 0, 4, Some((1.0, 6.0)));
    let d = detect_charuco(&r.image, &board, &DetectOptions::default());
    eprintln!("coded board, turbid water: {:?}", d.as_ref().map(|d| d.corners.len()));
    assert!(d.is_err(), "turbid: {d:?}");
}

#[test]
fn circle_centres_within_a_tenth_of_a_pixel_in_clear_water_and_failure_when_turbid() {
    let Some(Target::CircleGrid(grid)) = frame("calib-circles", 0, 1, None).target.target() else {
        panic!("calib-circles is a circle grid");
    };
    let mut worst: f64 = 0.0;
    for index in [0, 5] {
        let r = frame("calib-circles", index, SPP, None);
        let d = detect_circle_grid(&r.image, &grid, &DetectOptions::default()).unwrap();
        assert_eq!(d.centres.len(), r.truth.len());
        for (k, (p, t)) in d.centres.iter().zip(&r.truth).enumerate() {
            let t = pixel(t);
            let e = ((p.x - t[0]).powi(2) + (p.y - t[1]).powi(2)).sqrt();
            assert!(
                e < 0.1,
                "frame {index} circle {k}: detected {p:?}, truth {t:?}, {e:.3} px"
            );
            worst = worst.max(e);
        }
        eprintln!(
            "circles frame {index}: perspective correction up to {:.3} px",
            d.max_perspective_correction_px
        );
    }
    eprintln!("circle grid, clear water: max |detected − truth| = {worst:.4} px");
    let r = frame("calib-circles", 0, 4, Some((1.0, 6.0)));
    let d = detect_circle_grid(&r.image, &grid, &DetectOptions::default());
    eprintln!("circle grid, turbid water: {:?}", d.as_ref().map(|d| d.centres.len()));
    assert!(d.is_err());
}

/// Issue 8's check of calib-flatport: the corner truth agrees with the detected corners.
#[test]
fn flat_port_checkerboard_truth_matches_detected_corners() {
    let r = frame("calib-flatport", 1, 96, None);
    let n = r.target.squares as usize - 1;
    let board = Checkerboard::new(n, n, r.target.square_m).unwrap();
    let d = detect_checkerboard(&r.image, &board, &DetectOptions::default()).unwrap();
    // The detector's order (its own board frame) may differ from the truth's by the board's
    // symmetry: match each detection to its nearest truth, one to one.
    let mut used = vec![false; r.truth.len()];
    let mut worst: f64 = 0.0;
    for p in &d {
        let (k, e) = r
            .truth
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let t = pixel(t);
                (k, ((p.x - t[0]).powi(2) + (p.y - t[1]).powi(2)).sqrt())
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(!used[k] && e < 0.1, "detected {p:?}: nearest truth {k} at {e:.3} px");
        used[k] = true;
        worst = worst.max(e);
    }
    eprintln!(
        "calib-flatport checkerboard: {} corners, max |detected − truth| = {worst:.4} px",
        d.len()
    );
}
