//! Frame `i` of a dataset, computed from the spec and `i` alone.
//!
//! Seeds: frame `i`'s seed is `frame_seed(spec seed, i)` (SplitMix64 of the pair); it is the
//! render seed of the frame, and every randomised parameter draws its uniform number from a hash
//! of (frame seed, the parameter's key), so adding a parameter to a spec does not change the
//! draws of the others, and a frame can be regenerated without rendering the ones before it.

use std::collections::BTreeMap;

use glam::{DVec3, Vec3};
use serde_json::{Value, json};
use turbid_core::camera::Pose;

use super::spec::{DatasetPlan, Design, GRID_AXES, RANGE_AXIS};
use crate::build::{Overrides, apply_overrides};
use crate::description::{
    LightSection, MaterialSpec, ObjectSection, SceneDescription, ShapeSpec, SpectrumSpec, TransformSpec,
};
use crate::phase::PhaseFunction;

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of frame `index` of a spec with seed `spec_seed`.
pub fn frame_seed(spec_seed: u64, index: u64) -> u64 {
    mix(spec_seed ^ mix(index.wrapping_mul(0xD1B5_4A32_D192_ED03)))
}

/// FNV-1a of a key.
fn key_hash(key: &str) -> u64 {
    key.bytes().fold(0xCBF2_9CE4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01B3)
    })
}

/// Uniform numbers of one frame, one per key.
struct Draws(u64);

impl Draws {
    /// A uniform number in [0, 1) for `key`.
    fn u(&self, key: &str) -> f64 {
        (mix(self.0 ^ key_hash(key)) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// One frame: its index, name, seed, sampled parameters and scene description.
#[derive(Clone, Debug)]
pub struct FramePlan {
    /// Index in the dataset, from 0.
    pub index: u64,
    /// Base name of its files.
    pub name: String,
    /// Its seed (the render seed).
    pub seed: u64,
    /// The sampled parameters, by key (recorded in the manifest).
    pub parameters: BTreeMap<String, Value>,
    /// The scene to render.
    pub description: SceneDescription,
}

fn scale_spectrum(s: &SpectrumSpec, k: f32) -> SpectrumSpec {
    match s {
        SpectrumSpec::Constant(v) => SpectrumSpec::Constant(v * k),
        SpectrumSpec::Table { wavelengths, values } => SpectrumSpec::Table {
            wavelengths: wavelengths.clone(),
            values: values.iter().map(|v| v * k).collect(),
        },
    }
}

fn scale_light(l: &mut LightSection, k: f32) {
    match l {
        LightSection::Point { intensity, .. } | LightSection::Spot { intensity, .. } => *intensity *= k,
        LightSection::Directional { irradiance, .. } => *irradiance *= k,
    }
}

/// Combination `index mod N` of the full factorial over axes of these lengths, the first
/// fastest (mixed-radix digits of `index`).
fn full_factorial(index: u64, axes: &[usize]) -> Vec<usize> {
    let mut rest = index;
    axes.iter()
        .map(|&n| {
            let l = (rest % n as u64) as usize;
            rest /= n as u64;
            l
        })
        .collect()
}

impl DatasetPlan {
    /// The level index of each design axis for frame `index`.
    fn levels(&self, index: u64, draws: &Draws) -> Vec<usize> {
        match self.spec.dataset.design {
            Design::Grid => full_factorial(index, &self.axes),
            Design::Latin => {
                // The grid with the range axis collapsed to one level, then the range placed.
                let mut axes = self.axes.clone();
                axes[RANGE_AXIS] = 1;
                let mut levels = full_factorial(index, &axes);
                levels[RANGE_AXIS] = levels.iter().sum::<usize>() % self.axes[RANGE_AXIS];
                levels
            }
            Design::Random => self
                .axes
                .iter()
                .zip(GRID_AXES)
                .map(|(&n, key)| ((draws.u(&format!("level:{key}")) * n as f64) as usize).min(n - 1))
                .collect(),
        }
    }

    /// Frame `index` (any index; frames beyond `count` are well defined but not part of the dataset).
    pub fn frame(&self, index: u64) -> FramePlan {
        let spec = &self.spec;
        let seed = frame_seed(spec.dataset.seed, index);
        let draws = Draws(seed);
        let levels = self.levels(index, &draws);
        let level = |key: &str| GRID_AXES.iter().position(|k| *k == key).map_or(0, |a| levels[a]);
        let mut params = BTreeMap::new();
        let p = &self.parameters;
        let sample = |key: &str, d: &Option<super::Distribution>, params: &mut BTreeMap<String, Value>| {
            d.as_ref().map(|d| {
                let v = d.value(draws.u(key), level(key));
                params.insert(key.to_string(), json!(v));
                v
            })
        };

        let mut desc = self.base.clone();
        apply_overrides(
            &mut desc,
            &Overrides {
                resolution: spec.dataset.resolution,
                spp: spec.dataset.spp,
                seed: Some(seed),
            },
        );
        if let Some(d) = spec.dataset.max_depth {
            desc.render.max_depth = d;
        }
        if let Some(t) = spec.dataset.target_noise {
            desc.render.target_noise = Some(t);
        }
        if let Some(e) = spec.dataset.estimator {
            desc.render.estimator = e;
        }
        if let Some(n) = spec.dataset.photons {
            desc.render.photons = n;
        }
        if let Some(r) = spec.dataset.photon_radius {
            desc.render.photon_radius = r;
        }
        if let Some(k) = spec.dataset.backscatter_kernel {
            desc.render.backscatter_kernel = Some(k);
        }

        // Water.
        if let Some(w) = spec.water.levels.get(level("water.levels")) {
            params.insert("water.level".into(), json!(w.name));
            let water = &mut desc.water;
            if let Some(name) = &w.preset {
                *water = crate::description::WaterSection {
                    preset: Some(name.clone()),
                    surface_z: water.surface_z,
                    ..Default::default()
                };
            }
            if let Some(a) = &w.absorption {
                water.absorption = Some(a.clone());
            }
            if let Some(b) = &w.scattering {
                water.scattering = Some(b.clone());
            }
            water.absorption = water.absorption.as_ref().map(|s| scale_spectrum(s, w.absorption_scale));
            water.scattering = water.scattering.as_ref().map(|s| scale_spectrum(s, w.scattering_scale));
            if let Some(ph) = &w.phase {
                water.phase = Some(ph.clone());
            }
            if let Some(z) = w.surface_z {
                water.surface_z = Some(z);
            }
        }
        if let Some(k) = sample("water.absorption_scale", &p.absorption_scale, &mut params) {
            desc.water.absorption = desc.water.absorption.as_ref().map(|s| scale_spectrum(s, k as f32));
        }
        if let Some(k) = sample("water.scattering_scale", &p.scattering_scale, &mut params) {
            desc.water.scattering = desc.water.scattering.as_ref().map(|s| scale_spectrum(s, k as f32));
        }
        if let Some(g) = sample("water.phase_g", &p.phase_g, &mut params) {
            desc.water.phase = Some(PhaseFunction::HenyeyGreenstein { g: g as f32 });
        }

        // Lights.
        if let Some(s) = spec.lights.setups.get(level("lights.setups")) {
            params.insert("lights.setup".into(), json!(s.name));
            desc.lights = s.lights.clone();
            desc.sun = s.sun.clone();
            desc.sky = s.sky.clone();
        }
        if let Some(k) = sample("lights.intensity_scale", &p.intensity_scale, &mut params) {
            desc.lights.iter_mut().for_each(|l| scale_light(l, k as f32));
        }

        // Camera.
        let c = &spec.camera;
        if let Some(h) = c.housings.get(level("camera.housings")) {
            params.insert("camera.housing".into(), json!(level("camera.housings")));
            desc.camera.housing = h.clone();
        }
        if let Some(fov) = sample("camera.fov_deg", &p.fov_deg, &mut params) {
            desc.camera.fov_deg = Some(fov as f32);
            desc.camera.intrinsics = None;
        }
        let base_pos = DVec3::from_array(desc.camera.position.map(f64::from));
        let base_look = DVec3::from_array(desc.camera.look_at.map(f64::from));
        if p.range_m.is_some() {
            let mut target = c.target.map_or(base_look, DVec3::from_array);
            for (axis, j) in c.target_jitter_m.iter().enumerate() {
                if *j > 0.0 {
                    target[axis] += (2.0 * draws.u(&format!("camera.target_jitter_m[{axis}]")) - 1.0) * j;
                }
            }
            let mut range = sample("camera.range_m", &p.range_m, &mut params).unwrap_or(1.0);
            if p.range_in_attenuation_lengths {
                // c(550 nm) of this frame's water; validated when the plan is loaded.
                let c550 = crate::build::water_attenuation(&desc, &self.scene_path, 550.0)
                    .ok()
                    .filter(|c| c.is_finite() && *c > 0.0)
                    .unwrap_or(1.0);
                params.insert("camera.attenuation_lengths".into(), json!(range));
                range /= c550 as f64;
                params.insert("camera.range_m".into(), json!(range));
            }
            let az = sample("camera.azimuth_deg", &p.azimuth_deg, &mut params)
                .unwrap_or(0.0)
                .to_radians();
            let el = match sample("camera.elevation_deg", &p.elevation_deg, &mut params) {
                Some(e) => e.to_radians(),
                None => {
                    let d = base_pos - base_look;
                    (d.z / d.length().max(1e-12)).clamp(-1.0, 1.0).asin()
                }
            };
            let pos = target + range * DVec3::new(az.sin() * el.cos(), -az.cos() * el.cos(), el.sin());
            desc.camera.position = pos.as_vec3().to_array();
            desc.camera.look_at = target.as_vec3().to_array();
            params.insert("camera.target".into(), json!(target.to_array()));
        }
        if let Some(t) = &c.trajectory {
            let n = self.count();
            let s = if n > 1 { index as f64 / (n - 1) as f64 } else { 0.0 };
            let (a, b) = (DVec3::from_array(t.start), DVec3::from_array(t.end));
            let pos = a + s * (b - a);
            desc.camera.position = pos.as_vec3().to_array();
            desc.camera.look_at = (pos + DVec3::from_array(t.look_direction).normalize())
                .as_vec3()
                .to_array();
            desc.camera.up = DVec3::from_array(t.up).as_vec3().to_array();
            params.insert("camera.trajectory_s".into(), json!(s));
            if let (Some(fps), Some(surface)) = (t.fps, desc.surface.as_mut()) {
                let time = surface.time_s as f64 + index as f64 / fps;
                surface.time_s = time as f32;
                params.insert("surface.time_s".into(), json!(time));
            }
        }
        params.insert("camera.position".into(), json!(desc.camera.position));
        params.insert("camera.look_at".into(), json!(desc.camera.look_at));
        if let Some(k) = spec.dataset.photon_radius_per_range {
            let (pos, look) = (
                Vec3::from_array(desc.camera.position),
                Vec3::from_array(desc.camera.look_at),
            );
            desc.render.photon_radius = (k * pos.distance(look)).clamp(1e-4, 10.0);
            params.insert("render.photon_radius".into(), json!(desc.render.photon_radius));
        }

        // The calibration board.
        if let Some(t) = &spec.target {
            let side = (t.squares as f64 * t.square_m) as f32;
            desc.objects.push(ObjectSection {
                shape: ShapeSpec::Rectangle {
                    center: [0.0; 3],
                    size: [side, side],
                },
                material: Some(DatasetPlan::target_material(t)),
                emission: None,
                transform: TransformSpec {
                    translate: t.center.map(|x| x as f32),
                    rotate_deg: t.rotate_deg.map(|x| x as f32),
                    scale: None,
                },
            });
        }

        // The colour chart.
        if let Some(c) = &spec.color_checker {
            desc.objects.push(ObjectSection {
                shape: ShapeSpec::Rectangle {
                    center: [0.0; 3],
                    size: c.size_m().map(|s| s as f32),
                },
                material: Some(MaterialSpec::ColorChecker),
                emission: None,
                transform: TransformSpec {
                    translate: c.center.map(|x| x as f32),
                    rotate_deg: c.rotate_deg.map(|x| x as f32),
                    scale: None,
                },
            });
        }

        // Marine snow: small spheres in a camera-frame box.
        if let (Some(s), Some(radius)) = (&spec.marine_snow, &p.snow_radius_m) {
            let pose = Pose::look_at(
                DVec3::from_array(desc.camera.position.map(f64::from)),
                DVec3::from_array(desc.camera.look_at.map(f64::from)),
                DVec3::from_array(desc.camera.up.map(f64::from)),
            );
            if let Some(pose) = pose {
                let [w, h] = desc.render.resolution;
                let aspect = h as f64 / w.max(1) as f64;
                for k in 0..s.count {
                    let u = |d: &str| draws.u(&format!("marine_snow[{k}].{d}"));
                    let z = s.near_m + u("depth") * (s.far_m - s.near_m);
                    let half = s.half_width_m * z / s.far_m;
                    let p_cam = DVec3::new((2.0 * u("x") - 1.0) * half, (2.0 * u("y") - 1.0) * half * aspect, z);
                    let r = radius.value(u("radius"), (u("radius") * radius.level_count() as f64) as usize);
                    desc.objects.push(ObjectSection {
                        shape: ShapeSpec::Sphere {
                            center: pose.transform_point(p_cam).as_vec3().to_array(),
                            radius: r as f32,
                        },
                        material: Some(MaterialSpec::Diffuse {
                            albedo: Some(s.albedo),
                            texture: None,
                        }),
                        emission: None,
                        transform: TransformSpec::default(),
                    });
                }
                params.insert("marine_snow.count".into(), json!(s.count));
            }
        }

        FramePlan {
            index,
            name: self.frame_name(index),
            seed,
            parameters: params,
            description: desc,
        }
    }
}
