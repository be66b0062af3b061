//! `turbid dataset`: a run killed with SIGKILL mid-generation leaves a consistent manifest (every
//! listed file matches its checksum), `--resume` finishes it with no frame missing or duplicated;
//! a bad spec fails before anything is written, with the file and the key.

mod common;

use common::sha256;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn turbid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
}

/// A listed file: name, size, SHA-256.
type ListedFile = (String, u64, String);

fn listed(manifest: &Path) -> Vec<(u64, Vec<ListedFile>)> {
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(manifest).unwrap()).unwrap();
    m["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let files = f["files"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| {
                    (
                        r["path"].as_str().unwrap().to_string(),
                        r["bytes"].as_u64().unwrap(),
                        r["sha256"].as_str().unwrap().to_string(),
                    )
                })
                .collect();
            (f["index"].as_u64().unwrap(), files)
        })
        .collect()
}

fn check_consistent(dir: &Path) -> Vec<u64> {
    let frames = listed(&dir.join("manifest.json"));
    for (index, files) in &frames {
        assert_eq!(files.len(), 3, "frame {index}");
        for (name, bytes, digest) in files {
            let p = dir.join(name);
            assert_eq!(std::fs::metadata(&p).unwrap().len(), *bytes, "{name}");
            assert_eq!(&sha256(&p), digest, "{name}");
        }
    }
    frames.iter().map(|f| f.0).collect()
}

#[test]
fn a_killed_run_resumes_to_a_complete_consistent_dataset() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("base.toml"), common::tiny_scene([64, 48], 24, 4, 64)).unwrap();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(&spec, common::tiny_spec(16, 5, true)).unwrap();
    let out = tmp.path().join("out");
    let mut child = turbid()
        .args([
            "dataset",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .spawn()
        .unwrap();
    // Kill it (SIGKILL) once at least two frames are listed.
    let manifest = out.join("manifest.json");
    let t0 = Instant::now();
    loop {
        let n = std::fs::read(&manifest)
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .map_or(0, |m| m["frames"].as_array().map_or(0, Vec::len));
        if n >= 2 || t0.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run must have been killed mid-way");
    let before = check_consistent(&out);
    assert!(
        before.len() >= 2 && before.len() < 16,
        "killed after {} frames",
        before.len()
    );

    // Without --resume the folder is refused; with it the run completes.
    let refused = turbid()
        .args(["dataset", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    let resumed = turbid()
        .args([
            "dataset",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--resume",
            "--threads",
            "2",
        ])
        .output()
        .unwrap();
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let stdout = String::from_utf8_lossy(&resumed.stdout);
    assert!(
        stdout.contains(&format!("{} already finished", before.len())),
        "{stdout}"
    );
    let after = check_consistent(&out);
    assert_eq!(after, (0..16).collect::<Vec<_>>(), "every frame once, in order");
    // No temporary file is left behind.
    let leftovers: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_bad_spec_fails_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("base.toml"), common::tiny_scene([64, 48], 24, 4, 64)).unwrap();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(
        &spec,
        common::tiny_spec(16, 5, true).replace("uniform = [1.5, 3.0]", "uniform = [3.0, 1.5]"),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let r = turbid()
        .args(["dataset", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("spec.toml") && err.contains("camera.range_m"), "{err}");
    assert!(!out.exists(), "nothing may be written for a bad spec");
    let r = turbid()
        .args([
            "dataset",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--shard",
            "3/2",
        ])
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("1 <= K <= N"));
}

/// A dataset along a camera trajectory comes with its true poses as a COLMAP model
/// (`colmap/images.txt` beside `cameras.txt`), each image's centre the trajectory's position;
/// a dataset without a trajectory gets none.
#[test]
fn a_trajectory_dataset_writes_its_colmap_poses() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("base.toml"), common::tiny_scene([8, 6], 1, 2, 4)).unwrap();
    let spec = r#"
[dataset]
scene = "base.toml"
count = 3
seed = 1

[camera.trajectory]
start = [-0.3, 0.0, 1.5]
end = [0.3, 0.0, 1.5]
look_direction = [0.0, 0.0, -1.0]
up = [0.0, 1.0, 0.0]
"#;
    std::fs::write(dir.path().join("seq.toml"), spec).unwrap();
    std::fs::write(dir.path().join("still.toml"), common::tiny_spec(1, 7, false)).unwrap();
    for (name, expect_colmap) in [("seq", true), ("still", false)] {
        let out = dir.path().join(name);
        let run = turbid()
            .args(["dataset", &format!("{name}.toml"), "--out"])
            .arg(&out)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        assert_eq!(out.join("colmap/images.txt").is_file(), expect_colmap, "{name}");
    }
    let images = std::fs::read_to_string(dir.path().join("seq/colmap/images.txt")).unwrap();
    let poses: Vec<&str> = images.lines().filter(|l| !l.starts_with('#')).step_by(2).collect();
    assert_eq!(poses.len(), 3, "{images}");
    for (k, line) in poses.iter().enumerate() {
        // IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, world-to-camera: centre C = −Rᵀ t.
        let v: Vec<f64> = line.split(' ').skip(1).take(7).map(|x| x.parse().unwrap()).collect();
        let q = glam::DQuat::from_xyzw(v[1], v[2], v[3], v[0]);
        let centre = -(q.inverse() * glam::DVec3::new(v[4], v[5], v[6]));
        let x = -0.3 + 0.6 * k as f64 / 2.0;
        assert!(
            (centre - glam::DVec3::new(x, 0.0, 1.5)).length() < 1e-6,
            "frame {k}: {centre}"
        );
    }
}
