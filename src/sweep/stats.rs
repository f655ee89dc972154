//! Small statistics for summaries and regression tests: mean, standard
//! deviation, Student-t 95% intervals and Welch's t-test.

/// Two-sided 97.5% quantiles of Student's t for 1..=30 degrees of freedom.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// The 0.975 quantile of Student's t with `df` degrees of freedom (table up
/// to 30, then the Cornish–Fisher expansion, accurate to 1e-3).
pub fn t975(df: f64) -> f64 {
    if df.is_nan() || df < 1.0 {
        return f64::NAN;
    }
    if df <= 30.0 {
        // Interpolate in 1/df between table entries (exact at integers).
        let lo = df.floor() as usize;
        let hi = df.ceil() as usize;
        if lo == hi {
            return T975[lo - 1];
        }
        let (a, b) = (T975[lo - 1], T975[hi - 1]);
        let w = (1.0 / lo as f64 - 1.0 / df) / (1.0 / lo as f64 - 1.0 / hi as f64);
        return a + w * (b - a);
    }
    let z: f64 = 1.959_963_985;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * df)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * df * df)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * df.powi(3))
}

/// Descriptive statistics of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Describe {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub sd: f64,
    /// 95% confidence interval of the mean (Student t).
    pub ci_low: f64,
    pub ci_high: f64,
    pub min: f64,
    pub max: f64,
}

/// Describes the finite values of `xs` (NaNs are skipped).
pub fn describe(xs: &[f64]) -> Describe {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    let mean = if n > 0 {
        v.iter().sum::<f64>() / n as f64
    } else {
        f64::NAN
    };
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        f64::NAN
    };
    let half = if n > 1 {
        t975((n - 1) as f64) * sd / (n as f64).sqrt()
    } else {
        f64::NAN
    };
    Describe {
        n,
        mean,
        sd,
        ci_low: mean - half,
        ci_high: mean + half,
        min: v.iter().copied().fold(f64::NAN, f64::min),
        max: v.iter().copied().fold(f64::NAN, f64::max),
    }
}

/// Welch's t-test of mean(a) vs mean(b): (t, degrees of freedom).
pub fn welch(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (da, db) = (describe(a), describe(b));
    let (va, vb) = (da.sd * da.sd / da.n as f64, db.sd * db.sd / db.n as f64);
    let t = (da.mean - db.mean) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (da.n as f64 - 1.0) + vb * vb / (db.n as f64 - 1.0));
    (t, df)
}

/// Is mean(a) greater than mean(b) at the two-sided 5% level (Welch)?
pub fn significantly_greater(a: &[f64], b: &[f64]) -> bool {
    let (t, df) = welch(a, b);
    t > t975(df)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles() {
        assert_eq!(t975(1.0), 12.706);
        assert!((t975(30.0) - 2.042).abs() < 1e-9);
        assert!((t975(40.0) - 2.021).abs() < 2e-3);
        assert!((t975(120.0) - 1.980).abs() < 2e-3);
        assert!((t975(1e9) - 1.96).abs() < 1e-3);
    }

    #[test]
    fn describe_by_hand() {
        let d = describe(&[1.0, 2.0, 3.0, 4.0, f64::NAN]);
        assert_eq!(d.n, 4);
        assert_eq!(d.mean, 2.5);
        assert!((d.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((d.ci_high - (2.5 + 3.182 * d.sd / 2.0)).abs() < 1e-12);
        assert_eq!((d.min, d.max), (1.0, 4.0));
    }

    #[test]
    fn welch_by_hand() {
        let a = [10.0, 11.0, 12.0, 13.0];
        let b = [1.0, 2.0, 3.0, 4.0];
        let (t, df) = welch(&a, &b);
        assert!((t - 9.0 / (2.0 * 5.0f64 / 3.0 / 4.0).sqrt()).abs() < 1e-12);
        assert!((df - 6.0).abs() < 1e-12);
        assert!(significantly_greater(&a, &b));
        assert!(!significantly_greater(&b, &a));
    }
}
