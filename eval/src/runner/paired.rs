//! The paired-folder layout of a dataset, the one UIEB/LSUI-style training code reads:
//!
//! ```text
//! DIR/input/NAME.png        the degraded image I, 8-bit sRGB
//! DIR/reference/NAME.png    the clean image J, 8-bit sRGB
//! DIR/train.txt, val.txt, test.txt    frame names, one a line, in manifest order
//! DIR/metadata.jsonl        one line a frame (Hugging Face ImageFolder: `file_name`)
//! ```
//!
//! Both images are the EXR's layers times the sidecar's `png_exposure`, encoded with the sRGB
//! curve and rounded to 8 bits ([`turbid_core::Image::write_png`]): the values `turbid bench`
//! scores, so a method scores the same on either layout up to the 8-bit rounding. (The dataset's
//! own `NAME.png` also carries the port's Fresnel transmittance and any sensor model.)
//!
//! The split is deterministic and does not depend on the frames' order: frames are ranked by the
//! SHA-256 of their name; the first tenth (at least one frame from 3 frames on) is `test`, the
//! next tenth `val`, the rest `train`. A metadata line holds `file_name` (the input, relative to
//! DIR), `reference_file_name`, `frame`, `split`, `water`, `range_m`, `light` (the sampled
//! settings, `-` and `null` where the dataset does not vary them) and `spec_sha256`.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use turbid_core::Image;
use turbid_render::dataset::{FrameRecord, Manifest};

use super::RunError;
use super::datasets::{Frame, Prepared, Role, existing, read_frame};

/// The three splits, in the order of their files.
pub const SPLITS: [&str; 3] = ["train", "val", "test"];

/// What an export wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PairedSummary {
    /// The folder.
    pub dir: PathBuf,
    /// Frames per split: train, val, test.
    pub counts: [usize; 3],
}

/// The split of each name (0 train, 1 val, 2 test), by the rank of the SHA-256 of the name.
pub fn split_of(names: &[String]) -> Vec<usize> {
    let n = names.len();
    let tenth = if n >= 3 { (n / 10).max(1) } else { 0 };
    let mut order: Vec<(String, usize)> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let digest = Sha256::digest(name.as_bytes());
            (digest.iter().map(|b| format!("{b:02x}")).collect(), i)
        })
        .collect();
    order.sort();
    let mut split = vec![0; n];
    for (rank, (_, i)) in order.iter().enumerate() {
        split[*i] = if rank < tenth {
            2
        } else if rank < 2 * tenth {
            1
        } else {
            0
        };
    }
    split
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::io(path, e)
}

/// Writes the paired layout of the Turbid dataset in `dataset` into `out` (which may be the
/// dataset's own folder).
pub fn export(dataset: &Path, out: &Path) -> Result<PairedSummary, RunError> {
    let p = existing(dataset)?;
    if p.role == Role::Calibration {
        return Err(RunError::Invalid(format!(
            "{}: a calibration dataset has no clean images to pair",
            dataset.display()
        )));
    }
    for sub in ["input", "reference"] {
        let d = out.join(sub);
        std::fs::create_dir_all(&d).map_err(io(&d))?;
    }
    let names: Vec<String> = p.manifest.frames.iter().map(|f| f.name.clone()).collect();
    let split = split_of(&names);
    let mut lines = String::new();
    let mut lists = [String::new(), String::new(), String::new()];
    for (k, record) in p.manifest.frames.iter().enumerate() {
        let frame = read_frame(&p.dir, record)?;
        let file = format!("{}.png", frame.name);
        for (sub, img) in [("input", &frame.image), ("reference", &frame.clean)] {
            let path = out.join(sub).join(&file);
            img.write_png(&path).map_err(|e| RunError::image(&path, e))?;
        }
        let line = serde_json::json!({
            "file_name": format!("input/{file}"),
            "reference_file_name": format!("reference/{file}"),
            "frame": frame.name,
            "split": SPLITS[split[k]],
            "water": frame.water,
            "range_m": frame.range_m,
            "light": frame.light,
            "spec_sha256": p.manifest.spec_sha256,
        });
        lines.push_str(&line.to_string());
        lines.push('\n');
        lists[split[k]].push_str(&frame.name);
        lists[split[k]].push('\n');
    }
    for (name, text) in SPLITS.iter().zip(&lists) {
        let path = out.join(format!("{name}.txt"));
        std::fs::write(&path, text).map_err(io(&path))?;
    }
    let path = out.join("metadata.jsonl");
    std::fs::write(&path, lines).map_err(io(&path))?;
    let mut counts = [0; 3];
    for s in split {
        counts[s] += 1;
    }
    Ok(PairedSummary {
        dir: out.to_path_buf(),
        counts,
    })
}

/// Reads a paired folder for scoring: each frame's input and reference (linear RGB); the truth
/// layers a paired folder lacks are zero, and every pixel counts as surface.
pub fn read(dir: &Path) -> Result<(Prepared, Vec<Frame>), RunError> {
    let meta = dir.join("metadata.jsonl");
    let text = std::fs::read_to_string(&meta).map_err(|e| {
        RunError::Dataset(format!(
            "{}: {e} (a paired folder written by `turbid dataset --layout paired`)",
            meta.display()
        ))
    })?;
    let mut frames = Vec::new();
    let mut records = Vec::new();
    let mut spec_sha256 = String::new();
    for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let bad = |what: &str| RunError::Dataset(format!("{} line {}: {what}", meta.display(), i + 1));
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| bad(&e.to_string()))?;
        let field = |k: &str| {
            v.get(k)
                .and_then(|x| x.as_str())
                .map(str::to_string)
                .ok_or_else(|| bad(&format!("no string '{k}'")))
        };
        let name = field("frame")?;
        let read = |k: &str| -> Result<Image, RunError> {
            let path = dir.join(field(k)?);
            Image::read(&path)
                .and_then(|img| img.rgb_layer(""))
                .map_err(|e| RunError::Dataset(format!("{}: {e}", path.display())))
        };
        let (image, clean) = (read("file_name")?, read("reference_file_name")?);
        if (image.width(), image.height()) != (clean.width(), clean.height()) {
            return Err(bad("the input and the reference differ in size"));
        }
        let text_of = |k: &str| v.get(k).and_then(|x| x.as_str()).unwrap_or("-").to_string();
        spec_sha256 = text_of("spec_sha256");
        let zero = Image::from_interleaved_rgb(image.width(), image.height(), &vec![0.0; 3 * image.pixel_count()])
            .map_err(|e| bad(&e.to_string()))?;
        let n = image.pixel_count();
        records.push(FrameRecord {
            index: records.len() as u64,
            name: name.clone(),
            seed: 0,
            parameters: Default::default(),
            files: Vec::new(),
            seconds: 0.0,
        });
        frames.push(Frame {
            name,
            water: text_of("water"),
            range_m: v.get("range_m").and_then(|x| x.as_f64()),
            light: text_of("light"),
            camera: image.clone(),
            image,
            direct: zero.clone(),
            backscatter: zero.clone(),
            clean,
            transmission: zero.clone(),
            albedo: zero,
            range: vec![f32::INFINITY; n],
            surface: vec![true; n],
            sidecar: serde_json::Value::Null,
            flicker_free: None,
            chart: None,
        });
    }
    if frames.is_empty() {
        return Err(RunError::Dataset(format!("{}: lists no frame", meta.display())));
    }
    let name = dir
        .canonicalize()
        .ok()
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "dataset".into());
    let prepared = Prepared {
        name,
        dir: dir.to_path_buf(),
        manifest: Manifest {
            format: "paired".into(),
            turbid_version: env!("CARGO_PKG_VERSION").into(),
            spec_file: String::new(),
            spec_sha256,
            spec: String::new(),
            count: records.len() as u64,
            shard: None,
            frames: records,
        },
        role: Role::Enhancement,
        rendered: 0,
        render_seconds: 0.0,
    };
    Ok((prepared, frames))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_is_a_tenth_each_and_independent_of_order() {
        let names: Vec<String> = (0..40).map(|i| format!("frame_{i:05}")).collect();
        let s = split_of(&names);
        assert_eq!(s.iter().filter(|&&k| k == 2).count(), 4);
        assert_eq!(s.iter().filter(|&&k| k == 1).count(), 4);
        let mut reversed = names.clone();
        reversed.reverse();
        let r = split_of(&reversed);
        for (i, name) in names.iter().enumerate() {
            let j = reversed.iter().position(|n| n == name).unwrap();
            assert_eq!(s[i], r[j], "{name}");
        }
        assert_eq!(split_of(&names[..2]), vec![0, 0]);
        let three = split_of(&names[..3]);
        assert_eq!(three.iter().filter(|&&k| k == 0).count(), 1);
    }
}
