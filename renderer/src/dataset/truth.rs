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
//!   (H = H_i H_0⁻¹ with H_k = K [r₁ r₂ (z₀e₃ − t)] the plane-to-image map of frame k's pose:
//!   [`plane_to_image`]).

use glam::{DMat3, DMat4, DQuat, DVec2, DVec3, EulerRot};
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

/// The homography that maps points (x, y, 1) of the plane z = `plane_z` to the pixels of a
/// pinhole camera with `camera`'s intrinsics at `pose`: K [r₁ r₂ (z₀e₃ − t)] in the camera's
/// frame (R, t of `T_world_cam`), scaled to H₂₂ = 1. Lens distortion and housing are ignored.
pub fn plane_to_image(camera: &Camera, pose: &Pose, plane_z: f64) -> DMat3 {
    let k = camera.intrinsics;
    let kmat = DMat3::from_cols(
        DVec3::new(k.fx, 0.0, 0.0),
        DVec3::new(0.0, k.fy, 0.0),
        DVec3::new(k.cx, k.cy, 1.0),
    );
    let rt = DMat3::from_quat(pose.rotation).transpose();
    let c3 = rt * (DVec3::new(0.0, 0.0, plane_z) - pose.translation);
    let h = kmat * DMat3::from_cols(rt * DVec3::X, rt * DVec3::Y, c3);
    h * (1.0 / h.z_axis.z)
}

/// The pinhole homography `to · from⁻¹` between two [`plane_to_image`] homographies: pixels of
/// the first camera → pixels of the second for points of the plane, scaled to H₂₂ = 1.
pub fn pinhole_homography(from: DMat3, to: DMat3) -> DMat3 {
    let h = to * from.inverse();
    h * (1.0 / h.z_axis.z)
}

/// The homography (row-major 3×3, H₂₂ = 1) that maps pixels of camera `a` to pixels of
/// camera `b` for points on the plane z = `plane_z`; `None` if a camera has a housing or lens
/// distortion (no homography exists then), or the plane is not in front of both cameras.
pub fn plane_homography(a: (&Camera, &Pose), b: (&Camera, &Pose), plane_z: f64) -> Option<[[f64; 3]; 3]> {
    for (cam, pose) in [a, b] {
        if !matches!(cam.housing, turbid_core::camera::Housing::None)
            || !matches!(cam.lens, turbid_core::camera::Lens::Pinhole)
        {
            return None;
        }
        // The optical axis must meet the plane in front of the camera.
        let axis = pose.transform_vector(DVec3::Z);
        let s = (plane_z - pose.translation.z) / axis.z;
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
    }
    let (ha, hb) = (plane_to_image(a.0, a.1, plane_z), plane_to_image(b.0, b.1, plane_z));
    if !(ha.determinant().abs() > 1e-12) {
        return None;
    }
    Some(row_major(pinhole_homography(ha, hb)))
}

/// A matrix's rows.
pub fn row_major(m: DMat3) -> [[f64; 3]; 3] {
    let t = m.transpose();
    [t.x_axis.to_array(), t.y_axis.to_array(), t.z_axis.to_array()]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frame a's pixels of plane points map to frame b's, checked against turbid-core's exact
    /// projection of the points.
    #[test]
    fn a_plane_homography_maps_projected_plane_points() {
        let camera = Camera::pinhole_from_fov(320, 240, 60f64.to_radians()).expect("camera");
        let look = |eye: DVec3, at: DVec3| Pose::look_at(eye, at, DVec3::Z).expect("a pose");
        let a = look(DVec3::new(0.0, -1.0, 1.5), DVec3::new(0.0, 0.5, 0.0));
        let b = look(DVec3::new(0.3, -0.8, 1.2), DVec3::new(0.1, 0.4, 0.0));
        let h = plane_homography((&camera, &a), (&camera, &b), 0.0).expect("the plane is seen");
        for (x, y) in [(0.0, 0.5), (0.3, 0.2), (-0.2, 0.8)] {
            let w = DVec3::new(x, y, 0.0);
            let ua = camera.project(a.inverse().transform_point(w), 550.0).expect("in front");
            let ub = camera.project(b.inverse().transform_point(w), 550.0).expect("in front");
            let v = [0, 1, 2].map(|r| h[r][0] * ua.x + h[r][1] * ua.y + h[r][2]);
            let mapped = DVec2::new(v[0] / v[2], v[1] / v[2]);
            assert!((mapped - ub).length() < 1e-9, "{mapped} vs {ub}");
        }
        // Looking away from the plane: no homography.
        let up = look(DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 0.5, 3.0));
        assert!(plane_homography((&camera, &a), (&camera, &up), 0.0).is_none());
    }
}
