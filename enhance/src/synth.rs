//! Synthetic test content: a small deterministic random number generator and procedural
//! textures that look like natural images for the priors the algorithms rely on (dark pixels in
//! every patch, a colourful but grey-on-average palette). Used by the tests and the benchmarks;
//! public so the evaluation harness and other crates' tests can make the same inputs.

/// SplitMix64: tiny, fast, deterministic, good enough for test data.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [0, 1), f64.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.f64().max(1e-300);
        let v = self.f64();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// Smooth value noise in [0, 1]: random values on a grid of spacing `cell` pixels, interpolated
/// with a smoothstep; the lattice is periodic with period `period` cells (0: not periodic).
fn value_noise(w: usize, h: usize, cell: f32, rng: &mut Rng) -> Vec<f32> {
    let gw = (w as f32 / cell).ceil() as usize + 2;
    let gh = (h as f32 / cell).ceil() as usize + 2;
    let grid: Vec<f32> = (0..gw * gh).map(|_| rng.f32()).collect();
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        let fy = y as f32 / cell;
        let (iy, ty) = (fy.floor() as usize, fy.fract());
        let sy = ty * ty * (3.0 - 2.0 * ty);
        for x in 0..w {
            let fx = x as f32 / cell;
            let (ix, tx) = (fx.floor() as usize, fx.fract());
            let sx = tx * tx * (3.0 - 2.0 * tx);
            let g = |i: usize, j: usize| grid[j * gw + i];
            let top = g(ix, iy) * (1.0 - sx) + g(ix + 1, iy) * sx;
            let bot = g(ix, iy + 1) * (1.0 - sx) + g(ix + 1, iy + 1) * sx;
            out[y * w + x] = top * (1.0 - sy) + bot * sy;
        }
    }
    out
}

/// Fractal noise: octaves of value noise from `cell` pixels down to 2, amplitudes halving, in [0, 1].
pub fn fractal_noise(w: usize, h: usize, cell: f32, rng: &mut Rng) -> Vec<f32> {
    let mut out = vec![0.0f32; w * h];
    let (mut c, mut amp, mut total) = (cell, 1.0f32, 0.0f32);
    while c >= 2.0 {
        let n = value_noise(w, h, c, rng);
        for (o, v) in out.iter_mut().zip(n) {
            *o += amp * v;
        }
        total += amp;
        c /= 2.0;
        amp *= 0.6;
    }
    for o in &mut out {
        *o /= total;
    }
    out
}

/// A haze-free, natural-looking linear-RGB texture: colourful fractal albedo patches (each
/// channel's mean about `mean`), with dark shadow specks (about 3% of pixels, at 2% of the
/// albedo) so that nearly every 15×15 patch holds a dark pixel, as the dark channel prior assumes.
pub fn natural_texture(w: usize, h: usize, mean: f32, seed: u64) -> [Vec<f32>; 3] {
    natural_texture_scaled(w, h, mean, 48.0, seed)
}

/// [`natural_texture`] with the largest noise cell `cell` pixels wide (smaller: the local mean
/// colour is closer to the global one, as local grey-world methods assume).
pub fn natural_texture_scaled(w: usize, h: usize, mean: f32, cell: f32, seed: u64) -> [Vec<f32>; 3] {
    let mut rng = Rng::new(seed);
    let planes: Vec<Vec<f32>> = (0..3)
        .map(|_| {
            let n = fractal_noise(w, h, cell, &mut rng);
            // Stretch the noise (which clusters around 0.5) to use the range.
            n.iter().map(|&v| ((v - 0.5) * 2.5 + 0.5).clamp(0.02, 1.0)).collect()
        })
        .collect();
    let mut out = [planes[0].clone(), planes[1].clone(), planes[2].clone()];
    for i in 0..w * h {
        if rng.f32() < 0.03 {
            for p in out.iter_mut() {
                p[i] *= 0.02;
            }
        }
    }
    for p in out.iter_mut() {
        let m = p.iter().map(|&v| v as f64).sum::<f64>() / p.len() as f64;
        let k = mean / m as f32;
        for v in p.iter_mut() {
            *v = (*v * k).min(1.0);
        }
    }
    out
}

/// A smooth field in [lo, hi] (for transmission maps and the like): one octave of value noise
/// with cells `cell` pixels wide.
pub fn smooth_field(w: usize, h: usize, cell: f32, lo: f32, hi: f32, seed: u64) -> Vec<f32> {
    let mut rng = Rng::new(seed);
    value_noise(w, h, cell, &mut rng)
        .into_iter()
        .map(|v| lo + (hi - lo) * v)
        .collect()
}

/// The haze formation model I = J·t + A·(1 − t) (He et al. 2009, Eq. 1) of the planes `j`, the
/// transmission `t` and the veiling light `a`: a hazy image whose J, t and A are known.
pub fn hazy(j: &[Vec<f32>; 3], t: &[f32], a: [f32; 3]) -> [Vec<f32>; 3] {
    [0, 1, 2].map(|c| {
        j[c].iter()
            .zip(t)
            .map(|(&jc, &ti)| jc * ti + a[c] * (1.0 - ti))
            .collect()
    })
}

/// PSNR in dB between two sets of planes, for a peak of `peak`.
pub fn psnr(a: &[&[f32]], b: &[&[f32]], peak: f32) -> f64 {
    let mut se = 0.0f64;
    let mut n = 0usize;
    for (pa, pb) in a.iter().zip(b) {
        for (x, y) in pa.iter().zip(pb.iter()) {
            let d = (*x - *y) as f64;
            se += d * d;
            n += 1;
        }
    }
    let mse = se / n.max(1) as f64;
    10.0 * ((peak as f64).powi(2) / mse.max(1e-30)).log10()
}
