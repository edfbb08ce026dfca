//! Structural EM's expected counts against a hand computation (issue 32 §1, "Done when"):
//! the soft completion that the structure search scores holds, for every family with at most
//! one missing cell per row, exactly the expected counts `Σ_rows P(child, parents | row's
//! observed cells)` under the round's fitted network, computed here by enumerating the
//! missing cell's states through the network's joint probability.

use bnlab::data::dataset::Dataset;
use bnlab::data::missing::Incomplete;
use bnlab::infer::fit::Prior;
use bnlab::learn::structural_em::{structural_em, StructuralEmOptions};
use bnlab::network::bif::read_bif;
use bnlab::network::dag::Dag;
use bnlab::network::BayesNet;
use bnlab::score::counts::family_counts;

use super::common::network_path;

/// The joint probability of a full assignment under `net`.
fn joint(net: &BayesNet, x: &[usize]) -> f64 {
    (0..net.n())
        .map(|v| {
            let parents: Vec<usize> = net.cpts[v].parents.iter().map(|&p| x[p]).collect();
            let r = net.variables[v].cardinality();
            net.cpts[v].row(net.config_index(v, &parents), r)[x[v]]
        })
        .product()
}

/// Hand-computed expected counts of the family `child | parent` (`parent` `None`: no
/// parent) over rows with at most one missing cell: `[parent state][child state]`.
fn expected(
    net: &BayesNet,
    data: &Dataset,
    missing_of_row: &[Option<usize>],
    child: usize,
    parent: Option<usize>,
) -> Vec<Vec<f64>> {
    let rc = data.cardinality(child);
    let rp = parent.map_or(1, |p| data.cardinality(p));
    let mut out = vec![vec![0.0; rc]; rp];
    for (row, m) in missing_of_row.iter().enumerate() {
        let mut x: Vec<usize> = (0..data.n()).map(|v| data.codes(v).get(row)).collect();
        let states = m.map_or(1, |v| data.cardinality(v));
        let mut weights = Vec::with_capacity(states);
        for s in 0..states {
            if let Some(v) = *m {
                x[v] = s;
            }
            weights.push((x.clone(), joint(net, &x)));
        }
        let total: f64 = weights.iter().map(|(_, w)| w).sum();
        for (x, w) in weights {
            out[parent.map_or(0, |p| x[p])][x[child]] += w / total;
        }
    }
    out
}

#[test]
fn the_completion_holds_the_hand_computed_expected_counts_of_every_small_family() {
    use rand::{Rng, SeedableRng};
    let net = read_bif(network_path("asia")).unwrap();
    let data = bnlab::network::sample::sample(&net, 400, 11).unwrap();
    let n = data.n();
    // At most one missing cell per row (in 60 % of the rows), so no family of one or two
    // nodes has two missing cells in a row: there the completion is exact.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let missing_of_row: Vec<Option<usize>> = (0..data.rows())
        .map(|_| (rng.random::<f64>() < 0.6).then(|| rng.random_range(0..n)))
        .collect();
    let mut missing = vec![Vec::new(); n];
    for (row, m) in missing_of_row.iter().enumerate() {
        if let Some(v) = m {
            missing[*v].push(row);
        }
    }
    let inc = Incomplete::new(data.clone(), missing).unwrap();
    // The search is a callback: it returns the true DAG every round and keeps what it was
    // given, so round 2 scores the completion under the EM fit of that DAG, which is the
    // fit structural EM returns when the structure stops changing.
    let mut seen: Vec<Dataset> = Vec::new();
    let truth = net.dag.clone();
    let mut learn = |d: &Dataset| -> bnlab::Result<Dag> {
        seen.push(d.clone());
        Ok(truth.clone())
    };
    let r = structural_em(
        &inc,
        Prior::Mle,
        &StructuralEmOptions::default(),
        &mut learn,
    )
    .unwrap();
    assert!(r.converged);
    assert_eq!(
        seen.len(),
        2,
        "round 1 from the empty DAG, round 2 from the truth"
    );
    assert_eq!(r.dag.edges(), truth.edges());
    let fitted = &r.fit.fitted.net;
    assert_eq!(fitted.names(), data.names());
    let completion = &seen[1];
    let mut checked = 0;
    for child in 0..n {
        for parent in std::iter::once(None).chain((0..n).filter(|&p| p != child).map(Some)) {
            let want = expected(fitted, &data, &missing_of_row, child, parent);
            let parents: Vec<usize> = parent.into_iter().collect();
            let got = family_counts(completion, child, &parents);
            assert_eq!(got.r, data.cardinality(child));
            assert_eq!(got.table.len(), want.len() * got.r, "a dense table");
            for (j, row) in want.iter().enumerate() {
                for (k, &w) in row.iter().enumerate() {
                    let g = got.table[j * got.r + k];
                    assert!(
                        (g - w).abs() < 1e-9,
                        "{} | {parent:?}: cell ({j}, {k}) counts {g}, by hand {w}",
                        data.names()[child]
                    );
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, n * n);
    // The hand counts are not the observed counts: missing cells moved weight.
    let plain = family_counts(&data, 0, &[]);
    let soft = family_counts(completion, 0, &[]);
    assert!(plain
        .table
        .iter()
        .zip(&soft.table)
        .any(|(a, b)| (a - b).abs() > 1e-6));
}
