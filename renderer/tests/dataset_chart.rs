//! colorchecker-ranges' ground truth: the patch quads written for each frame (exact projection of
//! the patch corners) enclose the rendered patches. At the centre of every patch's quad the
//! rendered albedo layer (the reflectance hit by the pixel's centre ray) is that patch's reference
//! colour, and one pixel outside the middle of each edge it is the chart's black frame, so the
//! quads are right to about a pixel and the patches are in chart order and orientation.

use turbid_render::build::build_scene;
use turbid_render::color_checker::FRAME_REFLECTANCE;
use turbid_render::dataset::DatasetPlan;
use turbid_render::dataset::chart::chart_patches;
use turbid_render::integrator::IntegratorSettings;
use turbid_render::render::{RenderOptions, render};

#[test]
fn colorchecker_patch_quads_enclose_the_rendered_patches() {
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/datasets/colorchecker-ranges.toml"
    );
    let plan = DatasetPlan::load(spec.as_ref()).unwrap();
    let chart = plan.spec.color_checker.clone().unwrap();
    // Frame 0: clear water, the nearest range.
    let mut frame = plan.frame(0);
    frame.description.render.spp = 1;
    frame.description.render.resolution = [320, 240];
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
    let w = scene.camera.width as i64;
    let planes = ["albedo.R", "albedo.G", "albedo.B"].map(|n| img.plane(n).unwrap());
    let albedo = |x: f64, y: f64| -> [f32; 3] {
        let i = (y.floor() as i64 * w + x.floor() as i64) as usize;
        planes.map(|p| p[i])
    };
    let patches = chart_patches(&chart, &scene.camera, &scene.pose);
    let mut seen = 0;
    for p in patches.iter().filter(|p| p.in_image) {
        let q = p.pixel_quad.map(|c| c.unwrap());
        let centre = q
            .iter()
            .fold([0.0, 0.0], |a, c| [a[0] + 0.25 * c[0], a[1] + 0.25 * c[1]]);
        let got = albedo(centre[0], centre[1]);
        for c in 0..3 {
            assert!(
                (got[c] - p.srgb_d65[c]).abs() < 1e-6,
                "patch {} centre: {got:?} vs {:?}",
                p.id,
                p.srgb_d65
            );
        }
        // One pixel beyond the middle of each edge, away from the centre.
        for k in 0..4 {
            let (a, b) = (q[k], q[(k + 1) % 4]);
            let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            let (dx, dy) = (mid[0] - centre[0], mid[1] - centre[1]);
            let n = (dx * dx + dy * dy).sqrt();
            let out = albedo(mid[0] + 1.0 * dx / n, mid[1] + 1.0 * dy / n);
            assert!(
                out.iter().all(|v| (v - FRAME_REFLECTANCE).abs() < 1e-6),
                "patch {} edge {k}: {out:?} is not the frame",
                p.id
            );
        }
        seen += 1;
    }
    assert_eq!(seen, 24, "every patch is in the image");
}
