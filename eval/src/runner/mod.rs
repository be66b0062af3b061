//! The benchmark runner: renders (or reuses) a suite's datasets, runs every enhancement
//! algorithm and calibration method on them, scores them against the truth layers, times them,
//! and writes `results.json`, `report.md` and `report.html` into one folder.
//!
//! Suites (every seed fixed, so a suite gives the same scores on every run and machine, and the
//! regression gate can hold them):
//!
//! | suite | enhance-small | flicker-seq | colorchecker-ranges | calib-flatport | on 2 cores |
//! |---|---|---|---|---|---|
//! | `tiny` | 8 frames, 48×36, 4 spp | 4 frames, 48×36, 4 spp | 4 frames, 96×72, 4 spp | 4 views, 160×120, 8 spp | seconds (tests) |
//! | `quick` | 9 frames (3 waters × 3 lights, a Latin square in 3 ranges), 256×192, 16 spp cap | 8 frames, 256×192, 8 spp | 12 frames (4 waters × 3 ranges), 256×192, 2 spp | 12 views, 160×120, 16 spp | a few minutes (CI) |
//! | `full` | 9 frames at 640×480, 64 spp cap | 24 frames, 640×480, 16 spp | 12 frames, 640×480, 32 spp | 12 views, 160×120, 64 spp | about 1.5 h (estimated from the quick suite's renders) |
//!
//! flicker-seq frames are also scored against their flicker-free truth (`psnr_flicker_free`);
//! colorchecker-ranges frames by the chart's patches (`checker_ciede2000_d65`,
//! `checker_grey_angular_error`, [`crate::metrics::checker`]).

pub mod calibration;
pub mod colmap;
pub mod datasets;
pub mod enhancement;
pub mod paired;
pub mod predictions;

use std::path::{Path, PathBuf};
use std::time::Instant;

use turbid_enhance::Algorithm;

pub use crate::error::RunError;
use crate::results::{BenchResults, DatasetRun, RESULTS_FORMAT, Timings, aggregate, gated_scores};
use datasets::{CALIB_FLATPORT, COLORCHECKER_RANGES, ENHANCE_SMALL, FLICKER_SEQ, Prepared, Role, Sized};

/// A benchmark suite: which datasets, at which size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    /// Seconds: the end-to-end tests.
    Tiny,
    /// About a minute on 2 cores: CI and the committed regression baseline.
    Quick,
    /// The dataset presets as they are: `turbid demo`.
    Full,
}

impl Suite {
    /// The suite of this name.
    pub fn from_name(name: &str) -> Result<Suite, RunError> {
        match name {
            "tiny" => Ok(Suite::Tiny),
            "quick" => Ok(Suite::Quick),
            "full" => Ok(Suite::Full),
            other => Err(RunError::Invalid(format!(
                "unknown suite '{other}' (quick, full, tiny)"
            ))),
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Suite::Tiny => "tiny",
            Suite::Quick => "quick",
            Suite::Full => "full",
        }
    }

    /// Its datasets, sized.
    pub fn datasets(self) -> Vec<Sized> {
        let s = |preset, count, resolution, spp| Sized {
            preset,
            count,
            resolution,
            spp,
            replicate: false,
        };
        match self {
            Suite::Tiny => vec![
                s(ENHANCE_SMALL, Some(8), Some([48, 36]), Some(4)),
                s(FLICKER_SEQ, Some(4), Some([48, 36]), Some(4)),
                s(COLORCHECKER_RANGES, Some(4), Some([96, 72]), Some(4)),
                s(CALIB_FLATPORT, Some(4), None, Some(8)),
            ],
            Suite::Quick => vec![
                // At the spec's 256 × 192 and 16-spp cap: frames a person can see.
                s(ENHANCE_SMALL, None, None, None),
                s(FLICKER_SEQ, Some(8), Some([256, 192]), Some(8)),
                // At 256 × 192 too; 2 spp (a pair of photon maps) costs 1.4 times 128 × 96 at 8.
                s(COLORCHECKER_RANGES, None, Some([256, 192]), Some(2)),
                s(CALIB_FLATPORT, None, None, Some(16)),
            ],
            Suite::Full => vec![
                // 640 × 480 images: the size of published enhancement benchmarks.
                s(ENHANCE_SMALL, None, Some([640, 480]), Some(64)),
                s(FLICKER_SEQ, None, Some([640, 480]), None),
                s(COLORCHECKER_RANGES, None, Some([640, 480]), None),
                s(CALIB_FLATPORT, None, None, None),
            ],
        }
    }
}

/// How to run a benchmark.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// The suite.
    pub suite: Suite,
    /// Only these algorithms and calibration methods (`None`: all).
    pub algorithms: Option<Vec<String>>,
    /// Dataset folders to use instead of rendering the suite's datasets of the same role.
    pub datasets: Vec<PathBuf>,
    /// The output folder (results, report, images; rendered datasets under `datasets/`).
    pub out: PathBuf,
    /// Render threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Progress bars and messages on stderr.
    pub progress: bool,
    /// The values the enhancement algorithms work on.
    pub input_space: turbid_enhance::InputSpace,
    /// Also render each of the suite's enhancement datasets from a second spec seed and report
    /// how well each metric's ranking of the methods holds (Kendall's τ-b).
    pub replicate: bool,
}

/// The selected enhancement algorithms and calibration methods.
fn select(names: &Option<Vec<String>>) -> Result<(Vec<Algorithm>, Vec<&'static str>), RunError> {
    let Some(names) = names else {
        return Ok((Algorithm::ALL.to_vec(), calibration::METHODS.to_vec()));
    };
    let (mut algs, mut methods) = (Vec::new(), Vec::new());
    for n in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        if let Some(a) = Algorithm::from_name(n) {
            algs.push(a);
        } else if let Some(m) = calibration::METHODS.iter().find(|m| **m == n) {
            methods.push(*m);
        } else {
            let known: Vec<&str> = Algorithm::ALL
                .iter()
                .map(|a| a.name())
                .chain(calibration::METHODS)
                .collect();
            return Err(RunError::Invalid(format!(
                "unknown algorithm or calibration method '{n}' (known: {})",
                known.join(", ")
            )));
        }
    }
    Ok((algs, methods))
}

fn say(progress: bool, msg: &str) {
    if progress {
        log::info!("{msg}");
    }
}

/// Runs a benchmark and writes `results.json`, `report.md` and `report.html` into `options.out`.
pub fn run_bench(options: &BenchOptions) -> Result<BenchResults, RunError> {
    let start = Instant::now();
    let (algorithms, methods) = select(&options.algorithms)?;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    let threads = options.threads.unwrap_or_else(rayon::current_num_threads);
    let environment = crate::environment::capture(threads);

    // Datasets: the given folders, then the suite's for the roles still missing.
    let mut prepared: Vec<Prepared> = Vec::new();
    for d in &options.datasets {
        let p = datasets::existing(d)?;
        if prepared.iter().any(|q| q.dir == p.dir) {
            return Err(RunError::Invalid(format!("--dataset {} given twice", d.display())));
        }
        prepared.push(p);
    }
    let t_render = Instant::now();
    let wanted = |role: Role| match role {
        Role::Enhancement => algorithms.iter().any(|a| !a.is_sequence()),
        Role::Sequence => algorithms.iter().any(|a| a.is_sequence()),
        Role::Calibration => !methods.is_empty(),
    };
    let given: Vec<Role> = prepared.iter().map(|p| p.role).collect();
    for sized in options.suite.datasets() {
        // A dataset of this role given (it replaces all of the suite's of that role), or nothing
        // selected that would run on it: nothing to render.
        if given.contains(&sized.preset.role) || !wanted(sized.preset.role) {
            continue;
        }
        say(
            options.progress,
            &format!("dataset {} ({})", sized.preset.name, options.suite.name()),
        );
        prepared.push(datasets::render(&sized, out, options.threads, options.progress)?);
    }
    let render_s = t_render.elapsed().as_secs_f64();

    let mut results = empty_results(options.suite.name(), environment, &prepared.iter().collect::<Vec<_>>());
    results.input_space = options.input_space.name().into();

    let t_enh = Instant::now();
    for p in prepared.iter().filter(|p| p.role != Role::Calibration) {
        say(options.progress, &format!("enhancement on {}", p.name));
        let scored = match p.role {
            Role::Sequence => enhancement::run_sequence(p, &algorithms, out)?,
            _ => enhancement::run_single(p, &algorithms, out, 4, options.input_space)?,
        };
        add_scored(&mut results, scored);
    }
    if options.replicate {
        replicate_rankings(&mut results, options, &algorithms)?;
    }
    let enhancement_s = t_enh.elapsed().as_secs_f64();

    let t_cal = Instant::now();
    for p in prepared.iter().filter(|p| p.role == Role::Calibration) {
        say(options.progress, &format!("calibration on {}", p.name));
        let c = calibration::run(p, &methods)?;
        results.detection.extend(c.detection);
        results.calibration.extend(c.records);
        results.failures.extend(c.failures);
        for (k, v) in c.seconds {
            *results.timings.per_algorithm_s.entry(k).or_insert(0.0) += v;
        }
    }
    let calibration_s = t_cal.elapsed().as_secs_f64();

    finish(&mut results, out, start, [render_s, enhancement_s, calibration_s])?;
    Ok(results)
}

/// Adds an enhancement run's records, failures, showcase and seconds to `results`.
pub(crate) fn add_scored(results: &mut BenchResults, scored: enhancement::Scored) {
    results.enhancement.extend(scored.records);
    results.failures.extend(scored.failures);
    results.showcase.extend(scored.showcase);
    for (k, v) in scored.seconds {
        *results.timings.per_algorithm_s.entry(k).or_insert(0.0) += v;
    }
}

/// Aggregates and gates the scores, draws the plots, fills in the timings (`phases`: render,
/// enhancement and calibration seconds) and writes the results and reports into `out`.
pub(crate) fn finish(results: &mut BenchResults, out: &Path, start: Instant, phases: [f64; 3]) -> Result<(), RunError> {
    results.aggregates = aggregate(&results.enhancement);
    results.scores = gated_scores(&results.aggregates, &results.calibration, &results.detection);
    let t_rep = Instant::now();
    results.plots = crate::report::plots::write_plots(results, out)?;
    let [render_s, enhancement_s, calibration_s] = phases;
    results.timings = Timings {
        total_s: 0.0,
        render_s,
        enhancement_s,
        calibration_s,
        report_s: t_rep.elapsed().as_secs_f64(),
        per_algorithm_s: std::mem::take(&mut results.timings.per_algorithm_s),
    };
    results.timings.total_s = start.elapsed().as_secs_f64();
    write_all(results, out)
}

/// Results with the run's datasets and nothing scored yet.
/// Renders a replicate of each of the suite's single-image enhancement datasets (given folders
/// have no spec seed to vary), scores it, and adds each metric's ranking stability.
fn replicate_rankings(
    results: &mut BenchResults,
    options: &BenchOptions,
    algorithms: &[Algorithm],
) -> Result<(), RunError> {
    for sized in options.suite.datasets() {
        if sized.preset.role != Role::Enhancement || !results.datasets.iter().any(|d| d.name == sized.preset.name) {
            continue;
        }
        let replicate = Sized {
            replicate: true,
            ..sized
        };
        say(options.progress, &format!("replicate {}", replicate.name()));
        let p = datasets::render(&replicate, &options.out, options.threads, options.progress)?;
        let scored = enhancement::run_single(&p, algorithms, &options.out, 0, options.input_space)?;
        let first: Vec<_> = results
            .enhancement
            .iter()
            .filter(|r| r.dataset == sized.preset.name)
            .cloned()
            .collect();
        results.ranking_stability.extend(crate::ranking::ranking_stability(
            sized.preset.name,
            &first,
            &scored.records,
        ));
        results.failures.extend(scored.failures);
    }
    Ok(())
}

pub(crate) fn empty_results(
    suite: &str,
    environment: crate::results::Environment,
    prepared: &[&Prepared],
) -> BenchResults {
    BenchResults {
        format: RESULTS_FORMAT.into(),
        suite: suite.into(),
        environment,
        datasets: prepared
            .iter()
            .map(|p| DatasetRun {
                name: p.name.clone(),
                role: p.role.as_str().into(),
                dir: p.dir.display().to_string(),
                frames: p.manifest.frames.len(),
                spec_sha256: p.manifest.spec_sha256.clone(),
                rendered: p.rendered,
                render_seconds: p.render_seconds,
            })
            .collect(),
        enhancement: Vec::new(),
        aggregates: Vec::new(),
        detection: Vec::new(),
        calibration: Vec::new(),
        scores: Default::default(),
        timings: Timings::default(),
        failures: Vec::new(),
        showcase: Vec::new(),
        plots: Vec::new(),
        input_space: "linear".into(),
        ranking_stability: Vec::new(),
    }
}

/// Writes `results.json`, `report.md` and `report.html` of `results` into `out`.
pub fn write_all(results: &BenchResults, out: &Path) -> Result<(), RunError> {
    results.write(&out.join("results.json"))?;
    let write = |name: &str, text: String| {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| RunError::io(&p, e))
    };
    write("report.md", crate::report::markdown(results))?;
    write("report.html", crate::report::html(results))?;
    Ok(())
}
