//! Sessions with `missing: Em` (issue 32 §1): a small mixed session with empty cells
//! computes with structural EM and EM, saves, and `replay --check` passes; its edge matrix
//! and DAG are `ensemble --spec --missing em`'s (and the library's) with the same settings;
//! without missing cells its results are the `missing: Error` session's.

use std::path::Path;

use bnlab::session::{self, replay};

use super::common::bnlab;
use super::missing_em_spec::{asia, gaps, run_json, run_ok, write_pair, write_spec};

/// The node specs of `spec.ron` as a session's `nodes:` list (the file's text is a list).
fn nodes_text(spec: &Path) -> String {
    std::fs::read_to_string(spec).unwrap()
}

/// A session over `m.csv` in `dir` with `missing` and, when `split`, a 25 % test split and
/// a model of `dysp`.
fn session_text(dir: &Path, missing: &str, split: bool) -> String {
    let nodes = nodes_text(&dir.join("spec.ron"));
    let (split, model) = if split {
        (
            "Some((target: \"dysp\", method: Fraction(0.25)))",
            "Some((prior: BDeu(ess: 1.0), target: Some(\"dysp\"), evidence: []))",
        )
    } else {
        (
            "None",
            "Some((prior: BDeu(ess: 1.0), target: None, evidence: []))",
        )
    };
    format!(
        "Session(
    version: 2,
    name: \"asia_em\",
    seed: 3,
    data: (path: \"m.csv\"),
    missing: {missing},
    nodes: {nodes},
    split: {split},
    truth: None,
    learning: Some((
        algo: Hc((start: None, max_iter: None, escape: true)),
        score: Bic,
        bootstrap: Some(3),
        em: Some((rounds: 3, tol: 1e-7)),
    )),
    edges: (threshold: Value(0.5), forced: [], forbidden: []),
    model: {model},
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

/// Writes the data (with cells removed at probability `p`) and specs into `dir`.
fn setup(dir: &Path, p: f64) -> usize {
    let data = asia(700, 31);
    let gap = gaps(&data, p, 9);
    write_pair(&data, &gap, &dir.join("d.csv"), &dir.join("m.csv"));
    write_spec(&data, &dir.join("spec.ron"), "");
    gap.iter().flatten().filter(|&&g| g).count()
}

#[test]
fn an_em_session_computes_replays_and_learns_what_ensemble_missing_em_learns() {
    let dir = tempfile::tempdir().unwrap();
    let cells = setup(dir.path(), 0.1);
    assert!(cells > 100);
    // With a split and a model: the whole pipeline.
    let path = dir.path().join("s.ron");
    std::fs::write(&path, session_text(dir.path(), "Em", true)).unwrap();
    replay_ok(&path, "--update");
    replay_ok(&path, "--check");
    let s = session::load(&path).unwrap();
    let r = s.results.as_ref().unwrap();
    let em = r.em.as_ref().expect("an EM trace");
    assert!(em.missing_cells > 0 && em.missing_cells < cells, "{em:?}");
    assert!(em.iterations >= 1);
    assert_eq!(em.log_likelihood.len(), em.iterations + 1);
    assert_eq!(
        r.parameters.as_ref().unwrap().log_likelihood,
        *em.log_likelihood.last().unwrap()
    );
    let c = r.confusion.as_ref().unwrap();
    let evaluated: u64 = c.counts.iter().flatten().sum();
    // Test rows missing the target are not evaluated; the others are, gaps and all.
    assert!(evaluated > 0 && evaluated <= r.rows.1 as u64, "{evaluated}");
    assert_eq!(r.baselines.len(), 2);
    assert!(r.network.is_some());
    // The stored network is the one predict uses (its fingerprint matches).
    let model = bnlab::session::compute::session_model(&s, dir.path()).unwrap();
    assert_eq!(model.source, bnlab::session::compute::ModelSource::Stored);
    // A changed EM option makes replay --check fail on the EM results.
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replacen("tol: 1e-7", "tol: 1e-2", 1);
    let changed = dir.path().join("changed.ron");
    std::fs::write(&changed, text).unwrap();
    let out = bnlab()
        .arg("replay")
        .arg(&changed)
        .arg("--check")
        .output()
        .unwrap();
    assert!(!out.status.success());

    // Without a split: the session's matrix and DAG are the CLI ensemble's on every row.
    let whole = dir.path().join("whole.ron");
    std::fs::write(&whole, session_text(dir.path(), "Em", false)).unwrap();
    replay_ok(&whole, "--update");
    let s = session::load(&whole).unwrap();
    let r = s.results.as_ref().unwrap();
    let dot = dir.path().join("dag.dot");
    let names = s.nodes.iter().map(|n| n.name.clone()).collect::<Vec<_>>();
    let arcs = bnlab::session::model::index_arcs(&names, &r.dag).unwrap();
    std::fs::write(
        &dot,
        bnlab::network::dot::write_dot("dag", &names, &arcs, None),
    )
    .unwrap();
    // The library's ensemble with structural EM in every run (what `ensemble --missing em`
    // runs) on the same preparation and the session's spec.
    let table =
        bnlab::data::mixed::MixedTable::read_allowing_missing(dir.path().join("m.csv")).unwrap();
    let specs = bnlab::prep::read_specs(dir.path().join("spec.ron")).unwrap();
    let p = bnlab::prep::pipeline::prepare_with(
        &table,
        &specs,
        3,
        bnlab::prep::pipeline::PrepOptions {
            missing_cells: true,
        },
    )
    .unwrap();
    let inc = bnlab::data::missing::Incomplete::from_flags(p.data.clone(), &p.missing).unwrap();
    let l = s.learning.as_ref().unwrap();
    let spec = l.spec(inc.data(), s.seed).unwrap();
    let em = bnlab::ensemble::EmRuns {
        data: &inc,
        options: bnlab::learn::structural_em::StructuralEmOptions {
            max_rounds: 3,
            em: bnlab::infer::em::EmOptions {
                tol: 1e-7,
                max_iter: 100,
            },
        },
    };
    let lib = bnlab::ensemble::run_ensemble_em(
        em,
        &spec,
        &bnlab::ensemble::RunOptions::default(),
        None,
        None,
    )
    .unwrap();
    let m = lib
        .matrix(inc.data().names().to_vec(), l.weighting, l.counting)
        .unwrap();
    assert_eq!(m.share, r.edge_matrix.as_ref().unwrap().share);
    assert_eq!(r.runs, (3, 3));
    assert!(!r.dag.is_empty());
    // ... and `ensemble --spec --missing em` with the same settings (hc escapes local
    // optima by default on the command line: `escape: true` in the session) gives the same
    // matrix and DAG.
    let v = run_json(&[
        "ensemble",
        "--data",
        dir.path().join("m.csv").to_str().unwrap(),
        "--spec",
        dir.path().join("spec.ron").to_str().unwrap(),
        "--prep-seed",
        "3",
        "--seed",
        "3",
        "--algo",
        "hc",
        "--bootstrap",
        "3",
        "--missing",
        "em",
        "--em-rounds",
        "3",
        "--em-tol",
        "1e-7",
        "--threshold",
        "0.5",
    ]);
    let share: Vec<Vec<f64>> = serde_json::from_value(v["matrix"].clone()).unwrap();
    assert_eq!(share, m.share);
    let mut cli: Vec<(String, String)> = serde_json::from_value(v["edges"].clone()).unwrap();
    let mut dag = r.dag.clone();
    cli.sort();
    dag.sort();
    assert_eq!(cli, dag);
    // The CLI reads and prepares the same incomplete data.
    let v = run_json(&[
        "fit",
        "--data",
        dir.path().join("m.csv").to_str().unwrap(),
        "--spec",
        dir.path().join("spec.ron").to_str().unwrap(),
        "--prep-seed",
        "3",
        "--network",
        dot.to_str().unwrap(),
        "--missing",
        "em",
        "--em-tol",
        "1e-7",
        "--prior",
        "bdeu:1",
        "-o",
        dir.path().join("f.bif").to_str().unwrap(),
    ]);
    assert_eq!(
        v["missing_cells"].as_u64().unwrap() as usize,
        inc.missing_cells()
    );
    // ... and EM's fit of the session's DAG is `fit --spec --missing em`'s, iteration by
    // iteration.
    let trace = r.em.as_ref().unwrap();
    let cli: Vec<f64> = serde_json::from_value(v["log_likelihood_per_iteration"].clone()).unwrap();
    assert_eq!(cli, trace.log_likelihood);
    // The same session with listwise deletion learns from fewer rows: a different matrix.
    let drop = dir.path().join("drop.ron");
    std::fs::write(&drop, session_text(dir.path(), "Drop", false)).unwrap();
    replay_ok(&drop, "--update");
    let d = session::load(&drop).unwrap();
    let dr = d.results.as_ref().unwrap();
    assert!(dr.rows.0 < r.rows.0, "{:?} vs {:?}", dr.rows, r.rows);
    run_ok(&["replay", whole.to_str().unwrap(), "--check"]);
}

#[test]
fn an_em_session_without_missing_cells_gives_the_plain_sessions_results() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path(), 0.0);
    let mut results = Vec::new();
    for missing in ["Error", "Em"] {
        let path = dir.path().join(format!("{missing}.ron"));
        std::fs::write(&path, session_text(dir.path(), missing, true)).unwrap();
        replay_ok(&path, "--update");
        replay_ok(&path, "--check");
        results.push(session::load(&path).unwrap().results.unwrap());
    }
    let (plain, em) = (&mut results[0].clone(), &mut results[1].clone());
    assert!(plain.em.is_none());
    let trace = em.em.take().unwrap();
    assert_eq!(trace.missing_cells, 0);
    assert_eq!(trace.iterations, 0);
    // The fingerprints differ (EM's options are hashed under missing: Em); the networks
    // do not.
    let (a, b) = (plain.network.take().unwrap(), em.network.take().unwrap());
    assert_eq!(a.net, b.net);
    assert_ne!(a.fingerprint, b.fingerprint);
    assert_eq!(plain, em, "bit for bit");
    assert!(replay::differences(plain, em).is_empty());
}

#[test]
fn em_sessions_refuse_gaussian_nodes() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path(), 0.1);
    // A Gaussian node is refused, naming it.
    let text = session_text(dir.path(), "Em", false).replace(
        "(name: \"either\", kind: Continuous(discretize: Manual(boundaries: [[1.5]])))",
        "(name: \"either\", kind: Continuous(model: Gaussian))",
    );
    let path = dir.path().join("gauss.ron");
    std::fs::write(&path, text).unwrap();
    let out = bnlab()
        .arg("replay")
        .arg(&path)
        .arg("--update")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("node 'either' is Gaussian"), "{e}");
}

#[test]
fn an_em_session_with_a_test_file_takes_its_gaps_as_missing_evidence() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path(), 0.1);
    // The test file: other rows of the same network, with gaps (the target's too).
    let data = asia(200, 32);
    let gap = gaps(&data, 0.15, 10);
    write_pair(
        &data,
        &gap,
        &dir.path().join("td.csv"),
        &dir.path().join("t.csv"),
    );
    let dysp = data.index_of("dysp").unwrap();
    let labelled = gap.iter().filter(|g| !g[dysp]).count();
    let text =
        session_text(dir.path(), "Em", true).replace("Fraction(0.25)", "TestFile(\"t.csv\")");
    let path = dir.path().join("tf.ron");
    std::fs::write(&path, text).unwrap();
    replay_ok(&path, "--update");
    replay_ok(&path, "--check");
    let s = session::load(&path).unwrap();
    let r = s.results.as_ref().unwrap();
    assert_eq!(r.rows, (700, 200));
    // Every test row with its target is evaluated, whatever else it misses.
    let c = r.confusion.as_ref().unwrap();
    assert_eq!(c.counts.iter().flatten().sum::<u64>() as usize, labelled);
    for b in &r.baselines {
        let n: u64 = b.confusion.counts.iter().flatten().sum();
        assert_eq!(n as usize, labelled, "{}", b.algo);
    }
    assert!(r.test_sha256.is_some());
}
