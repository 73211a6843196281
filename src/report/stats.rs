//! Summary statistics of the report: mean with standard error, and least-squares slopes on
//! log-log axes.

/// Mean and standard error `s/√n` (sample standard deviation with `n − 1`; 0 for one sample).
/// NaN entries (a failed run) are skipped; an empty or all-NaN input gives `(NaN, NaN)`.
pub fn mean_se(x: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = x.iter().copied().filter(|y| !y.is_nan()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, (var / n).sqrt())
}

/// Least-squares slope of `ln y` against `ln x` over the points with `x, y > 0` (NaN when fewer
/// than two such points remain).
///
/// ```
/// use apprentice::report::stats::loglog_slope;
/// let x = [1.0, 2.0, 4.0, 8.0];
/// let y: Vec<f64> = x.iter().map(|t: &f64| 3.0 * t * t).collect();
/// assert!((loglog_slope(&x, &y) - 2.0).abs() < 1e-12);
/// ```
pub fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let (lx, ly): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| **a > 0.0 && **b > 0.0)
        .map(|(a, b)| (a.ln(), b.ln()))
        .unzip();
    if lx.len() < 2 {
        return f64::NAN;
    }
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// A number for a Markdown table: `-` for NaN, else `digits` decimals.
pub fn fixed(x: f64, digits: usize) -> String {
    if x.is_nan() {
        "-".into()
    } else {
        format!("{x:.digits$}")
    }
}

/// `mean ± se` for a Markdown table.
pub fn pm(mean: f64, se: f64, digits: usize) -> String {
    if mean.is_nan() {
        "-".into()
    } else {
        format!("{mean:.digits$} ± {se:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean 2 and s.e. `√(1/3)`: the sample variance of {1, 2, 3} is 1, divided by n = 3.
    #[test]
    fn mean_se_by_hand() {
        let (m, se) = mean_se(&[1.0, 2.0, 3.0, f64::NAN]);
        assert!((m - 2.0).abs() < 1e-15);
        assert!((se - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(mean_se(&[]).0.is_nan());
    }

    /// `y = x` on a power grid has slope exactly 1; a single point has none.
    #[test]
    fn slope_of_a_line_and_of_a_point() {
        assert!((loglog_slope(&[1.0, 10.0, 100.0], &[5.0, 50.0, 500.0]) - 1.0).abs() < 1e-12);
        assert!(loglog_slope(&[1.0], &[1.0]).is_nan());
    }
}
