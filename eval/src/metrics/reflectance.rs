//! Scores against the reflectance: what colour-restoration methods (Sea-thru and the like) aim
//! at is the surface's colour under a white, uniform illuminant, which is the frame's `albedo`
//! layer (ρ in linear sRGB). An enhanced image carries an unknown exposure, so it is compared
//! after the one scalar k that minimises Σ (k·Î − ρ)² over the surface pixels, as the colour
//! checker's scores normalise theirs; pixels without a surface do not count.

use turbid_core::Image;

use crate::EvalError;

/// The surface pixels of `image` times the least-squares exposure k and of `reflectance`, each
/// as a 1 × N image, for the full-reference metrics.
pub fn exposed_surface_pixels(image: &Image, reflectance: &Image, mask: &[bool]) -> Result<(Image, Image), EvalError> {
    super::check_same_size(image, reflectance, "reflectance")?;
    let a = super::rgb_planes(image, super::Encoding::Linear, "reflectance test")?;
    let b = super::rgb_planes(reflectance, super::Encoding::Linear, "reflectance reference")?;
    if mask.len() != image.pixel_count() {
        return Err(EvalError::SizeMismatch(format!(
            "reflectance: mask of {} for {} pixels",
            mask.len(),
            image.pixel_count()
        )));
    }
    let pixels: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    if pixels.is_empty() {
        return Err(EvalError::Empty("reflectance: no surface pixel".into()));
    }
    let (mut ab, mut aa) = (0.0, 0.0);
    for &i in &pixels {
        for c in 0..3 {
            ab += a[c][i] * b[c][i];
            aa += a[c][i] * a[c][i];
        }
    }
    if !(aa > 0.0 && ab.is_finite()) {
        return Err(EvalError::InvalidParameter(
            "reflectance: the image is black over the surface".into(),
        ));
    }
    let k = ab / aa;
    let row = |planes: &[Vec<f64>; 3], scale: f64| {
        let mut img = Image::new(pixels.len(), 1, &["R", "G", "B"]);
        for (c, plane) in planes.iter().enumerate() {
            for (j, &i) in pixels.iter().enumerate() {
                img.plane_at_mut(c)[j] = (scale * plane[i]) as f32;
            }
        }
        img
    };
    Ok((row(&a, k), row(&b, 1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An image equal to ρ up to an exposure comes back equal to ρ; pixels outside the mask are
    /// dropped whatever they hold.
    #[test]
    fn the_exposure_is_removed_and_only_surface_pixels_count() {
        let mut rho = Image::new(3, 1, &["R", "G", "B"]);
        let mut img = rho.clone();
        for c in 0..3 {
            rho.plane_at_mut(c).copy_from_slice(&[0.2, 0.5, 0.0]);
            img.plane_at_mut(c).copy_from_slice(&[0.8, 2.0, 7.0]);
        }
        let (a, b) = exposed_surface_pixels(&img, &rho, &[true, true, false]).unwrap();
        assert_eq!(a.width(), 2);
        for c in 0..3 {
            for (x, y) in a.plane_at(c).iter().zip(b.plane_at(c)) {
                assert!((x - y).abs() < 1e-6, "{x} vs {y}");
            }
        }
        assert!(exposed_surface_pixels(&img, &rho, &[false; 3]).is_err());
    }
}
