//! The `[water]` scene keys: presets (string shorthand and `preset =`), constituents, explicit
//! spectra, and the errors for nonsense.

use std::path::Path;

use turbid_render::RenderError;
use turbid_render::build::{build_scene, parse_description};
use turbid_render::phase::PhaseFunction;
use turbid_render::spectrum::SampledWavelengths;

const HEAD: &str = "[render]\nresolution = [16, 12]\nspp = 1\n\n[camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 1.0, 0.0]\nfov_deg = 60.0\n\n";

fn build(water: &str) -> Result<turbid_render::scene::Scene, RenderError> {
    let text = format!("{HEAD}{water}\n");
    let path = Path::new("test.toml");
    let desc = parse_description(&text, path)?;
    build_scene(&desc, path)
}

fn err(water: &str) -> RenderError {
    match build(water) {
        Ok(_) => panic!("accepted: {water}"),
        Err(e) => e,
    }
}

fn key_of(e: RenderError) -> String {
    match e.key() {
        Some(key) => key.to_string(),
        None => format!("not a value error: {e}"),
    }
}

#[test]
fn a_preset_by_shorthand_or_key_gives_the_published_iops() {
    // Top-level shorthand must come before any table in TOML, so it is put first.
    let text = format!("water = \"jerlov-3C\"\n{HEAD}");
    let path = Path::new("s.toml");
    let s = build_scene(&parse_description(&text, path).unwrap(), path).unwrap();
    let wl = SampledWavelengths::fixed([550.0, 450.0, 650.0, 500.0]);
    let c = s.medium.coefficients(&wl);
    // Solonenko & Mobley 2015, type 3C: a(550) = 0.082, b(550) = 1.06 1/m.
    assert!((c.sigma_a.x - 0.082).abs() < 1e-6 && (c.sigma_s.x - 1.06).abs() < 1e-6);
    assert!(matches!(s.medium.phase, PhaseFunction::WaterMixture(_)));
    let s = build("[water]\npreset = \"harbour\"\nsurface_z = 5.0").unwrap();
    assert_eq!(s.medium.surface_z, Some(5.0));
    // A preset with a phase override.
    let s = build("[water]\npreset = \"jerlov-IB\"\nphase = { type = \"henyey-greenstein\", g = 0.8 }").unwrap();
    assert_eq!(s.medium.phase, PhaseFunction::HenyeyGreenstein { g: 0.8 });
}

#[test]
fn constituents_and_explicit_spectra_build() {
    let s = build(
        "[water]\nchlorophyll_mg_m3 = 2.0\ncdom_440_per_m = 0.05\nparticles_b550_per_m = 0.5\nparticle_phase = { type = \"petzold\", station = \"NUC_2200\" }",
    )
    .unwrap();
    let c = s.medium.coefficients(&SampledWavelengths::fixed([440.0; 4]));
    // a(440) = a_w 0.00635 + Bricaud 0.0378·2^0.627 + 0.05.
    let expect = 0.00635 + 0.0378 * 2f32.powf(0.627) + 0.05;
    assert!((c.sigma_a.x - expect).abs() < 5e-4, "{}", c.sigma_a.x);
    let s = build("[water]\nabsorption = 0.1\nscattering = 0.2").unwrap();
    assert_eq!(s.medium.phase, PhaseFunction::HenyeyGreenstein { g: 0.9 });
}

#[test]
fn nonsense_is_rejected_naming_the_key() {
    assert_eq!(key_of(err("[water]\npreset = \"jerlov-4C\"")), "water.preset");
    let text = format!("water = \"lake\"\n{HEAD}");
    let path = Path::new("s.toml");
    let e = build_scene(&parse_description(&text, path).unwrap(), path)
        .err()
        .map(key_of);
    assert_eq!(e.as_deref(), Some("water.preset"));
    assert_eq!(
        key_of(err("[water]\nchlorophyll_mg_m3 = -1.0")),
        "water.chlorophyll_mg_m3"
    );
    assert_eq!(key_of(err("[water]\ncdom_440_per_m = -0.1")), "water.cdom_440_per_m");
    assert_eq!(
        key_of(err(
            "[water]\nabsorption = { wavelengths = [500, 400], values = [0.1, 0.2] }\nscattering = 0.1"
        )),
        "water.absorption"
    );
    assert_eq!(
        key_of(err("[water]\npreset = \"coastal\"\nabsorption = 0.1")),
        "water.absorption"
    );
    assert_eq!(
        key_of(err(
            "[water]\nchlorophyll_mg_m3 = 1.0\nphase = { type = \"isotropic\" }"
        )),
        "water.phase"
    );
    assert_eq!(key_of(err("[water]\nabsorption = 0.1")), "water.scattering");
    // Unknown keys and bad phase parameters are syntax errors with the key in the message.
    let e = err("[water]\npreset = \"coastal\"\nturbidity = 3").to_string();
    assert!(e.contains("turbidity"), "{e}");
    let e = err(
        "[water]\nchlorophyll_mg_m3 = 1.0\nparticle_phase = { type = \"fournier-forand\", backscatter_fraction = 0.9 }",
    )
    .to_string();
    assert!(e.contains("backscatter_fraction"), "{e}");
}
