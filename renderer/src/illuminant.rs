//! Emission spectra of light sources: CIE D65, the CIE LED illuminants, black bodies (halogen).
//!
//! Sources: CIE S 014-2 / CIE 015:2018 (D65, 5 nm) and CIE 015:2018 Table 11 (LED-B1…LED-V2),
//! read from colour-science 0.4.7; committed in `renderer/data/` with their provenance.
//! Every emission spectrum is used *normalised*: scaled so that its luminance-weighted mean
//! ∫ȳS/∫ȳ is 1, so a light's power parameter alone sets its brightness and the spectrum only its colour.

use crate::spectrum::{PiecewiseLinear, Spectrum};

const D65_CSV: &str = include_str!("../data/cie_d65.csv");
const LED_CSV: &str = include_str!("../data/cie_led_illuminants.csv");

/// Names of the CIE LED illuminants, in the table's column order.
pub const LED_NAMES: [&str; 9] = [
    "led-b1", "led-b2", "led-b3", "led-b4", "led-b5", "led-bh1", "led-rgb1", "led-v1", "led-v2",
];

fn column(csv: &str, col: usize) -> Spectrum {
    let (mut w, mut v) = (Vec::new(), Vec::new());
    for r in crate::tables::rows(csv) {
        w.push(r[0] as f32);
        v.push(r[col] as f32);
    }
    Spectrum::Tabulated(PiecewiseLinear {
        wavelengths: w,
        values: v,
    })
}

/// CIE standard illuminant D65 (relative, 100 at 560 nm).
pub fn d65() -> Spectrum {
    column(D65_CSV, 1)
}

/// An emission spectrum by name: `d65`, `flat` (equal energy), `led-b1` … `led-v2` (CIE LED
/// illuminants), `halogen` (a 3200 K black body) or `blackbody-<kelvin>`; `None` for an unknown
/// name.
pub fn by_name(name: &str) -> Option<Spectrum> {
    let lower = name.to_ascii_lowercase();
    if lower == "d65" {
        return Some(d65());
    }
    if lower == "flat" {
        return Some(Spectrum::constant(1.0));
    }
    if lower == "halogen" {
        return Some(Spectrum::Blackbody { kelvin: 3200.0 });
    }
    if let Some(k) = lower.strip_prefix("blackbody-") {
        return k
            .parse::<f32>()
            .ok()
            .filter(|k| *k > 100.0 && *k < 100_000.0)
            .map(|kelvin| Spectrum::Blackbody { kelvin });
    }
    LED_NAMES
        .iter()
        .position(|n| *n == lower)
        .map(|i| column(LED_CSV, i + 1))
}

/// `spectrum` scaled so that its luminance-weighted mean is 1 (see the module doc).
pub fn normalized(spectrum: Spectrum) -> Spectrum {
    let m = spectrum.luminance_mean();
    match spectrum {
        Spectrum::Constant { .. } => Spectrum::constant(1.0),
        Spectrum::Tabulated(mut t) => {
            for v in &mut t.values {
                *v /= m;
            }
            Spectrum::Tabulated(t)
        }
        other => {
            // Tabulate at 1 nm so that any analytic spectrum can carry the scale.
            let w: Vec<f32> = (0..=((crate::spectrum::LAMBDA_MAX - crate::spectrum::LAMBDA_MIN) as usize))
                .map(|i| crate::spectrum::LAMBDA_MIN + i as f32)
                .collect();
            let v = w.iter().map(|&l| other.eval(l) / m).collect();
            Spectrum::Tabulated(PiecewiseLinear {
                wavelengths: w,
                values: v,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn chromaticity(s: &Spectrum) -> (f32, f32) {
        let mut xyz = Vec3::ZERO;
        let mut l = 360.0f32;
        while l <= 830.0 {
            xyz += crate::cie::xyz_bar(l) * s.eval(l);
            l += 1.0;
        }
        let t = xyz.x + xyz.y + xyz.z;
        (xyz.x / t, xyz.y / t)
    }

    #[test]
    fn d65_has_its_published_white_point() {
        let (x, y) = chromaticity(&d65());
        // CIE 015: D65 x = 0.31272, y = 0.32903.
        assert!((x - 0.31272).abs() < 5e-4 && (y - 0.32903).abs() < 5e-4, "{x} {y}");
        assert!((d65().eval(560.0) - 100.0).abs() < 1e-3);
    }

    #[test]
    fn led_b1_has_its_published_chromaticity() {
        // CIE 015:2018 Table 11: LED-B1 x = 0.4560, y = 0.4078.
        let (x, y) = chromaticity(&by_name("LED-B1").unwrap());
        assert!((x - 0.4560).abs() < 1e-3 && (y - 0.4078).abs() < 1e-3, "{x} {y}");
    }

    #[test]
    fn normalised_spectra_have_unit_luminance_and_unknown_names_are_none() {
        for n in ["d65", "halogen", "led-v2", "blackbody-5000"] {
            let s = normalized(by_name(n).unwrap());
            assert!((s.luminance_mean() - 1.0).abs() < 1e-4, "{n}");
        }
        assert!(by_name("sodium").is_none());
        assert!(by_name("blackbody-1").is_none());
    }
}
