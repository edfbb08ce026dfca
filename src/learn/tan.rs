//! Tree-augmented naive Bayes (Friedman, Geiger & Goldszmidt 1997).
//!
//! Every feature pair gets the empirical conditional mutual information given the class,
//! `I(X; Y | C) = H(X,C) + H(Y,C) − H(X,Y,C) − H(C)` (entropies from
//! [`family_counts`], so soft weights count fractionally). The maximum weight spanning tree
//! over the features ([`spanning_tree`], ties by the smaller pair) is oriented away from a
//! root feature (by name; default: the first feature in index order) breadth first, and the
//! class becomes a parent of every feature ([`class_arcs`]).
//!
//! Constraints: required arcs are kept and placed first; a tree edge whose away-from-root
//! direction is forbidden, exceeds max-parents or closes a cycle is tried the other way and
//! otherwise left out. Pairs forbidden both ways get no tree edge.

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::learn::mwst::spanning_tree;
use crate::learn::naive_bayes::{class_arcs, class_index, need_target};
use crate::learn::{LearnContext, LearnResult};
use crate::score::family_counts;
use crate::{Error, Result};

/// Parameters of TAN.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TanParams {
    /// The class node's name.
    pub target: String,
    /// The feature the tree is oriented away from (default: the first feature).
    pub root: Option<String>,
}

impl TanParams {
    /// Checks the parameters before learning: a class node is named and the root, if
    /// given, is not the class (that both are nodes of the data is checked when learning).
    pub fn check(&self) -> Result<Checked<Self>> {
        need_target(&self.target, "tan")?;
        if self.root.as_deref() == Some(self.target.as_str()) {
            return Err(Error::param(
                "tan",
                "root",
                format!("'{}'", self.target),
                "a feature, not the class",
            ));
        }
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Entropy (nats) of the joint empirical distribution of `child` and `parents`.
fn entropy(data: &Dataset, child: usize, parents: &[usize]) -> f64 {
    let c = family_counts(data, child, parents);
    let total = c.total();
    if total <= 0.0 {
        return 0.0;
    }
    -c.rows()
        .flat_map(|row| row.nonzero())
        .filter(|&(_, x)| x > 0.0)
        .map(|(_, x)| (x / total) * (x / total).ln())
        .sum::<f64>()
}

/// Empirical conditional mutual information `I(a; b | class)` in nats (with a Gaussian
/// node, from the conditional Gaussian likelihoods,
/// [`crate::score::mixed::gaussian_conditional_mutual_information`]).
pub fn conditional_mutual_information(data: &Dataset, a: usize, b: usize, class: usize) -> f64 {
    if data.is_gaussian(a) || data.is_gaussian(b) || data.is_gaussian(class) {
        return crate::score::mixed::gaussian_conditional_mutual_information(data, a, b, &[class]);
    }
    let h = entropy(data, a, &[class]) + entropy(data, b, &[class])
        - entropy(data, a, &[b, class])
        - entropy(data, class, &[]);
    h.max(0.0)
}

/// Learns the TAN structure for `p.target`.
pub fn learn(ctx: &LearnContext, p: &Checked<TanParams>) -> Result<LearnResult> {
    let class = class_index(ctx, &p.target, "tan")?;
    let data = ctx.scorer.data();
    let n = ctx.n();
    let features: Vec<usize> = (0..n).filter(|&v| v != class).collect();
    let root = match &p.root {
        None => features.first().copied(),
        Some(name) => {
            let r = data.index_of(name).ok_or_else(|| Error::Unknown {
                kind: "root node",
                name: name.clone(),
                hint: Some(format!("nodes: {}", data.names().join(", "))),
            })?;
            Some(r)
        }
    };
    let mut w = vec![0.0; n * n];
    for (i, &a) in features.iter().enumerate() {
        for &b in &features[i + 1..] {
            let x = conditional_mutual_information(data, a, b, class);
            w[a * n + b] = x;
            w[b * n + a] = x;
        }
    }
    let cons = &ctx.constraints;
    let edges = spanning_tree(
        n,
        &w,
        |a, b| a != class && b != class && !(cons.is_forbidden(a, b) && cons.is_forbidden(b, a)),
        &[],
    );
    let dag = class_arcs(ctx, class)?;
    // Breadth first from the root over the tree, then from each unreached feature.
    let (dag, mut order) = super::mwst::orient_onto(
        dag,
        &edges,
        cons,
        root.into_iter().chain(features.iter().copied()),
    );
    let mut r = LearnResult::scored(ctx, dag);
    order.insert(0, class);
    r.order = Some(order);
    r.iterations = edges.len();
    Ok(r)
}

/// The registry's dispatch for TAN: `--target`, its class node, and `--root`, kept by name
/// (the learner resolves it, so nothing moves onto the internal order); it maximises
/// mutual information, not the score.
impl crate::learn::Params for TanParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Target => self.target = v.word(o)?.to_string(),
            Opt::Root => self.root = Some(v.node_name(o)?.to_string()),
            _ => {}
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

/// `tan` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct TanLearner;

impl Learner for TanLearner {
    fn name(&self) -> &'static str {
        "tan"
    }

    fn help(&self) -> &'static str {
        "tree-augmented naive Bayes for --target"
    }

    fn defaults(&self) -> Algo {
        Algo::Tan(TanParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(o, Opt::Root | Opt::Target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::{Algo, Constraints};
    use crate::score::{ScoreKind, Scorer};

    fn st(k: usize) -> Vec<String> {
        (0..k).map(|s| format!("s{s}")).collect()
    }

    #[test]
    fn cmi_matches_a_hand_computation() {
        // Given C=0: X,Y copies (2 rows each of 00, 11); given C=1: independent (00,01,10,11).
        let x = vec![0, 0, 1, 1, 0, 0, 1, 1];
        let y = vec![0, 0, 1, 1, 0, 1, 0, 1];
        let c = vec![0, 0, 0, 0, 1, 1, 1, 1];
        let d = Dataset::new(
            vec!["X".into(), "Y".into(), "C".into()],
            vec![st(2), st(2), st(2)],
            vec![x, y, c],
        )
        .unwrap();
        // I = P(C=0)·ln 2 + P(C=1)·0 = ln(2)/2.
        let i = conditional_mutual_information(&d, 0, 1, 2);
        assert!((i - 2f64.ln() / 2.0).abs() < 1e-12, "{i}");
    }

    #[test]
    fn tree_follows_conditional_dependence() {
        // C, and features A, B, D: B copies A given the class; D is noise.
        let n = 64;
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((rng >> 33) % 2) as usize
        };
        let mut cols = vec![Vec::new(); 4];
        for _ in 0..n {
            let c = next();
            let a = next();
            let d = next();
            cols[0].push(c);
            cols[1].push(d);
            cols[2].push(a);
            cols[3].push(a ^ c);
        }
        let d = Dataset::new(
            vec!["C".into(), "D".into(), "A".into(), "B".into()],
            vec![st(2), st(2), st(2), st(2)],
            cols,
        )
        .unwrap();
        let s = Scorer::new(&d, ScoreKind::Bic);
        let cons = Constraints::default();
        let ctx = LearnContext::new(&s, &cons).unwrap();
        let algo = Algo::Tan(TanParams {
            target: "C".into(),
            root: Some("A".into()),
        });
        let r = algo.learn(&ctx).unwrap();
        let e = r.dag.edges();
        for v in 1..4 {
            assert!(e.contains(&(0, v)), "{e:?}");
        }
        // A–B has the largest CMI (ln 2); oriented away from the root A.
        assert!(e.contains(&(2, 3)), "{e:?}");
        assert_eq!(e.len(), 5, "{e:?}");
        for v in 1..4 {
            assert!(r.dag.parents(v).len() <= 2);
        }
        // The class as root is refused.
        let e = TanParams {
            target: "C".into(),
            root: Some("C".into()),
        }
        .check()
        .unwrap_err()
        .to_string();
        assert!(e.contains("feature"), "{e}");
    }
}
