//! Sun-flicker sequences in datasets: with `camera.trajectory.fps` over a wavy sea surface, frame
//! `i` sees the surface at `surface.time_s + i/fps` and gets its flicker-free truth
//! `NAME_flat.{exr,png,json}` — the same frame (camera, seed, water) under the flat mean surface.
//! Without `fps` the waves stay frozen and no flat truth is written.

use std::path::{Path, PathBuf};

use turbid_core::Image;
use turbid_render::build::build_scene;
use turbid_render::dataset::{DatasetPlan, GenerateOptions, Manifest, generate};
use turbid_render::description::WavesKind;
use turbid_render::render::{RenderOptions, render};

const SPEC: &str = r#"
[dataset]
scene = "SCENES/flicker-plain.toml"
count = 3
seed = 2
resolution = [40, 30]
spp = 2

[camera.trajectory]
start = [-0.1, 0.0, 1.5]
end = [0.1, 0.0, 1.5]
look_direction = [0.0, 0.0, -1.0]
registration_plane_z = 0.0
FPS
"#;

fn plan(dir: &Path, fps: &str) -> DatasetPlan {
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes");
    let path = dir.join("flicker.toml");
    std::fs::write(&path, SPEC.replace("SCENES", scenes).replace("FPS", fps)).expect("write spec");
    DatasetPlan::load(&path).expect("valid spec")
}

fn options(out: PathBuf) -> GenerateOptions {
    GenerateOptions {
        out,
        shard: None,
        resume: false,
        threads: Some(2),
        progress: false,
    }
}

#[test]
fn a_flicker_sequence_evolves_the_surface_and_writes_flicker_free_truth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plan = plan(dir.path(), "fps = 4.0");
    let out = dir.path().join("ds");
    generate(&plan, &options(out.clone())).expect("generates");
    let manifest = Manifest::read(&out.join("manifest.json")).expect("manifest");
    assert_eq!(manifest.frames.len(), 3);
    for f in &manifest.frames {
        // The surface's time is frame / fps.
        let t = f.parameters["surface.time_s"].as_f64().expect("time recorded");
        assert!((t - f.index as f64 / 4.0).abs() < 1e-9, "frame {}: t = {t}", f.index);
        for ext in ["exr", "png", "json"] {
            let name = format!("{}_flat.{ext}", f.name);
            assert!(f.files.iter().any(|r| r.path == name), "{name} not in the manifest");
            assert!(out.join(&name).is_file(), "{name} missing");
        }
        // The flat truth is the same frame under the flat mean surface: a render of the frame's
        // description with its waves replaced by `waves = "flat"` (and no caustic grid), through
        // the scene file path rather than the flicker-free switch, gives the same pixels.
        let mut desc = plan.frame(f.index).description;
        let surface = desc.surface.as_mut().expect("the base scene has a surface");
        surface.waves = WavesKind::Flat;
        desc.caustics = None;
        let scene = build_scene(&desc, &plan.scene_path).expect("flat scene builds");
        let flat = render(&scene, &RenderOptions::from_section(&desc.render, Some(1), false)).expect("renders");
        let written = Image::read(&out.join(format!("{}_flat.exr", f.name))).expect("flat exr");
        assert_eq!(
            written.plane("clean.G").expect("clean"),
            flat.image.plane("clean.G").expect("clean"),
            "frame {}: the flat truth is not the frame under a flat surface",
            f.index
        );
        // ... and the wavy frame differs from it (the caustics).
        let wavy = Image::read(&out.join(format!("{}.exr", f.name))).expect("exr");
        let (a, b) = (
            wavy.plane("clean.G").expect("clean"),
            written.plane("clean.G").expect("clean"),
        );
        assert!(a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-3 * y.abs().max(1e-6)));
    }
}

#[test]
fn without_fps_the_waves_are_frozen_and_no_flat_truth_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plan = plan(dir.path(), "");
    assert!(
        (0..3).all(|i| plan.frame(i).description.surface.as_ref().expect("surface").time_s == 0.0),
        "the surface moved without fps"
    );
    let out = dir.path().join("ds");
    let o = options(out.clone());
    generate(&plan, &o).expect("generates");
    let manifest = Manifest::read(&out.join("manifest.json")).expect("manifest");
    assert!(
        manifest
            .frames
            .iter()
            .all(|f| f.files.iter().all(|r| !r.path.contains("_flat")))
    );
}

#[test]
fn a_bad_frame_rate_is_rejected_naming_the_key() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes");
    for fps in ["0.0", "-2.0", "nan", "1e9"] {
        let path = dir.path().join("bad.toml");
        std::fs::write(
            &path,
            SPEC.replace("SCENES", scenes).replace("FPS", &format!("fps = {fps}")),
        )
        .expect("write");
        let e = DatasetPlan::load(&path).expect_err("bad fps accepted").to_string();
        assert!(e.contains("camera.trajectory.fps"), "{fps}: {e}");
    }
}
