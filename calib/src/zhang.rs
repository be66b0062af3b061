//! Zhang's method for planar targets (Z. Zhang, "A flexible new technique for camera
//! calibration", IEEE TPAMI 22(11), 2000), followed by a full Levenberg–Marquardt bundle.
//!
//! 1. **Homographies** H (target plane → pixels) per view by the normalised DLT (Hartley 1997):
//!    each correspondence gives two rows of A h = 0; h is the eigenvector of AᵀA of least
//!    eigenvalue, in coordinates normalised to zero mean and unit RMS distance.
//! 2. **Closed-form intrinsics**: with B = K⁻ᵀK⁻¹ (symmetric, 6 unknowns b), the orthonormality
//!    of r₁, r₂ gives h₁ᵀBh₂ = 0 and h₁ᵀBh₁ = h₂ᵀBh₂, i.e. v₁₂ᵀb = 0, (v₁₁ − v₂₂)ᵀb = 0 per view
//!    (Zhang eq. 8); b is the least eigenvector of VᵀV and K follows from Zhang's Appendix B
//!    (skew γ is estimated there and then dropped: Turbid's intrinsics have none).
//! 3. **Extrinsics**: r₁ = λK⁻¹h₁, r₂ = λK⁻¹h₂, r₃ = r₁ × r₂, t = λK⁻¹h₃, λ = 1/‖K⁻¹h₁‖,
//!    R made orthonormal by SVD (Zhang Appendix C), λ's sign chosen so that t_z > 0.
//! 4. **Linear radial distortion** (Zhang §3.3, eq. 13): with (u, v) the ideal pixel and (x, y)
//!    the ideal normalised point, r² = x² + y²,
//!    `[(u − u₀) r², (u − u₀) r⁴; (v − v₀) r², (v − v₀) r⁴] [k₁; k₂] = [ŭ − u; v̆ − v]`.
//! 5. **Bundle** over fx, fy, cx, cy, the Brown–Conrady coefficients and all poses
//!    ([`crate::bundle::refine`]), with standard errors.
//!
//! Pixel coordinates are Turbid's (the top-left corner of the image is (0, 0), pixel centres at half-integers).

use glam::{DMat3, DVec2, DVec3};
use nalgebra::{DMatrix, Matrix3, SymmetricEigen};
use turbid_core::camera::{BrownConrady, Camera, Housing, Intrinsics, Lens, Shutter};

use crate::bundle::{self, Calibration, Model};
use crate::{BoardPose, CalibError, View};

const METHOD: &str = "Zhang";

/// A 3×3 homography, row-major (nalgebra).
pub type Homography = Matrix3<f64>;

/// A similarity that moves points to zero mean and RMS distance √2 (Hartley normalisation).
fn normalisation(points: impl Iterator<Item = DVec2> + Clone) -> Matrix3<f64> {
    let n = points.clone().count().max(1) as f64;
    let mean = points.clone().fold(DVec2::ZERO, |a, p| a + p) / n;
    let rms = (points.map(|p| (p - mean).length_squared()).sum::<f64>() / n).sqrt();
    let s = if rms > 0.0 { std::f64::consts::SQRT_2 / rms } else { 1.0 };
    Matrix3::new(s, 0.0, -s * mean.x, 0.0, s, -s * mean.y, 0.0, 0.0, 1.0)
}

fn apply(h: &Matrix3<f64>, p: DVec2) -> DVec2 {
    let w = h[(2, 0)] * p.x + h[(2, 1)] * p.y + h[(2, 2)];
    DVec2::new(
        (h[(0, 0)] * p.x + h[(0, 1)] * p.y + h[(0, 2)]) / w,
        (h[(1, 0)] * p.x + h[(1, 1)] * p.y + h[(1, 2)]) / w,
    )
}

/// The eigenvector of the least eigenvalue of a symmetric matrix.
fn least_eigenvector(m: DMatrix<f64>) -> nalgebra::DVector<f64> {
    let eig = SymmetricEigen::new(m);
    let i = eig.eigenvalues.imin();
    eig.eigenvectors.column(i).into_owned()
}

/// The homography from target-plane points (X, Y) to image points by the normalised DLT.
/// Needs ≥ 4 points, no three of them collinear in practice.
pub fn homography(plane: &[DVec2], image: &[DVec2]) -> Result<Homography, CalibError> {
    if plane.len() != image.len() {
        return Err(CalibError::InvalidInput("homography: mismatched point counts".into()));
    }
    if plane.len() < 4 {
        return Err(CalibError::TooFewPoints {
            method: "homography",
            got: plane.len(),
            need: 4,
        });
    }
    let tp = normalisation(plane.iter().copied());
    let ti = normalisation(image.iter().copied());
    let mut ata = DMatrix::<f64>::zeros(9, 9);
    for (p, q) in plane.iter().zip(image) {
        let a = apply(&tp, *p);
        let b = apply(&ti, *q);
        let r1 = [-a.x, -a.y, -1.0, 0.0, 0.0, 0.0, b.x * a.x, b.x * a.y, b.x];
        let r2 = [0.0, 0.0, 0.0, -a.x, -a.y, -1.0, b.y * a.x, b.y * a.y, b.y];
        for i in 0..9 {
            for j in 0..9 {
                ata[(i, j)] += r1[i] * r1[j] + r2[i] * r2[j];
            }
        }
    }
    let eig = SymmetricEigen::new(ata);
    let mut order: Vec<usize> = (0..9).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    // A rank below 8 means the points do not determine a homography (collinear points).
    if eig.eigenvalues[order[1]] <= 1e-12 * eig.eigenvalues[order[8]] {
        return Err(CalibError::Degenerate {
            method: "homography",
            reason: "the points are (nearly) collinear".into(),
        });
    }
    let h = eig.eigenvectors.column(order[0]);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let ti_inv = ti.try_inverse().ok_or_else(|| CalibError::Degenerate {
        method: "homography",
        reason: "the image points coincide".into(),
    })?;
    let mut hm = ti_inv * hn * tp;
    let s = hm[(2, 2)];
    if s.abs() > 1e-300 {
        hm /= s;
    }
    Ok(hm)
}

/// Checks the views of a planar method: each on Z = 0, enough points, enough views.
pub(crate) fn check_planar_views(method: &'static str, views: &[View], min_views: usize) -> Result<(), CalibError> {
    if views.len() < min_views {
        return Err(CalibError::TooFewViews {
            method,
            got: views.len(),
            need: min_views,
        });
    }
    for (i, v) in views.iter().enumerate() {
        v.validate(i)?;
        if v.len() < 4 {
            return Err(CalibError::TooFewPoints {
                method,
                got: v.len(),
                need: 4,
            });
        }
        let scale = v
            .object_points
            .iter()
            .map(|p| p.length())
            .fold(0.0, f64::max)
            .max(1e-12);
        if v.object_points.iter().any(|p| p.z.abs() > 1e-9 * scale) {
            return Err(CalibError::NotPlanar { method, view: i });
        }
    }
    Ok(())
}

/// The homography of every view.
pub fn view_homographies(views: &[View]) -> Result<Vec<Homography>, CalibError> {
    views
        .iter()
        .map(|v| {
            let plane: Vec<DVec2> = v.object_points.iter().map(|p| p.truncate()).collect();
            homography(&plane, &v.image_points)
        })
        .collect()
}

fn v_ij(h: &Homography, i: usize, j: usize) -> [f64; 6] {
    let (hi, hj) = (h.column(i), h.column(j));
    [
        hi[0] * hj[0],
        hi[0] * hj[1] + hi[1] * hj[0],
        hi[1] * hj[1],
        hi[2] * hj[0] + hi[0] * hj[2],
        hi[2] * hj[1] + hi[1] * hj[2],
        hi[2] * hj[2],
    ]
}

/// Zhang's closed-form intrinsics from ≥ 3 homographies (Appendix B), skew dropped.
pub fn closed_form_intrinsics(homographies: &[Homography]) -> Result<Intrinsics, CalibError> {
    if homographies.len() < 3 {
        return Err(CalibError::TooFewViews {
            method: METHOD,
            got: homographies.len(),
            need: 3,
        });
    }
    // Condition B by working in pixels scaled to about unity: H' = N H, K' = N K.
    let mut scale = 0.0;
    for h in homographies {
        scale += (h[(0, 2)] / h[(2, 2)]).abs() + (h[(1, 2)] / h[(2, 2)]).abs();
    }
    let s = 1.0 / (scale / homographies.len() as f64).max(1e-12);
    let n = Matrix3::new(s, 0.0, 0.0, 0.0, s, 0.0, 0.0, 0.0, 1.0);
    let mut vtv = DMatrix::<f64>::zeros(6, 6);
    for h in homographies {
        let hn = n * h;
        let hn = hn / hn.norm();
        let a = v_ij(&hn, 0, 1);
        let b11 = v_ij(&hn, 0, 0);
        let b22 = v_ij(&hn, 1, 1);
        let c: Vec<f64> = b11.iter().zip(&b22).map(|(x, y)| x - y).collect();
        for i in 0..6 {
            for j in 0..6 {
                vtv[(i, j)] += a[i] * a[j] + c[i] * c[j];
            }
        }
    }
    let b = least_eigenvector(vtv);
    let (b11, b12, b22, b13, b23, b33) = (b[0], b[1], b[2], b[3], b[4], b[5]);
    let degenerate = |reason: &str| CalibError::Degenerate {
        method: METHOD,
        reason: reason.to_string(),
    };
    let den = b11 * b22 - b12 * b12;
    if den.abs() < 1e-300 || b11.abs() < 1e-300 {
        return Err(degenerate(
            "the views do not determine the intrinsics (parallel target planes?)",
        ));
    }
    let v0 = (b12 * b13 - b11 * b23) / den;
    let lambda = b33 - (b13 * b13 + v0 * (b12 * b13 - b11 * b23)) / b11;
    let alpha2 = lambda / b11;
    let beta2 = lambda * b11 / den;
    if !(alpha2 > 0.0 && beta2 > 0.0) {
        return Err(degenerate(
            "the closed-form intrinsics are imaginary (parallel target planes or bad points)",
        ));
    }
    let alpha = alpha2.sqrt();
    let beta = beta2.sqrt();
    let gamma = -b12 * alpha * alpha * beta / lambda;
    let u0 = gamma * v0 / beta - b13 * alpha * alpha / lambda;
    let k = Intrinsics {
        fx: alpha / s,
        fy: beta / s,
        cx: u0 / s,
        cy: v0 / s,
    };
    if !(k.fx.is_finite() && k.fy.is_finite() && k.cx.is_finite() && k.cy.is_finite()) {
        return Err(degenerate("non-finite intrinsics"));
    }
    Ok(k)
}

/// The pose of a target plane from its homography and the intrinsics (Zhang §3.1, App. C).
pub fn pose_from_homography(k: &Intrinsics, h: &Homography) -> Result<BoardPose, CalibError> {
    let kinv = Matrix3::new(
        1.0 / k.fx,
        0.0,
        -k.cx / k.fx,
        0.0,
        1.0 / k.fy,
        -k.cy / k.fy,
        0.0,
        0.0,
        1.0,
    );
    let m = kinv * h;
    let (c1, c2, c3) = (m.column(0), m.column(1), m.column(2));
    let norm = c1.norm();
    if !(norm > 0.0) {
        return Err(CalibError::Degenerate {
            method: METHOD,
            reason: "a homography has a zero column".into(),
        });
    }
    let mut lambda = 1.0 / norm;
    if c3[2] * lambda < 0.0 {
        lambda = -lambda;
    }
    let r1 = c1 * lambda;
    let r2 = c2 * lambda;
    let r3 = r1.cross(&r2);
    let t = c3 * lambda;
    let q = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = q.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Err(CalibError::Degenerate {
            method: METHOD,
            reason: "SVD failed".into(),
        });
    };
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        r = -r;
    }
    let rm = DMat3::from_cols_array(&[
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]);
    Ok(BoardPose::from_matrix(rm, DVec3::new(t[0], t[1], t[2])))
}

/// Zhang's linear estimate of k₁, k₂ (§3.3) from ideal projections.
pub fn linear_radial(k: &Intrinsics, poses: &[BoardPose], views: &[View]) -> (f64, f64) {
    let mut ata = nalgebra::Matrix2::<f64>::zeros();
    let mut atb = nalgebra::Vector2::<f64>::zeros();
    for (pose, view) in poses.iter().zip(views) {
        for (p, obs) in view.object_points.iter().zip(&view.image_points) {
            let pc = pose.transform_point(*p);
            if !(pc.z > 0.0) {
                continue;
            }
            let x = DVec2::new(pc.x / pc.z, pc.y / pc.z);
            let r2 = x.length_squared();
            let u = DVec2::new(k.fx * x.x + k.cx, k.fy * x.y + k.cy);
            let du = u.x - k.cx;
            let dv = u.y - k.cy;
            let rows = [
                ([du * r2, du * r2 * r2], obs.x - u.x),
                ([dv * r2, dv * r2 * r2], obs.y - u.y),
            ];
            for (a, b) in rows {
                let a = nalgebra::Vector2::new(a[0], a[1]);
                ata += a * a.transpose();
                atb += a * b;
            }
        }
    }
    match ata.try_inverse() {
        Some(inv) => {
            let k = inv * atb;
            (k[0], k[1])
        }
        None => (0.0, 0.0),
    }
}

/// Zhang's initial estimate: closed-form intrinsics, poses and linear k₁, k₂.
pub fn initial_estimate(views: &[View], width: u32, height: u32) -> Result<(Camera, Vec<BoardPose>), CalibError> {
    check_planar_views(METHOD, views, 3)?;
    let hs = view_homographies(views)?;
    let k = closed_form_intrinsics(&hs)?;
    let poses = hs
        .iter()
        .map(|h| pose_from_homography(&k, h))
        .collect::<Result<Vec<_>, _>>()?;
    let (k1, k2) = linear_radial(&k, &poses, views);
    let camera = Camera {
        width,
        height,
        intrinsics: k,
        lens: Lens::BrownConrady(BrownConrady::new(k1, k2, 0.0, 0.0, 0.0)),
        housing: Housing::None,
        shutter: Shutter::default(),
    };
    Ok((camera, poses))
}

/// Zhang's method + LM bundle: calibrates a camera without housing from ≥ 3 views of a planar
/// target (points on Z = 0). `model` is [`Model::Pinhole`], [`Model::BrownConrady`] or
/// [`Model::BrownConradyNoK3`].
pub fn calibrate(views: &[View], width: u32, height: u32, model: Model) -> Result<Calibration, CalibError> {
    if !matches!(model, Model::Pinhole | Model::BrownConrady | Model::BrownConradyNoK3) {
        return Err(CalibError::InvalidInput(format!(
            "Zhang's method estimates a pinhole or Brown–Conrady camera, not {model:?}"
        )));
    }
    if width == 0 || height == 0 {
        return Err(CalibError::InvalidInput(format!("image size {width}x{height}")));
    }
    let (mut camera, poses) = initial_estimate(views, width, height)?;
    if model == Model::Pinhole {
        camera.lens = Lens::Pinhole;
    }
    // The linear k₁, k₂ can be far off when distortion is small and noise large; start the
    // bundle from whichever of (linear, zero) distortion reprojects better.
    if model != Model::Pinhole {
        let zero = camera.clone().with_lens(Lens::Pinhole);
        let cost = |c: &Camera| -> f64 {
            poses
                .iter()
                .zip(views)
                .map(|(p, v)| {
                    bundle::view_residuals(c, p, v, 550.0)
                        .map(|r| r.iter().map(|e| e.length_squared()).sum::<f64>())
                        .unwrap_or(f64::INFINITY)
                })
                .sum()
        };
        if cost(&zero) < cost(&camera) {
            camera.lens = Lens::BrownConrady(BrownConrady::default());
        }
    }
    bundle::refine(METHOD, model, &camera, &poses, views, 550.0)
}
