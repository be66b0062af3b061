//! Range checks for every number read from a scene file, a dataset spec, a texture, an MTL or a
//! glTF file, and the limits that keep f32 geometry and radiance finite.
//!
//! Every check is written so that a NaN fails it: an [`Interval`] holds a value only if the value
//! is finite and each bound's comparison is true (`x.min(y) > 0` would let `[nan, 6]` through,
//! since `f32::min` ignores a NaN). The limits are stated in scenes/README.md ("Limits").

use std::fmt;

/// Largest coordinate of a point in a scene file (camera, lights, object centres, translations,
/// the sea surface), metres. f32 keeps a 1 mm step up to 16 km.
pub const MAX_COORDINATE_M: f64 = 1.0e4;
/// Largest size of a shape (sides, radii, heights, amplitudes), metres.
pub const MAX_SIZE_M: f64 = 1.0e4;
/// Smallest size of a shape, metres: below it a sphere's or an amphora's triangles degenerate.
pub const MIN_SIZE_M: f64 = 1.0e-5;
/// Largest object scale factor (`transform.scale`); the smallest is [`MIN_SCALE`].
pub const MAX_SCALE: f64 = 1.0e4;
/// Smallest object scale factor.
pub const MIN_SCALE: f64 = 1.0e-4;
/// Largest coordinate of any vertex after its object's transform, metres: the BVH builder needs
/// finite bounds with room for their surface areas (≈ 1e13 m², far from f32's 3e38).
pub const MAX_WORLD_COORDINATE_M: f64 = 1.0e6;
/// Largest light intensity (W/sr), irradiance (W/m²) or emitted radiance (W/(m² sr)): a sum of
/// 2²⁰ samples of 1/r² glow near such a lamp stays far from f32's 3e38.
pub const MAX_POWER: f64 = 1.0e9;
/// Largest |g| of a Henyey–Greenstein lobe: at |g| = 1 − 1e-7 its peak (1 + g)/(1 − g)² overflows
/// the f32 sums of a pixel.
pub const MAX_HG_G: f64 = 0.999;
/// Most `[[lights]]` in a scene.
pub const MAX_LIGHTS: usize = 1024;
/// Most `[[objects]]` in a scene.
pub const MAX_OBJECTS: usize = 100_000;
/// Most entries of a tabulated spectrum.
pub const MAX_SPECTRUM_ENTRIES: usize = 100_000;

/// An interval of allowed values; each end open or closed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
    lo_closed: bool,
    hi_closed: bool,
}

impl Interval {
    /// [lo, hi].
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: true,
            hi_closed: true,
        }
    }

    /// (lo, hi).
    pub const fn open(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: false,
            hi_closed: false,
        }
    }

    /// (lo, hi].
    pub const fn left_open(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: false,
            hi_closed: true,
        }
    }

    /// [lo, hi).
    pub const fn right_open(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: true,
            hi_closed: false,
        }
    }

    /// A coordinate: [−[`MAX_COORDINATE_M`], [`MAX_COORDINATE_M`]].
    pub const fn coordinate() -> Self {
        Self::closed(-MAX_COORDINATE_M, MAX_COORDINATE_M)
    }

    /// A size: [[`MIN_SIZE_M`], [`MAX_SIZE_M`]].
    pub const fn size() -> Self {
        Self::closed(MIN_SIZE_M, MAX_SIZE_M)
    }

    /// A power (intensity, irradiance, radiance): [0, [`MAX_POWER`]].
    pub const fn power() -> Self {
        Self::closed(0.0, MAX_POWER)
    }

    /// Whether `v` is finite and inside (false for a NaN).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_closed { v >= self.lo } else { v > self.lo };
        let below = if self.hi_closed { v <= self.hi } else { v < self.hi };
        v.is_finite() && above && below
    }

    /// `Ok` if `v` is inside.
    pub fn check(&self, v: f64) -> Result<(), OutOfRange> {
        if self.contains(v) {
            Ok(())
        } else {
            Err(OutOfRange {
                value: v,
                interval: *self,
                index: None,
            })
        }
    }

    /// `Ok` if every value is inside; the error names the first value outside by its index.
    pub fn check_all(&self, values: impl IntoIterator<Item = f64>) -> Result<(), OutOfRange> {
        for (i, v) in values.into_iter().enumerate() {
            self.check(v).map_err(|e| OutOfRange { index: Some(i), ..e })?;
        }
        Ok(())
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_closed { '[' } else { '(' },
            self.lo,
            self.hi,
            if self.hi_closed { ']' } else { ')' }
        )
    }
}

/// A value outside its [`Interval`] (or not finite).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub struct OutOfRange {
    /// The value.
    pub value: f64,
    /// Where it must lie.
    pub interval: Interval,
    /// Its position in a list, if it came from one.
    pub index: Option<usize>,
}

impl fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(i) = self.index {
            write!(f, "element {i}: ")?;
        }
        write!(f, "{} must be finite and lie in {}", self.value, self.interval)
    }
}

/// A slice of f32 as f64, for [`Interval::check_all`].
pub fn widen(values: &[f32]) -> impl Iterator<Item = f64> + '_ {
    values.iter().map(|&v| v as f64)
}

/// A list in a file longer or shorter than the list it was parsed into (serde fills a
/// `[f32; 3]` from the first three elements of a longer list and drops the rest).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LengthMismatch {
    /// The key, e.g. `camera.position` or `lights[1].position`.
    pub key: String,
    /// Elements in the file.
    pub given: usize,
    /// Elements the key takes.
    pub taken: usize,
}

/// Compares every list of the TOML `text` with the same key of `parsed` (what it was parsed into,
/// serialised back) and returns the first whose length differs. Keys whose value changes form
/// in parsing (a preset name that becomes a table) are skipped.
pub fn dropped_elements<T: serde::Serialize>(text: &str, parsed: &T) -> Option<LengthMismatch> {
    let given: toml::Table = toml::from_str(text).ok()?;
    let taken = serde_json::to_value(parsed).ok()?;
    compare_lengths(&toml::Value::Table(given), &taken, String::new())
}

fn compare_lengths(given: &toml::Value, taken: &serde_json::Value, key: String) -> Option<LengthMismatch> {
    let join = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match (given, taken) {
        (toml::Value::Table(g), serde_json::Value::Object(t)) => g
            .iter()
            .find_map(|(k, v)| t.get(k).and_then(|tv| compare_lengths(v, tv, join(k)))),
        (toml::Value::Array(g), serde_json::Value::Array(t)) => {
            if g.len() != t.len() {
                return Some(LengthMismatch {
                    key,
                    given: g.len(),
                    taken: t.len(),
                });
            }
            g.iter()
                .zip(t)
                .enumerate()
                .find_map(|(i, (gv, tv))| compare_lengths(gv, tv, format!("{key}[{i}]")))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_extra_element_is_found_with_its_key() {
        #[derive(serde::Serialize, serde::Deserialize)]
        struct Camera {
            position: [f32; 3],
        }
        #[derive(serde::Serialize, serde::Deserialize)]
        struct Scene {
            camera: Camera,
            lights: Vec<Camera>,
        }
        let text = "[camera]\nposition = [0, 1, 2]\n[[lights]]\nposition = [0, 1, 2]\n[[lights]]\nposition = [0, -2, 1.5, 99]\n";
        let parsed: Scene = toml::from_str(text).unwrap();
        assert_eq!(
            dropped_elements(text, &parsed),
            Some(LengthMismatch {
                key: "lights[1].position".into(),
                given: 4,
                taken: 3
            })
        );
        let good = "lights = []\n[camera]\nposition = [0, 1, 2]\n";
        let parsed: Scene = toml::from_str(good).unwrap();
        assert_eq!(dropped_elements(good, &parsed), None);
    }

    #[test]
    fn nan_and_infinities_fail_every_interval() {
        for i in [
            Interval::closed(-1.0, 1.0),
            Interval::open(-1.0, 1.0),
            Interval::left_open(f64::NEG_INFINITY, f64::INFINITY),
            Interval::right_open(0.0, f64::INFINITY),
            Interval::coordinate(),
            Interval::size(),
            Interval::power(),
        ] {
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert!(!i.contains(v), "{i} holds {v}");
                assert!(i.check(v).is_err());
            }
        }
    }

    #[test]
    fn ends_are_open_or_closed_as_asked() {
        assert!(Interval::closed(0.0, 1.0).contains(0.0));
        assert!(Interval::closed(0.0, 1.0).contains(1.0));
        assert!(!Interval::open(0.0, 1.0).contains(0.0));
        assert!(!Interval::open(0.0, 1.0).contains(1.0));
        assert!(!Interval::left_open(0.0, 1.0).contains(0.0));
        assert!(Interval::left_open(0.0, 1.0).contains(1.0));
        assert!(Interval::right_open(0.0, 1.0).contains(0.0));
        assert!(!Interval::right_open(0.0, 1.0).contains(1.0));
    }

    #[test]
    fn check_all_names_the_first_bad_element() {
        let e = Interval::size().check_all(widen(&[6.0, f32::NAN, -1.0])).unwrap_err();
        assert_eq!(e.index, Some(1));
        assert!(e.value.is_nan());
        assert_eq!(
            e.to_string(),
            "element 1: NaN must be finite and lie in [0.00001, 10000]"
        );
    }
}
