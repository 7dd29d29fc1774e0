//! Small statistics the session reports share.

/// The p-th percentile (0–100, nearest rank) of `v`, sorted in place; 0 when empty.
pub fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[i.min(v.len() - 1)]
}

/// Root mean square and maximum of `errors`; zeros when empty.
pub fn rms_max(errors: &[f64]) -> (f64, f64) {
    if errors.is_empty() {
        return (0.0, 0.0);
    }
    (
        (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt(),
        errors.iter().copied().fold(0.0, f64::max),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let mut v = vec![5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(percentile(&mut v, 50.0), 3.0);
        assert_eq!(percentile(&mut v, 100.0), 5.0);
        assert_eq!(percentile(&mut v, 0.0), 1.0);
        assert_eq!(percentile(&mut [], 50.0), 0.0);
    }

    #[test]
    fn rms_of_constant_errors_is_the_constant() {
        assert_eq!(rms_max(&[2.0, 2.0]), (2.0, 2.0));
        assert_eq!(rms_max(&[]), (0.0, 0.0));
    }
}
