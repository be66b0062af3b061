//! Ray–scene intersection: every triangle of the scene in one obvhs compressed wide BVH
//! (CWBVH, Ylitie et al. 2017, "Efficient Incoherent Ray Traversal on GPUs Through Compressed
//! Wide BVHs", HPG), closest hit for path segments and any hit for shadow rays.

use glam::{Vec2, Vec3, Vec3A};
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray, RayHit},
    triangle::Triangle,
};

use crate::mesh::TriangleMesh;

/// A ray's closest intersection with a surface.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Distance along the (unit) ray, metres.
    pub t: f32,
    /// The point, world frame.
    pub p: Vec3,
    /// Unit geometric normal, on the side the ray came from.
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normals), on the same side as `ng`.
    pub ns: Vec3,
    /// Texture coordinates.
    pub uv: Vec2,
    /// Index of the mesh.
    pub mesh: u32,
    /// Whether the ray hit the front face (the side the vertex winding makes the normal point to).
    pub front_face: bool,
}

/// Up to this many triangles the scene is tested triangle by triangle without a BVH: for a
/// handful of triangles the wide BVH's per-ray setup and node decoding cost more than the tests
/// it saves (the benchmark scene's plane is two triangles).
const BRUTE_FORCE_TRIANGLES: usize = 8;

/// The scene's triangles and their BVH.
pub struct Geometry {
    /// The meshes, as given.
    pub meshes: Vec<TriangleMesh>,
    triangles: Vec<Triangle>,
    /// Unit geometric normal (v1 − v0) × (v2 − v0) of each triangle, in the same order.
    normals: Vec<Vec3>,
    /// (mesh, triangle within mesh) of each triangle in BVH primitive order.
    owners: Vec<(u32, u32)>,
    bvh: Option<CwBvh>,
}

impl Geometry {
    /// Builds the BVH over every triangle of `meshes`.
    pub fn new(meshes: Vec<TriangleMesh>) -> Self {
        Self::build(meshes, BRUTE_FORCE_TRIANGLES)
    }

    /// Builds a BVH if there are more than `brute_force` triangles.
    fn build(meshes: Vec<TriangleMesh>, brute_force: usize) -> Self {
        let mut tris = Vec::new();
        let mut owners = Vec::new();
        for (mi, m) in meshes.iter().enumerate() {
            for (ti, idx) in m.indices.iter().enumerate() {
                let v = |k: usize| Vec3A::from(m.positions[idx[k] as usize]);
                tris.push(Triangle {
                    v0: v(0),
                    v1: v(1),
                    v2: v(2),
                });
                owners.push((mi as u32, ti as u32));
            }
        }
        let bvh = (tris.len() > brute_force).then(|| {
            build_cwbvh_from_tris(
                &tris,
                BvhBuildParams::medium_build(),
                &mut std::time::Duration::default(),
            )
        });
        // Reorder triangles into BVH primitive order so the traversal closure reads them linearly.
        let (triangles, owners) = match &bvh {
            Some(b) => (
                b.primitive_indices.iter().map(|&i| tris[i as usize]).collect(),
                b.primitive_indices.iter().map(|&i| owners[i as usize]).collect(),
            ),
            None => (tris, owners),
        };
        let normals = triangles
            .iter()
            .map(|t: &Triangle| (t.v1 - t.v0).cross(t.v2 - t.v0).normalize_or_zero().into())
            .collect();
        Self {
            meshes,
            triangles,
            normals,
            owners,
            bvh,
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The closest surface along `origin + t dir`, t in (t_min, t_max).
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        if self.triangles.is_empty() {
            return None;
        }
        let wt = WatertightRay::new(origin, dir);
        let mut hit = RayHit::none();
        match &self.bvh {
            Some(bvh) => {
                let ray = Ray::new(origin.into(), dir.into(), t_min, t_max);
                if !bvh.ray_traverse(ray, &mut hit, |r, id| wt.intersect(&self.triangles[id], r.tmin, r.tmax)) {
                    return None;
                }
            }
            None => {
                // The closest of a few triangles, each tested against the shrinking interval.
                let mut t_best = t_max;
                for (i, tri) in self.triangles.iter().enumerate() {
                    let t = wt.intersect(tri, t_min, t_best);
                    if t < t_best {
                        t_best = t;
                        hit.t = t;
                        hit.primitive_id = i as u32;
                    }
                }
                if !(t_best < t_max) {
                    return None;
                }
            }
        }
        let prim = hit.primitive_id as usize;
        let tri = &self.triangles[prim];
        let (mi, ti) = self.owners[prim];
        let mesh = &self.meshes[mi as usize];
        let idx = mesh.indices[ti as usize];
        let p = origin + hit.t * dir;
        let (b1, b2) = barycentric(p, tri);
        let b0 = 1.0 - b1 - b2;
        let n_geo = self.normals[prim];
        let front_face = n_geo.dot(dir) < 0.0;
        let ng = if front_face { n_geo } else { -n_geo };
        let ns = match &mesh.normals {
            Some(n) => {
                let s =
                    (n[idx[0] as usize] * b0 + n[idx[1] as usize] * b1 + n[idx[2] as usize] * b2).normalize_or_zero();
                let s = if front_face { s } else { -s };
                if s.dot(ng) > 0.0 { s } else { ng }
            }
            None => ng,
        };
        let uv = match &mesh.uvs {
            Some(uv) => uv[idx[0] as usize] * b0 + uv[idx[1] as usize] * b1 + uv[idx[2] as usize] * b2,
            None => Vec2::new(b1, b2),
        };
        Some(SurfaceHit {
            t: hit.t,
            p,
            ng,
            ns,
            uv,
            mesh: mi,
            front_face,
        })
    }

    /// Whether anything blocks `origin + t dir` for t in (t_min, t_max).
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let wt = WatertightRay::new(origin, dir);
        match &self.bvh {
            None => self.triangles.iter().any(|tri| wt.intersect(tri, t_min, t_max) < t_max),
            Some(bvh) => {
                let ray = Ray::new(origin.into(), dir.into(), t_min, t_max);
                !bvh.ray_traverse_miss(ray, |r, id| wt.intersect(&self.triangles[id], r.tmin, r.tmax))
            }
        }
    }
}

/// Barycentric coordinates (of v1, v2) of a point in the triangle's plane (Ericson 2005,
/// "Real-Time Collision Detection", §3.4).
#[inline]
fn barycentric(p: Vec3, tri: &Triangle) -> (f32, f32) {
    let (a, b, c) = (Vec3::from(tri.v0), Vec3::from(tri.v1), Vec3::from(tri.v2));
    let (e0, e1, ep) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (ep.dot(e0), ep.dot(e1));
    let denom = d00 * d11 - d01 * d01;
    if denom == 0.0 {
        return (0.0, 0.0);
    }
    let v = ((d11 * d20 - d01 * d21) / denom).clamp(0.0, 1.0);
    let w = ((d00 * d21 - d01 * d20) / denom).clamp(0.0, 1.0 - v);
    (v, w)
}

/// A ray prepared for watertight ray–triangle tests (Woop, Benthin & Wald 2013, "Watertight
/// Ray/Triangle Intersection", JCGT 2(1)): the axis of largest direction component becomes z and
/// the triangle is sheared into the ray's frame, so that rays through a shared edge or vertex hit
/// exactly one of the triangles — never none (obvhs's Möller–Trumbore test can leak there).
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    origin: Vec3A,
    /// The shear as three rows: e_kx − s_x e_kz, e_ky − s_y e_kz and e_kz, so that a vertex
    /// relative to the origin maps to (x′, y′, z) by three dot products (the same numbers as
    /// Woop et al.'s permute-then-shear: the extra terms are exact products by 0 and 1).
    row_x: Vec3A,
    row_y: Vec3A,
    row_z: Vec3A,
    sz: f32,
}

impl WatertightRay {
    /// Prepares the ray `origin + t dir`.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let d = dir.to_array();
        let dz = d[kz];
        // The two axes after kz, swapped when the ray runs down kz (to keep the winding).
        let (kx, ky) = match (kz, dz < 0.0) {
            (0, false) => (1, 2),
            (0, true) => (2, 1),
            (1, false) => (2, 0),
            (1, true) => (0, 2),
            (_, false) => (0, 1),
            (_, true) => (1, 0),
        };
        let (sx, sy, sz) = (d[kx] / dz, d[ky] / dz, 1.0 / dz);
        // e_k − s e_kz written out: 1 at k, 0 − s at kz, +0 at the third axis (the same bits as
        // the vector expression for finite s: 1 − s·0 = 1 and 0 − s·0 = +0).
        let row = |k: usize, s: f32| {
            let mut r = [0.0f32; 3];
            r[k] = 1.0;
            r[kz] = 0.0 - s;
            Vec3A::from_array(r)
        };
        Self {
            origin: origin.into(),
            row_x: row(kx, sx),
            row_y: row(ky, sy),
            row_z: Vec3A::AXES[kz],
            sz,
        }
    }

    /// Distance to the triangle along the ray if it lies in (t_min, t_max), else ∞.
    #[inline(always)]
    pub fn intersect(&self, tri: &Triangle, t_min: f32, t_max: f32) -> f32 {
        let (a, b, c) = (tri.v0 - self.origin, tri.v1 - self.origin, tri.v2 - self.origin);
        let (ax, ay) = (self.row_x.dot(a), self.row_y.dot(a));
        let (bx, by) = (self.row_x.dot(b), self.row_y.dot(b));
        let (cx, cy) = (self.row_x.dot(c), self.row_y.dot(c));
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // Exactly on an edge in single precision: decide in double precision.
            u = (cx as f64 * by as f64 - cy as f64 * bx as f64) as f32;
            v = (ax as f64 * cy as f64 - ay as f64 * cx as f64) as f32;
            w = (bx as f64 * ay as f64 - by as f64 * ax as f64) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return f32::INFINITY;
        }
        let det = u + v + w;
        if det == 0.0 {
            return f32::INFINITY;
        }
        let (az, bz, cz) = (self.row_z.dot(a), self.row_z.dot(b), self.row_z.dot(c));
        let t_scaled = self.sz * (u * az + v * bz + w * cz);
        let t = t_scaled / det;
        if t > t_min && t < t_max { t } else { f32::INFINITY }
    }
}

/// The offset that moves a ray origin off a surface at `p` to avoid self-intersection.
#[inline]
pub fn ray_epsilon(p: Vec3) -> f32 {
    1e-4 * (1.0 + p.abs().max_element())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_hits_and_shadow_rays_on_two_planes() {
        let near = TriangleMesh::rectangle(0.0, 0.0, 1.0, 2.0, 2.0, 0);
        let far = TriangleMesh::rectangle(0.0, 0.0, 3.0, 2.0, 2.0, 0);
        let g = Geometry::new(vec![far, near]);
        let h = g
            .intersect(Vec3::new(0.1, 0.2, 0.0), Vec3::Z, 0.0, f32::INFINITY)
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-6 && h.mesh == 1);
        assert!(h.ng.dot(Vec3::Z) < 0.0 && !h.front_face);
        // Straight through the shared diagonal of the rectangles' two triangles: watertight.
        let o = Vec3::ZERO;
        assert!(g.occluded(o, Vec3::Z, 0.0, 2.0));
        assert!(!g.occluded(o, Vec3::Z, 0.0, 0.5));
        assert!(
            g.intersect(Vec3::new(5.0, 0.0, 0.0), Vec3::Z, 0.0, f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn the_bvh_and_the_triangle_loop_find_the_same_hits() {
        // Five rectangles (10 triangles) at different heights and tilts: closest hits and shadow
        // rays from random origins and directions agree between the BVH and the brute-force loop.
        let meshes = || {
            (0..5)
                .map(|k| {
                    let mut m = TriangleMesh::rectangle(0.3 * k as f32, -0.2 * k as f32, 0.5 * k as f32, 1.5, 1.0, 0);
                    for p in &mut m.positions {
                        p.z += 0.2 * p.x;
                    }
                    m
                })
                .collect::<Vec<_>>()
        };
        let (bvh, brute) = (Geometry::build(meshes(), 0), Geometry::build(meshes(), usize::MAX));
        assert!(bvh.bvh.is_some() && brute.bvh.is_none());
        let mut s = crate::rng::Sampler::new(5, 0, 0);
        let mut hits = 0;
        for _ in 0..4000 {
            let o = Vec3::new(
                s.next_f32() * 3.0 - 1.0,
                s.next_f32() * 3.0 - 1.5,
                s.next_f32() * 4.0 - 1.5,
            );
            let d = crate::sampling::uniform_sphere(s.next_2d());
            let (a, b) = (bvh.intersect(o, d, 0.0, 10.0), brute.intersect(o, d, 0.0, 10.0));
            assert_eq!(a.map(|h| (h.t, h.mesh)), b.map(|h| (h.t, h.mesh)), "{o} {d}");
            hits += usize::from(a.is_some());
            assert_eq!(bvh.occluded(o, d, 0.0, 2.0), brute.occluded(o, d, 0.0, 2.0));
        }
        assert!(hits > 500, "{hits}");
    }
}
