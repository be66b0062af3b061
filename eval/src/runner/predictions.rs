//! Scoring any method's outputs: a folder of predictions, one image per frame of a dataset,
//! scored with the metrics, aggregation and report of `turbid bench` (and, on request, beside
//! the built-in algorithms run on the same frames).
//!
//! A prediction of frame `NAME` is `NAME.png`, `NAME.jpg`, `NAME.jpeg` or `NAME.exr` in the
//! predictions folder. PNG and JPEG are 8- or 16-bit sRGB, decoded to linear RGB; EXR is linear
//! RGB (`R`, `G`, `B`) on the scale of the dataset's PNG, i.e. the EXR's radiance times the
//! sidecar's `png_exposure` (what the Python loader, `python/turbid_datasets`, yields as
//! `image`). Every frame of the manifest is expected: a frame without a prediction, with two, one
//! of another size or one that cannot be decoded is a [`Problem`], and so is a file of the folder
//! that names no frame. Problems are listed in the results' failures and returned; the frames
//! with a readable prediction are scored all the same.
//!
//! Layouts: `turbid` reads the dataset through its manifest and EXR truth layers (every metric
//! of the benchmark); `paired` reads a paired folder (`input/`, `reference/`,
//! `metadata.jsonl`, written by `turbid dataset --layout paired`), where the reference is the
//! 8-bit sRGB PNG of `clean`: the full-reference metrics (PSNR, SSIM, ΔE00, over every pixel)
//! and the no-reference ones only.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use turbid_core::Image;
use turbid_enhance::{Algorithm, Input, Output, Params};

use super::RunError;
use super::datasets::{Frame, Prepared, Role, read_frame};
use super::enhancement::{self, INPUT, score, score_flicker};
use crate::results::BenchResults;

/// The file extensions a prediction may have (lower case).
pub const EXTENSIONS: [&str; 4] = ["png", "jpg", "jpeg", "exr"];

/// How the dataset folder is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// `manifest.json`, `NAME.exr` with the truth layers, `NAME.json` sidecars.
    Turbid,
    /// `input/NAME.png`, `reference/NAME.png`, `metadata.jsonl`.
    Paired,
}

impl Layout {
    /// The layout of this name (`turbid`, `paired`).
    pub fn from_name(name: &str) -> Result<Layout, RunError> {
        match name {
            "turbid" => Ok(Layout::Turbid),
            "paired" => Ok(Layout::Paired),
            other => Err(RunError::Invalid(format!("unknown layout '{other}' (turbid, paired)"))),
        }
    }
}

/// How to score a folder of predictions.
#[derive(Clone, Debug)]
pub struct ScoreOptions {
    /// The dataset folder.
    pub dataset: PathBuf,
    /// Its layout.
    pub layout: Layout,
    /// The folder of predictions (`NAME.png|jpg|jpeg|exr` per frame).
    pub predictions: PathBuf,
    /// The name the predictions are scored under (`None`: the predictions folder's name).
    pub method: Option<String>,
    /// Also run and score the built-in algorithms on the same frames.
    pub with_builtin: bool,
    /// The output folder (results.json, report.md, report.html, images).
    pub out: PathBuf,
    /// Threads (recorded in the environment; the caller sets up the pool).
    pub threads: Option<usize>,
}

/// What is wrong with the predictions of one frame, or with a file of the folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    /// No prediction for this frame.
    Missing {
        /// The frame.
        frame: String,
    },
    /// More than one file for this frame (`NAME.png` and `NAME.exr`).
    Ambiguous {
        /// The frame.
        frame: String,
        /// The files.
        files: Vec<String>,
    },
    /// A file that names no frame of the dataset, or has an extension that is not read.
    Extra {
        /// The file.
        file: String,
    },
    /// A prediction whose size is not the frame's.
    WrongSize {
        /// The file.
        file: String,
        /// Its size, pixels.
        found: [usize; 2],
        /// The frame's.
        expected: [usize; 2],
    },
    /// A prediction that could not be decoded or has no `R`, `G`, `B`.
    Unreadable {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::Missing { frame } => write!(f, "{frame}: no prediction ({frame}.png, .jpg, .jpeg or .exr)"),
            Problem::Ambiguous { frame, files } => {
                write!(f, "{frame}: more than one prediction ({})", files.join(", "))
            }
            Problem::Extra { file } => write!(f, "{file}: names no frame of the dataset"),
            Problem::WrongSize { file, found, expected } => write!(
                f,
                "{file}: {}x{} pixels, the frame is {}x{}",
                found[0], found[1], expected[0], expected[1]
            ),
            Problem::Unreadable { file, reason } => write!(f, "{file}: unreadable: {reason}"),
        }
    }
}

/// What scoring produced.
#[derive(Debug)]
pub struct ScoreReport {
    /// The results, as `turbid bench` writes them (suite `score`).
    pub results: BenchResults,
    /// The name the predictions were scored under.
    pub method: String,
    /// Frames of the dataset.
    pub frames: usize,
    /// Frames whose prediction was scored.
    pub scored: usize,
    /// Everything wrong with the predictions.
    pub problems: Vec<Problem>,
}

impl ScoreReport {
    /// Whether every frame's prediction was scored and the folder holds nothing else.
    pub fn complete(&self) -> bool {
        self.problems.is_empty() && self.scored == self.frames
    }
}

/// The frame's prediction, or what is wrong with it. `files` are the folder's file names.
fn find_prediction(dir: &Path, files: &BTreeSet<String>, frame: &str) -> Result<PathBuf, Problem> {
    let found: Vec<&String> = files
        .iter()
        .filter(|f| matches!(split_name(f), Some((stem, _)) if stem == frame))
        .collect();
    match found.as_slice() {
        [] => Err(Problem::Missing { frame: frame.into() }),
        [one] => Ok(dir.join(one)),
        many => Err(Problem::Ambiguous {
            frame: frame.into(),
            files: many.iter().map(|s| s.to_string()).collect(),
        }),
    }
}

/// `NAME.EXT` with a readable extension → (NAME, ext).
fn split_name(file: &str) -> Option<(&str, String)> {
    let (stem, ext) = file.rsplit_once('.')?;
    let ext = ext.to_ascii_lowercase();
    EXTENSIONS.contains(&ext.as_str()).then_some((stem, ext))
}

/// Reads a prediction as linear RGB of the frame's size.
fn read_prediction(path: &Path, width: usize, height: usize) -> Result<Image, Problem> {
    let file = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let unreadable = |reason: String| Problem::Unreadable {
        file: file.clone(),
        reason,
    };
    let img = Image::read(path).map_err(|e| unreadable(e.to_string()))?;
    let rgb = img.rgb_layer("").map_err(|e| unreadable(e.to_string()))?;
    if rgb.width() != width || rgb.height() != height {
        return Err(Problem::WrongSize {
            file,
            found: [rgb.width(), rgb.height()],
            expected: [width, height],
        });
    }
    if (0..3).any(|c| rgb.plane_at(c).iter().any(|v| !v.is_finite())) {
        return Err(unreadable("holds NaN or infinite values".into()));
    }
    Ok(rgb)
}

/// The regular files of the predictions folder (hidden files left out).
fn list_files(dir: &Path) -> Result<BTreeSet<String>, RunError> {
    let io = |e: std::io::Error| RunError::io(dir, e);
    let mut files = BTreeSet::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if !name.starts_with('.') && entry.path().is_file() {
            files.insert(name);
        }
    }
    Ok(files)
}

/// The dataset's frames with their truth, in manifest order.
fn read_frames(options: &ScoreOptions) -> Result<(Prepared, Vec<Frame>), RunError> {
    match options.layout {
        Layout::Turbid => {
            let p = super::datasets::existing(&options.dataset)?;
            if p.role == Role::Calibration {
                return Err(RunError::Invalid(format!(
                    "{}: a calibration dataset has no images to enhance",
                    options.dataset.display()
                )));
            }
            let frames = p
                .manifest
                .frames
                .iter()
                .map(|fr| read_frame(&p.dir, fr))
                .collect::<Result<Vec<_>, _>>()?;
            Ok((p, frames))
        }
        Layout::Paired => super::paired::read(&options.dataset),
    }
}

/// Scores the predictions (and with `with_builtin` the built-in algorithms) on every frame of
/// the dataset; writes `results.json`, `report.md` and `report.html` into `options.out`.
pub fn run_score(options: &ScoreOptions) -> Result<ScoreReport, RunError> {
    let start = Instant::now();
    let out = &options.out;
    if !options.predictions.is_dir() {
        return Err(RunError::Invalid(format!(
            "{}: no such folder of predictions",
            options.predictions.display()
        )));
    }
    let method = match &options.method {
        Some(m) => m.trim().to_string(),
        None => options
            .predictions
            .canonicalize()
            .ok()
            .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "predictions".into()),
    };
    if method.is_empty() || method.contains('/') {
        return Err(RunError::Invalid(format!(
            "'{method}' cannot name the predictions (no '/', not empty)"
        )));
    }
    if method == INPUT || Algorithm::from_name(&method).is_some() {
        return Err(RunError::Invalid(format!(
            "'{method}' is the name of a built-in algorithm or of the input: name the predictions otherwise"
        )));
    }
    let (prepared, frames) = read_frames(options)?;
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    let threads = options.threads.unwrap_or_else(rayon::current_num_threads);
    let mut results = super::empty_results("score", crate::environment::capture(threads), &[&prepared]);

    // The built-in algorithms first (with the input scored once), as `turbid bench` runs them.
    let t_enh = Instant::now();
    let sequence = prepared.role == Role::Sequence;
    if options.with_builtin {
        let algorithms: Vec<Algorithm> = Algorithm::ALL
            .iter()
            .copied()
            .filter(|a| a.is_sequence() == sequence)
            .collect();
        let scored = match (options.layout, sequence) {
            (Layout::Turbid, true) => enhancement::run_sequence(&prepared, &algorithms, out)?,
            (Layout::Turbid, false) => {
                enhancement::run_single(&prepared, &algorithms, out, 4, turbid_enhance::InputSpace::Linear)?
            }
            (Layout::Paired, _) => run_paired_builtin(&prepared, &frames, &algorithms),
        };
        super::add_scored(&mut results, scored);
    } else {
        for f in &frames {
            let what = format!("{}/{INPUT}", f.name);
            let mut metrics = score(f, &f.image, None, &mut results.failures, &what);
            score_flicker(f, &f.image, &mut metrics, &mut results.failures, &what);
            results
                .enhancement
                .push(enhancement::record(f, &prepared.name, INPUT, 0.0, metrics));
        }
    }

    // The predictions.
    let files = list_files(&options.predictions)?;
    let mut problems = Vec::new();
    let names: BTreeSet<&str> = frames.iter().map(|f| f.name.as_str()).collect();
    for file in &files {
        if !split_name(file).is_some_and(|(stem, _)| names.contains(stem)) {
            problems.push(Problem::Extra { file: file.clone() });
        }
    }
    let mut scored = 0;
    for f in &frames {
        let image = find_prediction(&options.predictions, &files, &f.name)
            .and_then(|p| read_prediction(&p, f.image.width(), f.image.height()));
        let image = match image {
            Ok(i) => i,
            Err(p) => {
                problems.push(p);
                continue;
            }
        };
        let what = format!("{}/{method}", f.name);
        let mut metrics = score(f, &image, None, &mut results.failures, &what);
        score_flicker(f, &image, &mut metrics, &mut results.failures, &what);
        results
            .enhancement
            .push(enhancement::record(f, &prepared.name, &method, 0.0, metrics));
        // Shown beside the built-in algorithms where the report shows this frame.
        if let Some(sc) = results
            .showcase
            .iter_mut()
            .find(|s| s.dataset == prepared.name && s.frame == f.name)
        {
            let output = Output {
                images: vec![image],
                ..Default::default()
            };
            sc.algorithms.push(crate::report::images::showcase_algorithm(
                out,
                &prepared.name,
                f,
                &method,
                &output,
            )?);
        }
        scored += 1;
    }
    problems.sort_by_key(|p| p.to_string());
    results
        .failures
        .extend(problems.iter().map(|p| format!("prediction {p}")));
    let enhancement_s = t_enh.elapsed().as_secs_f64();

    super::finish(&mut results, out, start, [0.0, enhancement_s, 0.0])?;
    Ok(ScoreReport {
        results,
        method,
        frames: frames.len(),
        scored,
        problems,
    })
}

/// The built-in single-image algorithms on a paired dataset's inputs (no range, so the
/// algorithms that need one fail and are listed); only their images are scored, since a
/// paired folder has no truth for their estimates.
fn run_paired_builtin(ds: &Prepared, frames: &[Frame], algorithms: &[Algorithm]) -> enhancement::Scored {
    let mut s = enhancement::Scored::default();
    for f in frames {
        let metrics = score(f, &f.image, None, &mut s.failures, &format!("{}/{INPUT}", f.name));
        s.records.push(enhancement::record(f, &ds.name, INPUT, 0.0, metrics));
        for &a in algorithms.iter().filter(|a| !a.is_sequence()) {
            let images = [f.image.clone()];
            let t0 = Instant::now();
            let result = a.run(&Input::image(&images), &Params::new());
            let secs = t0.elapsed().as_secs_f64();
            *s.seconds.entry(a.name().into()).or_insert(0.0) += secs;
            match result {
                Ok(o) => {
                    let what = format!("{}/{}", f.name, a.name());
                    let metrics = score(f, o.image(), None, &mut s.failures, &what);
                    s.records
                        .push(enhancement::record(f, &ds.name, a.name(), secs, metrics));
                }
                Err(e) => s.failures.push(format!("{}/{}: {e}", f.name, a.name())),
            }
        }
    }
    s
}
