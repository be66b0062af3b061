//! Sun, sky and sea surface, and the flicker-free truth of a frame under waves.

use super::*;

/// The sun, sky and sea surface of a description at time `time_s` (seconds; the `[surface]`
/// section's own `time_s` is ignored), or `None` without `[sun]` and `[sky]`. `lowest_z` is the
/// lowest geometry (where the caustic field ends unless `caustics.depth_m` is given); `flat`
/// replaces any waves by the flat mean surface (the flicker-free truth of a sequence).
pub(super) fn sun_sky(
    desc: &SceneDescription,
    path: &Path,
    lowest_z: f32,
    time_s: f32,
    flat: bool,
) -> Result<Option<crate::sun::SunSky>, RenderError> {
    use crate::sun::{SunSky, caustics::CausticSettings, sky::Sky, solar::Sun, surface::WaterIndex, waves};
    let ctx = Ctx {
        path,
        base: PathBuf::new(),
    };
    if desc.sun.is_none() && desc.sky.is_none() {
        if desc.surface.is_some() || desc.caustics.is_some() {
            let key = if desc.surface.is_some() { "surface" } else { "caustics" };
            return Err(ctx.err(key, "a sea surface needs a `[sun]` or a `[sky]` above it"));
        }
        return Ok(None);
    }
    let key = if desc.sun.is_some() { "sun" } else { "sky" };
    let Some(surface_z) = desc.water.surface_z else {
        return Err(ctx.err(
            key,
            "the sun and sky need `water.surface_z`, where their light enters the water",
        ));
    };
    let sun = match &desc.sun {
        Some(s) => {
            if !(s.elevation_deg > 0.0 && s.elevation_deg <= 90.0) {
                return Err(ctx.err(
                    "sun.elevation_deg",
                    format!("{} must lie in (0, 90] degrees", s.elevation_deg),
                ));
            }
            ctx.finite("sun.azimuth_deg", &[s.azimuth_deg])?;
            if !(s.irradiance_w_m2 >= 0.0 && s.irradiance_w_m2.is_finite() && s.irradiance_w_m2 <= 1e5) {
                return Err(ctx.err(
                    "sun.irradiance_w_m2",
                    format!(
                        "{} must be finite, non-negative and at most 1e5 W/m^2",
                        s.irradiance_w_m2
                    ),
                ));
            }
            if !(s.angular_diameter_deg > 0.0 && s.angular_diameter_deg <= 5.0) {
                return Err(ctx.err(
                    "sun.angular_diameter_deg",
                    format!("{} must lie in (0, 5] degrees", s.angular_diameter_deg),
                ));
            }
            Some(Sun::new(
                s.elevation_deg.to_radians(),
                s.azimuth_deg.to_radians(),
                s.angular_diameter_deg.to_radians(),
                s.irradiance_w_m2,
            ))
        }
        None => None,
    };
    let sky = match &desc.sky {
        Some(s) => {
            if let Some(e) = s.irradiance_w_m2
                && !(e >= 0.0 && e.is_finite() && e <= 1e5)
            {
                return Err(ctx.err(
                    "sky.irradiance_w_m2",
                    format!("{e} must be finite, non-negative and at most 1e5 W/m^2"),
                ));
            }
            match s.model {
                crate::description::SkyModel::Uniform => match s.irradiance_w_m2 {
                    Some(e) => Sky::uniform(e),
                    None => {
                        return Err(ctx.err(
                            "sky.irradiance_w_m2",
                            "a uniform sky needs its horizontal irradiance, W/m^2",
                        ));
                    }
                },
                crate::description::SkyModel::Preetham => {
                    let (lo, hi) = crate::sun::sky::PREETHAM_TURBIDITY_RANGE;
                    if !(s.turbidity >= lo && s.turbidity <= hi) {
                        return Err(ctx.err(
                            "sky.turbidity",
                            format!("{} must lie in [{lo}, {hi}] (Preetham's fit)", s.turbidity),
                        ));
                    }
                    let Some(sun) = &sun else {
                        return Err(ctx.err("sky.model", "a Preetham sky needs a `[sun]` for the sun's position"));
                    };
                    Sky::preetham(s.turbidity, sun.to_sun, s.irradiance_w_m2)
                }
            }
        }
        None => Sky::dark(),
    };
    if !time_s.is_finite() {
        return Err(ctx.err("surface.time_s", format!("{time_s} must be finite")));
    }
    let surface = desc.surface.clone().unwrap_or_default();
    let index = WaterIndex {
        water: surface.water_index,
    };
    if let Err(e) = surface.water_index.validate() {
        return Err(ctx.err("surface.water_index", e.to_string()));
    }
    let n_min = (380..=720)
        .step_by(10)
        .map(|l| index.relative(l as f32))
        .fold(f32::INFINITY, f32::min);
    if !(n_min > 1.0) {
        return Err(ctx.err(
            "surface.water_index",
            format!("the water's index must exceed air's over 380–720 nm (relative index {n_min})"),
        ));
    }
    if surface.waves == WavesKind::Flat || flat {
        if desc.surface.is_some() && !flat && surface.waves == WavesKind::Flat && desc.caustics.is_some() {
            return Err(ctx.err(
                "caustics",
                "a flat surface has no caustics; remove `[caustics]` or set `surface.waves`",
            ));
        }
        return Ok(Some(SunSky::new(
            sun,
            sky,
            index,
            surface_z,
            crate::sun::SeaSurface::Flat,
            time_s,
        )));
    }
    if !(surface.wind_m_s > 0.0 && surface.wind_m_s <= 30.0) {
        return Err(ctx.err(
            "surface.wind_m_s",
            format!("{} must lie in (0, 30] m/s", surface.wind_m_s),
        ));
    }
    ctx.finite("surface.wind_direction_deg", &[surface.wind_direction_deg])?;
    ctx.finite("surface.time_s", &[surface.time_s])?;
    if !(surface.tile_m > 0.0 && surface.tile_m <= 1000.0) {
        return Err(ctx.err("surface.tile_m", format!("{} must lie in (0, 1000] m", surface.tile_m)));
    }
    let max_index = match surface.max_wave_index {
        Some(m) if !(1..=waves::MAX_WAVE_INDEX).contains(&m) => {
            return Err(ctx.err(
                "surface.max_wave_index",
                format!("{m} must be between 1 and {}", waves::MAX_WAVE_INDEX),
            ));
        }
        Some(m) => m,
        None => waves::capillary_max_index(surface.tile_m),
    };
    let spectrum = match surface.waves {
        WavesKind::Jonswap => {
            if !(surface.fetch_km > 0.0 && surface.fetch_km <= 10_000.0) {
                return Err(ctx.err(
                    "surface.fetch_km",
                    format!("{} must lie in (0, 10000] km", surface.fetch_km),
                ));
            }
            if !(surface.jonswap_gamma >= 1.0 && surface.jonswap_gamma <= 10.0) {
                return Err(ctx.err(
                    "surface.jonswap_gamma",
                    format!("{} must lie in [1, 10]", surface.jonswap_gamma),
                ));
            }
            waves::WaveSpectrum::Jonswap {
                fetch_m: surface.fetch_km * 1000.0,
                gamma: surface.jonswap_gamma,
            }
        }
        _ => waves::WaveSpectrum::Phillips,
    };
    let c = desc.caustics.clone().unwrap_or_default();
    if !(4..=4096).contains(&c.cells) {
        return Err(ctx.err("caustics.cells", format!("{} must be between 4 and 4096", c.cells)));
    }
    if !(2..=1024).contains(&c.levels) {
        return Err(ctx.err("caustics.levels", format!("{} must be between 2 and 1024", c.levels)));
    }
    if (c.cells as u64).pow(2) * c.levels as u64 > 1 << 27 {
        return Err(ctx.err(
            "caustics.levels",
            format!("{} cells² x {} levels exceeds 2^27 grid cells", c.cells, c.levels),
        ));
    }
    if !(1..=65536).contains(&c.photons_per_cell) {
        return Err(ctx.err(
            "caustics.photons_per_cell",
            format!("{} must be between 1 and 65536", c.photons_per_cell),
        ));
    }
    let z_bottom = match c.depth_m {
        Some(d) => {
            ctx.sizes("caustics.depth_m", &[d])?;
            surface_z - d
        }
        None if lowest_z.is_finite() => lowest_z - 0.05,
        None => surface_z - 10.0,
    };
    let field = waves::WaveField::new(&waves::SeaParams {
        wind_m_s: surface.wind_m_s,
        wind_direction: surface.wind_direction_deg.to_radians(),
        tile_m: surface.tile_m,
        max_index,
        spectrum,
        seed: surface.wave_seed,
    });
    let settings = CausticSettings {
        cells: c.cells as usize,
        levels: c.levels as usize,
        photons_per_cell: c.photons_per_cell,
        seed: surface.wave_seed ^ 0xca05_71c5,
    };
    Ok(Some(SunSky::with_waves(
        sun, sky, index, surface_z, field, time_s, z_bottom, &settings,
    )))
}

/// Sets the sun, sky and sea surface of a scene built from `desc` to surface time `time_s`
/// (seconds); `flat` replaces any waves by the flat mean surface (the same sun, sky and mean
/// irradiance, no caustics). A scene without `[sun]` or `[sky]` is left as it is.
pub fn set_surface(
    desc: &SceneDescription,
    path: &Path,
    scene: &mut Scene,
    time_s: f32,
    flat: bool,
) -> Result<(), RenderError> {
    if scene.sun_sky.is_none() {
        return Ok(());
    }
    let lowest_z = scene
        .geometry
        .meshes
        .iter()
        .flat_map(|m| m.positions.iter())
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min);
    scene.sun_sky = sun_sky(desc, path, lowest_z, time_s, flat)?;
    Ok(())
}

/// Whether a scene's sea surface has waves (and so a flicker-free truth that differs from it).
pub fn has_waves(scene: &Scene) -> bool {
    scene
        .sun_sky
        .as_ref()
        .is_some_and(|s| matches!(s.surface, crate::sun::SeaSurface::Waves { .. }))
}

/// Replaces the waves of a scene's sea surface by the flat mean surface at the description's
/// surface time, to render a frame's flicker-free truth. Returns whether there were waves to
/// replace (a scene without them is left as it is).
pub fn make_flicker_free(desc: &SceneDescription, path: &Path, scene: &mut Scene) -> Result<bool, RenderError> {
    if !has_waves(scene) {
        return Ok(false);
    }
    let time_s = desc.surface.as_ref().map_or(0.0, |s| s.time_s);
    set_surface(desc, path, scene, time_s, true)?;
    Ok(true)
}
