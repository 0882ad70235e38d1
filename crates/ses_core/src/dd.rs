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
pub(crate) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

/// Two accumulators at once, lane by lane exactly as [`Dd::accumulate`] (the same IEEE
/// operations, so the same bits), written so the compiler packs each step into one SIMD
/// instruction.
#[inline(always)]
pub(crate) fn accumulate2(hi: &mut [f64; 2], lo: &mut [f64; 2], x: [f64; 2]) {
    let s = [hi[0] + x[0], hi[1] + x[1]];
    let bb = [s[0] - hi[0], s[1] - hi[1]];
    let e = [(hi[0] - (s[0] - bb[0])) + (x[0] - bb[0]), (hi[1] - (s[1] - bb[1])) + (x[1] - bb[1])];
    *hi = s;
    *lo = [lo[0] + e[0], lo[1] + e[1]];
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
    /// Adds a term as an accumulator does: an error-free two-sum into `hi`, its rounding
    /// error into `lo` (left unnormalised), so a term later added again negated cancels.
    #[inline]
    pub(crate) fn accumulate(&mut self, x: f64) {
        let (s, e) = two_sum(self.hi, x);
        self.hi = s;
        self.lo += e;
    }

    /// The nearest `f64`.
    #[must_use]
    #[inline]
    pub fn value(self) -> f64 {
        self.hi + self.lo
    }

    /// The same value with `|lo| <= ulp(hi) / 2` (accumulators let `lo` grow unnormalised).
    #[must_use]
    #[inline]
    pub fn normalized(self) -> Self {
        let (hi, lo) = two_sum(self.hi, self.lo);
        Self { hi, lo }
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adding_and_removing_many_terms_returns_to_the_remainder() {
        let mut acc = Dd::default();
        let terms: Vec<f64> = (0..100_000).map(|i| 1.0 / f64::from(i + 1) * 2880.123).collect();
        for &t in &terms {
            let (s, e) = two_sum(acc.hi, t);
            acc = Dd { hi: s, lo: acc.lo + e };
        }
        acc = acc.add(Dd { hi: 1e-9, lo: 0.0 });
        for &t in terms.iter().rev() {
            let (s, e) = two_sum(acc.hi, -t);
            acc = Dd { hi: s, lo: acc.lo + e };
        }
        assert!((acc.value() - 1e-9).abs() < 1e-22, "{acc:?}");
    }

    #[test]
    fn paired_accumulation_is_two_scalar_accumulations() {
        let (mut hi, mut lo) = ([0.0, 1e30], [0.0, 0.0]);
        let (mut a, mut b) = (Dd::default(), Dd { hi: 1e30, lo: 0.0 });
        for i in 0..1000 {
            let x = [f64::from(i).sin() * 1e-3, -f64::from(i).cos() * 1e14];
            accumulate2(&mut hi, &mut lo, x);
            a.accumulate(x[0]);
            b.accumulate(x[1]);
        }
        assert_eq!([hi[0].to_bits(), lo[0].to_bits()], [a.hi.to_bits(), a.lo.to_bits()]);
        assert_eq!([hi[1].to_bits(), lo[1].to_bits()], [b.hi.to_bits(), b.lo.to_bits()]);
    }

    #[test]
    fn products_are_exact_to_dd_precision() {
        let (p, e) = two_prod(1.0 + f64::EPSILON, 1.0 + f64::EPSILON);
        assert_eq!(p, 1.0 + 2.0 * f64::EPSILON);
        assert_eq!(e, f64::EPSILON * f64::EPSILON);
        let x = Dd { hi: 7.5, lo: 0.0 }.mul_f64(2.0);
        assert_eq!(x.value(), 15.0);
        let n = Dd { hi: 1.0, lo: 3.0 }.normalized();
        assert_eq!((n.hi, n.lo), (4.0, 0.0));
    }
}
