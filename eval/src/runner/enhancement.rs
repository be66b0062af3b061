//! Running the enhancement algorithms on a dataset's frames and scoring them against the truth
//! layers.
//!
//! What is scored, per frame and algorithm (and for `input`, the degraded image itself, as the
//! camera stored it: through the frame's sensor model when it has one):
//! - the output image against the clean image J: `psnr`, `ssim`, `ciede2000`;
//! - the output image against the reflectance ρ under a white, uniform illuminant (the `albedo`
//!   layer), after one least-squares exposure scalar, over the surface pixels:
//!   `psnr_reflectance`, `ciede2000_reflectance`;
//! - the output alone: `uiqm:paper`, `uiqm:funie`, `uciqe:paper`, `uciqe:jou`;
//! - the estimates the algorithm returns, against the truth layers, over the pixels with a
//!   surface: `transmission_rmse` (t̂ against the `transmission` layer), `backscatter_rel_l2`
//!   (Sea-thru's B̂, or the dehazing priors' implied B̂ = A (1 − t̂) of the formation model
//!   I = J t + A (1 − t), against the `backscatter` layer), `angular_error` (a global illuminant
//!   estimate against the effective illuminant of the direct image, E_c = Σ D_c / Σ ρ_c over the
//!   surface pixels, ρ the albedo: the colour a white surface has at the camera) and
//!   `angular_error_map` (a per-pixel illuminant map against D/ρ).
//!
//! `oracle` inverts the formation model with the frame's true layers, Ĵ = (I − B) / t, and is
//! scored like an algorithm: below 40 dB PSNR on a frame it is a failure, since then the layers
//! or the metrics are wrong. Each record carries the frame's visibility ΣY(D) / ΣY(I), how far
//! the dark-channel prior holds for its J ([`dark_prior`]), how much haze the prior sees in
//! its input ([`input_dark_channel`]) and the Monte Carlo noise its render reached.
//!
//! Not scored here: the veiling light A against a truth (the layers give the backscatter of the
//! actual ranges, not its limit at infinity) and the colour checker ΔE00 (the suite's scenes hold
//! no checker; [`crate::metrics::ciede2000::patch_ciede2000`] scores one where a scene has it).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use turbid_core::Image;
use turbid_enhance::{Algorithm, Input, InputSpace, Output, Params};

use super::RunError;
use super::datasets::{Frame, Prepared, read_frame};
use crate::metrics::uciqe::UciqeVariant;
use crate::metrics::uiqm::UiqmVariant;
use crate::results::{EnhancementRecord, ShowcaseFrame};
use crate::{Metric, MetricInputs};

/// The name the degraded input is scored under.
pub const INPUT: &str = "input";

/// The name of the formation model inverted with the true layers, Ĵ = (I − B) / t: a check of
/// the layers and the metrics, which must score at least [`ORACLE_MIN_PSNR_DB`] on every frame.
pub const ORACLE: &str = "oracle";

/// The PSNR below which the oracle reports a failure, dB.
pub const ORACLE_MIN_PSNR_DB: f64 = 40.0;

/// Ĵ = (I − B) / t per channel where t ≠ 0, else 0: the clean image by the formation model from
/// the frame's own layers.
pub fn oracle_image(frame: &Frame) -> Image {
    let (w, h) = (frame.image.width(), frame.image.height());
    let planes = [0, 1, 2].map(|c| {
        let (i, b, t) = (
            frame.image.plane_at(c),
            frame.backscatter.plane_at(c),
            frame.transmission.plane_at(c),
        );
        (0..i.len())
            .map(|k| if t[k] != 0.0 { (i[k] - b[k]) / t[k] } else { 0.0 })
            .collect()
    });
    rgb(w, h, planes)
}

/// ΣY(D) / ΣY(I) over the frame's surface pixels (Rec. 709 luminance), or `None` without any.
pub fn visibility(frame: &Frame) -> Option<f64> {
    let y = |img: &Image, k: usize| {
        let p = |c| img.plane_at(c)[k] as f64;
        0.2126 * p(0) + 0.7152 * p(1) + 0.0722 * p(2)
    };
    let (mut d, mut i) = (0.0, 0.0);
    for k in (0..frame.surface.len()).filter(|&k| frame.surface[k]) {
        d += y(&frame.direct, k);
        i += y(&frame.image, k);
    }
    (i > 0.0).then(|| d / i)
}

/// What scoring a dataset produced.
#[derive(Debug, Default)]
pub struct Scored {
    /// Every (frame, algorithm).
    pub records: Vec<EnhancementRecord>,
    /// Algorithm or metric failures, with the reason.
    pub failures: Vec<String>,
    /// Seconds per algorithm.
    pub seconds: BTreeMap<String, f64>,
    /// The frames shown in the report.
    pub showcase: Vec<ShowcaseFrame>,
}

const IMAGE_METRICS: [Metric; 7] = [
    Metric::Psnr,
    Metric::Ssim,
    Metric::Ciede2000,
    Metric::Uiqm(UiqmVariant::Paper),
    Metric::Uiqm(UiqmVariant::Funie),
    Metric::Uciqe(UciqeVariant::Paper),
    Metric::Uciqe(UciqeVariant::Jou),
];

use turbid_enhance::util::rgb_image as rgb;

/// The effective illuminant of the direct image: Σ D_c / Σ ρ_c over the surface pixels.
fn direct_illuminant(frame: &Frame) -> Option<[f64; 3]> {
    let mut e = [0.0; 3];
    for (c, ec) in e.iter_mut().enumerate() {
        let (d, a) = (frame.direct.plane_at(c), frame.albedo.plane_at(c));
        let (mut sd, mut sa) = (0.0, 0.0);
        for i in (0..d.len()).filter(|&i| frame.surface[i]) {
            sd += d[i] as f64;
            sa += a[i] as f64;
        }
        if !(sa > 0.0) {
            return None;
        }
        *ec = sd / sa;
    }
    Some(e)
}

/// The dehazing priors' implied backscatter A (1 − t̂), per channel (t̂ one plane or three).
fn implied_backscatter(a: [f32; 3], t: &Image) -> Image {
    let (w, h) = (t.width(), t.height());
    let plane = |c: usize| t.plane_at(if t.channel_count() >= 3 { c } else { 0 });
    rgb(
        w,
        h,
        [0, 1, 2].map(|c| plane(c).iter().map(|&t| a[c] * (1.0 - t)).collect()),
    )
}

/// Scores one output image (and the algorithm's estimates) on a frame.
pub fn score(
    frame: &Frame,
    image: &Image,
    estimates: Option<&Output>,
    failures: &mut Vec<String>,
    what: &str,
) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    let mut eval = |metric: Metric, inputs: &MetricInputs| match metric.evaluate(inputs) {
        Ok(v) if v.is_finite() => {
            m.insert(metric.name().to_string(), v);
        }
        Ok(v) => failures.push(format!("{what}: {} is {v}", metric.name())),
        Err(e) => failures.push(format!("{what}: {}: {e}", metric.name())),
    };
    let base = MetricInputs {
        image: Some(image),
        reference: Some(&frame.clean),
        mask: Some(&frame.surface),
        reflectance: Some(&frame.albedo),
        ..Default::default()
    };
    for metric in IMAGE_METRICS {
        eval(metric, &base);
    }
    if frame.surface.iter().any(|&s| s) {
        eval(Metric::ReflectancePsnr, &base);
        eval(Metric::ReflectanceCiede2000, &base);
    }
    if let Some(chart) = &frame.chart {
        let inputs = MetricInputs {
            chart: Some(chart),
            ..base
        };
        eval(Metric::CheckerCiede2000D65, &inputs);
        eval(Metric::CheckerGreyAngularError, &inputs);
    }
    let Some(o) = estimates else { return m };
    if !frame.surface.iter().any(|&s| s) {
        return m;
    }
    if let Some(t) = &o.transmission {
        eval(
            Metric::TransmissionRmse,
            &MetricInputs {
                transmission_estimate: Some(t),
                transmission_truth: Some(&frame.transmission),
                ..base
            },
        );
    }
    let implied = match (&o.backscatter, o.veiling_light, &o.transmission) {
        (Some(b), _, _) => Some(b.clone()),
        (None, Some(a), Some(t)) => Some(implied_backscatter(a, t)),
        _ => None,
    };
    if let Some(b) = &implied {
        eval(
            Metric::BackscatterRelL2,
            &MetricInputs {
                backscatter_estimate: Some(b),
                backscatter_truth: Some(&frame.backscatter),
                ..base
            },
        );
    }
    if let (Some(e), Some(truth)) = (o.illuminant, direct_illuminant(frame)) {
        eval(
            Metric::AngularError,
            &MetricInputs {
                illuminant_estimate: Some(e.map(f64::from)),
                illuminant_truth: Some(truth),
                ..base
            },
        );
    }
    if let Some(map) = &o.illuminant_map {
        // Truth D/ρ where both it and the estimate are non-zero vectors.
        let n = frame.range.len();
        let mut truth = [vec![0.0f32; n], vec![0.0; n], vec![0.0; n]];
        let mut mask = frame.surface.clone();
        for i in 0..n {
            let mut any_t = false;
            let mut any_e = false;
            for (c, tc) in truth.iter_mut().enumerate() {
                let a = frame.albedo.plane_at(c)[i];
                let v = if a > 0.0 { frame.direct.plane_at(c)[i] / a } else { 0.0 };
                tc[i] = v;
                any_t |= v > 0.0;
                any_e |= map.plane_at(c)[i] != 0.0;
            }
            mask[i] &= any_t && any_e;
        }
        if mask.iter().any(|&s| s) {
            let t = rgb(frame.image.width(), frame.image.height(), truth);
            eval(
                Metric::AngularErrorMap,
                &MetricInputs {
                    illuminant_map_estimate: Some(map),
                    illuminant_map_truth: Some(&t),
                    mask: Some(&mask),
                    ..base
                },
            );
        }
    }
    m
}

/// The record of one (frame, algorithm) with its scores.
pub fn record(
    frame: &Frame,
    dataset: &str,
    algorithm: &str,
    seconds: f64,
    metrics: BTreeMap<String, f64>,
) -> EnhancementRecord {
    EnhancementRecord {
        dataset: dataset.into(),
        frame: frame.name.clone(),
        water: frame.water.clone(),
        range_m: frame.range_m,
        light: frame.light.clone(),
        algorithm: algorithm.into(),
        seconds,
        metrics,
        visibility: visibility(frame),
        dark_prior: dark_prior(frame),
        input_dark_channel: input_dark_channel(frame),
        render_noise: render_noise(frame),
    }
}

/// The dark-channel threshold of He, Sun and Tang (2009): in haze-free outdoor images about
/// 90 % of the dark channel's pixels are below 25/255.
pub const DARK_CHANNEL_THRESHOLD: f32 = 25.0 / 255.0;

/// Whether the dark-channel prior holds for the frame's clean image J: the fraction of its
/// surface pixels whose dark channel (the minimum over a 15 × 15 patch and over R, G, B of the
/// sRGB-encoded values) is below [`DARK_CHANNEL_THRESHOLD`]; `None` without surface pixels.
/// Near 0.9 the prior holds as it does outdoors; where it is small, J itself looks hazy to the
/// prior, and DCP takes the scene's brightness for haze.
pub fn dark_prior(frame: &Frame) -> Option<f64> {
    let dark = surface_dark_channel(frame, &frame.clean)?;
    Some(dark.iter().filter(|&&d| d < DARK_CHANNEL_THRESHOLD).count() as f64 / dark.len() as f64)
}

/// The haze the prior can see in the input: the median over the surface pixels of the dark
/// channel of the image the algorithms take (as [`dark_prior`] forms it); `None` without
/// surface pixels. Near 0 the water has taken a channel from I as well as from J (red in
/// oceanic water), DCP reads t̂ ≈ 1 and returns the input whether or not the prior holds for J.
pub fn input_dark_channel(frame: &Frame) -> Option<f64> {
    let mut dark = surface_dark_channel(frame, &frame.camera)?;
    dark.sort_by(f32::total_cmp);
    Some(dark[dark.len() / 2] as f64)
}

/// The dark channel (15 × 15, of the sRGB-encoded values clamped to [0, 1]) of `image` at the
/// frame's surface pixels; `None` without any.
fn surface_dark_channel(frame: &Frame, image: &Image) -> Option<Vec<f32>> {
    let (w, h) = (image.width(), image.height());
    let encoded = [0, 1, 2].map(|c| {
        image
            .plane_at(c)
            .iter()
            .map(|&v| turbid_core::color::srgb_encode(v.clamp(0.0, 1.0)))
            .collect::<Vec<f32>>()
    });
    let dark = turbid_enhance::dark_channel::dark_channel(
        [&encoded[0], &encoded[1], &encoded[2]],
        w,
        h,
        15,
        turbid_enhance::dark_channel::Prior::Dark,
    );
    let surface: Vec<f32> = (0..dark.len()).filter(|&k| frame.surface[k]).map(|k| dark[k]).collect();
    (!surface.is_empty()).then_some(surface)
}

/// The spp and noise the frame's sidecar records (`stats.spp`, `stats.noise`), if it does.
pub fn render_noise(frame: &Frame) -> Option<crate::results::RenderNoise> {
    let stats = &frame.sidecar["stats"];
    Some(crate::results::RenderNoise {
        spp: u32::try_from(stats["spp"].as_u64()?).ok()?,
        image: stats["noise"]["image"].as_f64()?,
        clean: stats["noise"]["clean"].as_f64()?,
    })
}

/// Which frames the report shows: the first frame of each water setting (up to `max`), or the
/// first frames when the dataset does not vary the water.
fn showcase_indices(frames: &[(usize, String)], max: usize) -> Vec<usize> {
    let mut seen = Vec::new();
    let mut out = Vec::new();
    for (i, water) in frames {
        if !seen.contains(water) {
            seen.push(water.clone());
            out.push(*i);
        }
    }
    if out.len() < 2 {
        out = frames.iter().map(|(i, _)| *i).take(2).collect();
    }
    out.truncate(max);
    out
}

/// Runs every single-image algorithm of `algorithms` on every frame of an enhancement dataset,
/// on the frame's values in `space`, and scores its output converted back to linear values;
/// writes the showcase frames' images under `out/images/`.
pub fn run_single(
    ds: &Prepared,
    algorithms: &[Algorithm],
    out: &Path,
    showcase_max: usize,
    space: InputSpace,
) -> Result<Scored, RunError> {
    let mut s = Scored::default();
    let waters: Vec<(usize, String)> = ds
        .manifest
        .frames
        .iter()
        .enumerate()
        .map(|(i, f)| {
            (
                i,
                f.parameters
                    .get("water.level")
                    .and_then(|v| v.as_str())
                    .unwrap_or("-")
                    .to_string(),
            )
        })
        .collect();
    let show = showcase_indices(&waters, showcase_max);
    for (fi, fr) in ds.manifest.frames.iter().enumerate() {
        let frame = read_frame(&ds.dir, fr)?;
        let shown = show.contains(&fi);
        let mut sc = shown
            .then(|| crate::report::images::start_showcase(out, &ds.name, &frame))
            .transpose()?;
        let metrics = score(
            &frame,
            &frame.camera,
            None,
            &mut s.failures,
            &format!("{}/{INPUT}", frame.name),
        );
        s.records.push(record(&frame, &ds.name, INPUT, 0.0, metrics));
        let what = format!("{}/{ORACLE}", frame.name);
        let metrics = score(&frame, &oracle_image(&frame), None, &mut s.failures, &what);
        match metrics.get("psnr") {
            Some(&p) if p >= ORACLE_MIN_PSNR_DB => {}
            p => s.failures.push(format!(
                "{what}: PSNR {p:?} dB, below {ORACLE_MIN_PSNR_DB} dB: the truth layers or the metrics are wrong"
            )),
        }
        s.records.push(record(&frame, &ds.name, ORACLE, 0.0, metrics));
        for &a in algorithms.iter().filter(|a| !a.is_sequence()) {
            let frames = [space.to_working(&frame.camera)];
            let input = Input {
                frames: &frames,
                range: Some(&frame.range),
                homographies: None,
            };
            let t0 = Instant::now();
            let result = a.run(&input, &Params::new());
            let secs = t0.elapsed().as_secs_f64();
            *s.seconds.entry(a.name().into()).or_insert(0.0) += secs;
            match result.map(|mut o| {
                o.images.iter_mut().for_each(|img| *img = space.to_linear(img));
                o
            }) {
                Ok(o) => {
                    let what = format!("{}/{}", frame.name, a.name());
                    let metrics = score(&frame, o.image(), Some(&o), &mut s.failures, &what);
                    if let Some(sc) = sc.as_mut() {
                        sc.algorithms.push(crate::report::images::showcase_algorithm(
                            out,
                            &ds.name,
                            &frame,
                            a.name(),
                            &o,
                        )?);
                    }
                    s.records.push(record(&frame, &ds.name, a.name(), secs, metrics));
                }
                Err(e) => s.failures.push(format!("{}/{}: {e}", frame.name, a.name())),
            }
        }
        if let Some(sc) = sc {
            s.showcase.push(sc);
        }
    }
    Ok(s)
}

/// Adds `psnr_flicker_free` (the image against the frame's flicker-free truth) where the frame
/// has that truth.
pub fn score_flicker(
    frame: &Frame,
    image: &Image,
    metrics: &mut BTreeMap<String, f64>,
    failures: &mut Vec<String>,
    what: &str,
) {
    let Some(truth) = &frame.flicker_free else { return };
    let inputs = MetricInputs {
        image: Some(image),
        flicker_free: Some(truth),
        ..Default::default()
    };
    match Metric::FlickerFreePsnr.evaluate(&inputs) {
        Ok(v) if v.is_finite() => {
            metrics.insert(Metric::FlickerFreePsnr.name().to_string(), v);
        }
        Ok(v) => failures.push(format!("{what}: {} is {v}", Metric::FlickerFreePsnr.name())),
        Err(e) => failures.push(format!("{what}: {}: {e}", Metric::FlickerFreePsnr.name())),
    }
}

/// Runs the sequence algorithms of `algorithms` on a sequence dataset (all frames at once,
/// homographies estimated by the algorithm) and scores every output frame (and, where
/// the frames have their flicker-free truth, `psnr_flicker_free`).
pub fn run_sequence(ds: &Prepared, algorithms: &[Algorithm], out: &Path) -> Result<Scored, RunError> {
    let mut s = Scored::default();
    let frames = ds
        .manifest
        .frames
        .iter()
        .map(|fr| read_frame(&ds.dir, fr))
        .collect::<Result<Vec<_>, _>>()?;
    if frames.is_empty() {
        return Ok(s);
    }
    for f in &frames {
        let what = format!("{}/{INPUT}", f.name);
        let mut metrics = score(f, &f.image, None, &mut s.failures, &what);
        score_flicker(f, &f.image, &mut metrics, &mut s.failures, &what);
        s.records.push(record(f, &ds.name, INPUT, 0.0, metrics));
    }
    let images: Vec<Image> = frames.iter().map(|f| f.image.clone()).collect();
    for &a in algorithms.iter().filter(|a| a.is_sequence()) {
        let t0 = Instant::now();
        let result = a.run(&Input::image(&images), &Params::new());
        let secs = t0.elapsed().as_secs_f64();
        *s.seconds.entry(a.name().into()).or_insert(0.0) += secs;
        match result {
            Ok(o) => {
                for (f, img) in frames.iter().zip(&o.images) {
                    let what = format!("{}/{}", f.name, a.name());
                    let mut metrics = score(f, img, None, &mut s.failures, &what);
                    score_flicker(f, img, &mut metrics, &mut s.failures, &what);
                    s.records
                        .push(record(f, &ds.name, a.name(), secs / frames.len() as f64, metrics));
                }
                let mid = frames.len() / 2;
                let mut sc = crate::report::images::start_showcase(out, &ds.name, &frames[mid])?;
                let single = Output {
                    images: vec![o.images[mid].clone()],
                    ..Default::default()
                };
                sc.algorithms.push(crate::report::images::showcase_algorithm(
                    out,
                    &ds.name,
                    &frames[mid],
                    a.name(),
                    &single,
                )?);
                s.showcase.push(sc);
            }
            Err(e) => s.failures.push(format!("{}/{}: {e}", ds.name, a.name())),
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dark-prior fraction of J by hand: J black in its left half and grey (linear 0.5,
    /// encoded 0.735) in its right; a 15 × 15 patch reaches 7 px into the grey half, so
    /// (12 + 7) / 24 of every row has a dark channel of 0 and the rest of 0.735. Over the
    /// surface pixels only: without the 6 leftmost columns, 13 of the 18 left.
    #[test]
    fn the_dark_prior_counts_the_patches_that_reach_a_dark_pixel() {
        let (mut frame, ..) = synthetic();
        let (w, h) = (24, 16);
        let half = || (0..w * h).map(|i| if i % w < w / 2 { 0.0 } else { 0.5 }).collect();
        frame.clean = rgb(w, h, [half(), half(), half()]);
        assert_eq!(dark_prior(&frame), Some(19.0 / 24.0));
        frame.surface = (0..w * h).map(|i| i % w >= 6).collect();
        assert_eq!(dark_prior(&frame), Some(13.0 / 18.0));
        frame.clean = rgb(w, h, [0, 1, 2].map(|_| vec![0.5; w * h]));
        assert_eq!(dark_prior(&frame), Some(0.0));
        frame.surface = vec![false; w * h];
        assert_eq!(dark_prior(&frame), None);
    }

    /// The input's dark channel by hand: grey (linear 0.5, encoded 0.735) but for a black
    /// column at x = 20; the 15 × 15 patches of x ≥ 13 reach it, 11 of the 24 columns, so the
    /// median over the 16 rows is 0.735 and, with only those columns surface, 0.
    #[test]
    fn the_input_dark_channel_is_the_median_over_the_surface() {
        let (mut frame, ..) = synthetic();
        let (w, h) = (24, 16);
        let plane = || (0..w * h).map(|i| if i % w == 20 { 0.0 } else { 0.5 }).collect();
        frame.camera = rgb(w, h, [plane(), plane(), plane()]);
        let grey = turbid_core::color::srgb_encode(0.5) as f64;
        assert_eq!(input_dark_channel(&frame), Some(grey));
        frame.surface = (0..w * h).map(|i| i % w >= 13).collect();
        assert_eq!(input_dark_channel(&frame), Some(0.0));
        frame.surface = vec![false; w * h];
        assert_eq!(input_dark_channel(&frame), None);
    }

    /// A frame that obeys I = J t + A (1 − t) exactly, with J = ρ E (albedo times a constant
    /// illuminant) and D = J t per channel.
    fn synthetic() -> (Frame, [f32; 3], Vec<f32>, [f64; 3]) {
        let (w, h) = (24, 16);
        let n = w * h;
        let a = [0.05f32, 0.2, 0.3];
        let e = [0.9f32, 0.7, 0.5];
        let t: Vec<f32> = (0..n).map(|i| 0.2 + 0.6 * (i % w) as f32 / w as f32).collect();
        let rho: [Vec<f32>; 3] = [0, 1, 2].map(|c| (0..n).map(|i| 0.2 + 0.05 * ((i * (c + 3)) % 7) as f32).collect());
        let clean = [0, 1, 2].map(|c| (0..n).map(|i| rho[c][i] * e[c]).collect::<Vec<_>>());
        let direct = [0, 1, 2].map(|c| (0..n).map(|i| clean[c][i] * t[i]).collect::<Vec<_>>());
        let back = [0, 1, 2].map(|c| (0..n).map(|i| a[c] * (1.0 - t[i])).collect::<Vec<_>>());
        let image = [0, 1, 2].map(|c| (0..n).map(|i| direct[c][i] + back[c][i]).collect::<Vec<_>>());
        // The true illuminant of D: Σ D_c / Σ ρ_c.
        let ill = [0, 1, 2].map(|c| direct[c].iter().sum::<f32>() as f64 / rho[c].iter().sum::<f32>() as f64);
        let frame = Frame {
            name: "f".into(),
            water: "-".into(),
            range_m: None,
            light: "-".into(),
            camera: rgb(w, h, image.clone()),
            image: rgb(w, h, image),
            direct: rgb(w, h, direct),
            backscatter: rgb(w, h, back),
            clean: rgb(w, h, clean),
            transmission: rgb(w, h, [t.clone(), t.clone(), t.clone()]),
            albedo: rgb(w, h, rho),
            range: vec![2.0; n],
            surface: vec![true; n],
            sidecar: serde_json::Value::Null,
            flicker_free: None,
            chart: None,
        };
        (frame, a, t, ill)
    }

    #[test]
    fn exact_estimates_score_zero_error_and_wrong_ones_do_not() {
        let (frame, a, t, ill) = synthetic();
        let (w, h) = (frame.image.width(), frame.image.height());
        let exact = Output {
            images: vec![frame.clean.clone()],
            transmission: Some(Image::from_planes(w, h, vec![("T".into(), t.clone())]).unwrap()),
            veiling_light: Some(a),
            illuminant: Some(ill.map(|v| v as f32)),
            ..Default::default()
        };
        let mut failures = Vec::new();
        let m = score(&frame, &frame.clean, Some(&exact), &mut failures, "exact");
        assert!(m["transmission_rmse"] < 1e-7, "{m:?}");
        // The implied backscatter A (1 − t̂) is the true one.
        assert!(m["backscatter_rel_l2"] < 1e-6, "{m:?}");
        assert!(m["angular_error"] < 1e-3, "{m:?}");
        assert!((m["ssim"] - 1.0).abs() < 1e-9 && m["ciede2000"] < 1e-9, "{m:?}");
        // PSNR of a perfect output is infinite: not stored, reported.
        assert!(
            !m.contains_key("psnr") && failures.iter().any(|f| f.contains("psnr")),
            "{failures:?}"
        );

        let wrong = Output {
            images: vec![frame.image.clone()],
            transmission: Some(Image::from_planes(w, h, vec![("T".into(), vec![1.0; w * h])]).unwrap()),
            veiling_light: Some(a),
            illuminant: Some([1.0 / 3.0; 3]),
            ..Default::default()
        };
        let m = score(&frame, &frame.image, Some(&wrong), &mut failures, "wrong");
        // t̂ = 1: RMSE = √(mean (1 − t)²), computed independently here.
        let want = (t.iter().map(|v| ((1.0 - v) as f64).powi(2)).sum::<f64>() / t.len() as f64).sqrt();
        assert!(
            (m["transmission_rmse"] - want).abs() < 1e-6,
            "{} vs {want}",
            m["transmission_rmse"]
        );
        // A (1 − 1) = 0: the whole backscatter is missed, relative error 1.
        assert!((m["backscatter_rel_l2"] - 1.0).abs() < 1e-9, "{m:?}");
        assert!(m["angular_error"] > 5.0 && m["psnr"].is_finite(), "{m:?}");
    }
}
