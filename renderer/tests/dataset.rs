//! Datasets: the union of shards equals the full run bit for bit; the grid design covers every
//! combination; bad specs fail before anything is rendered, naming the file and the key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use turbid_render::dataset::{DatasetError, DatasetPlan, GenerateOptions, Manifest, Shard, generate};

const BASE: &str = r#"
[render]
resolution = [32, 24]
spp = 4
seed = 1
max_depth = 3

[camera]
position = [0.0, -2.0, 1.0]
look_at = [0.0, 0.0, 0.0]
fov_deg = 60.0

[water]
absorption = 0.2
scattering = 0.3

[[lights]]
type = "point"
frame = "camera"
position = [0.2, 0.0, 0.0]
intensity = 5.0

[[objects]]
shape = { type = "rectangle", center = [0.0, 0.0, 0.0], size = [6.0, 6.0] }
material = { type = "checkerboard", a = [0.8, 0.7, 0.5], b = [0.2, 0.2, 0.2], squares = 8.0 }

[[objects]]
shape = { type = "sphere", center = [0.0, 0.0, 0.3], radius = 0.3 }
"#;

const SPEC: &str = r#"
[dataset]
scene = "base.toml"
count = 7
seed = 11

[[water.levels]]
name = "clear"
absorption_scale = 0.2
scattering_scale = 0.1

[[water.levels]]
name = "murky"
scattering_scale = 3.0

[camera]
range_m = { levels = [1.5, 2.5] }
azimuth_deg = { uniform = [-30.0, 30.0] }
elevation_deg = { uniform = [25.0, 45.0] }

[lights]
intensity_scale = { log_uniform = [0.5, 2.0] }
"#;

fn write_spec(dir: &Path, spec: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let path = dir.join("spec.toml");
    std::fs::write(&path, spec).unwrap();
    path
}

fn options(out: &Path, shard: Option<Shard>) -> GenerateOptions {
    GenerateOptions {
        out: out.to_path_buf(),
        shard,
        resume: false,
        threads: Some(1),
        progress: false,
    }
}

/// Every frame file's bytes by name; in the JSON sidecars the timings (the only bytes that
/// depend on the run) are removed.
fn frame_files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if !name.starts_with("frame-") {
            continue;
        }
        let bytes = std::fs::read(dir.join(&name)).unwrap();
        let bytes = if name.ends_with(".json") {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            let m = v.as_object_mut().unwrap();
            m.remove("stats");
            m.remove("paths_per_second");
            serde_json::to_vec(&v).unwrap()
        } else {
            bytes
        };
        out.insert(name, bytes);
    }
    out
}

#[test]
fn the_union_of_shards_equals_the_full_run_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = write_spec(tmp.path(), SPEC);
    let plan = DatasetPlan::load(&spec).unwrap();
    let full = tmp.path().join("full");
    let report = generate(&plan, &options(&full, None)).unwrap();
    assert_eq!(report.rendered, 7);
    let sharded = tmp.path().join("sharded");
    for k in 1..=3 {
        let shard = Shard { index: k, count: 3 };
        let r = generate(&plan, &options(&sharded, Some(shard))).unwrap();
        let m = Manifest::read(&sharded.join(format!("manifest-{k}-of-3.json"))).unwrap();
        let listed: Vec<u64> = m.frames.iter().map(|f| f.index).collect();
        let expected: Vec<u64> = (0..7).filter(|i| i % 3 == (k - 1) as u64).collect();
        assert_eq!(listed, expected, "shard {k}");
        assert_eq!(r.rendered, expected.len() as u64);
    }
    let (a, b) = (frame_files(&full), frame_files(&sharded));
    assert_eq!(a.len(), 7 * 3);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs between the full run and the shards");
    }
    // The manifest's checksums are those of the files, and frames differ from each other.
    let m = Manifest::read(&full.join("manifest.json")).unwrap();
    assert!(m.damaged_frames(&full).is_empty());
    assert_eq!(m.frames.len(), 7);
    assert_ne!(m.frames[0].files[0].sha256, m.frames[1].files[0].sha256);
    assert_eq!(m.spec, SPEC);
    // A finished run refuses to start again without resume, and resuming renders nothing.
    assert!(matches!(
        generate(&plan, &options(&full, None)),
        Err(DatasetError::Output { .. })
    ));
    let again = generate(
        &plan,
        &GenerateOptions {
            resume: true,
            ..options(&full, None)
        },
    )
    .unwrap();
    assert_eq!((again.rendered, again.skipped), (0, 7));
    // A damaged file is found and its frame rendered again, identical.
    let victim = full.join("frame-00004.exr");
    let original = std::fs::read(&victim).unwrap();
    std::fs::write(&victim, b"truncated").unwrap();
    let repair = generate(
        &plan,
        &GenerateOptions {
            resume: true,
            ..options(&full, None)
        },
    )
    .unwrap();
    assert_eq!((repair.rendered, repair.repaired), (1, 1));
    assert_eq!(std::fs::read(&victim).unwrap(), original);
}

#[test]
fn the_grid_design_visits_every_combination_and_seeds_differ() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = SPEC.replace("count = 7", "count = 4");
    let plan = DatasetPlan::load(&write_spec(tmp.path(), &spec)).unwrap();
    let combos: std::collections::BTreeSet<(String, String)> = (0..4)
        .map(|i| {
            let p = plan.frame(i).parameters;
            (p["water.level"].to_string(), p["camera.range_m"].to_string())
        })
        .collect();
    assert_eq!(combos.len(), 4);
    let f = plan.frame(3);
    assert_eq!(f.description.render.seed, f.seed);
    assert_ne!(plan.frame(2).seed, f.seed);
    // Frame 3 alone is the same whatever came before (no state between frames).
    assert_eq!(
        format!("{:?}", plan.frame(3).description),
        format!("{:?}", f.description)
    );
    let az = f.parameters["camera.azimuth_deg"].as_f64().unwrap();
    assert!((-30.0..=30.0).contains(&az));
}

/// `design = "latin"`: 2 waters × 2 setups and 2 ranges in 4 frames, the range level the sum
/// of the water's and the setup's modulo 2, so that every (water, setup), (water, range) and
/// (setup, range) pair occurs, each once.
#[test]
fn the_latin_design_meets_each_range_once_per_water_and_setup() {
    let tmp = tempfile::tempdir().unwrap();
    let setups = "\n[[lights.setups]]\nname = \"one\"\nlights = [{ type = \"point\", position = [0, 0, 0], intensity = 1.0 }]\n\n[[lights.setups]]\nname = \"two\"\nlights = [{ type = \"point\", position = [0, 0, 0], intensity = 2.0 }]\n";
    let spec = format!("{}{setups}", SPEC.replace("count = 7", "count = 4\ndesign = \"latin\""));
    let plan = DatasetPlan::load(&write_spec(tmp.path(), &spec)).unwrap();
    let frames: Vec<[String; 3]> = (0..4)
        .map(|i| {
            let p = plan.frame(i).parameters;
            ["water.level", "lights.setup", "camera.range_m"].map(|k| p[k].to_string())
        })
        .collect();
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        let pairs: std::collections::BTreeSet<_> = frames.iter().map(|f| (&f[a], &f[b])).collect();
        assert_eq!(pairs.len(), 4, "axes {a}, {b}: {frames:?}");
    }
    assert_eq!(plan.combinations(), 4);
    let e = load_err(&spec.replace("range_m = { levels = [1.5, 2.5] }", "range_m = 2.0"));
    assert!(e.contains("dataset.design") && e.contains("latin"), "{e}");
}

fn load_err(spec: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let path = write_spec(tmp.path(), spec);
    match DatasetPlan::load(&path) {
        Ok(_) => panic!("the spec should have been refused:\n{spec}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_specs_fail_before_rendering_with_the_file_and_the_key() {
    let e = load_err(&SPEC.replace("uniform = [-30.0, 30.0]", "uniform = [30.0, -30.0]"));
    assert!(
        e.contains("spec.toml") && e.contains("camera.azimuth_deg") && e.contains("empty"),
        "{e}"
    );
    let e = load_err(&SPEC.replace("levels = [1.5, 2.5]", "levels = [0.0, 2.5]"));
    assert!(e.contains("camera.range_m") && e.contains("allowed range"), "{e}");
    let e = load_err(&SPEC.replace("uniform = [25.0, 45.0]", "uniform = [25.0, 95.0]"));
    assert!(e.contains("camera.elevation_deg"), "{e}");
    let e = load_err(&SPEC.replace("log_uniform = [0.5, 2.0]", "log_uniform = [0.0, 2.0]"));
    assert!(e.contains("lights.intensity_scale") && e.contains("lo > 0"), "{e}");
    let e = load_err(&SPEC.replace("[lights]", "[lights]\nbrightness = 2.0"));
    assert!(
        e.contains("spec.toml") && e.contains("unknown field `brightness`"),
        "{e}"
    );
    let e = load_err(&SPEC.replace("uniform = [-30.0, 30.0]", "gaussian = [0.0, 3.0]"));
    assert!(
        e.contains("camera.azimuth_deg") && e.contains("unknown distribution `gaussian`"),
        "{e}"
    );
    let e = load_err(&SPEC.replace("base.toml", "no-such-scene.toml"));
    assert!(e.contains("dataset.scene") && e.contains("no-such-scene.toml"), "{e}");
    let e = load_err(&format!(
        "{SPEC}\n[[lights.setups]]\nname = \"x\"\nlights = [{{ type = \"point\", position = [0, 0, 0], intensity = 1.0, spectrum = \"no-such-led\" }}]\n"
    ));
    assert!(e.contains("lights[0].spectrum") && e.contains("no-such-led"), "{e}");
    // A missing mesh of the base scene is found by loading the spec.
    let tmp = tempfile::tempdir().unwrap();
    let path = write_spec(tmp.path(), SPEC);
    std::fs::write(
        tmp.path().join("base.toml"),
        format!("{BASE}\n[[objects]]\nshape = {{ type = \"mesh\", file = \"assets/amphora-missing.obj\" }}\n"),
    )
    .unwrap();
    let e = DatasetPlan::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("objects[2].shape.file") && e.contains("amphora-missing.obj"),
        "{e}"
    );
    assert!(!tmp.path().join("out").exists());
}

/// `camera.attenuation_lengths` places the camera at L / c(550 nm) of each frame's own water:
/// c = 0.2·0.2 + 0.3·0.1 = 0.07 /m in `clear` and 0.2 + 0.3·3 = 1.1 /m in `murky` (the base
/// scene's a = 0.2, b = 0.3 times the levels' scales).
#[test]
fn attenuation_lengths_scale_the_range_by_each_water() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = SPEC.replace("count = 7", "count = 4").replace(
        "range_m = { levels = [1.5, 2.5] }",
        "attenuation_lengths = { levels = [1.0, 3.0] }",
    );
    let plan = DatasetPlan::load(&write_spec(tmp.path(), &spec)).unwrap();
    for i in 0..4 {
        let f = plan.frame(i);
        let p = &f.parameters;
        let c = match p["water.level"].as_str().unwrap() {
            "clear" => 0.07,
            _ => 1.1,
        };
        let lengths = p["camera.attenuation_lengths"].as_f64().unwrap();
        assert_eq!(lengths, [1.0, 3.0][i as usize / 2], "frame {i}");
        let d = &f.description.camera;
        let range: f64 = (0..3)
            .map(|k| (d.position[k] - d.look_at[k]) as f64)
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        assert!(
            (range - lengths / c).abs() < 1e-4 * range,
            "frame {i}: {range} m, want {}",
            lengths / c
        );
        assert!((p["camera.range_m"].as_f64().unwrap() - lengths / c).abs() < 1e-4 * range);
    }
    let e = load_err(&SPEC.replace(
        "range_m = { levels = [1.5, 2.5] }",
        "range_m = { levels = [1.5, 2.5] }\nattenuation_lengths = 2.0",
    ));
    assert!(
        e.contains("camera.attenuation_lengths") && e.contains("not both"),
        "{e}"
    );
}

/// `dataset.estimator`, `.photons` and `.backscatter_kernel` set every frame's `[render]`; a
/// kernel radius out of range is refused before anything renders, naming the key.
#[test]
fn estimator_overrides_reach_every_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = SPEC.replace(
        "count = 7",
        "count = 3\nestimator = \"photons\"\nphotons = 20000\nbackscatter_kernel = 3.0",
    );
    let plan = DatasetPlan::load(&write_spec(tmp.path(), &spec)).unwrap();
    for i in 0..3 {
        let r = &plan.frame(i).description.render;
        assert_eq!(
            r.estimator,
            turbid_render::description::EstimatorKind::Photons,
            "frame {i}"
        );
        assert_eq!((r.photons, r.backscatter_kernel), (20000, Some(3.0)), "frame {i}");
    }
    let e = load_err(&SPEC.replace("count = 7", "count = 7\nbackscatter_kernel = 0.5"));
    assert!(e.contains("render.backscatter_kernel"), "{e}");
}

/// `dataset.photon_radius_per_range` makes each frame's kernel radius that fraction of its
/// camera's distance to the target (1.5 or 2.5 m here); with `photon_radius`, or outside
/// (0, 1], it is refused, naming the key.
#[test]
fn the_photon_radius_follows_each_frames_range() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = SPEC.replace("count = 7", "count = 4\nphoton_radius_per_range = 0.1");
    let plan = DatasetPlan::load(&write_spec(tmp.path(), &spec)).unwrap();
    let radii: Vec<f32> = (0..4).map(|i| plan.frame(i).description.render.photon_radius).collect();
    for (r, want) in radii.iter().zip([0.15, 0.15, 0.25, 0.25]) {
        assert!((r - want).abs() < 1e-5, "{radii:?}");
    }
    let recorded = plan.frame(2).parameters["render.photon_radius"].as_f64().unwrap();
    assert!((recorded - 0.25).abs() < 1e-5, "{recorded}");
    for bad in [
        "photon_radius_per_range = 0.1\nphoton_radius = 0.2",
        "photon_radius_per_range = 1.5",
    ] {
        let e = load_err(&SPEC.replace("count = 7", &format!("count = 7\n{bad}")));
        assert!(e.contains("dataset.photon_radius_per_range"), "{e}");
    }
    let e = load_err(&SPEC.replace("count = 7", "count = 7\nphoton_radius_per_range = nan"));
    assert!(e.contains("photon_radius_per_range"), "{e}");
}

/// A light setup may bring a sun and sky instead of lamps, and a water level its own surface
/// height: the frames' descriptions carry them (and no lamps), and `dataset.photon_radius` sets
/// every frame's radius. A setup with neither lights nor a sun nor a sky, and a non-finite
/// surface height, are refused before anything renders, naming the key.
#[test]
fn setups_bring_the_sun_and_sky_and_levels_their_surface() {
    let tmp = tempfile::tempdir().unwrap();
    let sunlit = "[[lights.setups]]\nname = \"sun-sky\"\nsun = { elevation_deg = 50.0, irradiance_w_m2 = 800.0 }\nsky = { irradiance_w_m2 = 90.0 }\n\n[[lights.setups]]\nname = \"lamp\"\nlights = [{ type = \"point\", frame = \"camera\", position = [0.2, 0.0, 0.0], intensity = 5.0 }]\n";
    let spec = SPEC
        .replace("count = 7", "count = 4\nphoton_radius = 0.2")
        .replace("scattering_scale = 0.1", "scattering_scale = 0.1\nsurface_z = 3.0")
        .replace("scattering_scale = 3.0", "scattering_scale = 3.0\nsurface_z = 2.0")
        .replace("range_m = { levels = [1.5, 2.5] }", "range_m = 1.5")
        + sunlit;
    let plan = DatasetPlan::load(&write_spec(tmp.path(), &spec)).unwrap();
    for i in 0..4 {
        let d = &plan.frame(i).description;
        let sunlit = i / 2 == 0;
        assert_eq!(d.water.surface_z, Some([3.0, 2.0][i as usize % 2]), "frame {i}");
        assert_eq!(d.render.photon_radius, 0.2, "frame {i}");
        assert_eq!(
            d.sun.as_ref().map(|s| s.irradiance_w_m2),
            sunlit.then_some(800.0),
            "frame {i}"
        );
        assert_eq!(d.sky.is_some(), sunlit, "frame {i}");
        assert_eq!(d.lights.len(), usize::from(!sunlit), "frame {i}");
    }
    let e = load_err(&format!("{SPEC}\n[[lights.setups]]\nname = \"dark\"\n"));
    assert!(
        e.contains("lights.setups[0].lights") && e.contains("no sun or sky"),
        "{e}"
    );
    let e = load_err(&SPEC.replace("scattering_scale = 3.0", "scattering_scale = 3.0\nsurface_z = nan"));
    assert!(e.contains("water.levels[1].surface_z"), "{e}");
}
