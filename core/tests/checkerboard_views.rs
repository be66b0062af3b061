//! Checkerboard views through every optic, by casting the camera's own rays at a planar
//! checkerboard (an analytic scene, no renderer): images to look at, and two
//! measurements on them — the flat port magnifies the board by the paraxial factor of its layer
//! stack (→ n_water/n_air), and a fast pan under a rolling shutter slants a vertical edge by
//! f ω δ per row.
//!
//! With `TURBID_VIEW_DIR=DIR` set, the views are written there as PNGs.

use glam::{DVec2, DVec3};
use turbid_core::camera::{
    BrownConrady, Camera, DomePort, FlatPort, Housing, KannalaBrandt, Lens, Pose, Shutter, Trajectory,
};
use turbid_core::refractive_index::RefractiveIndex;

const W: u32 = 320;
const H: u32 = 240;
const BOARD_Z: f64 = 2.0;
const SQUARE: f64 = 0.1;
const WL: f64 = 550.0;

/// Where the ray (world frame) meets the plane z = BOARD_Z, if it does.
fn hit(origin: DVec3, direction: DVec3) -> Option<DVec3> {
    let t = (BOARD_Z - origin.z) / direction.z;
    (t > 0.0).then(|| origin + t * direction)
}

/// 0 (black) or 1 (white) on the checkerboard; 0.5 off the board.
fn board(origin: DVec3, direction: DVec3) -> f64 {
    hit(origin, direction).map_or(0.5, |p| {
        let parity = ((p.x / SQUARE).floor() + (p.y / SQUARE).floor()).rem_euclid(2.0);
        if parity < 0.5 { 0.0 } else { 1.0 }
    })
}

/// A single vertical edge at x = 0: black left, white right.
fn edge(origin: DVec3, direction: DVec3) -> f64 {
    hit(origin, direction).map_or(0.5, |p| if p.x < 0.0 { 0.0 } else { 1.0 })
}

/// The checkerboard image, one sample per pixel centre (edges stay sharp for the measurements).
fn view(camera: &Camera, trajectory: &Trajectory) -> Vec<f64> {
    view_of(camera, trajectory, board)
}

fn view_of(camera: &Camera, trajectory: &Trajectory, scene: fn(DVec3, DVec3) -> f64) -> Vec<f64> {
    let mut out = vec![0.5; (W * H) as usize];
    for y in 0..H {
        let pose = trajectory.pose_at(camera.shutter.row_exposure_interval(y).mid_s());
        for x in 0..W {
            if let Some(ray) = camera.back_project(DVec2::new(x as f64 + 0.5, y as f64 + 0.5), WL) {
                out[(y * W + x) as usize] =
                    scene(pose.transform_point(ray.origin), pose.transform_vector(ray.direction));
            }
        }
    }
    out
}

/// Columns (pixel centres) where the row changes colour.
fn transitions(image: &[f64], row: u32) -> Vec<f64> {
    let r = &image[(row * W) as usize..((row + 1) * W) as usize];
    (1..W as usize)
        .filter(|&x| r[x] != r[x - 1])
        .map(|x| x as f64)
        .collect()
}

/// Writes the view, 4×4 supersampled, if TURBID_VIEW_DIR is set.
fn save(name: &str, camera: &Camera, trajectory: &Trajectory) {
    if let Ok(dir) = std::env::var("TURBID_VIEW_DIR") {
        const N: u32 = 4;
        let mut image = vec![0.0; (W * H) as usize];
        for y in 0..H {
            for x in 0..W {
                let mut sum = 0.0;
                for j in 0..N {
                    let py = y as f64 + (j as f64 + 0.5) / N as f64;
                    let pose = trajectory.pose_at(camera.shutter.mid_exposure_at_y(py));
                    for i in 0..N {
                        let px = DVec2::new(x as f64 + (i as f64 + 0.5) / N as f64, py);
                        sum += camera.back_project(px, WL).map_or(0.5, |ray| {
                            board(pose.transform_point(ray.origin), pose.transform_vector(ray.direction))
                        });
                    }
                }
                image[(y * W + x) as usize] = sum / (N * N) as f64;
            }
        }
        let bytes: Vec<u8> = image.iter().flat_map(|v| [(v * 255.0).round() as u8; 3]).collect();
        let path = std::path::Path::new(&dir).join(format!("{name}.png"));
        turbid_core::image::write_png_rgb8(&path, W as usize, H as usize, &bytes).unwrap();
    }
}

fn base() -> Camera {
    Camera::pinhole_from_fov(W, H, 60f64.to_radians()).unwrap()
}

#[test]
fn checkerboard_views_show_what_the_optics_do() {
    let still = Trajectory::Static { pose: Pose::IDENTITY };
    let pinhole = base();
    let barrel = base().with_lens(Lens::BrownConrady(BrownConrady::new(-0.35, 0.12, 0.0, 0.0, -0.015)));
    let mut fisheye = base().with_lens(Lens::KannalaBrandt(KannalaBrandt::new(-0.013, 0.021, -0.011, 0.0023)));
    fisheye.intrinsics.fx = 80.0;
    fisheye.intrinsics.fy = 80.0;
    let port = FlatPort::new(0.02, 0.01, RefractiveIndex::Bk7);
    let flat = base().with_housing(Housing::FlatPort(port));
    let dome = DomePort {
        centre_offset_m: DVec3::new(0.0, 0.0, 0.015),
        ..DomePort::new(0.05, 0.008, RefractiveIndex::Pmma)
    };
    let dome = base().with_housing(Housing::DomePort(dome));

    let cameras = [
        ("pinhole", &pinhole),
        ("barrel", &barrel),
        ("fisheye", &fisheye),
        ("flat_port", &flat),
        ("dome_port_decentred", &dome),
    ];
    let images: Vec<(&str, Vec<f64>)> = cameras.iter().map(|(name, cam)| (*name, view(cam, &still))).collect();
    for (name, cam) in cameras {
        save(name, cam, &still);
    }

    // Magnification behind the flat port: the span of 6 squares about the centre of the middle
    // row, in pixels, grows by the paraxial factor z / (n_a (d0/n_a + d/n_g + (z − d0 − d)/n_w)).
    let span = |image: &[f64]| {
        let t = transitions(image, H / 2);
        let centre = t.iter().position(|&x| x >= W as f64 / 2.0).unwrap();
        t[centre + 3] - t[centre - 3]
    };
    let (na, ng, nw) = (port.air.at(WL), port.glass.at(WL), port.water.at(WL));
    let expected = BOARD_Z / (na * (0.02 / na + 0.01 / ng + (BOARD_Z - 0.03) / nw));
    let measured = span(&images[3].1) / span(&images[0].1);
    assert!(
        (measured / expected - 1.0).abs() < 0.03,
        "magnification {measured} vs {expected}"
    );
    assert!(expected > 1.3 && expected < nw / na);
    // Barrel distortion pulls the board's outer squares in: fewer transitions span the row
    // centre-out than for the pinhole... the pinhole's outermost transition lies further out.
    let outer = |image: &[f64]| transitions(image, H / 2).len();
    assert!(outer(&images[1].1) > outer(&images[0].1));
    assert!(outer(&images[2].1) > outer(&images[1].1));
}

#[test]
fn a_fast_pan_under_a_rolling_shutter_slants_vertical_edges() {
    let line_delay = 60e-6;
    let omega = 6.0; // rad/s about the camera's y (down) axis: the image moves left
    let camera = base().with_shutter(Shutter::rolling(1e-3, line_delay));
    let trajectory = Trajectory::ConstantVelocity {
        pose: Pose::IDENTITY,
        time_s: 0.0,
        linear_velocity_m_s: DVec3::ZERO,
        angular_velocity_rad_s: DVec3::new(0.0, omega, 0.0),
    };
    save("rolling_shutter_pan", &camera, &trajectory);
    // Measure on a single vertical edge (a checkerboard's horizontal edges, slanted too, would
    // add transitions): its column in row 20 and in row 220.
    let image = view_of(&camera, &trajectory, edge);
    let column = |image: &[f64], row: u32| {
        let t = transitions(image, row);
        assert_eq!(t.len(), 1, "row {row}: {t:?}");
        t[0]
    };
    let (start, x) = (column(&image, 20), column(&image, 220));
    let slope = (x - start) / 200.0;
    let predicted = camera.shutter.edge_slope_px_per_row(-camera.intrinsics.fx * omega);
    // The columns are whole pixels: ±1 px over 200 rows.
    assert!((slope - predicted).abs() < 0.01, "slope {slope} px/row vs {predicted}");
    // Under a global shutter the same edge is upright.
    let global = base().with_shutter(Shutter::global(1e-3));
    let image = view_of(&global, &trajectory, edge);
    assert_eq!(column(&image, 20), column(&image, 220));
}
