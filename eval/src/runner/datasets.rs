//! The suites' datasets: the dataset presets of `scenes/datasets/` (embedded, with their base
//! scenes, so a suite runs from anywhere), their per-suite sizes, rendering or reusing them, and
//! reading their frames with the truth layers.

use std::path::{Path, PathBuf};

use turbid_core::Image;

use crate::metrics::checker::{ChartPatches, PatchQuad};
use turbid_render::dataset::{DatasetPlan, GenerateOptions, Manifest, generate};

use super::RunError;

/// What a dataset is used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Single images scored by every single-image enhancement algorithm.
    Enhancement,
    /// A sequence, for the sequence algorithms (sun-flicker removal).
    Sequence,
    /// Views of a calibration target with corner truth.
    Calibration,
}

impl Role {
    /// `enhancement`, `sequence`, `calibration`.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Enhancement => "enhancement",
            Role::Sequence => "sequence",
            Role::Calibration => "calibration",
        }
    }

    /// The role of a spec, from its tables: a `[target]` is a calibration set, a
    /// `[camera.trajectory]` a sequence, anything else single images.
    pub fn of_spec(text: &str) -> Role {
        let Ok(v) = text.parse::<toml::Table>() else {
            return Role::Enhancement;
        };
        if v.contains_key("target") {
            Role::Calibration
        } else if v
            .get("camera")
            .and_then(|c| c.as_table())
            .is_some_and(|c| c.contains_key("trajectory"))
        {
            Role::Sequence
        } else {
            Role::Enhancement
        }
    }
}

/// A dataset preset, embedded: the spec and the base scene it names.
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    /// The preset's name (`enhance-small`).
    pub name: &'static str,
    /// The spec text (`scenes/datasets/NAME.toml`).
    pub spec: &'static str,
    /// The base scene's file name in `scenes/` (the spec's `dataset.scene` is `../FILE`).
    pub scene_file: &'static str,
    /// The base scene's text.
    pub scene: &'static str,
    /// What it is for.
    pub role: Role,
}

/// `scenes/datasets/enhance-small.toml` on `scenes/enhance-seafloor.toml`.
pub const ENHANCE_SMALL: Preset = Preset {
    name: "enhance-small",
    spec: include_str!("../../../scenes/datasets/enhance-small.toml"),
    scene_file: "enhance-seafloor.toml",
    scene: include_str!("../../../scenes/enhance-seafloor.toml"),
    role: Role::Enhancement,
};

/// `scenes/datasets/flicker-seq.toml` on `scenes/flicker-plain.toml`.
pub const FLICKER_SEQ: Preset = Preset {
    name: "flicker-seq",
    spec: include_str!("../../../scenes/datasets/flicker-seq.toml"),
    scene_file: "flicker-plain.toml",
    scene: include_str!("../../../scenes/flicker-plain.toml"),
    role: Role::Sequence,
};

/// `scenes/datasets/colorchecker-ranges.toml` on `scenes/sandy-plain.toml`.
pub const COLORCHECKER_RANGES: Preset = Preset {
    name: "colorchecker-ranges",
    spec: include_str!("../../../scenes/datasets/colorchecker-ranges.toml"),
    scene_file: "sandy-plain.toml",
    scene: include_str!("../../../scenes/sandy-plain.toml"),
    role: Role::Enhancement,
};

/// `scenes/datasets/calib-flatport.toml` on `scenes/calib-board.toml`.
pub const CALIB_FLATPORT: Preset = Preset {
    name: "calib-flatport",
    spec: include_str!("../../../scenes/datasets/calib-flatport.toml"),
    scene_file: "calib-board.toml",
    scene: include_str!("../../../scenes/calib-board.toml"),
    role: Role::Calibration,
};

/// A preset at a suite's size: `None` keeps the preset's value.
#[derive(Clone, Copy, Debug)]
pub struct Sized {
    /// The preset.
    pub preset: Preset,
    /// Frames.
    pub count: Option<u32>,
    /// Image size.
    pub resolution: Option<[u32; 2]>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// A replicate: the same design from the next spec seed, in `NAME-replicate`.
    pub replicate: bool,
}

impl Sized {
    /// The dataset's name: the preset's, with `-replicate` for a replicate.
    pub fn name(&self) -> String {
        match self.replicate {
            true => format!("{}-replicate", self.preset.name),
            false => self.preset.name.into(),
        }
    }

    /// The spec text with the suite's sizes written into `[dataset]` (seeds untouched, so a
    /// suite's frames are the same on every run).
    pub fn spec_text(&self) -> Result<String, RunError> {
        let mut t: toml::Table = self
            .preset
            .spec
            .parse()
            .map_err(|e| RunError::Dataset(format!("embedded preset {}: {e}", self.preset.name)))?;
        let d = t
            .get_mut("dataset")
            .and_then(|d| d.as_table_mut())
            .ok_or_else(|| RunError::Dataset(format!("embedded preset {} has no [dataset]", self.preset.name)))?;
        if let Some(c) = self.count {
            d.insert("count".into(), toml::Value::Integer(c as i64));
        }
        if let Some([w, h]) = self.resolution {
            d.insert(
                "resolution".into(),
                toml::Value::Array(vec![toml::Value::Integer(w as i64), toml::Value::Integer(h as i64)]),
            );
        }
        if let Some(s) = self.spp {
            d.insert("spp".into(), toml::Value::Integer(s as i64));
        }
        if self.replicate {
            let seed = d.get("seed").and_then(toml::Value::as_integer).unwrap_or(0);
            d.insert("seed".into(), toml::Value::Integer(seed.wrapping_add(1)));
        }
        let body = toml::to_string(&t).map_err(|e| RunError::Dataset(format!("preset {}: {e}", self.preset.name)))?;
        Ok(format!(
            "# {} as sized by the benchmark suite (turbid-eval's runner); see scenes/datasets/{}.toml\n{body}",
            self.preset.name, self.preset.name
        ))
    }
}

/// A dataset ready to be read: its folder, manifest and role.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Its name.
    pub name: String,
    /// The folder.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
    /// What it is for.
    pub role: Role,
    /// Frames rendered now (0 when reused).
    pub rendered: u64,
    /// Seconds spent rendering.
    pub render_seconds: f64,
}

/// Writes the sized spec and its base scene under `work/specs/`, then renders the dataset into
/// `work/datasets/NAME` — or reuses the frames already there (resume: finished frames whose
/// checksums match are kept).
pub fn render(sized: &Sized, work: &Path, threads: Option<usize>, progress: bool) -> Result<Prepared, RunError> {
    let io = RunError::io;
    let specs = work.join("specs");
    let spec_dir = specs.join("datasets");
    std::fs::create_dir_all(&spec_dir).map_err(|e| io(&spec_dir, e))?;
    let scene = specs.join(sized.preset.scene_file);
    std::fs::write(&scene, sized.preset.scene).map_err(|e| io(&scene, e))?;
    let name = sized.name();
    let spec = spec_dir.join(format!("{name}.toml"));
    std::fs::write(&spec, sized.spec_text()?).map_err(|e| io(&spec, e))?;
    let plan = DatasetPlan::load(&spec).map_err(|e| RunError::Dataset(e.to_string()))?;
    let dir = work.join("datasets").join(&name);
    let report = generate(
        &plan,
        &GenerateOptions {
            out: dir.clone(),
            shard: None,
            resume: true,
            threads,
            progress,
        },
    )
    .map_err(|e| {
        RunError::Dataset(format!(
            "{e} (a folder left by a differently sized suite: remove {} or choose another --out)",
            dir.display()
        ))
    })?;
    let manifest = Manifest::read(&report.manifest).map_err(|e| RunError::Dataset(e.to_string()))?;
    Ok(Prepared {
        name,
        dir,
        manifest,
        role: sized.preset.role,
        rendered: report.rendered,
        render_seconds: if report.rendered > 0 { report.seconds } else { 0.0 },
    })
}

/// A dataset folder given by the user: its `manifest.json` is read, and its role follows from
/// the spec recorded there. Every listed frame must be complete (checksums match).
pub fn existing(dir: &Path) -> Result<Prepared, RunError> {
    let path = dir.join("manifest.json");
    if !path.is_file() {
        return Err(RunError::Dataset(format!(
            "{}: no manifest.json (a dataset folder written by `turbid dataset`)",
            dir.display()
        )));
    }
    let manifest = Manifest::read(&path).map_err(|e| RunError::Dataset(e.to_string()))?;
    let damaged = manifest.damaged_frames(dir);
    if !damaged.is_empty() {
        return Err(RunError::Dataset(format!(
            "{}: frames {damaged:?} do not match their checksums",
            dir.display()
        )));
    }
    if manifest.frames.is_empty() {
        return Err(RunError::Dataset(format!(
            "{}: the manifest lists no frame",
            dir.display()
        )));
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "dataset".into());
    Ok(Prepared {
        role: Role::of_spec(&manifest.spec),
        name,
        dir: dir.to_path_buf(),
        manifest,
        rendered: 0,
        render_seconds: 0.0,
    })
}

/// One frame with its truth layers, in linear RGB with the frame's exposure applied to the
/// radiance layers (I, D, B, J), as the stored PNG has it; transmission and albedo are ratios.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The frame's name.
    pub name: String,
    /// Water setting (`-` when the dataset does not vary it).
    pub water: String,
    /// Camera range, metres, when the dataset sets one.
    pub range_m: Option<f64>,
    /// Light setup (`-` when the dataset does not vary it).
    pub light: String,
    /// I, the degraded image.
    pub image: Image,
    /// The image the camera stored, which the algorithms get: `NAME.png` decoded to linear
    /// units when the frame has a sensor model (shot and read noise, quantisation), else I.
    pub camera: Image,
    /// D, the direct component.
    pub direct: Image,
    /// B, the backscatter.
    pub backscatter: Image,
    /// J, the clean image.
    pub clean: Image,
    /// t = D/J per channel.
    pub transmission: Image,
    /// Surface albedo.
    pub albedo: Image,
    /// Range along the camera ray, metres (∞ where no surface).
    pub range: Vec<f32>,
    /// Pixels with a surface (finite range).
    pub surface: Vec<bool>,
    /// The frame's sidecar (`NAME.json`).
    pub sidecar: serde_json::Value,
    /// A sequence frame's flicker-free truth (`NAME_flat.exr`'s I, exposed like `image`), when
    /// the dataset has one.
    pub flicker_free: Option<Image>,
    /// The colour checker's visible patches (from `NAME.truth.json`), when the dataset has one.
    pub chart: Option<ChartPatches>,
}

/// The visible patches of `truth["color_checker"]`, or `None` without a chart or without any
/// patch fully in view.
fn chart_from_truth(truth: &serde_json::Value, width: usize, height: usize) -> Option<ChartPatches> {
    let patches = truth.get("color_checker")?.get("patches")?.as_array()?;
    let quads: Vec<PatchQuad> = patches
        .iter()
        .filter(|p| p["in_image"].as_bool() == Some(true))
        .filter_map(|p| {
            let id = p["id"].as_u64()? as u32;
            let corner = |k: usize| -> Option<[f64; 2]> {
                let c = p["pixel_quad"].get(k)?.as_array()?;
                Some([c.first()?.as_f64()?, c.get(1)?.as_f64()?])
            };
            let quad = [corner(0)?, corner(1)?, corner(2)?, corner(3)?];
            let s = p["srgb_d65"].as_array()?;
            let srgb = [s.first()?.as_f64()?, s.get(1)?.as_f64()?, s.get(2)?.as_f64()?];
            Some(PatchQuad {
                id,
                corners: quad,
                srgb_d65: srgb,
            })
        })
        .collect();
    let chart = ChartPatches::from_quads(&quads, width, height);
    (!chart.rects.is_empty()).then_some(chart)
}

fn read_json(path: &Path) -> Result<serde_json::Value, RunError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| RunError::Dataset(format!("{}: {e}", path.display())))
}

/// Reads frame `name` of the dataset in `dir` (its EXR and sidecar) with the sampled
/// parameters of its manifest record.
pub fn read_frame(dir: &Path, record: &turbid_render::dataset::FrameRecord) -> Result<Frame, RunError> {
    let name = &record.name;
    let exr = dir.join(format!("{name}.exr"));
    let all = Image::read_exr(&exr).map_err(|e| RunError::Dataset(format!("{}: {e}", exr.display())))?;
    let sidecar = read_json(&dir.join(format!("{name}.json")))?;
    let exposure = sidecar["png_exposure"].as_f64().unwrap_or(1.0) as f32;
    let layer = |prefix: &str, scale: f32| -> Result<Image, RunError> {
        let mut img = all
            .rgb_layer(prefix)
            .map_err(|e| RunError::Dataset(format!("{}: {e}", exr.display())))?;
        if scale != 1.0 {
            for c in 0..3 {
                for v in img.plane_at_mut(c) {
                    *v *= scale;
                }
            }
        }
        Ok(img)
    };
    let range = all
        .plane("Z")
        .ok_or_else(|| RunError::Dataset(format!("{}: no Z channel", exr.display())))?
        .to_vec();
    let surface = range.iter().map(|z| z.is_finite() && *z > 0.0).collect();
    let flat_name = format!("{name}_flat.exr");
    let flicker_free = match record.files.iter().find(|f| f.path == flat_name) {
        Some(_) => {
            let path = dir.join(&flat_name);
            let mut img = Image::read_exr(&path)
                .and_then(|all| all.rgb_layer(""))
                .map_err(|e| RunError::Dataset(format!("{}: {e}", path.display())))?;
            for c in 0..3 {
                for v in img.plane_at_mut(c) {
                    *v *= exposure;
                }
            }
            Some(img)
        }
        None => None,
    };
    let truth_name = format!("{name}.truth.json");
    let chart = match record.files.iter().any(|f| f.path == truth_name) {
        true => chart_from_truth(&read_json(&dir.join(&truth_name))?, all.width(), all.height()),
        false => None,
    };
    let p = &record.parameters;
    let text = |k: &str| p.get(k).and_then(|v| v.as_str()).unwrap_or("-").to_string();
    let image = layer("", exposure)?;
    let camera = match sidecar.get("sensor").is_some_and(|s| !s.is_null()) {
        true => {
            let png = dir.join(format!("{name}.png"));
            Image::read_ldr(&png).map_err(|e| RunError::Dataset(format!("{}: {e}", png.display())))?
        }
        false => image.clone(),
    };
    Ok(Frame {
        name: name.clone(),
        water: text("water.level"),
        range_m: p.get("camera.range_m").and_then(|v| v.as_f64()),
        light: text("lights.setup"),
        image,
        camera,
        direct: layer("direct", exposure)?,
        backscatter: layer("backscatter", exposure)?,
        clean: layer("clean", exposure)?,
        transmission: layer("transmission", 1.0)?,
        albedo: layer("albedo", 1.0)?,
        range,
        surface,
        sidecar,
        flicker_free,
        chart,
    })
}

/// Reads `NAME.truth.json` of a frame.
pub fn read_truth(dir: &Path, name: &str) -> Result<serde_json::Value, RunError> {
    read_json(&dir.join(format!("{name}.truth.json")))
}
