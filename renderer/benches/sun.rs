//! Cost of the per-frame sea-surface work: synthesising the Phillips sea (every wave up to the
//! capillary cutoff) on its 1024² grid by FFT and tracing the sun's caustic field at the scene
//! defaults (256 cells, 24 levels, 16 photons per cell).
//! `cargo bench -p turbid-render --bench sun`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use turbid_render::sun::caustics::{CausticField, CausticSettings};
use turbid_render::sun::solar::Sun;
use turbid_render::sun::surface::WaterIndex;
use turbid_render::sun::waves::{SeaParams, WaveField, WaveSpectrum, capillary_max_index};

fn surface(c: &mut Criterion) {
    let field = WaveField::new(&SeaParams {
        wind_m_s: 5.0,
        wind_direction: 0.5,
        tile_m: 2.0,
        max_index: capillary_max_index(2.0),
        spectrum: WaveSpectrum::Phillips,
        seed: 7,
    });
    let sun = Sun::new(65f32.to_radians(), 0.35, 0.53f32.to_radians(), 900.0);
    let n = WaterIndex::SEA_WATER.relative(550.0);
    let mut g = c.benchmark_group("sun");
    g.sample_size(10);
    g.bench_function("wave_grid_fft", |b| {
        b.iter(|| black_box(field.grid(black_box(0.3), field.grid_nodes())))
    });
    let grid = field.grid(0.3, field.grid_nodes());
    let settings = CausticSettings {
        cells: 256,
        levels: 24,
        photons_per_cell: 16,
        seed: 1,
    };
    g.bench_function("caustic_field_default", |b| {
        b.iter(|| black_box(CausticField::trace(&grid, 2.0, -0.2, &sun, n, &settings)))
    });
    g.finish();
}

criterion_group!(benches, surface);
criterion_main!(benches);
