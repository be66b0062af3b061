//! Reflectance textures: constant colours, image textures, a checkerboard, the procedural
//! sand-and-rock albedo of the seafloor, and the measured ColorChecker chart. RGB values are
//! linear-sRGB reflectances in [0, 1], lifted to spectra by [`crate::rgb_spectrum`]; the chart is
//! spectral throughout.

use glam::{Vec2, Vec3};

use crate::color_checker::ColorChecker;
use crate::noise::fbm;
use crate::rgb_spectrum::RgbBasis;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

/// A reflectance texture. A closed list, matched per hit.
#[derive(Clone, Debug)]
pub enum Texture {
    /// One colour everywhere.
    Constant(Vec3),
    /// A bitmap in linear sRGB, bilinearly filtered, repeating.
    Image(ImageTexture),
    /// Alternating squares in texture space, `squares` per unit of uv.
    Checkerboard {
        /// Colour of the (0, 0) square.
        a: Vec3,
        /// The other colour.
        b: Vec3,
        /// Squares per uv unit.
        squares: f32,
    },
    /// Procedural seafloor: sand and rock mixed by fBm noise of the world position.
    Seafloor {
        /// Sand colour.
        sand: Vec3,
        /// Rock colour.
        rock: Vec3,
        /// Feature size, metres.
        scale: f32,
        /// Noise seed.
        seed: u32,
    },
    /// The ColorChecker chart's measured spectral reflectances ([`crate::color_checker`]).
    ColorChecker,
}

/// A bitmap texture.
#[derive(Clone, Debug)]
pub struct ImageTexture {
    /// Width in texels.
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// Row-major texels, row 0 at the top (v = 1), linear sRGB.
    pub texels: Vec<Vec3>,
}

impl ImageTexture {
    /// Bilinear lookup with repeat wrapping; uv (0, 0) is the image's bottom-left (OBJ/glTF flip v as needed).
    pub fn lookup(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width, self.height);
        // Texel-centre coordinates: x in [−0.5, w − 0.5], so the left texel is in [−1, w − 1].
        let x = uv.x.rem_euclid(1.0) * w as f32 - 0.5;
        let y = (1.0 - uv.y.rem_euclid(1.0)) * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        // Repeat wrapping of the two columns and rows (also safe for non-finite uv).
        let wrap = |i: f32, n: usize| -> (usize, usize) {
            let i = if i >= 0.0 { (i as usize).min(n - 1) } else { n - 1 };
            (i, if i + 1 == n { 0 } else { i + 1 })
        };
        let ((xa, xb), (ya, yb)) = (wrap(x0, w), wrap(y0, h));
        let (row_a, row_b) = (ya * w, yb * w);
        let t = &self.texels;
        let top = t[row_a + xa].lerp(t[row_a + xb], fx);
        let bottom = t[row_b + xa].lerp(t[row_b + xb], fx);
        top.lerp(bottom, fy)
    }
}

impl Texture {
    /// The reflectance at texture coordinates `uv` and world position `p`.
    #[inline]
    pub fn eval(&self, uv: Vec2, p: Vec3) -> Vec3 {
        match self {
            Texture::Constant(c) => *c,
            Texture::Image(img) => img.lookup(uv),
            Texture::Checkerboard { a, b, squares } => {
                let s = (uv * *squares).floor();
                if (s.x + s.y) as i64 % 2 == 0 { *a } else { *b }
            }
            Texture::Seafloor {
                sand,
                rock,
                scale,
                seed,
            } => {
                let q = Vec2::new(p.x, p.y) / *scale;
                let m = (fbm(q, 5, *seed) * 2.5 + 0.1).clamp(0.0, 1.0);
                let grain = 1.0 + 0.25 * fbm(q * 9.0, 3, seed.wrapping_add(1));
                (sand.lerp(*rock, m) * grain).clamp(Vec3::ZERO, Vec3::ONE)
            }
            Texture::ColorChecker => ColorChecker::get().srgb_at(uv),
        }
    }

    /// The reflectance spectrum at the path's wavelengths: measured spectra where the texture has
    /// them, otherwise the linear-sRGB value lifted by the path's basis.
    #[inline]
    pub fn reflectance(&self, uv: Vec2, p: Vec3, basis: &RgbBasis, wl: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Texture::ColorChecker => ColorChecker::get().sample(uv, wl),
            _ => basis.reflectance(self.eval(uv, p)),
        }
    }

    /// [`Self::reflectance`] at a point where the texture's value `rgb` = [`Self::eval`] is known
    /// already (the same spectrum, without a second lookup).
    #[inline]
    pub fn reflectance_given(&self, rgb: Vec3, uv: Vec2, basis: &RgbBasis, wl: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Texture::ColorChecker => ColorChecker::get().sample(uv, wl),
            _ => basis.reflectance(rgb),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bilinear repeat lookup written out texel by texel with Euclidean remainders.
    fn reference_lookup(img: &ImageTexture, uv: Vec2) -> Vec3 {
        let x = uv.x.rem_euclid(1.0) * img.width as f32 - 0.5;
        let y = (1.0 - uv.y.rem_euclid(1.0)) * img.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |xi: f32, yi: f32| {
            let xi = (xi as i64).rem_euclid(img.width as i64) as usize;
            let yi = (yi as i64).rem_euclid(img.height as i64) as usize;
            img.texels[yi * img.width + xi]
        };
        let top = at(x0, y0).lerp(at(x0 + 1.0, y0), fx);
        let bottom = at(x0, y0 + 1.0).lerp(at(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy)
    }

    #[test]
    fn image_lookups_filter_and_repeat() {
        let (width, height) = (5, 3);
        let texels = (0..width * height)
            .map(|i| Vec3::new(i as f32, (i * i % 7) as f32, 1.0 / (1 + i) as f32))
            .collect();
        let img = ImageTexture { width, height, texels };
        let mut s = crate::rng::Sampler::new(9, 0, 0);
        for _ in 0..20_000 {
            let uv = Vec2::new(s.next_f32() * 6.0 - 3.0, s.next_f32() * 6.0 - 3.0);
            assert_eq!(img.lookup(uv), reference_lookup(&img, uv), "{uv}");
        }
        // Texel centres return the texel; edges blend with the wrapped neighbour.
        let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-5;
        assert!(close(
            img.lookup(Vec2::new(0.5 / 5.0, 1.0 - 0.5 / 3.0)),
            Vec3::new(0.0, 0.0, 1.0)
        ));
        assert!(close(
            img.lookup(Vec2::new(0.0, 1.0 - 0.5 / 3.0)),
            0.5 * (img.texels[0] + img.texels[4])
        ));
    }
}
