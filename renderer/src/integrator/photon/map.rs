//! Photons, and surface photons in a hashed uniform grid for the irradiance estimate at a point
//! (photons within the radius r of it).
//!
//! Every estimate weighs a photon at distance d (from a surface point, or from a camera ray in
//! [`super::splat`]) by the 2D Epanechnikov kernel K(d) = 2/(π r²) (1 − d²/r²), which
//! integrates to 1 over the disk of radius r.

use glam::{IVec3, Vec3};
use rustc_hash::FxHashMap;

use super::nodes::NodeSpectrum;

/// A photon: where it is, the direction it travels (on a surface: the surface's geometric
/// normal on the side it arrived from), which emission spectrum it carries, and its throughput.
#[derive(Clone, Copy, Debug)]
pub struct Photon {
    /// Position, world frame.
    pub p: Vec3,
    /// In the water: the unit direction of travel before the scattering event. On a surface: the
    /// unit geometric normal on the side the photon came from.
    pub dir: Vec3,
    /// Index of the emission spectrum ([`super::PhotonMap`]).
    pub spectrum: u16,
    /// Which interaction of the photon's path this is, from 0 (only 1 and later are stored).
    pub index: u16,
    /// Flux, W, per unit of the emission spectrum: in the water the arrival weight (the
    /// scattering coefficient is applied when it is read), on a surface the incident flux
    /// times cos θ_shading / cos θ_geometric.
    pub beta: NodeSpectrum,
}

/// The most distinct emission spectra a photon map holds.
pub const MAX_SPECTRA: usize = 8;

/// A sum of kernel-weighted throughputs per emission spectrum.
pub type SpectraSum = [NodeSpectrum; MAX_SPECTRA];

/// Photons binned into cubic cells, hashed by cell.
pub struct PhotonGrid {
    photons: Vec<Photon>,
    /// The photons' positions again, contiguous for the distance tests that reject most of them.
    points: Vec<Vec3>,
    /// Cell → the range of `photons` in it (photons are sorted by cell).
    cells: FxHashMap<IVec3, (u32, u32)>,
    radius: f32,
    cell: f32,
}

impl PhotonGrid {
    /// Bins `photons` into cells of side `cells_per_radius` × `radius` (kept in their given order
    /// within a cell, so the sums are deterministic).
    pub fn new(photons: Vec<Photon>, radius: f32, cells_per_radius: f32) -> Self {
        let cell = cells_per_radius * radius;
        let key = |p: Vec3| (p / cell).floor().as_ivec3();
        let mut order: Vec<(IVec3, u32)> = photons
            .iter()
            .enumerate()
            .map(|(i, ph)| (key(ph.p), i as u32))
            .collect();
        order.sort_unstable_by_key(|&(k, i)| (k.x, k.y, k.z, i));
        let photons: Vec<Photon> = order.iter().map(|&(_, i)| photons[i as usize]).collect();
        let points = photons.iter().map(|ph| ph.p).collect();
        let mut cells = FxHashMap::default();
        let mut start = 0;
        while start < photons.len() {
            let k = key(photons[start].p);
            let mut end = start + 1;
            while end < photons.len() && key(photons[end].p) == k {
                end += 1;
            }
            cells.insert(k, (start as u32, end as u32));
            start = end;
        }
        Self {
            photons,
            points,
            cells,
            radius,
            cell,
        }
    }

    /// The range of `photons` (and `points`) in cell `k`.
    #[inline]
    fn in_cell(&self, k: IVec3) -> std::ops::Range<usize> {
        match self.cells.get(&k) {
            Some(&(a, b)) => a as usize..b as usize,
            None => 0..0,
        }
    }

    #[inline]
    fn kernel(&self, d2: f32) -> f32 {
        kernel(d2, self.radius * self.radius)
    }

    /// Σ K(|x − p|) β over the surface photons within r of `x` that arrived on the side of the
    /// unit geometric normal `ng`, of interaction index at most `max_index`: the irradiance at
    /// `x` per unit of each emission spectrum.
    pub fn irradiance(&self, x: Vec3, ng: Vec3, max_index: u32) -> SpectraSum {
        let mut sum = [NodeSpectrum::ZERO; MAX_SPECTRA];
        let r = Vec3::splat(self.radius);
        let (a, b) = (
            ((x - r) / self.cell).floor().as_ivec3(),
            ((x + r) / self.cell).floor().as_ivec3(),
        );
        for z in a.z..=b.z {
            for y in a.y..=b.y {
                for xi in a.x..=b.x {
                    for i in self.in_cell(IVec3::new(xi, y, z)) {
                        let k = self.kernel(self.points[i].distance_squared(x));
                        let ph = &self.photons[i];
                        if k > 0.0 && ph.dir.dot(ng) > 0.0 && ph.index as u32 <= max_index {
                            sum[ph.spectrum as usize] += ph.beta * k;
                        }
                    }
                }
            }
        }
        sum
    }
}

/// The 2D Epanechnikov kernel of squared radius `r2` at squared distance `d2` (0 outside).
#[inline]
pub fn kernel(d2: f32, r2: f32) -> f32 {
    if d2 >= r2 {
        0.0
    } else {
        (2.0 / (std::f32::consts::PI * r2)) * (1.0 - d2 / r2)
    }
}

/// The sum of the channels of `sum` (each spectrum's nodes weighted by `weights`).
#[inline]
pub fn channels(
    sum: &SpectraSum,
    weights: &[super::nodes::NodeWeights],
    scale: impl Fn(&NodeSpectrum) -> NodeSpectrum,
) -> Vec3 {
    weights.iter().zip(sum).map(|(w, s)| w.apply(&scale(s))).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn photon(p: Vec3, dir: Vec3) -> Photon {
        Photon {
            p,
            dir,
            spectrum: 0,
            index: 1,
            beta: NodeSpectrum::splat(1.0),
        }
    }

    /// Photons spread uniformly over a plane with unit flux density give an irradiance of 1
    /// (the kernel integrates to 1); photons from the other side are not counted.
    #[test]
    fn uniform_surface_photons_give_their_density() {
        let n = 400;
        let mut photons = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let p = Vec3::new(i as f32 * 0.01 - 2.0, j as f32 * 0.01 - 2.0, 0.0);
                let mut ph = photon(p, Vec3::Z);
                ph.beta = NodeSpectrum::splat(1e-4); // 1 W/m² over 0.01 m × 0.01 m cells
                photons.push(ph);
                photons.push(photon(p, -Vec3::Z));
            }
        }
        let grid = PhotonGrid::new(photons, 0.1, 2.0);
        let e = grid.irradiance(Vec3::new(0.003, -0.004, 0.0), Vec3::Z, 1)[0];
        assert!((e.mean() - 1.0).abs() < 0.02, "{}", e.mean());
    }
}
