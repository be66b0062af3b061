//! Scene TOML → parse → build → (if it builds) render at 8 × 6, 1 spp. Must never panic, and a
//! rendered frame must hold no NaN and no infinity outside `Z`.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use turbid_render::build::{Overrides, apply_overrides, build_scene, parse_description};
use turbid_render::render::{RenderOptions, render};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // Assets (meshes, textures) resolve against the shipped scenes' folder.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/fuzz.toml");
    let Ok(mut desc) = parse_description(text, &path) else { return };
    apply_overrides(
        &mut desc,
        &Overrides {
            resolution: Some([8, 6]),
            spp: Some(1),
            seed: None,
        },
    );
    let Ok(scene) = build_scene(&desc, &path) else { return };
    let options = RenderOptions::from_section(&desc.render, Some(1), false);
    if let Ok(frame) = render(&scene, &options) {
        for (c, name) in frame.image.channel_names().iter().enumerate() {
            for v in frame.image.plane_at(c) {
                assert!(
                    !v.is_nan() && (v.is_finite() || (name == "Z" && *v == f32::INFINITY)),
                    "layer {name} holds {v}"
                );
            }
        }
    }
});
