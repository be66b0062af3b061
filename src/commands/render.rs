//! `turbid render SCENE --out DIR [--spp N] [--seed S] [--threads N] [--resolution WxH]
//! [--frames N --fps F]`: one frame, or with `--frames` a sequence along the camera's trajectory
//! with its flicker-free and registration truths ([`turbid_render::sequence`]).

use std::path::PathBuf;

use anyhow::Context;
use turbid_render::build::{Overrides, apply_overrides, build_scene, load_description};
use turbid_render::output::write_frame;
use turbid_render::render::{RenderOptions, render};
use turbid_render::sequence::{SequenceOptions, render_sequence};

/// Arguments of `turbid render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML; keys in scenes/README.md).
    pub scene: PathBuf,
    /// Output folder; created if missing. Receives NAME.exr, NAME.png and NAME.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Samples per pixel (overrides `render.spp`).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Random seed (overrides `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: one per core). The output does not depend on it.
    #[arg(long, value_parser = super::parse_threads)]
    pub threads: Option<usize>,
    /// Image size as WIDTHxHEIGHT (overrides `render.resolution`; the field of view is kept).
    #[arg(long, value_parser = parse_resolution)]
    pub resolution: Option<[u32; 2]>,
    /// Base name of the output files (default: the scene file's stem): a file name, not a path.
    #[arg(long, value_parser = parse_name)]
    pub name: Option<String>,
    /// Render a sequence of this many frames (with flicker-free truth and registration truth).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Frames per second of a sequence.
    #[arg(long, default_value_t = 24.0)]
    pub fps: f64,
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_resolution(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("width '{w}' is not a whole number"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("height '{h}' is not a whole number"))?;
    if w == 0 || h == 0 {
        return Err(format!("resolution {w}x{h} has no pixels"));
    }
    Ok([w, h])
}

/// Parses `--name`: a base name that stays inside `--out` (no separators, not `.` or `..`, no
/// leading dot, which would hide the files and collide with the temporaries).
pub fn parse_name(s: &str) -> Result<String, String> {
    if s.is_empty() || s.starts_with('.') || s.contains(['/', '\\', '\0']) || s.len() > 200 {
        return Err(format!(
            "'{s}' is not a file base name: no '/', '\\' or leading '.', at most 200 bytes"
        ));
    }
    Ok(s.to_string())
}

/// Fails unless `out` is a folder or does not exist yet (checked before rendering).
pub fn check_out_folder(out: &std::path::Path) -> anyhow::Result<()> {
    if out.exists() && !out.is_dir() {
        anyhow::bail!("--out {}: exists and is not a folder", out.display());
    }
    Ok(())
}

/// Renders the scene and writes the frame.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    check_out_folder(&args.out)?;
    let mut desc = load_description(&args.scene)?;
    apply_overrides(
        &mut desc,
        &Overrides {
            resolution: args.resolution,
            spp: args.spp,
            seed: args.seed,
        },
    );
    let scene = build_scene(&desc, &args.scene)?;
    let options = RenderOptions::from_section(&desc.render, args.threads, true);
    if let Some(frames) = args.frames {
        let sequence = SequenceOptions {
            frames,
            fps: args.fps,
            out: args.out.clone(),
            name: base_name(args),
        };
        let record = render_sequence(&desc, &args.scene, scene, &options, &sequence, |f, seconds| {
            println!(
                "frame {}/{frames} (t = {:.3} s) in {seconds:.2} s ({:.2} s for the frame itself)",
                f.index + 1,
                f.time_s,
                f.render_seconds
            );
        })
        .with_context(|| format!("rendering the sequence into {}", args.out.display()))?;
        println!(
            "wrote {} frames, sequence.json and {}_preview.gif into {}",
            record.frames,
            sequence.name,
            args.out.display()
        );
        return Ok(());
    }
    let name = base_name(args);
    refuse_overwriting_scene(args, &name)?;
    let frame = render(&scene, &options)?;
    let paths = write_frame(&args.out, &name, &frame, &scene, &desc, &args.scene, &options)
        .with_context(|| format!("writing the frame into {}", args.out.display()))?;
    let s = frame.stats;
    let noise = match (options.target_noise, s.noise) {
        (Some(t), Some(n)) => format!(
            " (noise target {:.1} %: rho(I) {:.1} %, rho(clean) {:.1} %)",
            100.0 * t,
            100.0 * n.image,
            100.0 * n.clean
        ),
        _ => String::new(),
    };
    println!(
        "rendered {}x{} at {} spp{noise} in {:.2} s ({:.3} Mpaths/s, {:.3} Mrays/s, {} threads)",
        scene.camera.width,
        scene.camera.height,
        s.spp,
        s.seconds,
        s.paths as f64 / s.seconds / 1e6,
        s.rays as f64 / s.seconds / 1e6,
        s.threads
    );
    println!(
        "wrote {}, {}, {}",
        paths.exr.display(),
        paths.png.display(),
        paths.json.display()
    );
    Ok(())
}

/// Fails if one of the output files would replace the scene file itself.
fn refuse_overwriting_scene(args: &RenderArgs, name: &str) -> anyhow::Result<()> {
    let scene = std::fs::canonicalize(&args.scene).with_context(|| format!("{}", args.scene.display()))?;
    for ext in ["exr", "png", "json", "jpg"] {
        let out = args.out.join(format!("{name}.{ext}"));
        if std::fs::canonicalize(&out).is_ok_and(|o| o == scene) {
            anyhow::bail!(
                "{}: the output {} would overwrite the scene file",
                args.scene.display(),
                out.display()
            );
        }
    }
    Ok(())
}

/// The output files' base name: `--name` or the scene file's stem.
fn base_name(args: &RenderArgs) -> String {
    match &args.name {
        Some(n) => n.clone(),
        None => args
            .scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "frame".into()),
    }
}
