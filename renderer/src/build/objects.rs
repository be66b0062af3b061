//! Objects: shapes to triangle meshes in the world frame, their transforms and materials.

use super::*;

/// The meshes of `[[objects]]`, each with its own material (index into `materials`) and emission
/// (index into `emissions`), in the world frame.
pub(super) struct Objects {
    pub(super) materials: Vec<Material>,
    pub(super) emissions: Vec<Emission>,
    pub(super) meshes: Vec<TriangleMesh>,
}

/// The meshes, materials and emissions of `[[objects]]`.
pub(super) fn build_objects(ctx: &Ctx, objects: &[ObjectSection]) -> Result<Objects, RenderError> {
    let mut materials = Vec::new();
    let mut emissions = Vec::new();
    let mut meshes = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let key = format!("objects[{i}]");
        let transform = object_transform(ctx, &key, &o.transform)?;
        let emission = match &o.emission {
            Some(e) => {
                ctx.within(&format!("{key}.emission.radiance"), Interval::power(), &[e.radiance])?;
                emissions.push(Emission {
                    radiance: e.radiance,
                    spectrum: ctx.emission_spectrum(&format!("{key}.emission.spectrum"), &e.spectrum)?,
                    two_sided: e.two_sided,
                });
                Some(emissions.len() - 1)
            }
            None => None,
        };
        let explicit = match &o.material {
            Some(m) => Some(material(ctx, &format!("{key}.material"), m)?),
            None => None,
        };
        for (mut m, default) in shape_meshes(ctx, &format!("{key}.shape"), &o.shape)? {
            materials.push(explicit.clone().unwrap_or(default));
            m.material = materials.len() - 1;
            m.emission = emission;
            m.transform(transform);
            // The shape's own limits and the transform's keep this true; a mesh file may not.
            m.validate().map_err(|e| ctx.invalid(key.clone(), e))?;
            meshes.push(m);
        }
    }
    Ok(Objects {
        materials,
        emissions,
        meshes,
    })
}

/// The meshes of one object's shape (`skey` its key), in the object's frame, each with the
/// material it has when the object names none.
pub(super) fn shape_meshes(
    ctx: &Ctx,
    skey: &str,
    shape: &ShapeSpec,
) -> Result<Vec<(TriangleMesh, Material)>, RenderError> {
    let grey = Material::Diffuse {
        albedo: Texture::Constant(Vec3::splat(0.5)),
    };
    Ok(match shape {
        ShapeSpec::Seafloor {
            size,
            resolution,
            amplitude,
            feature_size,
            seed,
        } => {
            ctx.sizes(&format!("{skey}.size"), size)?;
            ctx.sizes(&format!("{skey}.feature_size"), &[*feature_size])?;
            ctx.within(
                &format!("{skey}.amplitude"),
                Interval::closed(-crate::check::MAX_SIZE_M, crate::check::MAX_SIZE_M),
                &[*amplitude],
            )?;
            if *resolution == 0 || *resolution > 4096 {
                return Err(ctx.err(
                    format!("{skey}.resolution"),
                    format!("{resolution} must be between 1 and 4096"),
                ));
            }
            let m = seafloor::heightfield(
                Vec2::from_array(*size),
                *resolution,
                *amplitude,
                *feature_size,
                *seed,
                0,
            );
            let default = Material::Diffuse {
                albedo: Texture::Seafloor {
                    sand: Vec3::from_array(sand_default()),
                    rock: Vec3::from_array(rock_default()),
                    scale: 1.0,
                    seed: *seed,
                },
            };
            vec![(m, default)]
        }
        ShapeSpec::Rocks {
            count,
            area,
            radius,
            seed,
        } => {
            ctx.coordinates(&format!("{skey}.area"), area)?;
            ctx.sizes(&format!("{skey}.radius"), radius)?;
            if !(radius[1] >= radius[0]) {
                return Err(ctx.err(format!("{skey}.radius"), "needs 0 < min <= max"));
            }
            if *count > 10_000 {
                return Err(ctx.err(format!("{skey}.count"), format!("{count} rocks is more than 10000")));
            }
            (0..*count)
                .map(|k| {
                    let (u, v, s) = (
                        seafloor::hash01(k, 0, *seed),
                        seafloor::hash01(k, 1, *seed),
                        seafloor::hash01(k, 2, *seed),
                    );
                    let centre = Vec3::new(
                        area[0] + u * (area[2] - area[0]),
                        area[1] + v * (area[3] - area[1]),
                        0.0,
                    );
                    let r = radius[0] + s * (radius[1] - radius[0]);
                    let m = seafloor::rock(centre + Vec3::new(0.0, 0.0, 0.2 * r), r, seed.wrapping_add(k), 0);
                    let default = Material::Diffuse {
                        albedo: Texture::Seafloor {
                            sand: Vec3::new(0.3, 0.28, 0.24),
                            rock: Vec3::new(0.12, 0.12, 0.11),
                            scale: 0.3,
                            seed: k,
                        },
                    };
                    (m, default)
                })
                .collect()
        }
        ShapeSpec::Rectangle { center, size } => {
            ctx.coordinates(&format!("{skey}.center"), center)?;
            ctx.sizes(&format!("{skey}.size"), size)?;
            let m = TriangleMesh::rectangle(center[0], center[1], center[2], size[0], size[1], 0);
            vec![(m, grey)]
        }
        ShapeSpec::Box { center, size, inward } => {
            ctx.coordinates(&format!("{skey}.center"), center)?;
            ctx.sizes(&format!("{skey}.size"), size)?;
            let m = TriangleMesh::cuboid(Vec3::from_array(*center), 0.5 * Vec3::from_array(*size), *inward, 0);
            vec![(m, grey)]
        }
        ShapeSpec::Sphere { center, radius } => {
            ctx.coordinates(&format!("{skey}.center"), center)?;
            ctx.sizes(&format!("{skey}.radius"), &[*radius])?;
            // Tessellate so the chord's sagitta r(1 − cos(π/n)) stays within max(0.2 mm, r/500):
            // fine for a boulder, a few hundred triangles for a marine-snow particle.
            let tol = (2e-4f32).max(radius / 500.0);
            let segments = (std::f32::consts::PI / (1.0 - tol / radius).clamp(-1.0, 1.0).acos())
                .ceil()
                .clamp(12.0, 96.0) as u32;
            let m = TriangleMesh::sphere(Vec3::from_array(*center), *radius, segments / 2, segments, 0);
            vec![(m, grey)]
        }
        ShapeSpec::Amphora { height } => {
            ctx.within(&format!("{skey}.height"), Interval::right_open(1e-3, 100.0), &[*height])?;
            let terracotta = Material::Diffuse {
                albedo: Texture::Constant(Vec3::new(0.45, 0.22, 0.12)),
            };
            vec![(crate::amphora::amphora(*height, 0), terracotta)]
        }
        ShapeSpec::Mesh { file } => {
            let asset = ctx.asset(file);
            if !asset.is_file() {
                return Err(RenderError::Asset {
                    path: ctx.path.to_path_buf(),
                    key: format!("{skey}.file"),
                    asset,
                    message: "no such file".into(),
                });
            }
            let imported = crate::import::load_mesh_file(&asset).map_err(|source| RenderError::Import {
                path: ctx.path.to_path_buf(),
                key: format!("{skey}.file"),
                asset: asset.clone(),
                source: Box::new(source),
            })?;
            imported
                .into_iter()
                .map(|im| (im.mesh, Material::Diffuse { albedo: im.albedo }))
                .collect()
        }
    })
}

pub(super) fn sand_default() -> [f32; 3] {
    [0.55, 0.5, 0.4]
}
pub(super) fn rock_default() -> [f32; 3] {
    [0.2, 0.19, 0.17]
}

pub(super) fn object_transform(ctx: &Ctx, key: &str, t: &TransformSpec) -> Result<Mat4, RenderError> {
    ctx.coordinates(&format!("{key}.transform.translate"), &t.translate)?;
    ctx.within(
        &format!("{key}.transform.rotate_deg"),
        Interval::closed(-36000.0, 36000.0),
        &t.rotate_deg,
    )?;
    let s = t.scale.unwrap_or(1.0);
    ctx.within(
        &format!("{key}.transform.scale"),
        Interval::closed(crate::check::MIN_SCALE, crate::check::MAX_SCALE),
        &[s],
    )?;
    let [rx, ry, rz] = t.rotate_deg.map(f32::to_radians);
    let q = Quat::from_euler(EulerRot::ZYX, rz, ry, rx);
    Ok(Mat4::from_scale_rotation_translation(
        Vec3::splat(s),
        q,
        Vec3::from_array(t.translate),
    ))
}

pub(super) fn rgb(ctx: &Ctx, key: &str, c: [f32; 3]) -> Result<Vec3, RenderError> {
    if c.iter().all(|v| (0.0..=1.0).contains(v)) {
        Ok(Vec3::from_array(c))
    } else {
        Err(ctx.err(
            key,
            format!("reflectance {c:?} must lie in [0, 1] (energy conservation)"),
        ))
    }
}

pub(super) fn material(ctx: &Ctx, key: &str, m: &MaterialSpec) -> Result<Material, RenderError> {
    Ok(match m {
        MaterialSpec::Diffuse { albedo, texture } => match texture {
            Some(file) => {
                let asset = ctx.asset(file);
                let tex = crate::import::load_mesh_texture(&asset).map_err(|source| RenderError::Import {
                    path: ctx.path.to_path_buf(),
                    key: format!("{key}.texture"),
                    asset,
                    source: Box::new(source),
                })?;
                Material::Diffuse { albedo: tex }
            }
            None => Material::Diffuse {
                albedo: Texture::Constant(rgb(ctx, &format!("{key}.albedo"), albedo.unwrap_or([0.5; 3]))?),
            },
        },
        MaterialSpec::Checkerboard { a, b, squares } => {
            ctx.within(&format!("{key}.squares"), Interval::left_open(0.0, 1e6), &[*squares])?;
            Material::Diffuse {
                albedo: Texture::Checkerboard {
                    a: rgb(ctx, &format!("{key}.a"), *a)?,
                    b: rgb(ctx, &format!("{key}.b"), *b)?,
                    squares: *squares,
                },
            }
        }
        MaterialSpec::Target {
            target,
            size_m,
            texels_per_metre,
            dark,
            light,
        } => {
            let (dark, light) = (
                rgb(ctx, &format!("{key}.dark"), *dark)?,
                rgb(ctx, &format!("{key}.light"), *light)?,
            );
            let texels = size_m[0] * texels_per_metre * size_m[1] * texels_per_metre;
            if !(texels <= (64u64 << 20) as f64) {
                return Err(ctx.err(
                    format!("{key}.texels_per_metre"),
                    format!("{texels_per_metre} gives {texels} texels over {size_m:?} m, more than 64 Mi"),
                ));
            }
            let raster = target
                .raster(*size_m, *texels_per_metre)
                .map_err(|e| ctx.err(key, e.to_string()))?;
            Material::Diffuse {
                albedo: Texture::Image(crate::texture::ImageTexture {
                    width: raster.width,
                    height: raster.height,
                    texels: raster.texels.iter().map(|v| dark.lerp(light, *v)).collect(),
                }),
            }
        }
        MaterialSpec::Seafloor {
            sand,
            rock,
            scale,
            seed,
        } => {
            ctx.sizes(&format!("{key}.scale"), &[*scale])?;
            Material::Diffuse {
                albedo: Texture::Seafloor {
                    sand: rgb(ctx, &format!("{key}.sand"), *sand)?,
                    rock: rgb(ctx, &format!("{key}.rock"), *rock)?,
                    scale: *scale,
                    seed: *seed,
                },
            }
        }
        MaterialSpec::ColorChecker => Material::Diffuse {
            albedo: Texture::ColorChecker,
        },
        MaterialSpec::Dielectric { ior } => {
            if !(*ior > 0.0 && *ior < 10.0) {
                return Err(ctx.err(format!("{key}.ior"), format!("{ior} must lie in (0, 10)")));
            }
            Material::Dielectric { ior: *ior }
        }
    })
}
