//! Equal-time comparison of the medium next-event-estimation strategies on one scene:
//! `cargo run --release -p turbid-render --example medium_nee -- SCENE.toml [SPP] [REPEATS] [REF_SPP] [STRATEGY]`.
//!
//! Renders the scene with each strategy (both NEE points with the power heuristic, one-sample MIS
//! at several equiangular probabilities, with and without clipping the equiangular interval to a
//! spot's cone, and without equiangular sampling) at SPP samples per pixel on one thread, `REPEATS`
//! times with different seeds, and prints per strategy: the process CPU seconds per render, paths
//! and rays per CPU second, the RMSE of the beauty image (R, G, B) against a reference of REF_SPP
//! (default 64 × SPP) by the first strategy, and the RMSE at equal time, RMSE · √(t / t₀) with t₀
//! the first strategy's time (every strategy is unbiased, so the variance falls as 1/time). The
//! reference's own noise is subtracted (its variance is estimated as the first strategy's squared
//! RMSE × SPP / REF_SPP). Process CPU time (from /proc/self/stat, Linux) is used rather than wall
//! time, since the machine may be shared. With STRATEGY (an index into the list), renders that
//! strategy once at SPP and exits (for instruction counts under callgrind).

use std::path::Path;

use turbid_render::build::{build_scene, load_description};
use turbid_render::integrator::{Integrator, IntegratorSettings, MediumNee};
use turbid_render::render::{RenderOptions, RenderedFrame, render_with};
use turbid_render::scene::Scene;

/// User + system CPU seconds of this process.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = after.split_whitespace().collect();
    // Fields 14 and 15 of the full line (utime, stime) are 12 and 13 after the command name.
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn squared_error(a: &RenderedFrame, b: &RenderedFrame) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for c in ["R", "G", "B"] {
        let (pa, pb) = (a.image.plane(c).unwrap_or(&[]), b.image.plane(c).unwrap_or(&[]));
        for (x, y) in pa.iter().zip(pb) {
            sum += (*x as f64 - *y as f64).powi(2);
            n += 1;
        }
    }
    sum / n.max(1) as f64
}

struct Variant {
    name: &'static str,
    equiangular: bool,
    clipping: bool,
    nee: MediumNee,
}

fn integrator<'s>(scene: &'s Scene, settings: IntegratorSettings, v: &Variant) -> Integrator<'s> {
    let i = Integrator::new(
        scene,
        IntegratorSettings {
            equiangular: v.equiangular,
            ..settings
        },
    )
    .with_medium_nee(v.nee);
    if v.clipping { i } else { i.without_cone_clipping() }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: medium_nee SCENE.toml [SPP] [REPEATS] [REF_SPP] [STRATEGY]")?;
    let spp: u32 = args.get(2).map_or(Ok(16), |s| s.parse())?;
    let repeats: u32 = args.get(3).map_or(Ok(3), |s| s.parse())?;
    let ref_spp: u32 = args.get(4).map_or(Ok(64 * spp), |s| s.parse())?;
    let desc = load_description(Path::new(path))?;
    let scene = build_scene(&desc, Path::new(path))?;
    let settings = RenderOptions::from_section(&desc.render, Some(1), false).integrator;
    let one = |c: f32| MediumNee::OneSample {
        equiangular_probability: c,
    };
    let variants = [
        Variant {
            name: "both, whole segment",
            equiangular: true,
            clipping: false,
            nee: MediumNee::Both,
        },
        Variant {
            name: "both, clipped to the cone",
            equiangular: true,
            clipping: true,
            nee: MediumNee::Both,
        },
        Variant {
            name: "one-sample 0.5, clipped",
            equiangular: true,
            clipping: true,
            nee: one(0.5),
        },
        Variant {
            name: "one-sample 0.75, clipped",
            equiangular: true,
            clipping: true,
            nee: one(0.75),
        },
        Variant {
            name: "equiangular only, clipped",
            equiangular: true,
            clipping: true,
            nee: one(1.0),
        },
        Variant {
            name: "one-sample 0.5, whole segment",
            equiangular: true,
            clipping: false,
            nee: one(0.5),
        },
        Variant {
            name: "no equiangular",
            equiangular: false,
            clipping: true,
            nee: MediumNee::Both,
        },
    ];
    let options = |spp: u32, seed: u64| RenderOptions {
        spp,
        seed,
        threads: Some(1),
        integrator: settings,
        progress: false,
        target_noise: None,
        backscatter_kernel: None,
    };
    if let Some(k) = args.get(5) {
        // One render of one strategy (for instruction counts under callgrind).
        let v = &variants[k.parse::<usize>()?];
        let f = render_with(&scene, &options(spp, 100), &integrator(&scene, settings, v))?;
        println!(
            "{}: {} paths, {:.2} rays/path",
            v.name,
            f.stats.paths,
            f.stats.rays as f64 / f.stats.paths as f64
        );
        return Ok(());
    }
    let reference = {
        let o = RenderOptions {
            threads: None,
            ..options(ref_spp, 7)
        };
        render_with(&scene, &o, &integrator(&scene, settings, &variants[0]))?
    };
    println!(
        "{path}: {}x{}, {spp} spp, {repeats} repeats, reference {ref_spp} spp ({:.1} s)",
        scene.camera.width, scene.camera.height, reference.stats.seconds
    );
    println!("| strategy | CPU s / render | Mpaths/CPU s | rays/path | RMSE at {spp} spp | RMSE at equal time |");
    println!("|---|---|---|---|---|---|");
    let mut t0 = None;
    let mut ref_var = None;
    for v in &variants {
        let it = integrator(&scene, settings, v);
        let (mut secs, mut errs, mut rays, mut paths) = (Vec::new(), Vec::new(), 0u64, 0u64);
        for k in 0..repeats.max(1) {
            let start = cpu_seconds();
            let f = render_with(&scene, &options(spp, 100 + k as u64), &it)?;
            secs.push(cpu_seconds() - start);
            errs.push(squared_error(&f, &reference));
            rays += f.stats.rays;
            paths += f.stats.paths;
        }
        secs.sort_by(f64::total_cmp);
        let t = secs[secs.len() / 2];
        let mse = errs.iter().sum::<f64>() / errs.len() as f64;
        // The reference's variance, from the first strategy (the reference's own).
        let rv = *ref_var.get_or_insert(mse * spp as f64 / (ref_spp as f64 + spp as f64));
        let rmse = (mse - rv).max(0.0).sqrt();
        let t0 = *t0.get_or_insert(t);
        println!(
            "| {} | {t:.2} | {:.3} | {:.2} | {rmse:.5} | {:.5} |",
            v.name,
            (paths as f64 / repeats.max(1) as f64) / t / 1e6,
            rays as f64 / paths as f64,
            rmse * (t / t0).sqrt()
        );
    }
    Ok(())
}
