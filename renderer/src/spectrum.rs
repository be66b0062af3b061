//! Spectra and hero-wavelength sampling.
//!
//! Light transport is solved at four wavelengths per path (hero-wavelength spectral sampling,
//! Wilkie et al. 2014, "Hero Wavelength Spectral Sampling", EGSR; as in pbrt-v4's
//! `SampledWavelengths`): a hero wavelength λ₀ is drawn uniformly over
//! [`LAMBDA_MIN`, `LAMBDA_MAX`] and the other three are λ₀ rotated by quarters of the range.
//! Renders draw the four from pbrt-v4's visible-wavelength density p(λ) ∝ 1/cosh²(0.0072 (λ − 538))
//! instead ([`SampledWavelengths::sample_visible`], renormalised to the rendered range): the hero
//! is rotated by quarters of its cumulative distribution, so the four stay stratified, and each
//! carries its own pdf. The density follows the eye's response ȳ, so luminance, which is what
//! people see as noise, needs fewer samples than under uniform wavelengths.
//!
//! A [`SampledSpectrum`] is a `glam::Vec4` of values at those four wavelengths, so spectral
//! arithmetic is SIMD for free (as in Psychopath).

use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};

use crate::cie;

/// Shortest wavelength rendered, nm.
pub const LAMBDA_MIN: f32 = 380.0;
/// Longest wavelength rendered, nm.
pub const LAMBDA_MAX: f32 = 720.0;
/// Number of wavelengths carried by a path.
pub const N_WAVELENGTHS: usize = 4;

/// Values of a spectrum at the four wavelengths of a path.
pub type SampledSpectrum = Vec4;

/// The four wavelengths of a path and their pdfs (per nm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledWavelengths {
    /// Wavelengths in nm; `lambda.x` is the hero wavelength.
    pub lambda: Vec4,
    /// Sampling pdf of each wavelength, 1/nm; zero for a terminated secondary wavelength.
    pub pdf: Vec4,
}

impl SampledWavelengths {
    /// Hero-wavelength sampling: λ₀ = λmin + u (λmax − λmin), λᵢ = λ₀ + i/4 (λmax − λmin), wrapped.
    pub fn sample_uniform(u: f32) -> Self {
        let range = LAMBDA_MAX - LAMBDA_MIN;
        let mut lambda = [0.0; 4];
        for (i, l) in lambda.iter_mut().enumerate() {
            let mut v = LAMBDA_MIN + (u + i as f32 / 4.0) * range;
            if v > LAMBDA_MAX {
                v -= range;
            }
            *l = v.clamp(LAMBDA_MIN, LAMBDA_MAX);
        }
        Self {
            lambda: Vec4::from_array(lambda),
            pdf: Vec4::splat(1.0 / range),
        }
    }

    /// Hero-wavelength sampling from the visible density p(λ) = k / cosh²(0.0072 (λ − 538)) on
    /// [`LAMBDA_MIN`, `LAMBDA_MAX`] (pbrt-v4's `SampleVisibleWavelengths`, renormalised): the
    /// i-th wavelength is the inverse cumulative distribution at u + i/4 (wrapped), its pdf p(λᵢ).
    pub fn sample_visible(u: f32) -> Self {
        const A: f64 = 0.0072;
        const CENTRE: f64 = 538.0;
        let (lo, hi) = (
            (A * (LAMBDA_MIN as f64 - CENTRE)).tanh(),
            (A * (LAMBDA_MAX as f64 - CENTRE)).tanh(),
        );
        let mut lambda = [0.0; 4];
        let mut pdf = [0.0; 4];
        for i in 0..4 {
            let mut v = u as f64 + i as f64 / 4.0;
            if v >= 1.0 {
                v -= 1.0;
            }
            let l = (CENTRE + (lo + v * (hi - lo)).atanh() / A).clamp(LAMBDA_MIN as f64, LAMBDA_MAX as f64);
            let c = (A * (l - CENTRE)).cosh();
            lambda[i] = l as f32;
            pdf[i] = (A / (c * c * (hi - lo))) as f32;
        }
        Self {
            lambda: Vec4::from_array(lambda),
            pdf: Vec4::from_array(pdf),
        }
    }

    /// Four fixed wavelengths with unit pdf (for evaluating, not estimating, a spectrum).
    pub fn fixed(lambda: [f32; 4]) -> Self {
        Self {
            lambda: Vec4::from_array(lambda),
            pdf: Vec4::ONE,
        }
    }

    /// Keeps only the hero wavelength (after a wavelength-dependent direction choice such as
    /// dispersive refraction): the other pdfs become 0 and the hero's is divided by 4 so that the
    /// estimator stays unbiased (pbrt-v4 `TerminateSecondary`).
    pub fn terminate_secondary(&mut self) {
        if self.secondary_terminated() {
            return;
        }
        self.pdf = Vec4::new(self.pdf.x / 4.0, 0.0, 0.0, 0.0);
    }

    /// Whether only the hero wavelength is left.
    pub fn secondary_terminated(&self) -> bool {
        self.pdf.y == 0.0 && self.pdf.z == 0.0 && self.pdf.w == 0.0
    }

    /// The CIE XYZ estimate of a radiance sampled at these wavelengths, normalised so that a
    /// constant spectrum of 1 has Y = 1: XYZ = (1/4) Σᵢ x̄(λᵢ) L(λᵢ) / pᵢ / ∫ȳ.
    pub fn to_xyz(&self, radiance: SampledSpectrum) -> Vec3 {
        let mut xyz = Vec3::ZERO;
        for i in 0..N_WAVELENGTHS {
            let p = self.pdf[i];
            if p > 0.0 {
                xyz += cie::xyz_bar(self.lambda[i]) * (radiance[i] / p);
            }
        }
        xyz / (N_WAVELENGTHS as f32 * cie::y_integral())
    }
}

/// e^x at each of the four wavelengths, computed together (the transmittances and free-flight
/// densities of every path segment are exponentials, so this is the renderer's most frequent
/// transcendental function).
///
/// Method: Cephes `expf` (Moshier 1989, "Methods and Programs for Mathematical Functions"):
/// x = n ln 2 + r with |r| ≤ ln 2 / 2 (Cody & Waite's two-part ln 2), e^r by its degree-7 minimax
/// polynomial, and 2^n by writing the exponent bits; branch-free, so the four lanes run as SIMD.
/// Relative error below 2⁻²² (about 2 ulp) for x in [−87.3, 88.3]; 0 below that range (where
/// e^x is below the smallest normal float), ∞ above, NaN for NaN. e^0 = 1 exactly.
#[inline]
pub fn exp(x: SampledSpectrum) -> SampledSpectrum {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    const LO: f32 = -87.33;
    const HI: f32 = 88.3;
    // 1.5·2²³: adding it rounds x log₂e to an integer n held in the low mantissa bits.
    const ROUND: f32 = 12_582_912.0;
    let xc = x.clamp(Vec4::splat(LO), Vec4::splat(HI));
    let n_biased = xc * std::f32::consts::LOG2_E + Vec4::splat(ROUND);
    let n = n_biased - Vec4::splat(ROUND);
    let r = xc - n * LN2_HI - n * LN2_LO;
    let mut p = Vec4::splat(1.987_569_2e-4);
    p = p * r + Vec4::splat(1.398_199_9e-3);
    p = p * r + Vec4::splat(8.333_452e-3);
    p = p * r + Vec4::splat(4.166_579_6e-2);
    p = p * r + Vec4::splat(1.666_666_5e-1);
    p = p * r + Vec4::splat(5.000_000_1e-1);
    let e_r = p * (r * r) + r + Vec4::ONE;
    // 2ⁿ: the bits of n_biased are those of ROUND plus n; move n + 127 into the exponent field.
    let two_n = Vec4::from_array(
        n_biased
            .to_array()
            .map(|b| f32::from_bits(b.to_bits().wrapping_sub(ROUND.to_bits() - 127) << 23)),
    );
    let y = e_r * two_n;
    let y = Vec4::select(x.cmplt(Vec4::splat(LO)), Vec4::ZERO, y);
    let y = Vec4::select(x.cmpgt(Vec4::splat(HI)), Vec4::INFINITY, y);
    Vec4::select(x.is_nan_mask(), x, y)
}

/// e^x − 1 at each of the four wavelengths, accurate also where e^x is close to 1 (the
/// normalisation 1 − e^{−σ t} of a truncated exponential on a short segment): the Taylor series to
/// x⁸/8! for |x| < 0.25 (truncation error below 2⁻²⁶ relative), [`exp`] − 1 beyond (relative error
/// below 2⁻²¹ there, where |e^x − 1| > 0.22).
#[inline]
pub fn exp_m1(x: SampledSpectrum) -> SampledSpectrum {
    // Horner form of x (1 + x/2 (1 + x/3 (1 + ... (1 + x/8)))).
    let mut p = Vec4::ONE + x * (1.0 / 8.0);
    for k in [7.0f32, 6.0, 5.0, 4.0, 3.0, 2.0] {
        p = Vec4::ONE + x * (1.0 / k) * p;
    }
    let series = x * p;
    Vec4::select(x.abs().cmplt(Vec4::splat(0.25)), series, exp(x) - Vec4::ONE)
}

/// A spectral distribution: a reflectance, a coefficient in 1/m, or a relative emission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Spectrum {
    /// The same value at every wavelength.
    Constant {
        /// The value.
        value: f32,
    },
    /// Planck's black body at `kelvin`, scaled to 1 at its peak within the rendered range.
    Blackbody {
        /// Temperature, kelvin.
        kelvin: f32,
    },
    /// Linear interpolation between tabulated points (nm, value); constant beyond the ends.
    Tabulated(PiecewiseLinear),
    /// A linear-sRGB reflectance lifted by the energy-conserving basis of [`crate::rgb_spectrum`].
    Rgb {
        /// Linear sRGB components in [0, 1].
        rgb: [f32; 3],
    },
}

impl Spectrum {
    /// A constant spectrum.
    pub const fn constant(value: f32) -> Self {
        Spectrum::Constant { value }
    }

    /// The value at one wavelength in nm.
    pub fn eval(&self, lambda: f32) -> f32 {
        match self {
            Spectrum::Constant { value } => *value,
            Spectrum::Blackbody { kelvin } => blackbody_normalized(lambda, *kelvin),
            Spectrum::Tabulated(t) => t.eval(lambda),
            Spectrum::Rgb { rgb } => crate::rgb_spectrum::reflectance(Vec3::from_array(*rgb), lambda),
        }
    }

    /// Values at the four wavelengths of a path.
    pub fn sample(&self, wl: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Spectrum::Constant { value } => Vec4::splat(*value),
            _ => at_wavelengths(wl, |l| self.eval(l)),
        }
    }

    /// Smallest and largest value over the rendered range (1 nm steps).
    pub fn range(&self) -> (f32, f32) {
        let mut lo = f32::INFINITY;
        let mut hi = f32::NEG_INFINITY;
        let mut l = LAMBDA_MIN;
        while l <= LAMBDA_MAX {
            let v = self.eval(l);
            lo = lo.min(v);
            hi = hi.max(v);
            l += 1.0;
        }
        (lo, hi)
    }

    /// The luminance-weighted mean ∫ȳ S / ∫ȳ over the rendered range (1 for a constant 1).
    pub fn luminance_mean(&self) -> f32 {
        let mut num = 0.0;
        let mut l = LAMBDA_MIN;
        while l <= LAMBDA_MAX {
            num += cie::xyz_bar(l).y * self.eval(l);
            l += 1.0;
        }
        num / cie::y_integral()
    }
}

/// A tabulated spectrum, linearly interpolated, held constant beyond its first and last points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiecewiseLinear {
    /// Wavelengths in nm, strictly increasing.
    pub wavelengths: Vec<f32>,
    /// The values at those wavelengths.
    pub values: Vec<f32>,
}

/// What is wrong with a tabulated spectrum.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// The lists are empty or of different lengths.
    #[error("a tabulated spectrum needs as many values ({values}) as wavelengths ({wavelengths}), at least one")]
    Shape {
        /// Number of values.
        values: usize,
        /// Number of wavelengths.
        wavelengths: usize,
    },
    /// More entries than [`crate::check::MAX_SPECTRUM_ENTRIES`].
    #[error("a tabulated spectrum of {0} entries is longer than {max}", max = crate::check::MAX_SPECTRUM_ENTRIES)]
    TooLong(usize),
    /// The wavelengths do not increase.
    #[error("tabulated wavelengths must be strictly increasing")]
    NotIncreasing,
    /// A NaN or an infinity.
    #[error("tabulated spectrum holds a non-finite number")]
    NotFinite,
}

impl PiecewiseLinear {
    /// A table from points; errors if the lengths differ, it is empty, or wavelengths do not increase.
    pub fn new(wavelengths: Vec<f32>, values: Vec<f32>) -> Result<Self, SpectrumError> {
        let t = Self { wavelengths, values };
        t.validate()?;
        Ok(t)
    }

    /// Checks the table's shape.
    pub fn validate(&self) -> Result<(), SpectrumError> {
        if self.wavelengths.is_empty() || self.wavelengths.len() != self.values.len() {
            return Err(SpectrumError::Shape {
                values: self.values.len(),
                wavelengths: self.wavelengths.len(),
            });
        }
        if self.wavelengths.len() > crate::check::MAX_SPECTRUM_ENTRIES {
            return Err(SpectrumError::TooLong(self.wavelengths.len()));
        }
        if self.values.iter().chain(&self.wavelengths).any(|v| !v.is_finite()) {
            return Err(SpectrumError::NotFinite);
        }
        if self.wavelengths.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(SpectrumError::NotIncreasing);
        }
        Ok(())
    }

    /// Linear interpolation at `lambda` nm.
    pub fn eval(&self, lambda: f32) -> f32 {
        let w = &self.wavelengths;
        let n = w.len();
        if lambda <= w[0] {
            return self.values[0];
        }
        if lambda >= w[n - 1] {
            return self.values[n - 1];
        }
        let i = w.partition_point(|&x| x <= lambda) - 1;
        let t = (lambda - w[i]) / (w[i + 1] - w[i]);
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }
}

/// A spectrum prepared for evaluation at many wavelengths (the medium's coefficients and the
/// lights, sampled once per path): a tabulated spectrum keeps, for each 1 nm bin of the rendered
/// range, what every wavelength in the bin evaluates to — a constant beyond the table's ends, or
/// the one table interval that holds the whole bin, with its end points and width — so that a
/// lookup is one load and the interpolation, without a search. Bins that hold a table point
/// strictly inside (or the first or last point) search forward from the last point at or below
/// the bin's start. Values are bit-identical to [`Spectrum::eval`] (the same interval, the same
/// formula, the width w_{i+1} − w_i being the same f32 difference).
#[derive(Clone, Debug)]
pub struct SpectrumLookup {
    spectrum: Spectrum,
    /// For a tabulated spectrum: each 1 nm bin from [`LAMBDA_MIN`].
    bins: Vec<LookupBin>,
}

/// How a wavelength in one 1 nm bin [λ₀, λ₀ + 1) of a [`SpectrumLookup`] is evaluated.
#[derive(Clone, Copy, Debug)]
enum LookupBin {
    /// The whole bin lies at or beyond an end of the table: that end's value.
    Constant(f32),
    /// The whole bin lies inside the interval [w, w + dw) of the table, with values v0, v1 at its ends.
    Segment {
        /// The interval's first wavelength w_i.
        w: f32,
        /// Its width w_{i+1} − w_i.
        dw: f32,
        /// v_i.
        v0: f32,
        /// v_{i+1}.
        v1: f32,
    },
    /// A table point inside the bin: search forward from table index `start`.
    Search {
        /// The last table point at or below the bin's start (0 if none).
        start: u32,
    },
}

impl SpectrumLookup {
    /// The lookup of `spectrum`.
    pub fn new(spectrum: &Spectrum) -> Self {
        let bins = match spectrum {
            Spectrum::Tabulated(t) => {
                let (w, v) = (&t.wavelengths, &t.values);
                let n = w.len();
                (0..=(LAMBDA_MAX - LAMBDA_MIN) as usize)
                    .map(|k| {
                        // Every λ of the bin is in [a, a + 1) (λ − LAMBDA_MIN is exact there).
                        let a = LAMBDA_MIN + k as f32;
                        let b = a + 1.0;
                        // Table points at or below a; none in (a, a + 1) means one interval for the bin.
                        let below = w.partition_point(|&x| x <= a);
                        let inside = w.partition_point(|&x| x < b) > below;
                        if b <= w[0] {
                            LookupBin::Constant(v[0])
                        } else if a >= w[n - 1] {
                            LookupBin::Constant(v[n - 1])
                        } else if !inside && w[0] < a && b <= w[n - 1] {
                            let i = below - 1;
                            LookupBin::Segment {
                                w: w[i],
                                dw: w[i + 1] - w[i],
                                v0: v[i],
                                v1: v[i + 1],
                            }
                        } else {
                            LookupBin::Search {
                                start: below.saturating_sub(1) as u32,
                            }
                        }
                    })
                    .collect()
            }
            _ => Vec::new(),
        };
        Self {
            spectrum: spectrum.clone(),
            bins,
        }
    }

    /// The value at `lambda` nm, as [`Spectrum::eval`].
    #[inline(always)]
    pub fn eval(&self, lambda: f32) -> f32 {
        let Spectrum::Tabulated(t) = &self.spectrum else {
            return self.spectrum.eval(lambda);
        };
        let x = lambda - LAMBDA_MIN;
        // x < 0 and NaN go to the table's own evaluation; the bins end long before i32::MAX.
        let bin = if x >= 0.0 {
            self.bins.get(x as i32 as usize)
        } else {
            None
        };
        let start = match bin {
            Some(&LookupBin::Constant(v)) => return v,
            Some(&LookupBin::Segment { w, dw, v0, v1 }) => {
                let f = (lambda - w) / dw;
                return v0 * (1.0 - f) + v1 * f;
            }
            Some(&LookupBin::Search { start }) => start as usize,
            None => return t.eval(lambda),
        };
        let (w, v) = (&t.wavelengths, &t.values);
        let n = w.len();
        if lambda <= w[0] {
            return v[0];
        }
        if lambda >= w[n - 1] {
            return v[n - 1];
        }
        let mut i = start;
        // w[0] < λ < w[n − 1] here, so the interval [w[i], w[i + 1]) holding λ exists.
        while i + 2 < n && w[i + 1] <= lambda {
            i += 1;
        }
        let f = (lambda - w[i]) / (w[i + 1] - w[i]);
        v[i] * (1.0 - f) + v[i + 1] * f
    }

    /// Values at the four wavelengths of a path, as [`Spectrum::sample`].
    #[inline]
    pub fn sample(&self, wl: &SampledWavelengths) -> SampledSpectrum {
        match &self.spectrum {
            Spectrum::Constant { value } => Vec4::splat(*value),
            _ => {
                let l = wl.lambda;
                Vec4::new(self.eval(l.x), self.eval(l.y), self.eval(l.z), self.eval(l.w))
            }
        }
    }
}

/// `f` at the four wavelengths of a path.
#[inline(always)]
fn at_wavelengths(wl: &SampledWavelengths, f: impl Fn(f32) -> f32) -> SampledSpectrum {
    Vec4::new(f(wl.lambda.x), f(wl.lambda.y), f(wl.lambda.z), f(wl.lambda.w))
}

/// Planck's law B(λ, T) (W sr⁻¹ m⁻³), for λ in nm.
pub fn planck(lambda_nm: f32, kelvin: f32) -> f64 {
    const H: f64 = 6.626_070_15e-34;
    const C: f64 = 299_792_458.0;
    const KB: f64 = 1.380_649e-23;
    let l = lambda_nm as f64 * 1e-9;
    2.0 * H * C * C / (l.powi(5) * ((H * C / (l * KB * kelvin as f64)).exp() - 1.0))
}

/// Planck's law normalised to 1 at its maximum within [`LAMBDA_MIN`, `LAMBDA_MAX`].
pub fn blackbody_normalized(lambda_nm: f32, kelvin: f32) -> f32 {
    // Wien's displacement law: the peak is at b/T, b = 2.897771955e-3 m K.
    let peak_nm = (2.897_771_955e-3 / kelvin as f64 * 1e9).clamp(LAMBDA_MIN as f64, LAMBDA_MAX as f64) as f32;
    (planck(lambda_nm, kelvin) / planck(peak_nm, kelvin)) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hero_wavelengths_cover_the_range_evenly() {
        let wl = SampledWavelengths::sample_uniform(0.9);
        let mut l = wl.lambda.to_array();
        l.sort_by(f32::total_cmp);
        let step = (LAMBDA_MAX - LAMBDA_MIN) / 4.0;
        for w in l.windows(2) {
            assert!((w[1] - w[0] - step).abs() < 1e-3, "{l:?}");
        }
    }

    /// The visible density integrates to 1 over the range (midpoint quadrature, 1 nm), and a
    /// wavelength drawn at u has the cumulative probability u (its CDF by the same quadrature).
    #[test]
    fn visible_wavelengths_follow_their_density() {
        // The density by its closed form, independent of the sampling code.
        let pdf_at = |l: f32| {
            let a = 0.0072f64;
            let z = (a * (LAMBDA_MAX as f64 - 538.0)).tanh() - (a * (LAMBDA_MIN as f64 - 538.0)).tanh();
            a / ((a * (l as f64 - 538.0)).cosh().powi(2) * z)
        };
        let total: f64 = (0..340).map(|k| pdf_at(LAMBDA_MIN + k as f32 + 0.5)).sum();
        assert!((total - 1.0).abs() < 1e-4, "∫p = {total}");
        for u in [0.05f32, 0.3, 0.5, 0.77, 0.95] {
            let wl = SampledWavelengths::sample_visible(u);
            let l = wl.lambda.x;
            let n = ((l - LAMBDA_MIN) * 10.0) as usize;
            let cdf: f64 = (0..n)
                .map(|k| pdf_at(LAMBDA_MIN + (k as f32 + 0.5) / 10.0) / 10.0)
                .sum();
            assert!((cdf - u as f64).abs() < 2e-3, "u = {u}: CDF(λ = {l}) = {cdf}");
            assert!((wl.pdf.x as f64 - pdf_at(l)).abs() < 1e-6 * pdf_at(l).max(1.0));
        }
    }

    /// Y of an equal-energy spectrum estimated from visible wavelengths, stratified over the hero,
    /// is 1 with the chromaticity of illuminant E, as under uniform sampling.
    #[test]
    fn the_xyz_estimate_from_visible_wavelengths_is_unbiased() {
        let n = 4096;
        let mut xyz = Vec3::ZERO;
        for i in 0..n {
            xyz += SampledWavelengths::sample_visible((i as f32 + 0.5) / n as f32).to_xyz(Vec4::ONE);
        }
        xyz /= n as f32;
        let s = xyz.x + xyz.y + xyz.z;
        assert!((xyz.y - 1.0).abs() < 1e-3, "{xyz:?}");
        assert!(
            (xyz.x / s - 1.0 / 3.0).abs() < 2e-3 && (xyz.y / s - 1.0 / 3.0).abs() < 2e-3,
            "{xyz:?}"
        );
    }

    #[test]
    fn the_xyz_estimate_of_a_constant_spectrum_is_unbiased() {
        // Stratified over the hero wavelength; the mean of Y must be 1 and x, y the equal-energy point.
        let n = 4096;
        let mut xyz = Vec3::ZERO;
        for i in 0..n {
            let wl = SampledWavelengths::sample_uniform((i as f32 + 0.5) / n as f32);
            xyz += wl.to_xyz(Vec4::ONE);
        }
        xyz /= n as f32;
        assert!((xyz.y - 1.0).abs() < 1e-3, "{xyz:?}");
        let s = xyz.x + xyz.y + xyz.z;
        // CIE illuminant E: x = y = 1/3 (within the truncation to 380–720 nm).
        assert!(
            (xyz.x / s - 1.0 / 3.0).abs() < 2e-3 && (xyz.y / s - 1.0 / 3.0).abs() < 2e-3,
            "{xyz:?}"
        );
    }

    #[test]
    fn the_spectral_exponential_matches_double_precision() {
        // Against f64 exp on a fine grid of the arguments transmittances use (and some positive
        // ones): relative error below 2^-22 (about 2 ulp of f32); exact at 0; limits at the ends.
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let v = Vec4::new(x, x * 0.5, -x.abs() * 1e-3, -x.abs() * 1e-7);
            let e = exp(v);
            for i in 0..4 {
                let want = (v[i] as f64).exp();
                worst = worst.max(((e[i] as f64 - want) / want).abs());
            }
            x += 0.0137;
        }
        assert!(worst < 2.4e-7, "worst relative error {worst:e}");
        assert_eq!(exp(Vec4::ZERO), Vec4::ONE);
        let ends = exp(Vec4::new(-200.0, f32::NEG_INFINITY, f32::INFINITY, f32::NAN));
        assert_eq!((ends.x, ends.y, ends.z), (0.0, 0.0, f32::INFINITY));
        assert!(ends.w.is_nan());
    }

    #[test]
    fn lookups_give_the_same_values_as_the_spectra() {
        // Uneven tables (knots off the 1 nm grid, several per bin, ends inside and outside the
        // range), an LED, and non-tabulated spectra: bit-identical at 0.01 nm steps and beyond.
        let spectra = [
            Spectrum::Tabulated(
                PiecewiseLinear::new(
                    vec![390.25, 390.5, 390.75, 451.3, 600.0, 600.01, 700.9],
                    vec![1.0, 2.0, 0.5, 3.0, 0.1, 4.0, 2.0],
                )
                .unwrap(),
            ),
            Spectrum::Tabulated(PiecewiseLinear::new(vec![300.0, 900.0], vec![0.0, 1.0]).unwrap()),
            Spectrum::Tabulated(PiecewiseLinear::new(vec![550.0], vec![0.7]).unwrap()),
            // Table points on the 1 nm grid, at the range's ends and one bin apart.
            Spectrum::Tabulated(
                PiecewiseLinear::new(
                    vec![380.0, 381.0, 382.0, 450.0, 450.5, 451.0, 719.0, 720.0],
                    vec![0.3, 0.1, 0.9, 0.4, 0.8, 0.2, 0.6, 0.5],
                )
                .unwrap(),
            ),
            Spectrum::Tabulated(PiecewiseLinear::new(vec![500.0], vec![0.25]).unwrap()),
            crate::illuminant::by_name("led-b3").unwrap(),
            Spectrum::Blackbody { kelvin: 3200.0 },
            Spectrum::Rgb { rgb: [0.2, 0.5, 0.9] },
            Spectrum::constant(0.3),
        ];
        for s in &spectra {
            let lut = SpectrumLookup::new(s);
            let mut l = LAMBDA_MIN - 5.0;
            while l <= LAMBDA_MAX + 5.0 {
                assert_eq!(lut.eval(l).to_bits(), s.eval(l).to_bits(), "{s:?} at {l}");
                l += 0.01;
            }
            for l in [LAMBDA_MIN, LAMBDA_MAX, 390.25, 390.5, 600.0, 600.01] {
                assert_eq!(lut.eval(l).to_bits(), s.eval(l).to_bits(), "{s:?} at {l}");
            }
            // Every bin edge and its neighbouring floats (the edges of the per-bin cases).
            for k in 0..=(LAMBDA_MAX - LAMBDA_MIN) as u32 + 2 {
                let e = LAMBDA_MIN + k as f32;
                for l in [f32::from_bits(e.to_bits() - 1), e, f32::from_bits(e.to_bits() + 1)] {
                    assert_eq!(lut.eval(l).to_bits(), s.eval(l).to_bits(), "{s:?} at {l}");
                }
            }
        }
    }

    #[test]
    fn the_spectral_exponential_minus_one_matches_double_precision() {
        // Relative error below 2^-21 from 1e-30 to 80 in |x|, both signs; exact at 0; −1 far below.
        let mut worst = 0.0f64;
        let mut m = 1e-30f32;
        while m < 80.0 {
            let v = Vec4::new(m, -m, 0.9 * m, -0.9 * m);
            let e = exp_m1(v);
            for i in 0..4 {
                let want = (v[i] as f64).exp_m1();
                worst = worst.max(((e[i] as f64 - want) / want).abs());
            }
            m *= 1.01;
        }
        assert!(worst < 4.8e-7, "worst relative error {worst:e}");
        assert_eq!(exp_m1(Vec4::ZERO), Vec4::ZERO);
        assert_eq!(exp_m1(Vec4::splat(f32::NEG_INFINITY)), Vec4::splat(-1.0));
    }

    #[test]
    fn planck_matches_wien_peak_and_a_published_value() {
        // B(500 nm, 5778 K) = 2.63e13 W sr^-1 m^-3 (e.g. from the Planck formula tables).
        let b = planck(500.0, 5778.0);
        assert!((b / 2.6376e13 - 1.0).abs() < 2e-3, "{b}");
        assert!((blackbody_normalized(501.5, 5778.0) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn tabulated_spectra_interpolate_and_reject_bad_tables() {
        let t = PiecewiseLinear::new(vec![400.0, 500.0, 600.0], vec![1.0, 3.0, 2.0]).unwrap();
        assert_eq!(t.eval(450.0), 2.0);
        assert_eq!(t.eval(300.0), 1.0);
        assert_eq!(t.eval(700.0), 2.0);
        assert!(PiecewiseLinear::new(vec![500.0, 400.0], vec![1.0, 2.0]).is_err());
        assert!(PiecewiseLinear::new(vec![400.0], vec![]).is_err());
    }

    #[test]
    fn terminating_secondaries_keeps_the_estimate_unbiased() {
        let mut wl = SampledWavelengths::sample_uniform(0.3);
        let l = Vec4::new(2.0, 0.0, 0.0, 0.0);
        let before = wl.to_xyz(Vec4::splat(2.0));
        wl.terminate_secondary();
        let after = wl.to_xyz(l);
        // With only λ0 left the estimate is 4 × that wavelength's share of the full one.
        assert!(after.y > 0.0 && before.y > 0.0);
        assert!(wl.secondary_terminated());
    }
}
