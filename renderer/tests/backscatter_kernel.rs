//! The backscatter kernel (`render.backscatter_kernel`) against the path tracer's own B: the same
//! region means, less noise, D, J and t untouched, and the same bits at any thread count.

use turbid_core::Image;
use turbid_render::integrator::{Estimator, IntegratorSettings};
use turbid_render::render::{RenderOptions, render};
use turbid_render::testing::{default_scene, region_means, two_seed_rho as rho};

fn options(max_depth: u32, spp: u32, seed: u64, kernel: Option<f32>, threads: Option<usize>) -> RenderOptions {
    RenderOptions {
        spp,
        seed,
        threads,
        integrator: IntegratorSettings {
            max_depth,
            rr_depth: max_depth,
            equiangular: true,
            estimator: Estimator::Paths,
        },
        progress: false,
        target_noise: None,
        backscatter_kernel: kernel,
    }
}

/// Per 16 × 16 region of the default scene at 64 × 48, B's and I's region means with the kernel
/// (r = 4 px: 16° of a 70° view, a far wider angle than at 320 × 240)
/// and the path tracer's own (each 4 seeds at 64 spp) differ by less than 4 standard errors
/// (each from its own seeds' spread) plus 2 % of the path tracer's mean for the blur across the
/// regions' edges. Two seeds of B with the kernel are at least 2.5× less noisy (3.1× measured);
/// D and J are the path tracer's bit for bit (same seed).
#[test]
fn the_kernel_keeps_region_means_and_lowers_the_noise_of_b() {
    let w = 64usize;
    let (desc, scene) = default_scene(w as u32, 48);
    let run = |kernel: Option<f32>, seed: u64| {
        render(&scene, &options(desc.render.max_depth, 64, seed, kernel, None))
            .unwrap()
            .image
    };
    let plain: Vec<Image> = (1..=4).map(|s| run(None, s)).collect();
    let kernel: Vec<Image> = (11..=14).map(|s| run(Some(4.0), s)).collect();
    for prefix in ["", "backscatter."] {
        let (kn, pt) = (
            region_means(&kernel, prefix, w, 16),
            region_means(&plain, prefix, w, 16),
        );
        for r in 0..kn.len() {
            let ((m1, s1), (m2, s2)) = (kn[r], pt[r]);
            let bound = 4.0 * (s1 * s1 + s2 * s2).sqrt() + 0.02 * m2.abs();
            assert!(
                (m1 - m2).abs() <= bound,
                "layer '{prefix}' region {r}: kernel {m1:.5} ± {s1:.5}, paths {m2:.5} ± {s2:.5}"
            );
        }
    }
    let (rk, rp) = (
        rho(&kernel[0], &kernel[1], "backscatter."),
        rho(&plain[0], &plain[1], "backscatter."),
    );
    assert!(2.5 * rk < rp, "rho of B: {rk:.3} with the kernel, {rp:.3} without");
    let same_seed = run(Some(4.0), 1);
    for c in ["direct.R", "clean.G", "transmission.B", "Z"] {
        assert_eq!(same_seed.plane(c).unwrap(), plain[0].plane(c).unwrap(), "channel {c}");
    }
}

/// The kernel's sums run in a fixed order: one thread and three give the same bits, and the noise
/// a target is checked against is that of the kernel's B (lower than without it).
#[test]
fn kernel_renders_are_bit_identical_and_their_noise_estimate_sees_the_kernel() {
    let (desc, scene) = default_scene(40, 30);
    let d = desc.render.max_depth;
    let one = render(&scene, &options(d, 16, 5, Some(4.0), Some(1))).unwrap();
    let three = render(&scene, &options(d, 16, 5, Some(4.0), Some(3))).unwrap();
    for c in ["R", "G", "B", "backscatter.R", "backscatter.B", "direct.G"] {
        assert_eq!(
            one.image.plane(c).unwrap(),
            three.image.plane(c).unwrap(),
            "channel {c}"
        );
    }
    let plain = render(&scene, &options(d, 16, 5, None, Some(2))).unwrap();
    let (k, p) = (one.stats.noise.unwrap().image, plain.stats.noise.unwrap().image);
    assert!(
        k < 0.7 * p,
        "estimated rho of I: {k:.3} with the kernel, {p:.3} without"
    );
}
