//! Camera trajectories: the pose `T_world_cam` as a function of time, for motion blur and
//! rolling shutter.
//!
//! - [`Trajectory::Static`]: one pose.
//! - [`Trajectory::ConstantVelocity`]: constant linear velocity v and angular velocity ω (both in
//!   the world frame) about a reference pose at time t₀:
//!   R(t) = exp([ω]ₓ (t − t₀)) R₀, c(t) = c₀ + v (t − t₀) (the camera centre moves on a straight
//!   line while the camera turns about it; this is a screw only when ω ∥ v).
//! - [`Trajectory::Keyframes`]: timed poses, interpolated per segment by quaternion slerp of the
//!   rotation (shortest arc, constant angular velocity within a segment) and linear interpolation
//!   of the camera centre — the rotation/translation decoupled interpolation (Shoemake 1985), not
//!   the SE(3) exponential, so that the centre moves on straight segments between keyframes.
//!   Before the first and after the last keyframe the pose is held.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::Pose;
use crate::error::CoreError;

/// A pose at a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// Time, seconds.
    pub time_s: f64,
    /// The pose `T_world_cam` at that time.
    pub pose: Pose,
}

/// The camera's motion. Serialised with a `type` tag (`static`, `constant-velocity`,
/// `keyframes`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Trajectory {
    /// A camera that does not move.
    Static {
        /// The pose.
        pose: Pose,
    },
    /// Constant linear and angular velocity about a reference pose.
    ConstantVelocity {
        /// The pose at `time_s`.
        pose: Pose,
        /// Reference time, seconds (default 0).
        #[serde(default)]
        time_s: f64,
        /// Velocity of the camera centre, world frame, m/s.
        linear_velocity_m_s: DVec3,
        /// Angular velocity, world frame, rad/s (axis × rate, right-handed).
        angular_velocity_rad_s: DVec3,
    },
    /// Timed keyframes, strictly increasing in time.
    Keyframes {
        /// The keyframes.
        keyframes: Vec<Keyframe>,
    },
}

impl Trajectory {
    /// The pose at time `time_s` (seconds).
    #[inline]
    pub fn pose_at(&self, time_s: f64) -> Pose {
        match self {
            Trajectory::Static { pose } => *pose,
            Trajectory::ConstantVelocity {
                pose,
                time_s: t0,
                linear_velocity_m_s,
                angular_velocity_rad_s,
            } => {
                let dt = time_s - t0;
                Pose {
                    rotation: (DQuat::from_scaled_axis(*angular_velocity_rad_s * dt) * pose.rotation).normalize(),
                    translation: pose.translation + *linear_velocity_m_s * dt,
                }
            }
            Trajectory::Keyframes { keyframes } => interpolate(keyframes, time_s),
        }
    }

    /// The trajectory seen from time `t`: its time 0 is this trajectory's time `t` (a frame of a
    /// sequence starting at `t` moves as this trajectory does from `t` on).
    pub fn shifted(&self, t: f64) -> Trajectory {
        match self {
            Trajectory::Static { pose } => Trajectory::Static { pose: *pose },
            Trajectory::ConstantVelocity {
                linear_velocity_m_s,
                angular_velocity_rad_s,
                ..
            } => Trajectory::ConstantVelocity {
                pose: self.pose_at(t),
                time_s: 0.0,
                linear_velocity_m_s: *linear_velocity_m_s,
                angular_velocity_rad_s: *angular_velocity_rad_s,
            },
            Trajectory::Keyframes { keyframes } => Trajectory::Keyframes {
                keyframes: keyframes
                    .iter()
                    .map(|k| Keyframe {
                        time_s: k.time_s - t,
                        pose: k.pose,
                    })
                    .collect(),
            },
        }
    }

    /// Checks the trajectory: finite values, unit quaternions, at least one keyframe, keyframe
    /// times strictly increasing.
    pub fn validate(&self) -> Result<(), CoreError> {
        let check_pose = |pose: &Pose, what: &str| {
            if !(pose.translation.is_finite() && pose.rotation.is_finite()) {
                return Err(CoreError::Camera(format!("trajectory: {what} is not finite")));
            }
            if (pose.rotation.length() - 1.0).abs() > 1e-6 {
                return Err(CoreError::Camera(format!(
                    "trajectory: {what} has a rotation quaternion of length {} (must be 1)",
                    pose.rotation.length()
                )));
            }
            Ok(())
        };
        match self {
            Trajectory::Static { pose } => check_pose(pose, "the pose"),
            Trajectory::ConstantVelocity {
                pose,
                time_s,
                linear_velocity_m_s,
                angular_velocity_rad_s,
            } => {
                check_pose(pose, "the reference pose")?;
                if !(time_s.is_finite() && linear_velocity_m_s.is_finite() && angular_velocity_rad_s.is_finite()) {
                    return Err(CoreError::Camera(
                        "trajectory: velocities and time must be finite".into(),
                    ));
                }
                Ok(())
            }
            Trajectory::Keyframes { keyframes } => {
                if keyframes.is_empty() {
                    return Err(CoreError::Camera("trajectory: no keyframes".into()));
                }
                for (i, k) in keyframes.iter().enumerate() {
                    check_pose(&k.pose, &format!("keyframe {i}"))?;
                    if !k.time_s.is_finite() {
                        return Err(CoreError::Camera(format!(
                            "trajectory: keyframe {i} time is not finite"
                        )));
                    }
                    if i > 0 && !(k.time_s > keyframes[i - 1].time_s) {
                        return Err(CoreError::Camera(format!(
                            "trajectory: keyframe times must increase strictly ({} s after {} s at keyframe {i})",
                            k.time_s,
                            keyframes[i - 1].time_s
                        )));
                    }
                }
                Ok(())
            }
        }
    }
}

/// Slerp + lerp between the two keyframes around `time_s`; held outside the range.
fn interpolate(keyframes: &[Keyframe], time_s: f64) -> Pose {
    let Some(first) = keyframes.first() else {
        return Pose::IDENTITY;
    };
    let last = keyframes[keyframes.len() - 1];
    if !(time_s > first.time_s) {
        return first.pose;
    }
    if time_s >= last.time_s {
        return last.pose;
    }
    // The first keyframe later than `time_s`; it exists and is not the first.
    let i = keyframes.partition_point(|k| k.time_s <= time_s);
    let (a, b) = (keyframes[i - 1], keyframes[i]);
    let s = (time_s - a.time_s) / (b.time_s - a.time_s);
    Pose {
        rotation: a.pose.rotation.slerp(b.pose.rotation, s).normalize(),
        translation: a.pose.translation.lerp(b.pose.translation, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(axis_angle: DVec3, t: DVec3) -> Pose {
        Pose {
            rotation: DQuat::from_scaled_axis(axis_angle),
            translation: t,
        }
    }

    /// A shifted trajectory at time s is the original at t + s, for each kind of motion.
    #[test]
    fn a_shifted_trajectory_is_the_original_later() {
        let p0 = pose(DVec3::new(0.1, -0.2, 0.3), DVec3::new(1.0, 2.0, 3.0));
        let kinds = [
            Trajectory::Static { pose: p0 },
            Trajectory::ConstantVelocity {
                pose: p0,
                time_s: 0.5,
                linear_velocity_m_s: DVec3::new(0.2, 0.0, -0.1),
                angular_velocity_rad_s: DVec3::new(0.0, 0.3, 0.1),
            },
            Trajectory::Keyframes {
                keyframes: vec![
                    Keyframe { time_s: 0.0, pose: p0 },
                    Keyframe {
                        time_s: 2.0,
                        pose: pose(DVec3::new(0.0, 0.4, 0.0), DVec3::new(2.0, 0.0, 1.0)),
                    },
                ],
            },
        ];
        for tr in kinds {
            let later = tr.shifted(0.7);
            for s in [0.0, 0.4, 1.0] {
                let (a, b) = (later.pose_at(s), tr.pose_at(0.7 + s));
                assert!((a.translation - b.translation).length() < 1e-12, "{tr:?} at {s}");
                let same = a.rotation.abs_diff_eq(b.rotation, 1e-12) || a.rotation.abs_diff_eq(-b.rotation, 1e-12);
                assert!(same, "{tr:?} at {s}");
            }
        }
    }

    #[test]
    fn keyframes_are_met_and_held_beyond() {
        let k = vec![
            Keyframe {
                time_s: 0.0,
                pose: pose(DVec3::ZERO, DVec3::ZERO),
            },
            Keyframe {
                time_s: 1.0,
                pose: pose(DVec3::new(0.0, 0.0, 1.0), DVec3::new(2.0, 0.0, 0.0)),
            },
            Keyframe {
                time_s: 3.0,
                pose: pose(DVec3::new(0.0, 0.5, 0.0), DVec3::new(2.0, 4.0, 0.0)),
            },
        ];
        let tr = Trajectory::Keyframes { keyframes: k.clone() };
        tr.validate().unwrap();
        for kf in &k {
            let p = tr.pose_at(kf.time_s);
            assert!(
                p.rotation.abs_diff_eq(kf.pose.rotation, 1e-15) || p.rotation.abs_diff_eq(-kf.pose.rotation, 1e-15)
            );
            assert!(p.translation.abs_diff_eq(kf.pose.translation, 1e-15));
        }
        assert_eq!(tr.pose_at(-5.0), k[0].pose);
        assert_eq!(tr.pose_at(7.0), k[2].pose);
    }

    #[test]
    fn slerp_turns_at_constant_rate_about_the_fixed_axis() {
        // 0 → 1.2 rad about z in 2 s: at t the rotation is 0.6 t rad about z, independent of the
        // quaternion sign chosen for the second keyframe.
        let end = DQuat::from_rotation_z(1.2);
        for q_end in [end, -end] {
            let tr = Trajectory::Keyframes {
                keyframes: vec![
                    Keyframe {
                        time_s: 0.0,
                        pose: Pose::IDENTITY,
                    },
                    Keyframe {
                        time_s: 2.0,
                        pose: Pose {
                            rotation: q_end,
                            translation: DVec3::new(0.0, 0.0, 1.0),
                        },
                    },
                ],
            };
            for t in [0.25, 0.5, 1.3, 1.9] {
                let p = tr.pose_at(t);
                let x = p.transform_vector(DVec3::X);
                let angle = x.y.atan2(x.x);
                assert!((angle - 0.6 * t).abs() < 1e-12, "t={t}: {angle}");
                assert!((p.translation.z - t / 2.0).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn constant_velocity_is_the_exponential_map() {
        let omega = DVec3::new(0.0, 0.0, 0.3);
        let v = DVec3::new(1.0, -2.0, 0.5);
        let p0 = pose(DVec3::new(0.1, 0.2, 0.3), DVec3::new(1.0, 1.0, 1.0));
        let tr = Trajectory::ConstantVelocity {
            pose: p0,
            time_s: 1.0,
            linear_velocity_m_s: v,
            angular_velocity_rad_s: omega,
        };
        tr.validate().unwrap();
        let p = tr.pose_at(3.0);
        assert!(p.translation.abs_diff_eq(p0.translation + 2.0 * v, 1e-14));
        // A world-frame rotation of 0.6 rad about z applied after R0.
        let expected = DQuat::from_rotation_z(0.6) * p0.rotation;
        let d = DVec3::new(0.3, -0.4, 0.87);
        assert!(p.transform_vector(d).abs_diff_eq(expected * d, 1e-14));
        // Derivative of the rotation at t0 is [ω]× R0: finite difference.
        let h = 1e-6;
        let dr = (tr.pose_at(1.0 + h).transform_vector(d) - tr.pose_at(1.0 - h).transform_vector(d)) / (2.0 * h);
        assert!(dr.abs_diff_eq(omega.cross(p0.transform_vector(d)), 1e-8));
    }

    #[test]
    fn bad_trajectories_are_rejected() {
        assert!(Trajectory::Keyframes { keyframes: vec![] }.validate().is_err());
        let k = Keyframe {
            time_s: 1.0,
            pose: Pose::IDENTITY,
        };
        assert!(Trajectory::Keyframes { keyframes: vec![k, k] }.validate().is_err());
        let bad = Pose {
            rotation: DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0),
            translation: DVec3::ZERO,
        };
        assert!(Trajectory::Static { pose: bad }.validate().is_err());
    }
}
