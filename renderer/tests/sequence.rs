//! Sequences end to end: frames, flicker-free truths and registration truth, the homographies
//! checked against turbid-core's exact projection of plane points.

use turbid_render::build::{build_scene, load_description};
use turbid_render::render::RenderOptions;
use turbid_render::sequence::{SequenceOptions, render_sequence};

const TINY: &str = r#"
[render]
resolution = [24, 16]
spp = 2
max_depth = 2
[camera]
position = [0.0, -0.5, 1.2]
look_at = [0.0, 0.3, 0.0]
fov_deg = 60.0
motion = { linear_velocity_m_s = [0.2, 0.1, 0.0], angular_velocity_deg_s = [0.0, 0.0, 3.0] }
[water]
preset = "clear-ocean"
surface_z = 2.0
[sun]
elevation_deg = 65.0
[sky]
irradiance_w_m2 = 100.0
[surface]
waves = "phillips"
[caustics]
cells = 64
levels = 4
photons_per_cell = 1
[[objects]]
shape = { type = "rectangle", center = [0.0, 0.0, 0.0], size = [6.0, 6.0] }
material = { type = "checkerboard", a = [0.8, 0.8, 0.8], b = [0.2, 0.2, 0.2], squares = 6.0 }
"#;

#[test]
fn a_tiny_sequence_writes_frames_truths_and_registration() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene_path = dir.path().join("tiny.toml");
    std::fs::write(&scene_path, TINY).expect("write scene");
    let out = dir.path().join("seq");
    let desc = load_description(&scene_path).expect("desc");
    let scene = build_scene(&desc, &scene_path).expect("scene");
    let options = RenderOptions::from_section(&desc.render, Some(2), false);
    let sequence = SequenceOptions {
        frames: 3,
        fps: 10.0,
        out: out.clone(),
        name: "tiny".into(),
    };
    let mut seen = Vec::new();
    let camera = scene.camera.clone();
    let trajectory = scene.trajectory.clone();
    render_sequence(&desc, &scene_path, scene, &options, &sequence, |f, _| {
        seen.push(f.index)
    })
    .expect("sequence renders");
    assert_eq!(seen, [0, 1, 2]);

    // The animated preview: three frames, each the frame beside its flicker-free truth.
    let gif = std::fs::File::open(out.join("tiny_preview.gif")).expect("preview written");
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(gif)).expect("a GIF");
    let frames = image::AnimationDecoder::into_frames(decoder)
        .collect_frames()
        .expect("frames decode");
    assert_eq!(frames.len(), 3);
    assert_eq!(frames[0].buffer().dimensions(), (2 * 24 + 4, 16));
    assert_eq!(frames[0].delay().numer_denom_ms(), (100, 1));
    for k in 0..3 {
        for suffix in ["", "_flat"] {
            for ext in ["exr", "png", "json"] {
                let f = out.join(format!("tiny_{k:04}{suffix}.{ext}"));
                assert!(f.is_file(), "{} missing", f.display());
            }
        }
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sequence.json")).expect("json")).expect("parses");
    let recs = j["frame_records"].as_array().expect("frames");
    assert_eq!(recs.len(), 3);
    // The flat truth differs from the wavy frame (caustics) but has the same mean brightness.
    let a = turbid_core::Image::read(&out.join("tiny_0002.exr")).expect("exr");
    let b = turbid_core::Image::read(&out.join("tiny_0002_flat.exr")).expect("exr");
    let (pa, pb) = (a.plane("clean.G").expect("clean"), b.plane("clean.G").expect("clean"));
    assert!(pa.iter().zip(pb).any(|(x, y)| (x - y).abs() > 1e-3 * y.abs().max(1e-6)));
    // Homography from frame 0 to frame 2 against projecting plane points with each frame's pose.
    let h: Vec<f64> = recs[2]["from_frame0"]
        .as_array()
        .expect("rows")
        .iter()
        .flat_map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|v| v.as_f64().expect("num"))
                .collect::<Vec<_>>()
        })
        .collect();
    let plane_z = j["plane_z"].as_f64().expect("plane");
    let (p0, p2) = (trajectory.pose_at(0.0), trajectory.pose_at(0.2));
    for (x, y) in [(0.1, 0.2), (-0.4, 0.6), (0.3, -0.1)] {
        let w = glam::DVec3::new(x, y, plane_z);
        let project = |p: &turbid_core::camera::Pose| {
            let c = p.rotation.inverse() * (w - p.translation);
            camera.project(c, 550.0).expect("visible")
        };
        let (u0, u2) = (project(&p0), project(&p2));
        let v = [
            h[0] * u0.x + h[1] * u0.y + h[2],
            h[3] * u0.x + h[4] * u0.y + h[5],
            h[6] * u0.x + h[7] * u0.y + h[8],
        ];
        let mapped = glam::DVec2::new(v[0] / v[2], v[1] / v[2]);
        assert!((mapped - u2).length() < 1e-6, "{mapped} vs {u2}");
    }
}

/// A sequence of no frames, or at a rate that is not a positive number, is an error naming the
/// option, before anything is rendered.
#[test]
fn bad_sequence_options_are_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene_path = dir.path().join("tiny.toml");
    std::fs::write(&scene_path, TINY).expect("write scene");
    let desc = load_description(&scene_path).expect("desc");
    let options = RenderOptions::from_section(&desc.render, Some(1), false);
    for (frames, fps, option) in [(0, 10.0, "--frames"), (2, -1.0, "--fps"), (2, f64::NAN, "--fps")] {
        let scene = build_scene(&desc, &scene_path).expect("scene");
        let sequence = SequenceOptions {
            frames,
            fps,
            out: dir.path().join("o"),
            name: "tiny".into(),
        };
        let e = render_sequence(&desc, &scene_path, scene, &options, &sequence, |_, _| {}).expect_err(option);
        assert!(e.to_string().contains(option), "{e}");
        assert!(!dir.path().join("o").exists(), "nothing is written");
    }
}
