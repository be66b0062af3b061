//! Image bytes (PNG, JPEG, HDR) → every enhancement algorithm with its default parameters. Inputs
//! the CLI accepts are finite; an algorithm must never panic on them, and its image must be
//! finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use turbid_core::Image;
use turbid_enhance::{Algorithm, Input, Params};

fuzz_target!(|data: &[u8]| {
    let Ok(decoded) = image::load_from_memory(data) else { return };
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    if w == 0 || h == 0 || w * h > 1 << 16 {
        return;
    }
    let rgb: Vec<f32> = decoded.to_rgb32f().into_raw();
    if rgb.iter().any(|v| !v.is_finite()) {
        return;
    }
    let Ok(img) = Image::from_interleaved_rgb(w, h, &rgb) else { return };
    let frames = [img.clone(), img];
    let range = vec![2.0f32; w * h];
    for algo in Algorithm::ALL {
        let input = Input {
            frames: if algo.is_sequence() { &frames } else { &frames[..1] },
            range: Some(&range),
            homographies: None,
        };
        if let Ok(out) = algo.run(&input, &Params::new()) {
            for c in 0..out.image().channel_count() {
                assert!(
                    out.image().plane_at(c).iter().all(|v| v.is_finite()),
                    "{} gave a non-finite pixel",
                    algo.name()
                );
            }
        }
    }
});
