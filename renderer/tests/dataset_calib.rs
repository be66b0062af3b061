//! calib-flatport's ground truth: the corner pixels written for each view (exact forward
//! projection through the flat port) lie on the board edges of the rendered clear-water image.
//!
//! No corner detector exists yet, so the edges are measured: in each image row a little above and
//! below a corner, the column of the vertical board edge through it is the number of pixels fully
//! on the left square's side plus the left-side coverage of the pixels in between (box filter),
//! coverage = (value − right level) / (left level − right level). A line through those columns,
//! evaluated at the corner's row, is the edge's column there; it must match the truth within 0.1 px.

use turbid_render::build::build_scene;
use turbid_render::dataset::DatasetPlan;
use turbid_render::dataset::truth::board_corners;
use turbid_render::integrator::IntegratorSettings;
use turbid_render::render::{RenderOptions, render};

#[test]
fn calib_flatport_corner_truth_lies_on_the_rendered_board_edges() {
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/datasets/calib-flatport.toml");
    let plan = DatasetPlan::load(spec.as_ref()).unwrap();
    let target = plan.spec.target.clone().unwrap();
    let mut frame = plan.frame(1);
    frame.description.render.spp = 96;
    let desc = &frame.description;
    let scene = build_scene(desc, &plan.scene_path).unwrap();
    assert!(matches!(
        scene.camera.housing,
        turbid_core::camera::Housing::FlatPort(_)
    ));
    let options = RenderOptions {
        spp: desc.render.spp,
        seed: desc.render.seed,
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
    let (w, h) = (scene.camera.width as i64, scene.camera.height as i64);
    let g = img.plane("G").unwrap();
    let at = |x: i64, y: i64| g[(y * w + x) as usize] as f64;
    let corners = board_corners(&target, &scene.camera, &scene.pose);
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for c in &corners {
        let Some([u, v]) = c.pixel else { continue };
        if !(u > 8.0 && v > 8.0 && u < w as f64 - 8.0 && v < h as f64 - 8.0) {
            continue;
        }
        // Rows whose centres are 2 to 4 px above and below the corner: there the vertical edge
        // separates two squares and the horizontal edge through the corner is out of the window.
        let mut pts = Vec::new();
        for dy in [-4i64, -3, -2, 2, 3, 4] {
            let row = (v - 0.5).round() as i64 + dy;
            let yc = row as f64 + 0.5;
            if (yc - v).abs() < 1.8 {
                continue;
            }
            let x0 = u.floor() as i64 - 3;
            let (left, right) = (at(x0, row), at(x0 + 6, row));
            if (left - right).abs() < 0.2 * left.max(right) {
                continue;
            }
            // Pixels x0+1 .. x0+5 hold the transition; x0 is fully on the left side.
            let cover: f64 = (x0 + 1..x0 + 6).map(|x| (at(x, row) - right) / (left - right)).sum();
            pts.push((yc, (x0 + 1) as f64 + cover));
        }
        if pts.len() < 5 {
            continue;
        }
        // Least-squares line x = a + b (y − v); a is the edge's column at the corner's row.
        let n = pts.len() as f64;
        let my = pts.iter().map(|p| p.0 - v).sum::<f64>() / n;
        let mx = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let b = pts.iter().map(|p| (p.0 - v - my) * (p.1 - mx)).sum::<f64>()
            / pts.iter().map(|p| (p.0 - v - my).powi(2)).sum::<f64>();
        let a = mx - b * my;
        worst = worst.max((a - u).abs());
        assert!(
            (a - u).abs() < 0.1,
            "corner {:?}: truth column {u:.3}, edge at {a:.3}",
            c.id
        );
        checked += 1;
    }
    assert!(checked >= 12, "only {checked} corners could be measured");
    eprintln!("{checked} corners, worst |edge − truth| = {worst:.3} px");
}
