//! Triangle meshes: positions, optional per-vertex normals and texture coordinates, a material
//! and an optional emission (which makes the mesh an area light).

use glam::{Mat4, Vec2, Vec3};

/// A triangle mesh in world space.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// Vertex positions, metres, world frame.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (unit), if any; the geometric normal is used otherwise.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, if any.
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles as vertex indices, counter-clockwise seen from the front.
    pub indices: Vec<[u32; 3]>,
    /// Index of the material in the scene's material list.
    pub material: usize,
    /// Index of the emission in the scene's emission list, if the mesh emits.
    pub emission: Option<usize>,
}

impl TriangleMesh {
    /// Applies an affine transform to positions and normals (normals by the inverse transpose).
    pub fn transform(&mut self, m: Mat4) {
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        if let Some(ns) = &mut self.normals {
            let nm = m.inverse().transpose();
            for n in ns {
                *n = nm.transform_vector3(*n).normalize_or_zero();
            }
        }
    }

    /// Checks indices and numbers: every vertex within
    /// [`crate::check::MAX_WORLD_COORDINATE_M`] of the origin, normals and texture coordinates
    /// finite.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        if n > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(n));
        }
        if self.indices.iter().flatten().any(|&i| i as usize >= n) {
            return Err(MeshError::VertexIndex(n));
        }
        let world = crate::check::Interval::closed(
            -crate::check::MAX_WORLD_COORDINATE_M,
            crate::check::MAX_WORLD_COORDINATE_M,
        );
        if let Some((i, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.to_array().iter().all(|&c| world.contains(c as f64)))
        {
            return Err(MeshError::Position {
                vertex: i,
                position: *p,
            });
        }
        if self.normals.as_ref().is_some_and(|v| v.len() != self.positions.len()) {
            return Err(MeshError::NormalCount);
        }
        if self.normals.as_ref().is_some_and(|v| v.iter().any(|n| !n.is_finite())) {
            return Err(MeshError::NotFinite("normal"));
        }
        if self.uvs.as_ref().is_some_and(|v| v.len() != self.positions.len()) {
            return Err(MeshError::UvCount);
        }
        if self.uvs.as_ref().is_some_and(|v| v.iter().any(|t| !t.is_finite())) {
            return Err(MeshError::NotFinite("texture coordinate"));
        }
        Ok(())
    }

    /// An axis-aligned rectangle in the plane z = `z` centred at (`cx`, `cy`), facing +z.
    pub fn rectangle(cx: f32, cy: f32, z: f32, size_x: f32, size_y: f32, material: usize) -> Self {
        let (hx, hy) = (0.5 * size_x, 0.5 * size_y);
        Self {
            positions: vec![
                Vec3::new(cx - hx, cy - hy, z),
                Vec3::new(cx + hx, cy - hy, z),
                Vec3::new(cx + hx, cy + hy, z),
                Vec3::new(cx - hx, cy + hy, z),
            ],
            normals: None,
            uvs: Some(vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 1.0),
            ]),
            indices: vec![[0, 1, 2], [0, 2, 3]],
            material,
            emission: None,
        }
    }

    /// An axis-aligned box centred at `centre` with half-extents `half`, faces pointing inward when
    /// `inward` (an enclosure seen from inside), outward otherwise.
    pub fn cuboid(centre: Vec3, half: Vec3, inward: bool, material: usize) -> Self {
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = positions.len() as u32;
                for (a, b) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    let mut p = centre;
                    p[axis] += sign * half[axis];
                    p[u] += a * half[u];
                    p[v] += b * half[v];
                    positions.push(p);
                }
                // Counter-clockwise around +n when sign > 0 with (u, v) right-handed.
                let outward = sign > 0.0;
                if outward != inward {
                    indices.push([base, base + 1, base + 2]);
                    indices.push([base, base + 2, base + 3]);
                } else {
                    indices.push([base, base + 2, base + 1]);
                    indices.push([base, base + 3, base + 2]);
                }
            }
        }
        Self {
            positions,
            normals: None,
            uvs: None,
            indices,
            material,
            emission: None,
        }
    }

    /// A UV sphere of `rings` × `segments` facets.
    pub fn sphere(centre: Vec3, radius: f32, rings: u32, segments: u32, material: usize) -> Self {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        for i in 0..=rings {
            let theta = std::f32::consts::PI * i as f32 / rings as f32;
            for j in 0..=segments {
                let phi = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
                let n = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                positions.push(centre + radius * n);
                normals.push(n);
            }
        }
        let mut indices = Vec::new();
        let w = segments + 1;
        for i in 0..rings {
            for j in 0..segments {
                let (a, b, c, d) = (i * w + j, i * w + j + 1, (i + 1) * w + j + 1, (i + 1) * w + j);
                indices.push([a, d, c]);
                indices.push([a, c, b]);
            }
        }
        Self {
            positions,
            normals: Some(normals),
            uvs: None,
            indices,
            material,
            emission: None,
        }
    }
}

/// What is wrong with a [`TriangleMesh`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// More vertices than 32-bit indices reach.
    #[error("{0} vertices are more than 32-bit indices reach")]
    TooManyVertices(usize),
    /// A triangle names a vertex that does not exist.
    #[error("a triangle refers to a vertex beyond the {0} vertices")]
    VertexIndex(usize),
    /// A vertex is not finite or too far from the origin.
    #[error(
        "vertex {vertex} at {position} is not finite or lies beyond {max} m of the origin",
        max = crate::check::MAX_WORLD_COORDINATE_M
    )]
    Position {
        /// Its index.
        vertex: usize,
        /// Where it is.
        position: Vec3,
    },
    /// Normals and positions differ in number.
    #[error("the mesh has a different number of normals and positions")]
    NormalCount,
    /// Texture coordinates and positions differ in number.
    #[error("the mesh has a different number of texture coordinates and positions")]
    UvCount,
    /// A normal or a texture coordinate is NaN or infinite.
    #[error("a {0} is not finite")]
    NotFinite(&'static str),
}
