//! `turbid render` killed with SIGKILL at moments spread over its run, into a folder that holds
//! an earlier frame of the same name: every file left is whole (byte-identical to one complete
//! run's), the sidecar's `files` checksums agree with the files exactly when all of them come
//! from the run that wrote the sidecar, and the next run removes the killed runs' temporaries.

mod common;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::sha256;

fn render(scene: &Path, out: &Path, seed: u64) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_turbid"));
    c.args(["render", &scene.to_string_lossy(), "--out", &out.to_string_lossy()])
        .args(["--seed", &seed.to_string(), "--threads", "2"]);
    c
}

/// The seed recorded in `scene.json` and whether each of its `files` has the listed size and
/// digest.
fn sidecar(dir: &Path) -> (u64, bool) {
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("scene.json")).unwrap()).expect("the sidecar is whole JSON");
    let files = json["files"].as_array().expect("the sidecar lists its files");
    assert_eq!(files.len(), 2, "EXR and PNG");
    let agree = files.iter().all(|f| {
        let p = dir.join(f["path"].as_str().unwrap());
        std::fs::metadata(&p).map(|m| m.len()).ok() == f["bytes"].as_u64()
            && sha256(&p) == f["sha256"].as_str().unwrap()
    });
    (json["options"]["seed"].as_u64().unwrap(), agree)
}

fn hidden_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    names.sort();
    names
}

#[test]
fn a_killed_render_leaves_whole_files_that_its_sidecar_checks() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    // Large enough (480 × 360, 22 f32 layers) that writing and hashing take a while.
    std::fs::write(&scene, common::tiny_scene([480, 360], 1, 2, 16)).unwrap();

    // Complete runs of seeds 1–3: the only files a folder may hold, and how long a run takes.
    let mut seed_of: HashMap<String, u64> = HashMap::new();
    let mut longest = Duration::ZERO;
    for seed in 1..=3 {
        let reference = dir.path().join(format!("ref{seed}"));
        let t = Instant::now();
        let o = render(&scene, &reference, seed).output().unwrap();
        longest = longest.max(t.elapsed());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            sidecar(&reference),
            (seed, true),
            "a complete run agrees with its sidecar"
        );
        for ext in ["exr", "png"] {
            seed_of.insert(sha256(&reference.join(format!("scene.{ext}"))), seed);
        }
    }

    let out = dir.path().join("out");
    assert!(render(&scene, &out, 1).status().unwrap().success());
    let (mut consistent, mut mixed) = (0, 0);
    let trials = 16;
    for i in 0..trials {
        let seed = 2 + i % 2;
        let mut child = render(&scene, &out, seed).spawn().unwrap();
        // Kills spread from 30 % to 110 % of a complete run, so that some land in the writes.
        std::thread::sleep(longest.mul_f64(0.3 + 0.8 * i as f64 / (trials - 1) as f64));
        let _ = child.kill();
        let _ = child.wait();
        let exr = seed_of.get(&sha256(&out.join("scene.exr"))).copied();
        let png = seed_of.get(&sha256(&out.join("scene.png"))).copied();
        let (json, agree) = sidecar(&out);
        assert!(exr.is_some() && png.is_some(), "trial {i}: a half-written EXR or PNG");
        let same_run = exr == Some(json) && png == Some(json);
        assert_eq!(agree, same_run, "trial {i}: EXR {exr:?}, PNG {png:?}, sidecar {json}");
        if same_run { consistent += 1 } else { mixed += 1 }
    }
    eprintln!("{consistent} consistent and {mixed} mixed folders after {trials} kills");

    // A kill between the renames of the EXR and the sidecar, made deterministic: the checksums
    // reveal it.
    std::fs::copy(dir.path().join("ref3/scene.exr"), out.join("scene.exr")).unwrap();
    std::fs::copy(dir.path().join("ref2/scene.png"), out.join("scene.png")).unwrap();
    std::fs::copy(dir.path().join("ref2/scene.json"), out.join("scene.json")).unwrap();
    assert_eq!(sidecar(&out), (2, false));
    let err = turbid_render::output::verify_frame(&out, "scene")
        .unwrap_err()
        .to_string();
    assert!(err.contains("scene.exr") && err.contains("files"), "{err}");

    // The next complete run leaves no temporary of the killed runs, and a consistent frame.
    assert!(render(&scene, &out, 3).status().unwrap().success());
    assert_eq!(hidden_files(&out), Vec::<String>::new());
    assert_eq!(sidecar(&out), (3, true));
    turbid_render::output::verify_frame(&out, "scene").unwrap();
}
