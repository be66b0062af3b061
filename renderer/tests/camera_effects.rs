//! The renderer and turbid-core's camera models agree: a rolling shutter slants a vertical edge by
//! velocity × line delay, and a flat port puts an edge exactly where the core's forward projection
//! (an independent Newton solve of the refraction equations) says it is.
//!
//! Scene: a bright emitting half-plane x < X0 on a wall 2 m ahead, in clear water (no absorption
//! or scattering). In each image row the edge's position in pixels is the number of fully bright
//! pixels plus the coverage of the edge pixels (box filter), measured to a few hundredths of a
//! pixel at 256 spp.

use glam::{DVec2, DVec3};
use turbid_render::build::{build_scene, parse_description};
use turbid_render::integrator::IntegratorSettings;
use turbid_render::render::{RenderOptions, render};

fn scene_text(edge_x: f32, camera_extra: &str) -> String {
    format!(
        r#"
[render]
resolution = [64, 48]
spp = 256
seed = 5
max_depth = 1

[camera]
position = [0.0, 0.0, 0.0]
look_at = [0.0, 1.0, 0.0]
fov_deg = 50.0
{camera_extra}

[water]
absorption = 0.0
scattering = 0.0

[[objects]]
shape = {{ type = "rectangle", center = [{cx}, 0.0, 0.0], size = [10.0, 10.0] }}
transform = {{ rotate_deg = [90.0, 0.0, 0.0], translate = [0.0, 2.0, 0.0] }}
material = {{ type = "diffuse", albedo = [0.0, 0.0, 0.0] }}
emission = {{ radiance = 1.0, spectrum = "d65", two_sided = true }}
"#,
        cx = edge_x - 5.0
    )
}

/// Edge column (pixels from the left border) of every row, from the luminance of the beauty image.
fn edge_columns(text: &str) -> (Vec<f64>, turbid_render::scene::Scene) {
    let desc = parse_description(text, "edge.toml".as_ref()).unwrap();
    let scene = build_scene(&desc, "edge.toml".as_ref()).unwrap();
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
    let frame = render(&scene, &options).unwrap();
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let y = frame.image.plane("G").unwrap();
    // The bright side's value: the mean of the left quarter of the image (always bright here).
    let bright = (0..h)
        .flat_map(|r| (0..w / 4).map(move |x| r * w + x))
        .map(|i| y[i] as f64)
        .sum::<f64>()
        / (h * (w / 4)) as f64;
    // The edge lies in the two pixels around the first one darker than half: the pixels left of
    // them are fully covered (count 1 each, free of the spectral noise of their values), and the
    // two pixels' coverages are their values over `bright`.
    let cols = (0..h)
        .map(|r| {
            let row = &y[r * w..(r + 1) * w];
            let k = row
                .iter()
                .position(|&v| (v as f64) < 0.5 * bright)
                .unwrap_or(w - 1)
                .max(1);
            (k - 1) as f64 + (row[k - 1] as f64 + row[k] as f64) / bright
        })
        .collect();
    (cols, scene)
}

#[test]
fn rolling_shutter_slants_a_vertical_edge_by_velocity_times_line_delay() {
    // The camera moves at 5 m/s along +x; rows start 1 ms apart; exposure 1 µs (no blur).
    let extra = "shutter = { exposure_s = 1e-6, line_delay_s = 1e-3, rolling = true }\n\
                 motion = { linear_velocity_m_s = [5.0, 0.0, 0.0] }";
    let (cols, scene) = edge_columns(&scene_text(0.0, extra));
    let n = cols.len() as f64;
    let (mx, my) = ((n - 1.0) / 2.0, cols.iter().sum::<f64>() / n);
    let (sxy, sxx) = cols.iter().enumerate().fold((0.0, 0.0), |(a, b), (i, c)| {
        let dx = i as f64 - mx;
        (a + dx * (c - my), b + dx * dx)
    });
    let slope = sxy / sxx;
    // An edge 2 m away moves across the image at −fx v / Z pixels per second.
    let image_velocity = -scene.camera.intrinsics.fx * 5.0 / 2.0;
    let predicted = scene.camera.shutter.edge_slope_px_per_row(image_velocity);
    assert!(predicted.abs() > 0.02, "the test must see a slant: {predicted}");
    assert!(
        (slope / predicted - 1.0).abs() < 0.02,
        "slope {slope} px/row, predicted {predicted}"
    );
    // The same motion as keyframes (SE(3) interpolation) gives the same slant.
    let keyed = "shutter = { exposure_s = 1e-6, line_delay_s = 1e-3, rolling = true }\n\
                 motion = { keyframes = [{ time_s = 0.0, position = [0.0, 0.0, 0.0], look_at = [0.0, 1.0, 0.0] }, \
                 { time_s = 0.1, position = [0.5, 0.0, 0.0], look_at = [0.5, 1.0, 0.0] }] }";
    let (cols_k, _) = edge_columns(&scene_text(0.0, keyed));
    let slope_k = (cols_k[cols_k.len() - 1] - cols_k[0]) / (cols_k.len() - 1) as f64;
    assert!(
        (slope_k / predicted - 1.0).abs() < 0.05,
        "keyframes: slope {slope_k} px/row, predicted {predicted}"
    );
    // A global shutter leaves the edge vertical.
    let global = "shutter = { exposure_s = 1e-6 }\nmotion = { linear_velocity_m_s = [5.0, 0.0, 0.0] }";
    let (cols, _) = edge_columns(&scene_text(0.0, global));
    let spread =
        cols.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - cols.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread < 0.1, "global shutter: edge columns spread over {spread} px");
}

#[test]
fn a_flat_port_images_an_edge_where_the_core_projection_puts_it() {
    // Constant indices (PMMA-like 1.49, sea-water-like 1.34): no dispersion, so every wavelength
    // follows the same ray and the edge is sharp.
    let extra = r#"housing = { type = "flat-port", inner_distance_m = 0.02, thickness_m = 0.01, glass = { model = "constant", n = 1.49 }, water = { model = "constant", n = 1.34 } }"#;
    let edge_x = 0.6;
    let (cols, scene) = edge_columns(&scene_text(edge_x, extra));
    let cam = &scene.camera;
    // For a row, the point on the edge line (x = X0, y = 2 m ahead) that projects onto the row centre.
    let predict = |row: usize| {
        let target = row as f64 + 0.5;
        let (mut lo, mut hi) = (-3.0f64, 3.0f64); // world z; camera y (down) = −z
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            let p = cam.project(DVec3::new(edge_x as f64, -mid, 2.0), 550.0).unwrap();
            if p.y > target { lo = mid } else { hi = mid }
        }
        cam.project(DVec3::new(edge_x as f64, -0.5 * (lo + hi), 2.0), 550.0)
            .unwrap()
    };
    let without_port = turbid_core::camera::Camera {
        housing: turbid_core::camera::Housing::None,
        ..cam.clone()
    };
    let pinhole_col = without_port
        .project(DVec3::new(edge_x as f64, 0.0, 2.0), 550.0)
        .unwrap()
        .x;
    for row in [0, 12, 23, 24, 40, 47] {
        let p: DVec2 = predict(row);
        assert!(
            (cols[row] - p.x).abs() < 0.1,
            "row {row}: rendered {} px, projected {} px",
            cols[row],
            p.x
        );
    }
    // The port magnifies: the edge is farther from the centre than a pinhole in water puts it.
    assert!(predict(24).x - cam.intrinsics.cx > 1.2 * (pinhole_col - cam.intrinsics.cx));
}
