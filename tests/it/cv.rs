//! Cross-validation: stratified folds refitting every stage per fold, against an
//! independent fold-by-fold computation; the same folds across threads and column orders;
//! `evaluate --cv` and `--session` on the command line; KFold sessions replayed with
//! `--check`.

use std::path::{Path, PathBuf};

use bnlab::data::split::stratified_folds;
use bnlab::ensemble::{RunOptions, RunSettings};
use bnlab::infer::fit::Prior;
use bnlab::infer::ConfusionMatrix;
use bnlab::learn::Algo;
use bnlab::network::bif::read_bif;
use bnlab::prep::spec::{Columns, Discretize, NodeSpec};
use bnlab::score::ScoreKind;
use bnlab::session::compute;
use bnlab::session::cv::{self, EvalConfig, FoldData, Structure};
use bnlab::session::model::{
    fold_mean_sd, DataSource, Edges, FoldStructure, Learning, Model, Session, Split, SplitMethod,
};

use crate::common::{bnlab, root};

const ROWS: usize = 600;

/// A CAR sample of `ROWS` rows as CSV text, with a numeric column `level` (a noisy copy of
/// `Gauge`), columns in the order `order` gives (indices into the header).
fn car_csv(order: Option<&[usize]>) -> String {
    let net = read_bif(root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, ROWS, 3).unwrap();
    let mut text = Vec::new();
    bnlab::data::csv::write_discrete(&data, &mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    let gauge = data.index_of("Gauge").unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        cells.push(if i == 0 {
            "level".into()
        } else {
            let full = data.label(i - 1, gauge) == "full";
            format!(
                "{}",
                if full { 8.0 } else { 2.0 } + (i * 37 % 11) as f64 * 0.4
            )
        });
        let cells: Vec<String> = match order {
            Some(o) => o.iter().map(|&j| cells[j].clone()).collect(),
            None => cells,
        };
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// A session over `car.csv` in `dir` with a `split`, hill climbing on 4 bootstrap resamples,
/// `level` discretized by equal frequency (refitted per fold), nodes in `order`.
fn car_session(dir: &Path, split: Split, reversed_nodes: bool) -> PathBuf {
    let names: Vec<String> = car_csv(None)
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut nodes: Vec<NodeSpec> = names
        .iter()
        .map(|n| {
            if n == "level" {
                NodeSpec::continuous(
                    "level",
                    Columns::Auto,
                    Discretize::EqualFrequency { bins: vec![3] },
                )
            } else {
                NodeSpec::discrete(n)
            }
        })
        .collect();
    if reversed_nodes {
        nodes.reverse();
    }
    let s = Session {
        version: bnlab::session::VERSION,
        name: "carcv".into(),
        seed: 7,
        data: DataSource {
            path: "car.csv".into(),
            sha256: None,
        },
        missing: Default::default(),
        nodes,
        split: Some(split),
        truth: None,
        reference: None,
        learning: Some(Learning {
            runs: RunSettings {
                bootstrap: Some(4),
                ..RunSettings::single(Algo::from_name("hc").unwrap(), ScoreKind::Bic)
            },
            ..Learning::default_ensemble()
        }),
        edges: Edges::default(),
        model: Some(Model {
            prior: Prior::BDeu { ess: 1.0 },
            target: None,
            evidence: vec![],
            stale: false,
        }),
        results: None,
        history: vec![],
        redo: Vec::new(),
    };
    let path = dir.join("carcv.ron");
    bnlab::session::save(&s, &path).unwrap();
    path
}

#[test]
fn each_fold_refits_the_parameters_on_its_training_rows_only() {
    // The library's cross-validation against a plain loop over the same folds.
    let net = read_bif(root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, ROWS, 5).unwrap();
    let target = data.require("Starts").unwrap();
    let folds = stratified_folds(&data, target, 5, 9).unwrap();
    let cfg = EvalConfig {
        target: "Starts".into(),
        evidence: None,
        prior: Prior::BDeu { ess: 1.0 },
        score: ScoreKind::Bic,
        gaussian_into_discrete: false,
    };
    let names = net.names();
    let structure = Structure::Fixed {
        dag: &net.dag,
        names: &names,
    };
    let out =
        cv::cross_validate(FoldData::Dataset(&data), &folds, structure, &cfg, 2, None).unwrap();
    let mut honest = Vec::new();
    for f in 0..5 {
        let split = folds.split(f);
        let train = data.take_rows(&split.train);
        let test = data.take_rows(&split.test);
        let fitted = bnlab::infer::fit(&train, &net.dag, cfg.prior).unwrap();
        let m = bnlab::infer::evaluate(&fitted.net, &test, "Starts", None).unwrap();
        let s = out.scores.folds[f];
        assert_eq!(
            (s.rows, s.correct, s.arcs),
            (m.rows(), m.correct(), net.dag.edge_count())
        );
        honest.push(m);
    }
    let pooled = ConfusionMatrix::pooled(&honest).unwrap();
    assert_eq!(out.confusion.counts, pooled.counts);
    assert_eq!(out.confusion.rows(), ROWS as u64);
    let diff = |a: &ConfusionMatrix, b: &ConfusionMatrix| -> f64 {
        a.mean_posterior
            .iter()
            .flatten()
            .zip(b.mean_posterior.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(diff(&out.confusion, &pooled) < 1e-12);
    // Fitting on every row instead (the test rows seen) gives other posteriors: the
    // comparison above would tell a leak.
    let all = bnlab::infer::fit(&data, &net.dag, cfg.prior).unwrap();
    let leaky: Vec<ConfusionMatrix> = (0..5)
        .map(|f| {
            let test = data.take_rows(&folds.split(f).test);
            bnlab::infer::evaluate(&all.net, &test, "Starts", None).unwrap()
        })
        .collect();
    let leaky = ConfusionMatrix::pooled(&leaky).unwrap();
    assert!(
        diff(&leaky, &pooled) > 1e-6,
        "the folds would not show a leak"
    );
    // Stratified: each fold's count of each state within one of the others'.
    for s in 0..2 {
        let per: Vec<usize> = (0..5)
            .map(|f| {
                folds
                    .split(f)
                    .test
                    .iter()
                    .filter(|&&r| data.codes(target).get(r) == s)
                    .count()
            })
            .collect();
        assert!(
            per.iter().max().unwrap() - per.iter().min().unwrap() <= 1,
            "{per:?}"
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_folds_across_threads_and_column_orders() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    std::fs::write(a.path().join("car.csv"), car_csv(None)).unwrap();
    // Columns reversed and rotated; node specs reversed.
    let n = car_csv(None).lines().next().unwrap().split(',').count();
    let order: Vec<usize> = (0..n).map(|i| (n - 1 - i + 5) % n).collect();
    std::fs::write(b.path().join("car.csv"), car_csv(Some(&order))).unwrap();
    let split = Split::k_fold("Starts", 3);
    let pa = car_session(a.path(), split.clone(), false);
    let pb = car_session(b.path(), split, true);
    let ta = bnlab::data::mixed::MixedTable::read(a.path().join("car.csv")).unwrap();
    let tb = bnlab::data::mixed::MixedTable::read(b.path().join("car.csv")).unwrap();
    let fa = cv::table_folds(&ta, "Starts", 3, 7).unwrap();
    let fb = cv::table_folds(&tb, "Starts", 3, 7).unwrap();
    assert_eq!(fa, fb);
    assert_ne!(fa, cv::table_folds(&ta, "Starts", 3, 8).unwrap());
    let run = |p: &Path, threads: usize| {
        let s = bnlab::session::load(p).unwrap();
        let options = RunOptions {
            threads,
            ..RunOptions::default()
        };
        compute::compute_all(&s, p.parent().unwrap(), &options, None, None)
            .unwrap()
            .results
    };
    let one = run(&pa, 1);
    let two = run(&pa, 2);
    let moved = run(&pb, 2);
    let cv = one.cv.clone().unwrap();
    assert_eq!(cv.folds.len(), 3);
    assert_eq!(one.confusion.as_ref().unwrap().rows(), ROWS as u64);
    assert_eq!(
        one.rows,
        (ROWS, 0),
        "the session's own network trains on every row"
    );
    for r in [&two, &moved] {
        assert_eq!(r.cv, one.cv);
        assert_eq!(
            r.confusion.as_ref().unwrap().counts,
            one.confusion.as_ref().unwrap().counts
        );
        let counts = |r: &bnlab::session::model::Results| -> Vec<Vec<Vec<u64>>> {
            r.baselines
                .iter()
                .map(|b| b.confusion.counts.clone())
                .collect()
        };
        assert_eq!(counts(r), counts(&one));
    }
}

#[test]
fn a_k_fold_session_round_trips_and_replays_with_check() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("car.csv"), car_csv(None)).unwrap();
    let mut split = Split::k_fold("Starts", 4);
    split.structure = FoldStructure::Fixed;
    let path = car_session(dir.path(), split, false);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("method: KFold(4)") && text.contains("structure: Fixed"),
        "{text}"
    );
    let up = bnlab()
        .args(["replay", "--update"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        up.status.success(),
        "{}",
        String::from_utf8_lossy(&up.stderr)
    );
    let check = bnlab()
        .args(["--json", "replay", "--check"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stdout)
    );
    // Loaded and saved again: the same text (the split keeps its form).
    let s = bnlab::session::load(&path).unwrap();
    let before = std::fs::read_to_string(&path).unwrap();
    bnlab::session::save(&s, &path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
    let r = s.results.as_ref().unwrap();
    let cv = r.cv.as_ref().unwrap();
    // A fixed structure: every fold has the session's arcs.
    assert!(cv.folds.iter().all(|f| f.arcs == r.dag.len()));
    // `evaluate --session` prints what the session stores.
    let out = bnlab()
        .args(["--json", "evaluate", "--session"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let correct: Vec<u64> = cv.folds.iter().map(|f| f.correct).collect();
    assert_eq!(j["cv"]["correct"], serde_json::json!(correct));
    assert_eq!(j["cv"]["structure"], "fixed");
    assert_eq!(
        j["counts"],
        serde_json::json!(r.confusion.as_ref().unwrap().counts)
    );
    // One fold's score changed by hand: --check names the fold and fails.
    let f = cv.folds[2];
    let was = format!(
        "(rows: {}, correct: {}, arcs: {})",
        f.rows, f.correct, f.arcs
    );
    let now = format!(
        "(rows: {}, correct: {}, arcs: {})",
        f.rows,
        f.correct - 1,
        f.arcs
    );
    assert!(before.contains(&was));
    std::fs::write(&path, before.replacen(&was, &now, 1)).unwrap();
    let bad = bnlab()
        .args(["replay", "--check"])
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&bad.stdout);
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        stdout.contains("cross-validation network, fold 3: stored"),
        "{stdout}"
    );
}

#[test]
fn test_file_and_fraction_splits() {
    let dir = tempfile::tempdir().unwrap();
    let text = car_csv(None);
    let lines: Vec<&str> = text.lines().collect();
    // Train on the first 450 rows, test on the other 150 (another file).
    std::fs::write(dir.path().join("car.csv"), lines[..451].join("\n") + "\n").unwrap();
    let test = [&lines[..1], &lines[451..]].concat().join("\n") + "\n";
    std::fs::write(dir.path().join("test.csv"), &test).unwrap();
    let split = Split {
        target: "Starts".into(),
        method: SplitMethod::TestFile("test.csv".into()),
        structure: FoldStructure::Relearn,
    };
    let path = car_session(dir.path(), split, false);
    let s = bnlab::session::load(&path).unwrap();
    let r = compute::compute_all(&s, dir.path(), &RunOptions::default(), None, None)
        .unwrap()
        .results;
    assert_eq!(r.rows, (450, 150));
    assert_eq!(r.confusion.as_ref().unwrap().rows(), 150);
    assert_eq!(
        r.test_sha256.as_deref(),
        Some(
            compute::file_sha256(&dir.path().join("test.csv"))
                .unwrap()
                .as_str()
        )
    );
    assert!(r.cv.is_none());
    // The test file gone: a clear error naming it.
    std::fs::remove_file(dir.path().join("test.csv")).unwrap();
    let e = compute::compute_all(&s, dir.path(), &RunOptions::default(), None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("test file") && e.contains("test.csv"), "{e}");
    // A fraction: 20 % of each state of Starts.
    let mut s2 = s.clone();
    s2.split = Some(Split {
        target: "Starts".into(),
        method: SplitMethod::Fraction(0.2),
        structure: FoldStructure::Relearn,
    });
    let r = compute::compute_all(&s2, dir.path(), &RunOptions::default(), None, None)
        .unwrap()
        .results;
    let c = r.confusion.unwrap();
    let tested: u64 = c.rows();
    assert!((88..=92).contains(&tested), "{tested} of 450");
    assert_eq!(r.rows.0 + r.rows.1, 450);
}

#[test]
fn evaluate_cv_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let net = read_bif(root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, ROWS, 5).unwrap();
    let csv = dir.path().join("car.csv");
    let mut f = std::fs::File::create(&csv).unwrap();
    bnlab::data::csv::write_discrete(&data, &mut f).unwrap();
    let bif = root().join("data/car/car.bif");
    let run = |extra: &[&str]| {
        bnlab()
            .arg("--json")
            .arg("evaluate")
            .arg("--network")
            .arg(&bif)
            .arg("--data")
            .arg(&csv)
            .args(["--target", "Starts"])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&["--cv", "5", "--seed", "9"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cv = &j["cv"];
    assert_eq!(cv["folds"], 5);
    assert_eq!(cv["seed"], 9);
    assert_eq!(cv["structure"], "fixed");
    let rows: Vec<u64> = serde_json::from_value(cv["rows"].clone()).unwrap();
    let correct: Vec<u64> = serde_json::from_value(cv["correct"].clone()).unwrap();
    let acc: Vec<f64> = serde_json::from_value(cv["accuracy"].clone()).unwrap();
    assert_eq!(rows.iter().sum::<u64>(), ROWS as u64);
    assert_eq!(j["rows"], ROWS);
    let counts: Vec<Vec<u64>> = serde_json::from_value(j["counts"].clone()).unwrap();
    assert_eq!(counts.iter().flatten().sum::<u64>(), ROWS as u64);
    assert_eq!(correct.iter().sum::<u64>(), counts[0][0] + counts[1][1]);
    for i in 0..5 {
        assert_eq!(acc[i], correct[i] as f64 / rows[i] as f64);
    }
    let mean = acc.iter().sum::<f64>() / 5.0;
    let sd = (acc.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / 4.0).sqrt();
    assert!((cv["mean"].as_f64().unwrap() - mean).abs() < 1e-12);
    assert!((cv["sd"].as_f64().unwrap() - sd).abs() < 1e-12);
    let algos: Vec<&str> = j["baselines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["algo"].as_str().unwrap())
        .collect();
    assert_eq!(algos, ["nb", "tan"]);
    for b in j["baselines"].as_array().unwrap() {
        assert_eq!(b["rows"], ROWS);
        assert_eq!(b["folds"]["rows"], cv["rows"], "the same folds");
    }
    // The library gives the same on the same folds (seed 9).
    let folds = stratified_folds(&data, data.require("Starts").unwrap(), 5, 9).unwrap();
    let names = net.names();
    let lib = cv::cross_validate(
        FoldData::Dataset(&data),
        &folds,
        Structure::Fixed {
            dag: &net.dag,
            names: &names,
        },
        &EvalConfig {
            target: "Starts".into(),
            evidence: None,
            prior: Prior::BDeu { ess: 1.0 },
            score: ScoreKind::Bic,
            gaussian_into_discrete: false,
        },
        1,
        None,
    )
    .unwrap();
    assert_eq!(lib.confusion.counts, counts);
    let (m, _) = fold_mean_sd(&lib.scores.folds);
    assert_eq!(m, mean);
    // Threads change nothing; another seed other folds.
    let one = run(&["--cv", "5", "--seed", "9", "--threads", "1"]);
    let mut k: serde_json::Value = serde_json::from_slice(&one.stdout).unwrap();
    let mut j2 = j.clone();
    k["seconds"] = serde_json::json!(0);
    j2["seconds"] = serde_json::json!(0);
    assert_eq!(k, j2);
    let other: serde_json::Value = serde_json::from_slice(&run(&["--cv", "5"]).stdout).unwrap();
    assert_ne!(other["cv"]["correct"], cv["correct"]);
    // Text: the pooled accuracy, per fold, mean and deviation, the baselines.
    let text = bnlab()
        .arg("evaluate")
        .arg("--network")
        .arg(&bif)
        .arg("--data")
        .arg(&csv)
        .args(["--target", "Starts", "--cv", "5", "--seed", "9"])
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&text.stdout);
    assert!(
        t.contains("5-fold cross-validation (stratified by Starts, seed 9"),
        "{t}"
    );
    let per: Vec<String> = acc.iter().map(|a| format!("{a:.4}")).collect();
    assert!(t.contains(&format!("per fold: {}", per.join(" "))), "{t}");
    assert!(
        t.contains(&format!("mean {mean:.4}, standard deviation {sd:.4}")),
        "{t}"
    );
    assert!(t.contains("nb ") && t.contains("tan "), "{t}");
    // Bad input: exit 1 with the reason; clap's usage errors exit 2.
    for (extra, want) in [
        (vec!["--cv", "1"], "at least 2 folds"),
        (vec!["--cv", "601"], "600 rows into 601 folds"),
        (vec!["--cv", "3", "--prior", "nope"], "unknown prior"),
    ] {
        let out = run(&extra);
        assert_eq!(out.status.code(), Some(1), "{extra:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{extra:?}: {err}");
    }
    let out = bnlab()
        .args(["evaluate", "--session", "x.ron", "--fixed-structure"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_readme_cross_validation_example_is_what_evaluate_prints() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let cmd = "bnlab evaluate --network data/car/car.bif --data data/car/car6000.csv \
               --target Starts --cv 5";
    let at = readme
        .find(&format!("```sh\n{cmd}\n```"))
        .expect("the README shows the cross-validation command");
    let rest = &readme[at..];
    let start = rest.find("```text\n").unwrap() + "```text\n".len();
    let quoted = &rest[start..start + rest[start..].find("```").unwrap()];
    let out = bnlab()
        .current_dir(root())
        .args(cmd.split_whitespace().skip(1))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = printed.lines().collect();
    for (i, q) in quoted.lines().enumerate() {
        assert_eq!(lines.get(i).copied(), Some(q), "README line {}", i + 1);
    }
}

#[test]
fn the_example_k_fold_session_recomputes_its_folds_on_one_or_three_threads() {
    let path = root().join("sessions/car_cv.ron");
    let s = bnlab::session::load(&path).unwrap();
    let stored = s.results.clone().unwrap();
    let cv = stored.cv.as_ref().expect("car_cv stores its folds");
    assert_eq!(cv.folds.len(), 10);
    assert_eq!(cv.folds.iter().map(|f| f.rows).sum::<u64>(), 6000);
    assert_eq!(stored.confusion.as_ref().unwrap().rows(), 6000);
    for threads in [1, 3] {
        let options = RunOptions {
            threads,
            ..RunOptions::default()
        };
        let r = compute::compute_all(&s, &root().join("sessions"), &options, None, None)
            .unwrap()
            .results;
        assert_eq!(r.cv, stored.cv, "{threads} threads");
        assert!(bnlab::session::replay::differences(&stored, &r).is_empty());
    }
}
