//! The camera: intrinsics or field of view, lens, housing, shutter, sensor and motion.

use super::*;

/// The camera of `[camera]` for an image of `[w, h]` pixels, its pose at the frame start and its
/// motion.
pub(super) fn build_camera(
    ctx: &Ctx,
    c: &CameraSection,
    [w, h]: [u32; 2],
) -> Result<(Camera, Pose, Trajectory), RenderError> {
    ctx.coordinates("camera.position", &c.position)?;
    ctx.coordinates("camera.look_at", &c.look_at)?;
    ctx.coordinates("camera.up", &c.up)?;
    let camera = match (&c.intrinsics, c.fov_deg) {
        (Some(_), Some(_)) => {
            return Err(ctx.err("camera.intrinsics", "give `fov_deg` or `intrinsics`, not both"));
        }
        (Some(k), None) => {
            // Focal lengths and principal point in pixels, bounded so rays stay finite.
            ctx.within("camera.intrinsics.fx", Interval::left_open(0.0, 1e7), &[k.fx as f32])?;
            ctx.within("camera.intrinsics.fy", Interval::left_open(0.0, 1e7), &[k.fy as f32])?;
            ctx.within("camera.intrinsics.cx", Interval::closed(-1e7, 1e7), &[k.cx as f32])?;
            ctx.within("camera.intrinsics.cy", Interval::closed(-1e7, 1e7), &[k.cy as f32])?;
            Camera::pinhole_from_fov(w, h, 1.0).map(|cam| Camera { intrinsics: *k, ..cam })
        }
        (None, Some(fov)) => {
            if !(fov > 0.0 && fov < 180.0) {
                return Err(ctx.err("camera.fov_deg", format!("{fov} must lie in (0, 180) degrees")));
            }
            Camera::pinhole_from_fov(w, h, (fov as f64).to_radians())
        }
        (None, None) => return Err(ctx.err("camera", "give `fov_deg` or `intrinsics`")),
    }
    .map_err(|e| ctx.err("camera", e.to_string()))?
    .with_lens(c.lens.clone())
    .with_housing(c.housing.clone())
    .with_shutter(c.shutter);
    camera.validate().map_err(|e| ctx.err("camera", e.to_string()))?;
    camera
        .shutter
        .validate(h)
        .map_err(|e| ctx.err("camera.shutter", e.to_string()))?;
    if let Some(s) = &c.sensor {
        s.validate().map_err(|e| ctx.err("camera.sensor", e.to_string()))?;
    }
    let pose = Pose::look_at(
        Vec3::from_array(c.position).as_dvec3(),
        Vec3::from_array(c.look_at).as_dvec3(),
        Vec3::from_array(c.up).as_dvec3(),
    )
    .ok_or_else(|| ctx.err("camera.look_at", "must differ from the position and not lie along `up`"))?;
    let trajectory = camera_motion(ctx, c, pose)?;
    Ok((camera, pose, trajectory))
}

/// The camera's motion from `camera.motion`: static, keyframes or constant velocities from `pose`.
pub(super) fn camera_motion(ctx: &Ctx, c: &CameraSection, pose: Pose) -> Result<Trajectory, RenderError> {
    Ok(match &c.motion {
        None => Trajectory::Static { pose },
        Some(m) if !m.keyframes.is_empty() => {
            if m.linear_velocity_m_s != [0.0; 3] || m.angular_velocity_deg_s != [0.0; 3] {
                return Err(ctx.err("camera.motion", "give either velocities or keyframes, not both"));
            }
            let mut keyframes = Vec::new();
            for (i, k) in m.keyframes.iter().enumerate() {
                let key = format!("camera.motion.keyframes[{i}]");
                if !k.time_s.is_finite() {
                    return Err(ctx.err(format!("{key}.time_s"), "must be finite"));
                }
                for (name, v) in [("position", k.position), ("look_at", k.look_at), ("up", k.up)] {
                    Interval::coordinate()
                        .check_all(v)
                        .map_err(|e| ctx.invalid(format!("{key}.{name}"), e))?;
                }
                let pose = Pose::look_at(
                    DVec3::from_array(k.position),
                    DVec3::from_array(k.look_at),
                    DVec3::from_array(k.up),
                )
                .ok_or_else(|| ctx.err(key.clone(), "look_at must differ from position and not lie along up"))?;
                keyframes.push(Keyframe { time_s: k.time_s, pose });
            }
            let t = Trajectory::Keyframes { keyframes };
            t.validate()
                .map_err(|e| ctx.err("camera.motion.keyframes", e.to_string()))?;
            t
        }
        Some(m) => {
            let (v, wdeg) = (m.linear_velocity_m_s, m.angular_velocity_deg_s);
            Interval::closed(-1e3, 1e3)
                .check_all(v)
                .map_err(|e| ctx.invalid("camera.motion.linear_velocity_m_s", e))?;
            Interval::closed(-1e6, 1e6)
                .check_all(wdeg)
                .map_err(|e| ctx.invalid("camera.motion.angular_velocity_deg_s", e))?;
            Trajectory::ConstantVelocity {
                pose,
                time_s: 0.0,
                linear_velocity_m_s: DVec3::from_array(v),
                angular_velocity_rad_s: DVec3::from_array(wdeg) * std::f64::consts::PI / 180.0,
            }
        }
    })
}
