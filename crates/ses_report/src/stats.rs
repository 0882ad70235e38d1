//! Small statistics: Wilson intervals, the normal distribution, bisection.

use serde::Serialize;

/// A proportion with its 95% Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub k: usize,
    /// Trials.
    pub n: usize,
    /// k / n (0 when n = 0).
    pub p: f64,
    /// Lower end of the 95% interval.
    pub lo: f64,
    /// Upper end of the 95% interval.
    pub hi: f64,
}

impl Rate {
    /// The rate of `k` in `n` with its Wilson interval (z = 1.96).
    #[must_use]
    pub fn new(k: usize, n: usize) -> Self {
        let (lo, hi) = wilson(k, n);
        let p = if n == 0 { 0.0 } else { k as f64 / n as f64 };
        Self { k, n, p, lo, hi }
    }

    /// Counts the `true`s.
    #[must_use]
    pub fn of(outcomes: impl IntoIterator<Item = bool>) -> Self {
        let (mut k, mut n) = (0, 0);
        for o in outcomes {
            n += 1;
            k += usize::from(o);
        }
        Self::new(k, n)
    }

    /// "93.8% [90.1, 96.2]" style, in percent.
    #[must_use]
    pub fn percent(&self) -> String {
        if self.n == 0 {
            return "n/a".into();
        }
        format!("{:.1}% [{:.1}, {:.1}]", 100.0 * self.p, 100.0 * self.lo, 100.0 * self.hi)
    }
}

/// The 95% Wilson score interval of `k` successes in `n` trials ((0, 1) when n = 0).
#[must_use]
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The error function, to about 1e-7 (Abramowitz and Stegun 7.1.26 is too coarse for tails;
/// this is the complementary-error Chebyshev fit of Numerical Recipes, `erfcc`).
#[must_use]
pub fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 { 1.0 - erfc } else { erfc - 1.0 }
}

/// The standard normal distribution function.
#[must_use]
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * (1.0 + erf(x / std::f64::consts::SQRT_2))
}

/// Mean of the values (NaN when empty).
#[must_use]
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Sample standard deviation (0 for fewer than two values).
#[must_use]
pub fn sd(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let m = mean(values);
    (values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (values.len() - 1) as f64).sqrt()
}

/// Where a monotone predicate turns true on `[lo, hi]`, to within `tol`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Boundary {
    /// Already true at `lo`.
    AtOrBelow(f64),
    /// The smallest value found true (bisection converged).
    At(f64),
    /// Still false at `hi`.
    Above(f64),
}

impl Boundary {
    /// The boundary as a number: `lo` for [`Boundary::AtOrBelow`], `hi` for
    /// [`Boundary::Above`].
    #[must_use]
    pub fn value(&self) -> f64 {
        match *self {
            Self::AtOrBelow(x) | Self::At(x) | Self::Above(x) => x,
        }
    }
}

/// Bisection of a predicate assumed false below some value and true above it.
///
/// # Errors
/// Whatever `f` returns.
pub fn bisect<E>(lo: f64, hi: f64, tol: f64, mut f: impl FnMut(f64) -> Result<bool, E>) -> Result<Boundary, E> {
    if f(lo)? {
        return Ok(Boundary::AtOrBelow(lo));
    }
    if !f(hi)? {
        return Ok(Boundary::Above(hi));
    }
    let (mut a, mut b) = (lo, hi);
    while b - a > tol {
        let m = 0.5 * (a + b);
        if f(m)? {
            b = m;
        } else {
            a = m;
        }
    }
    Ok(Boundary::At(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_known_values() {
        // 15 of 16 (the seed's 93.75%): 71.7% .. 98.9%.
        let (lo, hi) = wilson(15, 16);
        assert!((lo - 0.7167).abs() < 1e-3 && (hi - 0.9889).abs() < 1e-3, "{lo} {hi}");
        assert_eq!(wilson(0, 0), (0.0, 1.0));
        let (lo, hi) = wilson(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-3);
    }

    #[test]
    fn normal_cdf_is_accurate() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.959_963_984_540_054) - 0.975).abs() < 1e-6);
        assert!((normal_cdf(-1.0) - 0.158_655_25).abs() < 1e-6);
    }

    #[test]
    fn bisection_finds_a_threshold() {
        let b = bisect(0.0, 10.0, 1e-6, |x| Ok::<_, ()>(x >= 1.4)).unwrap();
        assert!(matches!(b, Boundary::At(x) if (x - 1.4).abs() < 1e-5));
        assert_eq!(bisect(0.0, 10.0, 1e-6, |_| Ok::<_, ()>(true)).unwrap(), Boundary::AtOrBelow(0.0));
        assert_eq!(bisect(0.0, 10.0, 1e-6, |_| Ok::<_, ()>(false)).unwrap(), Boundary::Above(10.0));
    }
}
