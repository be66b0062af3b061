//! Per-call wall time, process CPU time and page faults of the benchmarked operations at
//! 1920×1080: `cargo run --release -p turbid-enhance --example timing [FILTER | =NAME]`.
//! CPU time / threads approximates the uncontended wall time on a busy machine.

use std::time::Instant;

use turbid_enhance::bianco_lab::{BiancoParams, bianco};
use turbid_enhance::box_filter::box_mean;
use turbid_enhance::clahe::{ClaheParams, clahe_lab};
use turbid_enhance::dark_channel::{DehazeParams, Guide, Prior, dehaze};
use turbid_enhance::min_filter::min_filter;
use turbid_enhance::synth::{natural_texture, smooth_field};
use turbid_enhance::white_balance::{apply_gains, gains, grey_world_illuminant};

const W: usize = 1920;
const H: usize = 1080;

/// (user + system CPU seconds, minor faults) of this process so far.
fn usage() -> (f64, u64) {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap();
    let rest = &s[s.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    // Fields after the command: state(3) ... minflt is field 10, utime 14, stime 15 (1-based).
    let minflt: u64 = f[10 - 3].parse().unwrap();
    let ut: f64 = f[14 - 3].parse().unwrap();
    let st: f64 = f[15 - 3].parse().unwrap();
    ((ut + st) / 100.0, minflt)
}

fn time<T>(name: &str, filter: &str, k: usize, mut f: impl FnMut() -> T) {
    // `=NAME` runs exactly NAME; otherwise every operation whose name contains FILTER.
    let wanted = match filter.strip_prefix('=') {
        Some(exact) => name == exact,
        None => name.contains(filter),
    };
    if !wanted {
        return;
    }
    if k == 0 {
        return;
    }
    std::hint::black_box(f());
    let mut walls = Vec::new();
    let (c0, p0) = usage();
    for _ in 0..k {
        let t = Instant::now();
        std::hint::black_box(f());
        walls.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let (c1, p1) = usage();
    walls.sort_by(f64::total_cmp);
    println!(
        "{name:<24} wall median {:7.2} ms   min {:7.2} ms   cpu {:7.2} ms/call   faults {:6}/call",
        walls[walls.len() / 2],
        walls[0],
        (c1 - c0) * 1e3 / k as f64,
        (p1 - p0) / k as u64
    );
}

fn main() {
    let filter = std::env::args().nth(1).unwrap_or_default();
    let j = natural_texture(W, H, 0.35, 1);
    let t = smooth_field(W, H, 400.0, 0.3, 0.9, 2);
    let a = [0.8f32, 0.85, 0.9];
    let img = turbid_enhance::synth::hazy(&j, &t, a);
    let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
    println!("threads {}", rayon::current_num_threads());
    // TIMING_K=0 runs only the set-up (for instruction counts: callgrind with K=1 minus K=0
    // is two calls).
    let k: usize = std::env::var("TIMING_K")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    time("dcp_guided_color", &filter, k, || {
        dehaze(rgb, W, H, Prior::Dark, &DehazeParams::default(), None)
    });
    let mut planes_out = dehaze(rgb, W, H, Prior::Dark, &DehazeParams::default(), None);
    time("dcp_guided_color_into", &filter, k, || {
        turbid_enhance::dark_channel::dehaze_into(
            rgb,
            W,
            H,
            Prior::Dark,
            &DehazeParams::default(),
            None,
            &mut planes_out,
        )
    });
    let gray = DehazeParams {
        guide: Guide::Gray,
        ..Default::default()
    };
    time("dcp_guided_gray", &filter, k, || {
        dehaze(rgb, W, H, Prior::Dark, &gray, None)
    });
    time("bianco", &filter, k, || bianco(rgb, &BiancoParams::default()));
    time("grey_world", &filter, k, || {
        apply_gains(rgb, gains(grey_world_illuminant(rgb)))
    });
    let mut planes = img.clone();
    time("grey_world_in_place", &filter, k, || {
        let [r, g, b] = &mut planes;
        turbid_enhance::white_balance::grey_world_in_place([r, g, b])
    });
    let img8: Vec<Vec<u8>> = img
        .iter()
        .map(|p| p.iter().map(|&v| (v * 255.0).round().clamp(0.0, 255.0) as u8).collect())
        .collect();
    time("grey_world_u8", &filter, k, || {
        turbid_enhance::white_balance::grey_world_u8([&img8[0], &img8[1], &img8[2]])
    });
    time("grey_world_estimate", &filter, k, || grey_world_illuminant(rgb));
    time("clahe_lab", &filter, k, || {
        clahe_lab(rgb, W, H, &ClaheParams::default())
    });
    time("min_filter_r7", &filter, k, || min_filter(&img[0], W, H, 7));
    time("box_mean_r20", &filter, k, || box_mean(&img[0], W, H, 20));
    let dark = turbid_enhance::dark_channel::dark_channel(rgb, W, H, 15, Prior::Dark);
    time("step_dark_channel", &filter, k, || {
        turbid_enhance::dark_channel::dark_channel(rgb, W, H, 15, Prior::Dark)
    });
    time("step_veiling_light", &filter, k, || {
        turbid_enhance::dark_channel::veiling_light(rgb, &dark, 0.001)
    });
    time("step_gf_gray_r20", &filter, k, || {
        turbid_enhance::guided_filter::guided_filter_gray(&img[1], &dark, W, H, 20, 1e-3)
    });
    time("step_gf_color_r20", &filter, k, || {
        turbid_enhance::guided_filter::guided_filter_color(rgb, &dark, W, H, 20, 1e-3)
    });
    time("alloc_plane", &filter, k, || vec![1.0f32; W * H]);
}
