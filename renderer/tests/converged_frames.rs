//! The samplers of a lamp-lit frame (scrambled Sobol points, visible wavelengths, NEE toward
//! every light) against the plain path tracer (independent numbers, uniform wavelengths, one
//! light per NEE): the same image in expectation, with less noise.

use turbid_core::Image;
use turbid_render::integrator::{Integrator, IntegratorSettings};
use turbid_render::render::{RenderOptions, render_with};
use turbid_render::testing::{default_scene, layer_luminance};

/// The default scene (two spots beside the camera in coastal water) at 64 × 48 and 32 spp, two
/// seeds by each estimator. Per 8 × 8 region and per layer (I, direct, backscatter, clean), the
/// two estimators' region means differ by less than 4 standard errors, each estimator's standard
/// error from its two seeds' difference (the region mean of two seeds has variance
/// Σ_p (a − b)²/4 / n²). And the relative two-seed noise ρ of every layer is lower with the new
/// samplers (at 16 spp and 320 × 240 it is 26 % against 38 % in I).
#[test]
fn the_new_samplers_keep_the_mean_and_lower_the_noise() {
    let (desc, scene) = default_scene(64, 48);
    let settings = IntegratorSettings {
        max_depth: desc.render.max_depth,
        rr_depth: desc.render.rr_depth,
        equiangular: true,
        ..Default::default()
    };
    let run = |plain: bool, seed: u64| {
        let options = RenderOptions {
            spp: 32,
            seed,
            threads: None,
            integrator: settings,
            progress: false,
            target_noise: None,
            backscatter_kernel: None,
        };
        let mut integrator = Integrator::new(&scene, settings);
        if plain {
            integrator = integrator.with_plain_sampling();
        }
        render_with(&scene, &options, &integrator).unwrap().image
    };
    let new = [run(false, 1), run(false, 2)];
    let plain = [run(true, 3), run(true, 4)];
    let (w, h) = (64usize, 48usize);
    for prefix in ["", "direct.", "backscatter.", "clean."] {
        let stats = |pair: &[Image; 2]| {
            let (a, b) = (layer_luminance(&pair[0], prefix), layer_luminance(&pair[1], prefix));
            let mut regions = vec![(0.0f64, 0.0f64, 0usize); (w / 8) * (h / 8)];
            let (mut msd, mut mean) = (0.0, 0.0);
            for i in 0..w * h {
                let r = &mut regions[(i / w / 8) * (w / 8) + (i % w) / 8];
                r.0 += 0.5 * (a[i] + b[i]);
                r.1 += 0.25 * (a[i] - b[i]).powi(2);
                r.2 += 1;
                msd += 0.5 * (a[i] - b[i]).powi(2);
                mean += 0.5 * (a[i] + b[i]);
            }
            let rho = (msd / (w * h) as f64).sqrt() / (mean / (w * h) as f64);
            let regions: Vec<(f64, f64)> = regions
                .into_iter()
                .map(|(s, v, n)| (s / n as f64, v.sqrt() / n as f64))
                .collect();
            (regions, rho)
        };
        let ((rn, rho_new), (rp, rho_plain)) = (stats(&new), stats(&plain));
        for (k, ((mn, sn), (mp, sp))) in rn.iter().zip(&rp).enumerate() {
            let se = (sn * sn + sp * sp).sqrt();
            assert!(
                (mn - mp).abs() < 4.0 * se,
                "layer '{prefix}' region {k}: {mn} vs plain {mp} ({:.2} se)",
                (mn - mp) / se
            );
        }
        assert!(
            rho_new < rho_plain,
            "layer '{prefix}': noise {rho_new} not below the plain path tracer's {rho_plain}"
        );
    }
}
