//! GES: recovery of known networks, agreement with the exact optimum, constraints, cancel,
//! thread-count determinism and the CLI.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use bnlab::learn::exact::ExactParams;
use bnlab::learn::ges::{self, GesParams};
use bnlab::learn::{Algo, Constraints, LearnContext, LearnResult, Progress};
use bnlab::network::bif::read_bif;
use bnlab::network::compare::cpdag_shd;
use bnlab::network::cpdag::{cpdag, markov_equivalent};
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};

use crate::common::{bnlab, network_path};

fn ges_run(scorer: &Scorer, cons: &Constraints, p: &GesParams) -> LearnResult {
    ges::learn(
        &LearnContext::new(scorer, cons).unwrap(),
        &p.check().unwrap(),
    )
    .unwrap()
}

/// The CPDAG's undirected edges are the ones reported, and the DAG is one of its members.
fn assert_class_result(r: &LearnResult) {
    let c = cpdag(&r.dag);
    assert_eq!(c.undirected_edges(), r.undirected);
}

/// With plenty of rows GES finds the true CPDAG of small networks, with a BIC at least the
/// true DAG's (less rounding). On SURVEY (50 000 rows, seed 4) this needs the turning phase:
/// Chickering's two phases alone stop 4.9 nats below the true class, with `T -> R`.
#[test]
fn ges_recovers_true_cpdag_of_small_networks() {
    let none = Constraints::default();
    for (name, rows, seed) in [
        ("cancer", 50_000, 1),
        ("earthquake", 50_000, 2),
        ("sachs", 20_000, 3),
        ("child", 20_000, 4),
        ("survey", 50_000, 4),
    ] {
        let net = read_bif(network_path(name)).unwrap();
        let data = sample(&net, rows, seed).unwrap();
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let r = ges_run(&scorer, &none, &GesParams::default());
        let truth = scorer.total(&net.dag);
        let d = cpdag_shd(&cpdag(&r.dag), &cpdag(&net.dag)).unwrap();
        assert_eq!(d, 0, "{name}: CPDAG SHD {d}, learned {:?}", r.dag.edges());
        assert!(markov_equivalent(&r.dag, &net.dag), "{name}");
        assert!(
            r.score >= truth - 1e-6 * truth.abs(),
            "{name}: BIC {} < true {truth}",
            r.score
        );
        assert!((scorer.total(&r.dag) - r.score).abs() < 1e-6 * truth.abs());
        assert_class_result(&r);
    }
}

/// On networks of at most 8 nodes GES reaches the exact BIC optimum (the global maximum by
/// dynamic programming), or stays within a few nats of it.
#[test]
fn ges_is_close_to_the_exact_optimum_on_small_networks() {
    let none = Constraints::default();
    let mut equal = 0;
    let cases = [
        ("cancer", 2_000, 5),
        ("earthquake", 1_000, 6),
        ("survey", 3_000, 7),
        ("asia", 5_000, 8),
        ("asia", 20_000, 9),
        ("survey", 500, 10),
    ];
    for (name, rows, seed) in cases {
        let net = read_bif(network_path(name)).unwrap();
        let data = sample(&net, rows, seed).unwrap();
        for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }] {
            let scorer = Scorer::new(&data, kind);
            let r = ges_run(&scorer, &none, &GesParams::default());
            let plain = ges_run(
                &scorer,
                &none,
                &GesParams {
                    turning: false,
                    iterate: false,
                    ..Default::default()
                },
            );
            assert!(
                plain.score <= r.score + 1e-9 * r.score.abs(),
                "{name} {rows}"
            );
            let ctx = LearnContext::new(&scorer, &none).unwrap();
            let best = Algo::Exact(ExactParams::default()).learn(&ctx).unwrap();
            assert!(
                r.score <= best.score + 1e-6 * best.score.abs(),
                "{name} {rows}: GES {} above the optimum {}",
                r.score,
                best.score
            );
            assert!(
                r.score >= best.score - 5.0,
                "{name} {rows} {kind:?}: GES {} vs optimum {}",
                r.score,
                best.score
            );
            if (r.score - best.score).abs() <= 1e-6 * best.score.abs() {
                equal += 1;
            }
        }
    }
    assert!(
        equal >= 10,
        "GES reached the optimum in {equal} of 12 cases"
    );
}

/// Forbidden and required arcs and max-parents hold in the returned DAG, which stays a
/// member of the class GES reports.
#[test]
fn ges_honours_constraints() {
    let net = read_bif(network_path("sachs")).unwrap();
    let data = sample(&net, 5_000, 11).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let free = ges_run(&scorer, &Constraints::default(), &GesParams::default());
    // Forbid both directions of a learned pair and one direction of another, require an
    // arc the free run does not have.
    let e = free.dag.edges();
    let (a, b) = e[0];
    let (c, d) = e[1];
    let missing = (0..11)
        .flat_map(|x| (0..11).map(move |y| (x, y)))
        .find(|&(x, y)| x != y && !free.dag.adjacent(x, y))
        .unwrap();
    let cons = Constraints {
        forbidden: vec![(a, b), (b, a), (c, d)],
        required: vec![missing],
        max_parents: Some(2),
    };
    let r = ges_run(&scorer, &cons, &GesParams::default());
    assert!(cons.satisfied_by(&r.dag), "{:?}", r.dag.edges());
    assert!(!r.dag.adjacent(a, b));
    assert!(r.dag.has_edge(missing.0, missing.1));
    assert!((scorer.total(&r.dag) - r.score).abs() < 1e-6 * r.score.abs());
    // Undirected edges are reported only where the constraints leave the direction open.
    for &(x, y) in &r.undirected {
        assert!(r.dag.adjacent(x, y));
        assert!(!cons.is_required(x, y) && !cons.is_required(y, x));
        assert!(!cons.is_forbidden(x, y) && !cons.is_forbidden(y, x));
    }
    let tight = Constraints {
        max_parents: Some(1),
        ..Constraints::default()
    };
    let r = ges_run(&scorer, &tight, &GesParams::default());
    assert!((0..11).all(|v| r.dag.parents(v).len() <= 1));
    assert!(r.dag.edge_count() > 0);
    // Inconsistent constraints are an error, not a panic.
    let bad = Constraints {
        required: vec![(0, 1), (1, 0)],
        ..Constraints::default()
    };
    assert!(matches!(
        LearnContext::new(&scorer, &bad),
        Err(bnlab::Error::Cycle { .. })
    ));
}

/// Cancelling after k steps returns the class reached after k steps, scored, as a DAG.
#[test]
fn ges_cancel_returns_a_valid_result() {
    let net = read_bif(network_path("alarm")).unwrap();
    let data = sample(&net, 2_000, 12).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let cons = Constraints::default();
    let flag = AtomicBool::new(false);
    let seen = AtomicUsize::new(0);
    let progress = |p: Progress| {
        seen.store(p.iteration, Ordering::SeqCst);
        if p.iteration >= 5 {
            flag.store(true, Ordering::SeqCst);
        }
    };
    let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
    ctx.cancel = Some(&flag);
    ctx.progress = Some(&progress);
    let r = ges::learn(&ctx, &GesParams::default().check().unwrap()).unwrap();
    assert_eq!(r.iterations, 5);
    assert_eq!(
        r.dag.edge_count(),
        5,
        "five insertions from the empty graph"
    );
    assert!((scorer.total(&r.dag) - r.score).abs() < 1e-6 * r.score.abs());
    assert_class_result(&r);
    // The same five steps as an uncancelled run bounded to five steps.
    let bounded = ges_run(
        &scorer,
        &cons,
        &GesParams {
            max_steps: Some(5),
            ..Default::default()
        },
    );
    assert_eq!(bounded.dag, r.dag);
    // Cancelled before the first step: the empty graph.
    let r = ges::learn(&ctx, &GesParams::default().check().unwrap()).unwrap();
    assert_eq!((r.iterations, r.dag.edge_count()), (0, 0));
}

/// The same run on 1 and 2 threads gives the same DAG, CPDAG and score bits.
#[test]
fn ges_is_deterministic_across_thread_counts() {
    let net = read_bif(network_path("insurance")).unwrap();
    let data = sample(&net, 3_000, 13).unwrap();
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let r = pool.install(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let cons = Constraints::default();
            let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
            ctx.seed = 5;
            let p = GesParams {
                iterate: true,
                ..Default::default()
            };
            Algo::Ges(p).learn(&ctx).unwrap()
        });
        results.push((r.dag.edges(), r.undirected.clone(), r.score.to_bits()));
    }
    assert_eq!(results[0], results[1]);
}

/// The faithfulness heuristic never joins a pair that is independent on its own, and on
/// CHILD (a faithful network) finds the same class as full GES.
#[test]
fn ges_faithful_heuristic() {
    let net = read_bif(network_path("child")).unwrap();
    let data = sample(&net, 5_000, 14).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let none = Constraints::default();
    let full = ges_run(&scorer, &none, &GesParams::default());
    let fast = ges_run(
        &scorer,
        &none,
        &GesParams {
            faithful: true,
            ..Default::default()
        },
    );
    for (x, y) in fast.dag.edges() {
        let gain = scorer.local(y, &[x]) - scorer.local(y, &[]);
        let back = scorer.local(x, &[y]) - scorer.local(x, &[]);
        assert!(gain > 0.0 || back > 0.0, "{x} -> {y}");
    }
    assert!(markov_equivalent(&full.dag, &fast.dag));
}

/// `--algo ges` and its options on the command line; they are refused for other learners.
#[test]
fn ges_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("child.csv");
    let o = bnlab()
        .arg("sample")
        .arg(network_path("child"))
        .args(["-n", "3000", "--seed", "4", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success());
    let learn = |args: &[&str]| {
        bnlab()
            .arg("learn")
            .arg("--data")
            .arg(&csv)
            .args(args)
            .arg("--json")
            .output()
            .unwrap()
    };
    let o = learn(&["--algo", "ges", "--max-steps", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["iterations"].as_u64(), Some(3));
    assert_eq!(v["edges"].as_array().unwrap().len(), 3);
    let o = learn(&[
        "--algo",
        "ges",
        "--no-iterate",
        "--no-turning",
        "--faithful",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (args, words) in [
        (
            vec!["--algo", "hc", "--faithful"],
            "--faithful applies to ges",
        ),
        (
            vec!["--algo", "pc", "--no-iterate"],
            "--no-iterate applies to ges",
        ),
        (
            vec!["--algo", "hc", "--no-turning"],
            "--no-turning applies to ges",
        ),
        (
            vec!["--algo", "tabu", "--max-steps", "2"],
            "--max-steps applies to ges",
        ),
        (
            vec!["--algo", "ges", "--alpha", "0.1"],
            "--alpha applies to pc",
        ),
        (vec!["--algo", "ges", "--restarts", "2"], "--restarts"),
    ] {
        let o = learn(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(words),
            "{args:?}: {err}"
        );
    }
}

/// GES serializes inside an `Algo` like the other learners (sessions store it this way).
#[test]
fn ges_algo_round_trips_through_ron() {
    let a = Algo::Ges(GesParams {
        faithful: true,
        iterate: false,
        turning: true,
        max_steps: Some(7),
    });
    let s = ron::to_string(&a).unwrap();
    assert_eq!(ron::from_str::<Algo>(&s).unwrap(), a);
    assert_eq!(
        ron::from_str::<Algo>("Ges(())").unwrap(),
        Algo::from_name("ges").unwrap()
    );
    assert!(bnlab::learn::learner_names().contains(&"ges"));
}

/// Issue 30 §2's GES levers change no result: with the heap-driven extension and the
/// grouped insertions (row bitsets of `y | P` up to 512 cells, per-row cell numbers beyond)
/// on and off, on 1 and 2 threads, the same DAG, CPDAG and score bits; on one thread also
/// the same number of local scores computed. INSURANCE at 3 000 rows has families of
/// several hundred to thousands of cells, so every counting path is taken.
#[test]
fn ges_levers_change_no_result() {
    let net = read_bif(network_path("insurance")).unwrap();
    let data = sample(&net, 3_000, 13).unwrap();
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for (fast, grouped) in [(false, false), (true, false), (false, true), (true, true)] {
            ges::set_fast_extension(fast);
            ges::set_grouped_inserts(grouped);
            let (r, misses) = pool.install(|| {
                let scorer = Scorer::new(&data, ScoreKind::Bic);
                let cons = Constraints::default();
                let ctx = LearnContext::new(&scorer, &cons).unwrap();
                let r = Algo::Ges(GesParams::default()).learn(&ctx).unwrap();
                (r, scorer.stats().misses)
            });
            results.push((
                threads,
                (r.dag.edges(), r.undirected.clone(), r.score.to_bits()),
                misses,
            ));
        }
    }
    ges::set_fast_extension(true);
    ges::set_grouped_inserts(true);
    assert!(
        results.windows(2).all(|w| w[0].1 == w[1].1),
        "results differ"
    );
    let one: Vec<u64> = results.iter().filter(|r| r.0 == 1).map(|r| r.2).collect();
    assert!(
        one.windows(2).all(|w| w[0] == w[1]),
        "misses differ: {one:?}"
    );
    assert!(results[0].1 .0.len() > 30);
}
