//! Sun, sky and sea surface: physics checks against independent references
//! (closed-form Fresnel/Beer–Lambert, 1-D quadrature, Quan & Fry's index), energy conservation of
//! the caustic field, flicker contrast against depth and turbidity, and convergence.

use std::path::Path;

use glam::Vec3;
use turbid_core::refractive_index::{AIR_INDEX, water_quan_fry};
use turbid_render::build::{build_scene, parse_description};
use turbid_render::render::{RenderOptions, render};
use turbid_render::scene::Scene;
use turbid_render::spectrum::SampledWavelengths;
use turbid_render::sun::caustics::{CausticField, CausticSettings};
use turbid_render::sun::sky::Sky;
use turbid_render::sun::solar::Sun;
use turbid_render::sun::surface::WaterIndex;
use turbid_render::sun::waves::{SeaParams, WaveField, WaveSpectrum, capillary_max_index};
use turbid_render::sun::{SeaSurface, SunSky};
use turbid_render::testing::simpson;

fn sea(seed: u64) -> SeaParams {
    SeaParams {
        wind_m_s: 5.0,
        wind_direction: 0.3,
        tile_m: 2.0,
        max_index: capillary_max_index(2.0),
        spectrum: WaveSpectrum::Phillips,
        seed,
    }
}

fn sun(elevation_deg: f32) -> Sun {
    Sun::new(elevation_deg.to_radians(), 0.4, 0.53f32.to_radians(), 900.0)
}

/// Independent unpolarised Fresnel reflectance (Born & Wolf §1.5.2) from a medium of index 1 into n.
fn fresnel_r(cos_i: f64, n: f64) -> f64 {
    let sin_t2 = (1.0 - cos_i * cos_i) / (n * n);
    let cos_t = (1.0 - sin_t2).sqrt();
    let rs = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    let rp = (n * cos_i - cos_t) / (n * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

fn n_water(lambda: f64) -> f64 {
    water_quan_fry(lambda, 15.0, 35.0) / AIR_INDEX
}

fn mean_plane(img: &turbid_core::Image, name: &str) -> f64 {
    let p = img.plane(name).expect("layer");
    p.iter().map(|&v| v as f64).sum::<f64>() / p.len() as f64
}

fn luminance(img: &turbid_core::Image, layer: &str) -> f64 {
    0.2126 * mean_plane(img, &format!("{layer}.R"))
        + 0.7152 * mean_plane(img, &format!("{layer}.G"))
        + 0.0722 * mean_plane(img, &format!("{layer}.B"))
}

fn options(scene_spp: u32, seed: u64, max_depth: u32) -> RenderOptions {
    let mut o = RenderOptions::preview();
    o.spp = scene_spp;
    o.seed = seed;
    o.integrator.max_depth = max_depth;
    o
}

fn scene_from(text: &str) -> (turbid_render::description::SceneDescription, Scene) {
    let path = Path::new("sun-test.toml");
    let desc = parse_description(text, path).expect("valid scene");
    let scene = build_scene(&desc, path).expect("builds");
    (desc, scene)
}

/// Sun at the zenith, flat surface, white Lambertian floor 3 m down in purely absorbing water: the
/// clean layer J = ρ/π E_d with E_d = E⊥ S_sun T(0) e^{−a·3} + ∫ L_sky S_sky T(θ_a) e^{−a·3/cos θ_w}
/// cos θ_a dω_a (1-D quadrature here, Fresnel written out independently). Monte Carlo: 262 144
/// samples; the light choice and wavelength sampling give a relative standard error ≈ 0.25 %, so
/// the 1 % bound is 4σ (fixed seed).
#[test]
fn zenith_sun_through_a_flat_surface_gives_the_analytic_floor_irradiance() {
    let text = r#"
[render]
resolution = [16, 16]
[camera]
position = [0.0, 0.0, 0.5]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_deg = 20.0
[water]
absorption = { wavelengths = [380, 500, 600, 720], values = [0.05, 0.03, 0.25, 0.6] }
scattering = 0.0
surface_z = 3.0
[sun]
elevation_deg = 90.0
irradiance_w_m2 = 900.0
[sky]
irradiance_w_m2 = 100.0
[[objects]]
shape = { type = "rectangle", center = [0.0, 0.0, 0.0], size = [6.0, 6.0] }
material = { type = "diffuse", albedo = [1.0, 1.0, 1.0] }
"#;
    let (_, scene) = scene_from(text);
    let frame = render(&scene, &options(1024, 7, 1)).expect("renders");
    let rendered = luminance(&frame.image, "clean");

    let a = |l: f64| -> f64 {
        let (w, v) = ([380.0, 500.0, 600.0, 720.0], [0.05, 0.03, 0.25, 0.6]);
        let k = (0..3).find(|&k| l <= w[k + 1]).unwrap_or(2);
        v[k] + (v[k + 1] - v[k]) * (l - w[k]) / (w[k + 1] - w[k])
    };
    let s_sun = Sun::new(1.0, 0.0, 0.01, 1.0).spectrum;
    let s_sky = Sky::uniform(1.0).spectrum;
    let (mut num, mut den) = (0.0, 0.0);
    let mut l = 380.0;
    while l <= 720.0 {
        let n = n_water(l);
        let rho = turbid_render::rgb_spectrum::reflectance(Vec3::ONE, l as f32) as f64;
        let r0 = ((n - 1.0) / (n + 1.0)).powi(2);
        let e_sun = 900.0 * s_sun.eval(l as f32) as f64 * (1.0 - r0) * (-a(l) * 3.0).exp();
        let steps = 4000;
        let mut e_sky = 0.0;
        for i in 0..steps {
            let th = (i as f64 + 0.5) / steps as f64 * std::f64::consts::FRAC_PI_2;
            let (sa, ca) = th.sin_cos();
            let cw = (1.0 - (sa / n).powi(2)).sqrt();
            e_sky += (1.0 - fresnel_r(ca, n)) * (-a(l) * 3.0 / cw).exp() * ca * sa * 2.0 * std::f64::consts::PI;
        }
        e_sky *=
            std::f64::consts::FRAC_PI_2 / steps as f64 * 100.0 / std::f64::consts::PI * s_sky.eval(l as f32) as f64;
        let j = rho / std::f64::consts::PI * (e_sun + e_sky);
        let y = turbid_render::cie::xyz_bar(l as f32).y as f64;
        num += y * j;
        den += y;
        l += 1.0;
    }
    let analytic = num / den;
    let rel = rendered / analytic - 1.0;
    println!("zenith sun: rendered Y(J) = {rendered:.5}, analytic {analytic:.5}, relative {rel:+.4}");
    assert!(rel.abs() < 0.01, "rendered {rendered} vs analytic {analytic}");
}

/// Seen from below through a flat surface, the sky ends at asin(1/n(λ)) (Quan & Fry index, here
/// computed independently): scanning the zenith angle in 0.005° steps, the last direction that
/// still sees the sky and the first that is totally reflected bracket the critical angle, at three
/// wavelengths — and the edge moves with dispersion.
#[test]
fn snells_window_edge_is_at_the_critical_angle_per_wavelength() {
    let ss = SunSky::new(
        None,
        Sky::uniform(100.0),
        WaterIndex::SEA_WATER,
        0.0,
        SeaSurface::Flat,
        0.0,
    );
    let step = 0.005f64;
    let mut edges = Vec::new();
    for lambda in [400.0f64, 550.0, 700.0] {
        let wl = SampledWavelengths::fixed([lambda as f32; 4]);
        let critical = (1.0 / n_water(lambda)).asin().to_degrees();
        let mut edge = None;
        let mut th = 45.0f64;
        while th < 52.0 {
            let r = th.to_radians();
            let dir = Vec3::new(r.sin() as f32, 0.0, r.cos() as f32);
            let ev = ss.from_below(Vec3::new(0.0, 0.0, 0.0), dir, &wl, true, 0.999_999);
            let sees_sky = ev.emitted.x > 0.0;
            if !sees_sky {
                assert!(
                    ev.reflected.is_some() && (ev.weight.x - 1.0).abs() < 1e-5,
                    "total internal reflection at {th}°"
                );
                edge = Some(th);
                break;
            }
            th += step;
        }
        let edge = edge.expect("an edge below 52°");
        println!("λ = {lambda} nm: window edge {edge:.3}°, asin(1/n) = {critical:.3}°");
        assert!(
            edge >= critical && edge - step <= critical + 1e-3,
            "edge {edge} vs critical {critical}"
        );
        edges.push(edge);
    }
    assert!(
        edges[0] < edges[1] && edges[1] < edges[2],
        "dispersion: n falls with λ, the window widens"
    );
}

/// The mean horizontal sun irradiance over a level equals under waves and under a flat surface
/// within 2 % (waves redistribute light, they do not create it), at 1 m and at 4 m.
#[test]
fn waves_conserve_the_mean_downwelling_irradiance() {
    let settings = CausticSettings {
        cells: 128,
        levels: 6,
        photons_per_cell: 4,
        seed: 1,
    };
    let idx = WaterIndex::SEA_WATER;
    let waves = SunSky::with_waves(
        Some(sun(55.0)),
        Sky::dark(),
        idx,
        5.0,
        WaveField::new(&sea(4)),
        0.7,
        0.5,
        &settings,
    );
    let flat = SunSky::new(Some(sun(55.0)), Sky::dark(), idx, 5.0, SeaSurface::Flat, 0.0);
    let wl = SampledWavelengths::fixed([450.0, 520.0, 600.0, 680.0]);
    for depth in [1.0f32, 4.0] {
        let n = 200;
        let (mut w, mut f) = (0.0f64, 0.0f64);
        for j in 0..n {
            for i in 0..n {
                let x = Vec3::new(
                    (i as f32 + 0.5) * 2.0 / n as f32,
                    (j as f32 + 0.5) * 2.0 / n as f32,
                    5.0 - depth,
                );
                let a = waves.sun_sample(x, &wl).expect("under water");
                let b = flat.sun_sample(x, &wl).expect("under water");
                w += (a.li.y * a.wi.z) as f64;
                f += (b.li.y * b.wi.z) as f64;
            }
        }
        let rel = w / f - 1.0;
        println!("depth {depth} m: mean irradiance waves/flat − 1 = {rel:+.4}");
        assert!(rel.abs() < 0.02, "waves {w} vs flat {f}");
    }
}

const FLOOR_SCENE: &str = r#"
[render]
resolution = [16, 16]
[camera]
position = [1.0, 1.0, 0.3]
look_at = [1.0, 1.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_deg = 60.0
[water]
preset = "WATER"
surface_z = DEPTH
[sun]
elevation_deg = 70.0
irradiance_w_m2 = 900.0
[sky]
irradiance_w_m2 = 100.0
[surface]
waves = "phillips"
wind_m_s = 5.0
wave_seed = 3
[caustics]
cells = 256
levels = 2
photons_per_cell = 4
depth_m = DEPTH
[[objects]]
shape = { type = "rectangle", center = [1.0, 1.0, 0.0], size = [8.0, 8.0] }
material = { type = "diffuse", albedo = [1.0, 1.0, 1.0] }
"#;

/// Caustic cells per side of the 2 m tile in the flicker test: 2 mm, below the sun disc's blur at
/// the shallowest depth (0.53°/n ≈ 6.9 mrad: 7 mm at 1 m) and 8 per shortest (1.73 cm) wave.
const FLICKER_CELLS: usize = 1024;

/// Flicker contrast std/mean of the irradiance on a flat white floor over space and three times.
/// The fluctuating part is the unscattered sun through the waves — the caustic field at the floor
/// times the Beer–Lambert transmittance of the beam (luminance-weighted, 1 nm quadrature); the mean
/// is the whole light the path tracer brings to the floor (π × the clean layer's luminance of a
/// white floor: caustic sun, sky and multiply scattered light). The scattered light's own pattern,
/// blurred over the scattering length, is counted in the mean only. The photon noise of the
/// caustic field would add to the variance, so the variance is the covariance of two fields traced
/// with independent photons on the same surface (their noise is uncorrelated): unbiased.
/// Returns (contrast, the noise-inflated contrast of one field).
fn floor_contrast(water: &str, depth: f32) -> (f64, f64) {
    let text = FLOOR_SCENE
        .replace("WATER", water)
        .replace("DEPTH", &format!("{depth:.2}"));
    let path = Path::new("floor.toml");
    let mut desc = parse_description(&text, path).expect("valid");
    let (mut a_all, mut b_all) = (Vec::new(), Vec::new());
    let mut total = 0.0;
    let times = [0.0f32, 0.4, 0.8];
    for t in times {
        if let Some(s) = desc.surface.as_mut() {
            s.time_s = t;
        }
        let scene = build_scene(&desc, path).expect("builds");
        let f = render(&scene, &options(16, 1, 4)).expect("renders");
        total += std::f64::consts::PI * luminance(&f.image, "clean") / times.len() as f64;
        let ss = scene.sun_sky.as_ref().expect("sun");
        // Luminance-weighted Beer–Lambert factor of the beam and its unattenuated spectrum.
        let wl = SampledWavelengths::fixed([550.0; 4]);
        let probe = ss.sun_sample(Vec3::new(0.0, 0.0, 0.0), &wl).expect("under water");
        let (mut num, mut den) = (0.0f64, 0.0f64);
        let mut l = 380.0f32;
        while l <= 720.0 {
            let y = turbid_render::cie::xyz_bar(l).y as f64;
            let sigma_t = scene.medium.sigma_a.eval(l) + scene.medium.sigma_s.eval(l);
            let s_sun = ss.sun.as_ref().map_or(0.0, |s| s.spectrum.eval(l) * s.irradiance) as f64;
            num += y * s_sun * (-(sigma_t * probe.dist) as f64).exp();
            den += y;
            l += 1.0;
        }
        let beam = num / den;
        let SeaSurface::Waves { grid, .. } = &ss.surface else {
            panic!("waves")
        };
        let sun = ss.sun.as_ref().expect("sun");
        let n = WaterIndex::SEA_WATER.relative(550.0);
        for (seed, out) in [(11u64, &mut a_all), (12, &mut b_all)] {
            let settings = CausticSettings {
                cells: FLICKER_CELLS,
                levels: 2,
                photons_per_cell: 4,
                seed,
            };
            let field = CausticField::trace(grid, depth, 0.0, sun, n, &settings);
            out.extend(field.level(1).iter().map(|&e| e as f64 * beam));
        }
    }
    let len = a_all.len() as f64;
    let (ma, mb) = (a_all.iter().sum::<f64>() / len, b_all.iter().sum::<f64>() / len);
    let cov = a_all.iter().zip(&b_all).map(|(a, b)| (a - ma) * (b - mb)).sum::<f64>() / len;
    let var_a = a_all.iter().map(|a| (a - ma).powi(2)).sum::<f64>() / len;
    (cov.max(0.0).sqrt() / total, var_a.sqrt() / total)
}

/// Flicker contrast against depth (1, 2, 4, 8 m) in clear water and against turbidity at 2 m:
/// strictly falling in both. Why the shallow end depends on the short waves: a component of slope s
/// and wavenumber k focuses sunlight at ≈ n/((n−1) s k), and the curvature of a k⁻⁴ sea is carried
/// by its shortest waves. With the sea cut at the capillary–gravity transition (1.73 cm) they focus
/// within tens of centimetres and the contrast is largest at 1 m; a sea of only the waves longer
/// than ~15 cm (`max_wave_index = 13` on this tile) focuses near 2 m and its contrast rises from
/// 1 m to 2 m (1.08 → 1.22 in this test) — the behaviour of the earlier, slope-selected sea. Printed as the report's table:
/// `cargo test --release -p turbid-render --test sun flicker -- --nocapture`.
#[test]
fn flicker_contrast_falls_with_depth_and_with_turbidity() {
    let mut depth_curve = Vec::new();
    for d in [1.0f32, 2.0, 4.0, 8.0] {
        let (c, noisy) = floor_contrast("clear-ocean", d);
        println!("clear-ocean, depth {d} m: flicker contrast {c:.4} (one noisy field: {noisy:.4})");
        depth_curve.push(c);
    }
    let mut turbidity_curve = Vec::new();
    for w in ["clear-ocean", "jerlov-3C", "jerlov-9C"] {
        let (c, noisy) = floor_contrast(w, 2.0);
        println!("{w}, depth 2 m: flicker contrast {c:.4} (one noisy field: {noisy:.4})");
        turbidity_curve.push(c);
    }
    for k in 0..3 {
        assert!(depth_curve[k + 1] < depth_curve[k], "depth curve {depth_curve:?}");
    }
    for k in 0..2 {
        assert!(
            turbidity_curve[k + 1] < turbidity_curve[k],
            "turbidity curve {turbidity_curve:?}"
        );
    }
}

/// The caustic field converges: the RMS difference from a 256-photons-per-cell reference falls as
/// the effort grows (1, 4, 16 photons per cell), by at least 2× from 1 to 16 (the jitter of a
/// stratified lattice; the reference has its own seed).
#[test]
fn caustic_field_converges_with_photons_per_cell() {
    let field = WaveField::new(&sea(5));
    let grid = field.grid(0.3, field.grid_nodes());
    let s = sun(65.0);
    let n = WaterIndex::SEA_WATER.relative(550.0);
    let settings = |ppc: u32, seed: u64| CausticSettings {
        cells: 64,
        levels: 3,
        photons_per_cell: ppc,
        seed,
    };
    let reference = CausticField::trace(&grid, 3.0, 0.0, &s, n, &settings(256, 99));
    let mut errors = Vec::new();
    for ppc in [1u32, 4, 16] {
        let f = CausticField::trace(&grid, 3.0, 0.0, &s, n, &settings(ppc, 1));
        let (r, v) = (reference.level(2), f.level(2));
        let mean = r.iter().sum::<f32>() / r.len() as f32;
        let rms = (r.iter().zip(v).map(|(a, b)| (a - b).powi(2)).sum::<f32>() / r.len() as f32).sqrt() / mean;
        println!("{ppc} photons per cell: relative RMS error {rms:.4}");
        errors.push(rms);
    }
    assert!(errors[1] < errors[0] && errors[2] < errors[1], "{errors:?}");
    assert!(errors[2] < 0.5 * errors[0], "{errors:?}");
}

/// Bad values are errors naming the file and the key.
#[test]
fn bad_sun_sky_and_surface_values_are_rejected() {
    let base = r#"
[camera]
position = [0.0, 0.0, 1.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_deg = 40.0
[water]
preset = "clear-ocean"
surface_z = 3.0
"#;
    for (extra, key) in [
        ("[sun]\nelevation_deg = -5.0\n", "sun.elevation_deg"),
        (
            "[sun]\nelevation_deg = 40.0\nirradiance_w_m2 = -1.0\n",
            "sun.irradiance_w_m2",
        ),
        ("[sky]\nirradiance_w_m2 = nan\n", "sky.irradiance_w_m2"),
        (
            "[sun]\nelevation_deg = 40.0\n[surface]\nwaves = \"phillips\"\nwind_m_s = 0.0\n",
            "surface.wind_m_s",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[surface]\nwaves = \"phillips\"\ntile_m = -2.0\n",
            "surface.tile_m",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[surface]\nwaves = \"phillips\"\n[caustics]\ncells = 1\n",
            "caustics.cells",
        ),
        ("[surface]\nwaves = \"phillips\"\n", "surface"),
        (
            "[sun]\nelevation_deg = 40.0\n[sky]\nmodel = \"preetham\"\nturbidity = 1.5\n",
            "sky.turbidity",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[sky]\nmodel = \"preetham\"\nturbidity = 10.5\n",
            "sky.turbidity",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[sky]\nmodel = \"preetham\"\nturbidity = nan\n",
            "sky.turbidity",
        ),
        ("[sky]\nmodel = \"preetham\"\nturbidity = 3.0\n", "sky.model"),
        (
            "[sun]\nelevation_deg = 40.0\n[sky]\nmodel = \"uniform\"\n",
            "sky.irradiance_w_m2",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[surface]\nwaves = \"jonswap\"\nfetch_km = 0.0\n",
            "surface.fetch_km",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[surface]\nwaves = \"jonswap\"\njonswap_gamma = 0.5\n",
            "surface.jonswap_gamma",
        ),
        (
            "[sun]\nelevation_deg = 40.0\n[surface]\nwaves = \"phillips\"\nmax_wave_index = 300\n",
            "surface.max_wave_index",
        ),
    ] {
        let text = format!("{base}{extra}");
        let path = Path::new("bad-sun.toml");
        let desc = parse_description(&text, path).expect("parses");
        let err = build_scene(&desc, path)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("bad-sun.toml") && err.contains(key), "{extra:?}: {err}");
    }
    let no_surface = base.replace("surface_z = 3.0\n", "") + "[sun]\nelevation_deg = 40.0\n";
    let path = Path::new("bad-sun.toml");
    let desc = parse_description(&no_surface, path).expect("parses");
    let err = build_scene(&desc, path)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("surface_z"), "{err}");
    let unknown = format!("{base}[sun]\nelevation_deg = 40.0\nazimuth = 3.0\n");
    assert!(parse_description(&unknown, path).is_err());
}

/// The caustic field (and so every frame) is bit-identical whatever the thread count.
#[test]
fn caustic_field_is_identical_for_any_thread_count() {
    let field = WaveField::new(&sea(8));
    let settings = CausticSettings {
        cells: 64,
        levels: 3,
        photons_per_cell: 4,
        seed: 2,
    };
    let n = WaterIndex::SEA_WATER.relative(550.0);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let grid = field.grid(0.5, field.grid_nodes());
            CausticField::trace(&grid, 2.0, 0.0, &sun(50.0), n, &settings).irradiance
        })
    };
    let (a, b) = (build(1), build(3));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

/// Preetham et al. (1999), Appendix A.2, against values evaluated independently from the paper's
/// formulas (Python, f64): the Perez luminance coefficients and F at T = 2.5, the zenith luminance
/// at (T, θ_s) = (2, 0°) and (5, 40°), and the zenith chromaticity at θ_s = 0 (only the matrices'
/// last column contributes: x = 2·0.00394 + 0.25886, y = 2·0.00516 + 0.26688 at T = 2).
#[test]
fn preetham_formulas_match_the_paper() {
    use turbid_render::sun::sky::{
        perez, preetham_perez_luminance, preetham_zenith_chromaticity, preetham_zenith_luminance,
    };
    let c = preetham_perez_luminance(2.5);
    for (a, b) in c.iter().zip([-1.01625f32, -0.461, 5.26835, -2.2756, 0.2028]) {
        assert!((a - b).abs() < 1e-5, "{c:?}");
    }
    assert!((perez(&c, 0.5, 0.3) - 2.292_086).abs() < 1e-4);
    assert!((perez(&c, 1.0, 30f32.to_radians()) - 0.988_399).abs() < 1e-4);
    let yz = preetham_zenith_luminance(2.0, 0.0);
    assert!((yz - 15.500_67).abs() < 2e-3, "{yz}");
    let yz = preetham_zenith_luminance(5.0, 40f32.to_radians());
    assert!((yz - 14.269_14).abs() < 2e-3, "{yz}");
    let (x, y) = preetham_zenith_chromaticity(2.0, 0.0);
    assert!((x - 0.26674).abs() < 1e-5 && (y - 0.27720).abs() < 1e-5, "{x} {y}");
    // Without an irradiance the zenith radiance is Y_z (kcd/m²) × 1000 / 683 lm/W.
    let absolute = Sky::preetham(2.0, Vec3::Z, None);
    assert!(
        (absolute.radiance - 15.500_67 * 1000.0 / 683.0).abs() < 5e-3,
        "{}",
        absolute.radiance
    );
    // The circumsolar sky is brighter than the zenith, which is brighter than the antisolar sky
    // at the same zenith angle.
    let sky = Sky::preetham(3.0, Vec3::new(0.0, 0.6, 0.8), Some(100.0));
    let p = sky.preetham.as_ref().expect("preetham");
    let near = p.relative(Vec3::new(0.0, 0.62, 0.78).normalize());
    let anti = p.relative(Vec3::new(0.0, -0.6, 0.8));
    assert!(near > 1.0 && 1.0 > anti, "{near} {anti}");
}

/// A SplitMix64 stream for the tests' own Monte Carlo.
struct SplitMix(u64);
impl SplitMix {
    fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// The Preetham sky's energy: (1) its horizontal irradiance above the water, by a θ–φ midpoint
/// quadrature of its radiance (1000 × 2000), is the scene's `irradiance_w_m2` within 0.2 %; (2) the
/// importance-sampled sky next-event estimate just below a flat surface, E = mean(li cos θ_w) over
/// 400 000 samples at 550 nm, equals the quadrature ∫ T(θ_a) L(ω_a) cos θ_a dω_a (étendue:
/// n² cos θ_w dω_w = cos θ_a dω_a; Fresnel written out independently) within 4 standard errors, for
/// a clear (T = 2) and a hazy (T = 8) sky with the sun at 30° elevation.
#[test]
fn preetham_sky_irradiance_matches_quadrature() {
    for t in [2.0f32, 8.0] {
        let to_sun = turbid_render::sun::solar::direction_from_angles(30f32.to_radians(), 0.7);
        let sky = Sky::preetham(t, to_sun, Some(120.0));
        let (nt, np) = (1000usize, 2000usize);
        let n = n_water(550.0);
        let (mut e_air, mut e_water) = (0.0f64, 0.0f64);
        for i in 0..nt {
            let th = (i as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
            let (st, ct) = th.sin_cos();
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                let d = Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, ct as f32);
                let l = sky.radiance_toward(d) as f64 * ct * st;
                e_air += l;
                e_water += l * (1.0 - fresnel_r(ct, n));
            }
        }
        let dw = std::f64::consts::FRAC_PI_2 / nt as f64 * 2.0 * std::f64::consts::PI / np as f64;
        let (e_air, e_water) = (e_air * dw, e_water * dw);
        assert!(
            (e_air / 120.0 - 1.0).abs() < 2e-3,
            "T {t}: sky irradiance {e_air} vs 120"
        );

        let ss = SunSky::new(None, sky, WaterIndex::SEA_WATER, 1.0, SeaSurface::Flat, 0.0);
        let wl = SampledWavelengths::fixed([550.0; 4]);
        let mut rng = SplitMix(t as u64);
        let count = 400_000;
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for _ in 0..count {
            let u = glam::Vec2::new(rng.next_f32(), rng.next_f32());
            let v = ss
                .sky_sample(Vec3::ZERO, &wl, u)
                .map_or(0.0, |s| (s.li.x * s.wi.z) as f64 / ss.sky.spectrum.eval(550.0) as f64);
            sum += v;
            sum2 += v * v;
        }
        let mean = sum / count as f64;
        let se = ((sum2 / count as f64 - mean * mean) / count as f64).sqrt();
        println!("Preetham T = {t}: below-surface irradiance {mean:.4} ± {se:.4} (1σ), quadrature {e_water:.4}");
        assert!((mean - e_water).abs() < 4.0 * se, "T {t}: {mean} ± {se} vs {e_water}");
    }
}

/// JONSWAP (Hasselmann et al. 1973): S(ω) peaks at ω_p = 22 (g²/(U F))^(1/3) (argmax on a 10⁻⁴ ω_p
/// grid), its integral matches an independent Simpson quadrature of the formula written out here
/// (0.1 %), and the lattice sea's expected variance Σ E[a²]/2 (the directional spectrum, changed
/// to wave vectors by the dispersion relation and summed over a 400 m tile's lattice) matches the
/// same 1-D integral over the lattice's band of ω within 1 %.
#[test]
fn jonswap_spectrum_peaks_at_its_peak_frequency_and_integrates_correctly() {
    use turbid_render::sun::waves::{dispersion, jonswap, jonswap_directional, jonswap_peak_frequency};
    let (u, fetch, gamma) = (8.0f32, 20_000.0f32, 3.3f32);
    let g = 9.81f64;
    let wp = 22.0 * (g * g / (u as f64 * fetch as f64)).cbrt();
    assert!((jonswap_peak_frequency(u, fetch) as f64 / wp - 1.0).abs() < 1e-6);
    let steps = 20_000;
    let (mut best, mut arg) = (0.0f32, 0.0f64);
    for i in 1..steps {
        let w = wp * (0.5 + 1.5 * i as f64 / steps as f64);
        let s = jonswap(w as f32, u, fetch, gamma);
        if s > best {
            best = s;
            arg = w;
        }
    }
    assert!((arg / wp - 1.0).abs() < 1e-4 * 1.5 + 1e-6, "peak at {arg} vs ω_p {wp}");
    // Independent formula (f64) and Simpson's rule.
    let s_ref = |w: f64| -> f64 {
        let alpha = 0.076 * ((u * u) as f64 / (fetch as f64 * g)).powf(0.22);
        let sigma = if w <= wp { 0.07 } else { 0.09 };
        let r = (-(w - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
        alpha * g * g / w.powi(5) * (-1.25 * (wp / w).powi(4)).exp() * (gamma as f64).powf(r)
    };
    let (a, b) = (0.3 * wp, 6.0 * wp);
    let ours = simpson(|w| jonswap(w as f32, u, fetch, gamma) as f64, a, b, 20_000);
    let reference = simpson(s_ref, a, b, 20_000);
    assert!((ours / reference - 1.0).abs() < 1e-3, "{ours} vs {reference}");
    // The lattice of a 400 m tile up to index 256: k up to 4.02 rad/m.
    let tile = 400.0f32;
    let dk = 2.0 * std::f32::consts::PI / tile;
    let m = 256i32;
    let wind = glam::Vec2::new(0.6, 0.8);
    let mut lattice = 0.0f64;
    for i in -m..=m {
        for j in -m..=m {
            let k = glam::Vec2::new(i as f32, j as f32) * dk;
            if k.length() <= m as f32 * dk * (1.0 + 1e-6) {
                lattice += (jonswap_directional(k, wind, u, fetch, gamma) * dk * dk) as f64;
            }
        }
    }
    let band = simpson(s_ref, 0.05 * wp, dispersion(m as f32 * dk) as f64, 20_000);
    println!(
        "JONSWAP U = {u} m/s, F = {} km: ω_p = {wp:.4} rad/s, lattice variance {lattice:.5} m², ∫S dω {band:.5} m²",
        fetch / 1000.0
    );
    assert!((lattice / band - 1.0).abs() < 0.01, "{lattice} vs {band}");
}
