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
        use crate::ParamError;
        // Every check's error is a `ParamError` naming the learner and the field.
        let bad = |a: Algo| match a.check().unwrap_err() {
            crate::Error::Param(ParamError { owner, param, .. }) => format!("{owner}.{param}"),
            e => panic!("not a parameter error: {e:?}"),
        };
        let pc = crate::learn::pc::PcParams {
            alpha: 1.0,
            ..Default::default()
        };
        assert_eq!(bad(Algo::Pc(pc)), "pc.alpha");
        let os = crate::learn::order_search::OrderSearchParams { beam: 0, depth: 0 };
        assert_eq!(bad(Algo::OrderSearch(os)), "order-search.beam");
        let k2 = crate::learn::k2::K2Params {
            order: Some(vec![0, 1, 0]),
            root: None,
        };
        assert_eq!(bad(Algo::K2(k2)), "k2.order");
        let ex = crate::learn::exact::ExactParams {
            max_nodes: Some(41),
            ..Default::default()
        };
        assert_eq!(bad(Algo::Exact(ex)), "exact.max_nodes");
        let ex = crate::learn::exact::ExactParams {
            memory_budget_bytes: Some(0),
            ..Default::default()
        };
        assert_eq!(bad(Algo::Exact(ex)), "exact.memory_budget_bytes");
        assert_eq!(bad(Algo::from_name("nb").unwrap()), "nb.target");
        assert_eq!(bad(Algo::from_name("tan").unwrap()), "tan.target");
        let tan = crate::learn::tan::TanParams {
            target: "c".into(),
            root: Some("c".into()),
        };
        assert_eq!(bad(Algo::Tan(tan)), "tan.root");
        let boss = crate::learn::boss::BossParams {
            starts: 0,
            ..Default::default()
        };
        assert_eq!(bad(Algo::Boss(boss)), "boss.starts");
        // Budgets that cannot finish (issue 29): refused above MAX_BUDGET, taken at it.
        use crate::learn::hill_climb::{TabuParams, MAX_BUDGET};
        for huge in [MAX_BUDGET + 1, usize::MAX] {
            let t = |f: &dyn Fn(&mut TabuParams)| {
                let mut p = TabuParams::default();
                f(&mut p);
                Algo::Tabu(p)
            };
            assert_eq!(bad(t(&|p| p.max_no_improve = huge)), "tabu.max_no_improve");
            assert_eq!(bad(t(&|p| p.restarts = huge)), "tabu.restarts");
            assert_eq!(bad(t(&|p| p.tenure = huge)), "tabu.tenure");
            let g = crate::learn::gs_mwst::GsMwstParams {
                restarts: huge,
                ..Default::default()
            };
            assert_eq!(bad(Algo::GsMwst(g)), "gs-mwst.restarts");
            let os = crate::learn::order_search::OrderSearchParams {
                beam: huge,
                depth: 0,
            };
            assert_eq!(bad(Algo::OrderSearch(os)), "order-search.beam");
        }
        let at = TabuParams {
            max_no_improve: MAX_BUDGET,
            restarts: MAX_BUDGET,
            ..Default::default()
        };
        assert!(Algo::Tabu(at).check().is_ok());
        // Perturb sizes tabu's and gs-mwst's restarts: without restarts it is refused, as
        // `bnlab learn --perturb` is (issue 31 §2), not ignored.
        let lone = TabuParams {
            perturb: 5,
            ..Default::default()
        };
        assert_eq!(bad(Algo::Tabu(lone.clone())), "tabu.perturb");
        let e = lone.check().unwrap_err();
        let p = e.param_error().unwrap();
        assert_eq!(p.value, "5");
        assert!(p.expected.contains("restarts"), "{e}");
        let g = crate::learn::gs_mwst::GsMwstParams {
            perturb: 5,
            ..Default::default()
        };
        assert_eq!(bad(Algo::GsMwst(g.clone())), "gs-mwst.perturb");
        let g = crate::learn::gs_mwst::GsMwstParams { restarts: 1, ..g };
        assert!(Algo::GsMwst(g).check().is_ok());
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

    #[test]
    fn options_set_the_learners_fields_and_bad_words_are_parameter_errors() {
        let mut pc = Algo::from_name("pc").unwrap();
        pc.set_options(&[
            (Opt::Alpha, OptValue::Real(0.01)),
            (Opt::MaxCond, OptValue::Count(2)),
            (Opt::Orient, OptValue::Word("conservative".into())),
        ])
        .unwrap();
        assert_eq!(
            pc,
            Algo::Pc(crate::learn::pc::PcParams {
                alpha: 0.01,
                max_cond: Some(2),
                colliders: crate::learn::pc::Colliders::Conservative,
                ..Default::default()
            })
        );
        let e = pc
            .set_options(&[(Opt::Orient, OptValue::Word("sepset".into()))])
            .unwrap_err();
        assert!(
            matches!(&e, crate::Error::Param(p) if p.param == "--orient" && p.value == "'sepset'")
        );
        // An option the learner does not take is refused before any value is read.
        let mut mwst = Algo::from_name("mwst").unwrap();
        let e = mwst
            .set_options(&[
                (Opt::Weights, OptValue::Word("bogus".into())),
                (Opt::Alpha, OptValue::Real(0.1)),
            ])
            .unwrap_err();
        assert_eq!(e.to_string(), "--alpha applies to pc only, not mwst");
        let e = mwst
            .set_options(&[(Opt::Weights, OptValue::Word("bogus".into()))])
            .unwrap_err();
        assert!(matches!(&e, crate::Error::Param(p) if p.param == "--weights"));
        // TAN keeps its root by name, K2 its root and order by index.
        let mut tan = Algo::from_name("tan").unwrap();
        let root = OptValue::Node {
            index: 3,
            name: "D".into(),
        };
        tan.set_options(&[
            (Opt::Target, OptValue::Word("C".into())),
            (Opt::Root, root.clone()),
        ])
        .unwrap();
        assert_eq!(tan.class_target(), Some("C"));
        let want = crate::learn::tan::TanParams {
            target: "C".into(),
            root: Some("D".into()),
        };
        assert_eq!(tan, Algo::Tan(want));
        let mut k2 = Algo::from_name("k2").unwrap();
        k2.set_options(&[
            (Opt::Root, root),
            (Opt::Order, OptValue::Nodes(vec![2, 0, 1])),
        ])
        .unwrap();
        let want = crate::learn::k2::K2Params {
            root: Some(3),
            order: Some(vec![2, 0, 1]),
        };
        assert_eq!(k2, Algo::K2(want));
    }
}
