//! The water: a preset, explicit spectra or constituents, and its phase function.

use super::*;

/// The medium of the `[water]` section: a preset, explicit spectra or constituents (exactly one form).
pub(super) fn water_medium(ctx: &Ctx, w: &WaterSection) -> Result<HomogeneousMedium, RenderError> {
    let constituent_keys: Vec<&str> = [
        ("chlorophyll_mg_m3", w.chlorophyll_mg_m3.is_some()),
        ("cdom_440_per_m", w.cdom_440_per_m.is_some()),
        ("cdom_slope_per_nm", w.cdom_slope_per_nm.is_some()),
        ("nap_440_per_m", w.nap_440_per_m.is_some()),
        ("nap_slope_per_nm", w.nap_slope_per_nm.is_some()),
        ("particles_b550_per_m", w.particles_b550_per_m.is_some()),
        ("particles_exponent", w.particles_exponent.is_some()),
        ("salinity_psu", w.salinity_psu.is_some()),
        ("particle_phase", w.particle_phase.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, set)| set.then_some(k))
    .collect();
    let spectra = w.absorption.is_some() || w.scattering.is_some();
    let forms = w.preset.is_some() as u8 + spectra as u8 + (!constituent_keys.is_empty()) as u8;
    if forms > 1 {
        let key = if w.preset.is_some() && spectra {
            "water.absorption".to_string()
        } else {
            format!("water.{}", constituent_keys.first().copied().unwrap_or("preset"))
        };
        return Err(ctx.err(
            key,
            "give the water as one of: a preset, explicit `absorption` + `scattering`, or constituents — not a mix",
        ));
    }
    let iops = if let Some(name) = &w.preset {
        let iops = crate::water::presets::by_name(name).ok_or_else(|| {
            ctx.err(
                "water.preset",
                format!(
                    "unknown water preset '{name}' (one of {})",
                    crate::water::presets::names().join(", ")
                ),
            )
        })?;
        Some(iops)
    } else if !constituent_keys.is_empty() {
        if w.phase.is_some() {
            return Err(ctx.err(
                "water.phase",
                "with constituents give the particles' `particle_phase`; the phase function is their mixture with water",
            ));
        }
        let d = crate::water::Constituents::default();
        let c = crate::water::Constituents {
            chlorophyll_mg_m3: w.chlorophyll_mg_m3.unwrap_or(d.chlorophyll_mg_m3),
            cdom_440_per_m: w.cdom_440_per_m.unwrap_or(d.cdom_440_per_m),
            cdom_slope_per_nm: w.cdom_slope_per_nm.unwrap_or(d.cdom_slope_per_nm),
            nap_440_per_m: w.nap_440_per_m.unwrap_or(d.nap_440_per_m),
            nap_slope_per_nm: w.nap_slope_per_nm.unwrap_or(d.nap_slope_per_nm),
            particles_b550_per_m: w.particles_b550_per_m.unwrap_or(d.particles_b550_per_m),
            particles_exponent: w.particles_exponent.unwrap_or(d.particles_exponent),
            salinity_psu: w.salinity_psu.unwrap_or(d.salinity_psu),
            particle_phase: w.particle_phase.clone().unwrap_or(d.particle_phase),
        };
        c.validate().map_err(|(k, m)| ctx.err(format!("water.{k}"), m))?;
        Some(c.iops())
    } else {
        None
    };
    let mut medium = match iops {
        Some(i) => i.to_medium(w.surface_z),
        None => {
            let (Some(a), Some(b)) = (&w.absorption, &w.scattering) else {
                let key = if w.absorption.is_some() {
                    "water.scattering"
                } else {
                    "water.absorption"
                };
                return Err(ctx.err(
                    key,
                    "missing: give `preset`, both `absorption` and `scattering`, or constituents (e.g. `chlorophyll_mg_m3`)",
                ));
            };
            HomogeneousMedium {
                sigma_a: ctx.coefficient("water.absorption", a)?,
                sigma_s: ctx.coefficient("water.scattering", b)?,
                phase: w.phase.clone().unwrap_or_else(default_phase),
                surface_z: w.surface_z,
            }
        }
    };
    if w.preset.is_some()
        && let Some(p) = &w.phase
    {
        medium.phase = p.clone();
    }
    Ok(medium)
}

/// The medium of `[water]`, with its phase function checked and the camera `c` under the surface.
pub(super) fn build_water(ctx: &Ctx, wsec: &WaterSection, c: &CameraSection) -> Result<HomogeneousMedium, RenderError> {
    let medium = water_medium(ctx, wsec)?;
    medium.phase.validate().map_err(|e| ctx.invalid("water.phase", e))?;
    if let Some(z) = wsec.surface_z {
        ctx.coordinates("water.surface_z", &[z])?;
        if c.position[2] >= z {
            return Err(ctx.err(
                "water.surface_z",
                format!("the camera (z = {}) must be under the surface (z = {z})", c.position[2]),
            ));
        }
    }
    Ok(medium)
}
