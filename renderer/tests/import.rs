//! Mesh import: OBJ with an MTL material and a texture, glTF with a node transform and a base
//! colour, checked by rendering-independent facts (positions, colours, the frame conversion).

use std::path::Path;

use glam::{Vec2, Vec3};
use turbid_render::import::load_mesh_file;
use turbid_render::texture::Texture;

fn write_png(path: &Path, rgb: [u8; 3]) {
    let img = image::RgbImage::from_pixel(2, 2, image::Rgb(rgb));
    img.save(path).unwrap();
}

#[test]
fn obj_with_mtl_colour_and_texture() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("quad.obj"),
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n\
         o second\nv 0 0 1\nv 1 0 1\nv 0 1 1\nusemtl plain\nf 5 6 7\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("quad.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd t.png\nnewmtl plain\nKd 0.2 0.4 0.6\n",
    )
    .unwrap();
    write_png(&dir.path().join("t.png"), [188, 188, 188]); // sRGB 188 ≈ linear 0.5
    let meshes = load_mesh_file(&dir.path().join("quad.obj")).unwrap();
    assert_eq!(meshes.len(), 2);
    let quad = &meshes[0];
    assert_eq!(quad.mesh.indices.len(), 2, "the quad is triangulated");
    assert_eq!(quad.mesh.positions.len(), 4);
    match &quad.albedo {
        Texture::Image(t) => {
            let c = t.lookup(Vec2::new(0.3, 0.6));
            assert!(
                (c - Vec3::splat(0.5)).abs().max_element() < 0.01,
                "sRGB decoded to linear: {c:?}"
            );
        }
        other => panic!("expected an image texture, got {other:?}"),
    }
    match &meshes[1].albedo {
        Texture::Constant(c) => assert_eq!(*c, Vec3::new(0.2, 0.4, 0.6)),
        other => panic!("expected a constant colour, got {other:?}"),
    }
}

#[test]
fn gltf_with_a_node_transform_and_base_colour_in_z_up() {
    let dir = tempfile::tempdir().unwrap();
    // One triangle (0,0,0), (1,0,0), (0,1,0) in glTF's y-up frame, under a node translated by (0, 2, 0).
    let mut bin = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    for i in [0u16, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    std::fs::write(dir.path().join("tri.bin"), &bin).unwrap();
    let json = r#"{
      "asset": {"version": "2.0"},
      "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0, "translation": [0, 2, 0]}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
      "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.3, 1.0]}}],
      "buffers": [{"uri": "tri.bin", "byteLength": 42}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
        {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
      ]
    }"#;
    std::fs::write(dir.path().join("tri.gltf"), json).unwrap();
    let meshes = load_mesh_file(&dir.path().join("tri.gltf")).unwrap();
    assert_eq!(meshes.len(), 1);
    let p = &meshes[0].mesh.positions;
    // glTF (x, y, z) → Turbid (x, −z, y): the node's +2 in glTF y becomes +2 in z.
    assert!((p[0] - Vec3::new(0.0, 0.0, 2.0)).length() < 1e-6, "{p:?}");
    assert!((p[1] - Vec3::new(1.0, 0.0, 2.0)).length() < 1e-6, "{p:?}");
    assert!((p[2] - Vec3::new(0.0, 0.0, 3.0)).length() < 1e-6, "{p:?}");
    match &meshes[0].albedo {
        Texture::Constant(c) => assert!((*c - Vec3::new(0.1, 0.2, 0.3)).length() < 1e-6),
        other => panic!("{other:?}"),
    }
}

#[test]
fn unknown_formats_and_broken_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.stl");
    std::fs::write(&p, "solid").unwrap();
    assert!(load_mesh_file(&p).unwrap_err().to_string().contains(".stl"));
    let g = dir.path().join("x.gltf");
    std::fs::write(&g, "{ not json").unwrap();
    assert!(load_mesh_file(&g).is_err());
}
