//! `turbid demo [--out DIR]`: the main job on the embedded default. Renders the quick suite
//! (the dataset presets of `scenes/datasets/`, embedded in the binary: a seagrass meadow in three
//! waters under sun and sky, lamps and both at 256 × 192, a ColorChecker in four waters at three
//! ranges, a motion sequence, flat-port calibration views), runs every enhancement algorithm and
//! calibration method, scores them against the exact truth, writes the report and prints where
//! to open it. A few minutes on 2 cores; `turbid bench --suite full` renders at 640 × 480.

use std::path::PathBuf;

use turbid_eval::runner::{BenchOptions, Suite, run_bench};

/// Arguments of `turbid demo`.
#[derive(clap::Args)]
pub struct DemoArgs {
    /// Output folder (results.json, report.md, report.html, images, plots, datasets).
    #[arg(long, default_value = "demo")]
    pub out: PathBuf,
    /// Threads (default: one per core).
    #[arg(long, value_parser = super::parse_threads)]
    pub threads: Option<usize>,
    /// A tiny suite (seconds; for the tests). Also set by TURBID_DEMO_TINY=1.
    #[arg(long, hide = true)]
    pub tiny: bool,
}

/// Runs the demo.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let tiny = args.tiny || std::env::var("TURBID_DEMO_TINY").is_ok_and(|v| v == "1");
    let suite = if tiny { Suite::Tiny } else { Suite::Quick };
    log::info!(
        "turbid demo: rendering the {} suite into {} (reused on a second run), then enhancing, calibrating and scoring",
        suite.name(),
        args.out.display()
    );
    let options = BenchOptions {
        suite,
        algorithms: None,
        datasets: Vec::new(),
        out: args.out.clone(),
        threads: args.threads,
        progress: true,
        input_space: turbid_enhance::InputSpace::Linear,
        replicate: false,
    };
    let results = super::bench::run_with_threads(args.threads, || run_bench(&options))??;
    print!("{}", turbid_eval::report::terminal_summary(&results));
    let html = args.out.join("report.html");
    let abs = std::fs::canonicalize(&html).unwrap_or(html.clone());
    println!(
        "demo finished in {:.1} s ({} failures). Open the report: {}\n  (also {} and {})",
        results.timings.total_s,
        results.failures.len(),
        abs.display(),
        args.out.join("report.md").display(),
        args.out.join("results.json").display()
    );
    Ok(())
}
