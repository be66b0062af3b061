//! The Python package `python/turbid_datasets` on a dataset Turbid renders, when a Python with
//! numpy and OpenEXR is installed (`$TURBID_PYTHON`, else `python3`; otherwise SKIPPED):
//! its loader against turbid-core's reading of the same EXRs (python/tests/test_loader.py), and
//! the example's grey-world predictions, written in numpy, ranked by `turbid score
//! --with-builtin` beside the built-in algorithms. The numpy grey world is the built-in one's
//! formula, so its scores must be the built-in's: a check of the loader's scale (the exposure),
//! the EXR prediction path and the file naming at once.

mod common;

use std::path::Path;
use std::process::Command;

fn turbid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
}

fn python() -> Option<String> {
    let python = std::env::var("TURBID_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", "import numpy, OpenEXR; OpenEXR.File"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(python)
}

/// Per frame, per layer: the sum of the finite values, their count of non-finite ones and the
/// first pixel, as turbid-core reads the EXR (radiance layers times `png_exposure`).
fn expected(ds: &Path) -> serde_json::Value {
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(ds.join("manifest.json")).unwrap()).unwrap();
    let frames: Vec<serde_json::Value> = m["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let name = f["name"].as_str().unwrap();
            let side: serde_json::Value =
                serde_json::from_slice(&std::fs::read(ds.join(format!("{name}.json"))).unwrap()).unwrap();
            let exposure = side["png_exposure"].as_f64().unwrap() as f32;
            let img = turbid_core::Image::read_exr(&ds.join(format!("{name}.exr"))).unwrap();
            let mut layers = serde_json::Map::new();
            for (layer, prefix, chans, exposed) in [
                ("image", "", "RGB", true),
                ("direct", "direct.", "RGB", true),
                ("backscatter", "backscatter.", "RGB", true),
                ("clean", "clean.", "RGB", true),
                ("transmission", "transmission.", "RGB", false),
                ("albedo", "albedo.", "RGB", false),
                ("normals", "normal.", "XYZ", false),
                ("range", "", "Z", false),
            ] {
                let scale = if exposed { exposure } else { 1.0 };
                let (mut sum, mut non_finite, mut first) = (0.0f64, 0u64, Vec::new());
                for c in chans.chars() {
                    let plane = img.plane(&format!("{prefix}{c}")).unwrap();
                    for &v in plane {
                        let v = v * scale;
                        if v.is_finite() {
                            sum += v as f64;
                        } else {
                            non_finite += 1;
                        }
                    }
                    first.push((plane[0] * scale) as f64);
                }
                layers.insert(
                    layer.into(),
                    serde_json::json!({ "sum": sum, "non_finite": non_finite, "first_pixel": first }),
                );
            }
            serde_json::json!({
                "name": name,
                "size": [img.width(), img.height()],
                "exposure": exposure,
                "parameters": f["parameters"],
                "layers": layers,
            })
        })
        .collect();
    serde_json::json!({ "frames": frames })
}

#[test]
fn the_python_loader_and_example_work_with_turbid_score() {
    let Some(python) = python() else {
        eprintln!("SKIPPED: no Python with numpy and OpenEXR (set TURBID_PYTHON)");
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("base.toml"), common::tiny_scene([32, 24], 4, 3, 16)).unwrap();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, common::tiny_spec(3, 11, false)).unwrap();
    let ds = tmp.path().join("ds");
    let r = turbid()
        .args(["dataset", spec.to_str().unwrap(), "--out", ds.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));

    let want = tmp.path().join("expected.json");
    std::fs::write(&want, serde_json::to_string(&expected(&ds)).unwrap()).unwrap();
    let r = Command::new(&python)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .arg(root.join("python/tests/test_loader.py"))
        .args([&ds, &want])
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&r.stdout),
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(r.status.success(), "{log}");
    assert!(log.contains("OK"), "{log}");

    let preds = tmp.path().join("greyworld-numpy");
    let r = Command::new(&python)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .arg(root.join("python/examples/greyworld.py"))
        .args([ds.as_os_str(), preds.as_os_str(), ".exr".as_ref()])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let out = tmp.path().join("report");
    let r = turbid()
        .args([
            "score",
            "--dataset",
            ds.to_str().unwrap(),
            "--predictions",
            preds.to_str().unwrap(),
        ])
        .args(["--with-builtin", "--out", out.to_str().unwrap(), "--threads", "2"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    assert!(stdout.contains("greyworld-numpy: 3 of 3 frames scored"), "{stdout}");
    let results: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let scores = results["scores"].as_object().unwrap();
    let key = |alg: &str, metric: &str| format!("enhance/ds/{alg}/all/{metric}");
    for metric in ["psnr", "ssim", "ciede2000", "uciqe:paper"] {
        let ours = scores[&key("greyworld-numpy", metric)]["value"].as_f64().unwrap();
        let builtin = scores[&key("grey-world", metric)]["value"].as_f64().unwrap();
        assert!(
            (ours - builtin).abs() <= 1e-4 * builtin.abs().max(1.0),
            "{metric}: numpy grey world {ours}, built-in {builtin}"
        );
    }
    assert!(scores.contains_key(&key("dcp", "psnr")) && scores.contains_key(&key("input", "psnr")));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("greyworld-numpy") && report.contains("sea-thru"),
        "{report}"
    );
}
