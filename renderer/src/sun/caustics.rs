//! Caustics and light shafts: the sun's irradiance under a wavy surface, by light tracing into a
//! periodic 3-D grid.
//!
//! A path traced from the camera cannot find the sun through a specular wavy interface (the sun is a
//! 0.53° disc behind a delta refraction). So the sun's light is traced forward instead: photons
//! start on a stratified jittered lattice over the tile on a horizontal plane above every crest
//! (uniform in the horizontal flux E⊥ cos θ_s), with directions uniform over the sun's disc; each
//! meets the height field ([`super::waves::HeightGrid::intersect_from_above`]), carries the
//! Fresnel transmittance T(θ_i) at the local normal (n at 550 nm), is refracted by Snell's law, and
//! crosses horizontal levels z_0 > … > z_{L−1} between the lowest trough and the scene's bottom.
//! At each level its flux is splatted with a tent (bilinear) kernel into N × N periodic cells:
//!
//! ```text
//! Ê_h(x, z_j) = Σ_photons T_p · (E⊥ cos θ_s · A_tile / N_p) · K(x − x_p(z_j)) / A_cell
//! ```
//!
//! the unattenuated horizontal irradiance. The integrator queries it trilinearly as the sun's
//! next-event estimate at seafloor hits and at scattering points in the water (the light shafts):
//! incident radiance E⊥ S(λ) Ê_h / |d_z| along the mean refracted direction d, times the
//! Beer–Lambert transmittance exp(−σ_t(λ) (z_s − z)/|d_z|) and a shadow ray. Photons ignore the
//! scene's geometry; occlusion is the shadow ray's.
//!
//! Bias and convergence: the estimate is the true irradiance blurred by the splat kernel and the
//! query interpolation (a tent ⊛ tent of one cell half-width: σ ≈ 0.58 cell horizontally) and
//! interpolated linearly between levels; its noise falls as 1/√(photons per cell) and faster for
//! smooth maps (stratification). It converges to the true irradiance as the cells shrink and the
//! photons per cell grow. The cells set the finest caustic detail kept: the sun disc blurs the
//! caustics at depth z over ≈ z · 0.53°/n (7 mm at 1 m), so cells of at most that size keep the
//! physical contrast (the flicker test uses 2 mm cells); coarser cells lower the contrast most
//! near the surface. Photon noise adds variance ≈ mean²/(photons per cell · ~2) to the field, so
//! contrast measurements should use many photons per cell or, as the flicker test does, the
//! covariance of two independently seeded fields. Other approximations, each small in the regimes rendered: the direction
//! of the beam is the flat-surface refraction (on a horizontal receiver Ê_h is used exactly);
//! attenuation uses the mean level; dispersion of the beam and light refracted twice by the surface
//! are neglected. Energy: every photon entering the water is deposited once per level, so the mean
//! over a level is E⊥ cos θ_s ⟨T⟩ — the waves redistribute the transmitted light, not create it.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::solar::Sun;
use super::surface::transmittance_into_water;
use super::waves::HeightGrid;
use crate::material::refract;
use crate::rng::Sampler;
use crate::sampling::Frame;

/// The effort and resolution of a caustic field.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CausticSettings {
    /// Cells per tile side.
    pub cells: usize,
    /// Horizontal levels from the lowest trough to the bottom.
    pub levels: usize,
    /// Photons per cell (the effort parameter; rounded to a square lattice).
    pub photons_per_cell: u32,
    /// Seed of the photons' jitter.
    pub seed: u64,
}

/// The sun's irradiance under the surface, per unit E⊥ (see the module doc).
#[derive(Clone, Debug)]
pub struct CausticField {
    /// Cells per side.
    pub cells: usize,
    /// Tile side, metres.
    pub tile_m: f32,
    /// Height of level 0 (world z, metres).
    pub z_top: f32,
    /// Height of the last level.
    pub z_bottom: f32,
    /// Levels.
    pub levels: usize,
    /// Unattenuated horizontal irradiance per unit E⊥, `[level][y][x]`.
    pub irradiance: Vec<f32>,
    /// Photons traced.
    pub photons: u64,
}

struct Photon {
    p: Vec3,
    dir: Vec3,
    weight: f32,
}

impl CausticField {
    /// Traces the sun through the height field `grid` whose mean level is `level` (world z) down
    /// to `z_bottom`, with relative index `n`.
    pub fn trace(grid: &HeightGrid, level: f32, z_bottom: f32, sun: &Sun, n: f32, s: &CausticSettings) -> Self {
        let cells = s.cells.max(1);
        let levels = s.levels.max(2);
        let per_side = ((s.photons_per_cell.max(1) as f32).sqrt().round() as usize).max(1) * cells;
        let total = per_side * per_side;
        let z_top = level - grid.max_height - 1e-4;
        let z_bottom = z_bottom.min(z_top - 1e-3);
        let tile = grid.tile_m;
        let cos_s = sun.to_sun.z;
        let frame = Frame::from_normal(sun.travel());
        let cos_r = sun.angular_radius.cos();
        let z_start = level + grid.max_height + 1e-3;
        let level_z = |j: usize| z_top - (z_top - z_bottom) * j as f32 / (levels - 1) as f32;
        let mut irradiance = vec![0f32; levels * cells * cells];
        // Photons in rows of the lattice, generated in parallel (each from its own counter-based
        // stream), then deposited level by level in a fixed order: deterministic for any thread count.
        let rows_per_chunk = (65536 / per_side).max(1);
        for chunk_start in (0..per_side).step_by(rows_per_chunk) {
            let rows = chunk_start..(chunk_start + rows_per_chunk).min(per_side);
            let photons: Vec<Photon> = rows
                .into_par_iter()
                .flat_map_iter(|r| {
                    (0..per_side).filter_map(move |c| {
                        let mut rng = Sampler::new(s.seed, (r * per_side + c) as u64, 0x5c);
                        let u = rng.next_2d();
                        let x =
                            Vec2::new((c as f32 + u.x) / per_side as f32, (r as f32 + u.y) / per_side as f32) * tile;
                        // A direction uniform over the sun's disc.
                        let v = rng.next_2d();
                        let cz = 1.0 - v.x * (1.0 - cos_r);
                        let sz = (1.0 - cz * cz).max(0.0).sqrt();
                        let phi = 2.0 * std::f32::consts::PI * v.y;
                        let d = frame.to_world(Vec3::new(sz * phi.cos(), sz * phi.sin(), cz));
                        // Start so that the ray crosses z_start above the lattice point.
                        let o = Vec3::new(x.x, x.y, z_start);
                        let (p, normal) = grid.intersect_from_above(o, d, level);
                        let cos_i = -d.dot(normal);
                        if cos_i <= 0.0 {
                            return None;
                        }
                        let t = transmittance_into_water(cos_i, n);
                        let dir = refract(d, normal, n)?;
                        (dir.z < -1e-3).then_some(Photon { p, dir, weight: t })
                    })
                })
                .collect();
            irradiance
                .par_chunks_mut(cells * cells)
                .enumerate()
                .for_each(|(j, plane)| {
                    let z = level_z(j);
                    let scale = cells as f32 / tile;
                    for ph in &photons {
                        let q = ph.p + ph.dir * ((z - ph.p.z) / ph.dir.z);
                        // Cell-centred tent splat, periodic.
                        let fx = q.x * scale - 0.5;
                        let fy = q.y * scale - 0.5;
                        let (x0, y0) = (fx.floor(), fy.floor());
                        let (tx, ty) = (fx - x0, fy - y0);
                        let n = cells as i64;
                        let i0 = (x0 as i64).rem_euclid(n) as usize;
                        let j0 = (y0 as i64).rem_euclid(n) as usize;
                        let (i1, j1) = ((i0 + 1) % cells, (j0 + 1) % cells);
                        let w = ph.weight;
                        plane[j0 * cells + i0] += w * (1.0 - tx) * (1.0 - ty);
                        plane[j0 * cells + i1] += w * tx * (1.0 - ty);
                        plane[j1 * cells + i0] += w * (1.0 - tx) * ty;
                        plane[j1 * cells + i1] += w * tx * ty;
                    }
                });
        }
        // Flux per photon / cell area, per unit E⊥: cos θ_s A_tile / N / (A_tile / cells²).
        let norm = cos_s * (cells * cells) as f32 / total as f32;
        for v in &mut irradiance {
            *v *= norm;
        }
        Self {
            cells,
            tile_m: tile,
            z_top,
            z_bottom,
            levels,
            irradiance,
            photons: total as u64,
        }
    }

    /// The height of level `j`.
    pub fn level_z(&self, j: usize) -> f32 {
        self.z_top - (self.z_top - self.z_bottom) * j as f32 / (self.levels - 1) as f32
    }

    /// The cells of level `j`.
    pub fn level(&self, j: usize) -> &[f32] {
        let n = self.cells * self.cells;
        &self.irradiance[j * n..(j + 1) * n]
    }

    /// The unattenuated horizontal irradiance per unit E⊥ at `x` (trilinear, periodic in x and y,
    /// clamped to the top and bottom levels in z).
    pub fn horizontal_irradiance(&self, x: Vec3) -> f32 {
        let fz = ((self.z_top - x.z) / (self.z_top - self.z_bottom) * (self.levels - 1) as f32)
            .clamp(0.0, (self.levels - 1) as f32);
        let j0 = (fz as usize).min(self.levels - 2);
        let tz = fz - j0 as f32;
        let a = self.level_bilinear(j0, x);
        let b = self.level_bilinear(j0 + 1, x);
        a + (b - a) * tz
    }

    fn level_bilinear(&self, j: usize, x: Vec3) -> f32 {
        let plane = self.level(j);
        let n = self.cells;
        let scale = n as f32 / self.tile_m;
        let fx = x.x * scale - 0.5;
        let fy = x.y * scale - 0.5;
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let i0 = (x0 as i64).rem_euclid(n as i64) as usize;
        let j0 = (y0 as i64).rem_euclid(n as i64) as usize;
        let (i1, j1) = ((i0 + 1) % n, (j0 + 1) % n);
        let v = |i: usize, k: usize| plane[k * n + i];
        (v(i0, j0) * (1.0 - tx) + v(i1, j0) * tx) * (1.0 - ty) + (v(i0, j1) * (1.0 - tx) + v(i1, j1) * tx) * ty
    }
}
