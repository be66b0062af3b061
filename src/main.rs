//! `turbid`: the command-line interface. Subcommands only, each thin over the crates.

mod commands;

use clap::{Parser, Subcommand};

/// Turbid: a physically based underwater image synthesizer and evaluation harness.
#[derive(Parser)]
#[command(name = "turbid", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// More diagnostics: `-v` debug, `-vv` trace (`RUST_LOG` overrides both flags).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Only warnings and errors.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
}

/// Installs the logger the library crates report through: progress and diagnostics on stderr,
/// a level prefix on warnings and errors only.
fn init_logger(cli: &Cli) {
    use std::io::Write;
    let level = match (cli.quiet, cli.verbose) {
        (true, _) => log::LevelFilter::Warn,
        (false, 0) => log::LevelFilter::Info,
        (false, 1) => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    env_logger::Builder::new()
        .filter_level(level)
        .parse_default_env()
        .format(|buf, record| match record.level() {
            log::Level::Info => writeln!(buf, "{}", record.args()),
            log::Level::Warn => writeln!(buf, "warning: {}", record.args()),
            log::Level::Error => writeln!(buf, "error: {}", record.args()),
            l => writeln!(
                buf,
                "[{} {}] {}",
                l.as_str().to_lowercase(),
                record.target(),
                record.args()
            ),
        })
        .init();
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a multi-layer EXR, a PNG and a JSON sidecar.
    Render(commands::render::RenderArgs),
    /// Benchmarks: `--suite quick|full` scores every algorithm; `--perf` measures the renderer.
    Bench(commands::bench::BenchArgs),
    /// Enhance an image or a sequence with one algorithm (`--list` shows them).
    Enhance(commands::enhance::EnhanceArgs),
    /// Water optics of a preset: a, b, c, albedo, per-channel attenuation, Kd; `--plot` writes an SVG.
    Water(commands::water::WaterArgs),
    /// Calibrate a camera from checkerboard images or 2D–3D correspondences.
    Calibrate(commands::calibrate::CalibrateArgs),
    /// Render a dataset from a spec: frames, ground truth and a manifest with checksums.
    Dataset(commands::dataset::DatasetArgs),
    /// Score any method's outputs on a dataset, beside the built-in algorithms with --with-builtin.
    Score(commands::score::ScoreArgs),
    /// The regression gate: compare a run's results with a baseline; non-zero exit on a regression.
    Regress(commands::regress::RegressArgs),
    /// The main job: render the default suite, enhance, calibrate, score and write the report.
    Demo(commands::demo::DemoArgs),
    /// Export a scene to another renderer's format (`turbid export mitsuba SCENE --out FILE.xml`).
    Export(commands::export::ExportArgs),
}

fn main() {
    // Output piped into a reader that stops early (`| head`) ends the process quietly, as for
    // any Unix tool, instead of a panic in println!; files are written atomically, so a killed
    // run leaves none half-written.
    sigpipe::reset();
    let cli = Cli::parse();
    init_logger(&cli);
    let result = match &cli.command {
        Command::Render(args) => commands::render::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Enhance(args) => commands::enhance::run(args),
        Command::Water(args) => commands::water::run(args),
        Command::Calibrate(args) => commands::calibrate::run(args),
        Command::Dataset(args) => commands::dataset::run(args),
        Command::Score(args) => commands::score::run(args),
        Command::Regress(args) => regress(args),
        Command::Demo(args) => commands::demo::run(args),
        Command::Export(args) => commands::export::run(args),
    };
    if let Err(err) = result {
        eprintln!("error: {}", error_message(&err));
        std::process::exit(1);
    }
}

/// The gate's exit status: 0 passed, 1 regressed, 2 could not compare.
fn regress(args: &commands::regress::RegressArgs) -> anyhow::Result<()> {
    match commands::regress::run(args) {
        Ok(commands::regress::Verdict::Passed) => Ok(()),
        Ok(commands::regress::Verdict::Regressed(msg)) => {
            eprintln!("error: {msg}");
            std::process::exit(1);
        }
        Err(err) => {
            eprintln!("error: could not compare: {}", error_message(&err));
            std::process::exit(2);
        }
    }
}

/// The error and its causes joined by ": " (as anyhow's `{:#}`), leaving out a cause whose text
/// the message already ends with: the library errors name the file and include the operating
/// system's error, which is also their `source`, and would otherwise print it twice.
fn error_message(err: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if msg.ends_with(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}
