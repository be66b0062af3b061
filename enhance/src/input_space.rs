//! The values an algorithm works on. Published implementations of the dark-channel prior, UDCP,
//! CLAHE and grey world take the 8-bit image as stored (sRGB-encoded values / 255), and their
//! default parameters (ω = 0.95, t₀ = 0.1, clip limits) were chosen on such images; the image
//! formation model I = J·t + A·(1 − t) holds in linear radiance. [`InputSpace`] says which of
//! the two an algorithm sees: images stay linear in Turbid, and `Encoded` maps them through the
//! sRGB transfer curve before the algorithm and back after it.

use std::str::FromStr;

use turbid_core::Image;
use turbid_core::color::{srgb_decode, srgb_encode};

/// The values an algorithm works on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputSpace {
    /// Linear radiance, as the formation model holds it.
    Linear,
    /// sRGB-encoded values in [0, 1] (an 8-bit image / 255), as the published implementations
    /// take them; linear values above 1 are clipped, as a camera's encoder clips them.
    Encoded,
}

impl InputSpace {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Encoded => "encoded",
        }
    }

    /// The linear image `img` as the algorithm is to see it (R, G, B planes only).
    pub fn to_working(self, img: &Image) -> Image {
        self.map(img, srgb_encode)
    }

    /// An algorithm's output image back in linear values.
    pub fn to_linear(self, img: &Image) -> Image {
        self.map(img, srgb_decode)
    }

    fn map(self, img: &Image, f: fn(f32) -> f32) -> Image {
        let mut out = img.clone();
        if self == Self::Encoded {
            for c in ["R", "G", "B"] {
                if let Some(p) = out.plane_mut(c) {
                    p.iter_mut().for_each(|v| *v = f(*v));
                }
            }
        }
        out
    }
}

impl FromStr for InputSpace {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "linear" => Ok(Self::Linear),
            "encoded" => Ok(Self::Encoded),
            other => Err(format!("unknown input space '{other}' (encoded, linear)")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sRGB curve's published anchor points (IEC 61966-2-1): linear 0.0031308 ↔ 0.04045,
    /// 0.18 ↔ 0.4614, 1 ↔ 1; `Linear` is the identity and `Encoded` round-trips.
    #[test]
    fn encoded_space_follows_the_srgb_curve_and_round_trips() {
        let mut img = Image::new(4, 1, &["R", "G", "B"]);
        for c in 0..3 {
            img.plane_at_mut(c).copy_from_slice(&[0.0, 0.0031308, 0.18, 1.0]);
        }
        let enc = InputSpace::Encoded.to_working(&img);
        for (v, want) in enc.plane("G").unwrap().iter().zip([0.0, 0.04045, 0.4614, 1.0]) {
            assert!((v - want).abs() < 2e-4, "{v} vs {want}");
        }
        let back = InputSpace::Encoded.to_linear(&enc);
        for (a, b) in back.plane("B").unwrap().iter().zip(img.plane("B").unwrap()) {
            assert!((a - b).abs() < 1e-5);
        }
        assert_eq!(InputSpace::Linear.to_working(&img).plane("R"), img.plane("R"));
        assert!("sRGB".parse::<InputSpace>().unwrap_err().contains("encoded, linear"));
    }
}
