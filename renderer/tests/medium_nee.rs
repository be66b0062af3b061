//! Medium next-event estimation toward spot lights: every strategy (distance-sampled and
//! equiangular NEE with the power heuristic, one-sample MIS between them, equiangular only, the
//! equiangular interval clipped to the spot's cone or not, the equiangular angle drawn uniformly
//! or from the phase function) has the same expectation.
//!
//! Single scattering is compared with an f64 quadrature of its definition (also with a
//! forward-peaked Fournier–Forand phase function on a ray heading at the lamp); multiple scattering
//! over a diffuse floor with the previous estimator (both strategies on the whole segment);
//! Russian roulette after glow-lobe sampling against no roulette, and NEE splitting near a lamp
//! against no splitting (mean and variance). Fixed seeds; agreement within 4 standard errors.

use std::cell::Cell;

use glam::{DVec3, Vec3};
use turbid_core::camera::{Camera, Pose};
use turbid_render::accel::Geometry;
use turbid_render::integrator::{Integrator, IntegratorSettings, MediumNee};
use turbid_render::light::Light;
use turbid_render::material::Material;
use turbid_render::medium::HomogeneousMedium;
use turbid_render::mesh::TriangleMesh;
use turbid_render::phase::{FournierForand, PhaseFunction, ScatterAngle, henyey_greenstein};
use turbid_render::phase_equiangular::DEFAULT_UNIFORM_FRACTION;
use turbid_render::rng::Sampler;
use turbid_render::scene::Scene;
use turbid_render::spectrum::{SampledWavelengths, Spectrum};
use turbid_render::testing::simpson;
use turbid_render::texture::Texture;

const SIGMA_A: f32 = 0.15;
const SIGMA_S: f32 = 0.4;
const G: f32 = 0.7;
const INTENSITY: f32 = 5.0;

/// A spot at `c` with its axis along `axis`, inner and outer half-angles in degrees, in a
/// homogeneous grey medium; a diffuse floor at z = `floor` if given.
fn spot_scene(c: Vec3, axis: Vec3, inner_deg: f32, outer_deg: f32, floor: Option<f32>) -> Scene {
    spot_scene_with(
        c,
        axis,
        inner_deg,
        outer_deg,
        floor,
        PhaseFunction::HenyeyGreenstein { g: G },
    )
}

/// [`spot_scene`] with another phase function.
fn spot_scene_with(
    c: Vec3,
    axis: Vec3,
    inner_deg: f32,
    outer_deg: f32,
    floor: Option<f32>,
    phase: PhaseFunction,
) -> Scene {
    let cam = Camera::pinhole_from_fov(8, 8, 0.5f64.to_radians()).unwrap();
    let pose = Pose::look_at(DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0), DVec3::Y).unwrap();
    let meshes = floor.map_or_else(Vec::new, |z| vec![TriangleMesh::rectangle(0.0, 0.0, z, 20.0, 20.0, 0)]);
    Scene::new(
        Geometry::new(meshes),
        vec![Material::Diffuse {
            albedo: Texture::Constant(Vec3::splat(0.6)),
        }],
        vec![],
        vec![Light::Spot {
            position: c,
            axis: axis.normalize(),
            intensity: INTENSITY,
            cos_inner: inner_deg.to_radians().cos(),
            cos_outer: outer_deg.to_radians().cos(),
            spectrum: Spectrum::constant(1.0),
        }],
        HomogeneousMedium {
            sigma_a: Spectrum::constant(SIGMA_A),
            sigma_s: Spectrum::constant(SIGMA_S),
            phase,
            surface_z: None,
        },
        cam,
        pose,
    )
}

/// smoothstep in f64, a step at `e1` when the edges coincide (the spot profile's definition).
fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    if e1 <= e0 {
        return if x >= e1 { 1.0 } else { 0.0 };
    }
    let s = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// B = ∫₀^∞ e^{−σ_t t} σ_s p(θ) I(ψ) e^{−σ_t r} / r² dt along the ray from the origin along +z,
/// with I(ψ) the spot profile at the angle ψ from its axis, by the composite Simpson rule in the
/// equiangular variable θ (t = Δ + D tan θ), 400 000 intervals.
fn spot_single_scatter_quadrature(c: Vec3, axis: Vec3, inner_deg: f64, outer_deg: f64) -> f64 {
    spot_single_scatter_quadrature_with(c, axis, inner_deg, outer_deg, |cos, _| {
        henyey_greenstein(cos as f32, G) as f64
    })
}

/// [`spot_single_scatter_quadrature`] with the phase function `p(cos θ, sin²(θ/2))`.
fn spot_single_scatter_quadrature_with(
    c: Vec3,
    axis: Vec3,
    inner_deg: f64,
    outer_deg: f64,
    phase: impl Fn(f64, f64) -> f64,
) -> f64 {
    let (c, axis) = (c.as_dvec3(), axis.as_dvec3().normalize());
    let (sigma_t, sigma_s) = ((SIGMA_A + SIGMA_S) as f64, SIGMA_S as f64);
    let (cos_i, cos_o) = (inner_deg.to_radians().cos(), outer_deg.to_radians().cos());
    let dir = DVec3::Z;
    let delta = c.dot(dir);
    let d = (c - delta * dir).length();
    let theta_a = (-delta / d).atan();
    let theta_b = std::f64::consts::FRAC_PI_2 - 1e-9;
    let n = 400_000;
    let f = |theta: f64| {
        let t = delta + d * theta.tan();
        let to_light = c - t * dir;
        let r = to_light.length();
        let w = to_light / r;
        let p = phase(dir.dot(w), 0.25 * (w - dir).length_squared());
        let i = INTENSITY as f64 * smoothstep(cos_o, cos_i, axis.dot(-to_light / r));
        (-sigma_t * t).exp() * sigma_s * p * i * (-sigma_t * r).exp() / (r * r) * d / theta.cos().powi(2)
    };
    simpson(f, theta_a, theta_b, n)
}

/// Mean and standard error of the total radiance (R of the first wavelength: the medium is grey)
/// of the camera ray along +z over `n` paths.
fn estimate(integrator: &Integrator, n: u64, seed: u64) -> (f64, f64) {
    let rays = Cell::new(0);
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let mut sampler = Sampler::new(seed, i, 0);
        let wl = SampledWavelengths::sample_uniform(sampler.next_f32());
        let s = integrator.camera_sample(Vec3::ZERO, Vec3::Z, wl, &mut sampler, &rays);
        let v = (s.direct + s.backscatter).x as f64;
        s1 += v;
        s2 += v * v;
    }
    let mean = s1 / n as f64;
    let var = (s2 / n as f64 - mean * mean).max(0.0) * n as f64 / (n - 1) as f64;
    (mean, (var / n as f64).sqrt())
}

/// The strategies: (name, medium NEE, clipping to the cone, equiangular uniform fraction).
fn strategies() -> Vec<(&'static str, MediumNee, bool, f32)> {
    let one = |c: f32| MediumNee::OneSample {
        equiangular_probability: c,
    };
    vec![
        ("both, whole segment, plain equiangular", MediumNee::Both, false, 1.0),
        ("both, clipped", MediumNee::Both, true, DEFAULT_UNIFORM_FRACTION),
        ("both, clipped, plain equiangular", MediumNee::Both, true, 1.0),
        ("both, clipped, phase-weighted only", MediumNee::Both, true, 0.0),
        ("one-sample 0.5, clipped", one(0.5), true, DEFAULT_UNIFORM_FRACTION),
        ("one-sample 0.5, whole segment", one(0.5), false, 1.0),
        ("equiangular only, clipped", one(1.0), true, DEFAULT_UNIFORM_FRACTION),
        ("equiangular only, phase-weighted only", one(1.0), true, 0.0),
    ]
}

fn integrator<'s>(scene: &'s Scene, max_depth: u32, nee: MediumNee, clipping: bool, fraction: f32) -> Integrator<'s> {
    let i = Integrator::new(
        scene,
        IntegratorSettings {
            max_depth,
            rr_depth: 100,
            equiangular: true,
            ..Default::default()
        },
    )
    .with_medium_nee(nee)
    .with_equiangular_uniform_fraction(fraction)
    .without_glow_sampling();
    if clipping { i } else { i.without_cone_clipping() }
}

/// Spots whose beams cross the camera ray: a hard edge across the ray, a smooth falloff, a light
/// behind the camera shining past it, and a wide smooth cone the ray starts in.
fn spots() -> Vec<(Vec3, Vec3, f32, f32)> {
    vec![
        (Vec3::new(0.8, 0.0, 1.0), Vec3::new(-1.0, 0.0, 0.6), 15.0, 15.0),
        (Vec3::new(0.6, -0.3, 1.5), Vec3::new(-1.0, 0.4, 0.3), 10.0, 30.0),
        (Vec3::new(0.3, 0.1, -0.8), Vec3::new(-0.1, 0.0, 1.0), 8.0, 8.0),
        (Vec3::new(-0.2, 0.3, -0.2), Vec3::new(0.1, -0.2, 1.0), 40.0, 70.0),
    ]
}

#[test]
fn single_scattering_of_spot_lights_matches_quadrature_with_every_strategy() {
    for (k, (c, axis, inner, outer)) in spots().into_iter().enumerate() {
        let scene = spot_scene(c, axis, inner, outer, None);
        let expected = spot_single_scatter_quadrature(c, axis, inner as f64, outer as f64);
        for (name, nee, clipping, fraction) in strategies() {
            let (mean, se) = estimate(&integrator(&scene, 1, nee, clipping, fraction), 200_000, 20 + k as u64);
            assert!(
                (mean - expected).abs() < 4.0 * se,
                "spot {k}, {name}: {mean} vs quadrature {expected} (4 se = {})",
                4.0 * se
            );
            assert!(
                se / expected < 0.02,
                "spot {k}, {name}: the test must resolve 2 %: se {se}"
            );
        }
    }
}

#[test]
fn multiple_scattering_over_a_floor_has_the_same_mean_with_every_strategy() {
    // Up to 4 vertices, the floor 3 m ahead: medium → surface → medium paths use every segment kind.
    for (k, (c, axis, inner, outer)) in spots().into_iter().enumerate().take(2) {
        let scene = spot_scene(c, axis, inner, outer, Some(3.0));
        let all = strategies();
        let (reference_mean, reference_se) =
            estimate(&integrator(&scene, 4, all[0].1, all[0].2, all[0].3), 200_000, 40);
        for (name, nee, clipping, fraction) in &all[1..] {
            let (mean, se) = estimate(
                &integrator(&scene, 4, *nee, *clipping, *fraction),
                200_000,
                41 + k as u64,
            );
            let tolerance = 4.0 * (se * se + reference_se * reference_se).sqrt();
            assert!(
                (mean - reference_mean).abs() < tolerance,
                "spot {k}, {name}: {mean} vs the previous estimator's {reference_mean} (4 se = {tolerance})"
            );
            // The strategies without the phase-weighted angle or the cone clipping have weights
            // with the phase function's forward peak in them: their standard error is itself
            // noisy (2.5–7 % of the mean over random streams), so the guard on the test's
            // resolution is 8 %; the mean is still held to 4 standard errors.
            assert!(se / mean < 0.08, "spot {k}, {name}: se {se} of {mean}");
        }
    }
}

#[test]
fn clipping_to_a_hard_edged_cone_lowers_the_variance() {
    // The narrow hard-edged beam crosses 0.5 m of a ray that the light sees over ±60°: clipped,
    // every equiangular sample is lit; the standard error falls at least by a third.
    let scene = spot_scene(Vec3::new(0.8, 0.0, 1.0), Vec3::new(-1.0, 0.0, 0.6), 15.0, 15.0, None);
    let se = |clipping| estimate(&integrator(&scene, 1, MediumNee::Both, clipping, 1.0), 100_000, 60).1;
    let (clipped, whole) = (se(true), se(false));
    assert!(
        clipped < 0.67 * whole,
        "standard error clipped {clipped}, whole segment {whole}"
    );
}

#[test]
fn phase_weighted_equiangular_sampling_matches_quadrature_in_forward_peaked_water() {
    // A wide spot 1 m ahead and 2 cm beside the camera ray, shining back at the camera, in water
    // with Fournier–Forand particles (B = 0.0183, 10⁵ sr⁻¹ near forward): before the lamp the
    // ray sees it at a few degrees, inside the forward peak. Every fraction of the mixture matches
    // the quadrature within 4 standard errors, and the phase-weighted mixture (the default) has
    // less than half the standard error of plain equiangular sampling.
    let ff = FournierForand::from_backscatter_fraction(0.0183).unwrap();
    let phase = PhaseFunction::FournierForand(ff);
    let (c, axis) = (Vec3::new(0.0, 0.02, 1.0), Vec3::new(0.0, -0.02, -1.0));
    let scene = spot_scene_with(c, axis, 60.0, 60.0, None, phase.clone());
    let expected = spot_single_scatter_quadrature_with(c, axis, 60.0, 60.0, |cos, sin2_half| {
        phase.eval_achromatic(ScatterAngle {
            cos: cos as f32,
            sin2_half: sin2_half as f32,
        }) as f64
    });
    let mut se_of = Vec::new();
    for fraction in [1.0, DEFAULT_UNIFORM_FRACTION, 0.0] {
        let (mean, se) = estimate(&integrator(&scene, 1, MediumNee::Both, true, fraction), 200_000, 70);
        assert!(
            (mean - expected).abs() < 4.0 * se,
            "fraction {fraction}: {mean} vs quadrature {expected} (4 se = {})",
            4.0 * se
        );
        se_of.push(se / expected);
    }
    assert!(
        se_of[1] < 0.5 * se_of[0],
        "relative standard errors (plain, default, phase only): {se_of:?}"
    );
}

/// A hard-edged 40° spot 0.3 m beside the camera, aimed past its axis, in grey forward-scattering
/// water (HG g = 0.9) of absorption `sigma_a` and scattering `sigma_s`, with the floor at z = −1.
fn lamp_beside_camera(sigma_a: f32, sigma_s: f32) -> Scene {
    let mut scene = spot_scene(
        Vec3::new(0.3, 0.0, 0.0),
        Vec3::new(-0.1, 0.0, 1.0),
        40.0,
        40.0,
        Some(-1.0),
    );
    scene.medium.sigma_a = Spectrum::constant(sigma_a);
    scene.medium.sigma_s = Spectrum::constant(sigma_s);
    scene.medium.phase = PhaseFunction::HenyeyGreenstein { g: 0.9 };
    scene
}

/// Two estimators of the camera ray's radiance (R of `direct + backscatter`, camera at the origin
/// looking along `dir`) on the same 10⁵ sampler seeds (`seed`, path i): the means, variances and
/// ray counts of each, and the mean and standard error of the per-path differences (b − a).
struct Paired {
    mean: [f64; 2],
    variance: [f64; 2],
    rays: [u64; 2],
    mean_difference: f64,
    se_difference: f64,
}

fn paired(a: &Integrator, b: &Integrator, dir: Vec3, seed: u64) -> Paired {
    let rays = [Cell::new(0), Cell::new(0)];
    let sample = |integrator: &Integrator, i: u64, rays: &Cell<u64>| {
        let mut sampler = Sampler::new(seed, i, 0);
        let wl = SampledWavelengths::sample_uniform(sampler.next_f32());
        let s = integrator.camera_sample(Vec3::ZERO, dir, wl, &mut sampler, rays);
        (s.direct + s.backscatter).x as f64
    };
    let n = 100_000u64;
    let [mut s0, mut s00, mut s1, mut s11, mut sd, mut sdd] = [0.0f64; 6];
    for i in 0..n {
        let v0 = sample(a, i, &rays[0]);
        let v1 = sample(b, i, &rays[1]);
        (s0, s00, s1, s11) = (s0 + v0, s00 + v0 * v0, s1 + v1, s11 + v1 * v1);
        (sd, sdd) = (sd + (v1 - v0), sdd + (v1 - v0) * (v1 - v0));
    }
    let var = |s: f64, ss: f64| (ss - s * s / n as f64) / (n - 1) as f64;
    Paired {
        mean: [s0 / n as f64, s1 / n as f64],
        variance: [var(s0, s00), var(s1, s11)],
        rays: [rays[0].get(), rays[1].get()],
        mean_difference: sd / n as f64,
        se_difference: (var(sd, sdd) / n as f64).sqrt(),
    }
}

/// Russian roulette after glow-lobe sampling: same mean as no roulette, and little more variance.
///
/// A spot beside the camera shines into forward-scattering water of albedo 0.92 (HG g = 0.9)
/// over a floor at z = −1; the camera ray's radiance is mostly multiple scattering. Medium
/// vertices draw directions from the phase function or from the lamp's glow lobe (the default
/// integrator). A lobe-drawn direction toward the lamp has a small throughput β because the glow
/// it collects is large; roulette with survival β (as before) killed most such paths and multiplied
/// the survivors' contributions by 1/β: with these seeds the variance per path was 1635× that
/// without roulette (one path in 10⁵ carried most of it). With roulette on β times the lobes'
/// density ratio (`radiance_from`), from the first vertex on, 10⁵ paths with and without roulette
/// on the same sampler seeds must have the same mean (the mean of the per-path differences within
/// 4 of its standard errors), the variance may rise by less than 40 % (it is 13 %), and roulette
/// must still end paths (fewer than 90 % of the rays traced without it).
#[test]
fn roulette_after_glow_sampling_keeps_the_mean_and_the_variance() {
    let scene = lamp_beside_camera(0.1, 1.15);
    let integrator = |rr_depth: u32| {
        Integrator::new(
            &scene,
            IntegratorSettings {
                max_depth: 6,
                rr_depth,
                equiangular: true,
                ..Default::default()
            },
        )
    };
    let (without, with) = (integrator(100), integrator(1));
    let p = paired(&without, &with, Vec3::new(0.05, 0.0, 1.0).normalize(), 77);
    let ([m0, m1], [v0, v1], [rays_without, rays_with]) = (p.mean, p.variance, p.rays);
    let (d, se) = (p.mean_difference, p.se_difference);
    assert!(
        d.abs() < 4.0 * se,
        "mean {m1} with roulette vs {m0} without: difference {d:.3e} ± {se:.3e}"
    );
    assert!(
        v1 < 1.4 * v0,
        "variance {v1:.4e} with roulette vs {v0:.4e} without ({:.2}x)",
        v1 / v0
    );
    assert!(
        (rays_with as f64) < 0.9 * rays_without as f64,
        "roulette ended no paths: {rays_with} rays with, {rays_without} without"
    );
}

/// NEE splitting at medium vertices near a lamp: same mean as without it, less variance, with
/// Russian roulette off and on.
///
/// Harbour-like water (σ_s = 3.1/m, σ_a = 0.35/m, HG g = 0.9) around a spot 0.3 m beside the
/// camera: most of the camera ray's radiance is multiple scattering, and a vertex at distance
/// R < 0.775 m of the lamp splits the NEE of its next segment into ⌊1.55 m / R⌋ ≥ 2 (at most 16).
/// For each roulette setting (none; from vertex 2), 10⁵ paths with and without splitting on the
/// same sampler seeds must have the same mean (the mean of the per-path differences within 4 of
/// its standard errors; 1.5 of them without roulette, 1.7 with), the variance must fall by at
/// least a third (to 0.39× and 0.38×), and splitting must trace more rays (2.7× and 2.8×;
/// so per ray it is no gain in this scene, whose rays are cheap: the gain in time is measured on
/// the harbour preset, in the integrator's module doc). Without the 1/n weight on the continuing
/// segment's NEE the mean is 39 standard errors off.
#[test]
fn nee_splitting_near_a_lamp_keeps_the_mean_and_lowers_the_variance() {
    let scene = lamp_beside_camera(0.35, 3.1);
    for rr_depth in [100, 2] {
        let settings = IntegratorSettings {
            max_depth: 6,
            rr_depth,
            equiangular: true,
            ..Default::default()
        };
        let with = Integrator::new(&scene, settings);
        let without = Integrator::new(&scene, settings).without_nee_splitting();
        let p = paired(&without, &with, Vec3::new(0.05, 0.0, 1.0).normalize(), 78);
        let ([m0, m1], [v0, v1], [rays_without, rays_with]) = (p.mean, p.variance, p.rays);
        let (d, se) = (p.mean_difference, p.se_difference);
        assert!(
            d.abs() < 4.0 * se,
            "rr_depth {rr_depth}: mean {m1} with splitting vs {m0} without: difference {d:.3e} ± {se:.3e}"
        );
        assert!(
            v1 < 0.67 * v0,
            "rr_depth {rr_depth}: variance {v1:.4e} with splitting vs {v0:.4e} without ({:.2}x)",
            v1 / v0
        );
        assert!(
            rays_with > rays_without,
            "rr_depth {rr_depth}: no vertex split: {rays_with} rays with splitting, {rays_without} without"
        );
    }
}
