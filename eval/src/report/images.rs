//! The report's images: 8-bit sRGB PNGs of the input, the truth and each algorithm's output,
//! and error heat maps — the per-pixel CIEDE2000 ΔE00 of the output against J (0 to 30 ΔE00)
//! and |t̂ − t| averaged over channels (0 to 0.5) — through the viridis colour map (van der Walt
//! & Smith 2015; five of its published sRGB anchors, linearly interpolated).

use std::path::Path;

use turbid_core::Image;
use turbid_core::image::write_png_rgb8;
use turbid_enhance::Output;

use crate::RunError;
use crate::metrics::ciede2000::ciede2000;
use crate::metrics::color::linear_rgb_to_lab;
use crate::results::{ShowcaseAlgorithm, ShowcaseFrame};
use crate::runner::datasets::Frame;

/// The heat map's ΔE00 at full scale.
pub const J_ERROR_FULL_SCALE: f64 = 30.0;
/// The heat map's |t̂ − t| at full scale.
pub const T_ERROR_FULL_SCALE: f64 = 0.5;

/// The colour of `v` in [0, 1] (clamped; NaN at the top) on the viridis map (plotters' eight
/// control points of matplotlib's map, linearly interpolated).
pub fn viridis(v: f64) -> [u8; 3] {
    use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
    let v = if v.is_finite() { v.clamp(0.0, 1.0) } else { 1.0 };
    let c = ViridisRGB.get_color_normalized(v, 0.0, 1.0);
    [c.0, c.1, c.2]
}

fn io(path: &Path) -> impl FnOnce(turbid_core::CoreError) -> RunError + '_ {
    move |e| RunError::image(path, e)
}

/// Writes a scalar field as a heat map PNG, `full_scale` mapping to the top of the colour map.
pub fn write_heat_map(path: &Path, w: usize, h: usize, values: &[f64], full_scale: f64) -> Result<(), RunError> {
    let rgb: Vec<u8> = values.iter().flat_map(|v| viridis(v / full_scale)).collect();
    write_png_rgb8(path, w, h, &rgb).map_err(io(path))
}

/// Per-pixel ΔE00 of `image` against `reference` (linear RGB).
pub fn delta_e_map(image: &Image, reference: &Image) -> Vec<f64> {
    (0..image.pixel_count())
        .map(|i| {
            let px = |im: &Image| [0, 1, 2].map(|c| im.plane_at(c)[i].max(0.0) as f64);
            ciede2000(linear_rgb_to_lab(px(image)), linear_rgb_to_lab(px(reference)))
        })
        .collect()
}

/// |t̂ − t| per pixel, averaged over channels (t̂ one plane or three).
pub fn transmission_error_map(estimate: &Image, truth: &Image) -> Vec<f64> {
    let est = |c: usize| estimate.plane_at(if estimate.channel_count() >= 3 { c } else { 0 });
    (0..truth.pixel_count())
        .map(|i| {
            (0..3)
                .map(|c| (est(c)[i] as f64 - truth.plane_at(c)[i] as f64).abs())
                .sum::<f64>()
                / 3.0
        })
        .collect()
}

fn folder(out: &Path, dataset: &str, frame: &str) -> Result<(String, std::path::PathBuf), RunError> {
    let rel = format!("images/{dataset}/{frame}");
    let dir = out.join(&rel);
    std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
    Ok((rel, dir))
}

/// Writes a frame's input, clean image and true transmission; the algorithms are added with
/// [`showcase_algorithm`].
pub fn start_showcase(out: &Path, dataset: &str, frame: &Frame) -> Result<ShowcaseFrame, RunError> {
    let (rel, dir) = folder(out, dataset, &frame.name)?;
    for (name, img) in [
        ("input.png", &frame.image),
        ("clean.png", &frame.clean),
        ("transmission.png", &frame.transmission),
    ] {
        let p = dir.join(name);
        img.write_png(&p).map_err(io(&p))?;
    }
    let mut caption = Vec::new();
    if frame.water != "-" {
        caption.push(format!("water {}", frame.water));
    }
    if let Some(r) = frame.range_m {
        caption.push(format!("range {}", crate::results::range_label(r)));
    }
    if frame.light != "-" {
        caption.push(format!("light {}", frame.light));
    }
    Ok(ShowcaseFrame {
        dataset: dataset.into(),
        frame: frame.name.clone(),
        caption: caption.join(", "),
        input: format!("{rel}/input.png"),
        clean: format!("{rel}/clean.png"),
        transmission: format!("{rel}/transmission.png"),
        algorithms: Vec::new(),
    })
}

/// Writes one algorithm's output and error maps for a showcase frame.
pub fn showcase_algorithm(
    out: &Path,
    dataset: &str,
    frame: &Frame,
    algorithm: &str,
    output: &Output,
) -> Result<ShowcaseAlgorithm, RunError> {
    let (rel, dir) = folder(out, dataset, &frame.name)?;
    let (w, h) = (frame.image.width(), frame.image.height());
    let img = output.image();
    let p = dir.join(format!("{algorithm}.png"));
    img.write_png(&p).map_err(io(&p))?;
    let pj = dir.join(format!("{algorithm}.j-error.png"));
    write_heat_map(&pj, w, h, &delta_e_map(img, &frame.clean), J_ERROR_FULL_SCALE)?;
    let t_error = match &output.transmission {
        Some(t) => {
            let pt = dir.join(format!("{algorithm}.t-error.png"));
            write_heat_map(
                &pt,
                w,
                h,
                &transmission_error_map(t, &frame.transmission),
                T_ERROR_FULL_SCALE,
            )?;
            Some(format!("{rel}/{algorithm}.t-error.png"))
        }
        None => None,
    };
    Ok(ShowcaseAlgorithm {
        algorithm: algorithm.into(),
        image: format!("{rel}/{algorithm}.png"),
        j_error: format!("{rel}/{algorithm}.j-error.png"),
        t_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// matplotlib's viridis (`_cm_listed._viridis_data`, 256 entries) at 0, ¼, ½, ¾ and 1, in
    /// 8-bit sRGB: the interpolated map stays within 3 levels of it.
    #[test]
    fn viridis_follows_matplotlibs_map() {
        let published = [
            (0.0, [68, 1, 84]),
            (0.25, [59, 82, 139]),
            (0.5, [33, 145, 140]),
            (0.75, [94, 201, 98]),
            (1.0, [253, 231, 37]),
        ];
        for (v, rgb) in published {
            let c = viridis(v);
            for k in 0..3 {
                assert!(
                    (c[k] as i32 - rgb[k]).abs() <= 3,
                    "viridis({v}) = {c:?}, matplotlib {rgb:?}"
                );
            }
        }
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(1.0));
        assert_eq!(viridis(-1.0), viridis(0.0));
    }
}
