//! Time to quality: how long a renderer takes to bring a frame to a relative noise ε, measured on
//! a fixed set of scenes, for the current build and optionally a baseline binary in the same run.
//!
//! Noise is what two renders with independent seeds disagree on. On the luminance Y of a layer
//! (I, direct, backscatter, clean; Y = 0.2126 R + 0.7152 G + 0.0722 B of linear sRGB),
//!
//! ```text
//! ρ = sqrt(mean_p((Y_a − Y_b)² / 2)) / mean_p((Y_a + Y_b) / 2)
//! ```
//!
//! is the relative standard deviation of one render's pixels (the difference of two independent
//! estimates has twice the variance of one). The firefly fraction is the share of pixels whose
//! |Y_a − Y_b| exceeds 5× the image's median |Y_a − Y_b|.
//!
//! Monte Carlo variance falls as 1/N, so the time to reach ρ = ε is T(ε) = t(N) (ρ(N)/ε)², with
//! t(N) the pixel loop's seconds (the sidecar's `stats.seconds`, which includes any per-frame
//! precomputation the integrator does). Each scene is rendered at N and 4N spp and T is
//! extrapolated from both: where they differ by more than 20 % the 1/N law does not hold (or
//! the noise of ρ itself is large) and the report says so.
//!
//! The binaries run as subprocesses (`turbid render SCENE --spp N --seed S --resolution WxH`),
//! one scene at a time for every binary, so both see the same machine load.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};
use turbid_core::Image;

use crate::error::{EvalError, RunError};

/// The layers whose noise is measured: name and EXR channel prefix.
pub const LAYERS: [(&str, &str); 4] = [
    ("I", ""),
    ("direct", "direct."),
    ("backscatter", "backscatter."),
    ("clean", "clean."),
];

/// The relative noise targets T is reported for.
pub const EPSILON: f64 = 0.02;

/// The largest relative disagreement of the two extrapolations that still counts as holding.
pub const EXTRAPOLATION_TOLERANCE: f64 = 0.2;

/// The benchmark's scenes: the default scene, its harbour and Jerlov IB variants, the
/// ColorChecker at 2.5 m in coastal water and the sun under waves.
pub const SCENE_NAMES: [&str; 5] = [
    "spot-seafloor",
    "spot-seafloor-harbour",
    "spot-seafloor-jerlov-IB",
    "color-checker-2.5m-coastal",
    "sun-waves",
];

const SPOT_SEAFLOOR: &str = include_str!("../../scenes/spot-seafloor.toml");

/// The `[render]` keys the benchmark removes from its scenes (`scene_toml`).
const PLAIN_RENDER_REMOVES: [&str; 6] = [
    "estimator",
    "photons",
    "photon_radius",
    "photon_backscatter",
    "backscatter_kernel",
    "target_noise",
];
const COLOR_CHECKER: &str = include_str!("../../scenes/color-checker.toml");
const SUN_WAVES: &str = include_str!("../../scenes/sun-waves.toml");

/// The two-seed noise of one layer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerNoise {
    /// ρ of the module doc.
    pub rho: f64,
    /// The share of pixels whose two-seed difference exceeds 5× the median difference.
    pub firefly_fraction: f64,
}

/// The luminance of the `prefix` RGB layer of `image`.
fn luminance(image: &Image, prefix: &str) -> Result<Vec<f64>, EvalError> {
    let plane = |c: &str| {
        let name = format!("{prefix}{c}");
        image.plane(&name).ok_or(EvalError::MissingChannel(name))
    };
    let (r, g, b) = (plane("R")?, plane("G")?, plane("B")?);
    Ok(r.iter()
        .zip(g)
        .zip(b)
        .map(|((&r, &g), &b)| 0.2126 * r as f64 + 0.7152 * g as f64 + 0.0722 * b as f64)
        .collect())
}

/// ρ and the firefly fraction of layer `prefix` of two renders of one scene with different seeds.
pub fn layer_noise(a: &Image, b: &Image, prefix: &str) -> Result<LayerNoise, EvalError> {
    if (a.width(), a.height()) != (b.width(), b.height()) {
        return Err(EvalError::SizeMismatch(format!(
            "{}x{} vs {}x{}",
            a.width(),
            a.height(),
            b.width(),
            b.height()
        )));
    }
    let (ya, yb) = (luminance(a, prefix)?, luminance(b, prefix)?);
    if ya.is_empty() {
        return Err(EvalError::Empty("image with no pixels".into()));
    }
    if let Some(v) = ya.iter().chain(&yb).find(|v| !v.is_finite()) {
        return Err(EvalError::NonFinite(format!("layer '{prefix}' holds {v}")));
    }
    let n = ya.len() as f64;
    let mean = ya.iter().zip(&yb).map(|(a, b)| 0.5 * (a + b)).sum::<f64>() / n;
    let mut diff: Vec<f64> = ya.iter().zip(&yb).map(|(a, b)| (a - b).abs()).collect();
    let msd = diff.iter().map(|d| 0.5 * d * d).sum::<f64>() / n;
    diff.sort_by(f64::total_cmp);
    let median = diff[diff.len() / 2];
    let fireflies = diff.iter().filter(|&&d| d > 5.0 * median).count();
    Ok(LayerNoise {
        rho: if mean > 0.0 { msd.sqrt() / mean } else { 0.0 },
        firefly_fraction: if median > 0.0 { fireflies as f64 / n } else { 0.0 },
    })
}

/// T(ε) = t (ρ / ε)²: the seconds to reach relative noise ε from a render of `seconds` at `rho`.
pub fn time_to_quality(seconds: f64, rho: f64, epsilon: f64) -> f64 {
    seconds * (rho / epsilon).powi(2)
}

/// The TOML of benchmark scene `name` (one of [`SCENE_NAMES`]).
pub fn scene_toml(name: &str) -> Result<String, RunError> {
    let parse = |text: &str| -> Result<toml::Table, RunError> {
        text.parse()
            .map_err(|e| RunError::Invalid(format!("embedded scene does not parse: {e}")))
    };
    let with_water = |text: &str, water: &str| -> Result<String, RunError> {
        let mut t = parse(text)?;
        t.insert("water".into(), toml::Value::String(water.into()));
        toml::to_string(&t).map_err(|e| RunError::Invalid(format!("scene does not serialise: {e}")))
    };
    // The benchmark's scenes are the plain path tracer's at a fixed spp: the binaries under
    // test add their own settings, and a baseline binary need not know the newer keys.
    let plain = |text: &str| -> Result<String, RunError> {
        let mut t = parse(text)?;
        if let Some(r) = t.get_mut("render").and_then(toml::Value::as_table_mut) {
            for key in PLAIN_RENDER_REMOVES {
                r.remove(key);
            }
        }
        toml::to_string(&t).map_err(|e| RunError::Invalid(format!("scene does not serialise: {e}")))
    };
    let spot = plain(SPOT_SEAFLOOR)?;
    match name {
        "spot-seafloor" => Ok(spot),
        "spot-seafloor-harbour" => with_water(&spot, "harbour"),
        "spot-seafloor-jerlov-IB" => with_water(&spot, "jerlov-IB"),
        "color-checker-2.5m-coastal" => {
            // The camera (and the lamp on it) moved back along its axis to 2.5 m from the chart.
            let mut t = parse(&plain(COLOR_CHECKER)?)?;
            let vec3 = |v: Option<&toml::Value>| -> Option<[f64; 3]> {
                let a = v?.as_array()?;
                let f = |i: usize| {
                    a.get(i)?
                        .as_float()
                        .or_else(|| a.get(i)?.as_integer().map(|x| x as f64))
                };
                Some([f(0)?, f(1)?, f(2)?])
            };
            let camera = t
                .get_mut("camera")
                .and_then(toml::Value::as_table_mut)
                .ok_or_else(|| RunError::Invalid("color-checker.toml has no [camera]".into()))?;
            let (Some(p), Some(l)) = (vec3(camera.get("position")), vec3(camera.get("look_at"))) else {
                return Err(RunError::Invalid(
                    "color-checker.toml: camera position or look_at".into(),
                ));
            };
            let d = [p[0] - l[0], p[1] - l[1], p[2] - l[2]];
            let s = 2.5 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let moved = (0..3).map(|i| toml::Value::Float(l[i] + s * d[i])).collect();
            camera.insert("position".into(), toml::Value::Array(moved));
            t.insert("water".into(), toml::Value::String("coastal".into()));
            toml::to_string(&t).map_err(|e| RunError::Invalid(format!("scene does not serialise: {e}")))
        }
        "sun-waves" => plain(SUN_WAVES),
        other => Err(RunError::Invalid(format!(
            "unknown quality scene '{other}' (known: {})",
            SCENE_NAMES.join(", ")
        ))),
    }
}

/// A renderer under test.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Binary {
    /// How the report names it (`current`, `baseline`).
    pub label: String,
    /// The `turbid` executable.
    pub path: PathBuf,
    /// `render.estimator` set in its scenes where the scene's lights allow it (`photons`: lamps
    /// only, [`photon_capable`]); `None` renders the scenes as they are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<String>,
    /// `render.backscatter_kernel` (pixels) set in every scene; `None` leaves it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backscatter_kernel: Option<f32>,
}

impl Binary {
    /// How the report names this binary's settings (`photons`, `B kernel 4 px`, both), if any.
    pub fn settings(&self, scene_estimated: bool) -> Option<String> {
        let parts: Vec<String> = [
            self.estimator.clone().filter(|_| scene_estimated),
            self.backscatter_kernel.map(|k| format!("B kernel {k} px")),
        ]
        .into_iter()
        .flatten()
        .collect();
        (!parts.is_empty()).then(|| parts.join(", "))
    }
}

/// Whether a scene is lit by point and spot lights only (no sun, sky, directional light or
/// emissive object), the scenes the photon estimator renders.
pub fn photon_capable(scene: &toml::Table) -> bool {
    let lamps_only = scene
        .get("lights")
        .and_then(toml::Value::as_array)
        .is_none_or(|lights| {
            lights
                .iter()
                .all(|l| matches!(l.get("type").and_then(toml::Value::as_str), Some("point" | "spot")))
        });
    let emissive = scene
        .get("objects")
        .and_then(toml::Value::as_array)
        .is_some_and(|o| o.iter().any(|o| o.get("emission").is_some()));
    lamps_only && !emissive && !scene.contains_key("sun") && !scene.contains_key("sky")
}

/// The scene `text` with the binary's `render` settings: its estimator where the scene's lights
/// allow it, its backscatter kernel in every scene. `None` where nothing changes; the flag says
/// whether the estimator was set.
fn with_settings(text: &str, binary: &Binary) -> Result<Option<(String, bool)>, RunError> {
    let mut t: toml::Table = text
        .parse()
        .map_err(|e| RunError::Invalid(format!("scene does not parse: {e}")))?;
    let estimator = binary.estimator.as_ref().filter(|_| photon_capable(&t));
    if estimator.is_none() && binary.backscatter_kernel.is_none() {
        return Ok(None);
    }
    let render = t
        .entry("render")
        .or_insert_with(|| toml::Value::Table(Default::default()));
    if let Some(r) = render.as_table_mut() {
        if let Some(e) = estimator {
            r.insert("estimator".into(), toml::Value::String(e.clone()));
        }
        if let Some(k) = binary.backscatter_kernel {
            r.insert("backscatter_kernel".into(), toml::Value::Float(k as f64));
        }
    }
    toml::to_string(&t)
        .map(|text| Some((text, estimator.is_some())))
        .map_err(|e| RunError::Invalid(format!("scene does not serialise: {e}")))
}

/// What to run.
#[derive(Clone, Debug)]
pub struct QualityOptions {
    /// The binaries, the current build first.
    pub binaries: Vec<Binary>,
    /// Scenes (names of [`SCENE_NAMES`]).
    pub scenes: Vec<String>,
    /// The first N; the second is 4N.
    pub spp: u32,
    /// Width and height.
    pub resolution: [u32; 2],
    /// Render threads (default: every core).
    pub threads: Option<usize>,
    /// Output folder: scenes, renders, quality.json, quality.md.
    pub out: PathBuf,
}

/// Two seeds of one scene by one binary at one spp.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Measurement {
    /// Samples per pixel.
    pub spp: u32,
    /// The mean of the two renders' pixel-loop seconds.
    pub seconds: f64,
    /// Per layer of [`LAYERS`], in that order.
    pub noise: Vec<LayerNoise>,
}

impl Measurement {
    /// The noise of layer `name`.
    pub fn layer(&self, name: &str) -> Option<LayerNoise> {
        LAYERS
            .iter()
            .position(|(n, _)| *n == name)
            .and_then(|i| self.noise.get(i).copied())
    }

    /// T([`EPSILON`]) of layer `name`.
    pub fn time_to_quality(&self, name: &str) -> Option<f64> {
        self.layer(name).map(|l| time_to_quality(self.seconds, l.rho, EPSILON))
    }
}

/// One scene by one binary: the measurements at N and 4N.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SceneResult {
    /// The scene.
    pub scene: String,
    /// The binary's label.
    pub binary: String,
    /// The settings the binary rendered the scene with ([`Binary::settings`]), when it set any
    /// (`estimator` in reports written before the backscatter kernel).
    #[serde(default, alias = "estimator", skip_serializing_if = "Option::is_none")]
    pub settings: Option<String>,
    /// At N and at 4N.
    pub measurements: Vec<Measurement>,
}

impl SceneResult {
    /// T(2 %) of layer `name` from the 4N measurement, and whether the N one agrees within
    /// [`EXTRAPOLATION_TOLERANCE`].
    pub fn time_to_quality(&self, name: &str) -> Option<(f64, bool)> {
        let (lo, hi) = (self.measurements.first()?, self.measurements.last()?);
        let (t_lo, t_hi) = (lo.time_to_quality(name)?, hi.time_to_quality(name)?);
        Some((t_hi, ((t_lo - t_hi) / t_hi).abs() <= EXTRAPOLATION_TOLERANCE))
    }
}

/// The whole run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct QualityReport {
    /// Width and height.
    pub resolution: [u32; 2],
    /// The binaries, the current build first.
    pub binaries: Vec<Binary>,
    /// Scene × binary.
    pub results: Vec<SceneResult>,
}

fn io(path: &Path, e: std::io::Error) -> RunError {
    RunError::io(path, e)
}

/// Renders `scene` with `binary` at `spp` and `seed` into `dir`, returning the image and the
/// pixel loop's seconds.
fn render(
    binary: &Binary,
    scene: &Path,
    dir: &Path,
    spp: u32,
    seed: u64,
    o: &QualityOptions,
) -> Result<(Image, f64), RunError> {
    let name = format!("spp{spp}-seed{seed}");
    let mut cmd = Command::new(&binary.path);
    cmd.arg("render")
        .arg(scene)
        .arg("--out")
        .arg(dir)
        .args(["--name", &name, "--spp", &spp.to_string(), "--seed", &seed.to_string()])
        .args(["--resolution", &format!("{}x{}", o.resolution[0], o.resolution[1])]);
    if let Some(t) = o.threads {
        cmd.args(["--threads", &t.to_string()]);
    }
    let output = cmd.output().map_err(|e| io(&binary.path, e))?;
    if !output.status.success() {
        return Err(RunError::Dataset(format!(
            "{} render {} failed: {}",
            binary.path.display(),
            scene.display(),
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let exr = dir.join(format!("{name}.exr"));
    let image = Image::read_exr(&exr).map_err(|e| RunError::image(&exr, e))?;
    let sidecar = dir.join(format!("{name}.json"));
    let text = std::fs::read_to_string(&sidecar).map_err(|e| io(&sidecar, e))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| RunError::Format(format!("{}: {e}", sidecar.display())))?;
    let seconds = json["stats"]["seconds"]
        .as_f64()
        .ok_or_else(|| RunError::Format(format!("{}: no stats.seconds", sidecar.display())))?;
    Ok((image, seconds))
}

/// Runs the benchmark, calling `progress` with a line before each render pair, and writes
/// `quality.json` and `quality.md` into `options.out`.
pub fn run_quality(options: &QualityOptions, mut progress: impl FnMut(&str)) -> Result<QualityReport, RunError> {
    let scenes_dir = options.out.join("scenes");
    std::fs::create_dir_all(&scenes_dir).map_err(|e| io(&scenes_dir, e))?;
    let mut results = Vec::new();
    for scene in &options.scenes {
        let text = scene_toml(scene)?;
        let shared = scenes_dir.join(format!("{scene}.toml"));
        std::fs::write(&shared, &text).map_err(|e| io(&shared, e))?;
        for binary in &options.binaries {
            // A binary with settings renders its own copy of the scene with them.
            let changed = with_settings(&text, binary)?;
            let path = match &changed {
                Some((t, _)) => {
                    let p = scenes_dir.join(format!("{scene}.{}.toml", binary.label));
                    std::fs::write(&p, t).map_err(|e| io(&p, e))?;
                    p
                }
                None => shared.clone(),
            };
            let dir = options.out.join("renders").join(&binary.label).join(scene);
            std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
            let mut measurements = Vec::new();
            for spp in [options.spp, 4 * options.spp] {
                progress(&format!("{scene}: {} at {spp} spp, seeds 1 and 2", binary.label));
                let (a, ta) = render(binary, &path, &dir, spp, 1, options)?;
                let (b, tb) = render(binary, &path, &dir, spp, 2, options)?;
                let noise = LAYERS
                    .iter()
                    .map(|(_, prefix)| layer_noise(&a, &b, prefix))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| RunError::Format(format!("{scene} by {}: {e}", binary.label)))?;
                measurements.push(Measurement {
                    spp,
                    seconds: 0.5 * (ta + tb),
                    noise,
                });
            }
            results.push(SceneResult {
                scene: scene.clone(),
                binary: binary.label.clone(),
                settings: binary.settings(changed.as_ref().is_some_and(|(_, e)| *e)),
                measurements,
            });
        }
    }
    let report = QualityReport {
        resolution: options.resolution,
        binaries: options.binaries.clone(),
        results,
    };
    let json = options.out.join("quality.json");
    let text = serde_json::to_string_pretty(&report).map_err(|e| RunError::Format(e.to_string()))?;
    std::fs::write(&json, text).map_err(|e| io(&json, e))?;
    let md = options.out.join("quality.md");
    std::fs::write(&md, markdown(&report)).map_err(|e| io(&md, e))?;
    Ok(report)
}

/// Seconds as the table shows them.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// The report as Markdown: one row per scene and binary, then the ratios against the baseline.
pub fn markdown(report: &QualityReport) -> String {
    let [w, h] = report.resolution;
    let mut s = format!(
        "Time to quality at {w} × {h}: ρ per layer (two seeds, luminance) at 4N spp, fireflies of I, and \
         T(2 %) = t(4N) (ρ/0.02)². \"holds\": T from N agrees within 20 %.\n\n\
         | scene | binary | N, 4N | t(4N) | ρ I | ρ direct | ρ backscatter | ρ clean | fireflies I | T(2 %) I | T(2 %) clean | holds |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in &report.results {
        let (Some(lo), Some(hi)) = (r.measurements.first(), r.measurements.last()) else {
            continue;
        };
        let rho = |name: &str| hi.layer(name).map_or("—".into(), |l| format!("{:.1} %", 100.0 * l.rho));
        let ff = hi
            .layer("I")
            .map_or("—".into(), |l| format!("{:.2} %", 100.0 * l.firefly_fraction));
        let t = |name: &str| r.time_to_quality(name);
        let failing: Vec<&str> = ["I", "clean"]
            .into_iter()
            .filter(|name| t(name).is_some_and(|(_, holds)| !holds))
            .collect();
        let holds = if failing.is_empty() {
            "yes".to_string()
        } else {
            format!("no ({})", failing.join(", "))
        };
        let binary = match &r.settings {
            Some(e) => format!("{} ({e})", r.binary),
            None => r.binary.clone(),
        };
        s += &format!(
            "| {} | {} | {}, {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.scene,
            binary,
            lo.spp,
            hi.spp,
            duration(hi.seconds),
            rho("I"),
            rho("direct"),
            rho("backscatter"),
            rho("clean"),
            ff,
            t("I").map_or("—".into(), |(t, _)| duration(t)),
            t("clean").map_or("—".into(), |(t, _)| duration(t)),
            holds
        );
    }
    if report.binaries.len() > 1 {
        let current = &report.binaries[0].label;
        s += "\n| scene | binary | T(2 %) I: baseline / this | T(2 %) clean: baseline / this |\n|---|---|---|---|\n";
        for other in &report.binaries[1..] {
            for r in report.results.iter().filter(|r| &r.binary == current) {
                let Some(b) = report
                    .results
                    .iter()
                    .find(|x| x.scene == r.scene && x.binary == other.label)
                else {
                    continue;
                };
                let ratio = |name: &str| match (b.time_to_quality(name), r.time_to_quality(name)) {
                    (Some((tb, _)), Some((tc, _))) if tc > 0.0 => format!("{:.1}×", tb / tc),
                    _ => "—".into(),
                };
                s += &format!(
                    "| {} | {} | {} | {} |\n",
                    r.scene,
                    other.label,
                    ratio("I"),
                    ratio("clean")
                );
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic standard normal numbers (Box–Muller on a fixed LCG).
    fn normals(seed: u64, n: usize) -> Vec<f64> {
        let mut state = seed;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| (-2.0 * uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * uniform()).cos())
            .collect()
    }

    fn grey(w: usize, h: usize, y: &[f64]) -> Image {
        let rgb: Vec<f32> = y.iter().flat_map(|&v| [v as f32; 3]).collect();
        Image::from_interleaved_rgb(w, h, &rgb).unwrap()
    }

    /// Two renders of a mean-2 image with independent Gaussian noise of σ = 0.1 per pixel have
    /// ρ = σ/μ = 5 % (R = G = B, so Y is the value: the weights sum to 1). With 40 000 pixels the
    /// standard error of ρ is ρ/√(2 · 40 000) ≈ 0.018 %: a 4-SE band is ±0.07 %. Gaussian noise
    /// exceeds 5× the median |difference| (0.674 √2 σ) with probability 2 Φ(−3.37) = 0.075 %.
    #[test]
    fn gaussian_noise_of_known_sigma_gives_its_relative_deviation() {
        let (w, h) = (200, 200);
        let (na, nb) = (normals(1, w * h), normals(2, w * h));
        let a = grey(w, h, &na.iter().map(|z| 2.0 + 0.1 * z).collect::<Vec<_>>());
        let b = grey(w, h, &nb.iter().map(|z| 2.0 + 0.1 * z).collect::<Vec<_>>());
        let n = layer_noise(&a, &b, "").unwrap();
        assert!((n.rho - 0.05).abs() < 0.0007, "rho = {}", n.rho);
        assert!(
            (n.firefly_fraction - 0.00075).abs() < 0.0006,
            "fireflies = {}",
            n.firefly_fraction
        );
    }

    /// One pixel in a hundred 50× brighter in one render is a firefly; identical renders have no
    /// noise and no fireflies.
    #[test]
    fn outliers_are_fireflies_and_identical_renders_are_noiseless() {
        let (w, h) = (100, 100);
        let base: Vec<f64> = normals(3, w * h).iter().map(|z| 1.0 + 0.01 * z).collect();
        let other: Vec<f64> = normals(4, w * h)
            .iter()
            .enumerate()
            .map(|(i, z)| if i % 100 == 0 { 50.0 } else { 1.0 + 0.01 * z })
            .collect();
        let n = layer_noise(&grey(w, h, &base), &grey(w, h, &other), "").unwrap();
        assert!((n.firefly_fraction - 0.01).abs() < 0.001, "{}", n.firefly_fraction);
        let same = layer_noise(&grey(w, h, &base), &grey(w, h, &base), "").unwrap();
        assert_eq!((same.rho, same.firefly_fraction), (0.0, 0.0));
    }

    #[test]
    fn nan_and_size_mismatch_are_errors() {
        let a = grey(2, 2, &[1.0, f64::NAN, 1.0, 1.0]);
        let b = grey(2, 2, &[1.0; 4]);
        assert!(matches!(layer_noise(&a, &b, ""), Err(EvalError::NonFinite(_))));
        assert!(matches!(
            layer_noise(&b, &grey(1, 4, &[1.0; 4]), ""),
            Err(EvalError::SizeMismatch(_))
        ));
        assert!(matches!(
            layer_noise(&b, &b, "clean."),
            Err(EvalError::MissingChannel(_))
        ));
    }

    /// Quadrupling N at fixed cost per sample halves ρ and leaves T unchanged.
    #[test]
    fn time_to_quality_is_invariant_under_the_one_over_n_law() {
        let t1 = time_to_quality(10.0, 0.2, 0.02);
        assert!((t1 - 1000.0).abs() < 1e-9);
        assert!((time_to_quality(40.0, 0.1, 0.02) - t1).abs() < 1e-9);
    }

    /// Every benchmark scene parses as a scene description, with the variants' changes applied and
    /// the plain path tracer's settings.
    #[test]
    fn every_scene_parses_with_its_changes() {
        for name in SCENE_NAMES {
            let text = scene_toml(name).unwrap();
            let desc = turbid_render::build::parse_description(&text, format!("{name}.toml").as_ref())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let r = &desc.render;
            assert_eq!(r.estimator, turbid_render::description::EstimatorKind::Paths, "{name}");
            assert!(r.backscatter_kernel.is_none() && r.target_noise.is_none(), "{name}");
            if name == "color-checker-2.5m-coastal" {
                let p = glam::Vec3::from(desc.camera.position);
                assert!((p.length() - 2.5).abs() < 1e-4, "camera at {p}");
            }
        }
        assert!(scene_toml("nope").is_err());
    }
}
