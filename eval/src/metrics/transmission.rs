//! Root-mean-square error of a transmission map.
//!
//! RMSE = √( (1/N) Σ_{p ∈ mask, c} (t̂_c(p) − t_c(p))² ) over the N (pixel, channel) samples
//! selected by the mask. The truth is the renderer's `transmission` layer (per RGB channel the
//! effective wideband transmittance D/J, see docs/contracts.md); the estimate is either per channel
//! (`R`, `G`, `B`) or a single plane (as the dark channel prior estimates one t for all
//! channels), which is then compared with each channel of the truth. A mask typically excludes
//! pixels without a surface (range = ∞), where transmission is 0 and an estimate meaningless.

use turbid_core::Image;

use super::{check_finite, check_mask, check_same_size, selected};
use crate::EvalError;

/// RMSE between two slices over the entries selected by `mask` (all when `None`).
pub fn rmse_masked(estimate: &[f32], truth: &[f32], mask: Option<&[bool]>) -> Result<f64, EvalError> {
    if estimate.len() != truth.len() {
        return Err(EvalError::SizeMismatch(format!(
            "rmse: {} vs {} samples",
            estimate.len(),
            truth.len()
        )));
    }
    if estimate.is_empty() {
        return Err(EvalError::Empty("rmse: no samples".into()));
    }
    check_mask(mask, estimate.len(), "rmse")?;
    check_finite(estimate, "rmse estimate")?;
    check_finite(truth, "rmse truth")?;
    let (mut sse, mut n) = (0.0, 0usize);
    for i in (0..estimate.len()).filter(|&i| selected(mask, i)) {
        sse += (estimate[i] as f64 - truth[i] as f64).powi(2);
        n += 1;
    }
    Ok((sse / n as f64).sqrt())
}

/// The transmission RMSE, per channel and over all channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransmissionRmse {
    /// RMSE of `R`, `G`, `B`.
    pub per_channel: [f64; 3],
    /// RMSE over the three channels pooled, √(mean of the squared per-channel RMSEs).
    pub overall: f64,
}

/// RMSE of a transmission estimate against the true transmission (`R`, `G`, `B` channels, e.g.
/// `frame.rgb_layer("transmission")`), over the pixels selected by `mask`. The estimate has
/// either `R`, `G`, `B` or exactly one channel (compared with every channel of the truth).
pub fn transmission_rmse(
    estimate: &Image,
    truth: &Image,
    mask: Option<&[bool]>,
) -> Result<TransmissionRmse, EvalError> {
    check_same_size(estimate, truth, "transmission")?;
    let mut per_channel = [0.0; 3];
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        let t = truth
            .plane(name)
            .ok_or_else(|| EvalError::MissingChannel(format!("true transmission has no '{name}'")))?;
        let e = match estimate.plane(name) {
            Some(p) => p,
            None if estimate.channel_count() == 1 => estimate.plane_at(0),
            None => {
                return Err(EvalError::MissingChannel(format!(
                    "transmission estimate has neither '{name}' nor a single channel"
                )));
            }
        };
        per_channel[c] = rmse_masked(e, t, mask)?;
    }
    let overall = (per_channel.iter().map(|v| v * v).sum::<f64>() / 3.0).sqrt();
    Ok(TransmissionRmse { per_channel, overall })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_rmse_with_mask() {
        // Errors 0.3, 0.4 on the selected entries; the third (error 10) is masked out.
        let e = [0.8f32, 0.1, 10.0];
        let t = [0.5f32, 0.5, 0.0];
        let r = rmse_masked(&e, &t, Some(&[true, true, false])).unwrap();
        assert!((r - (0.125f64).sqrt()).abs() < 1e-7, "{r}");
        assert!(matches!(
            rmse_masked(&e, &t, Some(&[false; 3])),
            Err(EvalError::Empty(_))
        ));
    }

    #[test]
    fn single_plane_estimate_is_compared_with_each_channel() {
        let truth = Image::from_interleaved_rgb(2, 1, &[0.2, 0.5, 0.9, 0.2, 0.5, 0.9]).unwrap();
        let est = Image::from_planes(2, 1, vec![("t".into(), vec![0.5, 0.5])]).unwrap();
        let r = transmission_rmse(&est, &truth, None).unwrap();
        assert!((r.per_channel[0] - 0.3).abs() < 1e-6);
        assert!(r.per_channel[1].abs() < 1e-7);
        assert!((r.per_channel[2] - 0.4).abs() < 1e-6);
        assert!((r.overall - ((0.09 + 0.16) / 3.0f64).sqrt()).abs() < 1e-6);
    }
}
