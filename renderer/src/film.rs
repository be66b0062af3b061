//! The film: per-pixel accumulation of the ground-truth layers and their conversion to the
//! frame's channels (the frame contract of docs/contracts.md).
//!
//! Spectral estimates are turned into CIE XYZ per sample ([`SampledWavelengths::to_xyz`]) and to
//! linear sRGB per pixel — or, with a sensor's measured sensitivities, into that camera's raw RGB
//! ([`SpectralResponse`]). Channels: `R,G,B` = I = D + B; `direct.*` = D; `backscatter.*` = B;
//! `clean.*` = J; `transmission.*` = D/J per channel (the effective wideband transmittance;
//! where J ≈ 0, the transmittance of an equal-energy spectrum, with D set to J·t and the rest
//! of it counted in B, so that D = J·t holds everywhere); `albedo.*`; `normal.X,Y,Z`;
//! `Z` = range along the camera ray to the first surface (∞ where none). Albedo, normal and
//! range are those of the ray through the pixel centre, so they are exact, not blended.

use glam::{Vec3, Vec4};
use turbid_core::Image;
use turbid_core::color::xyz_to_linear_srgb;

use crate::integrator::{CameraSample, FirstHit};
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN, SampledSpectrum, SampledWavelengths};

/// How spectra become the image's three channels.
#[derive(Clone, Debug)]
pub enum SpectralResponse {
    /// The CIE 1931 2° observer, then XYZ → linear sRGB: the channels are linear sRGB.
    Cie1931,
    /// A camera's measured raw sensitivities s_c(λ), tabulated at 1 nm over the rendered range
    /// and scaled so that a constant spectrum of 1 gives G = 1: the channels are camera raw RGB.
    Camera(Vec<Vec3>),
}

impl SpectralResponse {
    /// The response for a sensor's sensitivity setting.
    pub fn from_sensitivity(s: &turbid_core::sensor::SpectralSensitivity) -> Result<Self, turbid_core::CoreError> {
        use turbid_core::sensor::{SensitivityCurves, SpectralSensitivity};
        match s {
            SpectralSensitivity::Cie1931 => Ok(Self::Cie1931),
            SpectralSensitivity::Measured { camera } => {
                let curves = SensitivityCurves::measured(*camera)?;
                let n = (LAMBDA_MAX - LAMBDA_MIN) as usize + 1;
                let table: Vec<Vec3> = (0..n)
                    .map(|i| Vec3::from_array(curves.at((LAMBDA_MIN + i as f32) as f64).map(|v| v as f32)))
                    .collect();
                // Trapezoidal ∫ s_g dλ over the range.
                let g: f32 = table.iter().map(|v| v.y).sum::<f32>() - 0.5 * (table[0].y + table[n - 1].y);
                Ok(Self::Camera(table.into_iter().map(|v| v / g).collect()))
            }
        }
    }

    /// The three-channel estimate of a radiance sampled at `wl`: (1/4) Σᵢ w(λᵢ) L(λᵢ) / pᵢ, with w
    /// the CIE functions (normalised by ∫ȳ) or the camera's normalised sensitivities.
    #[inline]
    pub fn estimate(&self, wl: &SampledWavelengths, radiance: SampledSpectrum) -> Vec3 {
        match self {
            SpectralResponse::Cie1931 => wl.to_xyz(radiance),
            SpectralResponse::Camera(table) => {
                let mut v = Vec3::ZERO;
                for i in 0..4 {
                    let p = wl.pdf[i];
                    if p > 0.0 {
                        let x = (wl.lambda[i] - LAMBDA_MIN).clamp(0.0, (table.len() - 1) as f32);
                        let k = (x as usize).min(table.len() - 2);
                        let f = x - k as f32;
                        v += table[k].lerp(table[k + 1], f) * (radiance[i] / p);
                    }
                }
                v / 4.0
            }
        }
    }

    /// The weights of the three-channel estimate at `wl`: `estimate(wl, L)` = (wₓ·L, w_y·L, w_z·L)
    /// with wᶜᵢ = w_c(λᵢ) / (4 pᵢ) (0 for a terminated wavelength). Looked up once per camera
    /// sample and applied to all its layers.
    #[inline]
    pub fn weights(&self, wl: &SampledWavelengths) -> [Vec4; 3] {
        let mut w = [Vec3::ZERO; 4];
        match self {
            SpectralResponse::Cie1931 => {
                let norm = 1.0 / (4.0 * crate::cie::y_integral());
                for (i, wi) in w.iter_mut().enumerate() {
                    let p = wl.pdf[i];
                    if p > 0.0 {
                        *wi = crate::cie::xyz_bar(wl.lambda[i]) * (norm / p);
                    }
                }
            }
            SpectralResponse::Camera(table) => {
                for (i, wi) in w.iter_mut().enumerate() {
                    let p = wl.pdf[i];
                    if p > 0.0 {
                        let x = (wl.lambda[i] - LAMBDA_MIN).clamp(0.0, (table.len() - 1) as f32);
                        let k = (x as usize).min(table.len() - 2);
                        let f = x - k as f32;
                        *wi = table[k].lerp(table[k + 1], f) * (0.25 / p);
                    }
                }
            }
        }
        [
            Vec4::new(w[0].x, w[1].x, w[2].x, w[3].x),
            Vec4::new(w[0].y, w[1].y, w[2].y, w[3].y),
            Vec4::new(w[0].z, w[1].z, w[2].z, w[3].z),
        ]
    }

    /// The response per nm at `lambda`: [`Self::estimate`] is the Monte Carlo estimate of
    /// ∫ at(λ) L(λ) dλ.
    pub fn at(&self, lambda: f32) -> Vec3 {
        match self {
            SpectralResponse::Cie1931 => crate::cie::xyz_bar(lambda) / crate::cie::y_integral(),
            SpectralResponse::Camera(table) => {
                let x = (lambda - LAMBDA_MIN).clamp(0.0, (table.len() - 1) as f32);
                let k = (x as usize).min(table.len() - 2);
                table[k].lerp(table[k + 1], x - k as f32)
            }
        }
    }

    /// The accumulated estimate → the image's channels.
    #[inline]
    pub fn to_rgb(&self, v: Vec3) -> Vec3 {
        match self {
            SpectralResponse::Cie1931 => xyz_to_linear_srgb(v),
            SpectralResponse::Camera(_) => v,
        }
    }
}

/// One pixel's running sums.
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelAccumulator {
    direct: Vec3,
    backscatter: Vec3,
    clean: Vec3,
    transmittance: Vec3,
    white: Vec3,
    samples: u32,
    /// Sums of the photon estimates ([`crate::integrator::photon`]) and how many were added.
    photon_direct: Vec3,
    photon_backscatter: Vec3,
    photon_clean: Vec3,
    gathers: u32,
    centre: Option<FirstHit>,
    centre_missed: bool,
}

/// A finished pixel in the response's channels (linear sRGB by default).
#[derive(Clone, Copy, Debug)]
pub struct PixelValue {
    /// D.
    pub direct: Vec3,
    /// B.
    pub backscatter: Vec3,
    /// J.
    pub clean: Vec3,
    /// D/J per channel.
    pub transmission: Vec3,
    /// Reflectance of the surface at the pixel centre.
    pub albedo: Vec3,
    /// Shading normal at the pixel centre.
    pub normal: Vec3,
    /// Range at the pixel centre, metres (∞ where none).
    pub range: f32,
}

impl PixelAccumulator {
    /// Adds one camera sample.
    #[inline]
    pub fn add(&mut self, response: &SpectralResponse, wl: &SampledWavelengths, s: &CameraSample) {
        let [wx, wy, wz] = response.weights(wl);
        let est = |l: SampledSpectrum| Vec3::new(wx.dot(l), wy.dot(l), wz.dot(l));
        self.direct += est(s.direct);
        self.backscatter += est(s.backscatter);
        self.clean += est(s.clean);
        self.transmittance += est(s.transmittance);
        self.white += Vec3::new(wx.element_sum(), wy.element_sum(), wz.element_sum());
        self.samples += 1;
        if let Some(p) = &s.photons {
            self.photon_direct += p.direct;
            self.photon_backscatter += p.backscatter;
            self.photon_clean += p.clean;
            self.gathers += 1;
        }
    }

    /// How many samples were added.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The sums of this and `other` (the same pixel's other samples), with this one's centre.
    pub fn merged(&self, other: &PixelAccumulator) -> PixelAccumulator {
        PixelAccumulator {
            direct: self.direct + other.direct,
            backscatter: self.backscatter + other.backscatter,
            clean: self.clean + other.clean,
            transmittance: self.transmittance + other.transmittance,
            white: self.white + other.white,
            samples: self.samples + other.samples,
            photon_direct: self.photon_direct + other.photon_direct,
            photon_backscatter: self.photon_backscatter + other.photon_backscatter,
            photon_clean: self.photon_clean + other.photon_clean,
            gathers: self.gathers + other.gathers,
            ..*self
        }
    }

    /// Records the first surface of the pixel-centre ray.
    pub fn set_centre(&mut self, hit: Option<FirstHit>) {
        self.centre = hit;
        self.centre_missed = hit.is_none();
    }

    /// The pixel's layers in the response's channels.
    pub fn finish(&self, response: &SpectralResponse) -> PixelValue {
        let n = self.samples.max(1) as f32;
        let rgb = |v: Vec3| response.to_rgb(v / n);
        // The photon estimates are the mean over the samples that gathered one.
        let g = n / self.gathers.max(1) as f32;
        let (mut d, mut b, j) = (
            rgb(self.direct + self.photon_direct * g),
            rgb(self.backscatter + self.photon_backscatter * g),
            rgb(self.clean + self.photon_clean * g),
        );
        let t_eq = rgb(self.transmittance) / rgb(self.white);
        // D/J per channel where J carries signal in that channel, of either sign (a channel of
        // an out-of-gamut colour is negative), so that D = J·t holds; where it does not (J = 0,
        // or a channel near zero) the equal-energy transmittance.
        let floor = 1e-3 * j.max_element().max(0.0) + 1e-12;
        let ratio = |d: f32, j: f32, eq: f32| if j.abs() > floor { d / j } else { eq };
        let transmission = Vec3::new(
            ratio(d.x, j.x, t_eq.x),
            ratio(d.y, j.y, t_eq.y),
            ratio(d.z, j.z, t_eq.z),
        );
        // Where t is the equal-energy transmittance, D's part that J·t does not explain is noise
        // (samples of opposite sign cancelling in J); it moves to B, so that D = J·t and
        // I = D + B hold in every channel and inverting the formation model gives J back.
        for c in 0..3 {
            if j[c].abs() <= floor {
                let explained = j[c] * transmission[c];
                b[c] += d[c] - explained;
                d[c] = explained;
            }
        }
        let (albedo, normal, range) = match self.centre {
            Some(h) => (h.albedo, h.normal, h.range),
            None => (Vec3::ZERO, Vec3::ZERO, f32::INFINITY),
        };
        PixelValue {
            direct: d,
            backscatter: b,
            clean: j,
            transmission,
            albedo,
            normal,
            range,
        }
    }
}

/// The channel names of a rendered frame, in the order [`frame_image`] fills them.
pub const FRAME_CHANNELS: [&str; 22] = [
    "R",
    "G",
    "B",
    "direct.R",
    "direct.G",
    "direct.B",
    "backscatter.R",
    "backscatter.G",
    "backscatter.B",
    "clean.R",
    "clean.G",
    "clean.B",
    "transmission.R",
    "transmission.G",
    "transmission.B",
    "albedo.R",
    "albedo.G",
    "albedo.B",
    "normal.X",
    "normal.Y",
    "normal.Z",
    "Z",
];

/// Lays finished pixels (row-major) out as the frame's channels.
pub fn frame_image(width: usize, height: usize, pixels: &[PixelValue]) -> Image {
    let mut img = Image::new(width, height, &FRAME_CHANNELS);
    for (i, p) in pixels.iter().enumerate() {
        let (x, y) = (i % width, i / width);
        // I = D + B per channel, summed in f32 exactly as stored.
        let i_rgb = p.direct + p.backscatter;
        let values = [
            i_rgb.x,
            i_rgb.y,
            i_rgb.z,
            p.direct.x,
            p.direct.y,
            p.direct.z,
            p.backscatter.x,
            p.backscatter.y,
            p.backscatter.z,
            p.clean.x,
            p.clean.y,
            p.clean.z,
            p.transmission.x,
            p.transmission.y,
            p.transmission.z,
            p.albedo.x,
            p.albedo.y,
            p.albedo.z,
            p.normal.x,
            p.normal.y,
            p.normal.z,
            p.range,
        ];
        for (c, v) in values.into_iter().enumerate() {
            img.set(x, y, c, v);
        }
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_sample_weights_give_the_same_estimate_as_the_response() {
        // The film applies weights looked up once per sample; they must reproduce `estimate` (the
        // per-wavelength sum) for the CIE observer and a measured camera, with and without
        // terminated secondary wavelengths, to float rounding.
        let camera = (0..341).map(|i| Vec3::new(1.0, 0.5, i as f32 / 341.0)).collect();
        let responses = [SpectralResponse::Cie1931, SpectralResponse::Camera(camera)];
        let l = Vec4::new(0.3, 1.7, 0.0, 2.5);
        for r in &responses {
            for u in [0.0f32, 0.37, 0.99] {
                let mut wl = SampledWavelengths::sample_uniform(u);
                for terminate in [false, true] {
                    if terminate {
                        wl.terminate_secondary();
                    }
                    let [wx, wy, wz] = r.weights(&wl);
                    let fast = Vec3::new(wx.dot(l), wy.dot(l), wz.dot(l));
                    let slow = r.estimate(&wl, l);
                    assert!(
                        (fast - slow).abs().max_element() <= 1e-6 * slow.abs().max_element(),
                        "{fast} {slow}"
                    );
                }
            }
        }
    }
}
