//! CPDAGs, DAG extensions and structure comparison against brute force and known graphs.

use std::collections::{BTreeMap, BTreeSet};

use bnlab::network::compare::{compare, cpdag_shd};
use bnlab::network::cpdag::{cpdag, extend, markov_equivalent, meek, v_structures, Pdag};
use bnlab::network::Dag;
use proptest::prelude::*;

/// Every DAG on `n` nodes: each unordered pair absent, forward or backward, acyclic kept.
fn all_dags(n: usize) -> Vec<Dag> {
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .collect();
    let total = 3usize.pow(pairs.len() as u32);
    let mut out = Vec::new();
    for code in 0..total {
        let mut c = code;
        let mut arcs = Vec::new();
        for &(a, b) in &pairs {
            match c % 3 {
                1 => arcs.push((a, b)),
                2 => arcs.push((b, a)),
                _ => {}
            }
            c /= 3;
        }
        if let Ok(d) = Dag::from_edges(n, &arcs) {
            out.push(d);
        }
    }
    out
}

type Signature = (BTreeSet<(usize, usize)>, BTreeSet<(usize, usize, usize)>);

/// Skeleton and v-structures computed directly from the arc list (independent of the crate).
fn signature(d: &Dag) -> Signature {
    let arcs = d.edges();
    let adj = |a: usize, b: usize| arcs.contains(&(a, b)) || arcs.contains(&(b, a));
    let skel = arcs.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
    let mut vs = BTreeSet::new();
    for &(a, c) in &arcs {
        for &(b, c2) in &arcs {
            if c == c2 && a < b && !adj(a, b) {
                vs.insert((a, c, b));
            }
        }
    }
    (skel, vs)
}

/// The CPDAG rebuilt as v-structures plus Meek's rules (a second, independent route).
fn cpdag_by_meek(d: &Dag) -> Pdag {
    let vs: BTreeSet<(usize, usize)> = v_structures(d)
        .into_iter()
        .flat_map(|(a, c, b)| [(a, c), (b, c)])
        .collect();
    let directed: Vec<(usize, usize)> = vs.iter().copied().collect();
    let undirected: Vec<(usize, usize)> =
        d.edges().into_iter().filter(|e| !vs.contains(e)).collect();
    let mut g = Pdag::from_edges(d.n(), &directed, &undirected).unwrap();
    meek(&mut g);
    g
}

#[test]
fn dag_and_class_counts_on_three_and_four_nodes() {
    // Known counts: 25 / 543 labelled DAGs, 11 / 185 Markov equivalence classes.
    for (n, dags, classes) in [(3, 25, 11), (4, 543, 185)] {
        let all = all_dags(n);
        assert_eq!(all.len(), dags);
        let distinct: BTreeSet<String> = all.iter().map(|d| format!("{:?}", cpdag(d))).collect();
        assert_eq!(distinct.len(), classes, "n = {n}");
    }
}

#[test]
fn same_cpdag_iff_same_skeleton_and_v_structures_brute_force() {
    for n in [3, 4] {
        let all = all_dags(n);
        let cps: Vec<Pdag> = all.iter().map(cpdag).collect();
        let sigs: Vec<_> = all.iter().map(signature).collect();
        for i in 0..all.len() {
            for j in 0..all.len() {
                let same_sig = sigs[i] == sigs[j];
                assert_eq!(cps[i] == cps[j], same_sig, "{:?} vs {:?}", all[i], all[j]);
                assert_eq!(markov_equivalent(&all[i], &all[j]), same_sig);
                assert_eq!(cpdag_shd(&cps[i], &cps[j]).unwrap() == 0, same_sig);
            }
        }
    }
}

#[test]
fn cpdag_marks_are_exactly_the_invariant_arcs_of_the_class() {
    // Directed in the CPDAG iff every member of the class has the arc that way; undirected
    // iff the class has both orientations: the definition of compelled, by brute force.
    for n in [3, 4] {
        let all = all_dags(n);
        let mut classes: BTreeMap<String, Vec<&Dag>> = BTreeMap::new();
        for d in &all {
            classes
                .entry(format!("{:?}", cpdag(d)))
                .or_default()
                .push(d);
        }
        for members in classes.values() {
            let c = cpdag(members[0]);
            for (a, b) in members[0].edges() {
                let all_same = members.iter().all(|m| m.has_edge(a, b));
                assert_eq!(c.is_directed(a, b), all_same, "{:?}", members[0]);
                assert_eq!(c.is_undirected(a, b), !all_same);
            }
            assert_eq!(c.edge_count(), members[0].edge_count());
        }
    }
}

#[test]
fn extension_and_meek_route_agree_on_all_small_dags() {
    for n in [3, 4] {
        for d in all_dags(n) {
            let c = cpdag(&d);
            let e = extend(&c).unwrap();
            assert!(markov_equivalent(&e, &d), "{d:?} -> {e:?}");
            assert_eq!(signature(&e), signature(&d));
            assert_eq!(cpdag(&e), c);
            assert_eq!(cpdag_by_meek(&d), c, "{d:?}");
        }
    }
}

/// The ASIA network structure (asia.bif): asia, tub, smoke, lung, bronc, either, xray, dysp.
pub fn asia_dag() -> Dag {
    Dag::from_edges(
        8,
        &[
            (0, 1),
            (2, 3),
            (2, 4),
            (1, 5),
            (3, 5),
            (5, 6),
            (5, 7),
            (4, 7),
        ],
    )
    .unwrap()
}

#[test]
fn asia_cpdag_has_the_known_compelled_arcs() {
    let c = cpdag(&asia_dag());
    // tub -> either <- lung and either -> dysp <- bronc are v-structures; either -> xray
    // follows by R1. asia - tub, smoke - lung, smoke - bronc stay reversible.
    assert_eq!(
        c.directed_edges(),
        vec![(1, 5), (3, 5), (4, 7), (5, 6), (5, 7)]
    );
    assert_eq!(c.undirected_edges(), vec![(0, 1), (2, 3), (2, 4)]);
    assert_eq!(v_structures(&asia_dag()), vec![(1, 5, 3), (4, 7, 5)]);
}

#[test]
fn compare_on_asia_variants() {
    let truth = asia_dag();
    // Reverse asia -> tub (same class), drop either -> xray, add smoke -> dysp.
    let mut learned = truth.clone();
    learned.try_reverse_edge(0, 1).unwrap();
    learned.remove_edge(5, 6);
    learned.try_add_edge(2, 7).unwrap();
    let c = compare(&learned, &truth).unwrap();
    assert_eq!(c.missing_arcs, vec![(5, 6)]);
    assert_eq!(c.extra_arcs, vec![(2, 7)]);
    assert_eq!(c.reversed_arcs, vec![(0, 1)]);
    assert_eq!(c.shd, 3);
    // CPDAG of learned: v-structures tub -> either <- lung, either -> dysp <- bronc and
    // either -> dysp <- smoke (smoke - bronc stays undirected: shielded); asia - tub,
    // smoke - lung undirected as in the truth. Differences: {either, xray} missing and
    // {smoke, dysp} extra, every other pair has the same mark: 2.
    assert_eq!(c.cpdag_shd, 2);
}

fn random_dag(n: usize, bits: &[bool], perm: &[usize]) -> Dag {
    let mut arcs = Vec::new();
    let mut k = 0;
    for i in 0..n {
        for j in i + 1..n {
            if bits[k] {
                arcs.push((perm[i], perm[j]));
            }
            k += 1;
        }
    }
    Dag::from_edges(n, &arcs).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn extension_of_cpdag_is_markov_equivalent(
        n in 2usize..12,
        seed_bits in proptest::collection::vec(proptest::bool::weighted(0.3), 66),
        perm_keys in proptest::collection::vec(0u32..1000, 12),
    ) {
        let mut perm: Vec<usize> = (0..n).collect();
        perm.sort_by_key(|&i| (perm_keys[i], i));
        let d = random_dag(n, &seed_bits, &perm);
        let c = cpdag(&d);
        let e = extend(&c).unwrap();
        prop_assert_eq!(signature(&e), signature(&d));
        prop_assert!(markov_equivalent(&e, &d));
        prop_assert_eq!(cpdag(&e), c.clone());
        prop_assert_eq!(cpdag_by_meek(&d), c.clone());
        for (a, b) in c.directed_edges() {
            prop_assert!(d.has_edge(a, b));
        }
        prop_assert_eq!(compare(&e, &d).unwrap().cpdag_shd, 0);
    }
}
