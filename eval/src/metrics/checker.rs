//! Colour-checker scores of a colour-corrected image: the chart's patches, as a frame sees them,
//! against their reference colours.
//!
//! - `checker_ciede2000_d65`: the mean ΔE00 (Sharma et al. 2005, [`super::ciede2000`]) between
//!   each visible patch's mean linear RGB and its reference CIELAB under D65 (Ohta's measured
//!   reflectance, `renderer/src/color_checker.rs`), after **one** exposure factor
//!   k = Σ_grey Y_ref / Σ_grey Y_image over the visible grey patches (ids 19–24, white 9.5 to
//!   black 2): an enhanced image has no absolute exposure, so brightness is normalised but
//!   every colour cast still counts. This is the per-patch ΔE of colour-correction benchmarks on
//!   charts (e.g. Berman, Levy, Avidan, Treibitz, "Underwater single image color restoration
//!   using haze-lines and a new quantitative dataset", IEEE TPAMI 43(8), 2021).
//! - `checker_grey_angular_error`: the mean angle, in degrees, between each visible grey patch's
//!   mean linear RGB and the neutral axis (1, 1, 1) — the "average reproduction angular error" of
//!   Berman et al. 2021 and the ψ of Akkaynak & Treibitz, "Sea-thru", CVPR 2019. It ignores
//!   brightness and scores only the white balance.
//!
//! Patches are axis-aligned pixel rectangles inside each projected patch quad
//! ([`ChartPatches::from_quads`]), so edge pixels that mix two patches are not averaged.

use turbid_core::Image;

use super::angular::angular_error_deg;
use super::ciede2000::{PatchRect, ciede2000, patch_means};
use super::color::linear_rgb_to_lab;
use crate::EvalError;

/// Ids of the chart's six grey patches (white 9.5 … black 2).
pub const GREY_PATCH_IDS: std::ops::RangeInclusive<u32> = 19..=24;

/// The visible patches of a colour checker in one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChartPatches {
    /// Pixel rectangle of each patch.
    pub rects: Vec<PatchRect>,
    /// Its chart id, 1–24 (row by row from dark skin).
    pub ids: Vec<u32>,
    /// Its reference linear sRGB under D65.
    pub srgb_d65: Vec<[f64; 3]>,
}

/// One patch as projected into a frame (from `NAME.truth.json`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchQuad {
    /// Chart id, 1–24.
    pub id: u32,
    /// Its four pixel corners, in order around the patch.
    pub corners: [[f64; 2]; 4],
    /// Its reference linear sRGB under D65.
    pub srgb_d65: [f64; 3],
}

/// Rec. 709 / sRGB luminance of linear RGB.
fn luminance(rgb: [f64; 3]) -> f64 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

impl ChartPatches {
    /// The patches from their projected quads (four pixel corners each, in order around the
    /// patch; `None` for a patch not fully in view): each becomes the largest square of whole
    /// pixels centred on the quad's centroid that stays inside 80 % of the quad's inscribed
    /// circle. Patches smaller than a pixel that way are left out.
    pub fn from_quads(quads: &[PatchQuad], width: usize, height: usize) -> ChartPatches {
        let mut out = ChartPatches::default();
        for &PatchQuad {
            id,
            corners: q,
            srgb_d65: srgb,
        } in quads
        {
            let c = [
                0.25 * q.iter().map(|p| p[0]).sum::<f64>(),
                0.25 * q.iter().map(|p| p[1]).sum::<f64>(),
            ];
            // Distance from the centroid to each edge's line: the inscribed radius of a convex quad.
            let r = (0..4)
                .map(|k| {
                    let (a, b) = (q[k], q[(k + 1) % 4]);
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    let len = (dx * dx + dy * dy).sqrt();
                    if len == 0.0 {
                        0.0
                    } else {
                        ((c[0] - a[0]) * dy - (c[1] - a[1]) * dx).abs() / len
                    }
                })
                .fold(f64::INFINITY, f64::min);
            let half = 0.8 * r / std::f64::consts::SQRT_2;
            // Pixels whose centres (x + 0.5) lie within centroid ± half.
            let x0 = (c[0] - half - 0.5).ceil().max(0.0);
            let x1 = (c[0] + half - 0.5).floor().min(width as f64 - 1.0);
            let y0 = (c[1] - half - 0.5).ceil().max(0.0);
            let y1 = (c[1] + half - 0.5).floor().min(height as f64 - 1.0);
            if !(x1 >= x0 && y1 >= y0) {
                continue;
            }
            out.rects.push(PatchRect {
                x: x0 as usize,
                y: y0 as usize,
                width: (x1 - x0) as usize + 1,
                height: (y1 - y0) as usize + 1,
            });
            out.ids.push(id);
            out.srgb_d65.push(srgb);
        }
        out
    }

    /// Indices of the visible grey patches.
    fn greys(&self) -> Vec<usize> {
        (0..self.ids.len())
            .filter(|&k| GREY_PATCH_IDS.contains(&self.ids[k]))
            .collect()
    }
}

fn no_greys() -> EvalError {
    EvalError::Empty("no grey patch of the colour checker is in view".into())
}

/// `checker_ciede2000_d65` of `image` (see the module doc).
pub fn checker_ciede2000_d65(image: &Image, chart: &ChartPatches) -> Result<f64, EvalError> {
    let means = patch_means(image, &chart.rects)?;
    let greys = chart.greys();
    if greys.is_empty() {
        return Err(no_greys());
    }
    let y_image: f64 = greys.iter().map(|&k| luminance(means[k])).sum();
    let y_ref: f64 = greys.iter().map(|&k| luminance(chart.srgb_d65[k])).sum();
    if !(y_image > 0.0 && y_image.is_finite()) {
        return Err(EvalError::InvalidParameter(format!(
            "the grey patches' luminance is {y_image}: nothing to normalise the exposure by"
        )));
    }
    let k = y_ref / y_image;
    let sum: f64 = means
        .iter()
        .zip(&chart.srgb_d65)
        .map(|(m, r)| ciede2000(linear_rgb_to_lab(m.map(|v| k * v)), linear_rgb_to_lab(*r)))
        .sum();
    Ok(sum / means.len() as f64)
}

/// `checker_grey_angular_error` of `image`, degrees (see the module doc).
pub fn checker_grey_angular_error(image: &Image, chart: &ChartPatches) -> Result<f64, EvalError> {
    let greys = chart.greys();
    if greys.is_empty() {
        return Err(no_greys());
    }
    let rects: Vec<PatchRect> = greys.iter().map(|&k| chart.rects[k]).collect();
    let mut sum = 0.0;
    for m in patch_means(image, &rects)? {
        sum += angular_error_deg(m, [1.0; 3])?;
    }
    Ok(sum / greys.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 24-patch chart image: patch k fills an 8×8 block with `colour(k)`.
    fn chart_image(colour: impl Fn(usize) -> [f64; 3]) -> (Image, ChartPatches) {
        let (w, h) = (6 * 8, 4 * 8);
        let mut rgb = vec![0.0f32; w * h * 3];
        let mut quads = Vec::new();
        let reference = |k: usize| {
            [
                0.05 + 0.035 * k as f64,
                0.4 - 0.012 * k as f64,
                0.1 + 0.02 * (k % 5) as f64,
            ]
        };
        for k in 0..24 {
            let (px, py) = ((k % 6) * 8, (k / 6) * 8);
            for y in py..py + 8 {
                for x in px..px + 8 {
                    let c = colour(k);
                    for ch in 0..3 {
                        rgb[(y * w + x) * 3 + ch] = c[ch] as f32;
                    }
                }
            }
            let (x0, y0, x1, y1) = (px as f64, py as f64, px as f64 + 8.0, py as f64 + 8.0);
            let srgb = if (18..24).contains(&k) {
                [0.9 - 0.15 * (k - 18) as f64; 3]
            } else {
                reference(k)
            };
            quads.push(PatchQuad {
                id: k as u32 + 1,
                corners: [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
                srgb_d65: srgb,
            });
        }
        let img = Image::from_interleaved_rgb(w, h, &rgb).expect("image");
        (img, ChartPatches::from_quads(&quads, w, h))
    }

    #[test]
    fn quads_become_rectangles_strictly_inside_their_patch() {
        let (_, chart) = chart_image(|_| [0.5; 3]);
        assert_eq!(chart.rects.len(), 24);
        for (k, r) in chart.rects.iter().enumerate() {
            // An 8-pixel square patch: inscribed radius 4, half side 0.8·4/√2 = 2.26 → 4×4 pixels.
            assert_eq!((r.width, r.height), (4, 4), "patch {k}");
            assert!(r.x >= (k % 6) * 8 && r.x + r.width <= (k % 6) * 8 + 8);
            assert!(r.y >= (k / 6) * 8 && r.y + r.height <= (k / 6) * 8 + 8);
        }
    }

    #[test]
    fn the_reference_colours_at_any_exposure_score_zero_and_a_cast_does_not() {
        let (_, chart) = chart_image(|_| [0.0; 3]);
        let srgb = chart.srgb_d65.clone();
        // Exactly the reference colours, at half the exposure: no error (but f32 pixel rounding).
        let (img, _) = chart_image(|k| srgb[k].map(|v| 0.5 * v));
        assert!(checker_ciede2000_d65(&img, &chart).expect("scores") < 1e-4);
        assert!(checker_grey_angular_error(&img, &chart).expect("scores") < 1e-3);
        // A blue-green cast (red halved): greys are off neutral by the angle between (0.5, 1, 1)
        // and (1, 1, 1), acos(2.5 / (1.5 √3)) = 15.79°, and the colours are off too.
        let (cast, _) = chart_image(|k| [0.5 * srgb[k][0], srgb[k][1], srgb[k][2]]);
        let psi = checker_grey_angular_error(&cast, &chart).expect("scores");
        let expect = (2.5 / (1.5 * 3f64.sqrt())).acos().to_degrees();
        assert!((psi - expect).abs() < 1e-4, "{psi} vs {expect}");
        assert!(checker_ciede2000_d65(&cast, &chart).expect("scores") > 5.0);
    }

    #[test]
    fn a_chart_without_grey_patches_or_with_black_greys_is_an_error() {
        let (img, mut chart) = chart_image(|_| [0.5; 3]);
        let keep: Vec<usize> = (0..18).collect();
        let only_colours = ChartPatches {
            rects: keep.iter().map(|&k| chart.rects[k]).collect(),
            ids: keep.iter().map(|&k| chart.ids[k]).collect(),
            srgb_d65: keep.iter().map(|&k| chart.srgb_d65[k]).collect(),
        };
        assert!(checker_ciede2000_d65(&img, &only_colours).is_err());
        assert!(checker_grey_angular_error(&img, &only_colours).is_err());
        let (black, _) = chart_image(|_| [0.0; 3]);
        assert!(checker_ciede2000_d65(&black, &chart).is_err());
        chart.rects[0].x = 1000;
        assert!(checker_ciede2000_d65(&img, &chart).is_err());
    }
}
