//! Exports against the formats' own writers and definitions: the OpenCV `FileStorage` files
//! that cv2 wrote (core/tools/opencv_reference_vectors.py) give the layout and the pixel
//! convention; COLMAP's and Kalibr's parameter orders are their documented ones.
//!
//! With `TURBID_EXPORT_DIR=DIR` set, the test also writes its exports there, for
//! core/tools/check_opencv_export.py to read back with cv2.

use glam::DVec3;
use serde_json::Value;
use turbid_core::camera::export::{colmap_camera_line, colmap_cameras_txt, kalibr_camchain, opencv_json, opencv_yaml};
use turbid_core::camera::{
    BrownConrady, Camera, FaugerasRadial, FlatPort, Housing, Intrinsics, KannalaBrandt, Lens, Shutter,
};
use turbid_core::refractive_index::RefractiveIndex;

/// The camera that the reference files describe (OpenCV cx = 319.5 is Turbid's 320).
fn reference_camera() -> Camera {
    let k = Intrinsics {
        fx: 800.0,
        fy: 810.25,
        cx: 320.0,
        cy: 240.0,
    };
    let lens = Lens::BrownConrady(BrownConrady::new(-0.28, 0.07, 0.001, -0.0005, 0.0));
    Camera::new(640, 480, k, lens, Housing::None, Shutter::default()).unwrap()
}

/// The matrices of a FileStorage YAML text: name → (rows, cols, dt, data).
fn yaml_matrices(text: &str) -> Vec<(String, usize, usize, String, Vec<f64>)> {
    let mut out = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = line.strip_suffix(": !!opencv-matrix") else {
            continue;
        };
        let field = |key: &str| {
            lines[i + 1..i + 5]
                .iter()
                .find_map(|l| l.trim().strip_prefix(&format!("{key}: ")))
                .unwrap()
                .to_string()
        };
        let mut data = String::new();
        for l in &lines[i + 1..] {
            let l = l.trim();
            let l = l.strip_prefix("data:").unwrap_or(if data.is_empty() { "" } else { l });
            data.push_str(l);
            if data.contains(']') {
                break;
            }
        }
        let values = data
            .trim()
            .trim_start_matches('[')
            .trim_end_matches(']')
            .split(',')
            .map(|v| v.trim().parse::<f64>().unwrap())
            .collect();
        out.push((
            name.to_string(),
            field("rows").parse().unwrap(),
            field("cols").parse().unwrap(),
            field("dt"),
            values,
        ));
    }
    out
}

fn scalar(text: &str, key: &str) -> Option<String> {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{key}: ")).map(str::to_string))
}

#[test]
fn opencv_yaml_has_the_layout_and_values_cv_filestorage_writes() {
    let reference = include_str!("data/opencv_filestorage.yml");
    let ours = opencv_yaml(&reference_camera()).unwrap();
    assert!(ours.starts_with("%YAML:1.0\n---\n"));
    assert_eq!(yaml_matrices(&ours), yaml_matrices(reference));
    assert_eq!(yaml_matrices(reference).len(), 2);
    for key in ["image_width", "image_height"] {
        assert_eq!(scalar(&ours, key), scalar(reference, key), "{key}");
    }
    assert!(!ours.contains("turbid"), "no housing, no note");
}

#[test]
fn opencv_json_has_the_fields_cv_filestorage_writes() {
    let reference: Value = serde_json::from_str(include_str!("data/opencv_filestorage.json")).unwrap();
    let ours: Value = serde_json::from_str(&opencv_json(&reference_camera()).unwrap()).unwrap();
    let reference = reference.as_object().unwrap();
    assert_eq!(reference.len(), 4);
    for (key, value) in reference {
        assert_eq!(&ours[key], value, "{key}");
    }
}

fn ported(camera: Camera) -> Camera {
    camera.with_housing(Housing::FlatPort(FlatPort {
        normal: DVec3::new(0.0, 0.1, 1.0).normalize(),
        ..FlatPort::new(0.02, 0.008, RefractiveIndex::Bk7)
    }))
}

#[test]
fn a_housing_is_stated_in_every_export() {
    let cam = ported(reference_camera());
    let yaml = opencv_yaml(&cam).unwrap();
    assert!(yaml.contains("# turbid: this camera sits behind a housing"));
    let housing = scalar(&yaml, "turbid_housing").unwrap();
    let housing: String = serde_json::from_str(&housing).unwrap();
    let housing: Housing = serde_json::from_str(&housing).unwrap();
    assert_eq!(housing, cam.housing);
    // The matrices are those of the lens in air, unchanged by the port.
    assert_eq!(
        yaml_matrices(&yaml),
        yaml_matrices(include_str!("data/opencv_filestorage.yml"))
    );
    let json: Value = serde_json::from_str(&opencv_json(&cam).unwrap()).unwrap();
    assert_eq!(
        serde_json::from_value::<Housing>(json["turbid_housing"].clone()).unwrap(),
        cam.housing
    );
    assert!(json["turbid_note"].as_str().unwrap().contains("lens in air only"));
    assert!(
        colmap_cameras_txt(&cam, 1)
            .unwrap()
            .contains("# turbid: this camera sits behind a housing")
    );
    assert!(
        kalibr_camchain(&cam, "cam0")
            .unwrap()
            .starts_with("# turbid: this camera sits behind a housing")
    );
    if let Ok(dir) = std::env::var("TURBID_EXPORT_DIR") {
        let dir = std::path::Path::new(&dir);
        std::fs::write(dir.join("turbid_export.yml"), &yaml).unwrap();
        std::fs::write(dir.join("turbid_export.json"), opencv_json(&cam).unwrap()).unwrap();
        let fisheye = reference_camera().with_lens(Lens::KannalaBrandt(KannalaBrandt::new(0.1, -0.02, 0.003, -1e-4)));
        std::fs::write(dir.join("turbid_export_fisheye.yml"), opencv_yaml(&fisheye).unwrap()).unwrap();
    }
}

#[test]
fn colmap_lines_follow_colmap_parameter_orders() {
    // COLMAP's pixel convention is Turbid's: cx, cy are written unshifted.
    let pinhole = Camera::pinhole_from_fov(640, 480, 1.2).unwrap();
    let f = pinhole.intrinsics.fx;
    assert_eq!(
        colmap_camera_line(&pinhole, 3).unwrap(),
        format!("3 PINHOLE 640 480 {f:?} {f:?} 320.0 240.0")
    );
    let line = colmap_camera_line(&reference_camera(), 1).unwrap();
    assert_eq!(
        line,
        "1 OPENCV 640 480 800.0 810.25 320.0 240.0 -0.28 0.07 0.001 -0.0005"
    );
    let full = reference_camera().with_lens(Lens::BrownConrady(BrownConrady {
        k3: 0.01,
        k4: 0.2,
        ..BrownConrady::new(-0.28, 0.07, 0.001, -0.0005, 0.0)
    }));
    assert_eq!(
        colmap_camera_line(&full, 1).unwrap(),
        "1 FULL_OPENCV 640 480 800.0 810.25 320.0 240.0 -0.28 0.07 0.001 -0.0005 0.01 0.2 0.0 0.0"
    );
    let fisheye = reference_camera().with_lens(Lens::KannalaBrandt(KannalaBrandt::new(0.1, -0.02, 0.003, -1e-4)));
    assert_eq!(
        colmap_camera_line(&fisheye, 2).unwrap(),
        "2 OPENCV_FISHEYE 640 480 800.0 810.25 320.0 240.0 0.1 -0.02 0.003 -0.0001"
    );
    let txt = colmap_cameras_txt(&fisheye, 2).unwrap();
    assert!(txt.starts_with("# Camera list"));
    assert!(!txt.contains("turbid"));
    let prism = reference_camera().with_lens(Lens::BrownConrady(BrownConrady {
        s1: 1e-3,
        ..BrownConrady::default()
    }));
    assert!(colmap_camera_line(&prism, 1).is_err());
}

#[test]
fn kalibr_camchain_uses_integer_pixel_centres() {
    let yaml = kalibr_camchain(&reference_camera(), "cam0").unwrap();
    assert_eq!(
        yaml,
        "cam0:\n  camera_model: pinhole\n  intrinsics: [800.0, 810.25, 319.5, 239.5]\n  distortion_model: radtan\n  \
         distortion_coeffs: [-0.28, 0.07, 0.001, -0.0005]\n  resolution: [640, 480]\n"
    );
    let fisheye = reference_camera().with_lens(Lens::KannalaBrandt(KannalaBrandt::new(0.1, -0.02, 0.003, -1e-4)));
    assert!(
        kalibr_camchain(&fisheye, "cam1")
            .unwrap()
            .contains("distortion_model: equidistant")
    );
    let k3 = reference_camera().with_lens(Lens::BrownConrady(BrownConrady::new(-0.28, 0.07, 0.0, 0.0, 0.01)));
    assert!(kalibr_camchain(&k3, "cam0").is_err());
}

#[test]
fn a_lens_no_format_has_is_an_error() {
    let cam = reference_camera().with_lens(Lens::FaugerasRadial(FaugerasRadial::new(0.2)));
    assert!(opencv_yaml(&cam).is_err());
    assert!(opencv_json(&cam).is_err());
    assert!(colmap_camera_line(&cam, 1).is_err());
    assert!(kalibr_camchain(&cam, "cam0").is_err());
}

#[test]
fn ros_camera_info_has_opencv_intrinsics_and_a_monocular_projection() {
    use turbid_core::camera::export::ros_camera_info_yaml;
    let y = ros_camera_info_yaml(&reference_camera(), "cam0").unwrap();
    let field = |key: &str| -> Vec<f64> {
        let i = y
            .find(&format!("{key}:\n"))
            .unwrap_or_else(|| panic!("no {key} in\n{y}"));
        let rest = &y[i..];
        let data = rest.lines().find_map(|l| l.trim().strip_prefix("data: ")).unwrap();
        data.trim_matches(['[', ']'])
            .split(',')
            .map(|v| v.trim().parse().unwrap())
            .collect()
    };
    assert!(
        y.contains("image_width: 640\nimage_height: 480\ncamera_name: \"cam0\""),
        "{y}"
    );
    assert!(y.contains("distortion_model: plumb_bob"), "{y}");
    // OpenCV's pixel convention, as ROS's calibration stores it: cx = 320 - 0.5.
    assert_eq!(
        field("camera_matrix"),
        vec![800.0, 0.0, 319.5, 0.0, 810.25, 239.5, 0.0, 0.0, 1.0]
    );
    assert_eq!(field("distortion_coefficients"), vec![-0.28, 0.07, 0.001, -0.0005, 0.0]);
    assert_eq!(
        field("rectification_matrix"),
        vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    );
    assert_eq!(
        field("projection_matrix"),
        vec![800.0, 0.0, 319.5, 0.0, 0.0, 810.25, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
    );
    let mut fisheye = reference_camera();
    fisheye.lens = Lens::KannalaBrandt(KannalaBrandt::new(0.1, 0.01, 0.0, 0.0));
    assert!(
        ros_camera_info_yaml(&fisheye, "f")
            .unwrap()
            .contains("distortion_model: equidistant")
    );
}

#[test]
fn colmap_images_map_world_points_into_the_camera_frame() {
    use glam::DQuat;
    use turbid_core::camera::Pose;
    use turbid_core::camera::export::{ColmapImage, colmap_images_txt};
    // A camera 2 m from the origin looking at it, rolled a little.
    let pose = Pose::look_at(DVec3::new(1.2, -1.5, 0.8), DVec3::ZERO, DVec3::Z).unwrap();
    let pose = Pose {
        rotation: pose.rotation * DQuat::from_rotation_z(0.3),
        ..pose
    };
    let images = [ColmapImage {
        image_id: 1,
        camera_id: 1,
        name: "frame-00000.png".into(),
        pose,
    }];
    let text = colmap_images_txt(&images).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert_eq!(lines[1], "", "no 2-D points");
    let f: Vec<&str> = lines[0].split(' ').collect();
    assert_eq!((f[0], f[8], f[9]), ("1", "1", "frame-00000.png"));
    let v: Vec<f64> = f[1..8].iter().map(|x| x.parse().unwrap()).collect();
    let (w, x, y, z) = (v[0], v[1], v[2], v[3]);
    assert!(w >= 0.0 && ((w * w + x * x + y * y + z * z) - 1.0).abs() < 1e-12);
    // COLMAP's R(Q) written out (Hamilton, scalar first), applied by hand.
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    for p in [DVec3::ZERO, DVec3::new(0.5, 0.2, -0.1), DVec3::new(-1.0, 2.0, 0.3)] {
        let cam: Vec<f64> = (0..3)
            .map(|i| r[i][0] * p.x + r[i][1] * p.y + r[i][2] * p.z + v[4 + i])
            .collect();
        // The same point through Turbid's T_world_cam: p = R_wc p_cam + c.
        let back = pose.transform_point(DVec3::new(cam[0], cam[1], cam[2]));
        assert!((back - p).length() < 1e-12, "{p} -> {cam:?} -> {back}");
    }
    // The origin, looked at, lies on the optical axis in front of the camera.
    let c = pose.inverse().transform_point(DVec3::ZERO);
    assert!(c.x.abs() < 1e-9 && c.y.abs() < 1e-9 && c.z > 0.0, "{c}");
    assert!(
        colmap_images_txt(&[ColmapImage {
            name: "a b.png".into(),
            ..images[0].clone()
        }])
        .is_err()
    );
}
