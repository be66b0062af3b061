//! `turbid calibrate --model pinhole|brown|fisheye|flatport|domeport|hall|faugeras INPUT... --out calib.json`.
//!
//! INPUT is one correspondences file (JSON, format in `turbid_calib::correspondences`) or
//! images of a target (`--target checkerboard|circles|asymmetric-circles|charuco --board COLSxROWS
//! --square METRES`, with `--diameter` for circle grids and `--marker` (and `--dictionary`, default
//! `turbid-4x4`, or one of OpenCV's such as `DICT_5X5_100`) for charuco; detection
//! reports each view that failed and why, and calibration uses the rest; a charuco view may
//! hold any subset of the corners). The calibration goes to `--out`
//! (OpenCV `FileStorage` YAML if it ends in .yaml/.yml, JSON otherwise; Hall's matrix and the
//! Faugeras radial model, which OpenCV cannot express, as Turbid JSON), and the residual report
//! (RMS per view, parameters with standard errors, failed views) to `OUT.report.json`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde_json::json;
use turbid_calib::charuco::detect_charuco;
use turbid_calib::circles::detect_circle_grid;
use turbid_calib::correspondences::CorrespondenceFile;
use turbid_calib::detect::{DetectOptions, detect_checkerboard};
use turbid_calib::target::{CharucoBoard, Checkerboard, CircleGrid, CircleLayout, Dictionary};
use turbid_calib::{Calibration, Model, View, faugeras, fisheye, hall, refractive, zhang};
use turbid_core::Image;
use turbid_core::camera::{Camera, Housing, export};

/// The calibration models of `turbid calibrate`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CalibrationModel {
    /// Zhang + LM, no distortion.
    Pinhole,
    /// Zhang + LM with Brown–Conrady k1, k2, p1, p2, k3.
    Brown,
    /// Kannala–Brandt (OpenCV fisheye).
    Fisheye,
    /// Flat port (distance, normal) in front of the known in-air camera.
    Flatport,
    /// Dome port decentring in front of the known in-air camera.
    Domeport,
    /// Hall's linear 3×4 matrix (one view of a non-coplanar target).
    Hall,
    /// Faugeras–Toscani + radial k1 by LM (one view of a non-coplanar target).
    Faugeras,
}

/// Arguments of `turbid calibrate`.
#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// The model to calibrate.
    #[arg(long, value_enum)]
    pub model: CalibrationModel,
    /// One correspondences file (.json) or checkerboard images (PNG, JPEG, EXR).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output calibration file (.yaml/.yml: OpenCV YAML; otherwise JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Checkerboard inner corners as COLSxROWS (images only).
    #[arg(long, value_parser = crate::commands::render::parse_resolution)]
    pub board: Option<[u32; 2]>,
    /// Checkerboard square side in metres (images only).
    #[arg(long)]
    pub square: Option<f64>,
    /// The in-air camera and initial housing for flatport/domeport from images (core camera JSON).
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Also estimate the flat port's thickness.
    #[arg(long)]
    pub estimate_thickness: bool,
    /// The target in the images: checkerboard (--board = inner corners), circles or
    /// asymmetric-circles (--board = circles per row x rows, --square = pitch, --diameter),
    /// charuco (--board = squares, --square, --marker).
    #[arg(long, value_enum, default_value = "checkerboard")]
    pub target: TargetKind,
    /// Marker side in metres (charuco).
    #[arg(long)]
    pub marker: Option<f64>,
    /// Marker dictionary (charuco): turbid-4x4 (the default) or one of OpenCV's predefined
    /// dictionaries by name, e.g. DICT_4X4_50, DICT_5X5_100, DICT_6X6_250.
    #[arg(long, default_value = "turbid-4x4")]
    pub dictionary: Dictionary,
    /// Circle diameter in metres (circle grids).
    #[arg(long)]
    pub diameter: Option<f64>,
}

/// The calibration targets `turbid calibrate` detects in images.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TargetKind {
    /// Checkerboard.
    Checkerboard,
    /// Symmetric circle grid.
    Circles,
    /// Asymmetric circle grid (OpenCV's layout).
    AsymmetricCircles,
    /// Coded (ChArUco-like) board: partial views work.
    Charuco,
}

/// A target ready to detect.
enum Detector {
    Checkerboard(Checkerboard),
    Circles(CircleGrid),
    Charuco(CharucoBoard),
}

impl Detector {
    fn new(args: &CalibrateArgs, cols: usize, rows: usize, square: f64) -> anyhow::Result<Self> {
        Ok(match args.target {
            TargetKind::Checkerboard => Detector::Checkerboard(Checkerboard::new(cols, rows, square)?),
            TargetKind::Circles | TargetKind::AsymmetricCircles => {
                let layout = if args.target == TargetKind::Circles {
                    CircleLayout::Symmetric
                } else {
                    CircleLayout::Asymmetric
                };
                let Some(d) = args.diameter else {
                    bail!("a circle grid needs --diameter METRES");
                };
                Detector::Circles(CircleGrid::new(cols, rows, square, d, layout)?)
            }
            TargetKind::Charuco => {
                let Some(m) = args.marker else {
                    bail!("a charuco board needs --marker METRES");
                };
                Detector::Charuco(CharucoBoard::with_dictionary(cols, rows, square, m, args.dictionary)?)
            }
        })
    }

    /// The view of `image`, or why the target was not found.
    fn detect(&self, image: &Image) -> Result<View, turbid_calib::detect::DetectionFailure> {
        let o = DetectOptions::default();
        match self {
            Detector::Checkerboard(b) => detect_checkerboard(image, b, &o).map(|c| View::new(b.object_points(), c)),
            Detector::Circles(g) => detect_circle_grid(image, g, &o).map(|d| View::new(g.object_points(), d.centres)),
            Detector::Charuco(b) => detect_charuco(image, b, &o).map(|d| d.view(b)),
        }
    }
}

struct Inputs {
    width: u32,
    height: u32,
    names: Vec<String>,
    views: Vec<View>,
    failed: Vec<serde_json::Value>,
    camera: Option<Camera>,
    wavelength_nm: f64,
}

fn read_inputs(args: &CalibrateArgs) -> anyhow::Result<Inputs> {
    let is_json = |p: &Path| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let camera_file = match &args.camera {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
            Some(
                serde_json::from_str::<Camera>(&text)
                    .with_context(|| format!("{}: not a camera description", p.display()))?,
            )
        }
        None => None,
    };
    if args.inputs.len() == 1 && is_json(&args.inputs[0]) {
        let file = CorrespondenceFile::read(&args.inputs[0])?;
        let views = file
            .views()
            .with_context(|| format!("{}: views", args.inputs[0].display()))?;
        if views.is_empty() {
            bail!("{}: views: the file holds no views", args.inputs[0].display());
        }
        return Ok(Inputs {
            width: file.image_width,
            height: file.image_height,
            names: file.views.iter().map(|v| v.name.clone()).collect(),
            views,
            failed: Vec::new(),
            camera: camera_file.or(file.camera.clone()),
            wavelength_nm: file.wavelength_nm,
        });
    }
    if args.inputs.iter().any(|p| is_json(p)) {
        bail!("give either one correspondences file (.json) or images, not both");
    }
    let (Some([cols, rows]), Some(square)) = (args.board, args.square) else {
        bail!("calibrating from images needs --board COLSxROWS and --square METRES");
    };
    let detector = Detector::new(args, cols as usize, rows as usize, square)?;
    let mut size = None;
    let (mut names, mut views, mut failed) = (Vec::new(), Vec::new(), Vec::new());
    for path in &args.inputs {
        let image = Image::read(path).with_context(|| format!("{}: unreadable image", path.display()))?;
        let s = (image.width() as u32, image.height() as u32);
        if *size.get_or_insert(s) != s {
            bail!(
                "{}: size {}x{} differs from the first image's",
                path.display(),
                s.0,
                s.1
            );
        }
        match detector.detect(&image) {
            Ok(view) => {
                names.push(path.display().to_string());
                views.push(view);
            }
            Err(reason) => {
                log::warn!("{}: board not detected: {reason}", path.display());
                failed.push(json!({ "view": path.display().to_string(), "reason": reason.to_string() }));
            }
        }
    }
    let (width, height) = size.unwrap_or((0, 0));
    Ok(Inputs {
        width,
        height,
        names,
        views,
        failed,
        camera: camera_file,
        wavelength_nm: 550.0,
    })
}

fn estimates(cal: &Calibration) -> serde_json::Value {
    json!(cal.parameters.iter().map(|e| json!({ "name": e.name, "value": e.value, "standard_error": if e.standard_error.is_finite() { json!(e.standard_error) } else { json!(null) } })).collect::<Vec<_>>())
}

/// Writes the camera (OpenCV YAML for `.yaml`/`.yml`, else OpenCV JSON); the JSON also holds
/// `rms_px`, the per-view RMS and board poses (`views`) and the parameters with their standard
/// errors (`parameters`), keys `cv::FileStorage` skips over.
fn write_camera(
    out: &Path,
    camera: &Camera,
    views: &[serde_json::Value],
    parameters: &serde_json::Value,
    rms_px: f64,
) -> anyhow::Result<()> {
    let yaml = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"));
    let text = match (yaml, export::opencv_json(camera)) {
        (true, _) => export::opencv_yaml(camera)?,
        (false, Ok(j)) => {
            let mut doc: serde_json::Value = serde_json::from_str(&j)?;
            doc["rms_px"] = json!(rms_px);
            doc["views"] = json!(views);
            doc["parameters"] = parameters.clone();
            serde_json::to_string_pretty(&doc)?
        }
        (false, Err(_)) => serde_json::to_string_pretty(
            &json!({ "turbid_camera": camera, "rms_px": rms_px, "views": views, "parameters": parameters }),
        )?,
    };
    std::fs::write(out, text).with_context(|| format!("{}: cannot write", out.display()))
}

/// Runs the calibration and writes the outputs.
pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    calibrate(args).with_context(|| {
        let names: Vec<String> = args.inputs.iter().map(|p| p.display().to_string()).collect();
        format!("calibrating from {}", names.join(", "))
    })
}

fn calibrate(args: &CalibrateArgs) -> anyhow::Result<()> {
    let inputs = read_inputs(args)?;
    if inputs.views.is_empty() {
        bail!("no usable views ({} failed detection)", inputs.failed.len());
    }
    let (w, h) = (inputs.width, inputs.height);
    let in_air = || -> anyhow::Result<Camera> {
        inputs.camera.clone().context(
            "this model needs the in-air camera and housing: a \"camera\" in the correspondences file or --camera FILE",
        )
    };
    let report_path = PathBuf::from(format!("{}.report.json", args.out.display()));
    // Per view: its RMS, the board's estimated pose in the camera (OpenCV's rvec, tvec: x_cam =
    // R(rvec) x_board + tvec, metres) and the pose's standard errors.
    let view_report = |cal: &Calibration| -> Vec<serde_json::Value> {
        let finite = |v: f64| if v.is_finite() { json!(v) } else { json!(null) };
        inputs
            .names
            .iter()
            .enumerate()
            .zip(&cal.view_rms_px)
            .map(|((i, n), r)| {
                let mut v = json!({ "view": n, "rms_px": r });
                if let Some(p) = cal.poses.get(i) {
                    v["rvec"] = json!(p.rotation.to_array());
                    v["tvec_m"] = json!(p.translation.to_array());
                }
                if let Some(se) = cal.pose_standard_errors.get(i) {
                    v["rvec_standard_error"] = json!(se[..3].iter().map(|x| finite(*x)).collect::<Vec<_>>());
                    v["tvec_standard_error_m"] = json!(se[3..].iter().map(|x| finite(*x)).collect::<Vec<_>>());
                }
                v
            })
            .collect()
    };
    let report = match args.model {
        CalibrationModel::Hall => {
            if inputs.views.len() != 1 {
                bail!(
                    "Hall's method takes one view of a non-coplanar target, not {}",
                    inputs.views.len()
                );
            }
            let cal = hall::calibrate(&inputs.views[0])?;
            std::fs::write(
                &args.out,
                serde_json::to_string_pretty(
                    &json!({ "model": "hall", "projection_matrix": cal.matrix, "pixel_convention": "turbid" }),
                )?,
            )
            .with_context(|| format!("{}: cannot write", args.out.display()))?;
            json!({ "model": "hall", "rms_px": cal.rms_px })
        }
        model => {
            let cal = match model {
                CalibrationModel::Pinhole => zhang::calibrate(&inputs.views, w, h, Model::Pinhole)?,
                CalibrationModel::Brown => zhang::calibrate(&inputs.views, w, h, Model::BrownConrady)?,
                CalibrationModel::Fisheye => fisheye::calibrate(&inputs.views, w, h)?,
                CalibrationModel::Faugeras => {
                    if inputs.views.len() != 1 {
                        bail!(
                            "Faugeras–Toscani takes one view of a non-coplanar target, not {}",
                            inputs.views.len()
                        );
                    }
                    faugeras::calibrate_radial(&inputs.views[0], w, h)?
                }
                CalibrationModel::Flatport => {
                    let cam = in_air()?;
                    let Housing::FlatPort(port) = cam.housing else {
                        bail!("the camera for flatport must have a flat-port housing")
                    };
                    refractive::calibrate_flat_port(
                        &inputs.views,
                        &cam,
                        port,
                        args.estimate_thickness,
                        inputs.wavelength_nm,
                    )?
                }
                CalibrationModel::Domeport => {
                    let cam = in_air()?;
                    let Housing::DomePort(dome) = cam.housing else {
                        bail!("the camera for domeport must have a dome-port housing")
                    };
                    refractive::calibrate_dome_decentring(&inputs.views, &cam, dome, inputs.wavelength_nm)?
                }
                CalibrationModel::Hall => bail!("Hall is handled above"),
            };
            write_camera(&args.out, &cal.camera, &view_report(&cal), &estimates(&cal), cal.rms_px)?;
            json!({
                "model": format!("{model:?}").to_lowercase(),
                "rms_px": cal.rms_px,
                "views": view_report(&cal),
                "parameters": estimates(&cal),
                "iterations": cal.iterations,
                "turbid_camera": cal.camera,
            })
        }
    };
    let mut report = report;
    report["failed_views"] = json!(inputs.failed);
    std::fs::write(&report_path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("{}: cannot write", report_path.display()))?;
    println!(
        "rms {:.4} px; calibration {}; report {}",
        report["rms_px"].as_f64().unwrap_or(f64::NAN),
        args.out.display(),
        report_path.display()
    );
    Ok(())
}
