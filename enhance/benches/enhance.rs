//! Benchmarks at 1920×1080: `cargo bench -p turbid-enhance -- --warm-up-time 1 --measurement-time 3`.
//! Targets on 2 cores: DCP + guided filter ≤ 15 ms, Bianco ≤ 5 ms, grey world ≤ 1 ms, CLAHE ≤ 10 ms.
//! `dcp_guided_*` run the defaults (fast guided filter, s = 4); `copy_rgb_planes` is the
//! memory floor of an out-of-place per-pixel algorithm (three planes in, three out);
//! `grey_world_u8` is grey world on 8-bit planes (what OpenCV's `uint8` figure measures).
//!
//! The measured medians and instruction counts are in docs/measurements.md ("Enhancement
//! kernels").
//!
//! Memory: each algorithm returns freshly allocated planes (8 MB each at this size). glibc
//! returns freed memory above its trim threshold to the kernel, so every iteration would
//! page-fault all its output pages in again (about 4 µs a 4 KiB page on the reference VM: 24 ms
//! for three output planes), which measures the kernel, not the algorithm, and not what a
//! long-running pipeline pays. So the benchmark re-runs itself once with `GLIBC_TUNABLES` set
//! to keep freed memory (trim and mmap thresholds at 4 GiB). Set `TURBID_BENCH_FRESH_PAGES=1`
//! to measure with fresh pages instead.

use std::hint::black_box;

use criterion::{Criterion, criterion_group};
use turbid_enhance::bianco_lab::{BiancoParams, bianco};
use turbid_enhance::box_filter::box_mean;
use turbid_enhance::clahe::{ClaheParams, clahe_lab};
use turbid_enhance::dark_channel::{DehazeParams, Guide, Prior, dehaze, dehaze_into};
use turbid_enhance::guided_filter::{fast_guided_filter_color, guided_filter_gray};
use turbid_enhance::min_filter::min_filter;
use turbid_enhance::synth::{natural_texture, smooth_field};
use turbid_enhance::white_balance::{apply_gains, gains, grey_world_illuminant, grey_world_in_place, grey_world_u8};

const W: usize = 1920;
const H: usize = 1080;

fn hazy() -> [Vec<f32>; 3] {
    let j = natural_texture(W, H, 0.35, 1);
    let t = smooth_field(W, H, 400.0, 0.3, 0.9, 2);
    let a = [0.8f32, 0.85, 0.9];
    turbid_enhance::synth::hazy(&j, &t, a)
}

fn benches(c: &mut Criterion) {
    let img = hazy();
    let rgb = [img[0].as_slice(), img[1].as_slice(), img[2].as_slice()];
    let mut g = c.benchmark_group("1920x1080");
    g.sample_size(20);
    g.bench_function("dcp_guided_color", |b| {
        let p = DehazeParams::default();
        b.iter(|| black_box(dehaze(rgb, W, H, Prior::Dark, &p, None)))
    });
    // The same into the planes of the previous call (what a video pipeline does): no allocation,
    // no clearing of the six output planes.
    g.bench_function("dcp_guided_color_into", |b| {
        let p = DehazeParams::default();
        let mut out = dehaze(rgb, W, H, Prior::Dark, &p, None);
        b.iter(|| {
            dehaze_into(rgb, W, H, Prior::Dark, &p, None, &mut out);
            black_box(&out);
        })
    });
    g.bench_function("dcp_guided_gray", |b| {
        let p = DehazeParams {
            guide: Guide::Gray,
            ..Default::default()
        };
        b.iter(|| black_box(dehaze(rgb, W, H, Prior::Dark, &p, None)))
    });
    g.bench_function("bianco", |b| {
        let p = BiancoParams::default();
        b.iter(|| black_box(bianco(rgb, &p)))
    });
    g.bench_function("grey_world", |b| {
        b.iter(|| black_box(apply_gains(rgb, gains(grey_world_illuminant(rgb)))))
    });
    g.bench_function("grey_world_in_place", |b| {
        let mut planes = img.clone();
        b.iter(|| {
            let [r, gg, bb] = &mut planes;
            black_box(grey_world_in_place([r, gg, bb]))
        })
    });
    // The 8-bit form (u8 planes in and out), what OpenCV's uint8 figure measures.
    let img8: Vec<Vec<u8>> = img
        .iter()
        .map(|p| p.iter().map(|&v| (v * 255.0).round().clamp(0.0, 255.0) as u8).collect())
        .collect();
    g.bench_function("grey_world_u8", |b| {
        b.iter(|| black_box(grey_world_u8([&img8[0], &img8[1], &img8[2]])))
    });
    // The memory floor of every out-of-place per-pixel algorithm here: three f32 planes read,
    // three written (24.9 MB each way at 1920×1080).
    g.bench_function("copy_rgb_planes", |b| b.iter(|| black_box(rgb.map(|p| p.to_vec()))));
    g.bench_function("clahe_lab", |b| {
        let p = ClaheParams::default();
        b.iter(|| black_box(clahe_lab(rgb, W, H, &p)))
    });
    g.bench_function("min_filter_r7", |b| b.iter(|| black_box(min_filter(&img[0], W, H, 7))));
    g.bench_function("box_mean_r20", |b| b.iter(|| black_box(box_mean(&img[0], W, H, 20))));
    g.bench_function("guided_filter_gray_r20", |b| {
        b.iter(|| black_box(guided_filter_gray(&img[1], &img[0], W, H, 20, 1e-3)))
    });
    g.bench_function("fast_guided_filter_color_r20_s4", |b| {
        b.iter(|| black_box(fast_guided_filter_color(rgb, &img[0], W, H, 20, 1e-3, 4)))
    });
    g.finish();
}

criterion_group!(enhance, benches);

fn main() {
    const TUNABLES: &str = "glibc.malloc.trim_threshold=4294967296:glibc.malloc.mmap_threshold=4294967296";
    if std::env::var_os("GLIBC_TUNABLES").is_none() && std::env::var_os("TURBID_BENCH_FRESH_PAGES").is_none() {
        let exe = std::env::current_exe().expect("the benchmark's own path");
        let status = std::process::Command::new(exe)
            .args(std::env::args_os().skip(1))
            .env("GLIBC_TUNABLES", TUNABLES)
            .status()
            .expect("re-run the benchmark");
        std::process::exit(status.code().unwrap_or(1));
    }
    enhance();
    Criterion::default().configure_from_args().final_summary();
}
