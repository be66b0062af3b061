//! The scene as the integrator sees it: geometry with its BVH, materials, lights, the water and
//! the camera. Built from a [`crate::description::SceneDescription`].

use glam::Vec3;
use turbid_core::camera::{Camera, Pose, Trajectory};
use turbid_core::sensor::Sensor;

use crate::accel::Geometry;
use crate::light::{AreaLights, Emission, Light};
use crate::material::Material;
use crate::medium::HomogeneousMedium;

/// A renderable scene.
pub struct Scene {
    /// Triangles and BVH.
    pub geometry: Geometry,
    /// Materials, indexed by [`crate::mesh::TriangleMesh::material`].
    pub materials: Vec<Material>,
    /// Emissions, indexed by [`crate::mesh::TriangleMesh::emission`].
    pub emissions: Vec<Emission>,
    /// Point, spot and directional lights.
    pub lights: Vec<Light>,
    /// The emissive triangles.
    pub area_lights: AreaLights,
    /// The water.
    pub medium: HomogeneousMedium,
    /// The camera.
    pub camera: Camera,
    /// The camera's pose `T_world_cam` at the frame start.
    pub pose: Pose,
    /// The camera's motion (static by default); the renderer samples a time per path within
    /// the exposure of the path's row.
    pub trajectory: Trajectory,
    /// The sensor, if the stored image is to be simulated.
    pub sensor: Option<Sensor>,
    /// Sun, sky and sea surface above the water (two more entries of the
    /// [`crate::light::sampling::LightSet`]: the sun, then the sky).
    pub sun_sky: Option<crate::sun::SunSky>,
}

impl Scene {
    /// Assembles a scene and indexes its emissive triangles.
    pub fn new(
        geometry: Geometry,
        materials: Vec<Material>,
        emissions: Vec<Emission>,
        lights: Vec<Light>,
        medium: HomogeneousMedium,
        camera: Camera,
        pose: Pose,
    ) -> Self {
        let mut area_lights = AreaLights::default();
        let mut acc = 0.0;
        for (mi, m) in geometry.meshes.iter().enumerate() {
            if m.emission.is_none() {
                continue;
            }
            for (ti, idx) in m.indices.iter().enumerate() {
                let [a, b, c] = idx.map(|i| m.positions[i as usize]);
                let area = 0.5 * (b - a).cross(c - a).length();
                if area > 0.0 {
                    acc += area;
                    area_lights.triangles.push((mi as u32, ti as u32));
                    area_lights.cdf.push(acc);
                }
            }
        }
        area_lights.total_area = acc;
        Self {
            geometry,
            materials,
            emissions,
            lights,
            area_lights,
            medium,
            camera,
            pose,
            trajectory: Trajectory::Static { pose },
            sensor: None,
            sun_sky: None,
        }
    }

    /// The vertices of triangle `tri` of mesh `mesh`.
    pub fn triangle(&self, mesh: u32, tri: u32) -> [Vec3; 3] {
        let m = &self.geometry.meshes[mesh as usize];
        m.indices[tri as usize].map(|i| m.positions[i as usize])
    }
}
