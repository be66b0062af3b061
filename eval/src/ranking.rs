//! Ranking stability: whether a benchmark ranks methods or noise. The suite's enhancement
//! datasets are rendered a second time from another spec seed (new frames of the same design),
//! every method is scored on both, and for each metric the two rankings of the methods by their
//! mean over all frames are compared with Kendall's τ-b (ties counted as in Kendall 1945, the
//! form `scipy.stats.kendalltau` computes). τ = 1 is the same order on both seeds; a benchmark
//! whose scores are dominated by Monte Carlo noise gives τ near 0.

use std::collections::BTreeMap;

use crate::results::{EnhancementRecord, RankingStability};

/// Kendall's τ-b of two equally long samples; `None` with fewer than two pairs or when either
/// sample is constant.
pub fn kendall_tau_b(x: &[f64], y: &[f64]) -> Option<f64> {
    assert_eq!(x.len(), y.len(), "kendall_tau_b: samples of one length");
    let (mut concordant, mut discordant, mut ties_x, mut ties_y) = (0i64, 0i64, 0i64, 0i64);
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let (dx, dy) = (x[i] - x[j], y[i] - y[j]);
            match (dx == 0.0, dy == 0.0) {
                (true, true) => {}
                (true, false) => ties_x += 1,
                (false, true) => ties_y += 1,
                _ if (dx > 0.0) == (dy > 0.0) => concordant += 1,
                _ => discordant += 1,
            }
        }
    }
    let n1 = (concordant + discordant + ties_x) as f64;
    let n2 = (concordant + discordant + ties_y) as f64;
    (n1 > 0.0 && n2 > 0.0).then(|| (concordant - discordant) as f64 / (n1 * n2).sqrt())
}

/// τ-b per metric between the methods' means on `first` and on `replicate` (records of one
/// dataset each), over the methods scored on both; the oracle is left out (it is no method).
pub fn ranking_stability(
    dataset: &str,
    first: &[EnhancementRecord],
    replicate: &[EnhancementRecord],
) -> Vec<RankingStability> {
    fn means(records: &[EnhancementRecord]) -> BTreeMap<(&str, &str), f64> {
        let mut sums: BTreeMap<(&str, &str), (f64, usize)> = BTreeMap::new();
        for r in records
            .iter()
            .filter(|r| r.algorithm != crate::runner::enhancement::ORACLE)
        {
            for (m, v) in &r.metrics {
                let e = sums.entry((m.as_str(), r.algorithm.as_str())).or_default();
                e.0 += v;
                e.1 += 1;
            }
        }
        sums.into_iter().map(|(k, (s, n))| (k, s / n as f64)).collect()
    }
    let (a, b) = (means(first), means(replicate));
    let mut by_metric: BTreeMap<&str, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for (&(metric, algorithm), &va) in &a {
        if let Some(&vb) = b.get(&(metric, algorithm)) {
            let e = by_metric.entry(metric).or_default();
            e.0.push(va);
            e.1.push(vb);
        }
    }
    by_metric
        .into_iter()
        .filter_map(|(metric, (xa, xb))| {
            Some(RankingStability {
                dataset: dataset.into(),
                metric: metric.into(),
                kendall_tau: kendall_tau_b(&xa, &xb)?,
                methods: xa.len(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from `scipy.stats.kendalltau` (SciPy 1.x, τ-b), with and without ties.
    #[test]
    fn tau_b_matches_scipy() {
        for (x, y, want) in [
            (vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![3.0, 4.0, 1.0, 2.0, 5.0], 0.2),
            (vec![1.0, 2.0, 2.0, 3.0, 4.0], vec![1.0, 3.0, 2.0, 2.0, 4.0], 2.0 / 3.0),
            (vec![1.0, 2.0, 3.0], vec![3.0, 2.0, 1.0], -1.0),
            (
                vec![12.4, 11.4, 11.0, 11.3, 9.0, 10.2, 8.7],
                vec![12.1, 11.5, 10.9, 11.4, 9.1, 10.0, 8.9],
                1.0,
            ),
        ] {
            let t = kendall_tau_b(&x, &y).unwrap();
            assert!((t - want).abs() < 1e-12, "{x:?} {y:?}: {t} vs {want}");
        }
        assert_eq!(kendall_tau_b(&[1.0, 1.0], &[1.0, 2.0]), None);
    }
}
