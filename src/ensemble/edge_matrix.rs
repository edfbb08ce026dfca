//! The edge-average matrix: for every ordered pair i→j, the (weighted) share of runs that
//! produced the arc, among the runs whose node subset holds both i and j.
//!
//! Also derived, as bnlearn's `strength` / `direction`: the undirected strength of a pair
//! (share of runs with i→j or j→i) and the direction share (of those, the share with i→j).

use serde::{Deserialize, Serialize};

use crate::network::dag::Dag;
use crate::{Error, Result};

/// The least share of the runs holding a pair that each direction needs for the pair to
/// count as oriented both ways ([`EdgeMatrix::both_ways`]).
pub const BOTH_WAYS_SHARE: f64 = 0.2;

/// How runs are weighted in the matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Weighting {
    /// Every run counts 1 (the thesis).
    #[default]
    Uniform,
    /// A run counts exp(score − best score of its group): runs on the same data and subset
    /// are weighted like posterior model probabilities under the score (BIC ≈ log evidence).
    Score,
}

/// How each run's arcs are credited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Counting {
    /// Count the DAG's arcs as they are (the thesis).
    #[default]
    Dag,
    /// Count the run's CPDAG: compelled arcs fully, reversible (undirected) edges half to
    /// each direction, so Markov-equivalent runs contribute the same.
    Equivalence,
}

/// One finished run as the matrix sees it: its arcs (global indices), the nodes it covered,
/// a weight group (runs on the same data variant and subset) and its score.
#[derive(Debug, Clone, PartialEq)]
pub struct RunArcs {
    /// Node subset of the run (global indices).
    pub subset: Vec<usize>,
    /// Directed credits (from, to, amount in [0, 1]) in global indices.
    pub credits: Vec<(usize, usize, f64)>,
    /// Runs in the same group are compared for score weighting.
    pub group: usize,
    /// The run's score.
    pub score: f64,
}

impl RunArcs {
    /// Credits every arc of a DAG over `subset` (the DAG's node k is `subset[k]`) fully.
    pub fn from_dag(dag: &Dag, subset: &[usize], group: usize, score: f64) -> Self {
        Self::from_edges(&dag.edges(), subset, group, score)
    }

    /// Like [`RunArcs::from_dag`], from a run's arcs (local indices).
    pub fn from_edges(
        edges: &[(usize, usize)],
        subset: &[usize],
        group: usize,
        score: f64,
    ) -> Self {
        RunArcs {
            subset: subset.to_vec(),
            credits: edges
                .iter()
                .map(|&(a, b)| (subset[a], subset[b], 1.0))
                .collect(),
            group,
            score,
        }
    }
}

/// Builds an [`EdgeMatrix`] from runs added one at a time, in plan order (the same sums in
/// the same order as [`EdgeMatrix::from_runs`], without holding every run's credits).
#[derive(Debug, Clone)]
pub struct MatrixBuilder {
    names: Vec<String>,
    weighting: Weighting,
    best: std::collections::BTreeMap<usize, f64>,
    num: Vec<Vec<f64>>,
    den: Vec<Vec<f64>>,
    support: Vec<Vec<usize>>,
    runs: usize,
}

impl MatrixBuilder {
    /// A builder for runs whose (group, score) are `scores` (every run that will be added;
    /// score weighting needs each group's best score first).
    pub fn new(
        names: Vec<String>,
        weighting: Weighting,
        scores: impl Iterator<Item = (usize, f64)>,
    ) -> Result<Self> {
        let n = names.len();
        let mut best: std::collections::BTreeMap<usize, f64> = Default::default();
        for (group, score) in scores {
            if !score.is_finite() && weighting == Weighting::Score {
                return Err(Error::inconsistent(
                    "score weighting needs finite run scores",
                ));
            }
            let e = best.entry(group).or_insert(f64::NEG_INFINITY);
            *e = e.max(score);
        }
        Ok(MatrixBuilder {
            names,
            weighting,
            best,
            num: vec![vec![0.0; n]; n],
            den: vec![vec![0.0; n]; n],
            support: vec![vec![0usize; n]; n],
            runs: 0,
        })
    }

    /// Adds one run.
    pub fn add(&mut self, r: &RunArcs) {
        let w = match self.weighting {
            Weighting::Uniform => 1.0,
            Weighting::Score => {
                (r.score - self.best.get(&r.group).copied().unwrap_or(r.score)).exp()
            }
        };
        for &i in &r.subset {
            for &j in &r.subset {
                if i != j {
                    self.den[i][j] += w;
                    self.support[i][j] += 1;
                }
            }
        }
        for &(a, b, c) in &r.credits {
            self.num[a][b] += w * c;
        }
        self.runs += 1;
    }

    /// The matrix.
    pub fn finish(self) -> EdgeMatrix {
        let n = self.names.len();
        let share = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if self.den[i][j] > 0.0 {
                            self.num[i][j] / self.den[i][j]
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        EdgeMatrix {
            names: self.names,
            share,
            support: self.support,
            runs: self.runs,
        }
    }
}

/// The edge-average matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EdgeMatrix {
    /// Node names.
    pub names: Vec<String>,
    /// `share[i][j]`: weighted share of runs with i→j among runs covering both.
    pub share: Vec<Vec<f64>>,
    /// `support[i][j]`: number of runs whose subset holds both i and j.
    pub support: Vec<Vec<usize>>,
    /// Number of runs counted.
    pub runs: usize,
}

impl EdgeMatrix {
    /// Builds the matrix from runs. Runs are summed in the order given, so the same runs in
    /// the same order give bit-identical matrices.
    pub fn from_runs(names: Vec<String>, runs: &[RunArcs], weighting: Weighting) -> Result<Self> {
        let scores = runs.iter().map(|r| (r.group, r.score));
        let mut m = MatrixBuilder::new(names, weighting, scores)?;
        for r in runs {
            m.add(r);
        }
        Ok(m.finish())
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.names.len()
    }

    /// Undirected strength of the pair: share(i→j) + share(j→i) (at most 1 for DAG runs).
    pub fn strength(&self, i: usize, j: usize) -> f64 {
        (self.share[i][j] + self.share[j][i]).min(1.0)
    }

    /// Direction share: of the runs with the pair adjacent, the share with i→j (0 if never adjacent).
    pub fn direction(&self, i: usize, j: usize) -> f64 {
        let s = self.share[i][j] + self.share[j][i];
        if s > 0.0 {
            self.share[i][j] / s
        } else {
            0.0
        }
    }

    /// Whether the runs orient the pair both ways: each direction in at least
    /// [`BOTH_WAYS_SHARE`] of the runs holding the pair (shares are already per run holding
    /// the pair). The data cannot decide such a direction; the expert can, by forcing an arc.
    pub fn both_ways(&self, i: usize, j: usize) -> bool {
        i != j && self.share[i][j] >= BOTH_WAYS_SHARE && self.share[j][i] >= BOTH_WAYS_SHARE
    }

    /// The pairs `(i, j)`, `i < j`, that the runs orient both ways (see [`Self::both_ways`]).
    pub fn both_ways_pairs(&self) -> Vec<(usize, usize)> {
        let n = self.n();
        (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| self.both_ways(i, j))
            .collect()
    }

    /// bnlearn-style strength table: `from,to,strength,direction` for every ordered pair.
    pub fn strength_csv(&self) -> String {
        let mut out = String::from("from,to,strength,direction\n");
        for i in 0..self.n() {
            for j in 0..self.n() {
                if i != j {
                    out.push_str(&format!(
                        "{},{},{},{}\n",
                        csv_field(&self.names[i]),
                        csv_field(&self.names[j]),
                        self.strength(i, j),
                        self.direction(i, j)
                    ));
                }
            }
        }
        out
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("N{i}")).collect()
    }

    #[test]
    fn both_ways_needs_each_direction_in_a_fifth_of_the_runs_holding_the_pair() {
        // 10 runs on {0, 1}: 2 with 0 -> 1 (exactly 20 %), 7 with 1 -> 0, 1 with neither;
        // 5 runs on {0, 1, 2} with 2 -> 0, and 1 run with 0 -> 2: 0 -> 2 at 1/6 < 20 %.
        let mut runs = Vec::new();
        for k in 0..10 {
            let arcs: &[(usize, usize)] = match k {
                0 | 1 => &[(0, 1)],
                9 => &[],
                _ => &[(1, 0)],
            };
            runs.push(RunArcs::from_dag(
                &Dag::from_edges(2, arcs).unwrap(),
                &[0, 1],
                0,
                0.0,
            ));
        }
        for k in 0..6 {
            let arcs: &[(usize, usize)] = if k == 0 { &[(0, 2)] } else { &[(2, 0)] };
            runs.push(RunArcs::from_dag(
                &Dag::from_edges(3, arcs).unwrap(),
                &[0, 1, 2],
                1,
                0.0,
            ));
        }
        let m = EdgeMatrix::from_runs(names(3), &runs, Weighting::Uniform).unwrap();
        // Pair {0, 1} is held by all 16 runs: 2/16 one way, 7/16 the other.
        assert_eq!(m.share[0][1], 2.0 / 16.0);
        assert!(!m.both_ways(0, 1));
        // Only the runs holding the pair count: on the 6 runs holding {0, 2}, 1/6 and 5/6.
        assert_eq!(m.support[0][2], 6);
        assert!(!m.both_ways(0, 2));
        // Drop the 6 three-node runs: {0, 1} is 2/10 = 20 % and 7/10: both ways.
        let m = EdgeMatrix::from_runs(names(3), &runs[..10], Weighting::Uniform).unwrap();
        assert_eq!(m.share[0][1], 0.2);
        assert!(m.both_ways(0, 1));
        assert_eq!(m.both_ways_pairs(), vec![(0, 1)]);
    }

    #[test]
    fn shares_count_only_runs_covering_the_pair() {
        let d1 = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let d2 = Dag::from_edges(3, &[(1, 0)]).unwrap();
        // A run on subset {0, 2} (its local node 0 is global 0, local 1 is global 2).
        let d3 = Dag::from_edges(2, &[(0, 1)]).unwrap();
        let runs = vec![
            RunArcs::from_dag(&d1, &[0, 1, 2], 0, -10.0),
            RunArcs::from_dag(&d2, &[0, 1, 2], 0, -12.0),
            RunArcs::from_dag(&d3, &[0, 2], 1, -5.0),
        ];
        let m = EdgeMatrix::from_runs(names(3), &runs, Weighting::Uniform).unwrap();
        assert_eq!(m.share[0][1], 0.5);
        assert_eq!(m.share[1][0], 0.5);
        assert_eq!(m.share[1][2], 0.5);
        assert_eq!(m.support[1][2], 2);
        assert!((m.share[0][2] - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(m.strength(0, 1), 1.0);
        assert_eq!(m.direction(0, 1), 0.5);
        // Score weighting: within group 0, run 2 weighs exp(-2).
        let w = EdgeMatrix::from_runs(names(3), &runs, Weighting::Score).unwrap();
        let e = (-2.0f64).exp();
        assert!((w.share[0][1] - 1.0 / (1.0 + e)).abs() < 1e-15);
        assert!((w.share[0][2] - 1.0 / (2.0 + e)).abs() < 1e-15);
        // 0 <-> 1 split 50/50: both ways; 1 -> 2 only one way; 0 -> 2 one way.
        assert!(m.both_ways(0, 1) && m.both_ways(1, 0));
        assert!(!m.both_ways(1, 2) && !m.both_ways(0, 2) && !m.both_ways(0, 0));
        assert_eq!(m.both_ways_pairs(), vec![(0, 1)]);
        assert!(m
            .strength_csv()
            .starts_with("from,to,strength,direction\nN0,N1,1,0.5\n"));
    }
}
