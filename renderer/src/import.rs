//! Mesh import: Wavefront OBJ (through `tobj`) and glTF 2.0 (through `gltf`), with each
//! material's diffuse / base colour and its texture.
//!
//! Conventions: OBJ coordinates are taken as they are (place the mesh with the object's
//! `transform`). glTF is y-up; its points are rotated into Turbid's z-up frame,
//! (x, y, z)_glTF → (x, −z, y). Texture coordinates follow OBJ (v up); glTF's v is flipped.
//! Textures are sRGB-encoded (both formats say so for colour) and decoded to linear.
//!
//! Every number read is checked: colours (MTL `Kd`, glTF base colour, texels) must be finite
//! reflectances in [0, 1], vertices finite and within
//! [`crate::check::MAX_WORLD_COORDINATE_M`] of the origin after the node transforms, and glTF
//! nodes must form trees (a node that is its own ancestor is an error, not an endless walk).

use std::path::Path;

use glam::{Mat4, Vec2, Vec3};

use crate::mesh::{MeshError, TriangleMesh};
use crate::texture::{ImageTexture, Texture};

/// What can go wrong importing a mesh or a texture.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The extension names no format we read.
    #[error("unknown mesh format '.{0}' (expected .obj, .gltf or .glb)")]
    UnknownFormat(String),
    /// tobj could not read the OBJ or its MTL.
    #[error("cannot read OBJ: {0}")]
    Obj(#[source] tobj::LoadError),
    /// The gltf crate could not read the file or its buffers.
    #[error("cannot read glTF: {0}")]
    Gltf(#[source] gltf::Error),
    /// An image could not be read.
    #[error(transparent)]
    Image(#[from] turbid_core::CoreError),
    /// A texture a material names could not be read.
    #[error("texture {file}: {source}")]
    Texture {
        /// The texture's file name as the material gives it.
        file: String,
        /// Why.
        source: Box<ImportError>,
    },
    /// A texel is not a reflectance.
    #[error("texel ({x}, {y}) = {value:?} must be finite and lie in [0, 1]")]
    Texel {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// Its linear RGB.
        value: [f32; 3],
    },
    /// A material colour is not a reflectance.
    #[error("{what} {value:?} of material '{material}' must be finite and lie in [0, 1]")]
    Colour {
        /// `Kd` or `base colour factor`.
        what: &'static str,
        /// The material's name.
        material: String,
        /// The colour.
        value: [f32; 3],
    },
    /// The geometry of one object is malformed.
    #[error("object '{object}': {source}")]
    Mesh {
        /// The object's (or glTF mesh's) name.
        object: String,
        /// What is wrong.
        source: MeshError,
    },
    /// The file has nothing to render.
    #[error("the {0} file holds no triangles")]
    NoGeometry(&'static str),
    /// A glTF file without a scene.
    #[error("the glTF file has no scene")]
    NoScene,
    /// A glTF primitive without positions.
    #[error("a primitive has no positions")]
    NoPositions,
    /// A glTF texture refers to an image that is not there.
    #[error("a texture refers to a missing image")]
    MissingImage,
    /// A glTF texture's pixel format we do not decode.
    #[error("unsupported glTF texture format {0}")]
    TextureFormat(String),
    /// A glTF node reached twice: a cycle, or a node with two parents.
    #[error("glTF node {0} is reached twice (its own ancestor, or a child of two nodes): nodes must form trees")]
    NodeCycle(usize),
}

fn reflectance(c: Vec3) -> bool {
    c.to_array().iter().all(|v| (0.0..=1.0).contains(v))
}

/// A mesh with the diffuse reflectance its file gives it.
#[derive(Debug)]
pub struct ImportedMesh {
    /// Geometry (its `material` index is local to the import, see `albedo`).
    pub mesh: TriangleMesh,
    /// The diffuse reflectance: a texture or a constant colour.
    pub albedo: Texture,
}

/// Reads an OBJ or glTF file by its extension.
pub fn load_mesh_file(path: &Path) -> Result<Vec<ImportedMesh>, ImportError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "obj" => load_obj(path),
        "gltf" | "glb" => load_gltf(path),
        _ => Err(ImportError::UnknownFormat(ext)),
    }
}

/// Reads an image file as a linear-sRGB reflectance texture; every texel must be finite and in
/// [0, 1] (an EXR may hold anything).
pub fn load_mesh_texture(path: &Path) -> Result<Texture, ImportError> {
    let img = turbid_core::Image::read(path)?;
    let rgb = img.to_interleaved_rgb()?;
    let texels: Vec<Vec3> = rgb.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    if let Some(i) = texels.iter().position(|t| !reflectance(*t)) {
        return Err(ImportError::Texel {
            x: i % img.width().max(1),
            y: i / img.width().max(1),
            value: texels[i].to_array(),
        });
    }
    Ok(Texture::Image(ImageTexture {
        width: img.width(),
        height: img.height(),
        texels,
    }))
}

/// Reads a Wavefront OBJ with its MTL materials (`Kd`, `map_Kd`).
pub fn load_obj(path: &Path) -> Result<Vec<ImportedMesh>, ImportError> {
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj(path, &options).map_err(ImportError::Obj)?;
    let materials = materials.unwrap_or_default();
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for model in models {
        let m = &model.mesh;
        // An object without faces (points, lines, or nothing) contributes nothing.
        if m.indices.len() < 3 {
            continue;
        }
        let positions: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let normals = (m.normals.len() == m.positions.len()).then(|| {
            m.normals
                .chunks_exact(3)
                .map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero())
                .collect()
        });
        let uvs = (m.texcoords.len() / 2 == positions.len() && !m.texcoords.is_empty())
            .then(|| m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])).collect());
        let indices = m.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        let albedo = match m.material_id.and_then(|i| materials.get(i)) {
            Some(mat) => match &mat.diffuse_texture {
                Some(tex) => load_mesh_texture(&dir.join(tex)).map_err(|e| ImportError::Texture {
                    file: tex.clone(),
                    source: Box::new(e),
                })?,
                None => {
                    let kd = mat.diffuse.map(Vec3::from_array).unwrap_or(Vec3::splat(0.5));
                    if !reflectance(kd) {
                        return Err(ImportError::Colour {
                            what: "Kd",
                            material: mat.name.clone(),
                            value: kd.to_array(),
                        });
                    }
                    Texture::Constant(kd)
                }
            },
            None => Texture::Constant(Vec3::splat(0.5)),
        };
        let mesh = TriangleMesh {
            positions,
            normals,
            uvs,
            indices,
            material: 0,
            emission: None,
        };
        mesh.validate().map_err(|source| ImportError::Mesh {
            object: model.name.clone(),
            source,
        })?;
        out.push(ImportedMesh { mesh, albedo });
    }
    if out.is_empty() {
        return Err(ImportError::NoGeometry("OBJ"));
    }
    Ok(out)
}

/// Reads a glTF 2.0 file (`.gltf` with its buffers, or `.glb`): every mesh primitive of the
/// default scene with its node transforms and base colour (factor × texture).
pub fn load_gltf(path: &Path) -> Result<Vec<ImportedMesh>, ImportError> {
    let (doc, buffers, images) = gltf::import(path).map_err(ImportError::Gltf)?;
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or(ImportError::NoScene)?;
    // glTF y-up → Turbid z-up.
    let y_up_to_z_up = Mat4::from_cols_array(&[
        1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ]);
    let mut out = Vec::new();
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, y_up_to_z_up)).collect();
    // glTF nodes form disjoint trees: a node met twice closes a cycle (or has two parents).
    let mut seen = vec![false; doc.nodes().len()];
    while let Some((node, parent)) = stack.pop() {
        match seen.get_mut(node.index()) {
            Some(s) if !*s => *s = true,
            _ => return Err(ImportError::NodeCycle(node.index())),
        }
        let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for child in node.children() {
            stack.push((child, m));
        }
        let Some(mesh) = node.mesh() else { continue };
        for prim in mesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or(ImportError::NoPositions)?
                .map(Vec3::from_array)
                .collect();
            let normals = reader
                .read_normals()
                .map(|n| n.map(Vec3::from_array).collect::<Vec<_>>());
            let uvs = reader
                .read_tex_coords(0)
                .map(|t| t.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect::<Vec<_>>());
            let flat: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            let indices = flat.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
            let pbr = prim.material().pbr_metallic_roughness();
            let f = pbr.base_color_factor();
            let factor = Vec3::new(f[0], f[1], f[2]);
            if !reflectance(factor) {
                return Err(ImportError::Colour {
                    what: "base colour factor",
                    material: prim.material().name().unwrap_or("(unnamed)").to_string(),
                    value: factor.to_array(),
                });
            }
            let albedo = match pbr.base_color_texture() {
                Some(info) => {
                    let img = images
                        .get(info.texture().source().index())
                        .ok_or(ImportError::MissingImage)?;
                    Texture::Image(gltf_image(img, factor)?)
                }
                None => Texture::Constant(factor),
            };
            let mut tm = TriangleMesh {
                positions,
                normals,
                uvs,
                indices,
                material: 0,
                emission: None,
            };
            tm.transform(m);
            tm.validate().map_err(|source| ImportError::Mesh {
                object: mesh.name().unwrap_or("(unnamed)").to_string(),
                source,
            })?;
            out.push(ImportedMesh { mesh: tm, albedo });
        }
    }
    if out.is_empty() {
        return Err(ImportError::NoGeometry("glTF"));
    }
    Ok(out)
}

fn gltf_image(img: &gltf::image::Data, factor: Vec3) -> Result<ImageTexture, ImportError> {
    use gltf::image::Format;
    let channels = match img.format {
        Format::R8 => 1,
        Format::R8G8 => 2,
        Format::R8G8B8 => 3,
        Format::R8G8B8A8 => 4,
        other => return Err(ImportError::TextureFormat(format!("{other:?}"))),
    };
    let texels = img
        .pixels
        .chunks_exact(channels)
        .map(|p| {
            let c = |k: usize| turbid_core::color::srgb_decode(p[k.min(channels - 1)] as f32 / 255.0);
            Vec3::new(c(0), c(1), c(2)) * factor
        })
        .collect();
    Ok(ImageTexture {
        width: img.width as usize,
        height: img.height as usize,
        texels,
    })
}
