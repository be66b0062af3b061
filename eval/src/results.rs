//! `results.json`: everything a benchmark run measured — every score per frame and per
//! calibration method, the aggregates by water type, range and light, the flat table of gated
//! scores the regression gate compares, the timings (never gated) and the environment.
//!
//! Format `turbid-bench/1`. The gate reads only [`BenchResults::scores`]: a map from a stable
//! key to `{ metric, value }`, where `metric` names a [`crate::Metric`] or a
//! [`crate::metrics::CalibrationScore`] (which gives the direction). Keys:
//!
//! - `enhance/DATASET/ALGORITHM/GROUP/METRIC`, with GROUP `all`, `water=NAME`, `range=R m` or
//!   `light=NAME` (the mean over the frames of the group);
//! - `calib/DATASET/METHOD/rms_px`, `calib/DATASET/METHOD/reprojection_px@D m`,
//!   `calib/DATASET/METHOD/param/NAME`;
//! - `calib/DATASET/detection/detection_rms_px`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::EvalError;

/// The format name and version of `results.json`.
pub const RESULTS_FORMAT: &str = "turbid-bench/1";

/// One gated score.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The metric's registry name (gives the direction and the unit).
    pub metric: String,
    /// Its value.
    pub value: f64,
}

/// Where and how the run was made.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Environment {
    /// Turbid's version.
    pub turbid_version: String,
    /// The git commit Turbid was built from (`-dirty` with uncommitted changes), or `unknown`.
    pub git_commit: String,
    /// The host name.
    pub hostname: String,
    /// Operating system and architecture (`linux x86_64`).
    pub os: String,
    /// The CPU model, from `/proc/cpuinfo` where there is one.
    pub cpu: String,
    /// Logical CPUs available to the process.
    pub cpus: usize,
    /// Threads the run used (rendering and the algorithms' thread pool).
    pub threads: usize,
    /// Start of the run, seconds since the Unix epoch (UTC).
    pub started_unix_s: u64,
}

/// A dataset the run used.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DatasetRun {
    /// Its name (the preset's, or the folder's).
    pub name: String,
    /// What it is for: `enhancement`, `sequence` or `calibration`.
    pub role: String,
    /// The folder.
    pub dir: String,
    /// Frames used.
    pub frames: usize,
    /// SHA-256 of its spec.
    pub spec_sha256: String,
    /// Frames rendered by this run (0 when reused).
    pub rendered: u64,
    /// Seconds spent rendering.
    pub render_seconds: f64,
}

/// The scores of one algorithm on one frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EnhancementRecord {
    /// The dataset.
    pub dataset: String,
    /// The frame's name.
    pub frame: String,
    /// The water setting's name (`-` when the dataset does not vary it).
    pub water: String,
    /// The camera range in metres, when the dataset sets one.
    pub range_m: Option<f64>,
    /// The light setup's name (`-` when the dataset does not vary it).
    pub light: String,
    /// The algorithm (`input`: the degraded image itself, scored as a baseline).
    pub algorithm: String,
    /// Wall-clock seconds of the algorithm on this frame (a sequence algorithm's time is
    /// divided over its frames).
    pub seconds: f64,
    /// Metric name → value.
    pub metrics: BTreeMap<String, f64>,
    /// The frame's visibility: the fraction of the luminance reaching the camera over its
    /// surface pixels that is the scene's direct signal, ΣY(D) / ΣY(I) (1 in clear water, 0
    /// when backscatter is all there is); absent without surface pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visibility: Option<f64>,
    /// How far the dark-channel prior holds for the frame's clean image: the fraction of its
    /// surface pixels whose dark channel (15 × 15 patch, sRGB-encoded) is below 25/255 (about 0.9
    /// for haze-free outdoor images); absent without surface pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dark_prior: Option<f64>,
    /// The haze the dark-channel prior sees in the input: the median over the surface pixels of
    /// the input's dark channel (15 × 15 patch, sRGB-encoded); near 0, DCP returns the input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_dark_channel: Option<f64>,
    /// The Monte Carlo noise the frame's render reached, from its sidecar's `stats`; absent
    /// where the sidecar has none (a render below 2 spp).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render_noise: Option<RenderNoise>,
}

/// A frame's render noise: its spp and the relative noise ρ of I and of J that the renderer
/// estimated from the two halves of its samples (`turbid_render::render::FrameNoise`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderNoise {
    /// Samples per pixel rendered.
    pub spp: u32,
    /// ρ of I.
    pub image: f64,
    /// ρ of the clean layer J.
    pub clean: f64,
}

/// The mean of one metric over a group of frames.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Aggregate {
    /// The dataset.
    pub dataset: String,
    /// The algorithm.
    pub algorithm: String,
    /// `all`, `water`, `range` or `light`.
    pub group_by: String,
    /// The group (`all`, a water or light name, a range like `1.5 m`).
    pub group: String,
    /// The metric.
    pub metric: String,
    /// The mean over the group's frames.
    pub mean: f64,
    /// How many frames.
    pub n: usize,
}

/// One parameter of a calibration, against the truth.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ParameterRecord {
    /// The parameter.
    pub name: String,
    /// The estimate.
    pub estimate: f64,
    /// The truth.
    pub truth: f64,
    /// estimate − truth.
    pub error: f64,
    /// The estimate's standard error, when the method reports one.
    pub std_error: Option<f64>,
}

/// Multi-depth re-projection error at one depth.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DepthRecord {
    /// Plane distance, metres.
    pub depth_m: f64,
    /// Mean pixel error.
    pub mean_px: f64,
    /// RMS pixel error.
    pub rms_px: f64,
    /// Largest pixel error.
    pub max_px: f64,
}

/// One calibration method on one dataset.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CalibrationRecord {
    /// The dataset.
    pub dataset: String,
    /// The method (`zhang-pinhole`, `zhang-brown`, `flatport`, `hall`, `faugeras`).
    pub method: String,
    /// What it was given (e.g. `9 detected views`, `synthetic 3D target`).
    pub input: String,
    /// Views used.
    pub views: usize,
    /// RMS reprojection error on the calibration views, pixels.
    pub rms_px: f64,
    /// Parameter errors, where the truth has the parameter.
    pub parameters: Vec<ParameterRecord>,
    /// Multi-depth re-projection, per depth.
    pub per_depth: Vec<DepthRecord>,
    /// Seconds.
    pub seconds: f64,
    /// What the truth of the parameters is, and what the method cannot model.
    pub note: String,
}

/// Target detection on one dataset.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DetectionRecord {
    /// The dataset.
    pub dataset: String,
    /// Views with a detected board.
    pub detected: usize,
    /// Views in the dataset.
    pub views: usize,
    /// Why the others failed.
    pub failures: Vec<String>,
    /// RMS distance of the detected corners to the exact pixels, over all detected views.
    pub rms_px: f64,
}

/// One algorithm's images of a showcase frame (paths relative to the output folder).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShowcaseAlgorithm {
    /// The algorithm.
    pub algorithm: String,
    /// Its output (8-bit sRGB PNG).
    pub image: String,
    /// Heat map of the per-pixel ΔE00 of the output against J.
    pub j_error: String,
    /// Heat map of |t̂ − t| (mean over channels), when the algorithm estimates t.
    pub t_error: Option<String>,
}

/// A frame the report shows as an image grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShowcaseFrame {
    /// The dataset.
    pub dataset: String,
    /// The frame.
    pub frame: String,
    /// Its water, range and light, as a caption.
    pub caption: String,
    /// The degraded input I.
    pub input: String,
    /// The clean image J.
    pub clean: String,
    /// The true transmission t (as an RGB image).
    pub transmission: String,
    /// Every algorithm's images.
    pub algorithms: Vec<ShowcaseAlgorithm>,
}

/// Wall-clock seconds (reported, never gated).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Timings {
    /// The whole run.
    pub total_s: f64,
    /// Rendering (0 when every dataset was reused).
    pub render_s: f64,
    /// Loading frames, running and scoring the enhancement algorithms.
    pub enhancement_s: f64,
    /// Detection and calibration.
    pub calibration_s: f64,
    /// Writing images, plots and the report.
    pub report_s: f64,
    /// Per algorithm or method: the total seconds over its frames.
    pub per_algorithm_s: BTreeMap<String, f64>,
}

/// The whole `results.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BenchResults {
    /// [`RESULTS_FORMAT`].
    pub format: String,
    /// `quick`, `full` or `tiny`.
    pub suite: String,
    /// Where and how.
    pub environment: Environment,
    /// The datasets.
    pub datasets: Vec<DatasetRun>,
    /// Every algorithm on every frame.
    pub enhancement: Vec<EnhancementRecord>,
    /// Means by group.
    pub aggregates: Vec<Aggregate>,
    /// Target detection.
    pub detection: Vec<DetectionRecord>,
    /// Every calibration method.
    pub calibration: Vec<CalibrationRecord>,
    /// The gated scores, by key (see the module doc).
    pub scores: BTreeMap<String, Score>,
    /// Timings.
    pub timings: Timings,
    /// Algorithms or methods that failed, with the reason (their scores are missing).
    pub failures: Vec<String>,
    /// The frames the report shows.
    pub showcase: Vec<ShowcaseFrame>,
    /// The plots the report shows (SVG paths relative to the output folder), with a title.
    pub plots: Vec<(String, String)>,
    /// The values the enhancement algorithms worked on: `linear` (radiance) or `encoded`
    /// (sRGB values); their outputs are scored in linear values either way.
    #[serde(default = "linear")]
    pub input_space: String,
    /// With `--replicate`: per enhancement dataset and metric, Kendall's τ-b between the
    /// methods' rankings on two spec seeds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ranking_stability: Vec<RankingStability>,
}

/// How well one metric's ranking of the methods holds on a second seed of a dataset.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RankingStability {
    /// The dataset.
    pub dataset: String,
    /// The metric.
    pub metric: String,
    /// Kendall's τ-b between the methods' means on the two seeds.
    pub kendall_tau: f64,
    /// Methods ranked.
    pub methods: usize,
}

fn linear() -> String {
    "linear".into()
}

impl BenchResults {
    /// Reads a results file.
    pub fn read(path: &Path) -> Result<Self, EvalError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| EvalError::InvalidParameter(format!("{}: cannot read: {e}", path.display())))?;
        serde_json::from_str(&text).map_err(|e| {
            EvalError::InvalidParameter(format!(
                "{}: not a Turbid results file ({RESULTS_FORMAT}): {e}",
                path.display()
            ))
        })
    }

    /// Writes it as pretty JSON.
    pub fn write(&self, path: &Path) -> Result<(), crate::RunError> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| crate::RunError::Format(format!("cannot serialise the results: {e}")))?;
        std::fs::write(path, text).map_err(|e| crate::RunError::io(path, e))
    }
}

/// Means of every metric of `records` per (dataset, algorithm) over all frames and by water,
/// range, light and light+water (`"sun-sky+coastal-3C"`), in a stable order.
pub fn aggregate(records: &[EnhancementRecord]) -> Vec<Aggregate> {
    /// (dataset, algorithm, group_by, group, metric).
    type Key = (String, String, String, String, String);
    let mut acc: BTreeMap<Key, (f64, usize)> = BTreeMap::new();
    for r in records {
        let mut groups = vec![("all", "all".to_string())];
        if r.water != "-" {
            groups.push(("water", r.water.clone()));
        }
        if let Some(z) = r.range_m {
            groups.push(("range", range_label(z)));
        }
        if r.light != "-" {
            groups.push(("light", r.light.clone()));
            if r.water != "-" {
                // Each light in each water: natural light and lamps fail and help differently.
                groups.push(("light_water", format!("{}+{}", r.light, r.water)));
            }
        }
        for (by, g) in groups {
            for (m, v) in &r.metrics {
                let e = acc
                    .entry((r.dataset.clone(), r.algorithm.clone(), by.into(), g.clone(), m.clone()))
                    .or_insert((0.0, 0));
                e.0 += v;
                e.1 += 1;
            }
        }
    }
    acc.into_iter()
        .map(|((dataset, algorithm, group_by, group, metric), (s, n))| Aggregate {
            dataset,
            algorithm,
            group_by,
            group,
            metric,
            mean: s / n as f64,
            n,
        })
        .collect()
}

/// `1.5 m`: the label of a range group.
pub fn range_label(range_m: f64) -> String {
    format!("{} m", (range_m * 1000.0).round() / 1000.0)
}

/// The gated score key of an aggregate.
pub fn aggregate_key(a: &Aggregate) -> String {
    let group = if a.group_by == "all" {
        "all".to_string()
    } else {
        format!("{}={}", a.group_by, a.group)
    };
    format!("enhance/{}/{}/{}/{}", a.dataset, a.algorithm, group, a.metric)
}

/// The flat table of gated scores of a run: every aggregate, every calibration RMS,
/// re-projection per depth and parameter error, and the detection RMS.
pub fn gated_scores(
    aggregates: &[Aggregate],
    calibration: &[CalibrationRecord],
    detection: &[DetectionRecord],
) -> BTreeMap<String, Score> {
    let mut out = BTreeMap::new();
    let mut put = |k: String, metric: &str, value: f64| {
        if value.is_finite() {
            out.insert(
                k,
                Score {
                    metric: metric.into(),
                    value,
                },
            );
        }
    };
    for a in aggregates {
        put(aggregate_key(a), &a.metric, a.mean);
    }
    for c in calibration {
        let base = format!("calib/{}/{}", c.dataset, c.method);
        put(format!("{base}/rms_px"), "rms_px", c.rms_px);
        for d in &c.per_depth {
            put(
                format!("{base}/reprojection_px@{} m", d.depth_m),
                "reprojection_px",
                d.mean_px,
            );
        }
        for p in &c.parameters {
            put(format!("{base}/param/{}", p.name), "parameter_abs_error", p.error.abs());
        }
    }
    for d in detection {
        put(
            format!("calib/{}/detection/detection_rms_px", d.dataset),
            "detection_rms_px",
            d.rms_px,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(water: &str, range: f64, psnr: f64) -> EnhancementRecord {
        EnhancementRecord {
            dataset: "d".into(),
            frame: "f".into(),
            water: water.into(),
            range_m: Some(range),
            light: "-".into(),
            algorithm: "dcp".into(),
            seconds: 0.0,
            metrics: [("psnr".to_string(), psnr)].into_iter().collect(),
            visibility: None,
            dark_prior: None,
            input_dark_channel: None,
            render_noise: None,
        }
    }

    #[test]
    fn aggregates_are_the_group_means() {
        let r = [record("a", 1.5, 10.0), record("b", 1.5, 20.0), record("a", 4.0, 40.0)];
        let agg = aggregate(&r);
        let get = |by: &str, g: &str| {
            agg.iter()
                .find(|a| a.group_by == by && a.group == g)
                .map(|a| (a.mean, a.n))
                .unwrap()
        };
        assert_eq!(get("all", "all"), (70.0 / 3.0, 3));
        assert_eq!(get("water", "a"), (25.0, 2));
        assert_eq!(get("range", "1.5 m"), (15.0, 2));
        assert!(!agg.iter().any(|a| a.group_by == "light" || a.group_by == "light_water"));
        // With light setups: by light, and by light in each water.
        let mut lit = r.clone();
        lit[0].light = "sun".into();
        lit[1].light = "sun".into();
        lit[2].light = "lamp".into();
        let agg_lit = aggregate(&lit);
        let get_lit = |g: &str| {
            agg_lit
                .iter()
                .find(|a| a.group_by == "light_water" && a.group == g)
                .map(|a| (a.mean, a.n))
        };
        assert_eq!(get_lit("sun+a"), Some((10.0, 1)));
        assert_eq!(get_lit("sun+b"), Some((20.0, 1)));
        assert_eq!(get_lit("lamp+a"), Some((40.0, 1)));
        assert_eq!(get_lit("lamp+b"), None);
        let scores = gated_scores(&agg, &[], &[]);
        assert_eq!(scores["enhance/d/dcp/water=b/psnr"].value, 20.0);
        assert_eq!(scores["enhance/d/dcp/range=4 m/psnr"].metric, "psnr");
    }
}
