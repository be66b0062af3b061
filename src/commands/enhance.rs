//! `turbid enhance ALGORITHM IN... --out OUT [--param k=v ...]`, and `turbid enhance --list`.
//!
//! Inputs: PNG and JPEG are decoded from sRGB to linear; EXR is read as stored (linear) and must
//! have `R`, `G`, `B` channels. The output kind follows the extension of `--out`: `.exr` gets
//! the linear image plus the algorithm's estimates as extra layers (`transmission.T` or
//! `transmission.R/G/B`, `backscatter.*`, `illuminant.*`, `attenuation.*`, `dark.D`,
//! `field.F`), `.png` gets the image, sRGB-encoded. Scalar estimates (veiling light,
//! illuminant) are printed as JSON on stdout.
//!
//! Sea-thru takes its range map from `--range FILE` (an EXR with a `Z` channel, or with a single
//! channel) or else from the input EXR's own `Z` channel.
//!
//! The sequence algorithm (sun-flicker) takes several input files, or one folder (its `.png`,
//! `.jpg`, `.jpeg` and `.exr` files in name order), and writes each frame into the folder
//! `--out` under its input file name. `--homographies FILE` is JSON: either
//! `{"homographies": [[h00, h01, h02, h10, h11, h12, h20, h21, h22], ...]}` or the bare list,
//! one row-major 3×3 per frame, mapping that frame's pixel coordinates (x right, y down, pixel
//! centres at i + 0.5) to a common reference plane. Without it, translations are estimated.
//!
//! `--input-space encoded|linear` says which values the algorithm works on. The default is
//! `encoded` for PNG and JPEG inputs, the 8-bit values as stored, because the published
//! implementations of DCP, UDCP, CLAHE and grey world work on those and chose their default
//! parameters on them; and `linear` for EXR inputs, which hold radiance and no encoding. In
//! `encoded`, a linear EXR is sRGB-encoded (clipped to [0, 1]) first; either way the output is
//! converted back, so a PNG output holds the same 8-bit values the algorithm produced. The
//! estimates (transmission, backscatter, veiling light) are in the working values.
//!
//! Inputs must be finite: a NaN or an infinity in R, G or B (or a NaN in a range map) is refused
//! with the file, channel and pixel, not repaired, since every algorithm spreads it over the
//! image. No output may replace an input, and no two outputs may share a path (two inputs of
//! one file name from different folders): both are refused before anything is computed.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use turbid_core::Image;
use turbid_enhance::{Algorithm, Input, InputSpace, Output, Params};

/// Arguments of `turbid enhance`.
#[derive(clap::Args)]
pub struct EnhanceArgs {
    /// The algorithm (see --list).
    pub algorithm: Option<String>,
    /// Input image(s): PNG, JPEG or EXR; for a sequence, several files or one folder.
    pub inputs: Vec<PathBuf>,
    /// Output file (.png or .exr), or output folder for a sequence algorithm.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A parameter, name=value (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Range map for Sea-thru: an EXR with a Z channel (or a single channel), in metres.
    #[arg(long)]
    pub range: Option<PathBuf>,
    /// Homographies of a sequence: JSON, `[[h00,h01,h02,h10,h11,h12,h20,h21,h22], ...]` or
    /// `{"homographies": [...]}`, one row-major 3x3 per frame mapping that frame's pixel
    /// coordinates (pixel centres at i+0.5) to a common reference plane. Default: translations
    /// estimated by coarse-to-fine block matching.
    #[arg(long)]
    pub homographies: Option<PathBuf>,
    /// The values the algorithm works on: `encoded` (sRGB values / 255, as published
    /// implementations take them) or `linear` (radiance). Default: `encoded` for PNG and JPEG
    /// inputs, `linear` for EXR.
    #[arg(long, value_name = "encoded|linear")]
    pub input_space: Option<InputSpace>,
    /// Lists the algorithms with their parameters and defaults.
    #[arg(long)]
    pub list: bool,
}

/// The `--list` text.
pub fn list_text() -> String {
    let mut s = String::new();
    for a in Algorithm::ALL {
        s.push_str(&format!("{}\n    {}\n", a.name(), a.summary()));
        if a.params().is_empty() {
            s.push_str("    (no parameters)\n");
        }
        // `name=default` padded to the algorithm's longest, so the explanations line up.
        let settings: Vec<String> = a.params().iter().map(|p| format!("{}={}", p.name, p.default)).collect();
        let width = settings.iter().map(String::len).max().unwrap_or(0);
        for (p, setting) in a.params().iter().zip(&settings) {
            s.push_str(&format!("    --param {setting:<width$}  {}\n", p.doc));
        }
    }
    s
}

fn is_exr(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

fn image_ext(p: &Path) -> Option<String> {
    p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase())
}

/// Reads an input image and checks it has R, G, B.
fn read_rgb(path: &Path) -> anyhow::Result<Image> {
    let img = Image::read(path).context("cannot read input")?;
    for c in ["R", "G", "B"] {
        if img.plane(c).is_none() {
            bail!(
                "{}: expected an RGB image (channels R, G, B), found {} channel(s): {}",
                path.display(),
                img.channel_count(),
                img.channel_names().join(", ")
            );
        }
    }
    Ok(img)
}

/// The first pixel of R, G or B that is NaN or infinite: (channel, x, y, value).
fn first_non_finite(img: &Image) -> Option<(&'static str, usize, usize, f32)> {
    ["R", "G", "B"].into_iter().find_map(|c| {
        let plane = img.plane(c)?;
        let i = plane.iter().position(|v| !v.is_finite())?;
        Some((c, i % img.width().max(1), i / img.width().max(1), plane[i]))
    })
}

/// Refuses outputs that would replace an input or one another. `outputs` pairs each output
/// path with the input it comes from.
fn check_outputs(outputs: &[(PathBuf, PathBuf)], inputs: &[&Path]) -> anyhow::Result<()> {
    let canonical_inputs: Vec<(PathBuf, &Path)> = inputs
        .iter()
        .filter_map(|p| std::fs::canonicalize(p).ok().map(|c| (c, *p)))
        .collect();
    let mut seen: std::collections::HashMap<&Path, &Path> = std::collections::HashMap::new();
    for (dst, src) in outputs {
        if let Some(other) = seen.insert(dst.as_path(), src.as_path()) {
            bail!(
                "{} and {} would both be written to {}: give inputs with distinct file names",
                other.display(),
                src.display(),
                dst.display()
            );
        }
        if let Ok(c) = std::fs::canonicalize(dst)
            && let Some((_, input)) = canonical_inputs.iter().find(|(ci, _)| *ci == c)
        {
            bail!(
                "--out: {} would overwrite the input {}: choose another --out",
                dst.display(),
                input.display()
            );
        }
    }
    Ok(())
}

/// The input files: the arguments, or the image files of a single folder argument.
fn expand_inputs(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    if inputs.len() == 1 && inputs[0].is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&inputs[0])
            .with_context(|| format!("cannot list {}", inputs[0].display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && matches!(image_ext(p).as_deref(), Some("png" | "jpg" | "jpeg" | "exr")))
            .collect();
        files.sort();
        if files.is_empty() {
            bail!(
                "{}: no .png, .jpg, .jpeg or .exr files in the folder",
                inputs[0].display()
            );
        }
        return Ok(files);
    }
    Ok(inputs.to_vec())
}

fn read_range(path: &Path, w: usize, h: usize) -> anyhow::Result<Vec<f32>> {
    if !is_exr(path) {
        bail!("{}: the range map must be an EXR (metres, linear)", path.display());
    }
    let img = Image::read_exr(path).context("cannot read range map")?;
    let plane = match img.plane("Z") {
        Some(p) => p.to_vec(),
        None if img.channel_count() == 1 => img.plane_at(0).to_vec(),
        None => bail!(
            "{}: expected a Z channel (or a single channel), found: {}",
            path.display(),
            img.channel_names().join(", ")
        ),
    };
    if let Some(i) = plane.iter().position(|v| v.is_nan()) {
        bail!(
            "{}: the range at pixel ({}, {}) is NaN (+inf, no surface, is allowed)",
            path.display(),
            i % img.width().max(1),
            i / img.width().max(1)
        );
    }
    if img.width() != w || img.height() != h {
        bail!(
            "{}: the range map is {}x{}, the image {w}x{h}",
            path.display(),
            img.width(),
            img.height()
        );
    }
    Ok(plane)
}

fn read_homographies(path: &Path) -> anyhow::Result<Vec<[f64; 9]>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let list = v.get("homographies").unwrap_or(&v);
    let arr = list
        .as_array()
        .with_context(|| format!("{}: expected a list of homographies", path.display()))?;
    arr.iter()
        .enumerate()
        .map(|(k, h)| {
            let nums: Vec<f64> = h
                .as_array()
                .map(|a| {
                    a.iter()
                        .flat_map(|x| x.as_array().cloned().unwrap_or_else(|| vec![x.clone()]))
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default()
                .iter()
                .filter_map(|x| x.as_f64())
                .collect();
            if nums.len() != 9 {
                bail!(
                    "{}: homography {k} has {} numbers, expected 9 (row-major 3x3)",
                    path.display(),
                    nums.len()
                );
            }
            let mut m = [0.0; 9];
            m.copy_from_slice(&nums);
            Ok(m)
        })
        .collect()
}

/// Adds the estimates of `out` as layers of `img` (for EXR output); `frame` picks the field.
fn with_estimates(mut img: Image, out: &Output, frame: usize) -> anyhow::Result<Image> {
    let mut add = |prefix: &str, layer: &Option<Image>| -> anyhow::Result<()> {
        if let Some(l) = layer {
            for (i, n) in l.channel_names().iter().enumerate() {
                img.push_plane(&format!("{prefix}.{n}"), l.plane_at(i).to_vec())?;
            }
        }
        Ok(())
    };
    add("transmission", &out.transmission)?;
    add("backscatter", &out.backscatter)?;
    add("illuminant", &out.illuminant_map)?;
    add("attenuation", &out.attenuation)?;
    add("dark", &out.dark_channel)?;
    if let Some(f) = out.illumination_fields.as_ref().and_then(|v| v.get(frame)) {
        add("field", &Some(f.clone()))?;
    }
    Ok(img)
}

fn write_image(path: &Path, img: &Image, out: &Output, frame: usize) -> anyhow::Result<()> {
    match image_ext(path).as_deref() {
        Some("exr") => with_estimates(img.clone(), out, frame)?
            .write_exr(path)
            .context("cannot write the output"),
        Some("png") => img.write_png(path).context("cannot write the output"),
        _ => bail!("{}: the output must be .png or .exr", path.display()),
    }
}

/// Runs `turbid enhance`.
pub fn run(args: &EnhanceArgs) -> anyhow::Result<()> {
    if args.list {
        print!("{}", list_text());
        return Ok(());
    }
    let Some(name) = args.algorithm.as_deref() else {
        bail!("give an algorithm (turbid enhance --list shows them)");
    };
    let algo = Algorithm::from_name(name).with_context(|| {
        format!(
            "unknown algorithm '{name}' (known: {})",
            Algorithm::ALL.map(|a| a.name()).join(", ")
        )
    })?;
    let params = Params::parse_pairs(&args.params)?;
    algo.check_params(&params)?;
    let out_path = args.out.as_ref().context("--out is required")?;
    if args.inputs.is_empty() {
        bail!("{}: give an input image", algo.name());
    }
    let files = if algo.is_sequence() {
        expand_inputs(&args.inputs)?
    } else {
        args.inputs.clone()
    };
    if !algo.is_sequence() && files.len() != 1 {
        bail!("{} takes one input image, got {}", algo.name(), files.len());
    }
    if algo.is_sequence() && files.len() < 2 {
        bail!("{} needs a sequence: several images, or a folder of them", algo.name());
    }
    // Where each frame goes, checked before anything is read or computed.
    let outputs: Vec<(PathBuf, PathBuf)> = if algo.is_sequence() {
        if out_path.exists() && !out_path.is_dir() {
            bail!(
                "--out {}: exists and is not a folder (a sequence writes a folder)",
                out_path.display()
            );
        }
        files
            .iter()
            .map(|src| {
                let name = src
                    .file_name()
                    .with_context(|| format!("{}: input without a file name", src.display()))?;
                let mut dst = out_path.join(name);
                if !matches!(image_ext(&dst).as_deref(), Some("exr" | "png")) {
                    dst.set_extension("png");
                }
                Ok((dst, src.clone()))
            })
            .collect::<anyhow::Result<_>>()?
    } else {
        if !matches!(image_ext(out_path).as_deref(), Some("exr" | "png")) {
            bail!("{}: the output must be .png or .exr", out_path.display());
        }
        vec![(out_path.clone(), files[0].clone())]
    };
    let mut all_inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    all_inputs.extend(args.range.as_deref());
    all_inputs.extend(args.homographies.as_deref());
    check_outputs(&outputs, &all_inputs)?;
    let frames: Vec<Image> = files.iter().map(|p| read_rgb(p)).collect::<anyhow::Result<_>>()?;
    for (f, p) in frames.iter().zip(&files) {
        if let Some((c, x, y, v)) = first_non_finite(f) {
            bail!(
                "{}: channel {c} at pixel ({x}, {y}) is {v}: inputs must be finite (NaN and infinities are refused, \
                 not repaired)",
                p.display()
            );
        }
    }
    let (w, h) = (frames[0].width(), frames[0].height());
    for (f, p) in frames.iter().zip(&files).skip(1) {
        if f.width() != w || f.height() != h {
            bail!(
                "{} is {}x{} but {} is {w}x{h}: the frames of a sequence must have one size",
                p.display(),
                f.width(),
                f.height(),
                files[0].display()
            );
        }
    }
    let range = match (&args.range, algo.needs_range()) {
        (Some(p), _) => Some(read_range(p, w, h)?),
        (None, true) => Some(frames[0].plane("Z").map(|z| z.to_vec()).with_context(|| {
            format!(
                "sea-thru needs a range map: --range FILE, or a Z channel in {}",
                files[0].display()
            )
        })?),
        (None, false) => None,
    };
    let homs = args.homographies.as_ref().map(|p| read_homographies(p)).transpose()?;
    let space = args.input_space.unwrap_or(if is_exr(&files[0]) {
        InputSpace::Linear
    } else {
        InputSpace::Encoded
    });
    let rgb_frames: Vec<Image> = frames
        .iter()
        .map(|f| f.rgb_layer("").map(|rgb| space.to_working(&rgb)))
        .collect::<Result<_, _>>()?;
    let input = Input {
        frames: &rgb_frames,
        range: range.as_deref(),
        homographies: homs.as_deref(),
    };
    let mut out = algo.run(&input, &params)?;
    for img in &mut out.images {
        *img = space.to_linear(img);
    }
    if algo.is_sequence() {
        std::fs::create_dir_all(out_path).with_context(|| format!("cannot create {}", out_path.display()))?;
        for (k, (img, (dst, _))) in out.images.iter().zip(&outputs).enumerate() {
            write_image(dst, img, &out, k)?;
        }
    } else {
        write_image(out_path, out.image(), &out, 0)?;
    }
    let mut summary = serde_json::Map::new();
    summary.insert("algorithm".into(), algo.name().into());
    summary.insert("input_space".into(), space.name().into());
    if let Some(a) = out.veiling_light {
        summary.insert("veiling_light".into(), serde_json::json!(a));
    }
    if let Some(e) = out.illuminant {
        summary.insert("illuminant".into(), serde_json::json!(e));
    }
    println!("{}", serde_json::Value::Object(summary));
    Ok(())
}
