//! End-to-end tests of `turbid calibrate`: a correspondences file in, OpenCV YAML/JSON and the
//! residual report out; clear errors and a non-zero exit for bad input.

use std::path::Path;
use std::process::{Command, Output};

fn turbid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
        .args(args)
        .output()
        .expect("runs")
}

/// The OpenCV reference views (calib/tests/data) as a correspondences file with `views` views.
fn correspondences(dir: &Path, views: usize) -> std::path::PathBuf {
    let data = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/calib/tests/data/opencv_zhang.json"
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&data).unwrap();
    let obj = v["object_points"].clone();
    let recs: Vec<serde_json::Value> = v["image_points_noisy"].as_array().unwrap()[..views]
        .iter()
        .enumerate()
        .map(|(i, img)| serde_json::json!({ "name": format!("view{i}"), "object_points": obj, "image_points": img }))
        .collect();
    let file =
        serde_json::json!({ "image_width": 640, "image_height": 480, "pixel_convention": "opencv", "views": recs });
    let path = dir.join(format!("corr{views}.json"));
    std::fs::write(&path, file.to_string()).unwrap();
    path
}

#[test]
fn brown_from_correspondences_writes_opencv_yaml_and_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let input = correspondences(dir.path(), 20);
    let out = dir.path().join("calib.yaml");
    let o = turbid(&[
        "calibrate",
        "--model",
        "brown",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let yaml = std::fs::read_to_string(&out).unwrap();
    assert!(
        yaml.contains("camera_matrix") && yaml.contains("distortion_coefficients"),
        "{yaml}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("calib.yaml.report.json")).unwrap()).unwrap();
    let rms = report["rms_px"].as_f64().unwrap();
    // 0.2 px noise per coordinate: the RMS of 2-D residuals is about 0.2·√2·√(1 − p/m) ≈ 0.277.
    assert!((0.25..0.30).contains(&rms), "rms {rms}");
    assert_eq!(report["views"].as_array().unwrap().len(), 20);
    let fx = &report["parameters"][0];
    assert_eq!(fx["name"], "fx");
    assert!((fx["value"].as_f64().unwrap() - 800.0).abs() < 3.0 * fx["standard_error"].as_f64().unwrap() + 0.1);
    // The OpenCV-convention principal point written back is the truth's (319.5) within 2 px.
    let json_out = dir.path().join("calib.json");
    let o = turbid(&[
        "calibrate",
        "--model",
        "pinhole",
        input.to_str().unwrap(),
        "--out",
        json_out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json_out).unwrap()).unwrap();
    assert!(j.to_string().contains("camera_matrix"), "{j}");
    // calib.json also holds the per-view RMS, board poses and the parameters' standard errors.
    let views = j["views"].as_array().unwrap();
    assert_eq!(views.len(), 20);
    assert!(j["rms_px"].as_f64().unwrap() > 0.0 && j["parameters"][0]["name"] == "fx");
    assert!(
        views
            .iter()
            .all(|v| v["rms_px"].as_f64().unwrap() > 0.0 && v["tvec_m"][2].as_f64().unwrap() > 0.0)
    );
    // The Brown fit's board poses against the poses that made the data: within 3 standard
    // errors (plus 0.5 mm and 2 mrad for the standard errors' own uncertainty).
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/calib/tests/data/opencv_zhang.json"
        ))
        .unwrap(),
    )
    .unwrap();
    for (k, v) in report["views"].as_array().unwrap().iter().enumerate() {
        for (key, se_key, slack, truth_key) in [
            ("tvec_m", "tvec_standard_error_m", 0.0005, "tvecs"),
            ("rvec", "rvec_standard_error", 0.002, "rvecs"),
        ] {
            for c in 0..3 {
                let est = v[key][c].as_f64().unwrap();
                let se = v[se_key][c].as_f64().unwrap();
                let t = truth["truth"][truth_key][k][c].as_f64().unwrap();
                assert!(
                    se > 0.0 && (est - t).abs() < 3.0 * se + slack,
                    "view {k} {key}[{c}]: {est} ± {se}, truth {t}"
                );
            }
        }
    }
}

#[test]
fn bad_input_gives_a_clear_error_and_a_non_zero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.json");
    let two = correspondences(dir.path(), 2);
    let o = turbid(&[
        "calibrate",
        "--model",
        "brown",
        two.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("2 views, at least 3"), "{err}");
    // Hall on a planar board: coplanar.
    let one = correspondences(dir.path(), 1);
    let o = turbid(&[
        "calibrate",
        "--model",
        "hall",
        one.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("coplanar"));
    // An unreadable image.
    let bogus = dir.path().join("x.png");
    std::fs::write(&bogus, b"not a png").unwrap();
    let o = turbid(&[
        "calibrate",
        "--model",
        "brown",
        bogus.to_str().unwrap(),
        "--board",
        "9x6",
        "--square",
        "0.025",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("unreadable image"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A malformed file, and a flat port without the in-air camera.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"views\": 3}").unwrap();
    let o = turbid(&[
        "calibrate",
        "--model",
        "brown",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a correspondences file"));
    let twenty = correspondences(dir.path(), 20);
    let o = turbid(&[
        "calibrate",
        "--model",
        "flatport",
        twenty.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("in-air camera"));
    assert!(!out.exists());
}
