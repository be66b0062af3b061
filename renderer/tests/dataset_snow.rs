//! Marine snow in datasets: `[marine_snow]` adds `count` small spheres in a box in front of the
//! camera (camera frame: depth in [near, far], half-width growing linearly to `half_width_m` at
//! `far`), with radii drawn from the given distribution; the particles are placed from the frame
//! seed alone and show up in the rendered range layer.

use glam::DVec3;
use turbid_core::camera::Pose;
use turbid_render::build::build_scene;
use turbid_render::dataset::DatasetPlan;
use turbid_render::description::ShapeSpec;
use turbid_render::integrator::IntegratorSettings;
use turbid_render::render::{RenderOptions, render};

const SPEC: &str = r#"
[dataset]
scene = "SCENES/sandy-plain.toml"
count = 3
seed = 5
resolution = [160, 120]
spp = 1

[marine_snow]
count = 400
radius_m = { log_uniform = [0.002, 0.01] }
near_m = 0.3
far_m = 1.5
half_width_m = 0.8
"#;

fn plan() -> DatasetPlan {
    let dir = tempfile::tempdir().unwrap();
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes");
    let path = dir.path().join("snow.toml");
    std::fs::write(&path, SPEC.replace("SCENES", scenes)).unwrap();
    DatasetPlan::load(&path).unwrap()
}

/// (camera-frame centre, radius) of every particle of frame `i`.
fn particles(plan: &DatasetPlan, i: u64) -> (Vec<(DVec3, f64)>, Pose) {
    let f = plan.frame(i);
    let c = &f.description.camera;
    let pose = Pose::look_at(
        DVec3::from_array(c.position.map(f64::from)),
        DVec3::from_array(c.look_at.map(f64::from)),
        DVec3::from_array(c.up.map(f64::from)),
    )
    .unwrap();
    let inv = pose.inverse();
    let base = turbid_render::build::load_description(&plan.scene_path)
        .unwrap()
        .objects
        .len();
    let snow = f.description.objects[base..]
        .iter()
        .map(|o| match o.shape {
            ShapeSpec::Sphere { center, radius } => (
                inv.transform_point(DVec3::from_array(center.map(f64::from))),
                radius as f64,
            ),
            _ => panic!("not a particle"),
        })
        .collect();
    (snow, pose)
}

#[test]
fn particles_fill_the_box_with_the_size_distribution() {
    let plan = plan();
    let (snow, _) = particles(&plan, 0);
    assert_eq!(snow.len(), 400);
    for (c, r) in &snow {
        assert!(c.z >= 0.3 - 1e-5 && c.z <= 1.5 + 1e-5, "depth {}", c.z);
        let half = 0.8 * c.z / 1.5 + 1e-5;
        assert!(c.x.abs() <= half && c.y.abs() <= half, "{c} outside the box");
        assert!((0.002 - 1e-7..=0.01 + 1e-7).contains(r), "radius {r}");
    }
    // Log-uniform radii: ln r is uniform on [ln a, ln b]; its sample mean is within 4 standard
    // errors ((ln b − ln a)/√12/√n) of the midpoint.
    let (la, lb) = (0.002f64.ln(), 0.01f64.ln());
    let n = snow.len() as f64;
    let mean = snow.iter().map(|(_, r)| r.ln()).sum::<f64>() / n;
    let se = (lb - la) / 12f64.sqrt() / n.sqrt();
    assert!((mean - 0.5 * (la + lb)).abs() < 4.0 * se, "mean ln r {mean}");
    // Depths uniform on [near, far]: mean within 4 standard errors of the middle.
    let mz = snow.iter().map(|(c, _)| c.z).sum::<f64>() / n;
    assert!(
        (mz - 0.9).abs() < 4.0 * 1.2 / 12f64.sqrt() / n.sqrt(),
        "mean depth {mz}"
    );
    // The frame seed alone places them: regenerating gives the same field, another frame another.
    assert_eq!(particles(&plan, 0).0, snow);
    assert_ne!(particles(&plan, 1).0, snow);
}

#[test]
fn particles_are_rendered_in_front_of_the_seafloor() {
    let plan = plan();
    let frame = plan.frame(0);
    let scene = build_scene(&frame.description, &plan.scene_path).unwrap();
    let options = RenderOptions {
        spp: 1,
        seed: 1,
        threads: None,
        integrator: IntegratorSettings {
            max_depth: 1,
            rr_depth: 8,
            equiangular: false,
            ..Default::default()
        },
        progress: false,
        target_noise: None,
        backscatter_kernel: None,
    };
    let img = render(&scene, &options).unwrap().image;
    let z = img.plane("Z").unwrap();
    // The camera is 2 m above the plain: ranges below 1.5 m + r are particle hits.
    let hits = z.iter().filter(|&&r| r < 1.52).count();
    let nearest = z.iter().cloned().fold(f32::INFINITY, f32::min);
    assert!(hits > 40, "only {hits} pixels see a particle");
    assert!(nearest > 0.3 - 0.011, "a hit at {nearest} m is nearer than the box");
}
