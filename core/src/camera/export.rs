//! Exports of a camera's true calibration to the formats that calibration and reconstruction
//! tools read.
//!
//! | format | function | lens models | pixel convention |
//! |---|---|---|---|
//! | OpenCV `cv::FileStorage` YAML / JSON (`image_width`, `image_height`, `camera_matrix`, `distortion_coefficients`) | [`opencv_yaml`], [`opencv_json`] | pinhole, Brown–Conrady (5, 8 or 12 coefficients), Kannala–Brandt (4, `cv::fisheye`) | centre of pixel (0, 0) at (0, 0): cx_opencv = cx − 0.5 |
//! | COLMAP `cameras.txt` | [`colmap_cameras_txt`], [`colmap_camera_line`] | PINHOLE, OPENCV, FULL_OPENCV, OPENCV_FISHEYE | COLMAP's: the top-left image *corner* is (0, 0), the centre of the top-left pixel (0.5, 0.5) — Turbid's convention, so no shift |
//! | Kalibr camchain YAML | [`kalibr_camchain`] | pinhole-radtan (k1, k2, p1, p2 only), pinhole-equi | integer pixel centres (as OpenCV; Kalibr detects corners with OpenCV): cx − 0.5 |
//! | ROS `sensor_msgs/CameraInfo` YAML (`camera_calibration_parsers`) | [`ros_camera_info_yaml`] | pinhole and Brown–Conrady (`plumb_bob`, 5; `rational_polynomial`, 8), Kannala–Brandt (`equidistant`, 4) | OpenCV's: cx − 0.5 |
//! | COLMAP `images.txt` (poses) | [`colmap_images_txt`] | — | world → camera rotation as a Hamilton quaternion QW QX QY QZ and translation, camera frame OpenCV's (x right, y down, z forward) as Turbid's |
//!
//! A lens a format cannot express (the Faugeras radial model anywhere; thin-prism terms in
//! COLMAP; k3 and beyond in Kalibr) is an error, never a silent approximation. None of these
//! formats can express a housing: the exported parameters then describe the lens in air only,
//! and every export says so — a `#` comment in YAML and `cameras.txt`, plus the housing itself
//! in a `turbid_housing` field (a JSON string in YAML, an object in JSON), so a reader that
//! ignores it still sees a note and nothing is dropped silently.

use serde_json::json;

use super::{Camera, Housing, Lens, Pose};
use crate::error::CoreError;

/// The distortion coefficients and model name as OpenCV stores them.
fn opencv_distortion(camera: &Camera) -> Result<(Vec<f64>, &'static str), CoreError> {
    Ok(match &camera.lens {
        Lens::Pinhole => (vec![0.0; 5], "plumb_bob"),
        Lens::BrownConrady(bc) => {
            let c = bc.opencv_coefficients();
            let name = match c.len() {
                5 => "plumb_bob",
                8 => "rational_polynomial",
                _ => "rational_polynomial_thin_prism",
            };
            (c, name)
        }
        Lens::KannalaBrandt(kb) => (vec![kb.k1, kb.k2, kb.k3, kb.k4], "fisheye"),
        Lens::FaugerasRadial(_) => {
            return Err(CoreError::Camera(
                "export: the Faugeras radial model (distortion on distorted coordinates) has no OpenCV equivalent"
                    .into(),
            ));
        }
    })
}

/// The camera matrix in OpenCV's pixel convention, row-major.
fn opencv_camera_matrix(camera: &Camera) -> [f64; 9] {
    let k = &camera.intrinsics;
    [k.fx, 0.0, k.cx - 0.5, 0.0, k.fy, k.cy - 0.5, 0.0, 0.0, 1.0]
}

/// The housing as a JSON value, or `None` without one.
fn housing_json(camera: &Camera) -> Result<Option<serde_json::Value>, CoreError> {
    match camera.housing {
        Housing::None => Ok(None),
        ref h => serde_json::to_value(h)
            .map(Some)
            .map_err(|e| CoreError::Camera(format!("export: cannot serialise the housing: {e}"))),
    }
}

/// The note every export carries for a camera behind a port.
fn housing_note(camera: &Camera) -> Result<Option<String>, CoreError> {
    Ok(housing_json(camera)?.map(|h| {
        format!(
            "turbid: this camera sits behind a housing that this format cannot express; the parameters \
             describe the lens in air only, and rays in water are refracted by: {h}"
        )
    }))
}

/// A float as OpenCV's parsers read it (Rust's shortest round-trip form, with a decimal point).
fn number(v: f64) -> String {
    format!("{v:?}")
}

fn yaml_matrix(name: &str, rows: usize, cols: usize, data: &[f64]) -> String {
    let values: Vec<String> = data.iter().map(|v| number(*v)).collect();
    format!(
        "{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {} ]\n",
        values.join(", ")
    )
}

/// The camera as `cv::FileStorage` YAML: `image_width`, `image_height`, `camera_matrix` (3×3),
/// `distortion_coefficients` (1×N; 4×1 for the fisheye model, as `cv::fisheye` takes it), and
/// `distortion_model`; for a camera behind a port also `turbid_housing` and a comment.
pub fn opencv_yaml(camera: &Camera) -> Result<String, CoreError> {
    let (dist, model) = opencv_distortion(camera)?;
    let mut out = String::from("%YAML:1.0\n---\n");
    if let Some(note) = housing_note(camera)? {
        out.push_str(&format!("# {note}\n"));
    }
    out.push_str(&format!(
        "image_width: {}\nimage_height: {}\n",
        camera.width, camera.height
    ));
    out.push_str(&yaml_matrix("camera_matrix", 3, 3, &opencv_camera_matrix(camera)));
    let (rows, cols) = if model == "fisheye" { (4, 1) } else { (1, dist.len()) };
    out.push_str(&yaml_matrix("distortion_coefficients", rows, cols, &dist));
    out.push_str(&format!("distortion_model: \"{model}\"\n"));
    if let Some(h) = housing_json(camera)? {
        let quoted = serde_json::to_string(&h.to_string())
            .map_err(|e| CoreError::Camera(format!("export: cannot quote the housing: {e}")))?;
        out.push_str(&format!("turbid_housing: {quoted}\n"));
    }
    Ok(out)
}

/// The camera as `cv::FileStorage` JSON (the same fields as [`opencv_yaml`]; the housing as an
/// object `turbid_housing` and the note as `turbid_note`).
pub fn opencv_json(camera: &Camera) -> Result<String, CoreError> {
    let (dist, model) = opencv_distortion(camera)?;
    let (rows, cols) = if model == "fisheye" { (4, 1) } else { (1, dist.len()) };
    let mut doc = json!({
        "image_width": camera.width,
        "image_height": camera.height,
        "camera_matrix": {
            "type_id": "opencv-matrix", "rows": 3, "cols": 3, "dt": "d",
            "data": opencv_camera_matrix(camera).to_vec(),
        },
        "distortion_coefficients": {
            "type_id": "opencv-matrix", "rows": rows, "cols": cols, "dt": "d", "data": dist,
        },
        "distortion_model": model,
    });
    if let (Some(h), Some(note)) = (housing_json(camera)?, housing_note(camera)?) {
        doc["turbid_housing"] = h;
        doc["turbid_note"] = note.into();
    }
    serde_json::to_string_pretty(&doc).map_err(|e| CoreError::Camera(format!("export: {e}")))
}

/// One line of COLMAP's `cameras.txt`: `CAMERA_ID MODEL WIDTH HEIGHT PARAMS...`. The model is
/// PINHOLE, OPENCV (k3 = k4..k6 = 0), FULL_OPENCV or OPENCV_FISHEYE. The line cannot say that
/// there is a housing: use [`colmap_cameras_txt`], which does.
pub fn colmap_camera_line(camera: &Camera, camera_id: u32) -> Result<String, CoreError> {
    let k = &camera.intrinsics;
    let mut params = vec![k.fx, k.fy, k.cx, k.cy];
    let model = match &camera.lens {
        Lens::Pinhole => "PINHOLE",
        Lens::BrownConrady(bc) => {
            if [bc.s1, bc.s2, bc.s3, bc.s4].iter().any(|s| *s != 0.0) {
                return Err(CoreError::Camera(
                    "export: COLMAP has no pinhole model with thin-prism terms s1-s4".into(),
                ));
            }
            if bc.k3 == 0.0 && bc.k4 == 0.0 && bc.k5 == 0.0 && bc.k6 == 0.0 {
                params.extend([bc.k1, bc.k2, bc.p1, bc.p2]);
                "OPENCV"
            } else {
                params.extend([bc.k1, bc.k2, bc.p1, bc.p2, bc.k3, bc.k4, bc.k5, bc.k6]);
                "FULL_OPENCV"
            }
        }
        Lens::KannalaBrandt(kb) => {
            params.extend([kb.k1, kb.k2, kb.k3, kb.k4]);
            "OPENCV_FISHEYE"
        }
        Lens::FaugerasRadial(_) => {
            return Err(CoreError::Camera(
                "export: the Faugeras radial model (distortion on distorted coordinates) has no COLMAP equivalent"
                    .into(),
            ));
        }
    };
    let values: Vec<String> = params.iter().map(|v| number(*v)).collect();
    Ok(format!(
        "{camera_id} {model} {} {} {}",
        camera.width,
        camera.height,
        values.join(" ")
    ))
}

/// A complete COLMAP `cameras.txt` for one camera, with COLMAP's header comments and, behind a
/// port, the housing note.
pub fn colmap_cameras_txt(camera: &Camera, camera_id: u32) -> Result<String, CoreError> {
    let mut out = String::from(
        "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n\
         # Number of cameras: 1\n",
    );
    if let Some(note) = housing_note(camera)? {
        out.push_str(&format!("# {note}\n"));
    }
    out.push_str(&colmap_camera_line(camera, camera_id)?);
    out.push('\n');
    Ok(out)
}

/// A Kalibr camchain YAML with one camera named `name` (e.g. `cam0`): `camera_model: pinhole`,
/// `distortion_model: radtan` (k1, k2, p1, p2) or `equidistant` (k1–k4), `intrinsics` [fu, fv,
/// pu, pv], `resolution` [w, h]. Behind a port, a comment says what is missing.
pub fn kalibr_camchain(camera: &Camera, name: &str) -> Result<String, CoreError> {
    let k = &camera.intrinsics;
    let (model, coeffs) = match &camera.lens {
        Lens::Pinhole => ("radtan", vec![0.0; 4]),
        Lens::BrownConrady(bc) => {
            if !(bc.k3 == 0.0 && bc.is_plumb_bob()) {
                return Err(CoreError::Camera(
                    "export: Kalibr's radtan model has k1, k2, p1, p2 only (k3 and beyond must be zero)".into(),
                ));
            }
            ("radtan", vec![bc.k1, bc.k2, bc.p1, bc.p2])
        }
        Lens::KannalaBrandt(kb) => ("equidistant", vec![kb.k1, kb.k2, kb.k3, kb.k4]),
        Lens::FaugerasRadial(_) => {
            return Err(CoreError::Camera(
                "export: the Faugeras radial model has no Kalibr equivalent".into(),
            ));
        }
    };
    let list = |v: &[f64]| v.iter().map(|x| number(*x)).collect::<Vec<_>>().join(", ");
    let mut out = String::new();
    if let Some(note) = housing_note(camera)? {
        out.push_str(&format!("# {note}\n"));
    }
    out.push_str(&format!(
        "{name}:\n  camera_model: pinhole\n  intrinsics: [{}]\n  distortion_model: {model}\n  \
         distortion_coeffs: [{}]\n  resolution: [{}, {}]\n",
        list(&[k.fx, k.fy, k.cx - 0.5, k.cy - 0.5]),
        list(&coeffs),
        camera.width,
        camera.height
    ));
    Ok(out)
}

/// The camera as the YAML of ROS's `camera_calibration_parsers` (a `sensor_msgs/CameraInfo`):
/// `image_width`, `image_height`, `camera_name`, `camera_matrix`, `distortion_model`,
/// `distortion_coefficients`, `rectification_matrix` (identity: a monocular camera) and
/// `projection_matrix` [K | 0]. Thin-prism terms (OpenCV's 12 coefficients) have no ROS model
/// and are an error; behind a port, a comment says what the parameters leave out.
pub fn ros_camera_info_yaml(camera: &Camera, name: &str) -> Result<String, CoreError> {
    let (dist, model) = opencv_distortion(camera)?;
    let model = match model {
        "fisheye" => "equidistant",
        "rational_polynomial_thin_prism" => {
            return Err(CoreError::Camera(
                "export: ROS's CameraInfo has no distortion model with thin-prism terms s1-s4".into(),
            ));
        }
        m => m,
    };
    let k = opencv_camera_matrix(camera);
    let p = [k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0];
    let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let matrix = |key: &str, rows: usize, cols: usize, data: &[f64]| {
        let values: Vec<String> = data.iter().map(|v| number(*v)).collect();
        format!(
            "{key}:\n  rows: {rows}\n  cols: {cols}\n  data: [{}]\n",
            values.join(", ")
        )
    };
    let mut out = String::new();
    if let Some(note) = housing_note(camera)? {
        out.push_str(&format!("# {note}\n"));
    }
    let quoted = serde_json::to_string(name).map_err(|e| CoreError::Camera(format!("export: {e}")))?;
    out.push_str(&format!(
        "image_width: {}\nimage_height: {}\ncamera_name: {quoted}\n",
        camera.width, camera.height
    ));
    out.push_str(&matrix("camera_matrix", 3, 3, &k));
    out.push_str(&format!("distortion_model: {model}\n"));
    out.push_str(&matrix("distortion_coefficients", 1, dist.len(), &dist));
    out.push_str(&matrix("rectification_matrix", 3, 3, &identity));
    out.push_str(&matrix("projection_matrix", 3, 4, &p));
    Ok(out)
}

/// One image of a COLMAP `images.txt`: its id, the camera id of its line in `cameras.txt`, the
/// file name COLMAP opens (relative to its image folder) and the pose `T_world_cam`.
#[derive(Clone, Debug, PartialEq)]
pub struct ColmapImage {
    /// `IMAGE_ID`, from 1.
    pub image_id: u32,
    /// `CAMERA_ID`.
    pub camera_id: u32,
    /// `NAME`.
    pub name: String,
    /// The camera's pose in the world.
    pub pose: Pose,
}

/// COLMAP's `images.txt`: per image `IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`, where
/// (Q, T) is the world → camera transform (`x_cam = R(Q) x_world + T`, the inverse of Turbid's
/// `T_world_cam`), then an empty line of 2-D points (none are known to a renderer's export).
pub fn colmap_images_txt(images: &[ColmapImage]) -> Result<String, CoreError> {
    let mut out = format!(
        "# Image list with two lines of data per image:\n\
         #   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n\
         #   POINTS2D[] as (X, Y, POINT3D_ID)\n\
         # Number of images: {}, mean observations per image: 0\n",
        images.len()
    );
    for im in images {
        if im.name.is_empty() || im.name.contains(char::is_whitespace) {
            return Err(CoreError::Camera(format!(
                "export: COLMAP image names cannot be empty or hold spaces: '{}'",
                im.name
            )));
        }
        let cw = im.pose.inverse();
        let mut q = cw.rotation.normalize();
        // One of the two equal quaternions, by a fixed rule: QW ≥ 0.
        if q.w < 0.0 {
            q = -q;
        }
        let t = cw.translation;
        let v: Vec<String> = [q.w, q.x, q.y, q.z, t.x, t.y, t.z].iter().map(|x| number(*x)).collect();
        out.push_str(&format!(
            "{} {} {} {}\n\n",
            im.image_id,
            v.join(" "),
            im.camera_id,
            im.name
        ));
    }
    Ok(out)
}
