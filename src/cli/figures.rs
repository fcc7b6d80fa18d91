//! How the benchmarks print a figure measured over rounds: its range, and the range of two
//! sides' per-round ratios.

/// `lo-hi` of `v`, two decimals.
pub(super) fn range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(0.0, f64::max);
    format!("{lo:.2}-{hi:.2}")
}

/// The range of `a[i] / b[i]`, as `lo-hix`.
pub(super) fn ratio(a: &[f64], b: &[f64]) -> String {
    let r: Vec<f64> = a.iter().zip(b).map(|(a, b)| a / b).collect();
    format!("{}x", range(&r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_ratios_of_rounds() {
        assert_eq!(range(&[3.0, 1.25, 2.0]), "1.25-3.00");
        assert_eq!(ratio(&[2.0, 3.0], &[4.0, 2.0]), "0.50-1.50x");
    }
}
