//! `turbid score --dataset DIR --predictions DIR [--layout turbid|paired] [--name NAME]
//! [--with-builtin] --out DIR`: scores any method's outputs (one PNG, JPEG or EXR per frame,
//! named after the frame) with the metrics, aggregation and report of `turbid bench`
//! (turbid-eval's [`turbid_eval::runner::predictions`]); `--with-builtin` runs the built-in
//! algorithms on the same frames and ranks them in the same report. Missing, extra, wrongly
//! sized and unreadable predictions are listed; the exit status is 0 only when every frame was
//! scored and the folder held nothing else.

use std::path::PathBuf;

use turbid_eval::runner::predictions::{Layout, ScoreOptions, run_score};

/// Arguments of `turbid score`.
#[derive(clap::Args)]
pub struct ScoreArgs {
    /// The dataset folder the predictions were made from.
    #[arg(long)]
    pub dataset: PathBuf,
    /// The folder of predictions: NAME.png, NAME.jpg, NAME.jpeg or NAME.exr per frame NAME
    /// (PNG/JPEG sRGB; EXR linear, on the scale of the dataset's PNG).
    #[arg(long)]
    pub predictions: PathBuf,
    /// The dataset's layout: `turbid` (manifest and EXR truth layers) or `paired` (input/,
    /// reference/, metadata.jsonl; full-reference and no-reference image metrics only).
    #[arg(long, default_value = "turbid")]
    pub layout: String,
    /// The name the predictions are scored under (default: the predictions folder's name).
    #[arg(long)]
    pub name: Option<String>,
    /// Also run and score the built-in algorithms on the same frames.
    #[arg(long)]
    pub with_builtin: bool,
    /// Output folder: results.json, report.md, report.html, images.
    #[arg(long)]
    pub out: PathBuf,
    /// Threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Scores the predictions, prints the headline table and the problems; fails when a frame was
/// not scored.
pub fn run(args: &ScoreArgs) -> anyhow::Result<()> {
    let options = ScoreOptions {
        dataset: args.dataset.clone(),
        layout: Layout::from_name(&args.layout)?,
        predictions: args.predictions.clone(),
        method: args.name.clone(),
        with_builtin: args.with_builtin,
        out: args.out.clone(),
        threads: args.threads,
    };
    let report = super::bench::run_with_threads(args.threads, || run_score(&options))??;
    print!("{}", turbid_eval::report::terminal_summary(&report.results));
    for p in &report.problems {
        log::warn!("prediction {p}");
    }
    println!(
        "{}: {} of {} frames scored; results {}; report {}",
        report.method,
        report.scored,
        report.frames,
        args.out.join("results.json").display(),
        args.out.join("report.html").display()
    );
    if !report.complete() {
        anyhow::bail!(
            "{} problems with the predictions in {} (listed above and in the report)",
            report.problems.len(),
            args.predictions.display()
        );
    }
    Ok(())
}
