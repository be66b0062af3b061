//! The sky: a uniform radiance, or the Preetham et al. (1999) analytic clear-sky distribution,
//! over the upper hemisphere, with the ASTM G173 diffuse spectrum.
//!
//! - **Uniform**: radiance L in every direction above the horizon. A horizontal plane receives
//!   E = π L, so the scene's diffuse horizontal irradiance `irradiance_w_m2` gives L = E/π.
//! - **Preetham** (Preetham, Shirley & Smits 1999, "A practical analytic model for daylight",
//!   SIGGRAPH, Appendix A.2): the luminance of a direction at zenith angle θ and angle γ from the
//!   sun is Perez et al.'s (1993) all-weather distribution
//!   ```text
//!   Y(θ, γ) = Y_z F(θ, γ)/F(0, θ_s),   F(θ, γ) = (1 + A e^{B/cos θ}) (1 + C e^{D γ} + E cos² γ)
//!   A = 0.1787 T − 1.4630,  B = −0.3554 T + 0.4275,  C = −0.0227 T + 5.3251,
//!   D = 0.1206 T − 2.5771,  E = −0.0670 T + 0.3703
//!   Y_z = (4.0453 T − 4.9710) tan χ − 0.2155 T + 2.4192 kcd/m²,  χ = (4/9 − T/120)(π − 2 θ_s)
//!   ```
//!   with T the turbidity (valid 1.7–10; 2 is a very clear sky, 10 a hazy one) and θ_s the sun's
//!   zenith angle. The paper's zenith chromaticity is implemented ([`preetham_zenith_chromaticity`])
//!   but not used: every direction has the G173 diffuse spectrum (no per-direction colour).
//!   **Normalisation**: with `irradiance_w_m2` given, the distribution is scaled so that the
//!   horizontal irradiance ∫ L cos θ dω is that value (the same energy as a uniform sky of the same
//!   key); without it, the absolute zenith luminance Y_z is used, turned into the renderer's
//!   photometric W/m² (the Y of the radiance, [`crate::illuminant`]) by 683 lm/W.
//!
//! The spectrum is [`super::solar::g173_diffuse`], normalised as every emission spectrum
//! ([`crate::illuminant`]).

use glam::Vec3;

use crate::illuminant;
use crate::spectrum::Spectrum;

/// The luminous efficacy of radiation at 555 nm, lm/W (turns kcd/m² into the renderer's W/(m² sr)).
pub const LUMINOUS_EFFICACY: f32 = 683.0;

/// The range of turbidity the Preetham fit covers.
pub const PREETHAM_TURBIDITY_RANGE: (f32, f32) = (1.7, 10.0);

/// Perez et al.'s distribution coefficients (A, B, C, D, E) of the luminance Y at turbidity `t`
/// (Preetham et al. 1999, Appendix A.2).
pub fn preetham_perez_luminance(t: f32) -> [f32; 5] {
    [
        0.1787 * t - 1.4630,
        -0.3554 * t + 0.4275,
        -0.0227 * t + 5.3251,
        0.1206 * t - 2.5771,
        -0.0670 * t + 0.3703,
    ]
}

/// Perez et al.'s F(θ, γ) for coefficients `c` at zenith-angle cosine `cos_theta` (> 0) and angle
/// `gamma` (radians) from the sun.
pub fn perez(c: &[f32; 5], cos_theta: f32, gamma: f32) -> f32 {
    let cos_g = gamma.cos();
    (1.0 + c[0] * (c[1] / cos_theta.max(1e-4)).exp()) * (1.0 + c[2] * (c[3] * gamma).exp() + c[4] * cos_g * cos_g)
}

/// The zenith luminance Y_z, kcd/m², at turbidity `t` and sun zenith angle `theta_s` (radians).
pub fn preetham_zenith_luminance(t: f32, theta_s: f32) -> f32 {
    let chi = (4.0 / 9.0 - t / 120.0) * (std::f32::consts::PI - 2.0 * theta_s);
    (4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192
}

/// The zenith chromaticity (x_z, y_z) at turbidity `t` and sun zenith angle `theta_s` (radians):
/// [T² T 1] M [θ_s³ θ_s² θ_s 1]ᵀ with the matrices of Preetham et al. (1999), Appendix A.2.
pub fn preetham_zenith_chromaticity(t: f32, theta_s: f32) -> (f32, f32) {
    const MX: [[f32; 4]; 3] = [
        [0.00166, -0.00375, 0.00209, 0.0],
        [-0.02903, 0.06377, -0.03202, 0.00394],
        [0.11693, -0.21196, 0.06052, 0.25886],
    ];
    const MY: [[f32; 4]; 3] = [
        [0.00275, -0.00610, 0.00317, 0.0],
        [-0.04214, 0.08970, -0.04153, 0.00516],
        [0.15346, -0.26756, 0.06670, 0.26688],
    ];
    let tv = [t * t, t, 1.0];
    let sv = [theta_s.powi(3), theta_s.powi(2), theta_s, 1.0];
    let form = |m: &[[f32; 4]; 3]| -> f32 {
        (0..3)
            .map(|i| tv[i] * (0..4).map(|j| m[i][j] * sv[j]).sum::<f32>())
            .sum()
    };
    (form(&MX), form(&MY))
}

/// The Preetham distribution of a sky.
#[derive(Clone, Debug)]
pub struct Preetham {
    /// Turbidity T.
    pub turbidity: f32,
    /// Unit direction toward the sun.
    pub to_sun: Vec3,
    /// Perez coefficients of the luminance.
    pub coefficients: [f32; 5],
    /// F(0, θ_s).
    pub zenith_f: f32,
}

impl Preetham {
    /// The distribution for turbidity `t` and the sun toward `to_sun` (z > 0).
    pub fn new(t: f32, to_sun: Vec3) -> Self {
        let coefficients = preetham_perez_luminance(t);
        let zenith_f = perez(&coefficients, 1.0, to_sun.z.clamp(-1.0, 1.0).acos());
        Self {
            turbidity: t,
            to_sun,
            coefficients,
            zenith_f,
        }
    }

    /// Y(ω)/Y_z toward unit `dir` (z > 0); 0 below the horizon.
    pub fn relative(&self, dir: Vec3) -> f32 {
        if dir.z <= 0.0 {
            return 0.0;
        }
        let gamma = dir.dot(self.to_sun).clamp(-1.0, 1.0).acos();
        perez(&self.coefficients, dir.z, gamma) / self.zenith_f
    }

    /// ∫ Y(ω)/Y_z cos θ dω over the upper hemisphere (midpoint quadrature, 256 × 512, f64).
    pub fn relative_horizontal_irradiance(&self) -> f64 {
        let (nt, np) = (256usize, 512usize);
        let mut sum = 0.0f64;
        for i in 0..nt {
            // Uniform in cos² θ: ∫ f cos θ dω = π ∫∫ f d(sin²θ) dφ/2π.
            let s2 = (i as f64 + 0.5) / nt as f64;
            let (st, ct) = (s2.sqrt(), (1.0 - s2).sqrt());
            for j in 0..np {
                let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / np as f64;
                let d = Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, ct as f32);
                sum += self.relative(d) as f64;
            }
        }
        std::f64::consts::PI * sum / (nt * np) as f64
    }
}

/// The sky.
#[derive(Clone, Debug)]
pub struct Sky {
    /// Radiance of the zenith (uniform: of every direction above the horizon), W/(m² sr).
    pub radiance: f32,
    /// Normalised spectrum.
    pub spectrum: Spectrum,
    /// The angular distribution; `None` is uniform.
    pub preetham: Option<Preetham>,
}

impl Sky {
    /// A uniform sky giving the horizontal diffuse irradiance `irradiance` W/m².
    pub fn uniform(irradiance: f32) -> Self {
        Self {
            radiance: irradiance / std::f32::consts::PI,
            spectrum: illuminant::normalized(super::solar::g173_diffuse()),
            preetham: None,
        }
    }

    /// A Preetham sky of turbidity `t` with the sun toward `to_sun`, giving the horizontal diffuse
    /// irradiance `irradiance` W/m², or (`None`) the paper's absolute zenith luminance.
    pub fn preetham(t: f32, to_sun: Vec3, irradiance: Option<f32>) -> Self {
        let p = Preetham::new(t, to_sun);
        let radiance = match irradiance {
            Some(e) => (e as f64 / p.relative_horizontal_irradiance()) as f32,
            None => {
                preetham_zenith_luminance(t, to_sun.z.clamp(-1.0, 1.0).acos()).max(0.0) * 1000.0 / LUMINOUS_EFFICACY
            }
        };
        Self {
            radiance,
            spectrum: illuminant::normalized(super::solar::g173_diffuse()),
            preetham: Some(p),
        }
    }

    /// No sky.
    pub fn dark() -> Self {
        Self {
            radiance: 0.0,
            spectrum: Spectrum::constant(1.0),
            preetham: None,
        }
    }

    /// The radiance toward unit `dir` (in the air, z > 0), W/(m² sr), times the spectrum.
    pub fn radiance_toward(&self, dir: Vec3) -> f32 {
        if dir.z <= 0.0 {
            return 0.0;
        }
        match &self.preetham {
            Some(p) => self.radiance * p.relative(dir),
            None => self.radiance,
        }
    }

    /// The horizontal irradiance above the water, W/m².
    pub fn horizontal_irradiance(&self) -> f64 {
        match &self.preetham {
            Some(p) => self.radiance as f64 * p.relative_horizontal_irradiance(),
            None => self.radiance as f64 * std::f64::consts::PI,
        }
    }
}
