//! Physics validation of the integrator against analytic values and numerical quadrature.
//!
//! Each Monte Carlo test uses a fixed seed and compares with its reference within 4 standard
//! errors of the estimate (and, where stated, within a stated relative tolerance).

use std::cell::Cell;

use glam::{DVec3, Vec3, Vec4};
use turbid_core::camera::{Camera, Pose};
use turbid_render::accel::Geometry;
use turbid_render::integrator::{CameraSample, Integrator, IntegratorSettings};
use turbid_render::light::{Emission, Light};
use turbid_render::material::Material;
use turbid_render::medium::HomogeneousMedium;
use turbid_render::mesh::TriangleMesh;
use turbid_render::phase::{FournierForand, PhaseFunction, henyey_greenstein};
use turbid_render::rng::Sampler;
use turbid_render::scene::Scene;
use turbid_render::spectrum::{SampledWavelengths, Spectrum};
use turbid_render::testing::simpson;
use turbid_render::texture::Texture;

fn camera() -> (Camera, Pose) {
    let cam = Camera::pinhole_from_fov(8, 8, 0.5f64.to_radians()).unwrap();
    (
        cam,
        Pose::look_at(DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0), DVec3::Y).unwrap(),
    )
}

fn medium(sigma_a: f32, sigma_s: f32, phase: PhaseFunction) -> HomogeneousMedium {
    HomogeneousMedium {
        sigma_a: Spectrum::constant(sigma_a),
        sigma_s: Spectrum::constant(sigma_s),
        phase,
        surface_z: None,
    }
}

/// Mean and standard error of `f` over `n` independent samples.
fn estimate(n: u64, seed: u64, mut f: impl FnMut(&mut Sampler, SampledWavelengths) -> f64) -> (f64, f64) {
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let mut sampler = Sampler::new(seed, i, 0);
        let wl = SampledWavelengths::sample_uniform(sampler.next_f32());
        let v = f(&mut sampler, wl);
        s1 += v;
        s2 += v * v;
    }
    let mean = s1 / n as f64;
    let var = (s2 / n as f64 - mean * mean).max(0.0) * n as f64 / (n - 1) as f64;
    (mean, (var / n as f64).sqrt())
}

fn total(s: &CameraSample) -> Vec4 {
    s.direct + s.backscatter
}

#[test]
fn beer_lambert_through_a_purely_absorbing_spectral_medium() {
    // An emitter of radiance L = 1 (flat spectrum) 3 m in front of the camera, seen through water with
    // a(λ) rising from 0.05 to 0.6 1/m and no scattering: L(λ) = exp(−a(λ) d) exactly, per wavelength.
    let d = 3.0f32;
    let a = Spectrum::Tabulated(
        turbid_render::spectrum::PiecewiseLinear::new(vec![380.0, 550.0, 720.0], vec![0.05, 0.07, 0.6]).unwrap(),
    );
    let mut wall = TriangleMesh::rectangle(0.0, 0.0, d, 10.0, 10.0, 0);
    wall.emission = Some(0);
    // Face the camera: the rectangle faces +z; flip it toward −z.
    for t in &mut wall.indices {
        t.swap(1, 2);
    }
    let (cam, pose) = camera();
    let scene = Scene::new(
        Geometry::new(vec![wall]),
        vec![Material::Diffuse {
            albedo: Texture::Constant(Vec3::ZERO),
        }],
        vec![Emission {
            radiance: 1.0,
            spectrum: Spectrum::constant(1.0),
            two_sided: false,
        }],
        vec![],
        HomogeneousMedium {
            sigma_a: a.clone(),
            ..medium(0.0, 0.0, PhaseFunction::Isotropic)
        },
        cam,
        pose,
    );
    let integ = Integrator::new(&scene, IntegratorSettings::default());
    let rays = Cell::new(0);
    // Per wavelength the estimate is deterministic: check it against exp(−a d) at each sampled λ.
    let mut worst = 0.0f32;
    for i in 0..2000 {
        let mut s = Sampler::new(1, i, 0);
        let wl = SampledWavelengths::sample_uniform(s.next_f32());
        let out = integ.camera_sample(Vec3::ZERO, Vec3::Z, wl, &mut s, &rays);
        for k in 0..4 {
            let expected = (-a.eval(wl.lambda[k]) * d).exp();
            worst = worst.max((total(&out)[k] / expected - 1.0).abs());
        }
    }
    assert!(worst < 1e-3, "largest relative error {worst}");
    // And the colour (through the CIE observer): the mean Y over stratified wavelengths against
    // the quadrature ∫ȳ e^{−a d} / ∫ȳ, within 0.1 % and 4 standard errors.
    let (mean, se) = estimate(200_000, 2, |s, wl| {
        let out = integ.camera_sample(Vec3::ZERO, Vec3::Z, wl, s, &rays);
        wl.to_xyz(total(&out)).y as f64
    });
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for i in 0..=3400 {
        let l = 380.0 + 0.1 * i as f32;
        let w = if i == 0 || i == 3400 { 0.5 } else { 1.0 };
        let y = turbid_render::cie::xyz_bar(l).y as f64 * w;
        num += y * (-(a.eval(l) * d) as f64).exp();
        den += y;
    }
    let expected = num / den;
    assert!(
        ((mean - expected) / expected).abs() < 1e-3,
        "Y {mean} vs {expected} (se {se})"
    );
    assert!(
        (mean - expected).abs() < 4.0 * se + 1e-6,
        "Y {mean} vs {expected}: more than 4 standard errors ({se})"
    );
}

/// B = ∫₀^∞ e^{−σ_t t} σ_s p(θ(t)) I e^{−σ_t r(t)} / r(t)² dt for a point light at `c` and the ray
/// from the origin along +z, by the composite Simpson rule on a substitution that resolves the peak.
fn single_scatter_quadrature(c: Vec3, sigma_t: f64, sigma_s: f64, g: f32, intensity: f64) -> f64 {
    let c = c.as_dvec3();
    let dir = DVec3::Z;
    let delta = c.dot(dir);
    let d = (c - delta * dir).length();
    // t = Δ + D tan θ, θ ∈ (θ_a, π/2): dt = D / cos²θ dθ.
    let theta_a = (-delta / d).atan();
    let theta_b = std::f64::consts::FRAC_PI_2 - 1e-9;
    let n = 200_000;
    let f = |theta: f64| {
        let t = delta + d * theta.tan();
        let x = t * dir;
        let to_light = c - x;
        let r = to_light.length();
        let cos = dir.dot(to_light / r);
        let p = henyey_greenstein(cos as f32, g) as f64;
        (-sigma_t * t).exp() * sigma_s * p * intensity * (-sigma_t * r).exp() / (r * r) * d / theta.cos().powi(2)
    };
    simpson(f, theta_a, theta_b, n)
}

fn point_light_scene(c: Vec3, sigma_a: f32, sigma_s: f32, g: f32) -> Scene {
    let (cam, pose) = camera();
    Scene::new(
        Geometry::new(vec![]),
        vec![],
        vec![],
        vec![Light::Point {
            position: c,
            intensity: 5.0,
            spectrum: Spectrum::constant(1.0),
        }],
        medium(sigma_a, sigma_s, PhaseFunction::HenyeyGreenstein { g }),
        cam,
        pose,
    )
}

#[test]
fn single_scattering_of_a_point_light_matches_quadrature() {
    let c = Vec3::new(0.6, -0.3, 1.5);
    let (sa, ss, g) = (0.15f32, 0.4f32, 0.7f32);
    let scene = point_light_scene(c, sa, ss, g);
    let expected = single_scatter_quadrature(c, (sa + ss) as f64, ss as f64, g, 5.0);
    for equiangular in [true, false] {
        let integ = Integrator::new(
            &scene,
            IntegratorSettings {
                max_depth: 1,
                rr_depth: 100,
                equiangular,
                ..Default::default()
            },
        );
        let rays = Cell::new(0);
        let (mean, se) = estimate(400_000, 7, |s, wl| {
            integ.camera_sample(Vec3::ZERO, Vec3::Z, wl, s, &rays).backscatter.x as f64
        });
        assert!(
            (mean - expected).abs() < 4.0 * se,
            "equiangular={equiangular}: {mean} vs quadrature {expected} (4 se = {})",
            4.0 * se
        );
        assert!(se / expected < 0.01, "the test must resolve 1%: se {se}");
    }
}

#[test]
fn equiangular_sampling_lowers_the_variance_of_single_scattering() {
    // A ray passing 5 cm from a point light: distance sampling alone has at least 4× the variance.
    let c = Vec3::new(0.05, 0.0, 1.0);
    let scene = point_light_scene(c, 0.1, 0.3, 0.5);
    let rays = Cell::new(0);
    let se = |eq: bool| {
        let integ = Integrator::new(
            &scene,
            IntegratorSettings {
                max_depth: 1,
                rr_depth: 100,
                equiangular: eq,
                ..Default::default()
            },
        );
        estimate(100_000, 9, |s, wl| {
            integ.camera_sample(Vec3::ZERO, Vec3::Z, wl, s, &rays).backscatter.x as f64
        })
        .1
    };
    let (with, without) = (se(true), se(false));
    assert!(
        with < 0.5 * without,
        "standard error with equiangular {with}, without {without}"
    );
}

fn furnace_scene(albedo: f32, medium: HomogeneousMedium) -> Scene {
    let mut enclosure = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(1.0), true, 0);
    enclosure.emission = Some(0);
    let (cam, pose) = camera();
    Scene::new(
        Geometry::new(vec![enclosure]),
        vec![Material::Diffuse {
            albedo: Texture::Constant(Vec3::splat(albedo)),
        }],
        vec![Emission {
            radiance: 1.0,
            spectrum: Spectrum::constant(1.0),
            two_sided: false,
        }],
        vec![],
        medium,
        cam,
        pose,
    )
}

/// Mean and standard error of the total radiance along `dir` from the furnace's centre over `n`
/// camera samples of `integ`.
fn furnace_radiance(integ: &Integrator, dir: Vec3, n: u64, seed: u64) -> (f64, f64) {
    let rays = Cell::new(0);
    estimate(n, seed, |s, wl| {
        total(&integ.camera_sample(Vec3::ZERO, dir, wl, s, &rays)).x as f64
    })
}

/// The furnace tests' settings: no depth limit, Russian roulette after `rr_depth` vertices.
fn furnace_settings(rr_depth: u32) -> IntegratorSettings {
    IntegratorSettings {
        max_depth: 1000,
        rr_depth,
        equiangular: true,
        ..Default::default()
    }
}

#[test]
fn white_furnace_a_non_absorbing_medium_in_a_uniform_emitter_returns_its_radiance() {
    // Black walls emitting L = 1 around water that scatters (σ_s = 1.5 1/m) but does not absorb:
    // radiance is 1 everywhere, whatever the phase function.
    for (i, phase) in [PhaseFunction::Isotropic, PhaseFunction::HenyeyGreenstein { g: 0.8 }]
        .into_iter()
        .enumerate()
    {
        let scene = furnace_scene(0.0, medium(0.0, 1.5, phase));
        let integ = Integrator::new(&scene, furnace_settings(1000));
        let dir = Vec3::new(0.3, 0.5, 0.8).normalize();
        let (mean, se) = furnace_radiance(&integ, dir, 100_000, 11 + i as u64);
        assert!((mean - 1.0).abs() < 4.0 * se && se < 0.01, "{mean} ± {se}");
    }
}

#[test]
fn diffuse_furnace_returns_emission_over_one_minus_albedo() {
    // Walls of albedo a emitting Le in vacuum: L = Le / (1 − a).
    for (i, a) in [0.5f32, 0.8].into_iter().enumerate() {
        let scene = furnace_scene(a, HomogeneousMedium::vacuum());
        let integ = Integrator::new(&scene, furnace_settings(5));
        let (mean, se) = furnace_radiance(&integ, Vec3::X, 100_000, 21 + i as u64);
        let expected = 1.0 / (1.0 - a as f64);
        assert!(
            (mean - expected).abs() < 4.0 * se && se / expected < 0.01,
            "a={a}: {mean} ± {se} vs {expected}"
        );
    }
}

#[test]
fn diffuse_furnace_in_scattering_water_conserves_energy() {
    // Both at once: walls of albedo 0.5 emitting 1 around non-absorbing scattering water: L = 2.
    let scene = furnace_scene(0.5, medium(0.0, 0.8, PhaseFunction::HenyeyGreenstein { g: 0.6 }));
    let integ = Integrator::new(&scene, furnace_settings(5));
    let (mean, se) = furnace_radiance(&integ, Vec3::Y, 100_000, 31);
    assert!((mean - 2.0).abs() < 4.0 * se && se < 0.02, "{mean} ± {se}");
}

#[test]
fn delta_lights_beside_area_lights_and_glow_sampling_keep_the_furnace_exact() {
    // The furnace above (walls of albedo 0.5 emitting 1 around non-absorbing HG water, L = 2), with
    // a dark point light and a dark directional light added. (1) With several light entries the
    // NEE and emitter-hit MIS weights must both use the light's selection probability (they did
    // not, and this read 2.100 ± 0.003). (2) The delta lights switch on the forward-glow lobe at
    // every diffuse bounce, which must change the variance, not the answer.
    // (3) The same with Fournier–Forand particles (B = 0.0183), whose point-light glow lobe
    // (`PointGlowLobe`) puts much of its mass within a milliradian of the light.
    let ff = PhaseFunction::FournierForand(FournierForand::from_backscatter_fraction(0.0183).unwrap());
    let cases = [
        (false, true, PhaseFunction::HenyeyGreenstein { g: 0.9 }),
        (true, false, PhaseFunction::HenyeyGreenstein { g: 0.9 }),
        (true, true, PhaseFunction::HenyeyGreenstein { g: 0.9 }),
        (true, true, ff),
    ];
    for (k, (extra, glow, phase)) in cases.into_iter().enumerate() {
        let mut scene = furnace_scene(0.5, medium(0.0, 0.8, phase));
        if extra {
            scene.lights.push(Light::Point {
                position: Vec3::new(0.5, -0.3, 0.2),
                intensity: 0.0,
                spectrum: Spectrum::constant(1.0),
            });
            scene.lights.push(Light::Directional {
                direction: Vec3::new(0.2, 0.1, -1.0).normalize(),
                irradiance: 0.0,
                spectrum: Spectrum::constant(1.0),
            });
        }
        let mut integ = Integrator::new(&scene, furnace_settings(5));
        if !glow {
            integ = integ.without_glow_sampling();
        }
        let (mean, se) = furnace_radiance(&integ, Vec3::Y, 100_000, 33 + k as u64);
        assert!(
            (mean - 2.0).abs() < 4.0 * se && se < 0.02,
            "extra lights {extra}, glow {glow}: {mean} ± {se}"
        );
    }
}

#[test]
fn medium_glow_lobes_keep_area_light_mis_exact() {
    // The white furnace (non-absorbing water in a unit-radiance emitter, L = 1 exactly: no
    // surfaces scatter, so every bounce is a medium vertex) with two dark point lights, whose glow
    // lobes enter the direction sampling of every medium vertex. NEE toward the emitter is
    // weighted against that sampling, so its density must be the mixture's, lobes included.
    // (Weighting against the phase function's density alone is inconsistent with the emitter-hit
    // weight, but read 0.9981 ± 0.0009 at 10⁶ paths here: too small to see in a furnace.)
    // 500 000 paths, 4 standard errors.
    let ff = PhaseFunction::FournierForand(FournierForand::from_backscatter_fraction(0.0183).unwrap());
    let mut scene = furnace_scene(0.0, medium(0.0, 2.0, ff));
    for p in [Vec3::new(0.3, -0.2, 0.1), Vec3::new(-0.4, 0.5, -0.3)] {
        scene.lights.push(Light::Point {
            position: p,
            intensity: 0.0,
            spectrum: Spectrum::constant(1.0),
        });
    }
    let integ = Integrator::new(&scene, furnace_settings(5));
    let (mean, se) = furnace_radiance(&integ, Vec3::Y, 500_000, 71);
    eprintln!("furnace with medium glow lobes: {mean} ± {se}");
    assert!((mean - 1.0).abs() < 4.0 * se && se < 0.002, "{mean} ± {se}");
}

#[test]
fn glow_sampling_lowers_the_variance_of_a_lamp_lit_floor() {
    // A floor 1.5 m below a point light in forward-scattering water (HG g = 0.9), seen by a ray
    // from beside the light; two bounces (floor → water → light is the forward glow). The two
    // estimators must agree within 4 combined standard errors, and the glow lobe must lower the
    // standard error.
    let floor = TriangleMesh::rectangle(0.0, 0.0, 0.0, 20.0, 20.0, 0);
    let (cam, pose) = camera();
    let scene = Scene::new(
        Geometry::new(vec![floor]),
        vec![Material::Diffuse {
            albedo: Texture::Constant(Vec3::splat(0.6)),
        }],
        vec![],
        vec![Light::Point {
            position: Vec3::new(0.2, 0.0, 1.5),
            intensity: 10.0,
            spectrum: Spectrum::constant(1.0),
        }],
        medium(0.05, 0.4, PhaseFunction::HenyeyGreenstein { g: 0.9 }),
        cam,
        pose,
    );
    let settings = IntegratorSettings {
        max_depth: 2,
        rr_depth: 8,
        equiangular: true,
        ..Default::default()
    };
    let origin = Vec3::new(-0.2, 0.0, 1.5);
    let dir = (Vec3::new(0.3, 0.4, 0.0) - origin).normalize();
    let rays = Cell::new(0);
    let run = |integ: &Integrator, seed| {
        estimate(200_000, seed, |s, wl| {
            integ.camera_sample(origin, dir, wl, s, &rays).direct.x as f64
        })
    };
    let (m_glow, se_glow) = run(&Integrator::new(&scene, settings), 41);
    let (m_cos, se_cos) = run(&Integrator::new(&scene, settings).without_glow_sampling(), 42);
    let combined = (se_glow * se_glow + se_cos * se_cos).sqrt();
    assert!(
        (m_glow - m_cos).abs() < 4.0 * combined,
        "{m_glow} ± {se_glow} vs {m_cos} ± {se_cos}"
    );
    assert!(
        se_glow < 0.8 * se_cos,
        "standard error {se_glow} with the lobe vs {se_cos} without"
    );
}

#[test]
fn glow_sampling_at_medium_vertices_keeps_the_mean_of_double_scattering() {
    // Open water (no surfaces) with a point light 1 m ahead and 5 cm beside the camera ray, up to
    // two medium vertices: the second segment of a backscatter path is drawn either by the phase
    // function alone or from the mixture with the light's glow lobe. Both estimate the same double
    // scattering: the means agree within 4 combined standard errors, and the lobe lowers the
    // standard error, with HG g = 0.9 and with Fournier–Forand particles (B = 0.0183). At 4 × 10⁶
    // paths these read 70.086 ± 0.025 vs 70.038 ± 0.063 (HG) and 54.040 ± 0.022 vs 53.96 ± 0.60 (FF).
    let ff = PhaseFunction::FournierForand(FournierForand::from_backscatter_fraction(0.0183).unwrap());
    for (k, (phase, se_ratio)) in [(PhaseFunction::HenyeyGreenstein { g: 0.9 }, 0.8), (ff, 0.4)]
        .into_iter()
        .enumerate()
    {
        let (cam, pose) = camera();
        let scene = Scene::new(
            Geometry::new(vec![]),
            vec![],
            vec![],
            vec![Light::Point {
                position: Vec3::new(0.05, 1.0, 0.0),
                intensity: 10.0,
                spectrum: Spectrum::constant(1.0),
            }],
            medium(0.05, 0.6, phase),
            cam,
            pose,
        );
        let run = |max_depth, glow: bool, seed| {
            let settings = IntegratorSettings {
                max_depth,
                rr_depth: 8,
                equiangular: true,
                ..Default::default()
            };
            let integ = Integrator::new(&scene, settings);
            let integ = if glow { integ } else { integ.without_glow_sampling() };
            let rays = Cell::new(0);
            estimate(200_000, seed, |s, wl| {
                integ.camera_sample(Vec3::ZERO, Vec3::Y, wl, s, &rays).backscatter.x as f64
            })
        };
        let seed = 51 + 3 * k as u64;
        let (m_glow, se_glow) = run(2, true, seed);
        let (m_phase, se_phase) = run(2, false, seed + 1);
        let (m_single, _) = run(1, true, seed + 2);
        eprintln!(
            "{k}: double scattering with the lobe {m_glow} ± {se_glow}, phase only {m_phase} ± {se_phase}; single {m_single}"
        );
        let combined = (se_glow * se_glow + se_phase * se_phase).sqrt();
        assert!(
            (m_glow - m_phase).abs() < 4.0 * combined,
            "{k}: {m_glow} ± {se_glow} vs {m_phase} ± {se_phase}"
        );
        assert!(
            m_glow > 1.05 * m_single,
            "{k}: double scattering must matter: {m_glow} vs {m_single}"
        );
        assert!(
            se_glow < se_ratio * se_phase,
            "{k}: standard error {se_glow} with the lobe vs {se_phase} without"
        );
    }
}

#[test]
fn direct_is_clean_times_transmittance_and_the_layers_split_the_beauty() {
    // A grey plane 2 m ahead, lit by a point light, in grey water (σ_t = 0.5 1/m at every λ):
    // per sample D = J e^{−σ_t d} exactly, and D + B is the whole estimate.
    let plane = TriangleMesh::rectangle(0.0, 0.0, 2.0, 10.0, 10.0, 0);
    let (cam, pose) = camera();
    let scene = Scene::new(
        Geometry::new(vec![plane]),
        vec![Material::Diffuse {
            albedo: Texture::Constant(Vec3::splat(0.5)),
        }],
        vec![],
        vec![Light::Point {
            position: Vec3::new(0.3, 0.0, 0.5),
            intensity: 3.0,
            spectrum: Spectrum::constant(1.0),
        }],
        medium(0.2, 0.3, PhaseFunction::HenyeyGreenstein { g: 0.8 }),
        cam,
        pose,
    );
    let integ = Integrator::new(&scene, IntegratorSettings::default());
    let rays = Cell::new(0);
    for i in 0..500 {
        let mut s = Sampler::new(5, i, 0);
        let wl = SampledWavelengths::sample_uniform(s.next_f32());
        let out = integ.camera_sample(Vec3::ZERO, Vec3::Z, wl, &mut s, &rays);
        let t = (-0.5f32 * 2.0).exp();
        let hit = out.first_hit.expect("the plane is in view");
        assert!((hit.range - 2.0).abs() < 1e-5);
        for k in 0..4 {
            assert!(
                (out.direct[k] - out.clean[k] * t).abs() <= 1e-5 * out.clean[k].max(1e-6),
                "{out:?}"
            );
            assert!((out.transmittance[k] - t).abs() < 1e-6);
        }
    }
}

#[test]
fn a_glass_sphere_in_a_furnace_neither_creates_nor_destroys_radiance() {
    // A smooth dielectric sphere (n = 1.5) inside a uniformly emitting black enclosure: radiance inside
    // the glass is n² Le, and every ray leaving it carries Le again. This catches any loss or gain at
    // the interface: reflection/refraction choices whose weights do not sum to one, radiance scaled
    // by 1/η² on the way in but not by η² on the way out, paths lost to total internal reflection.
    let mut enclosure = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(2.0), true, 0);
    enclosure.emission = Some(0);
    let sphere = TriangleMesh::sphere(Vec3::new(0.0, 0.0, 1.0), 0.5, 64, 128, 1);
    let (cam, pose) = camera();
    let scene = Scene::new(
        Geometry::new(vec![enclosure, sphere]),
        vec![
            Material::Diffuse {
                albedo: Texture::Constant(Vec3::ZERO),
            },
            Material::Dielectric { ior: 1.5 },
        ],
        vec![Emission {
            radiance: 1.0,
            spectrum: Spectrum::constant(1.0),
            two_sided: false,
        }],
        vec![],
        HomogeneousMedium::vacuum(),
        cam,
        pose,
    );
    let integ = Integrator::new(
        &scene,
        IntegratorSettings {
            max_depth: 200,
            rr_depth: 200,
            equiangular: true,
            ..Default::default()
        },
    );
    let rays = Cell::new(0);
    for (i, x) in [0.0f32, 0.3, 0.45].into_iter().enumerate() {
        // Rays toward the sphere's centre, half way out and near its rim.
        let dir = Vec3::new(x, 0.0, 1.0).normalize();
        let (mean, se) = estimate(20_000, 41 + i as u64, |s, wl| {
            total(&integ.camera_sample(Vec3::ZERO, dir, wl, s, &rays)).x as f64
        });
        assert!((mean - 1.0).abs() < 4.0 * se + 1e-4, "offset {x}: {mean} ± {se}");
    }
}

#[test]
fn the_suns_medium_glow_lobe_keeps_the_mean_and_lowers_the_noise_of_backscatter() {
    // The base scene of the enhancement datasets lit by the sun alone (coastal Jerlov 3C water with
    // HG g = 0.9 particles, a flat surface 2.5 m above the floor, the sun at 55°). A camera ray
    // 1 m above the floor, looking down at 30°; its B up to 4 scattering vertices, where a
    // phase-sampled direction turns toward the sun only rarely and the next NEE then weighs it by
    // the forward peak. Drawn also from the sun's lobes (at diffuse and medium vertices), B keeps
    // its mean (4 combined standard errors, against plain phase and cosine sampling: an
    // independent estimator of the same integral) and its standard error falls (6.376 ± 0.047
    // against 6.216 ± 0.138 at these seeds, 200 000 paths each: 0.34 times; asserted below 0.6).
    use turbid_render::build::{build_scene, load_description};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/enhance-seafloor.toml");
    let mut desc = load_description(&path).unwrap();
    desc.lights.clear();
    desc.sky = None;
    desc.render.resolution = [8, 6];
    desc.render.estimator = turbid_render::description::EstimatorKind::Paths;
    desc.render.backscatter_kernel = None;
    desc.water.surface_z = Some(2.5);
    desc.water.phase = Some(PhaseFunction::HenyeyGreenstein { g: 0.9 });
    let scene = build_scene(&desc, &path).unwrap();
    let settings = IntegratorSettings {
        max_depth: 4,
        rr_depth: 8,
        equiangular: true,
        ..Default::default()
    };
    let (origin, dir) = (Vec3::new(0.0, -1.0, 1.0), Vec3::new(0.0, 3f32.sqrt(), -1.0).normalize());
    let run = |glow: bool, seed| {
        let integ = Integrator::new(&scene, settings);
        let integ = if glow { integ } else { integ.without_glow_sampling() };
        let rays = Cell::new(0);
        estimate(200_000, seed, |s, wl| {
            integ.camera_sample(origin, dir, wl, s, &rays).backscatter.x as f64
        })
    };
    let (m_glow, se_glow) = run(true, 61);
    let (m_plain, se_plain) = run(false, 62);
    eprintln!("B with the sun's lobe {m_glow} ± {se_glow}, without {m_plain} ± {se_plain}");
    let combined = (se_glow * se_glow + se_plain * se_plain).sqrt();
    assert!(
        (m_glow - m_plain).abs() < 4.0 * combined,
        "{m_glow} ± {se_glow} vs {m_plain} ± {se_plain}"
    );
    assert!(
        se_glow < 0.6 * se_plain,
        "standard error {se_glow} with the lobe vs {se_plain} without"
    );
}
