//! Point, spot and directional lights, and the emission spectra of lights and surfaces.

use super::*;

/// The point, spot and directional lights of `[[lights]]`; those in the camera frame are placed
/// by the camera's `pose`.
pub(super) fn build_lights(
    ctx: &Ctx,
    sections: &[LightSection],
    wsec: &WaterSection,
    pose: &Pose,
) -> Result<Vec<Light>, RenderError> {
    let cam_to_world_p = |p: [f32; 3], frame: LightFrame| -> Vec3 {
        match frame {
            LightFrame::World => Vec3::from_array(p),
            LightFrame::Camera => pose.transform_point(Vec3::from_array(p).as_dvec3()).as_vec3(),
        }
    };
    let cam_to_world_v = |v: [f32; 3], frame: LightFrame| -> Vec3 {
        match frame {
            LightFrame::World => Vec3::from_array(v),
            LightFrame::Camera => pose.transform_vector(Vec3::from_array(v).as_dvec3()).as_vec3(),
        }
    };
    let mut lights = Vec::new();
    for (i, l) in sections.iter().enumerate() {
        let key = format!("lights[{i}]");
        let light = match l {
            LightSection::Point {
                position,
                intensity,
                spectrum,
                frame,
            } => {
                ctx.coordinates(&format!("{key}.position"), position)?;
                ctx.within(&format!("{key}.intensity"), Interval::power(), &[*intensity])?;
                Light::Point {
                    position: cam_to_world_p(*position, *frame),
                    intensity: *intensity,
                    spectrum: ctx.emission_spectrum(&format!("{key}.spectrum"), spectrum)?,
                }
            }
            LightSection::Spot {
                position,
                direction,
                intensity,
                inner_angle_deg,
                outer_angle_deg,
                spectrum,
                frame,
            } => {
                ctx.coordinates(&format!("{key}.position"), position)?;
                ctx.coordinates(&format!("{key}.direction"), direction)?;
                ctx.within(&format!("{key}.intensity"), Interval::power(), &[*intensity])?;
                if !(*inner_angle_deg >= 0.0 && inner_angle_deg <= outer_angle_deg && *outer_angle_deg < 180.0) {
                    return Err(ctx.err(
                        format!("{key}.outer_angle_deg"),
                        format!("need 0 <= inner ({inner_angle_deg}) <= outer ({outer_angle_deg}) < 180 degrees"),
                    ));
                }
                let axis = cam_to_world_v(*direction, *frame)
                    .try_normalize()
                    .ok_or_else(|| ctx.err(format!("{key}.direction"), "must not be zero"))?;
                Light::Spot {
                    position: cam_to_world_p(*position, *frame),
                    axis,
                    intensity: *intensity,
                    cos_inner: inner_angle_deg.to_radians().cos(),
                    cos_outer: outer_angle_deg.to_radians().cos(),
                    spectrum: ctx.emission_spectrum(&format!("{key}.spectrum"), spectrum)?,
                }
            }
            LightSection::Directional {
                direction,
                irradiance,
                spectrum,
            } => {
                ctx.coordinates(&format!("{key}.direction"), direction)?;
                ctx.within(&format!("{key}.irradiance"), Interval::power(), &[*irradiance])?;
                let d = Vec3::from_array(*direction)
                    .try_normalize()
                    .ok_or_else(|| ctx.err(format!("{key}.direction"), "must not be zero"))?;
                if d.z >= 0.0 {
                    return Err(ctx.err(
                        format!("{key}.direction"),
                        "sunlight must travel downwards (negative z)",
                    ));
                }
                if wsec.surface_z.is_none() {
                    return Err(ctx.err(
                        key.to_string(),
                        "a directional light needs `water.surface_z`, where it enters the water",
                    ));
                }
                Light::Directional {
                    direction: d,
                    irradiance: *irradiance,
                    spectrum: ctx.emission_spectrum(&format!("{key}.spectrum"), spectrum)?,
                }
            }
        };
        light.validate().map_err(|e| ctx.invalid(key.clone(), e))?;
        lights.push(light);
    }
    Ok(lights)
}
