//! Ground truth that is not a rendered layer.
//!
//! - Calibration boards: the inner corners of the checkerboard (or the corners of the coded board,
//!   or the circle centres of a circle grid: [`board_points`]) in board coordinates, in the world,
//!   and in the image by turbid-core's exact forward projection through lens and housing
//!   (`Camera::project`, a Newton solve of the refraction at the port) at 550 nm, the wavelength
//!   the sidecar's camera model is stated for. Pixels in Turbid's convention (the image's top-left
//!   corner is (0, 0); a pixel centre is at +0.5).
//! - Sequences over a plane: the homography H with x_i ~ H x_0 that maps frame 0's pixels of
//!   points on the plane z = `plane_z` to frame i's, for a pinhole camera without housing
//!   (H = K_i (R_i − t_i nᵀ / d) [K_0 R_0]⁻¹ in effect; computed here from four plane points
//!   projected exactly, by the direct linear transform).

use glam::{DMat4, DQuat, DVec2, DVec3, EulerRot};
use serde::Serialize;
use turbid_core::camera::{Camera, Pose};

use super::spec::TargetSection;

/// The projection wavelength of the truth, nm.
pub const TRUTH_WAVELENGTH_NM: f64 = 550.0;

/// One point of a board (an inner corner, or a circle centre).
#[derive(Clone, Debug, Serialize)]
pub struct CornerTruth {
    /// Column and row of the corner among the inner corners, from 0 (board x, board y); for a
    /// coded board [corner id, 0].
    pub id: [u32; 2],
    /// Position on the board, metres (board frame: plane z = 0, origin at the board's centre).
    pub board_m: [f64; 3],
    /// Position in the world, metres.
    pub world_m: [f64; 3],
    /// Position in the camera frame, metres.
    pub camera_m: [f64; 3],
    /// Pixel position by exact projection; `None` when it does not project (behind, outside the port).
    pub pixel: Option<[f64; 2]>,
    /// Whether the pixel lies inside the image.
    pub in_image: bool,
}

/// `T_world_board` of a target section.
pub fn board_pose(t: &TargetSection) -> DMat4 {
    let [rx, ry, rz] = t.rotate_deg.map(f64::to_radians);
    DMat4::from_rotation_translation(
        DQuat::from_euler(EulerRot::ZYX, rz, ry, rx),
        DVec3::from_array(t.center),
    )
}

/// The board's points (id, position on the board in its centred local frame): the inner
/// corners of a checkerboard (id = [column, row] from the local −x, −y corner), or, for the
/// other patterns, turbid-core's target points in their order, mapped from the target's board
/// frame (OpenCV's: X right, Y down on the print) to the local frame (y up, z towards the
/// viewer) by (X, Y) → (X − c_x, c_y − Y), c the pattern's centre; id = [column, row] of a grid
/// (circles) or [corner id, 0] (coded board, turbid-core's corner ids).
pub fn board_points(t: &TargetSection) -> Vec<([u32; 2], DVec3)> {
    use turbid_core::target::Target;
    let Some(target) = t.target() else {
        let half = 0.5 * t.squares as f64 * t.square_m;
        return (1..t.squares)
            .flat_map(|j| (1..t.squares).map(move |i| (i, j)))
            .map(|(i, j)| {
                let b = DVec3::new(-half + i as f64 * t.square_m, -half + j as f64 * t.square_m, 0.0);
                ([i - 1, j - 1], b)
            })
            .collect();
    };
    let c = target.centre();
    let grid_cols = match target {
        Target::CircleGrid(g) => Some(g.cols),
        Target::Checkerboard(b) => Some(b.cols),
        Target::Charuco(_) => None,
    };
    target
        .object_points()
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let id = match grid_cols {
                Some(cols) => [(k % cols) as u32, (k / cols) as u32],
                None => [k as u32, 0],
            };
            (id, DVec3::new(p.x - c.x, c.y - p.y, 0.0))
        })
        .collect()
}

/// The board's points (see [`board_points`]) as seen by `camera` at `pose`, in order.
pub fn board_corners(t: &TargetSection, camera: &Camera, pose: &Pose) -> Vec<CornerTruth> {
    let m = board_pose(t);
    let world_to_cam = pose.inverse();
    let mut out = Vec::new();
    for (id, b) in board_points(t) {
        let w = m.transform_point3(b);
        let c = world_to_cam.transform_point(w);
        let pixel = if c.z > 0.0 {
            camera.project(c, TRUTH_WAVELENGTH_NM)
        } else {
            None
        };
        let in_image = pixel.is_some_and(|p: DVec2| {
            p.x >= 0.0 && p.y >= 0.0 && p.x <= camera.width as f64 && p.y <= camera.height as f64
        });
        out.push(CornerTruth {
            id,
            board_m: b.to_array(),
            world_m: w.to_array(),
            camera_m: c.to_array(),
            pixel: pixel.map(|p| p.to_array()),
            in_image,
        });
    }
    out
}

/// The homography (row-major 3×3, H₂₂ = 1) that maps pixels of camera `a` to pixels of
/// camera `b` for points on the plane z = `plane_z`; `None` if a camera has a housing or lens
/// distortion (no homography exists then) or the plane is not seen.
pub fn plane_homography(a: (&Camera, &Pose), b: (&Camera, &Pose), plane_z: f64) -> Option<[[f64; 3]; 3]> {
    for cam in [a.0, b.0] {
        if !matches!(cam.housing, turbid_core::camera::Housing::None)
            || !matches!(cam.lens, turbid_core::camera::Lens::Pinhole)
        {
            return None;
        }
    }
    // Four pixels of camera a spread over its image, back-projected onto the plane.
    let (w, h) = (a.0.width as f64, a.0.height as f64);
    let mut src = Vec::new();
    let mut dst = Vec::new();
    for (fx, fy) in [(0.2, 0.2), (0.8, 0.2), (0.8, 0.8), (0.2, 0.8)] {
        let px = DVec2::new(fx * w, fy * h);
        let ray = a.0.back_project(px, TRUTH_WAVELENGTH_NM)?;
        let o = a.1.transform_point(ray.origin);
        let d = a.1.transform_vector(ray.direction);
        if d.z.abs() < 1e-12 {
            return None;
        }
        let s = (plane_z - o.z) / d.z;
        if s <= 0.0 {
            return None;
        }
        let world = o + s * d;
        let pb = b.0.project(b.1.inverse().transform_point(world), TRUTH_WAVELENGTH_NM)?;
        src.push(px);
        dst.push(pb);
    }
    solve_homography(&src, &dst)
}

/// The DLT with h33 = 1 from four correspondences: an 8×8 linear system, Gaussian elimination
/// with partial pivoting.
fn solve_homography(src: &[DVec2], dst: &[DVec2]) -> Option<[[f64; 3]; 3]> {
    let mut m = [[0.0f64; 9]; 8];
    for k in 0..4 {
        let (x, y, u, v) = (src[k].x, src[k].y, dst[k].x, dst[k].y);
        m[2 * k] = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, u];
        m[2 * k + 1] = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, v];
    }
    for c in 0..8 {
        let p = (c..8).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].abs() < 1e-12 {
            return None;
        }
        m.swap(c, p);
        for r in 0..8 {
            if r != c {
                let f = m[r][c] / m[c][c];
                let pivot = m[c];
                for (x, p) in m[r][c..].iter_mut().zip(&pivot[c..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let h: Vec<f64> = (0..8).map(|i| m[i][8] / m[i][i]).collect();
    Some([[h[0], h[1], h[2]], [h[3], h[4], h[5]], [h[6], h[7], 1.0]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_homography_maps_its_four_points() {
        let src = [(0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (0.0, 8.0)].map(|(x, y)| DVec2::new(x, y));
        let dst = [(1.0, 2.0), (12.0, 1.5), (11.0, 10.0), (0.5, 9.0)].map(|(x, y)| DVec2::new(x, y));
        let h = solve_homography(&src, &dst).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            let w = h[2][0] * s.x + h[2][1] * s.y + h[2][2];
            let u = (h[0][0] * s.x + h[0][1] * s.y + h[0][2]) / w;
            let v = (h[1][0] * s.x + h[1][1] * s.y + h[1][2]) / w;
            assert!((u - d.x).abs() < 1e-9 && (v - d.y).abs() < 1e-9);
        }
    }
}
