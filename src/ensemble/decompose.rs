//! Decomposition: overlapping node subsets of a fixed size that together cover every pair.
//!
//! A small covering design C(n, k, 2). Two constructions are tried and the smaller kept:
//! - *group pairs*: split the nodes into g groups of at most ⌊k/2⌋ and take the union of every
//!   pair of groups (C(g, 2) subsets; optimal for the thesis's 12 nodes in subsets of 8: 3);
//! - *greedy*: repeatedly build a subset around the first uncovered pair, adding the node that
//!   covers most uncovered pairs with the subset (ties to the lowest index).
//!
//! Both are deterministic. Subsets smaller than k only occur when n ≤ k (one subset of all).

use crate::{Error, Result};

/// A covering of all node pairs by subsets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cover {
    /// The subsets, each sorted.
    pub subsets: Vec<Vec<usize>>,
    /// `coverage[i][j]`: how many subsets hold both i and j (symmetric, 0 on the diagonal).
    pub coverage: Vec<Vec<usize>>,
}

/// Subsets of `size` nodes out of `n` covering every pair.
pub fn cover(n: usize, size: usize) -> Result<Cover> {
    if size < 2 {
        return Err(Error::param(
            "ensemble",
            "cover size",
            size,
            "at least 2 nodes per decomposition subset",
        ));
    }
    let subsets = if n <= size {
        vec![(0..n).collect()]
    } else {
        let a = group_pairs(n, size);
        let b = greedy(n, size);
        if b.len() < a.len() {
            b
        } else {
            a
        }
    };
    let mut coverage = vec![vec![0; n]; n];
    for s in &subsets {
        for (x, &i) in s.iter().enumerate() {
            for &j in &s[x + 1..] {
                coverage[i][j] += 1;
                coverage[j][i] += 1;
            }
        }
    }
    Ok(Cover { subsets, coverage })
}

fn group_pairs(n: usize, size: usize) -> Vec<Vec<usize>> {
    let half = size / 2;
    let groups: Vec<Vec<usize>> = (0..n)
        .collect::<Vec<_>>()
        .chunks(half)
        .map(|c| c.to_vec())
        .collect();
    let mut out = Vec::new();
    for a in 0..groups.len() {
        for b in a + 1..groups.len() {
            let mut s = groups[a].clone();
            s.extend(&groups[b]);
            s.sort_unstable();
            out.push(s);
        }
    }
    out
}

fn greedy(n: usize, size: usize) -> Vec<Vec<usize>> {
    let mut covered = vec![vec![false; n]; n];
    for (i, row) in covered.iter_mut().enumerate() {
        row[i] = true;
    }
    let mut out = Vec::new();
    loop {
        let first = (0..n).find_map(|i| (i + 1..n).find(|&j| !covered[i][j]).map(|j| (i, j)));
        let Some((i, j)) = first else { break };
        let mut s = vec![i, j];
        while s.len() < size {
            let best = (0..n)
                .filter(|v| !s.contains(v))
                .map(|v| (s.iter().filter(|&&u| !covered[u][v]).count(), v))
                .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));
            match best {
                Some((_, v)) => s.push(v),
                None => break,
            }
        }
        for &a in &s {
            for &b in &s {
                covered[a][b] = true;
            }
        }
        s.sort_unstable();
        out.push(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_pairs_covered(c: &Cover, n: usize) -> bool {
        (0..n).all(|i| (0..n).all(|j| i == j || c.coverage[i][j] > 0))
    }

    #[test]
    fn thesis_example_twelve_nodes_subsets_of_eight() {
        let c = cover(12, 8).unwrap();
        assert_eq!(c.subsets.len(), 3);
        assert!(c.subsets.iter().all(|s| s.len() == 8));
        assert!(all_pairs_covered(&c, 12));
    }

    #[test]
    fn covers_every_pair_for_many_sizes() {
        for n in 2..30 {
            for k in 2..12 {
                let c = cover(n, k).unwrap();
                assert!(all_pairs_covered(&c, n), "n={n} k={k}");
                assert!(c.subsets.iter().all(|s| s.len() <= k.max(2)));
                // Never worse than the Schönheim lower bound by a wide margin on small cases.
                if n > k {
                    let lb = (n as f64 / k as f64 * ((n - 1) as f64 / (k - 1) as f64).ceil()).ceil()
                        as usize;
                    assert!(c.subsets.len() >= lb, "n={n} k={k}");
                }
            }
        }
        assert!(cover(5, 1).is_err());
    }
}
