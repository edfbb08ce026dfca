//! [`OrderFreeSum`]: a floating-point sum whose result does not depend on the order of its
//! terms.
//!
//! Local scores sum one term per parent configuration, and the order of the configurations
//! is the order of the parents: the same family read from a file with its columns in another
//! order would otherwise give a score that differs in the last bits, and a learner that
//! compares such scores could then break a tie differently (ARCHITECTURE.md, "Determinism and
//! column-order invariance"). Each term is rounded once to a multiple of 2⁻⁶⁰ and the
//! multiples are added exactly in an `i128`, so any order of the same terms gives the same
//! bits. Written by hand: the crates that sum exactly (`accurate`, `xsum`-style
//! superaccumulators) are either unmaintained or far heavier than these twenty lines, and the
//! range needed here is small (|term| < 2⁶⁶, any number of terms below 2⁶⁰).

/// Scale of the fixed-point representation: terms are rounded to multiples of 2⁻⁶⁰.
const SCALE: f64 = (1u64 << 60) as f64;

/// An exact fixed-point accumulator of `f64` terms (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OrderFreeSum {
    acc: i128,
    /// Set when a term was not finite or too large for the fixed-point range; the plain
    /// float sum is then returned (still deterministic for a given order).
    overflow: bool,
    /// The plain sum, kept for the overflow case.
    plain_bits: u64,
}

impl OrderFreeSum {
    /// An empty sum.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a term.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let scaled = x * SCALE;
        if scaled.is_finite() && scaled.abs() < 1.0e37 {
            // Exact: multiplying by a power of two is exact, and the cast truncates the
            // fraction below 2⁻⁶⁰ the same way for every order of the terms.
            match self.acc.checked_add(scaled as i128) {
                Some(a) => self.acc = a,
                None => self.overflow = true,
            }
        } else {
            self.overflow = true;
        }
        self.plain_bits = (f64::from_bits(self.plain_bits) + x).to_bits();
    }

    /// The sum.
    pub fn value(&self) -> f64 {
        if self.overflow {
            f64::from_bits(self.plain_bits)
        } else {
            self.acc as f64 / SCALE
        }
    }
}

impl std::iter::FromIterator<f64> for OrderFreeSum {
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut s = OrderFreeSum::new();
        for x in iter {
            s.add(x);
        }
        s
    }
}

/// The order-independent sum of `terms`.
pub fn order_free_sum(terms: impl IntoIterator<Item = f64>) -> f64 {
    terms.into_iter().collect::<OrderFreeSum>().value()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::seq::SliceRandom;
    use rand::SeedableRng;

    #[test]
    fn any_order_gives_the_same_bits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut terms: Vec<f64> = (0..500)
            .map(|i| ((i as f64) * 0.731).sin() * 10f64.powi(i % 9 - 2))
            .collect();
        let first = order_free_sum(terms.iter().copied());
        let mut plain_differs = false;
        let plain0: f64 = terms.iter().sum();
        for _ in 0..20 {
            terms.shuffle(&mut rng);
            assert_eq!(
                order_free_sum(terms.iter().copied()).to_bits(),
                first.to_bits()
            );
            plain_differs |= terms.iter().sum::<f64>().to_bits() != plain0.to_bits();
        }
        // The plain sum does depend on the order for these terms: the test can fail.
        assert!(plain_differs);
        assert!((first - plain0).abs() < 1e-9 * (1.0 + plain0.abs()));
    }

    #[test]
    fn exact_for_small_integers_and_halves() {
        assert_eq!(order_free_sum([1.5, -0.25, 3.0]), 4.25);
        assert_eq!(order_free_sum(std::iter::empty()), 0.0);
    }

    #[test]
    fn non_finite_terms_fall_back_to_the_plain_sum() {
        assert_eq!(order_free_sum([1.0, f64::NEG_INFINITY]), f64::NEG_INFINITY);
        assert!(order_free_sum([1.0, f64::NAN]).is_nan());
    }
}
