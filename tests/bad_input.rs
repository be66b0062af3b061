//! The bad-input catalogue: every case runs the `turbid` binary on one impossible input and
//! asserts a non-zero exit, no panic, a message naming the file (or flag) and the key, and
//! nothing written. Scenes are 8 × 6 pixels at 1 spp, so the whole catalogue takes seconds.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BASE: &str = r#"
[render]
resolution = [8, 6]
spp = 1
seed = 3
max_depth = 2

[camera]
position = [0.0, -2.0, 1.5]
look_at = [0.0, 0.5, 0.0]
fov_deg = 60.0

[water]
absorption = { wavelengths = [380, 550, 720], values = [0.3, 0.1, 0.8] }
scattering = 0.3
phase = { type = "henyey-greenstein", g = 0.85 }

[[lights]]
type = "spot"
frame = "camera"
position = [0.3, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
intensity = 20.0
inner_angle_deg = 20.0
outer_angle_deg = 35.0

[[objects]]
shape = { type = "seafloor", size = [6.0, 6.0], resolution = 4, amplitude = 0.2, seed = 1 }
material = { type = "seafloor" }
"#;

fn turbid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
        .args(args)
        .output()
        .expect("run turbid")
}

/// Asserts a refusal: exit code 1 or 2 (clap), no panic, and every string of `expect` in stderr.
fn assert_refused(o: &Output, case: &str, expect: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "{case}: exit {:?}, stderr: {err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "{case}: {err}");
    for e in expect {
        assert!(err.contains(e), "{case}: the message should contain '{e}': {err}");
    }
}

/// The NaN census of the EXRs this catalogue writes: no NaN anywhere, no infinity outside `Z`
/// (whose +inf means "no surface").
fn assert_finite_exr(path: &Path) {
    let img = turbid_core::Image::read_exr(path).unwrap();
    for (c, name) in img.channel_names().iter().enumerate() {
        let bad = img
            .plane_at(c)
            .iter()
            .position(|v| v.is_nan() || (v.is_infinite() && !(name == "Z" && *v == f32::INFINITY)));
        assert!(
            bad.is_none(),
            "{}: channel {name} holds {:?}",
            path.display(),
            bad.map(|i| img.plane_at(c)[i])
        );
    }
}

fn is_empty_or_missing(dir: &Path) -> bool {
    !dir.exists() || std::fs::read_dir(dir).unwrap().next().is_none()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Renders `text` as `bad.toml` in a fresh folder holding `assets`; asserts the refusal, that
/// the message names `bad.toml` and `key`, and that nothing was written.
fn render_refused(case: &str, text: &str, assets: &[(&str, &[u8])], key: &str) {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in assets {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    let o = turbid(&["render", s(&scene), "--out", s(&out)]);
    assert_refused(&o, case, &["bad.toml", key]);
    assert!(is_empty_or_missing(&out), "{case}: nothing is written");
}

/// `BASE` with `from` replaced by `to` (which must occur).
fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replace(from, to)
}

/// `BASE` with one more object.
fn with_object(object: &str) -> String {
    format!("{BASE}\n[[objects]]\n{object}\n")
}

#[test]
fn values_that_a_nan_or_a_huge_number_once_slipped_through_are_refused() {
    let cases: Vec<(&str, String, &str)> = vec![
        // NaN in one component (a `min` of the components ignored it).
        (
            "rectangle size nan",
            with_object(r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [nan, 6] }"#),
            "objects[1].shape.size",
        ),
        (
            "box size nan",
            with_object(r#"shape = { type = "box", center = [0, 0, 0.5], size = [1, nan, 1] }"#),
            "objects[1].shape.size",
        ),
        (
            "seafloor size nan",
            edit("size = [6.0, 6.0]", "size = [6.0, nan]"),
            "objects[0].shape.size",
        ),
        // Finite but absurd geometry.
        (
            "sphere radius 1e21",
            with_object(r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 1e21 }"#),
            "objects[1].shape.radius",
        ),
        (
            "transform scale 1e22",
            with_object(
                r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 0.2 }
transform = { scale = 1e22 }"#,
            ),
            "objects[1].transform.scale",
        ),
        (
            "seafloor amplitude 1e10",
            edit("amplitude = 0.2", "amplitude = 1e10"),
            "objects[0].shape.amplitude",
        ),
        (
            "amphora height 1e-30",
            with_object(r#"shape = { type = "amphora", height = 1e-30 }"#),
            "objects[1].shape.height",
        ),
        (
            "sphere radius 0",
            with_object(r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 0 }"#),
            "objects[1].shape.radius",
        ),
        (
            "sphere radius nan",
            with_object(r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = nan }"#),
            "objects[1].shape.radius",
        ),
        (
            "sphere centre 1e30",
            with_object(r#"shape = { type = "sphere", center = [1e30, 0, 0.5], radius = 0.2 }"#),
            "objects[1].shape.center",
        ),
        (
            "rocks radius nan",
            with_object(
                r#"shape = { type = "rocks", count = 3, area = [-1, -1, 1, 1], radius = [nan, 0.2], seed = 1 }"#,
            ),
            "objects[1].shape.radius",
        ),
        (
            "rocks area inf",
            with_object(
                r#"shape = { type = "rocks", count = 3, area = [-1, -1, inf, 1], radius = [0.1, 0.2], seed = 1 }"#,
            ),
            "objects[1].shape.area",
        ),
        (
            "seafloor size 1e5",
            edit("size = [6.0, 6.0]", "size = [1e5, 6.0]"),
            "objects[0].shape.size",
        ),
        (
            "seafloor feature size nan",
            edit("amplitude = 0.2,", "amplitude = 0.2, feature_size = nan,"),
            "objects[0].shape.feature_size",
        ),
        (
            "translate 1e20",
            with_object(
                r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 0.2 }
transform = { translate = [1e20, 0, 0] }"#,
            ),
            "objects[1].transform.translate",
        ),
        (
            "rotate nan",
            with_object(
                r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 0.2 }
transform = { rotate_deg = [0, nan, 0] }"#,
            ),
            "objects[1].transform.rotate_deg",
        ),
        (
            "scale 1e-30",
            with_object(
                r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 0.2 }
transform = { scale = 1e-30 }"#,
            ),
            "objects[1].transform.scale",
        ),
        // Values that put NaN into the output.
        (
            "light intensity 3e38",
            edit("intensity = 20.0", "intensity = 3e38"),
            "lights[0].intensity",
        ),
        (
            "light intensity nan",
            edit("intensity = 20.0", "intensity = nan"),
            "lights[0].intensity",
        ),
        (
            "light intensity negative",
            edit("intensity = 20.0", "intensity = -1.0"),
            "lights[0].intensity",
        ),
        (
            "emission 3e38",
            with_object(
                r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [1, 1] }
emission = { radiance = 3e38 }"#,
            ),
            "objects[1].emission.radiance",
        ),
        (
            "emission nan",
            with_object(
                r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [1, 1] }
emission = { radiance = nan }"#,
            ),
            "objects[1].emission.radiance",
        ),
        (
            "surface_z 1e38",
            edit("scattering = 0.3\n", "scattering = 0.3\nsurface_z = 1e38\n"),
            "water.surface_z",
        ),
        ("hg g 0.9999999", edit("g = 0.85", "g = 0.9999999"), "water.phase"),
        (
            "two-term g 1",
            edit(
                r#"phase = { type = "henyey-greenstein", g = 0.85 }"#,
                r#"phase = { type = "two-term-henyey-greenstein", weight = 0.9, g_forward = 1.0, g_backward = -0.3 }"#,
            ),
            "water.phase",
        ),
        (
            "absorption nan",
            edit("values = [0.3, 0.1, 0.8]", "values = [0.3, nan, 0.8]"),
            "water.absorption",
        ),
        (
            "wavelength nan",
            edit("wavelengths = [380, 550, 720]", "wavelengths = [380, nan, 720]"),
            "water.absorption",
        ),
        (
            "scattering negative",
            edit("scattering = 0.3", "scattering = -0.3"),
            "water.scattering",
        ),
        (
            "spot position nan",
            edit("position = [0.3, 0.0, 0.0]", "position = [0.3, nan, 0.0]"),
            "lights[0].position",
        ),
        (
            "spot direction inf",
            edit("direction = [0.0, 0.0, 1.0]", "direction = [0.0, 0.0, inf]"),
            "lights[0].direction",
        ),
        (
            "exposure nan",
            edit("max_depth = 2", "max_depth = 2\nexposure = nan"),
            "render.exposure",
        ),
        (
            "exposure 1e30",
            edit("max_depth = 2", "max_depth = 2\nexposure = 1e30"),
            "render.exposure",
        ),
        (
            "photon radius nan",
            edit(
                "max_depth = 2",
                "max_depth = 2\nestimator = \"photons\"\nphoton_radius = nan",
            ),
            "render.photon_radius",
        ),
        (
            "photons 10",
            edit("max_depth = 2", "max_depth = 2\nestimator = \"photons\"\nphotons = 10"),
            "render.photons",
        ),
        (
            "backscatter kernel nan",
            edit("max_depth = 2", "max_depth = 2\nbackscatter_kernel = nan"),
            "render.backscatter_kernel",
        ),
        (
            "backscatter kernel 0.5",
            edit("max_depth = 2", "max_depth = 2\nbackscatter_kernel = 0.5"),
            "render.backscatter_kernel",
        ),
        (
            "estimator unknown",
            edit("max_depth = 2", "max_depth = 2\nestimator = \"beams\""),
            "estimator",
        ),
        (
            "camera position nan",
            edit("position = [0.0, -2.0, 1.5]", "position = [0.0, nan, 1.5]"),
            "camera.position",
        ),
        (
            "camera look_at inf",
            edit("look_at = [0.0, 0.5, 0.0]", "look_at = [0.0, inf, 0.0]"),
            "camera.look_at",
        ),
        (
            "camera position 1e30",
            edit("position = [0.0, -2.0, 1.5]", "position = [1e30, -2.0, 1.5]"),
            "camera.position",
        ),
        (
            "checkerboard squares nan",
            with_object(
                r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [1, 1] }
material = { type = "checkerboard", a = [0.1, 0.1, 0.1], b = [0.9, 0.9, 0.9], squares = nan }"#,
            ),
            "objects[1].material.squares",
        ),
        (
            "albedo nan",
            with_object(
                r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [1, 1] }
material = { type = "diffuse", albedo = [0.5, nan, 0.5] }"#,
            ),
            "objects[1].material.albedo",
        ),
        (
            "dielectric ior nan",
            with_object(
                r#"shape = { type = "sphere", center = [0, 0, 0.5], radius = 0.2 }
material = { type = "dielectric", ior = nan }"#,
            ),
            "objects[1].material.ior",
        ),
        (
            "keyframe position nan",
            edit(
                "fov_deg = 60.0",
                "fov_deg = 60.0\nmotion = { keyframes = [{ time_s = 0.0, position = [0, nan, 1], look_at = [0, 0, 0] }] }",
            ),
            "camera.motion.keyframes[0].position",
        ),
        (
            "target raster of 3e38 texels per metre (found by renderer/tests/mutated_scenes.rs)",
            with_object(
                r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [0.2, 0.26] }
material = { type = "target", target = { type = "circle-grid", cols = 4, rows = 11, spacing_m = 0.02, diameter_m = 0.015, layout = "asymmetric" }, size_m = [0.2, 0.26], texels_per_metre = 3e38 }"#,
            ),
            "objects[1].material.texels_per_metre",
        ),
        (
            "velocity 1e30",
            edit(
                "fov_deg = 60.0",
                "fov_deg = 60.0\nmotion = { linear_velocity_m_s = [1e30, 0, 0] }",
            ),
            "camera.motion.linear_velocity_m_s",
        ),
    ];
    for (case, text, key) in &cases {
        render_refused(case, text, &[], key);
    }
}

#[test]
fn lists_of_the_wrong_length_and_contradictory_keys_are_refused() {
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "camera position with 4 elements",
            edit("position = [0.0, -2.0, 1.5]", "position = [0, -2, 1.5, 99]"),
            "camera.position",
        ),
        (
            "light direction with 4 elements (inside a tagged table, an error of the parser)",
            edit("direction = [0.0, 0.0, 1.0]", "direction = [0.0, 0.0, 1.0, 5.0]"),
            "invalid length 4",
        ),
        (
            "up with 2 elements",
            edit(
                "fov_deg = 60.0",
                "fov_deg = 60.0
up = [0.0, 1.0]",
            ),
            "invalid length 2",
        ),
        (
            "resolution with 3 elements",
            edit("resolution = [8, 6]", "resolution = [8, 6, 1]"),
            "render.resolution",
        ),
        (
            "seafloor size with 3 elements",
            edit("size = [6.0, 6.0]", "size = [6.0, 6.0, 6.0]"),
            "invalid length 3",
        ),
        (
            "fov and intrinsics",
            edit(
                "fov_deg = 60.0",
                "fov_deg = 60.0\nintrinsics = { fx = 8.0, fy = 8.0, cx = 4.0, cy = 3.0 }",
            ),
            "camera.intrinsics",
        ),
        (
            "intrinsics fx nan",
            edit(
                "fov_deg = 60.0",
                "intrinsics = { fx = nan, fy = 8.0, cx = 4.0, cy = 3.0 }",
            ),
            "camera.intrinsics.fx",
        ),
        (
            "too many lights",
            {
                let light = "\n[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 1.0]\nintensity = 1.0\n";
                format!("{BASE}{}", light.repeat(1025))
            },
            "lights",
        ),
    ];
    for (case, text, key) in &cases {
        render_refused(case, text, &[], key);
    }
}

fn triangle_obj(mtl: Option<&str>) -> String {
    let lib = mtl.map_or(String::new(), |m| format!("mtllib {m}\n"));
    let usemtl = if mtl.is_some() { "usemtl bad\n" } else { "" };
    format!("{lib}v 0 0 0\nv 1 0 0\nv 0 1 0\n{usemtl}f 1 2 3\n")
}

/// A glTF with one triangle whose only node lists `children`.
fn gltf_with_children(children: &str) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"mesh":0,"children":{children}}},{{"mesh":0,"children":[0]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
"bufferViews":[{{"buffer":0,"byteLength":36}}],
"buffers":[{{"byteLength":36,"uri":"tri.bin"}}]}}"#
    )
}

fn triangle_bin() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

fn exr_bytes(values: [f32; 3], bad: f32) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.exr");
    let mut img = turbid_core::Image::new(4, 4, &["R", "G", "B"]);
    for (c, value) in values.into_iter().enumerate() {
        for v in img.plane_at_mut(c).iter_mut() {
            *v = value;
        }
    }
    img.plane_at_mut(1)[5] = bad;
    write_hostile_exr(&path, &img);
    std::fs::read(&path).unwrap()
}

/// Writes an image as EXR with the `exr` crate itself: turbid-core refuses to write the NaN and
/// infinite values these inputs must carry.
fn write_hostile_exr(path: &Path, img: &turbid_core::Image) {
    use exr::prelude::{AnyChannel, AnyChannels, Encoding, FlatSamples, Layer, LayerAttributes, WritableImage};
    let channels = img
        .channel_names()
        .iter()
        .map(|n| AnyChannel::new(n.as_str(), FlatSamples::F32(img.plane(n).unwrap().to_vec())))
        .collect();
    let layer = Layer::new(
        (img.width(), img.height()),
        LayerAttributes::default(),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(channels),
    );
    exr::prelude::Image::from_layer(layer).write().to_file(path).unwrap();
}

#[test]
fn bad_mesh_and_texture_files_are_refused_naming_the_asset() {
    let mesh = |file: &str| with_object(&format!(r#"shape = {{ type = "mesh", file = "{file}" }}"#));
    let obj = triangle_obj(Some("m.mtl"));
    let kd = "newmtl bad\nKd 50 -3 nan\n";
    render_refused(
        "MTL Kd 50 -3 nan",
        &mesh("m.obj"),
        &[("m.obj", obj.as_bytes()), ("m.mtl", kd.as_bytes())],
        "objects[1].shape.file",
    );
    render_refused(
        "empty OBJ",
        &mesh("e.obj"),
        &[("e.obj", b"# no geometry\n")],
        "holds no triangles",
    );
    render_refused(
        "OBJ with a NaN vertex",
        &mesh("n.obj"),
        &[("n.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")],
        "objects[1].shape.file",
    );
    render_refused("missing mesh", &mesh("none.obj"), &[], "objects[1].shape.file");
    render_refused(
        "unknown mesh format",
        &mesh("m.stl"),
        &[("m.stl", b"solid x\n")],
        "objects[1].shape.file",
    );
    let bin = triangle_bin();
    let cycle = gltf_with_children("[0]");
    render_refused(
        "glTF node that is its own child",
        &mesh("c.gltf"),
        &[("c.gltf", cycle.as_bytes()), ("tri.bin", &bin)],
        "objects[1].shape.file",
    );
    let two_cycle = gltf_with_children("[1]");
    render_refused(
        "glTF nodes that are each other's child",
        &mesh("c2.gltf"),
        &[("c2.gltf", two_cycle.as_bytes()), ("tri.bin", &bin)],
        "nodes must form trees",
    );
    let textured = with_object(
        r#"shape = { type = "rectangle", center = [0, 0, 0.1], size = [1, 1] }
material = { type = "diffuse", texture = "t.exr" }"#,
    );
    let nan_texels = exr_bytes([0.5, 0.5, 0.5], f32::NAN);
    render_refused(
        "NaN texel",
        &textured,
        &[("t.exr", &nan_texels)],
        "objects[1].material.texture",
    );
    let bright = exr_bytes([0.5, 0.5, 0.5], 3e38);
    render_refused("texel 3e38", &textured, &[("t.exr", &bright)], "texel (1, 1)");
}

#[test]
fn render_flags_are_checked_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("ok.toml");
    std::fs::write(&scene, BASE).unwrap();
    let out = dir.path().join("out");
    for (case, extra, expect) in [
        ("threads 100000", vec!["--threads", "100000"], "4 per available core"),
        ("threads 0", vec!["--threads", "0"], "--threads"),
        ("name with ..", vec!["--name", "../../x"], "--name"),
        ("name with a slash", vec!["--name", "a/b"], "--name"),
        ("hidden name", vec!["--name", ".x"], "--name"),
        ("resolution 0x6", vec!["--resolution", "0x6"], "--resolution"),
        ("spp 0", vec!["--spp", "0"], "render.spp"),
    ] {
        let mut args = vec!["render", s(&scene), "--out", s(&out)];
        args.extend(extra);
        let o = turbid(&args);
        assert_refused(&o, case, &[expect]);
        assert!(is_empty_or_missing(&out), "{case}: nothing is written");
    }
    assert!(!dir.path().join("x.exr").exists() && !dir.path().parent().unwrap().join("x.exr").exists());
    // `--out` naming a file fails at once, not after the render.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "keep").unwrap();
    // A render of some 30 M paths, many seconds on any machine of ours.
    let slow = BASE
        .replace("resolution = [8, 6]", "resolution = [1000, 1000]")
        .replace("spp = 1", "spp = 32");
    std::fs::write(&scene, slow).unwrap();
    let t = std::time::Instant::now();
    let o = turbid(&["render", s(&scene), "--out", s(&file)]);
    assert_refused(&o, "--out is a file", &["--out", "a-file", "not a folder"]);
    assert!(t.elapsed().as_secs_f64() < 3.0, "refused only after {:?}", t.elapsed());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
}

#[test]
fn a_render_removes_stale_temporaries_and_leaves_no_partial_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, BASE).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // Process ids above 2^22 never exist on Linux: these are a killed run's leftovers.
    let stale = [".4194399.s.exr.tmp.exr", ".s.4194399.partial.png"];
    for f in stale {
        std::fs::write(out.join(f), "partial").unwrap();
    }
    let unrelated = out.join(".4194399.other.exr.tmp.exr");
    std::fs::write(&unrelated, "not ours").unwrap();
    let o = turbid(&["render", s(&scene), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, [".4194399.other.exr.tmp.exr", "s.exr", "s.json", "s.png"]);
    assert_finite_exr(&out.join("s.exr"));
}

const SPEC: &str = r#"
[dataset]
scene = "base.toml"
count = 4
seed = 1

[water]
levels = [
  { name = "a", absorption = 0.1, scattering = 0.2 },
  { name = "b", absorption = 0.2, scattering = 0.2 },
  { name = "c", absorption = 0.3, scattering = 0.2 },
  { name = "d", absorption = 0.4, scattering = 0.2 },
]
"#;

/// Runs `turbid dataset` on `spec` (beside `BASE` as base.toml); asserts the refusal naming
/// `spec.toml` and `key`.
fn dataset_refused(case: &str, spec: &str, extra: &[&str], key: &str) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("base.toml"), BASE).unwrap();
    let path = dir.path().join("spec.toml");
    std::fs::write(&path, spec).unwrap();
    let out = dir.path().join("out");
    let mut args = vec!["dataset", s(&path), "--out", s(&out)];
    args.extend_from_slice(extra);
    let o = turbid(&args);
    assert_refused(&o, case, &[key]);
    if !extra.contains(&"--threads") {
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("spec.toml"),
            "{case}: names the spec"
        );
    }
    assert!(is_empty_or_missing(&out), "{case}: nothing is written");
}

#[test]
fn a_bad_dataset_spec_is_blamed_on_its_own_key() {
    let sp = |from: &str, to: &str| {
        assert!(SPEC.contains(from), "{from}");
        SPEC.replace(from, to)
    };
    for (case, spec, key) in [
        (
            "level 3 absorption negative",
            sp("absorption = 0.4", "absorption = -0.4"),
            "water.levels[3].absorption",
        ),
        (
            "level 3 absorption nan",
            sp("absorption = 0.4", "absorption = nan"),
            "water.levels[3].absorption",
        ),
        (
            "level 2 scattering 1e9",
            sp(
                "name = \"c\", absorption = 0.3, scattering = 0.2",
                "name = \"c\", absorption = 0.3, scattering = 1e9",
            ),
            "water.levels[2].scattering",
        ),
        (
            "level 1 phase g 0.9999999",
            sp(
                "name = \"b\", absorption = 0.2, scattering = 0.2",
                "name = \"b\", absorption = 0.2, scattering = 0.2, phase = { type = \"henyey-greenstein\", g = 0.9999999 }",
            ),
            "water.levels[1].phase",
        ),
        (
            "level scale nan",
            sp(
                "name = \"a\", absorption = 0.1",
                "name = \"a\", absorption = 0.1, absorption_scale = nan",
            ),
            "water.levels[0].absorption_scale",
        ),
        (
            "phase_g 0.9999999",
            format!("{SPEC}phase_g = 0.9999999\n"),
            "water.phase_g",
        ),
        ("count 0", sp("count = 4", "count = 0"), "dataset.count"),
        (
            "range nan",
            format!("{SPEC}\n[camera]\nrange_m = nan\n"),
            "camera.range_m",
        ),
        (
            "target with 4 elements",
            format!("{SPEC}\n[camera]\nrange_m = 2.0\ntarget = [0, 0, 0, 1]\n"),
            "camera.target",
        ),
        (
            "jitter nan",
            format!("{SPEC}\n[camera]\nrange_m = 2.0\ntarget_jitter_m = [0, nan, 0]\n"),
            "camera.target_jitter_m",
        ),
    ] {
        dataset_refused(case, &spec, &[], key);
    }
    dataset_refused(
        "dataset threads 100000",
        SPEC,
        &["--threads", "100000"],
        "4 per available core",
    );
}

#[test]
fn a_second_dataset_run_into_a_locked_folder_is_refused_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("base.toml"), BASE).unwrap();
    let spec = dir.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // This test process plays the first run: it holds the folder's lock.
    let lock_path = out.join(".manifest.json.lock");
    let lock = std::fs::File::create(&lock_path).unwrap();
    lock.try_lock().unwrap();
    std::fs::write(&lock_path, "pid 424242\n").unwrap();
    let o = turbid(&["dataset", s(&spec), "--out", s(&out), "--resume"]);
    assert_refused(
        &o,
        "locked folder",
        &["pid 424242", "another turbid dataset run", "out"],
    );
    assert!(!out.join("manifest.json").exists());
    drop(lock);
    // Once the holder is gone the folder can be written.
    let o = turbid(&["dataset", s(&spec), "--out", s(&out), "--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("manifest.json").is_file());
    let frames: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "exr"))
        .collect();
    assert_eq!(frames.len(), 4, "{frames:?}");
    for f in &frames {
        assert_finite_exr(f);
    }
}

fn write_exr(path: &Path, bad: Option<f32>) {
    let mut img = turbid_core::Image::new(8, 6, &["R", "G", "B"]);
    for c in 0..3 {
        for (i, v) in img.plane_at_mut(c).iter_mut().enumerate() {
            *v = 0.1 + 0.01 * (i % 7) as f32 + 0.05 * c as f32;
        }
    }
    if let Some(b) = bad {
        img.plane_at_mut(2)[13] = b;
    }
    write_hostile_exr(path, &img);
}

fn write_png(path: &Path, shade: u8) {
    let mut img = turbid_core::Image::new(8, 6, &["R", "G", "B"]);
    for c in 0..3 {
        for v in img.plane_at_mut(c).iter_mut() {
            *v = shade as f32 / 255.0;
        }
    }
    img.write_png(path).unwrap();
}

#[test]
fn enhance_refuses_non_finite_inputs_and_outputs_that_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (nan, inf, ok) = (d.join("nan.exr"), d.join("inf.exr"), d.join("ok.exr"));
    write_exr(&nan, Some(f32::NAN));
    write_exr(&inf, Some(f32::INFINITY));
    write_exr(&ok, None);
    let out = d.join("o.png");
    for (case, input) in [("NaN pixel", &nan), ("infinite pixel", &inf)] {
        let o = turbid(&["enhance", "dcp", s(input), "--out", s(&out)]);
        assert_refused(&o, case, &[s(input), "channel B at pixel (5, 1)"]);
        assert!(!out.exists(), "{case}: nothing is written");
    }
    // Sea-thru's range map with a NaN.
    let range = d.join("range.exr");
    let mut z = turbid_core::Image::new(8, 6, &["Z"]);
    z.plane_at_mut(0).fill(2.0);
    z.plane_at_mut(0)[3] = f32::NAN;
    write_hostile_exr(&range, &z);
    let o = turbid(&["enhance", "sea-thru", s(&ok), "--range", s(&range), "--out", s(&out)]);
    assert_refused(&o, "NaN range", &["range.exr", "pixel (3, 0)"]);
    // The output is the input.
    let before = std::fs::read(&ok).unwrap();
    let o = turbid(&["enhance", "grey-world", s(&ok), "--out", s(&ok)]);
    assert_refused(&o, "--out is the input", &["would overwrite the input", "ok.exr"]);
    assert_eq!(std::fs::read(&ok).unwrap(), before, "the input is kept");
    // An unknown output kind fails before anything is computed.
    let o = turbid(&["enhance", "grey-world", s(&ok), "--out", s(&d.join("o.txt"))]);
    assert_refused(&o, "--out .txt", &["o.txt", ".png or .exr"]);

    // A sequence into its own folder, and two inputs of one file name.
    let (a, b) = (d.join("a"), d.join("b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    for (k, dir) in [&a, &b].iter().enumerate() {
        write_png(&dir.join("f0.png"), 90 + k as u8);
        write_png(&dir.join("f1.png"), 100 + k as u8);
    }
    let originals = std::fs::read(a.join("f0.png")).unwrap();
    let o = turbid(&["enhance", "sun-flicker", s(&a), "--out", s(&a)]);
    assert_refused(
        &o,
        "sequence --out is its input folder",
        &["would overwrite the input", "f0.png"],
    );
    assert_eq!(std::fs::read(a.join("f0.png")).unwrap(), originals);
    let seq_out = d.join("seq");
    let o = turbid(&[
        "enhance",
        "sun-flicker",
        s(&a.join("f0.png")),
        s(&b.join("f0.png")),
        "--out",
        s(&seq_out),
    ]);
    assert_refused(&o, "two inputs of one name", &["would both be written", "f0.png"]);
    assert!(is_empty_or_missing(&seq_out));
}

#[test]
fn calibrate_refuses_bad_correspondences_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("calib.json");
    let view = |obj: &str, img: &str| format!(r#"{{ "name": "v0", "object_points": {obj}, "image_points": {img} }}"#);
    let file = |views: &str| format!(r#"{{ "image_width": 64, "image_height": 48, "views": [{views}] }}"#);
    let square_obj = "[[0,0,0],[0.1,0,0],[0,0.1,0],[0.1,0.1,0],[0.05,0.05,0],[0.02,0.07,0]]";
    let square_img = "[[10,10],[50,10],[10,40],[50,40],[30,25],[18,32]]";
    for (case, text, expect) in [
        ("not JSON", "{ nope".to_string(), "not a correspondences file"),
        (
            "unknown key",
            r#"{ "image_width": 64, "image_height": 48, "views": [], "extra": 1 }"#.to_string(),
            "extra",
        ),
        ("no views", file(""), "views"),
        ("lengths differ", file(&view(square_obj, "[[10,10],[50,10]]")), "views"),
        (
            "huge points",
            file(&view(
                square_obj,
                "[[1e300,10],[50,1e300],[10,40],[50,40],[30,25],[18,32]]",
            )),
            "corr.json",
        ),
        (
            "a point with 3 image coordinates",
            file(&view(square_obj, "[[10,10,1],[50,10],[10,40],[50,40],[30,25],[18,32]]")),
            "corr.json",
        ),
        (
            "number out of range",
            file(&view(square_obj, "[[1e999,10]]")),
            "corr.json",
        ),
    ] {
        let path = dir.path().join("corr.json");
        std::fs::write(&path, &text).unwrap();
        let o = turbid(&["calibrate", "--model", "pinhole", s(&path), "--out", s(&out)]);
        assert_refused(&o, case, &["corr.json", expect]);
        assert!(!out.exists(), "{case}: nothing is written");
    }
    let _ = square_img;
}

fn results(scores: &str) -> String {
    format!(r#"{{ "scores": {scores} }}"#)
}

#[test]
fn regress_and_bench_refuse_holes_in_the_gate() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| -> PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let good = write(
        "good.json",
        &results(r#"{ "dcp/psnr": { "metric": "psnr", "value": 20.0 } }"#),
    );
    for (case, text, expect) in [
        (
            "null score",
            results(r#"{ "dcp/psnr": { "metric": "psnr", "value": null } }"#),
            "scores.\"dcp/psnr\".value is null",
        ),
        ("empty scores", results("{}"), "\"scores\" is empty"),
        ("no scores", "{}".to_string(), "no \"scores\""),
        ("not JSON", "[".to_string(), "not JSON"),
        (
            "a score without a metric",
            results(r#"{ "dcp/psnr": { "value": 1.0 } }"#),
            "scores.\"dcp/psnr\"",
        ),
    ] {
        let bad = write("bad.json", &text);
        let o = turbid(&["regress", "--baseline", s(&bad), "--current", s(&good)]);
        assert_refused(&o, &format!("{case} as the baseline"), &["bad.json", expect]);
        let o = turbid(&["regress", "--baseline", s(&good), "--current", s(&bad)]);
        assert_refused(&o, &format!("{case} as the current run"), &["bad.json", expect]);
    }
    let t = std::time::Instant::now();
    let missing = dir.path().join("missing/dir/p.json");
    let o = turbid(&["bench", "--perf", "--json", s(&missing), "--spp", "1", "--repeats", "1"]);
    assert_refused(&o, "bench --json in a missing folder", &["missing/dir/p.json"]);
    assert!(t.elapsed().as_secs_f64() < 10.0, "refused only after {:?}", t.elapsed());
    let o = turbid(&[
        "bench",
        "--suite",
        "tiny",
        "--algorithms",
        "",
        "--out",
        s(&dir.path().join("b")),
    ]);
    assert_refused(&o, "bench --algorithms \"\"", &["--algorithms"]);
    assert!(!dir.path().join("b").exists());
}
