//! Sun and sky above a (possibly wavy) sea surface: Fresnel transmission, Snell's window, total
//! internal reflection, and the sun's caustics and light shafts under waves.
//!
//! # Parts
//! - [`solar`]: the sun disc (0.53°, ASTM G173 direct spectrum, irradiance in W/m²).
//! - [`sky`]: a uniform sky with the G173 diffuse spectrum.
//! - [`surface`]: the interface optics (Fresnel, Snell, n² radiance scaling, the critical angle).
//! - [`waves`]: the wind sea (Phillips or JONSWAP): a periodic, seeded, time-varying height field.
//! - [`caustics`]: light tracing of the sun through the waves into a periodic irradiance grid.
//!
//! # How it enters the integrator (and why I = D + B and D = J·t still hold)
//! The sun and the sky are two more light entries of next-event estimation
//! ([`crate::scene::Scene::light_entries`]), used at diffuse surface vertices and at scattering
//! points in the water exactly like the other lights, so they feed D (through J) and B by the same
//! estimator; nothing is added after the split.
//! - Sun: incident radiance E⊥ S(λ) E_beam(x) along the refracted beam, times the Beer–Lambert
//!   transmittance to the mean surface and a shadow ray. Flat surface: E_beam = T(θ_a) cos θ_a /
//!   cos θ_w, exact per wavelength ([`surface::flat_sun_beam`]). Waves: E_beam = Ê_h(x)/|d_z| from
//!   the caustic grid (its bias is stated in [`caustics`]).
//! - Sky: directions sampled cosine-weighted inside the largest Snell's window of the rendered
//!   wavelengths; radiance n²(λ) T(θ_a, λ) L_sky S_sky(λ) (0 outside the window at that λ). The sky
//!   is seen through the mean (flat) surface: waves barely change a uniform sky's light below.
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
        Self {
            sun,
            sky,
            index,
            surface_z,
            surface,
            time_s,
            beam_dir,
            window_sin2: 1.0 / (n_min * n_min),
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

    /// The sky's next-event sample at `x`: a direction cosine-weighted about +z inside the widest
    /// Snell's window, with `li` = radiance / pdf.
    pub fn sky_sample(&self, x: Vec3, wl: &SampledWavelengths, u: Vec2) -> Option<SkyLightSample> {
        let depth = self.surface_z - x.z;
        if depth < 0.0 || self.sky.radiance <= 0.0 {
            return None;
        }
        let sin2 = u.x * self.window_sin2;
        let cos = (1.0 - sin2).max(0.0).sqrt();
        let sin = sin2.sqrt();
        let phi = 2.0 * std::f32::consts::PI * u.y;
        let wi = Vec3::new(sin * phi.cos(), sin * phi.sin(), cos);
        if cos <= 1e-4 {
            return None;
        }
        let pdf = cos / (std::f32::consts::PI * self.window_sin2);
        let n = self.index.sample(wl);
        let factor = Vec4::from_array(n.to_array().map(|n| window_radiance_factor(wi, n)));
        let li = self.sky.spectrum.sample(wl) * self.sky.radiance * factor / pdf;
        Some(SkyLightSample {
            wi,
            dist: depth / cos,
            li,
        })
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
        let sky = self.sky.spectrum.sample(wl) * self.sky.radiance;
        let mut emitted = [0f32; 4];
        for i in 0..4 {
            let Some(o) = out[i] else { continue };
            let mut l = sky[i];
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
