//! Sun and sky above a (possibly wavy) sea surface: Fresnel transmission, Snell's window, total
//! internal reflection, and the sun's caustics and light shafts under waves.
//!
//! # Parts
//! - [`solar`]: the sun disc (0.53°, ASTM G173 direct spectrum, irradiance in W/m²).
//! - [`sky`]: a uniform or Preetham (1999) sky with the G173 diffuse spectrum.
//! - [`surface`]: the interface optics (Fresnel, Snell, n² radiance scaling, the critical angle).
//! - [`waves`]: the wind sea (Phillips or JONSWAP): a periodic, seeded, time-varying height field.
//! - [`caustics`]: light tracing of the sun through the waves into a periodic irradiance grid.
//!
//! # How it enters the integrator (and why I = D + B and D = J·t still hold)
//! The sun and the sky are two more light entries of next-event estimation
//! ([`crate::light::sampling::LightSet`]), used at diffuse surface vertices and at scattering
//! points in the water exactly like the other lights, so they feed D (through J) and B by the same
//! estimator; nothing is added after the split.
//! - Sun: incident radiance E⊥ S(λ) E_beam(x) along the refracted beam, times the Beer–Lambert
//!   transmittance to the mean surface and a shadow ray. Flat surface: E_beam = T(θ_a) cos θ_a /
//!   cos θ_w, exact per wavelength ([`surface::flat_sun_beam`]). Waves: E_beam = Ê_h(x)/|d_z| from
//!   the caustic grid (its bias is stated in [`caustics`]).
//! - Sky: directions sampled inside the largest Snell's window of the rendered wavelengths
//!   (cosine-weighted for a uniform sky, warped by a table of the sky seen through the window for a
//!   Preetham sky); radiance n²(λ) T(θ_a, λ) L_sky(θ_a(λ)) S_sky(λ) (0 outside the window at that
//!   λ). The sky is seen through the mean (flat) surface: waves barely change the sky's light below.
//! - Paths that reach the surface from below: Fresnel reflection (total outside Snell's window)
//!   continues the path. Only a purely specular chain from the camera (camera, dielectrics, the
//!   surface) also collects the sky and the sun disc through the refraction — after a diffuse or
//!   medium vertex, sun and sky are already counted by next-event estimation, so counting them
//!   again would double them. The camera's view of the surface uses the wave normals; paths after
//!   a non-specular vertex see the mean flat surface, like the sky estimate.
//!
//! A camera ray that reaches the surface has the surface as its first surface: J is the radiance
//! leaving the surface toward the camera (sky, sun and the reflected water) and D = T(t_s) J.

pub mod caustics;
pub mod sky;
pub mod solar;
pub mod surface;
pub mod waves;

use glam::{Vec2, Vec3, Vec4};

use crate::material::reflect;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use caustics::{CausticField, CausticSettings};
use sky::Sky;
use solar::Sun;
use surface::{WaterIndex, exit_from_below, flat_sun_beam, window_radiance_factor};
use waves::{HeightGrid, WaveField};

/// The reference wavelength of the surface's geometric optics (caustic photons, beam direction), nm.
pub const REFERENCE_WAVELENGTH_NM: f32 = 550.0;

/// The state of the sea surface at one time.
#[derive(Clone, Debug)]
pub enum SeaSurface {
    /// A flat surface at the mean level.
    Flat,
    /// Waves: the field, its sampled grid at the time, and the sun's caustic field under it.
    Waves {
        /// The wave components.
        field: WaveField,
        /// Heights and slopes at the time.
        grid: HeightGrid,
        /// The sun's irradiance under the waves (none without a sun).
        caustics: Option<CausticField>,
    },
}

/// Sun, sky and sea surface, as the integrator uses them.
#[derive(Clone, Debug)]
pub struct SunSky {
    /// The sun, if any.
    pub sun: Option<Sun>,
    /// The sky.
    pub sky: Sky,
    /// The water's index relative to air.
    pub index: WaterIndex,
    /// The mean surface level (world z, metres).
    pub surface_z: f32,
    /// The surface.
    pub surface: SeaSurface,
    /// The time of the surface, seconds.
    pub time_s: f32,
    /// The sun's refracted direction of travel through the flat surface (at 550 nm).
    pub(crate) beam_dir: Vec3,
    /// sin² of the largest critical angle over the rendered wavelengths.
    window_sin2: f32,
    /// Importance sampling of a non-uniform sky inside Snell's window.
    sky_table: Option<SkyTable>,
}

/// A piecewise-constant density over the unit square (u = sin²θ_w / sin²θ_window, v = φ/2π) of
/// the sky's cosine-weighted map into Snell's window, proportional to 0.8 × the sky seen through the
/// flat surface at 550 nm (n² T L_sky, averaged over 2 × 2 points per cell) + 0.2 × uniform, so it
/// is positive wherever any wavelength sees the sky.
#[derive(Clone, Debug)]
struct SkyTable {
    nu: usize,
    nv: usize,
    /// Density per cell (mean 1 over the square), `[u][v]`.
    density: Vec<f32>,
    /// Cumulative of the rows (nu + 1 values, 0 to 1).
    marginal: Vec<f32>,
    /// Cumulative within each row (nv + 1 values per row).
    conditional: Vec<f32>,
}

impl SkyTable {
    fn build(sky: &Sky, window_sin2: f32, n: f32) -> Self {
        let (nu, nv) = (32usize, 64usize);
        let mut w = vec![0f64; nu * nv];
        for i in 0..nu {
            for j in 0..nv {
                let mut acc = 0.0;
                for (a, b) in [(0.25f32, 0.25f32), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    let wi = window_direction(window_sin2, (i as f32 + a) / nu as f32, (j as f32 + b) / nv as f32);
                    let (t, out) = exit_from_below(wi, Vec3::Z, n);
                    if let Some(o) = out {
                        acc += (n * n * t * sky.radiance_toward(o)) as f64;
                    }
                }
                w[i * nv + j] = acc;
            }
        }
        let total: f64 = w.iter().sum();
        let cells = (nu * nv) as f64;
        let density: Vec<f32> = w
            .iter()
            .map(|&x| (if total > 0.0 { 0.8 * x / total * cells } else { 0.8 } + 0.2) as f32)
            .collect();
        let mut marginal = vec![0f32; nu + 1];
        let mut conditional = vec![0f32; nu * (nv + 1)];
        let mut acc_rows = 0.0f64;
        for i in 0..nu {
            let row = &density[i * nv..(i + 1) * nv];
            let row_sum: f64 = row.iter().map(|&d| d as f64).sum();
            let mut acc = 0.0f64;
            for (j, &d) in row.iter().enumerate() {
                acc += d as f64;
                conditional[i * (nv + 1) + j + 1] = (acc / row_sum) as f32;
            }
            conditional[i * (nv + 1) + nv] = 1.0;
            acc_rows += row_sum;
            marginal[i + 1] = (acc_rows / cells) as f32;
        }
        marginal[nu] = 1.0;
        Self {
            nu,
            nv,
            density,
            marginal,
            conditional,
        }
    }

    /// Maps uniform `u` to a point of the square and its density there.
    fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let pick = |cdf: &[f32], x: f32| -> (usize, f32) {
            let k = (cdf.partition_point(|&c| c <= x).max(1) - 1).min(cdf.len() - 2);
            let (a, b) = (cdf[k], cdf[k + 1]);
            let f = if b > a {
                ((x - a) / (b - a)).clamp(0.0, 1.0)
            } else {
                0.5
            };
            (k, f)
        };
        let (i, fu) = pick(&self.marginal, u.x);
        let (j, fv) = pick(&self.conditional[i * (self.nv + 1)..(i + 1) * (self.nv + 1)], u.y);
        (
            Vec2::new((i as f32 + fu) / self.nu as f32, (j as f32 + fv) / self.nv as f32),
            self.density[i * self.nv + j],
        )
    }
}

/// The upward direction of the cosine-weighted map into the window: sin²θ = u sin²θ_window, φ = 2π v.
fn window_direction(window_sin2: f32, u: f32, v: f32) -> Vec3 {
    let sin2 = u * window_sin2;
    let cos = (1.0 - sin2).max(0.0).sqrt();
    let sin = sin2.sqrt();
    let phi = 2.0 * std::f32::consts::PI * v;
    Vec3::new(sin * phi.cos(), sin * phi.sin(), cos)
}

/// The sun's or the sky's next-event sample at a point.
#[derive(Clone, Copy, Debug)]
pub struct SkyLightSample {
    /// Unit direction toward the light.
    pub wi: Vec3,
    /// Distance to the mean surface along `wi`, metres.
    pub dist: f32,
    /// Incident radiance (sun: irradiance normal to the beam), unattenuated by the water, already
    /// divided by the sampling pdf for the sky.
    pub li: SampledSpectrum,
}

/// What happens to a path that reaches the surface from below.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceEvent {
    /// Radiance from above collected through the surface (already weighted), for specular chains.
    pub emitted: SampledSpectrum,
    /// The reflected direction, if the path continues in the water.
    pub reflected: Option<Vec3>,
    /// The weight the path's throughput is multiplied by when it continues.
    pub weight: SampledSpectrum,
}

impl SunSky {
    /// Assembles sun, sky and surface at mean level `surface_z`.
    pub fn new(
        sun: Option<Sun>,
        sky: Sky,
        index: WaterIndex,
        surface_z: f32,
        surface: SeaSurface,
        time_s: f32,
    ) -> Self {
        let n550 = index.relative(REFERENCE_WAVELENGTH_NM);
        let beam_dir = sun.as_ref().map_or(-Vec3::Z, |s| flat_sun_beam(s.travel(), n550).0);
        let n_min = index
            .relative(crate::spectrum::LAMBDA_MAX)
            .min(index.relative(crate::spectrum::LAMBDA_MIN));
        let window_sin2 = 1.0 / (n_min * n_min);
        let sky_table =
            (sky.preetham.is_some() && sky.radiance > 0.0).then(|| SkyTable::build(&sky, window_sin2, n550));
        Self {
            sun,
            sky,
            index,
            surface_z,
            surface,
            time_s,
            beam_dir,
            window_sin2,
            sky_table,
        }
    }

    /// A wind sea at time `t` with the caustic field traced down to `z_bottom`.
    #[allow(clippy::too_many_arguments)]
    pub fn with_waves(
        sun: Option<Sun>,
        sky: Sky,
        index: WaterIndex,
        surface_z: f32,
        field: WaveField,
        time_s: f32,
        z_bottom: f32,
        caustic: &CausticSettings,
    ) -> Self {
        let grid = field.grid(time_s, field.grid_nodes());
        let n550 = index.relative(REFERENCE_WAVELENGTH_NM);
        let caustics = sun
            .as_ref()
            .map(|s| CausticField::trace(&grid, surface_z, z_bottom, s, n550, caustic));
        Self::new(
            sun,
            sky,
            index,
            surface_z,
            SeaSurface::Waves { field, grid, caustics },
            time_s,
        )
    }

    /// The sun's next-event sample at `x` (below the surface): direction toward the sun through the
    /// surface, distance to the mean surface, and the irradiance normal to the beam (unattenuated).
    pub fn sun_sample(&self, x: Vec3, wl: &SampledWavelengths) -> Option<SkyLightSample> {
        let sun = self.sun.as_ref()?;
        let depth = self.surface_z - x.z;
        if depth < 0.0 || sun.irradiance <= 0.0 {
            return None;
        }
        let d = self.beam_dir;
        let dist = depth / -d.z;
        let spectrum = sun.spectrum.sample(wl) * sun.irradiance;
        let beam = match &self.surface {
            SeaSurface::Flat => {
                let n = self.index.sample(wl);
                Vec4::from_array(n.to_array().map(|n| flat_sun_beam(sun.travel(), n).1))
            }
            SeaSurface::Waves { caustics, .. } => {
                let e = caustics.as_ref().map_or(0.0, |c| c.horizontal_irradiance(x));
                Vec4::splat(e / -d.z)
            }
        };
        Some(SkyLightSample {
            wi: -d,
            dist,
            li: spectrum * beam,
        })
    }

    /// The sky's next-event sample at `x`: a direction inside the widest Snell's window, with `li`
    /// = radiance / pdf. Uniform sky: cosine-weighted about +z. Preetham sky: the cosine-weighted
    /// map warped by the sky's table (see `SkyTable`), pdf = q(u, v) cos θ_w / (π sin²θ_window).
    /// The radiance at each wavelength is n² T L_sky along that wavelength's refracted direction
    /// (0 outside its window).
    pub fn sky_sample(&self, x: Vec3, wl: &SampledWavelengths, u: Vec2) -> Option<SkyLightSample> {
        let depth = self.surface_z - x.z;
        if depth < 0.0 || self.sky.radiance <= 0.0 {
            return None;
        }
        let (uv, q) = match &self.sky_table {
            Some(t) => t.sample(u),
            None => (u, 1.0),
        };
        let wi = window_direction(self.window_sin2, uv.x, uv.y);
        let cos = wi.z;
        if cos <= 1e-4 {
            return None;
        }
        let pdf = q * cos / (std::f32::consts::PI * self.window_sin2);
        let n = self.index.sample(wl);
        let factor = if self.sky.preetham.is_some() {
            Vec4::from_array(n.to_array().map(|n| {
                let (t, out) = exit_from_below(wi, Vec3::Z, n);
                out.map_or(0.0, |o| n * n * t * self.sky.radiance_toward(o))
            }))
        } else {
            Vec4::from_array(n.to_array().map(|n| window_radiance_factor(wi, n))) * self.sky.radiance
        };
        let li = self.sky.spectrum.sample(wl) * factor / pdf;
        Some(SkyLightSample {
            wi,
            dist: depth / cos,
            li,
        })
    }

    /// sin² of the widest Snell's window (the largest critical angle) over the rendered wavelengths.
    pub fn window_sin2(&self) -> f32 {
        self.window_sin2
    }

    /// The upward unit normal of the surface at horizontal position `p`: the wave normal when
    /// `waves` is set and there are waves, else +z.
    pub fn normal(&self, p: Vec2, waves: bool) -> Vec3 {
        match &self.surface {
            SeaSurface::Waves { grid, .. } if waves => grid.normal(p),
            _ => Vec3::Z,
        }
    }

    /// A path travelling upward along `dir` reaches the surface at `p`. For a specular chain
    /// (`specular`), it is reflected or refracted in proportion to the Fresnel terms (averaged over
    /// the path's wavelengths, with per-wavelength weights), and a refraction collects the sky and,
    /// within the disc, the sun, scaled by n² T. Otherwise it is reflected with weight R(λ).
    pub fn from_below(&self, p: Vec3, dir: Vec3, wl: &SampledWavelengths, specular: bool, u: f32) -> SurfaceEvent {
        let mut normal = self.normal(Vec2::new(p.x, p.y), specular);
        if dir.dot(normal) <= 1e-4 {
            normal = Vec3::Z;
        }
        let n = self.index.sample(wl);
        let mut t = [0f32; 4];
        let mut out = [None; 4];
        for i in 0..4 {
            (t[i], out[i]) = exit_from_below(dir, normal, n[i]);
        }
        let t = Vec4::from_array(t);
        let r = Vec4::ONE - t;
        let mut reflected = reflect(dir, normal);
        if reflected.z >= 0.0 {
            reflected = reflect(dir, Vec3::Z);
        }
        if !specular {
            return SurfaceEvent {
                emitted: Vec4::ZERO,
                reflected: Some(reflected),
                weight: r,
            };
        }
        let p_reflect = r.element_sum() / 4.0;
        if u < p_reflect {
            return SurfaceEvent {
                emitted: Vec4::ZERO,
                reflected: Some(reflected),
                weight: r / p_reflect,
            };
        }
        let sky = self.sky.spectrum.sample(wl);
        let mut emitted = [0f32; 4];
        for i in 0..4 {
            let Some(o) = out[i] else { continue };
            let mut l = sky[i] * self.sky.radiance_toward(o);
            if let Some(sun) = &self.sun
                && o.dot(sun.to_sun) >= sun.angular_radius.cos()
            {
                l += sun.radiance() * sun.spectrum.eval(wl.lambda[i]);
            }
            emitted[i] = n[i] * n[i] * t[i] * l;
        }
        SurfaceEvent {
            emitted: Vec4::from_array(emitted) / (1.0 - p_reflect),
            reflected: None,
            weight: Vec4::ZERO,
        }
    }
}
