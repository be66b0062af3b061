//! Detection of the coded (ChArUco-like) board [`CharucoBoard`]: markers first, then the
//! chessboard corners they identify, so a partial view (the board cut by the image border,
//! occluded, or fading into turbid water) still gives identified corners.
//!
//! 1. **Marker candidates**: the dark mask of [`crate::circles`]' step 1 (local-mean threshold)
//!    on the stretched image, at two scales of the local mean (a sixth and a fifteenth of the
//!    image); 4-connected dark components clear of the image border. The marker's black border
//!    and its dark bits form one component, separated from the dark squares by the light margin
//!    of its square. The convex hull of a component's pixel corners gives a quadrilateral (the
//!    hull vertex farthest from the centroid, the vertex farthest from that, and the vertices
//!    farthest from that diagonal on either side); the component is a candidate when the
//!    quadrilateral covers its hull (area ratio > 0.8: a hull of pixel corners has staircase
//!    margins) and the component fills ≥ 40 % of it.
//! 2. **Decoding**: the homography of the quadrilateral from the marker's (n + 2) × (n + 2)
//!    cell grid (n × n bits of the board's [`Dictionary`] and a border of one cell) samples each
//!    cell at 3 × 3 points of its central half. The dark level is the median of the 4 (n + 1)
//!    border cells, the light level the median of the k lightest bit cells, k the fewest light
//!    bits of a code of the dictionary (5 for Turbid's); the threshold lies halfway. At least
//!    nine tenths of the border cells (18 of 20 for n = 4) must be dark, the contrast must pass
//!    the detector's threshold, and the n² bits, read in each of the four cyclic orders of the
//!    quadrilateral, must lie within ⌊(d − 1) / 2⌋ bits of a code of the dictionary, d its least
//!    distance under rotations (2 bits of Turbid's, d = 5; 1 of OpenCV's DICT_4X4_50, 3 of
//!    DICT_5X5_100): at most one code and one rotation can match. An id decoded twice is dropped
//!    (both copies), as are ids beyond the board's markers.
//! 3. **Corner interpolation**: each inner corner touches two light squares; where at least one
//!    of their markers was decoded, the homography from those markers' corners (board → image,
//!    a local homography, so lens distortion and refraction hardly matter) predicts the corner.
//! 4. **Subpixel**: the saddle-point fit of [`crate::detect`] on the image smoothed by
//!    σ = 0.7 px and flat-fielded (divided by its smoothed upper envelope over ± one square: a
//!    point light's illumination gradient would otherwise move the saddles by ~0.1 px), in a window that stays within the markers' black borders (2 margins less
//!    1.5 px, at least 3 px).
//!    The neighbourhood of an inner corner — two dark squares and, diagonally opposite, the
//!    corners of two markers at the same margin — is point-symmetric about the corner, so the
//!    fit's fixed point is the corner.
//! 5. **Verification**: the refined corner must stay within a quarter square of the
//!    prediction, and the two dark squares' centres must be darker than the markers' light
//!    level by the contrast threshold; otherwise the corner is left out (not guessed). The view
//!    fails when no marker decodes or fewer than 4 corners remain.

use glam::{DVec2, DVec3};
use turbid_core::Image;

use crate::View;
use crate::circles::{components_with_pixels, dark_mask};
use crate::detect::{
    DetectOptions, DetectionFailure, Normalised, apply, convex_hull, normalise, quad_area, refine_corner,
};
use crate::target::{CharucoBoard, Dictionary};
use crate::zhang::homography;

/// A decoded marker.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectedMarker {
    /// Its id.
    pub id: usize,
    /// Its outer corners in the image (top-left, top-right, bottom-right, bottom-left on the
    /// board), pixels; accurate to about half a pixel (the corners of the board are refined).
    pub corners: [DVec2; 4],
    /// Bits that differed from the code (corrected).
    pub corrected_bits: u32,
}

/// A detection of a coded board: identified corners and the markers that identified them.
#[derive(Clone, Debug, PartialEq)]
pub struct CharucoDetection {
    /// (corner id, pixel) of every corner found, by increasing id.
    pub corners: Vec<(usize, DVec2)>,
    /// The decoded markers.
    pub markers: Vec<DetectedMarker>,
}

impl CharucoDetection {
    /// The view of the corners found: their board points and pixels.
    pub fn view(&self, board: &CharucoBoard) -> View {
        View::new(
            self.corners.iter().map(|(id, _)| board.corner_point(*id)).collect(),
            self.corners.iter().map(|(_, p)| *p).collect(),
        )
    }
}

fn hamming(a: u64, b: u64) -> u32 {
    (a ^ b).count_ones()
}

/// The quadrilateral of a convex outline: the hull vertex farthest from the centroid, the
/// vertex farthest from it (the diagonal), and on each side of that diagonal the vertex
/// farthest from it; with the outline's own area.
fn outline_quad(hull: &[DVec2]) -> Option<([DVec2; 4], f64)> {
    if hull.len() < 4 {
        return None;
    }
    let c = hull.iter().fold(DVec2::ZERO, |a, p| a + *p) / hull.len() as f64;
    let far = |from: DVec2| {
        hull.iter()
            .copied()
            .max_by(|a, b| (*a - from).length_squared().total_cmp(&(*b - from).length_squared()))
    };
    let p0 = far(c)?;
    let p2 = far(p0)?;
    let side = |p: DVec2| (p2 - p0).perp_dot(p - p0);
    let p1 = hull.iter().copied().max_by(|a, b| side(*a).total_cmp(&side(*b)))?;
    let p3 = hull.iter().copied().min_by(|a, b| side(*a).total_cmp(&side(*b)))?;
    if !(side(p1) > 0.0 && side(p3) < 0.0) {
        return None;
    }
    let q = [p0, p1, p2, p3];
    Some((q, quad_area(&q).abs()))
}

/// Decodes a quadrilateral (positive area, any starting corner) as a marker of `dictionary`.
fn decode(
    img: &crate::detect::Gray,
    quad: &[DVec2; 4],
    threshold_contrast: f64,
    dictionary: Dictionary,
) -> Option<(DetectedMarker, f64)> {
    let n = dictionary.marker_bits();
    let g = n + 2;
    let side = g as f64;
    let cells = [
        DVec2::new(0.0, 0.0),
        DVec2::new(side, 0.0),
        DVec2::new(side, side),
        DVec2::new(0.0, side),
    ];
    for rot in 0..4 {
        let q: Vec<DVec2> = (0..4).map(|k| quad[(k + rot) % 4]).collect();
        let hm = homography(&cells, &q).ok()?;
        let mut value = vec![vec![0.0f64; g]; g];
        for (cv, row) in value.iter_mut().enumerate() {
            for (cu, v) in row.iter_mut().enumerate() {
                let mut acc = 0.0;
                for sy in 0..3 {
                    for sx in 0..3 {
                        let p = DVec2::new(cu as f64 + 0.25 + 0.25 * sx as f64, cv as f64 + 0.25 + 0.25 * sy as f64);
                        acc += img.sample(apply(&hm, p));
                    }
                }
                *v = acc / 9.0;
            }
        }
        let mut border: Vec<f64> = Vec::new();
        let mut inner: Vec<f64> = Vec::new();
        for (cv, row) in value.iter().enumerate() {
            for (cu, v) in row.iter().enumerate() {
                if cu == 0 || cv == 0 || cu == g - 1 || cv == g - 1 {
                    border.push(*v);
                } else {
                    inner.push(*v);
                }
            }
        }
        border.sort_by(f64::total_cmp);
        let mut sorted_inner = inner.clone();
        sorted_inner.sort_by(f64::total_cmp);
        let dark = border[border.len() / 2];
        // The median of the k lightest, k the fewest light bits of a code.
        let k = (dictionary.min_light_bits() as usize).clamp(1, sorted_inner.len());
        let light = sorted_inner[sorted_inner.len() - 1 - k / 2];
        let contrast = light - dark;
        if !(contrast > threshold_contrast) {
            return None;
        }
        let t = 0.5 * (dark + light);
        if border.iter().filter(|v| **v < t).count() < border.len() - border.len() / 10 {
            return None;
        }
        let mut code = 0u64;
        for (k, v) in inner.iter().enumerate() {
            if *v > t {
                code |= 1 << k;
            }
        }
        if let Some((id, d)) = dictionary
            .codes()
            .iter()
            .enumerate()
            .map(|(id, c)| (id, hamming(*c, code)))
            .min_by_key(|x| x.1)
            && d <= dictionary.correctable_bits()
        {
            return Some((
                DetectedMarker {
                    id,
                    corners: [q[0], q[1], q[2], q[3]],
                    corrected_bits: d,
                },
                light,
            ));
        }
    }
    None
}

/// Detects the coded board `board` in `image` (see the module doc).
pub fn detect_charuco(
    image: &Image,
    board: &CharucoBoard,
    options: &DetectOptions,
) -> Result<CharucoDetection, DetectionFailure> {
    let Normalised { img, fine, noise } = normalise(image)?;
    let (w, h) = (img.width, img.height);
    let threshold = (options.min_contrast_sigma * noise).max(options.min_contrast_fraction);
    // A cell's mean (9 bilinear samples of the σ = 0.8 px smoothed image) has about a fifth of
    // the pixel noise.
    let cell_threshold = (options.min_contrast_sigma * 0.2 * noise).max(options.min_contrast_fraction);
    // 1. Candidates.
    let s = img.blurred(0.7);
    // White noise of σ falls to σ / (2√π σ_b) ≈ 0.4 σ under the blur of σ_b = 0.7 px.
    let mut candidates = 0;
    let mut found: Vec<(DetectedMarker, f64)> = Vec::new();
    // Two scales of the local mean: a sixth of the image, and about a marker at 1/15.
    let blobs: Vec<_> = [1.0 / 12.0, 1.0 / 30.0]
        .iter()
        .flat_map(|f| components_with_pixels(&dark_mask(&s, 0.4 * noise, 0.03, *f), w, h))
        .collect();
    for (blob, pixels) in blobs {
        if blob.touches_border || blob.area < 36.0 || blob.area > 0.25 * (w * h) as f64 {
            continue;
        }
        let pts: Vec<DVec2> = pixels
            .iter()
            .flat_map(|&(x, y)| {
                let (x, y) = (x as f64, y as f64);
                [
                    DVec2::new(x, y),
                    DVec2::new(x + 1.0, y),
                    DVec2::new(x, y + 1.0),
                    DVec2::new(x + 1.0, y + 1.0),
                ]
            })
            .collect();
        let hull = convex_hull(&pts);
        let hull_area = 0.5
            * (0..hull.len())
                .map(|i| hull[i].perp_dot(hull[(i + 1) % hull.len()]))
                .sum::<f64>();
        let Some((mut quad, area)) = outline_quad(&hull) else {
            continue;
        };
        if !(area > 0.8 * hull_area.abs() && blob.area > 0.4 * area) {
            continue;
        }
        if quad_area(&quad) < 0.0 {
            quad.reverse();
        }
        candidates += 1;
        // 2. Decode on the lightly smoothed image.
        if let Some(m) = decode(&fine, &quad, cell_threshold, board.dictionary)
            && !found
                .iter()
                .any(|f| f.0.id == m.0.id && (f.0.corners[0] - m.0.corners[0]).length() < 3.0)
        {
            found.push(m);
        }
    }
    let ids: Vec<usize> = found.iter().map(|m| m.0.id).collect();
    found.retain(|m| ids.iter().filter(|i| **i == m.0.id).count() == 1 && m.0.id < board.marker_count());
    if found.is_empty() {
        return Err(DetectionFailure::NoMarkers { candidates });
    }
    found.sort_by_key(|m| m.0.id);
    let placements = board.markers();
    // 3–5. Corners.
    // Flat field: a point light makes the illumination E vary across the board, and the odd
    // part of E(x) ρ(x) around a corner moves the saddle (0.1 px for a 6 % change per square).
    // E is estimated as the upper envelope — a max filter over ± one square, which always
    // reaches a light part of the board — smoothed by a box of the same size, and divided out.
    let square_px = {
        let mut sides: Vec<f64> = found
            .iter()
            .map(|m| {
                0.25 * (0..4)
                    .map(|k| (m.0.corners[(k + 1) % 4] - m.0.corners[k]).length())
                    .sum::<f64>()
            })
            .collect();
        sides.sort_by(f64::total_cmp);
        sides[sides.len() / 2] * board.square_m / board.marker_m
    };
    let sr = crate::detect::flat_field(&img.blurred(0.7), square_px.round().max(2.0) as usize);
    let cols = board.corner_cols();
    let sq = board.square_m;
    let mut corners = Vec::new();
    for id in 0..board.corner_count() {
        let (i, j) = (id % cols, id / cols);
        // The two light squares at this corner, and their markers if decoded.
        let mut src: Vec<DVec2> = Vec::new();
        let mut dst: Vec<DVec2> = Vec::new();
        let mut light = f64::INFINITY;
        for (a, b) in [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)] {
            if board.is_dark_square(a, b) {
                continue;
            }
            let marker_id = (b * board.squares_x + a) / 2;
            if let Some((m, l)) = found.iter().find(|m| m.0.id == marker_id) {
                src.extend(placements[marker_id].corners.iter().map(|c| c.truncate()));
                dst.extend(m.corners);
                light = light.min(*l);
            }
        }
        if src.is_empty() {
            continue;
        }
        let Ok(hm) = homography(&src, &dst) else {
            continue;
        };
        let board_pt = board.corner_point(id).truncate();
        let pred = apply(&hm, board_pt);
        let square_px = [DVec2::X, DVec2::Y]
            .iter()
            .map(|d| (apply(&hm, board_pt + sq * *d) - pred).length())
            .fold(f64::INFINITY, f64::min);
        if !(pred.x > 2.0 && pred.y > 2.0 && pred.x < w as f64 - 2.0 && pred.y < h as f64 - 2.0) {
            continue;
        }
        // The light margin between the corner and the markers' borders, pixels: the window of
        // the saddle fit stays inside it, where the neighbourhood is a plain X-junction.
        let margin_px = 0.5 * (board.square_m - board.marker_m) / board.square_m * square_px;
        // Out to the markers' black borders (one cell = one margin wide for the usual 3:4 marker)
        // both light quadrants look alike, so the window may reach 2 margins less the blur.
        let half = options
            .subpixel_half_window
            .min((2.0 * margin_px - 1.5).floor().max(3.0) as usize);
        let Some(q) = refine_corner(&sr, pred, half) else {
            continue;
        };
        if (q - pred).length() > 0.25 * square_px {
            continue;
        }
        // The dark squares' centres.
        let dark: Vec<f64> = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
            .iter()
            .filter(|(a, b)| board.is_dark_square(*a, *b))
            .map(|(a, b)| fine.sample(apply(&hm, DVec2::new((*a as f64 + 0.5) * sq, (*b as f64 + 0.5) * sq))))
            .collect();
        if dark.iter().any(|d| !(light - d > threshold)) {
            continue;
        }
        corners.push((id, q));
    }
    if corners.len() < 4 {
        return Err(DetectionFailure::TooFewCorners {
            found: corners.len(),
            need: 4,
        });
    }
    Ok(CharucoDetection {
        corners,
        markers: found.into_iter().map(|m| m.0).collect(),
    })
}

/// The board points of detected corner ids.
pub fn corner_points(board: &CharucoBoard, ids: &[usize]) -> Vec<DVec3> {
    ids.iter().map(|id| board.corner_point(*id)).collect()
}
