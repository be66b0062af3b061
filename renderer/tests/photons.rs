//! The photon-map estimator (`render.estimator = "photons"`) against the path tracer: the same
//! image up to its stated kernel bias, with less noise; exact where it has nothing to estimate;
//! deterministic; refused where photons cannot carry the light.

use std::path::Path;

use turbid_core::Image;
use turbid_render::build::{build_scene, load_description};
use turbid_render::description::SceneDescription;
use turbid_render::integrator::{Estimator, IntegratorSettings};
use turbid_render::render::{RenderOptions, render};
use turbid_render::testing::{default_scene, region_means, two_seed_rho};

fn options(
    desc: &SceneDescription,
    estimator: Estimator,
    spp: u32,
    seed: u64,
    threads: Option<usize>,
) -> RenderOptions {
    RenderOptions {
        spp,
        seed,
        threads,
        integrator: IntegratorSettings {
            max_depth: desc.render.max_depth,
            rr_depth: desc.render.rr_depth,
            equiangular: true,
            estimator,
        },
        progress: false,
        target_noise: None,
        backscatter_kernel: None,
    }
}

const PHOTONS: Estimator = Estimator::Photons {
    photons: 100_000,
    radius: 0.1,
    backscatter: false,
};

/// [`PHOTONS`] with B's multiply scattered light from water photons too.
const PHOTONS_WATER: Estimator = Estimator::Photons {
    photons: 100_000,
    radius: 0.1,
    backscatter: true,
};

/// Per 16 × 16 region of the default scene at 64 × 48 and per layer (I, backscatter, clean), the
/// photon estimate's region mean (J's multiply scattered light from photons, and B's too) and
/// the path tracer's (each 4 seeds at 64 spp)
/// differ by less than 4 standard errors (each from its own seeds' spread) plus the kernel's
/// stated bias allowance of 3 % of the path tracer's mean (measured on the whole default frame
/// at 320 × 240: −1.5 % in B, −0.2 % in J, docs/measurements.md). And the relative two-seed noise
/// of I and of J is lower with photons.
#[test]
fn photons_keep_the_mean_within_the_kernel_bias_and_lower_the_noise() {
    let w = 64usize;
    let (desc, scene) = default_scene(w as u32, 48);
    let run = |estimator: Estimator, spp: u32, seed: u64| {
        render(&scene, &options(&desc, estimator, spp, seed, None))
            .unwrap()
            .image
    };
    let paths: Vec<Image> = (11..=14).map(|s| run(Estimator::Paths, 64, s)).collect();
    for estimator in [PHOTONS, PHOTONS_WATER] {
        let photons: Vec<Image> = (1..=4).map(|s| run(estimator, 64, s)).collect();
        for prefix in ["", "backscatter.", "clean."] {
            let (ph, pt) = (
                region_means(&photons, prefix, w, 16),
                region_means(&paths, prefix, w, 16),
            );
            for r in 0..ph.len() {
                let ((m1, s1), (m2, s2)) = (ph[r], pt[r]);
                let bound = 4.0 * (s1 * s1 + s2 * s2).sqrt() + 0.03 * m2.abs();
                assert!(
                    (m1 - m2).abs() <= bound,
                    "{estimator:?}, layer '{prefix}' region {r}: photons {m1:.5} ± {s1:.5}, paths {m2:.5} ± {s2:.5}"
                );
            }
        }
        let rho = two_seed_rho;
        for prefix in ["", "clean."] {
            let (ph, pt) = (rho(&photons[0], &photons[1], prefix), rho(&paths[0], &paths[1], prefix));
            assert!(
                ph < pt,
                "{estimator:?}, layer '{prefix}': rho {ph:.3} with photons, {pt:.3} with paths"
            );
        }
    }
}

/// With `max_depth` 1 there is no multiply scattered light for photons to carry: the photon
/// estimator renders exactly what the path tracer does, bit for bit.
#[test]
fn single_scattering_is_the_path_tracer_bit_for_bit() {
    let (mut desc, scene) = default_scene(32, 24);
    desc.render.max_depth = 1;
    let a = render(&scene, &options(&desc, PHOTONS, 8, 3, None)).unwrap().image;
    let b = render(&scene, &options(&desc, Estimator::Paths, 8, 3, None))
        .unwrap()
        .image;
    for c in ["R", "G", "B", "clean.R", "backscatter.G", "direct.B"] {
        assert_eq!(a.plane(c).unwrap(), b.plane(c).unwrap(), "channel {c}");
    }
}

/// Photon maps are traced and summed in a fixed order: one thread and three give the same bits.
#[test]
fn photon_renders_are_bit_identical_at_any_thread_count() {
    let (desc, scene) = default_scene(40, 30);
    let one = render(&scene, &options(&desc, PHOTONS_WATER, 16, 5, Some(1))).unwrap();
    let three = render(&scene, &options(&desc, PHOTONS_WATER, 16, 5, Some(3))).unwrap();
    assert_eq!(one.stats.photons, 200_000);
    for c in [
        "R",
        "G",
        "B",
        "clean.R",
        "clean.G",
        "backscatter.B",
        "direct.R",
        "transmission.G",
    ] {
        assert_eq!(
            one.image.plane(c).unwrap(),
            three.image.plane(c).unwrap(),
            "channel {c}"
        );
    }
}

/// Photons of the sun and the sky: the base scene of the enhancement datasets without its lamps,
/// its surfaces grey and its camera tilted down (coastal Jerlov 3C water with Henyey–Greenstein g = 0.9 particles, a flat surface 2.5 m above the
/// floor, the sun at 55° and a uniform sky) at 64 × 48. Per 16 × 16 region and per layer (I,
/// backscatter, clean), the photon estimate's region mean and the path tracer's (each 4 seeds at
/// 32 spp) differ by less than 4 standard errors plus 3 % of the path tracer's mean (the kernel's
/// blur and the light that enters the water beyond the emission rectangle, docs/measurements.md);
/// the noise of J is lower with photons (400 000 per batch, the default: ρ 0.092 against 0.296
/// at these seeds; asserted below 0.8 times).
#[test]
fn sun_and_sky_photons_keep_the_mean_and_lower_the_noise_of_j() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/enhance-seafloor.toml");
    let mut desc = load_description(&path).unwrap();
    desc.lights.clear();
    desc.render.resolution = [64, 48];
    desc.render.max_depth = 5;
    desc.water.surface_z = Some(2.5);
    desc.water.phase = Some(turbid_render::phase::PhaseFunction::HenyeyGreenstein { g: 0.9 });
    // Grey surfaces: at 64 × 48 the seafloor's texture within a pixel would be most of J's noise
    // under either estimator. Looking down more steeply, so that no pixel sees the surface (and
    // the sun's disc through it).
    desc.objects.iter_mut().for_each(|o| o.material = None);
    desc.camera.position = [0.0, -1.2, 1.6];
    let scene = build_scene(&desc, &path).unwrap();
    let run = |estimator: Estimator, seed: u64| {
        render(&scene, &options(&desc, estimator, 32, seed, None))
            .unwrap()
            .image
    };
    let paths: Vec<Image> = (11..=14).map(|s| run(Estimator::Paths, s)).collect();
    let sun_photons = Estimator::Photons {
        photons: 400_000,
        radius: 0.1,
        backscatter: false,
    };
    let photons: Vec<Image> = (1..=4).map(|s| run(sun_photons, s)).collect();
    for prefix in ["", "backscatter.", "clean."] {
        let (ph, pt) = (
            region_means(&photons, prefix, 64, 16),
            region_means(&paths, prefix, 64, 16),
        );
        for r in 0..ph.len() {
            let ((m1, s1), (m2, s2)) = (ph[r], pt[r]);
            let bound = 4.0 * (s1 * s1 + s2 * s2).sqrt() + 0.03 * m2.abs();
            assert!(
                (m1 - m2).abs() <= bound,
                "layer '{prefix}' region {r}: photons {m1:.5} ± {s1:.5}, paths {m2:.5} ± {s2:.5}"
            );
        }
    }
    let (ph, pt) = (
        two_seed_rho(&photons[0], &photons[1], "clean."),
        two_seed_rho(&paths[0], &paths[1], "clean."),
    );
    assert!(ph < 0.8 * pt, "rho(clean) {ph:.3} with photons, {pt:.3} with paths");
}

/// The scene builder refuses photons for light they do not carry, naming the key: a directional
/// light, and the sun over a wavy surface (its caustics).
#[test]
fn photons_are_refused_for_a_directional_light_and_a_wavy_surface() {
    for file in ["sun-seafloor.toml", "sun-waves.toml"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes").join(file);
        let mut desc = load_description(&path).unwrap();
        desc.render.estimator = turbid_render::description::EstimatorKind::Photons;
        let err = build_scene(&desc, &path)
            .err()
            .expect("the scene with photons must be refused")
            .to_string();
        assert!(
            err.contains("render.estimator") && (err.contains("directional") || err.contains("wavy")),
            "{file}: {err}"
        );
    }
}
