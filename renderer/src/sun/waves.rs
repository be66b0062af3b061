//! A wind-driven sea surface: a periodic height field h(x, y, t), a sum of linear (Airy) wave
//! components — Gerstner waves with zero steepness — on the wave-vector lattice of the tile, with
//! amplitudes from a Phillips or a JONSWAP spectrum, synthesised on a grid by FFT (Tessendorf
//! 2001, "Simulating Ocean Water", SIGGRAPH course notes):
//!
//! ```text
//! h(x, t) = Σ_k a_k cos(k·x − ω_k t + φ_k),   ω_k² = g k (1 + (k/k_m)²),  k_m = 363 1/m
//! ```
//!
//! Wave vectors lie on the lattice k = 2π(m, n)/T of the tile side T, so the surface is periodic with
//! period T in x and y and tiles the scene seamlessly. Every lattice vector with 0 < |k| ≤ k_max =
//! 2π M/T travelling downwind (k̂·ŵ > 0) is kept, M the `max_index`; by default (see
//! [`capillary_max_index`]) k_max is the capillary–gravity transition k_m (wavelength 1.73 cm):
//! the spectrum is cut where gravity waves end, shorter capillary ripples (damped by viscosity
//! within centimetres) are omitted. Keeping the short waves matters for caustics: the slope
//! variance of a k⁻⁴ sea is spread evenly over the octaves of k, but its curvature (which focuses
//! sunlight, a component of slope s and wavenumber k focusing at the depth ≈ n/((n−1) s k)) is
//! dominated by the shortest waves, so they set the shallow, strongest flicker.
//! a_k = |ξ| √(E a²) with ξ a unit complex Gaussian (|ξ| Rayleigh, E|ξ|² = 1) and φ_k uniform,
//! drawn from the seed for every lattice point (the sea does not depend on M elsewhere).
//!
//! - **Phillips** (Tessendorf 2001): E a² ∝ P(k) = exp(−1/(k L)²)/k⁴ · (k̂·ŵ)² · exp(−k² ℓ²),
//!   L = U²/g, ℓ = L/1000. The overall scale, which the Phillips spectrum leaves free, is set so
//!   that the mean square slope of the field is Cox & Munk's (1954) clean-surface fit
//!   σ² = 0.003 + 5.12·10⁻³ U (U in m/s at 12.5 m), the quantity that governs the refraction of
//!   sunlight.
//! - **JONSWAP** (Hasselmann et al. 1973, in the form of Horvath 2015, "Empirical directional
//!   wave spectra for computer graphics", DigiPro): fetch-limited, in absolute units,
//!   ```text
//!   S(ω) = α g²/ω⁵ exp(−5/4 (ω_p/ω)⁴) γ^r,  r = exp(−(ω − ω_p)²/(2 σ² ω_p²)),  σ = 0.07 (ω ≤ ω_p), 0.09
//!   α = 0.076 (U²/(F g))^0.22,  ω_p = 22 (g²/(U F))^(1/3)
//!   ```
//!   (U wind speed at 10 m, F fetch, γ the peak enhancement, 3.3 by default), spread over
//!   directions by D(θ) = (2/π) cos²θ downwind (∫D dθ = 1) and changed to wave vectors with the
//!   dispersion relation: S(k) = S(ω(k)) (dω/dk) D(θ)/k, E a² = 2 S(k) Δk² (Δk = 2π/T). It is not
//!   rescaled: its mean square slope follows from α.
//!
//! Deep-water dispersion is used (no shoaling). For rendering, the field at a time t is sampled on
//! an N × N grid of heights and slopes ([`HeightGrid`], N a power of two, at least 8 nodes per
//! shortest wave, see [`WaveField::grid_nodes`]) by three inverse FFTs and interpolated bilinearly.

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use rustfft::num_complex::Complex;

use crate::rng::Sampler;

/// Gravitational acceleration, m/s².
pub const GRAVITY: f32 = 9.81;
/// Wavenumber of the capillary–gravity transition, 1/m (wavelength 1.7 cm).
pub const CAPILLARY_WAVENUMBER: f32 = 363.0;
/// The JONSWAP peak enhancement factor of Hasselmann et al. (1973).
pub const JONSWAP_GAMMA: f32 = 3.3;
/// The largest lattice index the grid synthesis accepts (a 2048² grid).
pub const MAX_WAVE_INDEX: u32 = 256;

/// One wave component.
#[derive(Clone, Copy, Debug)]
pub struct WaveComponent {
    /// Wave vector, rad/m.
    pub k: Vec2,
    /// Amplitude, m.
    pub amplitude: f32,
    /// Phase, rad.
    pub phase: f32,
    /// Angular frequency, rad/s.
    pub omega: f32,
}

/// The wave spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WaveSpectrum {
    /// Phillips (Tessendorf 2001), scaled to Cox & Munk's mean square slope.
    Phillips,
    /// JONSWAP (Hasselmann et al. 1973) with fetch `fetch_m` metres and peak enhancement `gamma`.
    Jonswap {
        /// Fetch, metres.
        fetch_m: f32,
        /// Peak enhancement factor γ.
        gamma: f32,
    },
}

/// The parameters of a wind sea.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeaParams {
    /// Wind speed, m/s.
    pub wind_m_s: f32,
    /// Direction the wind blows toward, radians clockwise from +y toward +x.
    pub wind_direction: f32,
    /// Side of the periodic tile, metres.
    pub tile_m: f32,
    /// Largest |k| in lattice units: k_max = 2π max_index / tile_m (1 to [`MAX_WAVE_INDEX`]).
    pub max_index: u32,
    /// The spectrum.
    pub spectrum: WaveSpectrum,
    /// Seed of the amplitudes and phases.
    pub seed: u64,
}

/// The lattice index of the capillary–gravity transition for a tile of side `tile_m`:
/// ⌊k_m T / 2π⌋, clamped to 1..=[`MAX_WAVE_INDEX`] (a tile wider than 4.4 m is cut at a longer wave).
pub fn capillary_max_index(tile_m: f32) -> u32 {
    ((CAPILLARY_WAVENUMBER * tile_m / (2.0 * std::f32::consts::PI)).floor() as u32).clamp(1, MAX_WAVE_INDEX)
}

/// Cox & Munk (1954) mean square slope of a clean sea surface at wind speed `u` m/s.
pub fn cox_munk_mean_square_slope(u: f32) -> f32 {
    0.003 + 5.12e-3 * u
}

/// Angular frequency of a capillary–gravity wave of wavenumber `k` (deep water), rad/s.
pub fn dispersion(k: f32) -> f32 {
    (GRAVITY * k * (1.0 + (k / CAPILLARY_WAVENUMBER).powi(2))).sqrt()
}

/// The JONSWAP peak frequency ω_p = 22 (g²/(U F))^(1/3), rad/s.
pub fn jonswap_peak_frequency(wind_m_s: f32, fetch_m: f32) -> f32 {
    22.0 * (GRAVITY * GRAVITY / (wind_m_s * fetch_m)).cbrt()
}

/// The JONSWAP frequency spectrum S(ω), m² s (see the module doc).
pub fn jonswap(omega: f32, wind_m_s: f32, fetch_m: f32, gamma: f32) -> f32 {
    if omega <= 0.0 {
        return 0.0;
    }
    let wp = jonswap_peak_frequency(wind_m_s, fetch_m);
    let alpha = 0.076 * (wind_m_s * wind_m_s / (fetch_m * GRAVITY)).powf(0.22);
    let sigma = if omega <= wp { 0.07 } else { 0.09 };
    let r = (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
    alpha * GRAVITY * GRAVITY / omega.powi(5) * (-1.25 * (wp / omega).powi(4)).exp() * gamma.powf(r)
}

/// The directional JONSWAP wavenumber spectrum S(k) (m⁴, per unit area of wave-vector space) for
/// wind direction `wind` (unit): S(ω(k)) dω/dk (2/π) cos²θ / k downwind, 0 upwind.
pub fn jonswap_directional(k: Vec2, wind: Vec2, wind_m_s: f32, fetch_m: f32, gamma: f32) -> f32 {
    let kl = k.length();
    if kl <= 0.0 {
        return 0.0;
    }
    let c = k.dot(wind) / kl;
    if c <= 0.0 {
        return 0.0;
    }
    let omega = dispersion(kl);
    let domega_dk = GRAVITY * (1.0 + 3.0 * (kl / CAPILLARY_WAVENUMBER).powi(2)) / (2.0 * omega);
    jonswap(omega, wind_m_s, fetch_m, gamma) * domega_dk * (2.0 / std::f32::consts::PI) * c * c / kl
}

/// A periodic sum of wave components on the lattice of the tile.
#[derive(Clone, Debug)]
pub struct WaveField {
    /// The components.
    pub components: Vec<WaveComponent>,
    /// Tile side, metres.
    pub tile_m: f32,
    /// Largest lattice index |m|, |n| of a component.
    pub max_index: u32,
}

impl WaveField {
    /// Draws a sea (see the module doc).
    pub fn new(p: &SeaParams) -> Self {
        let wind = Vec2::new(p.wind_direction.sin(), p.wind_direction.cos());
        let big_l = p.wind_m_s * p.wind_m_s / GRAVITY;
        let small_l = big_l / 1000.0;
        let m = p.max_index.clamp(1, MAX_WAVE_INDEX) as i32;
        let dk = 2.0 * std::f32::consts::PI / p.tile_m;
        let k_max = dk * m as f32 * (1.0 + 1e-6);
        let mut comps = Vec::new();
        let mut rng = Sampler::new(p.seed, 0x5ea, 0);
        for i in -m..=m {
            for j in -m..=m {
                // Draw for every lattice point so the sea does not depend on which are kept.
                let (u1, u2) = (rng.next_f32(), rng.next_f32());
                if i == 0 && j == 0 {
                    continue;
                }
                let k = Vec2::new(i as f32, j as f32) * dk;
                let kl = k.length();
                let c = k.dot(wind) / kl;
                if c <= 0.0 || kl > k_max {
                    continue;
                }
                let mean_a2 = match p.spectrum {
                    WaveSpectrum::Phillips => {
                        (-1.0 / (kl * big_l).powi(2)).exp() / kl.powi(4) * c * c * (-(kl * small_l).powi(2)).exp()
                    }
                    WaveSpectrum::Jonswap { fetch_m, gamma } => {
                        2.0 * jonswap_directional(k, wind, p.wind_m_s, fetch_m, gamma) * dk * dk
                    }
                };
                // |ξ| of a unit complex Gaussian is Rayleigh with E|ξ|² = 1.
                let rayleigh = (-(1.0 - u1).max(1e-12).ln()).sqrt();
                comps.push(WaveComponent {
                    k,
                    amplitude: rayleigh * mean_a2.sqrt(),
                    phase: 2.0 * std::f32::consts::PI * u2,
                    omega: dispersion(kl),
                });
            }
        }
        let mut field = Self {
            components: comps,
            tile_m: p.tile_m,
            max_index: m as u32,
        };
        if p.spectrum == WaveSpectrum::Phillips {
            let mss = field.mean_square_slope();
            if mss > 0.0 {
                let scale = (cox_munk_mean_square_slope(p.wind_m_s) / mss).sqrt();
                for c in &mut field.components {
                    c.amplitude *= scale;
                }
            }
        }
        field
    }

    /// Height (m, about the mean level) and its gradient (∂h/∂x, ∂h/∂y) at `p` and time `t` s, by
    /// direct summation (slow; the renderer uses [`WaveField::grid`]).
    pub fn height_gradient(&self, p: Vec2, t: f32) -> (f32, Vec2) {
        let mut h = 0.0f64;
        let (mut gx, mut gy) = (0.0f64, 0.0f64);
        for c in &self.components {
            let theta =
                c.k.x as f64 * p.x as f64 + c.k.y as f64 * p.y as f64 - c.omega as f64 * t as f64 + c.phase as f64;
            let (s, co) = theta.sin_cos();
            h += c.amplitude as f64 * co;
            gx -= (c.k.x * c.amplitude) as f64 * s;
            gy -= (c.k.y * c.amplitude) as f64 * s;
        }
        (h as f32, Vec2::new(gx as f32, gy as f32))
    }

    /// Mean square slope Σ a²k²/2.
    pub fn mean_square_slope(&self) -> f32 {
        self.components
            .iter()
            .map(|c| 0.5 * c.amplitude * c.amplitude * c.k.length_squared())
            .sum()
    }

    /// Nodes per side of the rendering grid: a power of two with at least 8 nodes per shortest
    /// wave (64 to 2048).
    pub fn grid_nodes(&self) -> usize {
        (8 * self.max_index as usize).next_power_of_two().clamp(64, 2048)
    }

    /// The field at time `t` sampled on an N × N grid over the tile (node (i, j) at (i, j)·tile/N),
    /// N = `n` rounded up to a power of two above 2 `max_index` (so the lattice is not aliased), by
    /// inverse FFTs of the height and slope spectra (f64).
    pub fn grid(&self, t: f32, n: usize) -> HeightGrid {
        let n = n.max(2 * self.max_index as usize + 1).max(2).next_power_of_two();
        let dk = 2.0 * std::f64::consts::PI / self.tile_m as f64;
        let zero = Complex::new(0.0, 0.0);
        let mut spec_h = vec![zero; n * n];
        let mut spec_x = vec![zero; n * n];
        let mut spec_y = vec![zero; n * n];
        for c in &self.components {
            let (mi, ni) = ((c.k.x as f64 / dk).round() as i64, (c.k.y as f64 / dk).round() as i64);
            let idx = (ni.rem_euclid(n as i64) as usize) * n + mi.rem_euclid(n as i64) as usize;
            let theta = c.phase as f64 - c.omega as f64 * t as f64;
            let a = c.amplitude as f64;
            let (s, co) = theta.sin_cos();
            let hz = Complex::new(a * co, a * s);
            // ∂/∂x of Re(H e^{ik·x}) is Re(i k_x H e^{ik·x}).
            let (kx, ky) = (mi as f64 * dk, ni as f64 * dk);
            let ih = Complex::new(-hz.im, hz.re);
            spec_h[idx] += hz;
            spec_x[idx] += ih * kx;
            spec_y[idx] += ih * ky;
        }
        let fft = rustfft::FftPlanner::<f64>::new().plan_fft_inverse(n);
        for s in [&mut spec_h, &mut spec_x, &mut spec_y] {
            inverse_dft_2d(fft.as_ref(), s, n);
        }
        let height: Vec<f32> = spec_h.iter().map(|v| v.re as f32).collect();
        let gradient: Vec<Vec2> = spec_x
            .iter()
            .zip(&spec_y)
            .map(|(x, y)| Vec2::new(x.re as f32, y.re as f32))
            .collect();
        let max_height = height.iter().fold(0f32, |m, h| m.max(h.abs()));
        HeightGrid {
            n,
            tile_m: self.tile_m,
            height,
            gradient,
            max_height,
        }
    }
}

/// The inverse 2-D DFT x_{jl} = Σ_{mn} X_{mn} e^{+2πi (jm + ln)/N} (unnormalised) of an N × N
/// row-major array in place, by rustfft's 1-D transforms over the rows, then over the columns
/// (each line independent, so the result is the same at any thread count).
fn inverse_dft_2d(fft: &dyn rustfft::Fft<f64>, x: &mut [Complex<f64>], n: usize) {
    x.par_chunks_mut(n).for_each(|row| fft.process(row));
    let cols: Vec<Vec<Complex<f64>>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut c: Vec<Complex<f64>> = (0..n).map(|j| x[j * n + i]).collect();
            fft.process(&mut c);
            c
        })
        .collect();
    for (i, c) in cols.iter().enumerate() {
        for (j, v) in c.iter().enumerate() {
            x[j * n + i] = *v;
        }
    }
}

/// A periodic height field sampled on a regular grid (node (i, j) at (i, j)·tile/n).
#[derive(Clone, Debug)]
pub struct HeightGrid {
    /// Nodes per side.
    pub n: usize,
    /// Tile side, metres.
    pub tile_m: f32,
    /// Heights about the mean level, metres, row-major (y rows).
    pub height: Vec<f32>,
    /// Gradients (∂h/∂x, ∂h/∂y).
    pub gradient: Vec<Vec2>,
    /// An upper bound on |h|, metres.
    pub max_height: f32,
}

impl HeightGrid {
    /// Height and gradient at `p` (periodic, bilinear).
    #[inline]
    pub fn sample(&self, p: Vec2) -> (f32, Vec2) {
        let s = self.n as f32 / self.tile_m;
        let (fx, fy) = ((p.x * s).rem_euclid(self.n as f32), (p.y * s).rem_euclid(self.n as f32));
        let (i0, j0) = ((fx as usize).min(self.n - 1), (fy as usize).min(self.n - 1));
        let (tx, ty) = (fx - i0 as f32, fy - j0 as f32);
        let (i1, j1) = ((i0 + 1) % self.n, (j0 + 1) % self.n);
        let idx = |i: usize, j: usize| j * self.n + i;
        let w = [(1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty, tx * ty];
        let ids = [idx(i0, j0), idx(i1, j0), idx(i0, j1), idx(i1, j1)];
        let mut h = 0.0;
        let mut g = Vec2::ZERO;
        for k in 0..4 {
            h += w[k] * self.height[ids[k]];
            g += w[k] * self.gradient[ids[k]];
        }
        (h, g)
    }

    /// The unit upward normal (−∂h/∂x, −∂h/∂y, 1)/‖·‖ at `p`.
    #[inline]
    pub fn normal(&self, p: Vec2) -> Vec3 {
        let (_, g) = self.sample(p);
        Vec3::new(-g.x, -g.y, 1.0).normalize()
    }

    /// Where the ray `origin + s dir` (dir.z < 0, origin above every crest) meets the surface whose
    /// mean level is `level`: the point and the unit upward normal there. Newton's method on
    /// f(s) = z(s) − level − h(x(s), y(s)), started at the crest bound.
    pub fn intersect_from_above(&self, origin: Vec3, dir: Vec3, level: f32) -> (Vec3, Vec3) {
        let mut s = ((origin.z - level) / -dir.z).max(0.0);
        for _ in 0..8 {
            let p = origin + s * dir;
            let (h, g) = self.sample(Vec2::new(p.x, p.y));
            let f = p.z - level - h;
            let df = dir.z - g.x * dir.x - g.y * dir.y;
            if df >= -1e-4 {
                break;
            }
            let ds = f / df;
            s -= ds;
            if ds.abs() < 1e-6 {
                break;
            }
        }
        let p = origin + s * dir;
        (p, self.normal(Vec2::new(p.x, p.y)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sea() -> SeaParams {
        SeaParams {
            wind_m_s: 5.0,
            wind_direction: 0.4,
            tile_m: 4.0,
            max_index: 24,
            spectrum: WaveSpectrum::Phillips,
            seed: 3,
        }
    }

    #[test]
    fn the_field_is_periodic_with_the_tile() {
        let f = WaveField::new(&sea());
        for (x, y) in [(0.3f32, 1.7f32), (2.9, 0.1)] {
            let (h0, g0) = f.height_gradient(Vec2::new(x, y), 1.3);
            let (h1, g1) = f.height_gradient(Vec2::new(x + 4.0, y - 8.0), 1.3);
            assert!((h0 - h1).abs() < 1e-4 && (g0 - g1).length() < 1e-3);
        }
    }

    /// The mean square slope over the tile (quadrature on a fine grid) equals Cox & Munk's.
    #[test]
    fn mean_square_slope_is_cox_munks() {
        let f = WaveField::new(&sea());
        let g = f.grid(0.7, 256);
        let mss: f32 = g.gradient.iter().map(|v| v.length_squared()).sum::<f32>() / g.gradient.len() as f32;
        let target = cox_munk_mean_square_slope(5.0);
        assert!((mss / target - 1.0).abs() < 0.02, "{mss} vs {target}");
    }

    /// The gradient is the derivative of the height (central differences).
    #[test]
    fn gradient_matches_finite_differences() {
        let f = WaveField::new(&sea());
        let p = Vec2::new(1.1, 2.3);
        let e = 1e-3;
        let (_, g) = f.height_gradient(p, 0.2);
        let dx = (f.height_gradient(p + Vec2::X * e, 0.2).0 - f.height_gradient(p - Vec2::X * e, 0.2).0) / (2.0 * e);
        let dy = (f.height_gradient(p + Vec2::Y * e, 0.2).0 - f.height_gradient(p - Vec2::Y * e, 0.2).0) / (2.0 * e);
        assert!(
            (g - Vec2::new(dx, dy)).length() < 0.01 * g.length().max(0.05),
            "{g} vs {dx},{dy}"
        );
    }

    #[test]
    fn the_grid_holds_the_field_at_its_nodes() {
        let f = WaveField::new(&sea());
        let g = f.grid(0.9, 64);
        for (i, j) in [(0usize, 0usize), (17, 5), (63, 63), (40, 22)] {
            let (h, d) = f.height_gradient(Vec2::new(i as f32, j as f32) * (4.0 / 64.0), 0.9);
            assert!((g.height[j * 64 + i] - h).abs() < 1e-5);
            assert!((g.gradient[j * 64 + i] - d).length() < 1e-4);
        }
    }

    #[test]
    fn rays_meet_the_surface_on_it() {
        let f = WaveField::new(&sea());
        let g = f.grid(0.0, 256);
        let dir = Vec3::new(0.3, 0.1, -1.0).normalize();
        for i in 0..20 {
            let o = Vec3::new(0.37 * i as f32, 0.11 * i as f32, 2.0 + g.max_height);
            let (p, n) = g.intersect_from_above(o, dir, 2.0);
            let (h, _) = g.sample(Vec2::new(p.x, p.y));
            assert!((p.z - 2.0 - h).abs() < 1e-4, "{} vs {}", p.z, 2.0 + h);
            assert!(n.z > 0.0);
        }
    }
}
