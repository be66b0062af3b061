//! Correspondences JSON → views → Zhang calibration (pinhole and Brown–Conrady). Must never
//! panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use turbid_calib::correspondences::CorrespondenceFile;
use turbid_calib::{Model, zhang};

fuzz_target!(|data: &[u8]| {
    let Ok(file) = serde_json::from_slice::<CorrespondenceFile>(data) else { return };
    let Ok(views) = file.views() else { return };
    if views.is_empty() || views.len() > 64 {
        return;
    }
    for model in [Model::Pinhole, Model::BrownConrady] {
        let _ = zhang::calibrate(&views, file.image_width, file.image_height, model);
    }
});
