//! The confusion matrix of a classifier: rows are true states, columns predicted states.
//!
//! The prediction of a row is the argmax of its posterior; ties go to the lowest state index
//! ([`argmax`]). Besides the argmax counts the matrix keeps the *mean posterior* per true
//! state: row `i` is the average posterior over the rows whose true state is `i` (it sums to
//! one; it is all zeros for a state with no rows). Accuracy is the share of rows predicted
//! correctly; per-state accuracy is that share among the rows of one true state (recall),
//! absent (`null` in JSON) for a state with no rows.
//!
//! JSON (ARCHITECTURE.md, "File formats"): `{"target","states","counts","mean_posterior","accuracy",
//! "per_state":{state: accuracy}}`, plus `"rows"`.

use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The index of the largest value; ties (and an empty slice) give the lowest index.
pub fn argmax(p: &[f64]) -> usize {
    let mut best = 0;
    for (k, &x) in p.iter().enumerate() {
        if x > p[best] {
            best = k;
        }
    }
    best
}

/// A confusion matrix with mean posteriors (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ConfusionMatrix {
    /// Target variable.
    pub target: String,
    /// Target states (row and column labels).
    pub states: Vec<String>,
    /// `counts[true][predicted]`.
    pub counts: Vec<Vec<u64>>,
    /// `mean_posterior[true][state]`.
    pub mean_posterior: Vec<Vec<f64>>,
}

impl ConfusionMatrix {
    /// Builds the matrix from true states and one posterior per row.
    pub fn from_posteriors(
        target: &str,
        states: Vec<String>,
        truth: &[usize],
        posteriors: &[Vec<f64>],
    ) -> Result<Self> {
        let r = states.len();
        if truth.len() != posteriors.len() {
            return Err(Error::inconsistent(format!(
                "{} true states but {} posteriors",
                truth.len(),
                posteriors.len()
            )));
        }
        let mut counts = vec![vec![0u64; r]; r];
        let mut sums = vec![vec![0.0; r]; r];
        for (row, (&t, p)) in truth.iter().zip(posteriors).enumerate() {
            if t >= r || p.len() != r {
                return Err(Error::inconsistent(format!(
                    "row {}: true state {t} or posterior of length {} does not fit {r} states",
                    row + 1,
                    p.len()
                )));
            }
            counts[t][argmax(p)] += 1;
            for (s, x) in sums[t].iter_mut().zip(p) {
                *s += x;
            }
        }
        let mean_posterior = row_means(sums, &counts);
        Ok(ConfusionMatrix {
            target: target.to_string(),
            states,
            counts,
            mean_posterior,
        })
    }

    /// The matrix of the union of disjoint row sets from their matrices (the folds of a
    /// cross-validation): counts added, and each true state's mean posterior the mean of the
    /// parts' weighted by their rows of that state, summed in the order given. The parts
    /// must share the target and its states.
    pub fn pooled(parts: &[ConfusionMatrix]) -> Result<Self> {
        let Some(first) = parts.first() else {
            return Err(Error::no_data("no confusion matrices to pool"));
        };
        let r = first.states.len();
        let mut counts = vec![vec![0u64; r]; r];
        let mut sums = vec![vec![0.0; r]; r];
        for (i, m) in parts.iter().enumerate() {
            if m.target != first.target || m.states != first.states {
                return Err(Error::inconsistent(format!(
                    "cannot pool confusion matrices of different targets or states: part {} \
                     has {} ({}), part 1 {} ({})",
                    i + 1,
                    m.target,
                    m.states.join(", "),
                    first.target,
                    first.states.join(", ")
                )));
            }
            for t in 0..r {
                let n: u64 = m.counts[t].iter().sum();
                for s in 0..r {
                    counts[t][s] += m.counts[t][s];
                    sums[t][s] += m.mean_posterior[t][s] * n as f64;
                }
            }
        }
        let mean_posterior = row_means(sums, &counts);
        Ok(ConfusionMatrix {
            target: first.target.clone(),
            states: first.states.clone(),
            counts,
            mean_posterior,
        })
    }

    /// Rows whose most probable state is the true one (the diagonal).
    pub fn correct(&self) -> u64 {
        (0..self.states.len()).map(|i| self.counts[i][i]).sum()
    }

    /// Number of rows.
    pub fn rows(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// Share of rows predicted correctly (0 when there are no rows).
    pub fn accuracy(&self) -> f64 {
        let n = self.rows();
        if n == 0 {
            return 0.0;
        }
        let hit: u64 = (0..self.states.len()).map(|i| self.counts[i][i]).sum();
        hit as f64 / n as f64
    }

    /// Per true state: the share of its rows predicted correctly (`None` without rows).
    pub fn per_state(&self) -> Vec<Option<f64>> {
        self.counts
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let n: u64 = row.iter().sum();
                (n > 0).then(|| row[i] as f64 / n as f64)
            })
            .collect()
    }
}

impl Serialize for ConfusionMatrix {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        struct PerState<'a>(&'a [String], Vec<Option<f64>>);
        impl Serialize for PerState<'_> {
            fn serialize<S: serde::Serializer>(
                &self,
                s: S,
            ) -> std::result::Result<S::Ok, S::Error> {
                let mut m = s.serialize_map(Some(self.0.len()))?;
                for (k, v) in self.0.iter().zip(&self.1) {
                    m.serialize_entry(k, v)?;
                }
                m.end()
            }
        }
        let mut m = s.serialize_map(Some(7))?;
        m.serialize_entry("target", &self.target)?;
        m.serialize_entry("states", &self.states)?;
        m.serialize_entry("counts", &self.counts)?;
        m.serialize_entry("mean_posterior", &self.mean_posterior)?;
        m.serialize_entry("accuracy", &self.accuracy())?;
        m.serialize_entry("per_state", &PerState(&self.states, self.per_state()))?;
        m.serialize_entry("rows", &self.rows())?;
        m.end()
    }
}

/// The stored fields; accuracy figures are derived, so they are ignored when reading.
#[derive(Deserialize)]
struct Stored {
    target: String,
    states: Vec<String>,
    counts: Vec<Vec<u64>>,
    mean_posterior: Vec<Vec<f64>>,
}

impl<'de> Deserialize<'de> for ConfusionMatrix {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = Stored::deserialize(d)?;
        let r = s.states.len();
        if s.counts.len() != r
            || s.mean_posterior.len() != r
            || s.counts.iter().any(|x| x.len() != r)
            || s.mean_posterior.iter().any(|x| x.len() != r)
        {
            return Err(serde::de::Error::custom(format!(
                "confusion matrix: counts and mean_posterior must be {r} x {r}"
            )));
        }
        Ok(ConfusionMatrix {
            target: s.target,
            states: s.states,
            counts: s.counts,
            mean_posterior: s.mean_posterior,
        })
    }
}

/// Each true state's summed posteriors divided by its rows (zeros for a state with none).
fn row_means(sums: Vec<Vec<f64>>, counts: &[Vec<u64>]) -> Vec<Vec<f64>> {
    sums.into_iter()
        .zip(counts)
        .map(|(row, c)| {
            let n: u64 = c.iter().sum();
            if n == 0 {
                vec![0.0; row.len()]
            } else {
                row.into_iter().map(|x| x / n as f64).collect()
            }
        })
        .collect()
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argmax_ties_go_to_the_lowest_index() {
        assert_eq!(argmax(&[0.2, 0.4, 0.4]), 1);
        assert_eq!(argmax(&[0.5, 0.5]), 0);
        assert_eq!(argmax(&[0.1, 0.2, 0.7]), 2);
    }

    /// Hand-computed: 3 states, 5 rows.
    #[test]
    fn tiny_case_by_hand() {
        let truth = [0, 0, 1, 2, 2];
        let post = vec![
            vec![0.8, 0.1, 0.1], // -> 0 (right)
            vec![0.3, 0.3, 0.4], // -> 2 (wrong)
            vec![0.5, 0.5, 0.0], // tie -> 0 (wrong)
            vec![0.0, 0.2, 0.8], // -> 2 (right)
            vec![0.1, 0.1, 0.8], // -> 2 (right)
        ];
        let states: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let m = ConfusionMatrix::from_posteriors("T", states, &truth, &post).unwrap();
        assert_eq!(m.counts, vec![vec![1, 0, 1], vec![1, 0, 0], vec![0, 0, 2]]);
        assert!((m.accuracy() - 0.6).abs() < 1e-15);
        assert_eq!(m.per_state(), vec![Some(0.5), Some(0.0), Some(1.0)]);
        let mp = &m.mean_posterior;
        let want = [[0.55, 0.2, 0.25], [0.5, 0.5, 0.0], [0.05, 0.15, 0.8]];
        for i in 0..3 {
            for j in 0..3 {
                assert!((mp[i][j] - want[i][j]).abs() < 1e-12, "{mp:?}");
            }
            assert!((mp[i].iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        let j = serde_json::to_value(&m).unwrap();
        assert_eq!(j["target"], "T");
        assert_eq!(j["counts"][0][2], 1);
        assert_eq!(j["accuracy"], 0.6);
        assert_eq!(j["per_state"]["b"], 0.0);
        assert_eq!(j["per_state"]["c"], 1.0);
        let keys: Vec<&String> = j.as_object().unwrap().keys().collect();
        assert_eq!(
            keys,
            [
                "target",
                "states",
                "counts",
                "mean_posterior",
                "accuracy",
                "per_state",
                "rows"
            ]
        );
        let back: ConfusionMatrix = serde_json::from_value(j).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn pooling_equals_the_matrix_of_all_rows() {
        let states: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
        let truth = [0, 0, 1, 1, 1, 0];
        let post = vec![
            vec![0.9, 0.1],
            vec![0.4, 0.6],
            vec![0.2, 0.8],
            vec![0.7, 0.3],
            vec![0.5, 0.5],
            vec![0.6, 0.4],
        ];
        let all = ConfusionMatrix::from_posteriors("T", states.clone(), &truth, &post).unwrap();
        let a =
            ConfusionMatrix::from_posteriors("T", states.clone(), &truth[..2], &post[..2]).unwrap();
        // The second part has no row of state a but the last.
        let b =
            ConfusionMatrix::from_posteriors("T", states.clone(), &truth[2..], &post[2..]).unwrap();
        let p = ConfusionMatrix::pooled(&[a.clone(), b]).unwrap();
        assert_eq!(p.counts, all.counts);
        assert_eq!((p.correct(), p.rows()), (3, 6));
        for i in 0..2 {
            for j in 0..2 {
                assert!((p.mean_posterior[i][j] - all.mean_posterior[i][j]).abs() < 1e-15);
            }
        }
        let other = ConfusionMatrix::from_posteriors("U", states, &[0], &[vec![1.0, 0.0]]).unwrap();
        assert!(ConfusionMatrix::pooled(&[a, other]).is_err());
        assert!(ConfusionMatrix::pooled(&[]).is_err());
    }

    #[test]
    fn state_without_rows_and_bad_input() {
        let states: Vec<String> = vec!["a".into(), "b".into()];
        let m =
            ConfusionMatrix::from_posteriors("T", states.clone(), &[0], &[vec![0.9, 0.1]]).unwrap();
        assert_eq!(m.per_state(), vec![Some(1.0), None]);
        assert_eq!(m.mean_posterior[1], vec![0.0, 0.0]);
        let j = serde_json::to_value(&m).unwrap();
        assert!(j["per_state"]["b"].is_null());
        assert!(
            ConfusionMatrix::from_posteriors("T", states.clone(), &[2], &[vec![0.5, 0.5]]).is_err()
        );
        assert!(ConfusionMatrix::from_posteriors("T", states, &[0, 1], &[vec![0.5, 0.5]]).is_err());
    }
}
