//! The tiny seafloor scene and dataset spec that the dataset, merge, plan and Slurm tests render,
//! and an independent SHA-256 to check the checksums they record.
#![allow(dead_code)]

/// A seafloor under a camera-mounted spot light in grey water, `resolution` pixels, `spp`
/// samples, `max_depth` vertices, the seafloor mesh `grid` cells per side.
pub fn tiny_scene(resolution: [u32; 2], spp: u32, max_depth: u32, grid: u32) -> String {
    format!(
        r#"
[render]
resolution = [{w}, {h}]
spp = {spp}
seed = 1
max_depth = {max_depth}

[camera]
position = [0.0, -2.0, 1.0]
look_at = [0.0, 0.0, 0.0]
fov_deg = 60.0

[water]
absorption = 0.2
scattering = 0.4

[[lights]]
type = "spot"
frame = "camera"
position = [0.2, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
intensity = 20.0
inner_angle_deg = 20.0
outer_angle_deg = 40.0

[[objects]]
shape = {{ type = "seafloor", size = [6.0, 6.0], resolution = {grid}, amplitude = 0.2, seed = 3 }}
material = {{ type = "seafloor", seed = 3 }}
"#,
        w = resolution[0],
        h = resolution[1],
    )
}

/// A spec of `count` frames orbiting the scene `base.toml` at 1.5–3 m (and 25–45° elevation when
/// `elevation`), spec seed `seed`.
pub fn tiny_spec(count: u32, seed: u64, elevation: bool) -> String {
    let elevation = if elevation {
        "elevation_deg = { uniform = [25.0, 45.0] }\n"
    } else {
        ""
    };
    format!(
        r#"
[dataset]
scene = "base.toml"
count = {count}
seed = {seed}

[camera]
range_m = {{ uniform = [1.5, 3.0] }}
azimuth_deg = {{ uniform = [-30.0, 30.0] }}
{elevation}"#
    )
}

/// SHA-256 of a file by the `sha256sum` tool, independent of the digest Turbid writes.
pub fn sha256(path: &std::path::Path) -> String {
    let out = std::process::Command::new("sha256sum")
        .arg(path)
        .output()
        .expect("sha256sum runs");
    String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .next()
        .unwrap_or("")
        .to_string()
}
