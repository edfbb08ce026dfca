//! Checked parameters as a type (linfa's `ParamGuard` idea): a params type's `check`
//! returns [`Checked`], and every learner's `learn` takes only that, so no public path runs
//! parameters that were not checked, and no learner checks them again.
//!
//! Only this crate makes a [`Checked`] without a check (`Checked::assume_checked`): for
//! changes the check does not cover and cannot break (the ensemble engine moving node
//! indices onto a run's internal order, setting a run's root or a shuffled K2 order, whose
//! indices the learner checks against the data).

use std::ops::Deref;

/// Parameters that passed their type's `check` (read them through `Deref`).
#[derive(Debug, Clone, PartialEq)]
pub struct Checked<P>(P);

impl<P> Checked<P> {
    /// Wraps parameters the caller has checked (crate-private: see the module docs).
    pub(crate) fn assume_checked(p: P) -> Self {
        Checked(p)
    }

    /// These parameters changed by `f`, still counted as checked (crate-private: only for
    /// the changes listed in the module docs).
    pub(crate) fn adjusted(mut self, f: impl FnOnce(&mut P)) -> Self {
        f(&mut self.0);
        self
    }

    /// The parameters, no longer marked checked.
    pub fn into_inner(self) -> P {
        self.0
    }
}

impl<P> Deref for Checked<P> {
    type Target = P;

    fn deref(&self) -> &P {
        &self.0
    }
}

/// Outside the crate a [`Checked`] comes only from a check:
///
/// ```compile_fail
/// let p = bnlab::learn::checked::Checked::assume_checked(bnlab::learn::pc::PcParams::default());
/// ```
///
/// ```
/// let p = bnlab::learn::pc::PcParams::default().check().unwrap();
/// assert_eq!(p.alpha, bnlab::learn::pc::PcParams::default().alpha);
/// ```
#[cfg(doctest)]
pub struct OnlyFromACheck;
