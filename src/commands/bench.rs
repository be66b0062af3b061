//! `turbid bench --suite quick|full [--algorithms a,b] [--dataset DIR] --out DIR`: the
//! evaluation benchmark (turbid-eval's runner): renders or reuses the suite's datasets, runs and
//! scores every enhancement algorithm and calibration method, writes `results.json`,
//! `report.md` and `report.html`.
//!
//! `turbid bench --perf`: the renderer's performance benchmark.
//!
//! `turbid bench --quality [--scenes a,b] [--baseline-binary PATH] [--estimator E] [--backscatter-kernel R] --out DIR`:
//! time to quality
//! (turbid-eval's [`turbid_eval::quality`]): two seeds of each scene at N and 4N spp by this build
//! and the baseline binary, ρ per layer, T(2 %), `quality.json` and `quality.md`.
//!
//! Renders a scene (default: the embedded spot-light seafloor at 256×192) and reports, as medians
//! over repeats measured in the same run: paths per second, rays per second (camera, extension and
//! shadow rays), and the RMSE of the beauty image against a 16× higher spp render of the same
//! scene, at equal time, with and without equiangular sampling.

use std::path::PathBuf;

use anyhow::Context;

use turbid_render::build::{Overrides, apply_overrides, build_scene, load_description, parse_description};
use turbid_render::integrator::IntegratorSettings;
use turbid_render::render::{RenderOptions, RenderedFrame, render};

/// The default benchmark scene, embedded so the benchmark runs from anywhere.
pub const SPOT_SCENE: &str = include_str!("../../scenes/spot-seafloor.toml");

/// Arguments of `turbid bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Run an evaluation suite: `quick` (a few minutes on 2 cores, the CI baseline and `turbid demo`) or `full`
    /// (the image datasets at 640 × 480, enhance-small with a 64-spp cap; the calibration views as they are).
    #[arg(long, value_parser = ["quick", "full", "tiny"])]
    pub suite: Option<String>,
    /// Only these enhancement algorithms and calibration methods, comma-separated
    /// (default: all; see `turbid enhance --list`; zhang-pinhole, zhang-brown, flatport, hall, faugeras).
    #[arg(long, value_delimiter = ',')]
    pub algorithms: Option<Vec<String>>,
    /// A dataset folder (with a manifest.json) to score instead of rendering the suite's
    /// datasets of the same kind (single images, sequence or calibration views); repeatable.
    #[arg(long)]
    pub dataset: Vec<PathBuf>,
    /// Output folder of the suite (results.json, report.md, report.html, images, plots and the
    /// rendered datasets, reused on the next run) or of --quality (quality.json, quality.md).
    #[arg(long, default_value = "reports/run")]
    pub out: PathBuf,
    /// Run the renderer performance benchmark.
    #[arg(long)]
    pub perf: bool,
    /// Run the time-to-quality benchmark (writes quality.json and quality.md into --out).
    #[arg(long)]
    pub quality: bool,
    /// Scenes of the time-to-quality benchmark, comma-separated (default: all of
    /// spot-seafloor, spot-seafloor-harbour, spot-seafloor-jerlov-IB, color-checker-2.5m-coastal, sun-waves).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Option<Vec<String>>,
    /// A second `turbid` binary measured in the same run by the time-to-quality benchmark.
    #[arg(long)]
    pub baseline_binary: Option<PathBuf>,
    /// `render.estimator` for this build's renders in the time-to-quality benchmark (`photons`
    /// or `paths`), set in the scenes lit by lamps only; the baseline renders the scenes as
    /// they are.
    #[arg(long, value_parser = ["photons", "paths"])]
    pub estimator: Option<String>,
    /// `render.backscatter_kernel` (radius in pixels) for this build's renders in the
    /// time-to-quality benchmark, set in every scene.
    #[arg(long, value_parser = parse_kernel)]
    pub backscatter_kernel: Option<f32>,
    /// Scene to benchmark (default: the embedded spot-light seafloor).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Image size WIDTHxHEIGHT (default 256x192 for --perf, 320x240 for --quality).
    #[arg(long, value_parser = super::render::parse_resolution)]
    pub resolution: Option<[u32; 2]>,
    /// Samples per pixel of the timed renders; --perf's reference uses 16 times as many,
    /// --quality renders at this N and at 4N.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Timed repeats (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: u32,
    /// Threads (default: one per core).
    #[arg(long, value_parser = super::parse_threads)]
    pub threads: Option<usize>,
    /// The values the enhancement algorithms of a suite work on: `linear` (radiance, where the
    /// formation model holds) or `encoded` (sRGB values, as published implementations take
    /// 8-bit images). Outputs are scored in linear values either way.
    #[arg(long, value_name = "encoded|linear", default_value = "linear")]
    pub input_space: turbid_enhance::InputSpace,
    /// Also render the suite's enhancement datasets from a second spec seed and report each
    /// metric's ranking stability (Kendall's τ-b of the methods' rankings on the two).
    #[arg(long)]
    pub replicate: bool,
    /// Write the figures as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn rmse(a: &RenderedFrame, b: &RenderedFrame) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for c in ["R", "G", "B"] {
        let (pa, pb) = (a.image.plane(c).unwrap_or(&[]), b.image.plane(c).unwrap_or(&[]));
        for (x, y) in pa.iter().zip(pb) {
            sum += (*x as f64 - *y as f64).powi(2);
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let modes = usize::from(args.suite.is_some()) + usize::from(args.perf) + usize::from(args.quality);
    if modes > 1 {
        anyhow::bail!("give one of --suite, --perf and --quality");
    }
    if let Some(a) = &args.algorithms
        && (a.is_empty() || a.iter().any(|n| n.trim().is_empty()))
    {
        anyhow::bail!(
            "--algorithms {:?}: an empty name (give a comma-separated list, or leave it out for all)",
            a.join(",")
        );
    }
    // The JSON's folder is checked before minutes of rendering, not after.
    if let Some(p) = &args.json {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(".".as_ref());
        if !dir.is_dir() {
            anyhow::bail!("--json {}: the folder {} does not exist", p.display(), dir.display());
        }
        if p.is_dir() {
            anyhow::bail!("--json {}: is a folder, not a file", p.display());
        }
    }
    if let Some(suite) = &args.suite {
        return run_suite(suite, args);
    }
    if args.quality {
        return run_quality(args);
    }
    if !args.perf {
        anyhow::bail!(
            "say what to benchmark: `turbid bench --suite quick|full --out DIR`, `turbid bench --perf` or `turbid bench --quality --out DIR`"
        );
    }
    let resolution = args.resolution.unwrap_or([256, 192]);
    let (mut desc, path) = match &args.scene {
        Some(p) => (load_description(p)?, p.clone()),
        None => (
            parse_description(SPOT_SCENE, "scenes/spot-seafloor.toml".as_ref())?,
            PathBuf::from("scenes/spot-seafloor.toml"),
        ),
    };
    apply_overrides(
        &mut desc,
        &Overrides {
            resolution: Some(resolution),
            spp: Some(args.spp),
            seed: None,
        },
    );
    let scene = build_scene(&desc, &path)?;
    let r = &desc.render;
    let options = |spp: u32, equiangular: bool, seed: u64| RenderOptions {
        spp,
        seed,
        threads: args.threads,
        integrator: IntegratorSettings {
            max_depth: r.max_depth,
            rr_depth: r.rr_depth,
            equiangular,
            ..Default::default()
        },
        progress: false,
        target_noise: None,
        backscatter_kernel: None,
    };
    let go = |o: &RenderOptions| render(&scene, o).map_err(|e| anyhow::anyhow!("{e}"));
    println!(
        "scene {} at {}x{}, {} spp, {} repeats",
        path.display(),
        resolution[0],
        resolution[1],
        args.spp,
        args.repeats
    );
    let mut report = serde_json::Map::new();
    let mut per_variant = Vec::new();
    for equiangular in [true, false] {
        let (mut pps, mut rps, mut secs) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..args.repeats.max(1) {
            let f = go(&options(args.spp, equiangular, 100 + k as u64))?;
            pps.push(f.stats.paths as f64 / f.stats.seconds);
            rps.push(f.stats.rays as f64 / f.stats.seconds);
            secs.push(f.stats.seconds);
        }
        let (pps, rps, secs) = (median(pps), median(rps), median(secs));
        println!(
            "equiangular={equiangular:<5}  median {:.3} Mpaths/s  {:.3} Mrays/s  {:.2} s per render",
            pps / 1e6,
            rps / 1e6,
            secs
        );
        per_variant.push((equiangular, secs));
        report.insert(
            format!("equiangular_{equiangular}"),
            serde_json::json!({ "paths_per_second": pps, "rays_per_second": rps, "seconds": secs }),
        );
    }
    // Reference: 16× the spp, with equiangular sampling (both estimators are unbiased).
    let reference = go(&options(16 * args.spp, true, 7))?;
    println!("reference: {} spp in {:.1} s", 16 * args.spp, reference.stats.seconds);
    // Equal time: each variant gets the spp that fits the equiangular variant's time.
    let budget = per_variant[0].1;
    for (equiangular, secs) in per_variant {
        let spp = ((args.spp as f64 * budget / secs).round() as u32).max(1);
        let mut errs = Vec::new();
        for k in 0..args.repeats.max(1) {
            errs.push(rmse(&go(&options(spp, equiangular, 200 + k as u64))?, &reference));
        }
        let e = median(errs);
        println!("equiangular={equiangular:<5}  equal-time ({budget:.2} s, {spp} spp) RMSE vs reference: {e:.5}");
        if let Some(serde_json::Value::Object(m)) = report.get_mut(&format!("equiangular_{equiangular}")) {
            m.insert("equal_time_spp".into(), spp.into());
            m.insert("equal_time_rmse".into(), e.into());
        }
    }
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&serde_json::Value::Object(report))?)
            .with_context(|| format!("--json {}: cannot write", p.display()))?;
    }
    Ok(())
}

/// A backscatter kernel radius: pixels in [1, 32], as `render.backscatter_kernel` takes it.
fn parse_kernel(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(r) if (1.0..=32.0).contains(&r) => Ok(r),
        _ => Err(format!("'{s}' must be a radius in pixels between 1 and 32")),
    }
}

/// Runs the time-to-quality benchmark and prints its table.
fn run_quality(args: &BenchArgs) -> anyhow::Result<()> {
    use turbid_eval::quality::{Binary, QualityOptions, SCENE_NAMES, run_quality};
    let current = std::env::current_exe().map_err(|e| anyhow::anyhow!("cannot find this executable: {e}"))?;
    let mut binaries = vec![Binary {
        label: "current".into(),
        path: current,
        estimator: args.estimator.clone(),
        backscatter_kernel: args.backscatter_kernel,
    }];
    if let Some(b) = &args.baseline_binary {
        if !b.is_file() {
            anyhow::bail!("--baseline-binary {}: no such file", b.display());
        }
        binaries.push(Binary {
            label: "baseline".into(),
            path: b.clone(),
            estimator: None,
            backscatter_kernel: None,
        });
    }
    let scenes = match &args.scenes {
        Some(s) => s.clone(),
        None => SCENE_NAMES.iter().map(|s| s.to_string()).collect(),
    };
    for s in &scenes {
        turbid_eval::quality::scene_toml(s)?;
    }
    if args.spp == 0 {
        anyhow::bail!("--spp must be at least 1");
    }
    let options = QualityOptions {
        binaries,
        scenes,
        spp: args.spp,
        resolution: args.resolution.unwrap_or([320, 240]),
        threads: args.threads,
        out: args.out.clone(),
    };
    let started = std::time::Instant::now();
    let report = run_quality(&options, |line| {
        log::info!("[{:>6.0} s] {line}", started.elapsed().as_secs_f64());
    })?;
    print!("{}", turbid_eval::quality::markdown(&report));
    println!(
        "wrote {} and {}",
        args.out.join("quality.json").display(),
        args.out.join("quality.md").display()
    );
    Ok(())
}

/// Runs an evaluation suite and prints the headline tables and where the report is.
fn run_suite(suite: &str, args: &BenchArgs) -> anyhow::Result<()> {
    let options = turbid_eval::runner::BenchOptions {
        suite: turbid_eval::runner::Suite::from_name(suite)?,
        algorithms: args.algorithms.clone(),
        datasets: args.dataset.clone(),
        out: args.out.clone(),
        threads: args.threads,
        progress: true,
        input_space: args.input_space,
        replicate: args.replicate,
    };
    let results = run_with_threads(args.threads, || turbid_eval::runner::run_bench(&options))??;
    print!("{}", turbid_eval::report::terminal_summary(&results));
    if !results.failures.is_empty() {
        log::warn!("{} failures (listed in the report)", results.failures.len());
    }
    println!(
        "suite {} in {:.1} s; results {}; report {}",
        results.suite,
        results.timings.total_s,
        args.out.join("results.json").display(),
        args.out.join("report.html").display()
    );
    Ok(())
}

/// Runs `f` in a thread pool of `threads` threads (the global pool when `None`).
pub fn run_with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    match threads {
        None => Ok(f()),
        Some(0) => anyhow::bail!("--threads must be at least 1"),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?.install(f)),
    }
}
