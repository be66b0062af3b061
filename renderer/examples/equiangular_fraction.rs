//! Phase-weighted equiangular sampling at several mixture fractions on one scene:
//! `cargo run --release -p turbid-render --example equiangular_fraction -- SCENE.toml SPP SEEDS F1,F2,...`.
//!
//! For each uniform fraction F (1 = plain Kulla–Fajardo equiangular sampling, 0 = the phase
//! function only; see `turbid_render::phase_equiangular`) renders the scene SEEDS times at SPP
//! with different seeds and prints the wall time, the brightest pixel of G over all renders, and
//! the mean of G in each image quadrant with its standard error over the seeds. Every fraction
//! has the same expectation; the standard errors and the brightest pixel show the variance.
use std::path::Path;
use turbid_render::build::{build_scene, load_description};
use turbid_render::integrator::Integrator;
use turbid_render::render::{RenderOptions, render_with};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: equiangular_fraction SCENE.toml SPP SEEDS F1,F2,...";
    let (Some(path), Some(spp), Some(seeds), Some(list)) = (args.get(1), args.get(2), args.get(3), args.get(4)) else {
        return Err(usage.into());
    };
    let (spp, seeds): (u32, u64) = (spp.parse()?, seeds.parse()?);
    if seeds < 2 {
        return Err("SEEDS must be at least 2 (for the standard errors)".into());
    }
    let fractions = list.split(',').map(str::parse::<f32>).collect::<Result<Vec<_>, _>>()?;
    let desc = load_description(Path::new(path))?;
    let scene = build_scene(&desc, Path::new(path))?;
    let mut opts = RenderOptions::from_section(&desc.render, None, false);
    opts.spp = spp;
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    for &fraction in &fractions {
        let mut per_seed: Vec<[f64; 4]> = Vec::new();
        let mut maxv = 0f32;
        let t = std::time::Instant::now();
        for seed in 0..seeds {
            opts.seed = 1000 + seed;
            let i = Integrator::new(&scene, opts.integrator);
            let i = i.with_equiangular_uniform_fraction(fraction);
            let f = render_with(&scene, &opts, &i)?;
            let p = f.image.plane("G").ok_or("no G layer")?;
            let mut q = [0f64; 4];
            for y in 0..h {
                for x in 0..w {
                    let k = (y * 2 / h) * 2 + x * 2 / w;
                    q[k] += p[y * w + x] as f64 / (w * h / 4) as f64;
                    maxv = maxv.max(p[y * w + x]);
                }
            }
            per_seed.push(q);
        }
        let n = seeds as f64;
        let mut line = format!(
            "fraction {fraction} ({:.1}s, max {maxv:.1}):",
            t.elapsed().as_secs_f64()
        );
        for k in 0..4 {
            let m = per_seed.iter().map(|q| q[k]).sum::<f64>() / n;
            let v = per_seed.iter().map(|q| (q[k] - m).powi(2)).sum::<f64>() / (n - 1.0);
            line += &format!(" q{k} {m:.4} ± {:.4}", (v / n).sqrt());
        }
        println!("{line}");
    }
    Ok(())
}
