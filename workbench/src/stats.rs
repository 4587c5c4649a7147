//! Order statistics for benchmark summaries.

/// The `q`-quantile (0 ≤ q ≤ 1) of `values` by the nearest-rank method; NaN when empty.
/// Sorts `values` in place.
pub fn quantile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let rank = (q * values.len() as f64).ceil() as usize;
    values[rank.clamp(1, values.len()) - 1]
}

/// The median (nearest rank).
pub fn median(values: &mut [f64]) -> f64 {
    quantile(values, 0.5)
}

/// The largest value; NaN when empty or when any value is NaN (a NaN error must not hide).
pub fn max(values: &[f64]) -> f64 {
    if values.is_empty() || values.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank() {
        let mut v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(quantile(&mut v, 0.5), 5.0);
        assert_eq!(quantile(&mut v, 0.9), 9.0);
        assert_eq!(quantile(&mut v, 0.99), 10.0);
        assert_eq!(quantile(&mut v, 0.0), 1.0);
        assert!(median(&mut []).is_nan());
        assert_eq!(max(&[1.0, 3.0, 2.0]), 3.0);
    }
}
