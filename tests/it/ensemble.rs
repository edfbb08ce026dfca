//! Ensembles: determinism across thread counts and cache modes, decomposition, cancel,
//! thresholds on a known network.

use std::sync::atomic::AtomicBool;
use std::sync::mpsc;

use bnlab::data::Dataset;
use bnlab::ensemble::{
    run_ensemble, threshold_dag, CacheMode, Counting, EnsembleSpec, Event, Outcome, Roots,
    RunOptions, RunSettings, Subsets, Weighting,
};
use bnlab::learn::{Algo, Constraints};
use bnlab::network::{bif::read_bif, sample::sample};
use bnlab::score::ScoreKind;

use crate::common::network_path;

fn data(name: &str, rows: usize, seed: u64) -> (bnlab::network::BayesNet, Dataset) {
    let net = read_bif(network_path(name)).unwrap();
    let d = sample(&net, rows, seed).unwrap();
    (net, d)
}

fn spec(algo: &str, roots: Roots, restarts: usize) -> EnsembleSpec {
    EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name(algo).unwrap(),
            score: ScoreKind::Bic,
            roots,
            restarts,
            bootstrap: None,
            subsets: Subsets::All,
        },
        constraints: Constraints::default(),
        seed: 9,
    }
}

fn bits(m: &[Vec<f64>]) -> Vec<u64> {
    m.iter().flatten().map(|x| x.to_bits()).collect()
}

#[test]
fn matrices_are_bit_identical_for_1_2_and_4_threads_and_any_cache_mode() {
    let (_, d) = data("child", 3000, 4);
    let mut s = spec("gs-mwst", Roots::All, 2);
    s.runs.bootstrap = Some(2);
    let mut reference = None;
    for (threads, cache) in [
        (1, CacheMode::Shared),
        (2, CacheMode::Shared),
        (4, CacheMode::Shared),
        (2, CacheMode::PerRun),
        (2, CacheMode::Off),
    ] {
        let r = run_ensemble(&d, &s, &RunOptions { threads, cache }, None, None).unwrap();
        assert_eq!(r.finished(), 20 * 2 * 2);
        let m = r
            .matrix(d.names().to_vec(), Weighting::Uniform, Counting::Dag)
            .unwrap();
        let w = r
            .matrix(d.names().to_vec(), Weighting::Score, Counting::Equivalence)
            .unwrap();
        let b = (bits(&m.share), bits(&w.share));
        match &reference {
            None => reference = Some(b),
            Some(x) => assert_eq!(x, &b, "threads {threads} cache {cache:?}"),
        }
    }
}

#[test]
fn shared_cache_saves_local_score_computations() {
    let (_, d) = data("asia", 5000, 1);
    let s = spec("gs-mwst", Roots::All, 3);
    let shared = run_ensemble(
        &d,
        &s,
        &RunOptions {
            threads: 2,
            cache: CacheMode::Shared,
        },
        None,
        None,
    )
    .unwrap();
    let per_run = run_ensemble(
        &d,
        &s,
        &RunOptions {
            threads: 2,
            cache: CacheMode::PerRun,
        },
        None,
        None,
    )
    .unwrap();
    assert!(
        shared.cache.misses * 2 < per_run.cache.misses,
        "{:?} vs {:?}",
        shared.cache,
        per_run.cache
    );
}

#[test]
fn events_report_every_run_and_cancel_keeps_none_unfinished() {
    let (_, d) = data("asia", 2000, 2);
    let s = spec("gs-mwst", Roots::All, 1);
    let (tx, rx) = mpsc::channel();
    let r = run_ensemble(&d, &s, &RunOptions::default(), Some(tx), None).unwrap();
    let events: Vec<Event> = rx.into_iter().collect();
    assert_eq!(events[0], Event::Planned { runs: 8 });
    let finished = events
        .iter()
        .filter(|e| matches!(e, Event::Finished { .. }))
        .count();
    assert_eq!(finished, 8);
    assert_eq!(r.finished(), 8);
    let cancel = AtomicBool::new(true);
    let r = run_ensemble(&d, &s, &RunOptions::default(), None, Some(&cancel)).unwrap();
    assert!(r.outcomes.iter().all(|o| *o == Outcome::Cancelled));
    assert_eq!(r.finished(), 0);
}

#[test]
fn decomposition_learns_on_covering_subsets_and_merges_by_pair() {
    let (net, d) = data("asia", 20_000, 5);
    let mut s = spec("gs-mwst", Roots::All, 1);
    s.runs.subsets = Subsets::Cover { size: 6 };
    let r = run_ensemble(&d, &s, &RunOptions::default(), None, None).unwrap();
    let cover = r.plan.coverage.as_ref().unwrap();
    assert!(r.plan.subsets.len() >= 2);
    for i in 0..8 {
        for j in 0..8 {
            if i != j {
                assert!(cover[i][j] >= 1);
            }
        }
    }
    // Every run's subset has 6 nodes; runs = sum over subsets of their sizes (one per root).
    let expected: usize = r.plan.subsets.iter().map(Vec::len).sum();
    assert_eq!(r.finished(), expected);
    let m = r
        .matrix(d.names().to_vec(), Weighting::Uniform, Counting::Dag)
        .unwrap();
    // The support of a pair is the number of runs whose subset holds it.
    for i in 0..8 {
        for j in 0..8 {
            if i != j {
                let support: usize = r
                    .plan
                    .runs
                    .iter()
                    .filter(|run| {
                        let s = &r.plan.subsets[run.subset];
                        s.contains(&i) && s.contains(&j)
                    })
                    .count();
                assert_eq!(m.support[i][j], support);
            }
        }
    }
    // The strong arcs of ASIA show up in the merged matrix (either direction).
    let strength = |a: &str, b: &str| {
        let (x, y) = (d.require(a).unwrap(), d.require(b).unwrap());
        m.strength(x, y)
    };
    for (a, b) in [("either", "xray"), ("bronc", "dysp"), ("smoke", "bronc")] {
        assert!(strength(a, b) > 0.5, "{a}-{b}: {}", strength(a, b));
    }
    let _ = net;
}

#[test]
fn thresholded_alarm_ensemble_is_close_to_the_truth() {
    // gs-mwst over 8 roots on ALARM at 20 000 rows, threshold 0.5: the skeleton is nearly
    // right (greedy search on ALARM leaves many arcs reversed within equivalence classes, so
    // only adjacency errors are bounded: at most 10 of the 46 true arcs' pairs).
    let (net, d) = data("alarm", 20_000, 7);
    let roots: Vec<String> = d.names().iter().step_by(5).cloned().collect();
    let s = spec("gs-mwst", Roots::List(roots), 1);
    let r = run_ensemble(&d, &s, &RunOptions::default(), None, None).unwrap();
    let m = r
        .matrix(d.names().to_vec(), Weighting::Uniform, Counting::Dag)
        .unwrap();
    let th = threshold_dag(&m.share, 0.5, &[], &[], d.names()).unwrap();
    let cmp = bnlab::network::compare::compare(&th.dag, &net.dag).unwrap();
    // Measured in a random column order of the runs (seeded ties): 2 missing, 10 extra.
    assert!(cmp.missing + cmp.extra <= 14, "{cmp:?}");
    assert!(cmp.missing <= 3, "{cmp:?}");
}

/// CAR at 15 000 rows (the thesis's Table 3.8): GS+MWST from every root, threshold 0.75.
/// Measured: BatteryAge - Battery is in every run, 11 of 12 one way, so both rules keep it;
/// four of CAR's arcs are in every run but split 8/4 or 6/6 between their directions, so
/// only the undirected (bnlearn) rule keeps them, and then the skeleton is CAR's.
#[test]
fn car_all_roots_gs_mwst_at_three_quarters() {
    use bnlab::ensemble::{threshold_dag_with, Presence};
    let root = crate::common::root();
    let net = read_bif(root.join("data/car/car.bif")).unwrap();
    let d =
        bnlab::data::csv::read_discrete(root.join("data/car/car15000.csv"), Some(&net)).unwrap();
    let r = run_ensemble(
        &d,
        &spec("gs-mwst", Roots::All, 1),
        &RunOptions::default(),
        None,
        None,
    )
    .unwrap();
    assert_eq!(r.finished(), 12);
    let m = r
        .matrix(d.names().to_vec(), Weighting::Uniform, Counting::Dag)
        .unwrap();
    let truth = bnlab::network::Dag::from_edges(
        12,
        &net.dag
            .edges()
            .iter()
            .map(|&(a, b)| {
                (
                    d.require(&net.variables[a].name).unwrap(),
                    d.require(&net.variables[b].name).unwrap(),
                )
            })
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let name = |i: usize| d.names()[i].as_str();
    let runs_of = |a: &str, b: &str| {
        let (a, b) = (d.require(a).unwrap(), d.require(b).unwrap());
        (
            (m.share[a][b] * 12.0).round() as usize,
            (m.share[b][a] * 12.0).round() as usize,
        )
    };
    // BatteryAge - Battery is in every run, 11 of 12 runs one way: both rules keep it.
    assert_eq!(runs_of("Battery", "BatteryAge"), (11, 1));
    let directed = threshold_dag(&m.share, 0.75, &[], &[], d.names()).unwrap();
    let undirected =
        threshold_dag_with(&m.share, 0.75, Presence::Undirected, &[], &[], d.names()).unwrap();
    let (age, battery) = (
        d.require("BatteryAge").unwrap(),
        d.require("Battery").unwrap(),
    );
    assert!(directed.dag.has_edge(battery, age));
    assert!(undirected.dag.has_edge(battery, age));
    // The pairs only the undirected rule keeps: in every run, split 8/4 or 6/6.
    let mut only_undirected = Vec::new();
    for a in 0..12 {
        for b in a + 1..12 {
            let (u, dr) = (undirected.dag.adjacent(a, b), directed.dag.adjacent(a, b));
            assert!(u || !dr, "the directed rule keeps a subset");
            if u && !dr {
                only_undirected.push(format!("{}-{}", name(a), name(b)));
            }
        }
    }
    assert_eq!(
        only_undirected,
        [
            "FuelPump-FuelSubsys",
            "FuelLine-FuelSubsys",
            "FuelSubsys-Starts",
            "Spark-Starts"
        ]
    );
    assert_eq!(runs_of("FuelSubsys", "FuelPump"), (8, 4));
    assert_eq!(runs_of("FuelSubsys", "FuelLine"), (8, 4));
    assert_eq!(runs_of("FuelSubsys", "Starts"), (6, 6));
    assert_eq!(runs_of("Spark", "Starts"), (6, 6));
    // The directed rule misses those four of CAR's arcs; under the undirected rule the
    // skeleton is CAR's: every error is an orientation.
    let dc = bnlab::network::compare::compare(&directed.dag, &truth).unwrap();
    assert_eq!((dc.missing, dc.extra), (4, 0), "{dc:?}");
    let c = bnlab::network::compare::compare(&undirected.dag, &truth).unwrap();
    assert_eq!((c.missing, c.extra), (0, 0), "{c:?}");
    assert!(undirected.skipped.is_empty());
}

#[test]
fn finished_runs_are_held_as_packed_arcs_and_the_matrix_streams_them() {
    // ALARM: 37 nodes, 46 true arcs. A finished run holds its arcs in 4 bytes each, not two
    // lists per node (a Dag on 37 nodes alone held 1.8 KB of list headers).
    let (_, d) = data("alarm", 2000, 3);
    let mut s = spec("hc", Roots::Default, 3);
    s.runs.bootstrap = Some(2);
    let r = run_ensemble(&d, &s, &RunOptions::default(), None, None).unwrap();
    assert_eq!(r.finished(), 6);
    for o in &r.outcomes {
        let Outcome::Done { dag, .. } = o else {
            panic!("{o:?}")
        };
        assert_eq!(dag.heap_bytes(), 4 * dag.edge_count());
        assert_eq!(dag.to_dag().edges(), dag.edges());
    }
    let per_run = std::mem::size_of::<Outcome>();
    assert!(per_run <= 80, "{per_run} bytes per outcome");
    let planned = bnlab::ensemble::plan::run_bytes(37);
    assert!(planned <= 600, "{planned} bytes planned per run");
    // The streamed matrix is the one of the collected run credits, bit for bit.
    let names = d.names().to_vec();
    for (w, c) in [
        (Weighting::Uniform, Counting::Dag),
        (Weighting::Score, Counting::Equivalence),
    ] {
        let streamed = r.matrix(names.clone(), w, c).unwrap();
        let collected =
            bnlab::ensemble::EdgeMatrix::from_runs(names.clone(), &r.run_arcs(c), w).unwrap();
        assert_eq!(bits(&streamed.share), bits(&collected.share));
        assert_eq!(streamed.runs, 6);
    }
}
