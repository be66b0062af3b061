//! A dataset's true cameras as a COLMAP sparse model (`colmap/cameras.txt`, `images.txt`,
//! `points3D.txt`): each frame's camera and pose from its sidecar, identical cameras shared.
//! The image names are the frames' `NAME.png`, relative to the dataset folder (COLMAP's
//! `--image_path`). Formats and conventions: [`turbid_core::camera::export`].

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use turbid_core::camera::export::{ColmapImage, colmap_camera_line, colmap_images_txt};
use turbid_core::camera::{Camera, Pose};

use super::RunError;
use super::datasets::existing;

/// What the export wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColmapSummary {
    /// The `colmap` folder.
    pub dir: PathBuf,
    /// Images listed.
    pub images: usize,
    /// Distinct cameras.
    pub cameras: usize,
}

fn pose_of(sidecar: &serde_json::Value, path: &Path) -> Result<Pose, RunError> {
    let bad = |k: &str| RunError::Dataset(format!("{}: no numeric pose.{k}", path.display()));
    let nums = |k: &str, n: usize| -> Result<Vec<f64>, RunError> {
        let v: Vec<f64> = sidecar["pose"][k]
            .as_array()
            .ok_or_else(|| bad(k))?
            .iter()
            .filter_map(|x| x.as_f64())
            .collect();
        if v.len() == n { Ok(v) } else { Err(bad(k)) }
    };
    let q = nums("rotation_xyzw", 4)?;
    let t = nums("translation", 3)?;
    Ok(Pose {
        rotation: DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize(),
        translation: DVec3::new(t[0], t[1], t[2]),
    })
}

/// Writes `dataset/colmap/` when the dataset's spec moves the camera along a trajectory
/// (`[camera.trajectory]`), so a sequence comes with its poses as COLMAP reads them; `None` for
/// other datasets.
pub fn export_if_trajectory(dataset: &Path) -> Result<Option<ColmapSummary>, RunError> {
    let p = existing(dataset)?;
    let spec: toml::Value = toml::from_str(&p.manifest.spec)
        .map_err(|e| RunError::Dataset(format!("{}: the manifest's spec: {e}", dataset.display())))?;
    if spec.get("camera").and_then(|c| c.get("trajectory")).is_none() {
        return Ok(None);
    }
    export(dataset, dataset).map(Some)
}

/// Writes `out/colmap/` for the dataset in `dataset`.
pub fn export(dataset: &Path, out: &Path) -> Result<ColmapSummary, RunError> {
    let p = existing(dataset)?;
    let mut cameras: Vec<Camera> = Vec::new();
    let mut images = Vec::new();
    for (k, record) in p.manifest.frames.iter().enumerate() {
        let path = p.dir.join(format!("{}.json", record.name));
        let text = std::fs::read_to_string(&path).map_err(|e| RunError::io(&path, e))?;
        let sidecar: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| RunError::Dataset(format!("{}: {e}", path.display())))?;
        let camera: Camera = serde_json::from_value(sidecar["camera"].clone())
            .map_err(|e| RunError::Dataset(format!("{}: camera: {e}", path.display())))?;
        let camera_id = match cameras.iter().position(|c| *c == camera) {
            Some(i) => i + 1,
            None => {
                cameras.push(camera);
                cameras.len()
            }
        };
        images.push(ColmapImage {
            image_id: k as u32 + 1,
            camera_id: camera_id as u32,
            name: format!("{}.png", record.name),
            pose: pose_of(&sidecar, &path)?,
        });
    }
    let mut cameras_txt = format!(
        "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n\
         # Number of cameras: {}\n",
        cameras.len()
    );
    for (i, c) in cameras.iter().enumerate() {
        if !matches!(c.housing, turbid_core::camera::Housing::None) {
            cameras_txt.push_str(&format!(
                "# camera {}: behind a housing COLMAP cannot express; the parameters describe the lens in air only\n",
                i + 1
            ));
        }
        let line = colmap_camera_line(c, i as u32 + 1).map_err(|e| RunError::Invalid(e.to_string()))?;
        cameras_txt.push_str(&line);
        cameras_txt.push('\n');
    }
    let images_txt = colmap_images_txt(&images).map_err(|e| RunError::Invalid(e.to_string()))?;
    let dir = out.join("colmap");
    std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
    for (name, text) in [
        ("cameras.txt", cameras_txt),
        ("images.txt", images_txt),
        (
            "points3D.txt",
            "# 3D point list with one line of data per point:\n#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n# Number of points: 0, mean track length: 0\n".to_string(),
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| RunError::io(&path, e))?;
    }
    Ok(ColmapSummary {
        dir,
        images: images.len(),
        cameras: cameras.len(),
    })
}
