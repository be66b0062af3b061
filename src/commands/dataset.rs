//! `turbid dataset SPEC --out DIR [--shard K/N] [--resume] [--threads N]`: renders a dataset
//! (scenes/datasets/README.md) into DIR with a manifest of finished frames and their checksums;
//! inside a Slurm array task or a Kubernetes Indexed Job pod the shard comes from the environment.
//! `turbid dataset plan SPEC --shards N`: the shard list and a core-hour estimate.
//! `turbid dataset merge DIR... [--out DIR]`: the shards' manifests merged into `manifest.json`.
//! `turbid dataset SPEC --out DIR --layout paired` and `turbid dataset export DIR --layout paired
//! [--out DIR]`: also the paired folders (`input/`, `reference/`, split files, `metadata.jsonl`;
//! turbid-eval's [`turbid_eval::runner::paired`]).

use std::path::PathBuf;

use turbid_render::dataset::{
    CalibrationSettings, DatasetPlan, GenerateOptions, Shard, estimate_cost, generate, merge, shard_from_environment,
};

/// Arguments of `turbid dataset`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct DatasetArgs {
    /// `plan` or `merge`; without one, renders SPEC into --out.
    #[command(subcommand)]
    pub command: Option<DatasetCommand>,
    /// The dataset spec (TOML; keys in scenes/datasets/README.md).
    #[arg(required = true)]
    pub spec: Option<PathBuf>,
    /// Output folder; created if missing.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Render only shard K of N (frames with index mod N = K-1); its manifest is manifest-K-of-N.json.
    /// Without it the shard comes from SLURM_ARRAY_TASK_ID (with SLURM_ARRAY_TASK_COUNT and
    /// SLURM_ARRAY_TASK_MIN, so 0- and 1-based arrays both work) or from JOB_COMPLETION_INDEX
    /// (0-based, with --shard-count); with none of them, every frame is rendered.
    #[arg(long, value_parser = Shard::parse, conflicts_with_all = ["shard_count", "shard_base"])]
    pub shard: Option<Shard>,
    /// The number of shards N when the shard comes from the environment: required with
    /// JOB_COMPLETION_INDEX (Kubernetes), checked against SLURM_ARRAY_TASK_COUNT (Slurm).
    #[arg(long)]
    pub shard_count: Option<u32>,
    /// The Slurm array task id of shard 1 (0 or 1): shard = SLURM_ARRAY_TASK_ID - BASE + 1, of
    /// --shard-count. Needed when a task is submitted again alone (sbatch --array=3), where the
    /// array's own MIN and COUNT no longer describe the run.
    #[arg(long)]
    pub shard_base: Option<u32>,
    /// Continue a killed or partial run: skip frames the manifest lists with matching checksums.
    #[arg(long)]
    pub resume: bool,
    /// Worker threads (default: one per core). The output does not depend on it.
    #[arg(long, value_parser = super::parse_threads)]
    pub threads: Option<usize>,
    /// `paired`: also write input/, reference/ (8-bit sRGB PNGs of I and J), train.txt, val.txt,
    /// test.txt and metadata.jsonl into --out once every frame is rendered (not with a shard:
    /// run `turbid dataset export` on the merged folder).
    #[arg(long, default_value = "turbid", value_parser = ["turbid", "paired"])]
    pub layout: String,
}

/// The subcommands of `turbid dataset`.
#[derive(clap::Subcommand)]
pub enum DatasetCommand {
    /// Print the shards of a run (frames each) and an estimate of its core-hours.
    ///
    /// The estimate comes from a short calibration render: one frame (or --calibration-frames,
    /// evenly spaced) built, rendered on one thread at the resolution divided by
    /// --calibration-divisor (at least 8x8 px) and --calibration-spp samples per pixel, and
    /// written. The render time is scaled by the ratio of camera paths (W*H*spp)/(w*h*s), the
    /// writing by the ratio of pixels, the scene build is taken as measured; the sum is the core
    /// time of one full frame, times the frame count for the run. A task with C threads takes about
    /// core-hours / C.
    Plan(PlanArgs),
    /// Merge the shard manifests (manifest-K-of-N.json) of DIR... into one manifest.json.
    ///
    /// Every listed file's size and SHA-256 is verified; missing frames (a failed or unfinished
    /// task), duplicated frames and damaged files are all reported with the command that
    /// re-renders their shard, with a non-zero exit and nothing written. Files of folders other
    /// than --out are copied into it. The manifest is written to a temporary name and renamed.
    Merge(MergeArgs),
    /// Write another layout of a rendered dataset: `--layout colmap` the true cameras and poses
    /// as a COLMAP sparse model in colmap/; `--layout paired` writes input/, reference/
    /// (8-bit sRGB PNGs of I and of J, the clean image), train.txt, val.txt, test.txt (a
    /// deterministic split by the SHA-256 of the frame names) and metadata.jsonl (Hugging Face
    /// ImageFolder's `file_name`, with `reference_file_name`, the split and the sampled settings).
    Export(ExportArgs),
}

/// Arguments of `turbid dataset export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// The dataset folder (with its manifest.json).
    pub dir: PathBuf,
    /// The layout to write: `paired` (image pairs and splits) or `colmap` (colmap/cameras.txt,
    /// images.txt with every frame's true pose, an empty points3D.txt).
    #[arg(long, value_parser = ["paired", "colmap"])]
    pub layout: String,
    /// Where to write it (default: the dataset folder itself).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `turbid dataset plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// The dataset spec.
    pub spec: PathBuf,
    /// Number of shards (array tasks).
    #[arg(long)]
    pub shards: u32,
    /// Divide the resolution by this for the calibration render.
    #[arg(long, default_value_t = CalibrationSettings::default().divisor)]
    pub calibration_divisor: u32,
    /// Samples per pixel of the calibration render (at most the spec's).
    #[arg(long, default_value_t = CalibrationSettings::default().spp)]
    pub calibration_spp: u32,
    /// Frames to calibrate on, evenly spaced over the dataset.
    #[arg(long, default_value_t = CalibrationSettings::default().frames)]
    pub calibration_frames: u32,
    /// Print the plan as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `turbid dataset merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Folders holding shard manifests (one shared folder, or one per shard).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Folder of the merged dataset (default: the folder, when only one is given).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `turbid dataset` or its subcommand.
pub fn run(args: &DatasetArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(DatasetCommand::Plan(p)) => plan(p),
        Some(DatasetCommand::Merge(m)) => merge_run(m),
        Some(DatasetCommand::Export(e)) => export(e),
        None => render(args),
    }
}

/// Validates the spec, then renders the frames.
fn render(args: &DatasetArgs) -> anyhow::Result<()> {
    let (Some(spec), Some(out)) = (&args.spec, &args.out) else {
        anyhow::bail!("turbid dataset needs SPEC and --out DIR (or a subcommand: plan, merge)");
    };
    let shard = match args.shard {
        Some(s) => Some(s),
        None => shard_from_environment(|k| std::env::var(k).ok(), args.shard_count, args.shard_base)?.map(|a| {
            log::info!("shard {}/{} (from {})", a.shard.index, a.shard.count, a.source);
            a.shard
        }),
    };
    let paired = args.layout == "paired";
    if paired && shard.is_some() {
        anyhow::bail!(
            "--layout paired needs every frame: render the shards, merge them, then run `turbid dataset export DIR --layout paired`"
        );
    }
    let plan = DatasetPlan::load(spec)?;
    let report = generate(
        &plan,
        &GenerateOptions {
            out: out.clone(),
            shard,
            resume: args.resume,
            threads: args.threads,
            progress: true,
        },
    )?;
    let per_frame = if report.rendered > 0 {
        report.seconds / report.rendered as f64
    } else {
        0.0
    };
    println!(
        "rendered {} frames ({} already finished, {} repaired) in {:.2} s ({:.3} s per frame); manifest {}",
        report.rendered,
        report.skipped,
        report.repaired,
        report.seconds,
        per_frame,
        report.manifest.display()
    );
    if paired {
        print_paired(&turbid_eval::runner::paired::export(out, out)?);
    }
    if shard.is_none() {
        print_colmap(turbid_eval::runner::colmap::export_if_trajectory(out)?.as_ref());
    }
    Ok(())
}

fn print_colmap(s: Option<&turbid_eval::runner::colmap::ColmapSummary>) {
    if let Some(s) = s {
        println!(
            "COLMAP model in {}: {} images, {} cameras",
            s.dir.display(),
            s.images,
            s.cameras
        );
    }
}

fn print_paired(s: &turbid_eval::runner::paired::PairedSummary) {
    println!(
        "paired layout in {}: {} train, {} val, {} test; metadata.jsonl",
        s.dir.display(),
        s.counts[0],
        s.counts[1],
        s.counts[2]
    );
}

fn export(args: &ExportArgs) -> anyhow::Result<()> {
    let out = args.out.as_ref().unwrap_or(&args.dir);
    if args.layout == "colmap" {
        print_colmap(Some(&turbid_eval::runner::colmap::export(&args.dir, out)?));
    } else {
        print_paired(&turbid_eval::runner::paired::export(&args.dir, out)?);
    }
    Ok(())
}

fn plan(args: &PlanArgs) -> anyhow::Result<()> {
    if args.shards == 0 {
        anyhow::bail!("--shards must be at least 1");
    }
    if args.calibration_divisor == 0 || args.calibration_spp == 0 || args.calibration_frames == 0 {
        anyhow::bail!("--calibration-divisor, --calibration-spp and --calibration-frames must be at least 1");
    }
    let plan = DatasetPlan::load(&args.spec)?;
    let settings = CalibrationSettings {
        divisor: args.calibration_divisor,
        spp: args.calibration_spp,
        frames: args.calibration_frames,
    };
    let e = estimate_cost(&plan, args.shards, &settings)?;
    if args.json {
        let v = serde_json::json!({
            "spec": args.spec.display().to_string(),
            "frames": plan.count(),
            "shards": e.shards.iter().map(|(s, h)| serde_json::json!({
                "shard": format!("{}/{}", s.shard.index, s.shard.count),
                "index": s.shard.index,
                "count": s.shard.count,
                "frames": s.frames,
                "first": s.first_last.map(|f| f.0),
                "last": s.first_last.map(|f| f.1),
                "manifest": format!("manifest-{}-of-{}.json", s.shard.index, s.shard.count),
                "core_hours": h,
            })).collect::<Vec<_>>(),
            "calibration": e.samples.iter().map(|c| serde_json::json!({
                "frame": c.index,
                "resolution": c.resolution,
                "spp": c.spp,
                "full_resolution": c.full_resolution,
                "full_spp": c.full_spp,
                "threads": 1,
                "clock": if c.cpu_time { "cpu" } else { "wall" },
                "build_seconds": c.build_seconds,
                "render_seconds": c.render_seconds,
                "write_seconds": c.write_seconds,
                "path_ratio": c.path_ratio(),
                "pixel_ratio": c.pixel_ratio(),
                "frame_core_seconds": c.frame_core_seconds(),
            })).collect::<Vec<_>>(),
            "frame_core_seconds": e.frame_core_seconds,
            "total_core_hours": e.total_core_hours,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!(
        "{}: {} frames in {} shards (shard K holds the frames with index mod {} = K-1)",
        args.spec.display(),
        plan.count(),
        args.shards,
        args.shards
    );
    println!(
        "{:>9} {:>8} {:>8} {:>8} {:>12}  manifest",
        "shard", "frames", "first", "last", "core-hours"
    );
    for (s, h) in &e.shards {
        let (first, last) = s.first_last.map_or(("-".to_string(), "-".to_string()), |(a, b)| {
            (a.to_string(), b.to_string())
        });
        println!(
            "{:>9} {:>8} {:>8} {:>8} {:>12.4}  manifest-{}-of-{}.json",
            format!("{}/{}", s.shard.index, s.shard.count),
            s.frames,
            first,
            last,
            h,
            s.shard.index,
            s.shard.count
        );
    }
    for c in &e.samples {
        println!(
            "calibration: frame {} at {}x{} px, {} spp on 1 thread, {} time: build {:.3} s, render {:.3} s, write {:.3} s; \
             full frame {}x{} px, {} spp: render x{:.1} (paths), write x{:.1} (pixels) = {:.2} core-s",
            c.index,
            c.resolution[0],
            c.resolution[1],
            c.spp,
            if c.cpu_time { "CPU" } else { "wall-clock" },
            c.build_seconds,
            c.render_seconds,
            c.write_seconds,
            c.full_resolution[0],
            c.full_resolution[1],
            c.full_spp,
            c.path_ratio(),
            c.pixel_ratio(),
            c.frame_core_seconds()
        );
    }
    let max_shard = e.shards.iter().map(|(_, h)| *h).fold(0.0, f64::max);
    println!(
        "estimate: {:.2} core-s per frame, {:.4} core-hours in all, {:.4} core-hours for the largest shard \
         (about that / C hours of wall time for a task with C threads)",
        e.frame_core_seconds, e.total_core_hours, max_shard
    );
    Ok(())
}

fn merge_run(args: &MergeArgs) -> anyhow::Result<()> {
    let r = merge(&args.dirs, args.out.as_deref())?;
    println!(
        "merged {} manifests ({} shards): {} frames, {} files ({:.1} MB) verified, {} copied; manifest {}",
        r.manifests,
        r.shards,
        r.frames,
        r.files,
        r.bytes as f64 / 1e6,
        r.copied,
        r.manifest.display()
    );
    let dir = r.manifest.parent().unwrap_or(std::path::Path::new("."));
    print_colmap(turbid_eval::runner::colmap::export_if_trajectory(dir)?.as_ref());
    Ok(())
}
