//! Which option applies to which learner, and the checks made once before learning.
//!
//! The CLI and sessions name learner options ([`Opt`]); [`Algo::accepts`] is the one table of
//! which learner takes which, so that an option given to a learner it does not apply to is
//! refused ([`Algo::refuse`]) rather than silently ignored. [`Algo::check`] checks a
//! learner's parameters (linfa's `ParamGuard` idea: once, before fitting); checks that need
//! the data (a root index, a start DAG's size) stay in the learners.

use crate::learn::checked::Checked;
use crate::learn::{Algo, OptValue};
use crate::{Error, Result};

pub use crate::learn::learner::Opt;

impl Algo {
    /// Whether the learner takes the option (its registry entry says: [`Learner::accepts`]).
    ///
    /// [`Learner::accepts`]: crate::learn::Learner::accepts
    pub fn accepts(&self, o: Opt) -> bool {
        self.learner().accepts(o)
    }

    /// The names of the learners that take the option, in registry order.
    pub fn accepting(o: Opt) -> Vec<&'static str> {
        crate::learn::LEARNERS
            .iter()
            .filter(|l| l.accepts(o))
            .map(|l| l.name())
            .collect()
    }

    /// Fails with a bad-parameter error naming the learners that take `o` when the option
    /// is `given` and this learner does not take it.
    pub fn refuse(&self, o: Opt, given: bool) -> Result<()> {
        if given && !self.accepts(o) {
            return Err(Error::bad_param(format!(
                "--{} applies to {} only, not {}{}",
                o.flag(),
                Algo::accepting(o).join(", "),
                self.name(),
                o.reason()
            )));
        }
        Ok(())
    }

    /// Whether the learner's search is driven by the score. PC searches by independence
    /// tests (the score only picks parents under `max_parents`), naive Bayes has a fixed
    /// structure, TAN and MWST with mutual-information weights maximise mutual information:
    /// for them the score changes only the reported score (and an ensemble's score
    /// weights).
    pub fn searches_by_score(&self) -> bool {
        self.params().searches_by_score()
    }

    /// Checks the learner's parameters (each params type's `check`), once, before learning:
    /// the checked learner is the only one that runs (`Checked<Algo>::learn`).
    pub fn check(&self) -> Result<Checked<Algo>> {
        self.check_params()?;
        Ok(Checked::assume_checked(self.clone()))
    }

    /// Applies options given by a front end (the CLI's flags), in two passes so that an
    /// option this learner does not take is refused before any value is read: first
    /// [`Algo::refuse`] for each, then the learner's [`Params::set`] sets its field. The
    /// result is not checked ([`Algo::check`] comes once every option is set).
    ///
    /// [`Params::set`]: crate::learn::Params::set
    pub fn set_options(&mut self, given: &[(Opt, OptValue)]) -> Result<()> {
        for (o, _) in given {
            self.refuse(*o, true)?;
        }
        for (o, v) in given {
            self.params_mut().set(*o, v)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn option_table_names_the_learners_that_take_each_option() {
        assert_eq!(Algo::accepting(Opt::Root), ["mwst", "k2", "gs-mwst", "tan"]);
        assert_eq!(
            Algo::accepting(Opt::EnsembleRoots),
            ["mwst", "k2", "gs-mwst"]
        );
        assert_eq!(
            Algo::accepting(Opt::EnsembleRestarts),
            ["k2", "hc", "tabu", "gs-mwst", "boss"]
        );
        assert_eq!(Algo::accepting(Opt::Starts), ["boss"]);
        assert_eq!(Algo::accepting(Opt::Perturb), ["tabu", "gs-mwst"]);
        assert_eq!(Algo::accepting(Opt::Target), ["nb", "tan"]);
        assert_eq!(Algo::accepting(Opt::Orient), ["pc"]);
        assert_eq!(Algo::accepting(Opt::NoEscape), ["hc"]);
        let pc = Algo::from_name("pc").unwrap();
        assert!(pc.refuse(Opt::Alpha, true).is_ok());
        assert!(pc.refuse(Opt::Beam, false).is_ok());
        let e = pc.refuse(Opt::Beam, true).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter);
        assert_eq!(e.to_string(), "--beam applies to order-search only, not pc");
    }

    #[test]
    fn the_registry_names_each_learner_once_and_builds_it_by_name() {
        use crate::learn::{find_learner, learner_names, LEARNERS};
        assert_eq!(
            learner_names(),
            [
                "mwst",
                "k2",
                "hc",
                "tabu",
                "gs-mwst",
                "pc",
                "exact",
                "order-search",
                "ges",
                "boss",
                "nb",
                "tan"
            ]
        );
        let mut seen = std::collections::BTreeSet::new();
        for l in LEARNERS {
            for n in std::iter::once(l.name()).chain(l.aliases().iter().copied()) {
                assert!(seen.insert(n), "{n} twice");
                assert_eq!(find_learner(n).map(|f| f.name()), Some(l.name()));
            }
            let a = Algo::from_name(l.name()).unwrap();
            assert_eq!(a.name(), l.name(), "defaults are the learner's own variant");
            assert_eq!(a.learner().name(), l.name());
            assert!(!l.help().is_empty());
        }
        let e = Algo::from_name("hill").unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Unknown);
        assert!(e.to_string().contains("mwst, k2, hc"), "{e}");
    }

    #[test]
    fn check_refuses_out_of_range_parameters() {
        let bad = |a: Algo| a.check().unwrap_err().kind();
        let pc = crate::learn::pc::PcParams {
            alpha: 1.0,
            ..Default::default()
        };
        assert_eq!(bad(Algo::Pc(pc)), crate::ErrorKind::BadParameter);
        let os = crate::learn::order_search::OrderSearchParams { beam: 0, depth: 0 };
        assert_eq!(bad(Algo::OrderSearch(os)), crate::ErrorKind::BadParameter);
        let k2 = crate::learn::k2::K2Params {
            order: Some(vec![0, 1, 0]),
            root: None,
        };
        assert_eq!(bad(Algo::K2(k2)), crate::ErrorKind::BadParameter);
        let ex = crate::learn::exact::ExactParams {
            max_nodes: Some(41),
            ..Default::default()
        };
        assert_eq!(bad(Algo::Exact(ex)), crate::ErrorKind::BadParameter);
        assert_eq!(
            bad(Algo::from_name("nb").unwrap()),
            crate::ErrorKind::BadParameter
        );
        let tan = crate::learn::tan::TanParams {
            target: "c".into(),
            root: Some("c".into()),
        };
        assert_eq!(bad(Algo::Tan(tan)), crate::ErrorKind::BadParameter);
        // Budgets that cannot finish (issue 29): refused above MAX_BUDGET, taken at it.
        use crate::learn::hill_climb::{TabuParams, MAX_BUDGET};
        for huge in [MAX_BUDGET + 1, usize::MAX] {
            let t = |f: &dyn Fn(&mut TabuParams)| {
                let mut p = TabuParams::default();
                f(&mut p);
                Algo::Tabu(p)
            };
            assert_eq!(
                bad(t(&|p| p.max_no_improve = huge)),
                crate::ErrorKind::BadParameter
            );
            assert_eq!(
                bad(t(&|p| p.restarts = huge)),
                crate::ErrorKind::BadParameter
            );
            assert_eq!(bad(t(&|p| p.tenure = huge)), crate::ErrorKind::BadParameter);
            let g = crate::learn::gs_mwst::GsMwstParams {
                restarts: huge,
                ..Default::default()
            };
            assert_eq!(bad(Algo::GsMwst(g)), crate::ErrorKind::BadParameter);
            let os = crate::learn::order_search::OrderSearchParams {
                beam: huge,
                depth: 0,
            };
            assert_eq!(bad(Algo::OrderSearch(os)), crate::ErrorKind::BadParameter);
        }
        let at = TabuParams {
            max_no_improve: MAX_BUDGET,
            restarts: MAX_BUDGET,
            ..Default::default()
        };
        assert!(Algo::Tabu(at).check().is_ok());
        // Perturb sizes tabu's restarts: without restarts it is refused, as `bnlab learn
        // --perturb` is (issue 31 §2), not ignored.
        let lone = TabuParams {
            perturb: 5,
            ..Default::default()
        };
        assert_eq!(
            bad(Algo::Tabu(lone.clone())),
            crate::ErrorKind::BadParameter
        );
        let e = lone.check().unwrap_err().to_string();
        assert!(e.contains("perturb 5") && e.contains("restarts"), "{e}");
        let with = TabuParams {
            perturb: 5,
            restarts: 2,
            ..Default::default()
        };
        let checked = Algo::Tabu(with.clone()).check().unwrap();
        assert_eq!(checked.into_inner(), Algo::Tabu(with));
        for name in crate::learn::learner_names() {
            let mut a = Algo::from_name(name).unwrap();
            a.set_class_target("c");
            assert!(a.check().is_ok(), "{name}: defaults must pass");
        }
    }
}
