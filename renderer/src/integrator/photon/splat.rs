//! The beam radiance estimate of B, computed by splatting the water photons onto the image.
//!
//! Every pixel's camera ray starts at the camera, so the light a water photon at x_p sends back
//! along a ray passing it at distance d⊥ is σ_s p(θ) T(t) β K(d⊥), with θ between its direction
//! and the direction back toward the ray's origin and t its distance along the ray. The
//! transmittance changes little between the rays that pass within r of the photon, so it is
//! computed once per photon (for the ray of the pixel it projects to) and corrected to first order
//! per ray, and the photon adds its kernel-weighted light to each pixel whose ray passes within r
//! before its first surface. The rays are those of the samples that gather, so this is the
//! estimate a gather along each of them would give, for the cost of the pairs it sums instead of
//! a search of a grid per ray.

use glam::{DVec2, Vec3};
use rayon::prelude::*;
use turbid_core::camera::Pose;

use super::PhotonMap;
use super::map::Photon;
use crate::scene::Scene;

/// One camera ray per pixel in the water (the rays of the samples that gather): origin, unit
/// direction, and the distance to its first surface (or where it leaves the water; ∞ in
/// unbounded water).
pub struct PixelRays {
    width: usize,
    height: usize,
    rays: Vec<Option<(Vec3, Vec3, f32)>>,
    /// World → camera at mid-exposure of the middle row (for finding a photon's pixel).
    to_camera: Pose,
    fx: f32,
}

/// Photon chunks summed separately (a fixed number, so the sums do not depend on the threads).
const CHUNKS: usize = 8;

impl PixelRays {
    /// The rays `rays` (row-major, world frame, unit directions) of `scene`'s pixels, each to
    /// its first surface.
    pub fn new(scene: &Scene, rays: Vec<Option<(Vec3, Vec3)>>) -> Self {
        let camera = &scene.camera;
        let rays = rays
            .into_par_iter()
            .map(|ray| {
                let (o, d) = ray?;
                let exit = scene.medium.exit_distance(o, d);
                let t_s = scene.geometry.intersect(o, d, 0.0, exit).map_or(exit, |hit| hit.t);
                Some((o, d, t_s))
            })
            .collect();
        let mid = camera.shutter.row_exposure_interval(camera.height / 2).mid_s();
        Self {
            width: camera.width as usize,
            height: camera.height as usize,
            rays,
            to_camera: scene.trajectory.pose_at(mid).inverse(),
            fx: camera.intrinsics.fx as f32,
        }
    }

    /// The pixel a world point projects to, and its depth in the camera frame.
    fn project(&self, scene: &Scene, p: Vec3) -> Option<(DVec2, f32)> {
        let q = self.to_camera.transform_point(p.as_dvec3());
        (q.z > 0.0).then_some(())?;
        Some((scene.camera.project(q, 550.0)?, q.z as f32))
    }
}

impl PhotonMap {
    /// B per pixel (in the response's channels) from this map's water photons.
    pub fn splat_backscatter(&self, scene: &Scene, rays: &PixelRays) -> Vec<Vec3> {
        let photons = &self.water;
        let per_chunk = photons.len().div_ceil(CHUNKS).max(1);
        let buffers: Vec<Vec<Vec3>> = photons
            .par_chunks(per_chunk)
            .map(|chunk| {
                let mut buffer = vec![Vec3::ZERO; rays.width * rays.height];
                for ph in chunk {
                    self.splat_one(scene, rays, ph, &mut buffer);
                }
                buffer
            })
            .collect();
        let mut sum = vec![Vec3::ZERO; rays.width * rays.height];
        for b in buffers {
            for (s, v) in sum.iter_mut().zip(b) {
                *s += v;
            }
        }
        sum
    }

    /// Adds one photon's kernel footprint to `buffer`.
    fn splat_one(&self, scene: &Scene, rays: &PixelRays, ph: &Photon, buffer: &mut [Vec3]) {
        let Some((pixel, depth)) = rays.project(scene, ph.p) else {
            return;
        };
        let r = self.radius;
        // Pixels whose rays may pass within r: a window of r's image size with a margin for lens
        // distortion (or every pixel, for a photon beside the camera).
        let (w, h) = (rays.width as i64, rays.height as i64);
        let reach = if depth > 2.0 * r {
            ((1.5 * r * rays.fx / depth).ceil() + 1.0) as i64
        } else {
            w + h + (pixel.x.abs() + pixel.y.abs()).min(1e9) as i64
        };
        let (cx, cy) = (pixel.x.floor() as i64, pixel.y.floor() as i64);
        if cx + reach < 0 || cy + reach < 0 || cx - reach >= w || cy - reach >= h {
            return;
        }
        let centre = (cy.clamp(0, h - 1) * w + cx.clamp(0, w - 1)) as usize;
        let Some((o, d, _)) = rays.rays[centre] else {
            return;
        };
        // The near field is the path tracer's.
        let near = self.near_field();
        if ph.p.distance(o) < near {
            return;
        }
        let (c0, c1, t0, p_hat) = self.toward(ph, o, d);
        if c0 == Vec3::ZERO || !(p_hat > 0.0) {
            return;
        }
        let r2 = r * r;
        for y in (cy - reach).max(0)..=(cy + reach).min(h - 1) {
            for x in (cx - reach).max(0)..=(cx + reach).min(w - 1) {
                let i = (y * w + x) as usize;
                let Some((o, d, t_s)) = rays.rays[i] else { continue };
                let v = ph.p - o;
                let t = v.dot(d);
                let d2 = v.length_squared() - t * t;
                if t >= near && t <= t_s && d2 < r2 {
                    let phase = self.phase_at_550(ph.dir, -d) / p_hat;
                    let c = (c0 - (t - t0) * c1) * phase;
                    buffer[i] += c * super::map::kernel(d2.max(0.0), r2);
                }
            }
        }
    }
}
