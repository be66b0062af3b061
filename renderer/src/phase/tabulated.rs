//! Measured volume scattering functions β(θ) of Petzold 1972 ("Volume scattering functions for
//! selected ocean waters", SIO Ref. 72-78, Scripps Visibility Laboratory; 530 nm; 8 stations from
//! the clear Tongue of the Ocean to turbid San Diego Harbor), normalised to phase functions
//! p(θ) = β(θ)/b and tabulated in θ.
//!
//! Data: `renderer/data/petzold_1972_vsf.csv` (55 angles 0.1–180°, provenance in its header).
//! Construction, so that evaluation and sampling describe the *same* density:
//! - between the 55 measured angles β is interpolated log–log (power law) on 16 sub-steps;
//! - the density in θ, q(θ) = 2π sin θ β(θ)/b, is linear between these ~900 nodes;
//! - below 0.1°, where nothing is tabulated, q is constant and carries the report's own
//!   ∫₀^0.1° β dω (column `cum_0_0.1` of the header) — so p ∝ 1/sin θ there;
//! - the table is normalised by its own integral; that integral differs from the station's
//!   published b by < 0.5 % (tested), an independent check of the transcription.
//!
//! p(θ) = q(θ) / (2π sin θ) is both the value and the pdf per steradian; sampling inverts the
//! piecewise-quadratic CDF of q exactly (a quadratic per segment). Mean cosine and backscatter
//! fraction are exact sums over the segments.
//!
//! Station NUC 2200 (San Diego Harbor) has mean cosine 0.921 and B = 0.019 (the report's B/S) —
//! the "Petzold ≈ 0.92" turbid-harbour function; the clear AUTEC 8 station has 0.87.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::OnceLock;

use super::{PolarSample, ScatterAngle};

const PETZOLD_CSV: &str = include_str!("../../data/petzold_1972_vsf.csv");

/// Petzold's stations: CSV column name, total scattering b at 530 nm (1/m), ∫₀^0.1° β dω (1/m),
/// published backscatter fraction B/S (from the data file's header, which quotes the report).
pub const PETZOLD_STATIONS: [(&str, f64, f64, f64); 8] = [
    ("AUTEC_7", 0.117, 1.6989e-2, 0.025),
    ("AUTEC_8", 0.037, 1.2585e-3, 0.044),
    ("AUTEC_9", 0.043, 1.9133e-3, 0.038),
    ("HAOCE_5", 0.275, 3.6769e-2, 0.014),
    ("HAOCE_11", 0.219, 2.7506e-2, 0.013),
    ("NUC_2200", 1.583, 6.8519e-2, 0.019),
    ("NUC_2040", 1.824, 9.5452e-2, 0.020),
    ("NUC_2240", 1.205, 7.5934e-2, 0.018),
];

const SUBSTEPS: usize = 16;

/// The scene-file form: the station's name (`NUC_2200`, `nuc-2200`, ...).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PetzoldSpec {
    /// Petzold's station, e.g. `"NUC_2200"` (San Diego Harbor).
    pub station: String,
}

/// A tabulated phase function: density in θ piecewise linear between nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PetzoldSpec", into = "PetzoldSpec")]
pub struct TabulatedPhase {
    station: String,
    /// Node angles θ_i (rad), θ₀ = 0, strictly increasing to π.
    theta: Vec<f64>,
    /// q(θ_i) = 2π sin θ_i p(θ_i), per radian, normalised ∫ q dθ = 1. q₀ is the value on [0, θ₁].
    q: Vec<f64>,
    /// CDF at the nodes.
    cdf: Vec<f64>,
    /// ∫ q dθ before normalisation, times b (1/m): the table's own b.
    table_b: f64,
    mean_cosine: f64,
    backscatter: f64,
}

impl From<TabulatedPhase> for PetzoldSpec {
    fn from(t: TabulatedPhase) -> Self {
        Self { station: t.station }
    }
}

impl TryFrom<PetzoldSpec> for TabulatedPhase {
    type Error = super::PhaseError;
    fn try_from(s: PetzoldSpec) -> Result<Self, super::PhaseError> {
        Self::petzold(&s.station)
    }
}

fn columns() -> &'static (Vec<String>, Vec<Vec<f64>>) {
    static C: OnceLock<(Vec<String>, Vec<Vec<f64>>)> = OnceLock::new();
    C.get_or_init(|| {
        let header = PETZOLD_CSV
            .lines()
            .find(|l| !l.starts_with('#'))
            .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
            .unwrap_or_default();
        (header, crate::tables::rows(PETZOLD_CSV).collect())
    })
}

impl TabulatedPhase {
    /// Petzold's measured VSF of `station` (one of [`PETZOLD_STATIONS`], case and `-`/`_` ignored).
    pub fn petzold(station: &str) -> Result<Self, super::PhaseError> {
        let key = station.to_ascii_uppercase().replace('-', "_");
        let Some(&(name, _, cum0, _)) = PETZOLD_STATIONS.iter().find(|s| s.0 == key) else {
            return Err(super::PhaseError::UnknownStation {
                station: station.to_string(),
                known: PETZOLD_STATIONS.map(|s| s.0).join(", "),
            });
        };
        let (header, rows) = columns();
        let col = header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| super::PhaseError::MissingColumn(name.to_string()))?;
        let angles: Vec<f64> = rows.iter().map(|r| r[0].to_radians()).collect();
        let beta: Vec<f64> = rows.iter().map(|r| r[col]).collect();
        Ok(Self::from_vsf(name, &angles, &beta, cum0))
    }

    /// Builds the table from β(θ) at `angles` (rad, increasing, from > 0 to π) and the forward
    /// part ∫₀^{θ₀} β dω.
    fn from_vsf(name: &str, angles: &[f64], beta: &[f64], forward: f64) -> Self {
        let mut theta = vec![0.0];
        let mut q = vec![forward / angles[0]];
        let mut push = |t: f64, bt: f64| {
            theta.push(t);
            q.push(2.0 * PI * t.sin() * bt);
        };
        for i in 0..angles.len() - 1 {
            let (t0, t1) = (angles[i], angles[i + 1]);
            let k = (beta[i + 1] / beta[i]).ln() / (t1 / t0).ln();
            for j in 0..SUBSTEPS {
                let t = t0 * (t1 / t0).powf(j as f64 / SUBSTEPS as f64);
                push(t, beta[i] * (t / t0).powf(k));
            }
        }
        push(angles[angles.len() - 1], beta[beta.len() - 1]);
        // The first segment [0, θ₁] is flat at q₀; the rest are linear.
        let mut cdf = vec![0.0; theta.len()];
        cdf[1] = q[0] * theta[1];
        for i in 1..theta.len() - 1 {
            cdf[i + 1] = cdf[i] + 0.5 * (q[i] + q[i + 1]) * (theta[i + 1] - theta[i]);
        }
        let total = cdf[cdf.len() - 1];
        for (qi, ci) in q.iter_mut().zip(cdf.iter_mut()) {
            *qi /= total;
            *ci /= total;
        }
        let mut t = Self {
            station: name.to_string(),
            theta,
            q,
            cdf,
            table_b: total,
            mean_cosine: 0.0,
            backscatter: 0.0,
        };
        t.mean_cosine = t.exact_moment(f64::cos);
        t.backscatter = t.exact_moment(|x| if x > 0.5 * PI { 1.0 } else { 0.0 });
        t
    }

    /// ∫ f(θ) q(θ) dθ over the table by 32-point midpoint sums per segment (f smooth or a step at
    /// a node).
    fn exact_moment(&self, f: impl Fn(f64) -> f64) -> f64 {
        let mut acc = 0.0;
        for i in 0..self.theta.len() - 1 {
            let (t0, t1) = (self.theta[i], self.theta[i + 1]);
            let m = 32;
            for j in 0..m {
                let t = t0 + (t1 - t0) * (j as f64 + 0.5) / m as f64;
                acc += f(t) * self.q_at(i, t) * (t1 - t0) / m as f64;
            }
        }
        acc
    }

    #[inline]
    fn q_at(&self, i: usize, t: f64) -> f64 {
        if i == 0 {
            return self.q[0];
        }
        let (t0, t1) = (self.theta[i], self.theta[i + 1]);
        let w = (t - t0) / (t1 - t0);
        self.q[i] * (1.0 - w) + self.q[i + 1] * w
    }

    /// The station's name.
    pub fn station(&self) -> &str {
        &self.station
    }

    /// ∫ β dω of the table (1/m), to compare with the station's published b.
    pub fn table_scattering_coefficient(&self) -> f64 {
        self.table_b
    }

    /// Mean cosine ⟨cos θ⟩ of the tabulated density.
    pub fn mean_cosine(&self) -> f32 {
        self.mean_cosine as f32
    }

    /// Backscatter fraction ∫_{θ>π/2} p dω of the tabulated density.
    pub fn backscatter_fraction(&self) -> f32 {
        self.backscatter as f32
    }

    /// p per steradian at angle `a`.
    #[inline]
    pub fn eval(&self, a: ScatterAngle) -> f32 {
        let s = (a.sin2_half as f64).clamp(0.0, 1.0);
        let t = (2.0 * s.sqrt().asin()).min(PI);
        let i = (self.theta.partition_point(|&x| x <= t).max(1) - 1).min(self.theta.len() - 2);
        let sin = (2.0 * (s * (1.0 - s)).sqrt()).max(1e-12);
        (self.q_at(i, t).max(0.0) / (2.0 * PI * sin)) as f32
    }

    /// Samples θ exactly from the piecewise-linear q.
    #[inline]
    pub fn sample_polar(&self, u: f32) -> PolarSample {
        let u = u as f64;
        let i = (self.cdf.partition_point(|&c| c <= u).max(1) - 1).min(self.theta.len() - 2);
        let (t0, t1) = (self.theta[i], self.theta[i + 1]);
        let h = t1 - t0;
        let r = u - self.cdf[i];
        let t = if i == 0 {
            r / self.q[0]
        } else {
            // ∫₀^x (q_i + k x') dx' = r with k = (q_{i+1} − q_i)/h: x = 2r / (q_i + √(q_i² + 2kr)).
            let (qa, k) = (self.q[i], (self.q[i + 1] - self.q[i]) / h);
            let disc = (qa * qa + 2.0 * k * r).max(0.0);
            2.0 * r / (qa + disc.sqrt()).max(1e-300)
        };
        let theta = (t0 + t.clamp(0.0, h)).min(PI);
        PolarSample {
            cos: theta.cos() as f32,
            sin: theta.sin() as f32,
        }
    }
}
