//! Scene inputs users bring from other tools: a light's spectrum as a measured table or as an
//! equal-energy `"flat"` spectrum (normalised as the named ones are), and the sea surface's
//! refractive index.

use std::path::Path;

use turbid_core::refractive_index::{AIR_INDEX, water_quan_fry};
use turbid_render::build::{build_scene, parse_description};
use turbid_render::cie;
use turbid_render::light::Light;
use turbid_render::scene::Scene;
use turbid_render::spectrum::Spectrum;

fn scene(extra: &str) -> Result<Scene, String> {
    let text = format!(
        r#"
[render]
resolution = [8, 6]
[camera]
position = [0.0, 0.0, 1.0]
look_at = [0.0, 1.0, 0.0]
fov_deg = 60.0
[water]
absorption = 0.1
scattering = 0.1
surface_z = 3.0
[[objects]]
shape = {{ type = "rectangle", center = [0.0, 0.0, 0.0], size = [4.0, 4.0] }}
{extra}
"#
    );
    let path = Path::new("inputs.toml");
    let desc = parse_description(&text, path).map_err(|e| e.to_string())?;
    build_scene(&desc, path).map_err(|e| e.to_string())
}

fn light_spectrum(spectrum: &str) -> Result<Spectrum, String> {
    let s = scene(&format!(
        "[[lights]]\ntype = \"point\"\nposition = [0.0, 0.5, 1.0]\nintensity = 2.0\nspectrum = {spectrum}\n"
    ))?;
    match &s.lights[0] {
        Light::Point { spectrum, .. } => Ok(spectrum.clone()),
        other => panic!("not a point light: {other:?}"),
    }
}

/// ∫ȳ S / ∫ȳ over 380–720 nm at 1 nm, the normalisation every emission spectrum gets.
fn luminance_weighted_mean(s: &Spectrum) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for l in 380..=720 {
        let y = cie::xyz_bar(l as f32).y as f64;
        num += y * s.eval(l as f32) as f64;
        den += y;
    }
    num / den
}

/// An equal-energy spectrum normalised to a luminance-weighted mean of 1 is 1 everywhere, named
/// or as a two-point table.
#[test]
fn a_flat_spectrum_is_one_at_every_wavelength() {
    for spec in ["\"flat\"", "{ wavelengths = [380.0, 720.0], values = [3.0, 3.0] }"] {
        let s = light_spectrum(spec).expect("builds");
        for l in [380.0, 455.0, 550.0, 633.0, 720.0] {
            assert!((s.eval(l) - 1.0).abs() < 1e-5, "{spec} at {l} nm: {}", s.eval(l));
        }
    }
}

/// A measured LED-like table keeps its shape and is scaled to a luminance-weighted mean of 1.
#[test]
fn a_tabulated_spectrum_keeps_its_shape_and_is_normalised() {
    let table = "{ wavelengths = [400.0, 450.0, 500.0, 600.0, 700.0], values = [0.1, 2.0, 0.6, 0.9, 0.2] }";
    let s = light_spectrum(table).expect("builds");
    assert!(
        (luminance_weighted_mean(&s) - 1.0).abs() < 2e-3,
        "{}",
        luminance_weighted_mean(&s)
    );
    // Ratios between table points are those of the table.
    let ratio = s.eval(450.0) / s.eval(600.0);
    assert!((ratio - 2.0 / 0.9).abs() < 1e-4, "{ratio}");
    // Linear between points: halfway from 500 to 600 nm.
    let mid = s.eval(550.0) / s.eval(600.0);
    assert!((mid - 0.75 / 0.9).abs() < 1e-4, "{mid}");
}

#[test]
fn bad_spectra_name_the_key() {
    let cases = [
        ("\"no-such-led\"", "lights[0].spectrum", "flat"),
        (
            "{ wavelengths = [500.0, 450.0], values = [1.0, 1.0] }",
            "lights[0].spectrum",
            "increasing",
        ),
        (
            "{ wavelengths = [450.0, 500.0], values = [1.0, -1.0] }",
            "lights[0].spectrum.values",
            "non-negative",
        ),
        (
            "{ wavelengths = [450.0, 500.0], values = [1.0, nan] }",
            "lights[0].spectrum",
            "",
        ),
        (
            "{ wavelengths = [450.0, 500.0], values = [0.0, 0.0] }",
            "lights[0].spectrum",
            "no visible power",
        ),
        (
            "{ wavelengths = [450.0, 500.0], values = [1.0] }",
            "lights[0].spectrum",
            "",
        ),
    ];
    for (spec, key, words) in cases {
        let e = light_spectrum(spec).expect_err(spec);
        assert!(e.contains(key) && e.contains(words), "{spec}: {e}");
    }
}

fn surface_index(extra: &str) -> Result<f32, String> {
    let s = scene(&format!("[sun]\nelevation_deg = 40.0\n[surface]\n{extra}"))?;
    Ok(s.sun_sky.expect("a sun").index.relative(550.0))
}

/// The surface's index: sea water by default (Quan & Fry at 15 °C, 35 PSU), a constant, or
/// fresh water from temperature and salinity.
#[test]
fn the_sea_surfaces_index_is_settable() {
    let sea = water_quan_fry(550.0, 15.0, 35.0) / AIR_INDEX;
    assert!((surface_index("").expect("default") as f64 - sea).abs() < 1e-6);
    let constant = surface_index("water_index = { model = \"constant\", n = 1.5 }").expect("constant");
    assert!((constant as f64 - 1.5 / AIR_INDEX).abs() < 1e-6, "{constant}");
    let fresh = surface_index("water_index = { model = \"water\", temperature_c = 4.0, salinity_psu = 0.0 }")
        .expect("fresh water");
    assert!((fresh as f64 - water_quan_fry(550.0, 4.0, 0.0) / AIR_INDEX).abs() < 1e-6);
    assert!(
        fresh < surface_index("").expect("default"),
        "fresh water refracts less than sea water"
    );
    for bad in [
        "water_index = { model = \"constant\", n = 0.9 }",
        "water_index = { model = \"constant\", n = nan }",
        "water_index = { model = \"water\", temperature_c = 90.0, salinity_psu = 0.0 }",
        "water_index = { model = \"air\" }",
    ] {
        let e = surface_index(bad).expect_err(bad);
        assert!(e.contains("surface.water_index"), "{bad}: {e}");
    }
}
