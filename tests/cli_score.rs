//! `turbid score`: a folder of predictions scored with the benchmark's metrics. The dataset's own
//! PNGs as predictions (a scene without housing or sensor, so each PNG is the exposed I in 8-bit
//! sRGB) must score as the input does, up to the 8-bit rounding; missing, extra, wrongly sized
//! and unreadable predictions are listed and fail the run, and the frames that can be scored
//! still are. `--layout paired` writes input/, reference/, the split files and metadata.jsonl,
//! and `turbid score --layout paired` scores against that folder.
//!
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

fn render_dataset(dir: &Path, frames: u32, extra: &[&str]) -> std::path::PathBuf {
    std::fs::write(dir.join("base.toml"), common::tiny_scene([32, 24], 4, 3, 16)).unwrap();
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, common::tiny_spec(frames, 7, false)).unwrap();
    let out = dir.join("ds");
    let r = turbid()
        .args(["dataset", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    out
}

fn names(ds: &Path) -> Vec<String> {
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(ds.join("manifest.json")).unwrap()).unwrap();
    m["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap().to_string())
        .collect()
}

fn mean(results: &serde_json::Value, algorithm: &str, metric: &str) -> f64 {
    results["aggregates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["algorithm"] == algorithm && a["group_by"] == "all" && a["metric"] == metric)
        .unwrap_or_else(|| panic!("no {algorithm} {metric}"))["mean"]
        .as_f64()
        .unwrap()
}

#[test]
fn predictions_are_scored_and_every_problem_is_listed() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = render_dataset(tmp.path(), 3, &[]);
    let frames = names(&ds);
    let preds = tmp.path().join("camera-png");
    std::fs::create_dir(&preds).unwrap();
    for n in &frames {
        std::fs::copy(ds.join(format!("{n}.png")), preds.join(format!("{n}.png"))).unwrap();
    }
    let out = tmp.path().join("report");
    // Run outside the repository: the commit recorded is the build's, not the folder's.
    let r = turbid()
        .current_dir(tmp.path())
        .args([
            "score",
            "--dataset",
            ds.to_str().unwrap(),
            "--predictions",
            preds.to_str().unwrap(),
        ])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    assert!(stdout.contains("camera-png: 3 of 3 frames scored"), "{stdout}");
    let results: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(results["suite"], "score");
    let head = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let recorded = results["environment"]["git_commit"].as_str().unwrap();
    match head {
        Some(h) => assert!(
            recorded == h || recorded == format!("{h}-dirty"),
            "{recorded} vs HEAD {h}"
        ),
        None => eprintln!("no git: the recorded commit is {recorded}"),
    }
    // 8-bit rounding moves dark pixels by up to a few tenths of a ΔE00.
    for (metric, tol) in [("psnr", 0.05), ("ssim", 0.005), ("ciede2000", 0.3)] {
        let (p, i) = (mean(&results, "camera-png", metric), mean(&results, "input", metric));
        assert!((p - i).abs() < tol, "{metric}: predictions {p} against input {i}");
    }
    assert!(
        std::fs::read_to_string(out.join("report.md"))
            .unwrap()
            .contains("camera-png")
    );

    // One missing, one extra file, one of the wrong size, one undecodable.
    std::fs::remove_file(preds.join(format!("{}.png", frames[0]))).unwrap();
    std::fs::write(preds.join("notes.txt"), "not an image").unwrap();
    turbid_core::Image::from_interleaved_rgb(4, 3, &[0.5; 36])
        .unwrap()
        .write_png(&preds.join(format!("{}.png", frames[1])))
        .unwrap();
    std::fs::write(preds.join(format!("{}.exr", frames[2])), b"garbage").unwrap();
    std::fs::remove_file(preds.join(format!("{}.png", frames[2]))).unwrap();
    let r = turbid()
        .args([
            "score",
            "--dataset",
            ds.to_str().unwrap(),
            "--predictions",
            preds.to_str().unwrap(),
        ])
        .args(["--out", out.to_str().unwrap(), "--name", "broken"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&format!("{}: no prediction", frames[0])), "{stderr}");
    assert!(stderr.contains("notes.txt: names no frame"), "{stderr}");
    assert!(
        stderr.contains(&format!("{}.png: 4x3 pixels, the frame is 32x24", frames[1])),
        "{stderr}"
    );
    assert!(stderr.contains(&format!("{}.exr: unreadable", frames[2])), "{stderr}");
    assert!(stderr.contains("4 problems"), "{stderr}");
    let results: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let failures = results["failures"].as_array().unwrap();
    assert_eq!(
        failures
            .iter()
            .filter(|f| f.as_str().unwrap().starts_with("prediction "))
            .count(),
        4
    );

    // A name taken by a built-in algorithm is refused.
    let r = turbid()
        .args([
            "score",
            "--dataset",
            ds.to_str().unwrap(),
            "--predictions",
            preds.to_str().unwrap(),
        ])
        .args(["--out", out.to_str().unwrap(), "--name", "dcp"])
        .output()
        .unwrap();
    assert!(!r.status.success() && String::from_utf8_lossy(&r.stderr).contains("built-in"));
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn the_paired_layout_holds_every_frame_once_and_scores_like_the_turbid_layout() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = render_dataset(tmp.path(), 3, &["--layout", "paired"]);
    let frames = names(&ds);
    // Three frames: one each for test and val, the rest train; every frame in exactly one list.
    let splits: Vec<Vec<String>> = ["train", "val", "test"]
        .iter()
        .map(|s| lines(&ds.join(format!("{s}.txt"))))
        .collect();
    assert_eq!(splits.iter().map(Vec::len).collect::<Vec<_>>(), vec![1, 1, 1]);
    let mut all: Vec<String> = splits.concat();
    all.sort();
    assert_eq!(all, frames);
    let meta: Vec<serde_json::Value> = lines(&ds.join("metadata.jsonl"))
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(meta.len(), 3);
    for (m, name) in meta.iter().zip(&frames) {
        assert_eq!(m["file_name"], format!("input/{name}.png"));
        assert_eq!(m["reference_file_name"], format!("reference/{name}.png"));
        let split = m["split"].as_str().unwrap();
        let k = ["train", "val", "test"].iter().position(|s| *s == split).unwrap();
        assert_eq!(&splits[k], &vec![name.clone()]);
        // The reference is J (the EXR's clean layer times the exposure) in 8-bit sRGB.
        let side: serde_json::Value =
            serde_json::from_slice(&std::fs::read(ds.join(format!("{name}.json"))).unwrap()).unwrap();
        let exposure = side["png_exposure"].as_f64().unwrap() as f32;
        let mut clean = turbid_core::Image::read_exr(&ds.join(format!("{name}.exr")))
            .unwrap()
            .rgb_layer("clean")
            .unwrap();
        for c in 0..3 {
            clean.plane_at_mut(c).iter_mut().for_each(|v| *v *= exposure);
        }
        let png = image::open(ds.join(format!("reference/{name}.png"))).unwrap().to_rgb8();
        assert_eq!(png.into_raw(), clean.to_srgb8().unwrap(), "{name}");
    }
    // The true poses as a COLMAP model: each camera centre is the sampled camera.position, and
    // the optical axis passes through camera.look_at (both from the manifest, not the sidecar).
    let r = turbid()
        .args(["dataset", "export", ds.to_str().unwrap(), "--layout", "colmap"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let images: Vec<String> = lines(&ds.join("colmap/images.txt"))
        .into_iter()
        .filter(|l| !l.starts_with('#'))
        .collect();
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ds.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(images.len(), 6, "{images:?}");
    for (k, f) in manifest["frames"].as_array().unwrap().iter().enumerate() {
        let v: Vec<&str> = images[2 * k].split(' ').collect();
        assert_eq!(v[9], format!("{}.png", frames[k]));
        let n: Vec<f64> = v[1..8].iter().map(|x| x.parse().unwrap()).collect();
        let (w, x, y, z) = (n[0], n[1], n[2], n[3]);
        let r = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let to_cam = |p: [f64; 3]| -> [f64; 3] {
            [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + n[4 + i])
        };
        let vec3 = |key: &str| -> [f64; 3] {
            let a = f["parameters"][key].as_array().unwrap();
            [0, 1, 2].map(|i| a[i].as_f64().unwrap())
        };
        let centre = to_cam(vec3("camera.position"));
        assert!(centre.iter().all(|c| c.abs() < 1e-5), "{centre:?}");
        let look = to_cam(vec3("camera.look_at"));
        assert!(
            look[0].abs() < 1e-5 && look[1].abs() < 1e-5 && look[2] > 1.0,
            "{look:?}"
        );
    }
    let cameras = lines(&ds.join("colmap/cameras.txt"));
    assert!(cameras.iter().any(|l| l.starts_with("1 PINHOLE 32 24 ")), "{cameras:?}");

    // `export` writes the same layout elsewhere.
    let other = tmp.path().join("paired");
    let r = turbid()
        .args([
            "dataset",
            "export",
            ds.to_str().unwrap(),
            "--layout",
            "paired",
            "--out",
            other.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(lines(&other.join("metadata.jsonl")), lines(&ds.join("metadata.jsonl")));

    // The inputs as predictions score exactly as the input on the paired layout, and close to
    // the turbid layout's input (which is not rounded to 8 bits).
    let preds = tmp.path().join("copy");
    std::fs::create_dir(&preds).unwrap();
    for n in &frames {
        std::fs::copy(other.join(format!("input/{n}.png")), preds.join(format!("{n}.png"))).unwrap();
    }
    let score = |layout: &str, dataset: &Path, out: &str| {
        let out = tmp.path().join(out);
        let r = turbid()
            .args(["score", "--layout", layout, "--dataset", dataset.to_str().unwrap()])
            .args(["--predictions", preds.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        serde_json::from_slice::<serde_json::Value>(&std::fs::read(out.join("results.json")).unwrap()).unwrap()
    };
    let paired = score("paired", &other, "paired-report");
    let turbid_layout = score("turbid", &ds, "turbid-report");
    for metric in ["psnr", "ssim", "ciede2000", "uiqm:paper"] {
        assert_eq!(
            mean(&paired, "copy", metric),
            mean(&paired, "input", metric),
            "{metric}"
        );
    }
    let (p, t) = (mean(&paired, "input", "psnr"), mean(&turbid_layout, "input", "psnr"));
    assert!((p - t).abs() < 0.1, "paired input {p} dB, turbid input {t} dB");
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
