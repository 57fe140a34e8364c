//! Order statistics of measured samples: one definition of a percentile for every summary,
//! panel and benchmark.

/// The q-quantile of `values` (0 ≤ q ≤ 1) by nearest rank: the sorted value at index
/// round((n − 1)·q); `None` when there are none. Sorts `values` in place.
pub fn percentile(values: &mut [f64], q: f64) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let last = values.len().checked_sub(1)?;
    values
        .get((last as f64 * q.clamp(0.0, 1.0)).round() as usize)
        .copied()
}

/// The root mean square of `values`; 0 when there are none.
pub(crate) fn rms(values: &[f64]) -> f64 {
    (values.iter().map(|v| v * v).sum::<f64>() / values.len().max(1) as f64).sqrt()
}
