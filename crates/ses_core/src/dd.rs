//! Double-double accumulators.
//!
//! Node salience is kept incrementally: every registration adds terms to per-node sums and
//! every purge subtracts them again, for as long as the robot runs. Plain `f64` sums would
//! drift (a node that has seen a million events keeps the rounding of all of them) and the
//! linear-decay form `P - t * Q` cancels badly late in a day. A double-double carries about
//! 106 bits, so what is added and later subtracted cancels to ~1e-32 of the largest sum seen.
//! Only error-free transformations are used (no `mul_add`, whose availability differs across
//! machines and would change results).

/// An unevaluated sum `hi + lo` with `|lo| <= ulp(hi) / 2`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dd {
    /// Leading part.
    pub hi: f64,
    /// Trailing part.
    pub lo: f64,
}

/// `a + b = s + e` exactly (Knuth's two-sum).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

/// Veltkamp split of `a` into two halves of 26 bits each.
#[inline]
fn split(a: f64) -> (f64, f64) {
    const SPLITTER: f64 = 134_217_729.0; // 2^27 + 1
    let t = SPLITTER * a;
    let hi = t - (t - a);
    (hi, a - hi)
}

/// `a * b = p + e` exactly (Dekker's product, without fused multiply-add).
#[inline]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let e = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    (p, e)
}

impl Dd {
    /// Exact zero.
    pub const ZERO: Self = Self { hi: 0.0, lo: 0.0 };

    /// A double-double equal to `x`.
    #[must_use]
    pub const fn from_f64(x: f64) -> Self {
        Self { hi: x, lo: 0.0 }
    }

    /// The nearest `f64`.
    #[must_use]
    #[inline]
    pub fn value(self) -> f64 {
        self.hi + self.lo
    }

    /// `self + other`.
    #[must_use]
    #[inline]
    pub fn add(self, other: Self) -> Self {
        let (s, e) = two_sum(self.hi, other.hi);
        let e = e + self.lo + other.lo;
        let (hi, lo) = two_sum(s, e);
        Self { hi, lo }
    }

    /// `self - other`.
    #[must_use]
    #[inline]
    pub fn sub(self, other: Self) -> Self {
        self.add(Self { hi: -other.hi, lo: -other.lo })
    }

    /// `self * x`.
    #[must_use]
    #[inline]
    pub fn mul_f64(self, x: f64) -> Self {
        let (p, e) = two_prod(self.hi, x);
        let e = e + self.lo * x;
        let (hi, lo) = two_sum(p, e);
        Self { hi, lo }
    }

    /// `a * b` carried to double-double precision.
    #[must_use]
    #[inline]
    pub fn prod(a: f64, b: f64) -> Self {
        let (hi, lo) = two_prod(a, b);
        Self { hi, lo }
    }

    /// `self / x` to double-double precision (one Newton correction).
    #[must_use]
    pub fn div_f64(self, x: f64) -> Self {
        let q1 = self.hi / x;
        let r = self.sub(Self::prod(q1, x));
        let q2 = r.hi / x;
        let r = r.sub(Self::prod(q2, x));
        let q3 = r.hi / x;
        let (hi, lo) = two_sum(q1, q2);
        Self { hi, lo }.add(Self::from_f64(q3))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adding_and_removing_many_terms_returns_to_the_remainder() {
        let mut acc = Dd::ZERO;
        let terms: Vec<f64> = (0..100_000).map(|i| 1.0 / f64::from(i + 1) * 2880.123).collect();
        for &t in &terms {
            acc = acc.add(Dd::from_f64(t));
        }
        acc = acc.add(Dd::from_f64(1e-9));
        for &t in terms.iter().rev() {
            acc = acc.sub(Dd::from_f64(t));
        }
        assert!((acc.value() - 1e-9).abs() < 1e-22, "{acc:?}");
    }

    #[test]
    fn products_and_quotients_are_exact_to_dd_precision() {
        let p = Dd::prod(1.0 + f64::EPSILON, 1.0 + f64::EPSILON);
        assert_eq!(p.hi, 1.0 + 2.0 * f64::EPSILON);
        assert_eq!(p.lo, f64::EPSILON * f64::EPSILON);
        let third = Dd::from_f64(1.0).div_f64(3.0);
        let back = third.mul_f64(3.0);
        assert!((back.hi - 1.0).abs() + back.lo.abs() < 1e-30);
        assert_eq!(Dd::from_f64(7.5).mul_f64(2.0).value(), 15.0);
    }
}
