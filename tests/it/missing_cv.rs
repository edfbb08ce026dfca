//! k-fold cross-validation of sessions with `missing: Em` (issue 32 §1): per fold the
//! training rows keep their empty cells (structural EM, EM), the test fold's empty cells are
//! missing evidence, rows missing the target train in every fold and are never scored; the
//! pooled and per-fold figures are stored and checked by `replay --check`. Without missing
//! cells the figures are the `missing: Error` session's; one fold is recomputed by hand
//! (EM on the fold's training rows with `infer::em::em`, then classification by enumerating
//! the joint).

use std::path::Path;

use bnlab::data::dataset::Dataset;
use bnlab::data::missing::Incomplete;
use bnlab::session::{self, replay};

use super::common::bnlab;
use super::missing_em_spec::{asia, gaps, write_pair, write_spec};

/// A session over `m.csv` in `dir` with `missing`, a `KFold(3)` split of `dysp` (`fixed`:
/// the session's DAG in every fold) and a model of `dysp`.
fn session_text(dir: &Path, missing: &str, fixed: bool) -> String {
    let nodes = std::fs::read_to_string(dir.join("spec.ron")).unwrap();
    let structure = if fixed { ", structure: Fixed" } else { "" };
    format!(
        "Session(
    version: 2,
    name: \"asia_em_cv\",
    seed: 3,
    data: (path: \"m.csv\"),
    missing: {missing},
    nodes: {nodes},
    split: Some((target: \"dysp\", method: KFold(3){structure})),
    truth: None,
    learning: Some((
        algo: Hc((start: None, max_iter: None, escape: true)),
        score: Bic,
        bootstrap: Some(2),
        em: Some((rounds: 2, tol: 1e-7)),
    )),
    edges: (threshold: Value(0.5), forced: [], forbidden: []),
    model: Some((prior: BDeu(ess: 1.0), target: Some(\"dysp\"), evidence: [])),
)
"
    )
}

fn replay_ok(path: &Path, mode: &str) {
    let out = bnlab().arg("replay").arg(path).arg(mode).output().unwrap();
    assert!(
        out.status.success(),
        "replay {mode}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Writes 400 rows of ASIA (cells removed at probability `p`) and the specs into `dir`:
/// the data and the removed cells.
fn setup(dir: &Path, p: f64) -> (Dataset, Vec<Vec<bool>>) {
    let data = asia(400, 41);
    let gap = gaps(&data, p, 12);
    write_pair(&data, &gap, &dir.join("d.csv"), &dir.join("m.csv"));
    write_spec(&data, &dir.join("spec.ron"), "");
    (data, gap)
}

fn write_session(dir: &Path, file: &str, text: String) -> std::path::PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn an_em_session_with_k_folds_computes_replays_and_scores_the_rows_with_the_target() {
    let dir = tempfile::tempdir().unwrap();
    let (data, gap) = setup(dir.path(), 0.1);
    let dysp = data.index_of("dysp").unwrap();
    let labelled = gap.iter().filter(|g| !g[dysp]).count();
    assert!(labelled < data.rows() && labelled > 300, "{labelled}");
    let path = write_session(dir.path(), "cv.ron", session_text(dir.path(), "Em", false));
    replay_ok(&path, "--update");
    replay_ok(&path, "--check");
    let s = session::load(&path).unwrap();
    let r = s.results.as_ref().unwrap();
    let cv = r.cv.as_ref().expect("cross-validation results");
    assert_eq!(cv.folds.len(), 3);
    // Every row with the target is scored in exactly one fold; no row missing it is.
    let scored: u64 = cv.folds.iter().map(|f| f.rows).sum();
    assert_eq!(scored as usize, labelled);
    let c = r.confusion.as_ref().unwrap();
    assert_eq!(c.counts.iter().flatten().sum::<u64>() as usize, labelled);
    assert_eq!(
        c.counts
            .iter()
            .enumerate()
            .map(|(i, row)| row[i])
            .sum::<u64>(),
        cv.folds.iter().map(|f| f.correct).sum::<u64>()
    );
    // The folds are stratified: their sizes differ by at most the number of states.
    let sizes: Vec<u64> = cv.folds.iter().map(|f| f.rows).collect();
    assert!(
        sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 2,
        "{sizes:?}"
    );
    assert!(cv
        .folds
        .iter()
        .all(|f| f.correct > 0 && f.correct <= f.rows));
    assert_eq!(r.baselines.len(), 2);
    assert_eq!(cv.baselines.len(), 2);
    for b in &r.baselines {
        let n: u64 = b.confusion.counts.iter().flatten().sum();
        assert_eq!(n as usize, labelled, "{}", b.algo);
    }
    // The session's own network is EM's on every row.
    assert!(r.em.as_ref().is_some_and(|e| e.missing_cells > 0));
    // A stored fold figure that the data do not give makes replay --check fail, naming it.
    let mut t = s.clone();
    let f = &mut t.results.as_mut().unwrap().cv.as_mut().unwrap().folds[1];
    f.correct -= 1;
    let tampered = dir.path().join("tampered.ron");
    session::save(&t, &tampered).unwrap();
    let out = bnlab()
        .arg("replay")
        .arg(&tampered)
        .arg("--check")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("cross-validation network, fold 2"), "{text}");
    // `bnlab evaluate --session` cross-validates the same way (the same code path).
    let out = bnlab()
        .args(["evaluate", "--session"])
        .arg(&path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let counts: Vec<Vec<u64>> = serde_json::from_value(v["counts"].clone()).unwrap();
    assert_eq!(counts, c.counts);
}

#[test]
fn an_em_session_with_k_folds_and_no_missing_cell_gives_the_plain_sessions_figures() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path(), 0.0);
    let mut results = Vec::new();
    for missing in ["Error", "Em"] {
        let path = write_session(
            dir.path(),
            &format!("{missing}.ron"),
            session_text(dir.path(), missing, false),
        );
        replay_ok(&path, "--update");
        replay_ok(&path, "--check");
        results.push(session::load(&path).unwrap().results.unwrap());
    }
    let (plain, em) = (&results[0], &results[1]);
    assert!(plain.cv.is_some());
    assert_eq!(plain.cv, em.cv, "per-fold figures");
    assert_eq!(plain.confusion, em.confusion, "pooled matrix");
    assert_eq!(plain.baselines, em.baselines);
    // Only the EM trace and the network's fingerprint differ.
    let strip = |r: &bnlab::session::model::Results| {
        let mut r = r.clone();
        r.em = None;
        r.network = None;
        r
    };
    assert!(replay::differences(&strip(plain), &strip(em)).is_empty());
}

/// P(target | the observed cells of `row`) by summing the joint of `net` over every
/// configuration that agrees with them (the cells `miss` flags are not evidence).
fn posterior_by_enumeration(
    net: &bnlab::network::bayesnet::BayesNet,
    target: usize,
    row: &[usize],
    miss: &[bool],
) -> Vec<f64> {
    let cards = net.cardinalities();
    let mut post = vec![0.0; cards[target]];
    let mut x = vec![0usize; cards.len()];
    loop {
        let agrees = (0..cards.len()).all(|v| v == target || miss[v] || x[v] == row[v]);
        if agrees {
            let mut p = 1.0;
            for (v, cpt) in net.cpts.iter().enumerate() {
                let parents: Vec<usize> = cpt.parents.iter().map(|&q| x[q]).collect();
                p *= cpt.values[net.config_index(v, &parents) * cards[v] + x[v]];
            }
            post[x[target]] += p;
        }
        // Next configuration (odometer).
        let mut v = 0;
        while v < cards.len() {
            x[v] += 1;
            if x[v] < cards[v] {
                break;
            }
            x[v] = 0;
            v += 1;
        }
        if v == cards.len() {
            break;
        }
    }
    post
}

#[test]
fn one_folds_figures_are_em_on_its_training_rows_then_classification() {
    let dir = tempfile::tempdir().unwrap();
    let (data, gap) = setup(dir.path(), 0.15);
    let path = write_session(dir.path(), "fx.ron", session_text(dir.path(), "Em", true));
    replay_ok(&path, "--update");
    replay_ok(&path, "--check");
    let s = session::load(&path).unwrap();
    let r = s.results.as_ref().unwrap();
    let cv = r.cv.as_ref().unwrap();
    // The folds, by hand: the rows with the target, stratified as the complete-data folds
    // of those rows are; the rows missing it train in every fold.
    let dysp = data.index_of("dysp").unwrap();
    let table =
        bnlab::data::mixed::MixedTable::read_allowing_missing(dir.path().join("m.csv")).unwrap();
    let labelled: Vec<usize> = (0..data.rows()).filter(|&r| !gap[r][dysp]).collect();
    let folds =
        bnlab::session::cv::table_folds(&table.take_rows(&labelled), "dysp", 3, s.seed).unwrap();
    // The session's DAG over the raw data's nodes.
    let arcs: Vec<(usize, usize)> = r
        .dag
        .iter()
        .map(|(a, b)| (data.index_of(a).unwrap(), data.index_of(b).unwrap()))
        .collect();
    assert!(!arcs.is_empty());
    let dag = bnlab::network::dag::Dag::from_edges(data.n(), &arcs).unwrap();
    let opts = bnlab::infer::em::EmOptions {
        tol: 1e-7,
        max_iter: 100,
    };
    for f in 0..3 {
        let test: Vec<usize> = folds.split(f).test.iter().map(|&i| labelled[i]).collect();
        let train: Vec<usize> = (0..data.rows())
            .filter(|r| test.binary_search(r).is_err())
            .collect();
        assert!(train.len() + test.len() == data.rows());
        // EM on the fold's training rows (ASIA's own states; the cells removed missing).
        let missing: Vec<Vec<usize>> = (0..data.n())
            .map(|v| {
                (0..train.len())
                    .filter(|&i| gap[train[i]][v])
                    .collect::<Vec<usize>>()
            })
            .collect();
        let inc = Incomplete::new(data.take_rows(&train), missing).unwrap();
        assert!(inc.missing_cells() > 0);
        let fit = bnlab::infer::em::em(
            &inc,
            &dag,
            bnlab::infer::fit::Prior::BDeu { ess: 1.0 },
            &opts,
        )
        .unwrap();
        // Classification of the test rows: the most probable state given the cells present.
        let mut correct = 0u64;
        for &row in &test {
            let codes: Vec<usize> = (0..data.n()).map(|v| data.codes(v).get(row)).collect();
            let p = posterior_by_enumeration(&fit.fitted.net, dysp, &codes, &gap[row]);
            let best = (0..p.len())
                .max_by(|&a, &b| p[a].partial_cmp(&p[b]).unwrap().then(b.cmp(&a)))
                .unwrap();
            // No near tie (its side would depend on rounding).
            assert!((p[0] - p[1]).abs() > 1e-9, "row {row}: {p:?}");
            correct += u64::from(best == codes[dysp]);
        }
        let stored = &cv.folds[f];
        assert_eq!(stored.rows as usize, test.len(), "fold {f}");
        assert_eq!(stored.arcs, arcs.len(), "fold {f}");
        assert_eq!(stored.correct, correct, "fold {f}");
    }
}
