//! Meshes as binary little-endian PLY files (the format Mitsuba 3 reads beside its XML).

use std::fmt::Write as _;

use glam::Vec3;

use crate::mesh::TriangleMesh;

/// A binary little-endian PLY: positions, normals and uv when the mesh has them, optional
/// per-vertex colours (`r, g, b` floats), triangles.
pub fn ply(mesh: &TriangleMesh, colours: Option<&[Vec3]>) -> Vec<u8> {
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    let _ = writeln!(header, "element vertex {}", mesh.positions.len());
    header.push_str("property float x\nproperty float y\nproperty float z\n");
    let normals = mesh.normals.as_ref().filter(|n| n.len() == mesh.positions.len());
    let uvs = mesh.uvs.as_ref().filter(|u| u.len() == mesh.positions.len());
    let colours = colours.filter(|c| c.len() == mesh.positions.len());
    if normals.is_some() {
        header.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    if uvs.is_some() {
        header.push_str("property float u\nproperty float v\n");
    }
    if colours.is_some() {
        header.push_str("property float r\nproperty float g\nproperty float b\n");
    }
    let _ = writeln!(header, "element face {}", mesh.indices.len());
    header.push_str("property list uchar int vertex_indices\nend_header\n");
    let mut out = header.into_bytes();
    for (k, p) in mesh.positions.iter().enumerate() {
        let mut push = |v: f32| out.extend_from_slice(&v.to_le_bytes());
        push(p.x);
        push(p.y);
        push(p.z);
        if let Some(n) = normals {
            push(n[k].x);
            push(n[k].y);
            push(n[k].z);
        }
        if let Some(u) = uvs {
            push(u[k].x);
            push(u[k].y);
        }
        if let Some(c) = colours {
            push(c[k].x);
            push(c[k].y);
            push(c[k].z);
        }
    }
    for t in &mesh.indices {
        out.push(3);
        for i in t {
            out.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    out
}
