//! Dataset spec TOML → plan (which builds its probe frames) → the first frames' scenes. Must never
//! panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use turbid_render::build::build_scene;
use turbid_render::dataset::DatasetPlan;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // `dataset.scene` resolves against the shipped dataset specs' folder.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/datasets/fuzz.toml");
    let Ok(plan) = DatasetPlan::from_text(text, &path) else { return };
    for i in 0..plan.count().min(4) {
        let _ = build_scene(&plan.frame(i).description, &plan.scene_path);
    }
});
