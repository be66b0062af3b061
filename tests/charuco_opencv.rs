//! ChArUco boards of OpenCV's dictionaries against OpenCV itself (`tests/python/opencv_charuco.py`,
//! run by `$TURBID_PYTHON`, else `python3`, with opencv-python; `.ci/run` installs it in its
//! virtualenv; without it each test prints SKIPPED and passes):
//! - the layout: turbid-core's raster of a board equals `cv2.aruco.CharucoBoard.generateImage`
//!   pixel for pixel, for 4 × 4, 5 × 5 and 6 × 6-bit dictionaries and even and odd square counts;
//! - end to end: `turbid dataset` renders views of scenes/datasets/calib-charuco-opencv.toml
//!   (DICT_5X5_100), `cv2.aruco.CharucoDetector` detects them, and its corner ids and pixels are
//!   those of Turbid's truth sidecars. Turbid's own detector is held to the same truth on the
//!   same frames, with or without OpenCV.

use std::path::Path;
use std::process::Command;

use turbid_calib::charuco::detect_charuco;
use turbid_calib::detect::DetectOptions;
use turbid_core::Image;
use turbid_core::target::{CharucoBoard, Dictionary, Target};

fn script() -> String {
    format!("{}/tests/python/opencv_charuco.py", env!("CARGO_MANIFEST_DIR"))
}

/// The Python with cv2's CharucoDetector, or `None` (and a SKIPPED line).
fn python() -> Option<String> {
    let python = std::env::var("TURBID_PYTHON").unwrap_or_else(|_| "python3".into());
    match Command::new(&python).args([script().as_str(), "probe"]).output() {
        Ok(o) if o.status.success() => {
            eprintln!("OpenCV {}", String::from_utf8_lossy(&o.stdout).trim());
            Some(python)
        }
        _ => {
            eprintln!("SKIPPED: {python} with opencv-python (cv2.aruco.CharucoDetector) is not available");
            None
        }
    }
}

fn run(python: &str, args: &[&str]) -> String {
    let o = Command::new(python)
        .arg(script())
        .args(args)
        .output()
        .expect("python runs");
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).expect("utf-8")
}

#[test]
fn the_raster_of_a_board_is_opencvs_generated_image() {
    let Some(python) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    // Square and marker sides in pixels that make every marker cell a whole number of pixels.
    for (name, sx, sy, square_px, marker_px) in [
        ("DICT_4X4_50", 5, 4, 80, 60),
        ("DICT_4X4_50", 6, 6, 80, 48),
        ("DICT_5X5_100", 6, 7, 56, 42),
        ("DICT_6X6_250", 7, 6, 64, 48),
        ("DICT_6X6_250", 5, 5, 64, 40),
    ] {
        let png = dir.path().join(format!("{name}-{sx}x{sy}.png"));
        let args = [sx, sy, square_px, marker_px].map(|v: usize| v.to_string());
        run(
            &python,
            &[
                "board",
                name,
                &args[0],
                &args[1],
                &args[2],
                &args[3],
                png.to_str().unwrap(),
            ],
        );
        let cv = image::open(&png).unwrap().into_luma8();
        assert_eq!(
            (cv.width() as usize, cv.height() as usize),
            (sx * square_px, sy * square_px)
        );
        // The same board in metres (squares of 4 cm), rasterised at square_px texels a square.
        let s = 0.04;
        let board = CharucoBoard::with_dictionary(
            sx,
            sy,
            s,
            s * marker_px as f64 / square_px as f64,
            Dictionary::from_name(name).unwrap(),
        )
        .unwrap();
        let r = Target::Charuco(board)
            .raster([sx as f64 * s, sy as f64 * s], square_px as f64 / s)
            .unwrap();
        assert_eq!((r.width, r.height), (cv.width() as usize, cv.height() as usize));
        let mut differ = 0;
        for y in 0..r.height {
            for x in 0..r.width {
                let ours = r.texels[y * r.width + x];
                let theirs = cv.get_pixel(x as u32, y as u32)[0] as f32 / 255.0;
                if (ours - theirs).abs() > 0.01 {
                    differ += 1;
                }
            }
        }
        eprintln!("{name} {sx}x{sy}: {differ} of {} pixels differ", r.width * r.height);
        assert_eq!(differ, 0, "{name} {sx}x{sy}");
    }
}

/// Corner id → Turbid's exact pixel of the corners in the image of a frame's truth sidecar, in
/// OpenCV's convention (pixel centres at integers).
fn truth_corners(frame: &str) -> Vec<(u64, [f64; 2])> {
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{frame}.truth.json")).unwrap()).unwrap();
    assert_eq!(truth["board"]["target"]["dictionary"], "DICT_5X5_100");
    truth["corners"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["in_image"].as_bool().unwrap())
        .map(|c| {
            let p = &c["pixel"];
            (
                c["id"][0].as_u64().unwrap(),
                [p[0].as_f64().unwrap() - 0.5, p[1].as_f64().unwrap() - 0.5],
            )
        })
        .collect()
}

#[test]
fn opencvs_charuco_detector_finds_turbids_truth_corners() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = tempfile::tempdir().unwrap();
    let spec = std::fs::read_to_string(format!("{root}/scenes/datasets/calib-charuco-opencv.toml"))
        .unwrap()
        .replace(
            "scene = \"../calib-board.toml\"",
            &format!("scene = \"{root}/scenes/calib-board.toml\""),
        )
        .replace("count = 6", "count = 2")
        .replace("spp = 8", "spp = 4");
    let spec_path = dir.path().join("charuco.toml");
    std::fs::write(&spec_path, spec).unwrap();
    let data = dir.path().join("data");
    let o = Command::new(env!("CARGO_BIN_EXE_turbid"))
        .args(["dataset", spec_path.to_str().unwrap(), "--out", data.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut frames: Vec<String> = std::fs::read_dir(&data)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_str().is_some_and(|s| s.ends_with(".truth.json")))
        .map(|p| p.to_str().unwrap().trim_end_matches(".truth.json").to_string())
        .collect();
    frames.sort();
    assert_eq!(frames.len(), 2);
    let pngs: Vec<String> = frames.iter().map(|f| format!("{f}.png")).collect();
    assert!(pngs.iter().all(|p| Path::new(p).exists()));
    let truths: Vec<Vec<(u64, [f64; 2])>> = frames.iter().map(|f| truth_corners(f)).collect();
    // Turbid's detector on the same frames (its pixels are Turbid's: centres at +0.5).
    let dictionary = Dictionary::from_name("DICT_5X5_100").unwrap();
    let board = CharucoBoard::with_dictionary(6, 6, 0.06, 0.042, dictionary).unwrap();
    for ((png, inside), frame) in pngs.iter().zip(&truths).zip(&frames) {
        let d = detect_charuco(&Image::read(Path::new(png)).unwrap(), &board, &DetectOptions::default()).unwrap();
        let mut worst: f64 = 0.0;
        for (id, p) in &d.corners {
            let (_, t) = inside
                .iter()
                .find(|(k, _)| *k == *id as u64)
                .expect("a corner in the image");
            worst = worst.max(((p.x - 0.5 - t[0]).powi(2) + (p.y - 0.5 - t[1]).powi(2)).sqrt());
        }
        eprintln!(
            "{frame}: Turbid found {} of {} corners ({} markers), worst {worst:.3} px from the truth",
            d.corners.len(),
            inside.len(),
            d.markers.len()
        );
        assert!(worst < 0.2, "{frame}: {worst}");
        assert!(d.corners.len() * 10 >= inside.len() * 8, "{frame}");
    }
    let Some(python) = python() else { return };
    let mut args = vec!["detect", "DICT_5X5_100", "6", "6", "0.06", "0.042"];
    args.extend(pngs.iter().map(String::as_str));
    let found: serde_json::Value = serde_json::from_str(&run(&python, &args)).unwrap();
    for ((frame, det), inside) in frames.iter().zip(found["frames"].as_array().unwrap()).zip(&truths) {
        let ids = det["ids"].as_array().unwrap();
        let corners = det["corners"].as_array().unwrap();
        let mut worst: f64 = 0.0;
        for (id, p) in ids.iter().zip(corners) {
            let id = id.as_u64().unwrap();
            let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            let Some((_, t)) = inside.iter().find(|(k, _)| *k == id) else {
                panic!("{frame}: OpenCV's corner {id} at ({x:.2}, {y:.2}) is not a corner in the image");
            };
            let e = ((x - t[0]).powi(2) + (y - t[1]).powi(2)).sqrt();
            assert!(
                e < 0.5,
                "{frame}: corner {id}: OpenCV ({x:.3}, {y:.3}), truth ({:.3}, {:.3})",
                t[0],
                t[1]
            );
            worst = worst.max(e);
        }
        eprintln!(
            "{frame}: OpenCV found {} of {} corners ({} markers), worst {worst:.3} px from the truth",
            ids.len(),
            inside.len(),
            det["markers"]
        );
        assert!(
            ids.len() * 10 >= inside.len() * 8,
            "{frame}: {} of {}",
            ids.len(),
            inside.len()
        );
    }
}

#[test]
fn a_bad_dictionary_is_an_error_naming_the_file_and_the_key() {
    use turbid_render::dataset::DatasetPlan;
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/datasets/calib-charuco-opencv.toml"
    ));
    let text = std::fs::read_to_string(path).unwrap();
    assert!(DatasetPlan::from_text(&text, path).is_ok());
    let e = DatasetPlan::from_text(&text.replace("DICT_5X5_100", "DICT_5X5_99"), path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("calib-charuco-opencv.toml") && e.contains("dictionary") && e.contains("DICT_5X5_100"),
        "{e}"
    );
    let e = DatasetPlan::from_text(&text.replace("pattern = \"charuco\"", "pattern = \"circles\""), path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("target.dictionary"), "{e}");
    // More markers than the dictionary holds: 16 x 16 squares need 128 of DICT_5X5_100's 100.
    let e = DatasetPlan::from_text(&text.replace("squares = 6", "squares = 16"), path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("DICT_5X5_100 has 100"), "{e}");
}
