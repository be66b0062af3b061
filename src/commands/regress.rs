//! `turbid regress --baseline reports/baseline.json --current reports/run/results.json
//! [--tolerance FILE] [--format text|json|junit|markdown] [--report FILE]`: the regression gate.
//! Compares every gated score of the current run with the baseline in its metric's direction
//! and writes what changed (worse, better, missing on either side) in the format asked for, to
//! stdout or `--report`. Exit status: 0 passed, 1 regressed (a score worse beyond its tolerance,
//! an unknown metric, or a score missing from the current run), 2 could not compare (a missing,
//! malformed or empty results file, a bad tolerance file).

use std::path::PathBuf;

use turbid_eval::regress::{ReportFormat, Status, Tolerances, compare, read_scores};

/// The tolerances used when no file is given (`reports/tolerance.toml`, embedded).
pub const DEFAULT_TOLERANCES: &str = include_str!("../../reports/tolerance.toml");

/// Arguments of `turbid regress`.
#[derive(clap::Args)]
pub struct RegressArgs {
    /// The baseline results (a results.json, e.g. the committed reports/baseline.json).
    #[arg(long)]
    pub baseline: PathBuf,
    /// The results of the run under test.
    #[arg(long)]
    pub current: PathBuf,
    /// Tolerance file (TOML; default: the embedded reports/tolerance.toml).
    #[arg(long)]
    pub tolerance: Option<PathBuf>,
    /// Also list the scores that moved within their tolerance.
    #[arg(long)]
    pub all: bool,
    /// Do not fail on scores missing from the current run (e.g. a run of a subset of algorithms).
    #[arg(long)]
    pub allow_missing: bool,
    /// How to write the verdict: text (a table), json, junit (XML, a test case a score) or
    /// markdown.
    #[arg(long, default_value = "text")]
    pub format: String,
    /// Write the verdict to this file instead of stdout (the summary line still goes to stderr).
    #[arg(long)]
    pub report: Option<PathBuf>,
}

/// What the gate decided.
pub enum Verdict {
    /// Every score within tolerance or better.
    Passed,
    /// A regression; the message says which.
    Regressed(String),
}

/// Runs the gate: `Err` when the runs could not be compared.
pub fn run(args: &RegressArgs) -> anyhow::Result<Verdict> {
    let format = ReportFormat::from_name(&args.format)?;
    let tol = match &args.tolerance {
        Some(p) => Tolerances::read(p)?,
        None => Tolerances::parse(DEFAULT_TOLERANCES, "reports/tolerance.toml (embedded)")?,
    };
    let baseline = read_scores(&args.baseline)?;
    let current = read_scores(&args.current)?;
    let cmp = compare(&baseline, &current, &tol);
    let text = cmp.render(format, args.all, args.allow_missing);
    match &args.report {
        Some(p) => std::fs::write(p, text).map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", p.display()))?,
        None => print!("{text}"),
    }
    if !cmp.passed(args.allow_missing) {
        return Ok(Verdict::Regressed(format!(
            "regression gate failed: {} worse beyond tolerance, {} missing, {} with an unknown metric ({} vs {})",
            cmp.count(Status::Worse),
            cmp.count(Status::Missing),
            cmp.count(Status::UnknownMetric),
            args.current.display(),
            args.baseline.display()
        )));
    }
    if format == ReportFormat::Text && args.report.is_none() {
        println!("regression gate passed");
    } else {
        eprintln!("regression gate passed");
    }
    Ok(Verdict::Passed)
}
