//! Naive Bayes as a structure: the class node is the only parent of every other node.
//!
//! The class is named (not indexed) in the parameters and resolved against the scorer's
//! data, so the learner gives the same network whatever the node order. Constraints: an arc
//! `class -> X` that is forbidden, or that would exceed max-parents together with the
//! required arcs, is left out; required arcs are always kept.

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::{Error, Result};

/// Parameters of naive Bayes.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NbParams {
    /// The class node's name.
    pub target: String,
}

impl NbParams {
    /// Checks the parameters before learning: a class node is named (that it is a node of
    /// the data is checked when learning).
    pub fn check(&self) -> Result<Checked<Self>> {
        need_target(&self.target, "nb")?;
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Fails when a classifier learner `algo` has no class node.
pub fn need_target(target: &str, algo: &str) -> Result<()> {
    if target.is_empty() {
        return Err(Error::param(
            algo,
            "target",
            "''",
            "a class node (give --target NAME)",
        ));
    }
    Ok(())
}

/// The index of the class node `target` in the context's data.
pub fn class_index(ctx: &LearnContext, target: &str, algo: &str) -> Result<usize> {
    let data = ctx.scorer.data();
    data.index_of(target).ok_or_else(|| Error::Unknown {
        kind: "target node",
        name: target.to_string(),
        hint: Some(format!(
            "{algo} needs the class among the nodes: {}",
            data.names().join(", ")
        )),
    })
}

/// The DAG of required arcs plus `class -> v` for every other node where allowed.
pub fn class_arcs(ctx: &LearnContext, class: usize) -> Result<Dag> {
    let mut dag = ctx.constraints.required_dag().clone();
    for v in 0..ctx.n() {
        if v == class
            || dag.has_edge(class, v)
            || ctx.constraints.is_forbidden(class, v)
            || !ctx.constraints.parents_ok(dag.parents(v).len() + 1)
        {
            continue;
        }
        // A cycle only through required arcs; such an arc is then left out.
        let _ = dag.try_add_edge(class, v);
    }
    Ok(dag)
}

/// Learns the naive Bayes structure for `p.target`.
pub fn learn(ctx: &LearnContext, p: &Checked<NbParams>) -> Result<LearnResult> {
    let class = class_index(ctx, &p.target, "nb")?;
    let dag = class_arcs(ctx, class)?;
    let mut r = LearnResult::scored(ctx, dag);
    r.iterations = ctx.n().saturating_sub(1);
    Ok(r)
}

/// The registry's dispatch for naive Bayes: `--target`, its class node; its structure is
/// fixed, so the score does not drive it.
impl crate::learn::Params for NbParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        if o == Opt::Target {
            self.target = v.word(o)?.to_string();
        }
        Ok(())
    }

    fn searches_by_score(&self) -> bool {
        false
    }

    fn class_target(&self) -> Option<&str> {
        Some(&self.target)
    }

    fn set_class_target(&mut self, target: &str) {
        self.target = target.to_string();
    }
}

/// `nb` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct NbLearner;

impl Learner for NbLearner {
    fn name(&self) -> &'static str {
        "nb"
    }

    fn help(&self) -> &'static str {
        "naive Bayes for --target (a classifier baseline)"
    }

    fn defaults(&self) -> Algo {
        Algo::Nb(NbParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(o, Opt::Target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dataset::Dataset;
    use crate::infer::{classify, fit, Prior};
    use crate::learn::{Algo, Constraints};
    use crate::score::{ScoreKind, Scorer};

    /// C, A, B with 8 rows; counts done by hand below.
    fn data() -> Dataset {
        let names = vec!["A".into(), "C".into(), "B".into()];
        let st = |k: usize| (0..k).map(|s| format!("s{s}")).collect::<Vec<String>>();
        // rows:      0  1  2  3  4  5  6  7
        let a = vec![0, 0, 1, 1, 0, 1, 1, 1];
        let c = vec![0, 0, 0, 1, 1, 1, 1, 1];
        let b = vec![0, 1, 0, 1, 1, 1, 0, 1];
        Dataset::new(names, vec![st(2), st(2), st(2)], vec![a, c, b]).unwrap()
    }

    #[test]
    fn structure_and_posterior_match_hand_counts() {
        let d = data();
        let s = Scorer::new(&d, ScoreKind::Bic);
        let cons = Constraints::default();
        let ctx = LearnContext::new(&s, &cons).unwrap();
        let algo = Algo::Nb(NbParams { target: "C".into() });
        let r = algo.learn(&ctx).unwrap();
        assert_eq!(r.dag.edges(), vec![(1, 0), (1, 2)]);
        // Counts by hand: N(C=0)=3, N(C=1)=5; N(A=1|C=0)=1, N(A=1|C=1)=4;
        // N(B=1|C=0)=1, N(B=1|C=1)=4. Row A=1, B=1:
        // P(C=0|..) ∝ 3/8 · 1/3 · 1/3 = 1/24, P(C=1|..) ∝ 5/8 · 4/5 · 4/5 = 2/5.
        let f = fit(&d, &r.dag, Prior::Mle).unwrap();
        let row = Dataset::new(
            vec!["A".into(), "B".into()],
            vec![d.states(0).to_vec(), d.states(2).to_vec()],
            vec![vec![1], vec![1]],
        )
        .unwrap();
        let c = classify(&f.net, &row, "C", None).unwrap();
        let (p0, p1) = (1.0 / 24.0, 2.0 / 5.0);
        assert!((c.posteriors[0][0] - p0 / (p0 + p1)).abs() < 1e-12);
        assert!((c.posteriors[0][1] - p1 / (p0 + p1)).abs() < 1e-12);
    }

    #[test]
    fn target_errors_and_constraints() {
        let d = data();
        let s = Scorer::new(&d, ScoreKind::Bic);
        let cons = Constraints::default();
        let ctx = LearnContext::new(&s, &cons).unwrap();
        let e = NbParams::default().check().unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter, "{e}");
        assert!(e.to_string().contains("--target"), "{e}");
        let e = learn(&ctx, &NbParams { target: "Z".into() }.check().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("Z") && e.contains("A, C, B"), "{e}");
        let cons = Constraints {
            forbidden: vec![(1, 2)],
            required: vec![(0, 2)],
            max_parents: None,
        };
        let ctx = LearnContext::new(&s, &cons).unwrap();
        let r = learn(&ctx, &NbParams { target: "C".into() }.check().unwrap()).unwrap();
        assert_eq!(r.dag.edges(), vec![(0, 2), (1, 0)]);
    }
}
