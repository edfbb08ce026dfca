//! `fit`, `evaluate` and `infer` on mixed data from the command line (issue 26): a DAG
//! learned from a raw mixed CSV is fitted into a `ClgNet` whose parameters are the
//! generative model's within sampling error; `evaluate --apply` classifies test rows as the
//! library does and about as well as the true network; `infer --values` is the exact
//! posterior; and the mistakes a user can make are errors that name the node.

use std::path::Path;

use bnlab::data::mixed::MixedTable;
use bnlab::infer::clg_fit::evaluate_clg;
use bnlab::infer::clg_infer::{posterior, ClgEngine, MixedEvidence};
use bnlab::network::clg::{ClgNet, ClgNetwork, LocalModel, Regression};
use bnlab::network::generative::GenerativeModel;
use bnlab::prep::Prepared;

use crate::common::{bnlab, root};

const SPEC: &str = r#"[
    (name: "A", kind: Discrete),
    (name: "B", kind: Discrete),
    (name: "X", kind: Continuous(model: Gaussian)),
    (name: "Y", kind: Continuous(model: Gaussian)),
    (name: "Z", kind: Continuous(model: Gaussian)),
]"#;

/// Runs bnlab in `dir`; (success, stdout, stderr).
fn run(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let out = bnlab().current_dir(dir).args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn ok_json(dir: &Path, args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = run(dir, args);
    assert!(ok, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"))
}

/// An error run: its stderr.
fn fails(dir: &Path, args: &[&str]) -> String {
    let (ok, out, err) = run(dir, args);
    assert!(!ok, "{args:?} should fail: {out}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err
}

/// clg_tiny's training (5 000 rows, seed 3) and test (2 000 rows, seed 4) rows, the spec,
/// a learned DAG and the fit of it: `net.ron` and `prep.ron`. Returns the model and the
/// fit's JSON.
fn setup(dir: &Path) -> (GenerativeModel, serde_json::Value) {
    let model = GenerativeModel::read(root().join("data/clg_tiny/clg_tiny.ron")).unwrap();
    for (file, rows, seed) in [("train.csv", 5000, 3), ("test.csv", 2000, 4)] {
        model
            .sample(rows, seed)
            .unwrap()
            .write_csv_file(dir.join(file), 8)
            .unwrap();
    }
    std::fs::write(dir.join("spec.ron"), SPEC).unwrap();
    ok_json(
        dir,
        &[
            "learn",
            "--json",
            "--data",
            "train.csv",
            "--spec",
            "spec.ron",
            "-o",
            "dag.dot",
        ],
    );
    let fit = ok_json(
        dir,
        &[
            "fit",
            "--json",
            "--data",
            "train.csv",
            "--spec",
            "spec.ron",
            "--network",
            "dag.dot",
            "-o",
            "net.ron",
            "--fit-out",
            "prep.ron",
        ],
    );
    (model, fit)
}

fn regressions<'a>(net: &'a ClgNetwork, name: &str) -> &'a [Regression] {
    let v = net.require(name).unwrap();
    match &net.node(v).model {
        LocalModel::Gaussian { regressions } => regressions,
        m => panic!("{name}: not Gaussian: {m:?}"),
    }
}

fn parents(net: &ClgNetwork, name: &str) -> (Vec<String>, Vec<String>) {
    let node = net.node(net.require(name).unwrap());
    (
        node.discrete_parents.clone(),
        node.continuous_parents.clone(),
    )
}

/// Every entry of `got` within `tol` of `want`.
fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= tol,
            "{what}: {got:?} vs true {want:?} (tol {tol})"
        );
    }
}

fn test_rows(dir: &Path) -> bnlab::data::dataset::Dataset {
    let prep = Prepared::read(dir.join("prep.ron")).unwrap();
    prep.apply(&MixedTable::read(dir.join("test.csv")).unwrap())
        .unwrap()
}

#[test]
fn fit_evaluate_and_infer_a_mixed_network_from_raw_rows() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let (model, fit) = setup(dir);
    assert_eq!(fit["format"], "clg");
    assert_eq!(fit["rows"], 5000);
    assert_eq!(fit["gaussian"], serde_json::json!(["X", "Y", "Z"]));
    assert_eq!(fit["ridged"], serde_json::json!([]));
    assert!(fit["log_likelihood"].as_f64().unwrap().is_finite());

    // The fitted parameters are the model's within sampling error. X, Y and Z have the
    // same parents in every DAG of the truth's class (Y and Z are colliders), so the learned
    // DAG gives them their true families.
    let net = ClgNet::read(dir.join("net.ron")).unwrap();
    let truth = model.to_clg_network().unwrap();
    assert!(
        (fit["log_likelihood"].as_f64().unwrap()
            - bnlab::infer::clg_fit::clg_log_likelihood(&net, &prepared_train(dir)).unwrap())
        .abs()
            < 1e-6 * fit["log_likelihood"].as_f64().unwrap().abs()
    );
    for name in ["X", "Y", "Z"] {
        assert_eq!(parents(&net, name), parents(&truth, name), "{name}");
        let (got, want) = (regressions(&net, name), regressions(&truth, name));
        assert_eq!(got.len(), want.len(), "{name}");
        for (c, (g, w)) in got.iter().zip(want).enumerate() {
            let what = format!("{name}, configuration {c}");
            assert!(g.rows > 300, "{what}: {} rows", g.rows);
            close(
                &format!("{what} intercept"),
                &g.intercept,
                &w.intercept,
                0.2,
            );
            close(
                &format!("{what} coefficients"),
                &g.coefficients,
                &w.coefficients,
                0.1,
            );
            // Covariances relative to their scale.
            let tol = 0.15 * w.covariance.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            close(
                &format!("{what} covariance"),
                &g.covariance,
                &w.covariance,
                tol,
            );
        }
    }

    // evaluate --apply: the library's accuracy on the same rows, and about the truth's.
    let ev = ok_json(
        dir,
        &[
            "evaluate",
            "--json",
            "--network",
            "net.ron",
            "--data",
            "test.csv",
            "--apply",
            "prep.ron",
            "--target",
            "A",
        ],
    );
    let test = test_rows(dir);
    let lib = evaluate_clg(&net, &test, "A", None).unwrap();
    let acc = ev["accuracy"].as_f64().unwrap();
    assert_eq!(acc, lib.accuracy());
    assert_eq!(ev["rows"], 2000);
    assert_eq!(ev["counts"], serde_json::to_value(&lib.counts).unwrap());
    assert_eq!(
        ev["evidence_nodes"],
        serde_json::json!(["B", "X", "Y", "Z"])
    );
    // Z is independent of A given B, X and Y.
    assert_eq!(ev["requisite_nodes"], serde_json::json!(["B", "X", "Y"]));
    let true_acc = evaluate_clg(&truth, &test, "A", None).unwrap().accuracy();
    assert!(
        (acc - true_acc).abs() < 0.02,
        "fitted {acc} vs true network {true_acc}"
    );
    assert!(acc > 0.75, "{acc}");

    // evaluate --spec: with only discrete and Gaussian nodes (no PCA), the test rows are
    // prepared as by --apply, and nothing is re-fitted.
    let (ok, out, err) = run(
        dir,
        &[
            "evaluate",
            "--json",
            "--network",
            "net.ron",
            "--data",
            "test.csv",
            "--spec",
            "spec.ron",
            "--target",
            "A",
        ],
    );
    assert!(ok, "{err}");
    assert!(!err.contains("re-fits"), "{err}");
    let by_spec: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(by_spec["accuracy"].as_f64().unwrap(), acc);

    // infer on the first test row: the exact posterior and log-evidence.
    let csv = std::fs::read_to_string(dir.join("test.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cell = |col: &str| row[header.iter().position(|h| *h == col).unwrap()];
    let values = format!(
        "X={},Y={},Z={}:{}",
        cell("X"),
        cell("Y"),
        cell("Z.0"),
        cell("Z.1")
    );
    let evidence = format!("B={}", cell("B"));
    let inf = ok_json(
        dir,
        &[
            "infer",
            "--json",
            "--network",
            "net.ron",
            "--query",
            "A",
            "--evidence",
            &evidence,
            "--values",
            &values,
        ],
    );
    let num = |s: &str| s.parse::<f64>().unwrap();
    let b = net.require("B").unwrap();
    let state = net.states(b).iter().position(|s| s == cell("B")).unwrap();
    let e = MixedEvidence::new(&net)
        .with_state(b, state)
        .with_values(net.require("X").unwrap(), vec![num(cell("X"))])
        .with_values(net.require("Y").unwrap(), vec![num(cell("Y"))])
        .with_values(
            net.require("Z").unwrap(),
            vec![num(cell("Z.0")), num(cell("Z.1"))],
        );
    let a = net.require("A").unwrap();
    let want = posterior(&net, a, &e).unwrap();
    let got: Vec<f64> = net
        .states(a)
        .iter()
        .map(|s| inf["posterior"][s].as_f64().unwrap())
        .collect();
    close("posterior", &got, &want, 1e-12);
    let q = ClgEngine::new(&net, a).unwrap().query(&e).unwrap();
    assert!((inf["log_evidence"].as_f64().unwrap() - q.log_evidence).abs() < 1e-9);
    assert_eq!(inf["evidence"]["B"], cell("B"));
    assert_eq!(inf["values"]["Z"].as_array().unwrap().len(), 2);
    // The same row through evaluate's posterior (rows are classified one by one).
    let c = bnlab::infer::clg_fit::classify_clg(&net, &test, "A", None).unwrap();
    close("evaluate's first row", &c.posteriors[0], &want, 1e-12);

    // Text output names the evidence and says the evidence's value is a density.
    let (ok, text, err) = run(
        dir,
        &[
            "infer",
            "--network",
            "net.ron",
            "--query",
            "A",
            "--values",
            "Z=0.5:-1",
        ],
    );
    assert!(ok, "{err}");
    assert!(text.starts_with("P(A | Z=(0.5, -1))"), "{text}");
    assert!(text.contains("ln p(evidence)"), "{text}");
}

/// The training rows as `fit --spec` prepared them.
fn prepared_train(dir: &Path) -> bnlab::data::dataset::Dataset {
    let prep = Prepared::read(dir.join("prep.ron")).unwrap();
    prep.apply(&MixedTable::read(dir.join("train.csv")).unwrap())
        .unwrap()
}

#[test]
fn mixed_mistakes_are_errors_that_name_the_node() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    setup(dir);
    // BIF output with Gaussian nodes.
    let e = fails(
        dir,
        &[
            "fit",
            "--data",
            "train.csv",
            "--spec",
            "spec.ron",
            "--network",
            "dag.dot",
            "-o",
            "net.bif",
        ],
    );
    assert!(
        e.contains("net.bif") && e.contains("BIF cannot hold Gaussian nodes (X, Y, Z)"),
        "{e}"
    );
    assert!(e.contains(".ron"), "{e}");
    assert!(!dir.join("net.bif").exists());
    let infer = |extra: &[&str]| {
        let mut args = vec!["infer", "--network", "net.ron", "--query", "A"];
        args.extend_from_slice(extra);
        fails(dir, &args)
    };
    // A vector of the wrong length.
    let e = infer(&["--values", "Z=0.1"]);
    assert!(
        e.contains("'Z' has 2 dimension(s)") && e.contains("Z=x1:x2"),
        "{e}"
    );
    let e = infer(&["--values", "Z=0.1:2:3"]);
    assert!(e.contains("3 value(s)"), "{e}");
    // A state for a Gaussian node, values for a discrete one.
    let e = infer(&["--evidence", "X=1.5"]);
    assert!(
        e.contains("'X' is a Gaussian node") && e.contains("--values X="),
        "{e}"
    );
    let e = infer(&["--values", "B=1"]);
    assert!(
        e.contains("'B' is a discrete node") && e.contains("--evidence B="),
        "{e}"
    );
    // Not a number, an unknown node or state, a Gaussian query, soft evidence.
    let e = infer(&["--values", "X=1.5x"]);
    assert!(e.contains("'1.5x' is not a finite number"), "{e}");
    let e = infer(&["--values", "W=1"]);
    assert!(
        e.contains("unknown node 'W'") && e.contains("net.ron"),
        "{e}"
    );
    let e = infer(&["--evidence", "B=b9"]);
    assert!(e.contains("'b9'") && e.contains("b0, b1, b2"), "{e}");
    let e = infer(&["--values", "X=1,X=2"]);
    assert!(e.contains("'X' given twice"), "{e}");
    let e = infer(&["--soft", "B=0.2:0.3:0.5"]);
    assert!(e.contains("--soft"), "{e}");
    let e = fails(dir, &["infer", "--network", "net.ron", "--query", "Y"]);
    assert!(e.contains("--query Y") && e.contains("Gaussian"), "{e}");
    // evaluate: a mixed network needs the preparation; a Gaussian target is refused.
    let e = fails(
        dir,
        &[
            "evaluate",
            "--network",
            "net.ron",
            "--data",
            "test.csv",
            "--target",
            "A",
        ],
    );
    assert!(e.contains("--apply") && e.contains("--spec"), "{e}");
    let e = fails(
        dir,
        &[
            "evaluate",
            "--network",
            "net.ron",
            "--data",
            "test.csv",
            "--apply",
            "prep.ron",
            "--target",
            "Y",
        ],
    );
    assert!(e.contains("'Y'") && e.contains("Gaussian"), "{e}");
}

#[test]
fn evaluate_spec_warns_about_refitted_discretizations() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    setup(dir);
    // Y discretized: the network (Y Gaussian) does not match, and the warning names Y.
    std::fs::write(
        dir.join("disc.ron"),
        SPEC.replace(
            r#"(name: "Y", kind: Continuous(model: Gaussian))"#,
            r#"(name: "Y", kind: Continuous(discretize: EqualFrequency(bins: [3])))"#,
        ),
    )
    .unwrap();
    let e = fails(
        dir,
        &[
            "evaluate",
            "--network",
            "net.ron",
            "--data",
            "test.csv",
            "--spec",
            "disc.ron",
            "--target",
            "A",
        ],
    );
    assert!(
        e.contains("re-fits") && e.contains("Y (discretized)"),
        "{e}"
    );
    assert!(e.contains("node 'Y' is Gaussian in the network"), "{e}");
}

#[test]
fn ridged_and_unseen_fits_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    // 14 rows: A alternates; B = b1 only in rows 3 and 5 (A = a1), so Z | A, B has two rows
    // for (a1, b1) — too few for its 2 × 2 covariance, which is ridged — and none for
    // (a0, b1), which gets the pooled regression.
    let mut csv = String::from("A,B,X,Y,Z.0,Z.1\n");
    for i in 0..14 {
        let f = i as f64;
        let x = 2.0 * (1.3 * f).sin();
        let y = (0.7 * f).cos() + 0.1 * f;
        csv.push_str(&format!(
            "{},{},{x},{y},{},{}\n",
            if i % 2 == 0 { "a0" } else { "a1" },
            if i == 3 || i == 5 { "b1" } else { "b0" },
            x + (2.1 * f).sin(),
            y - 0.5 * (1.1 * f).cos()
        ));
    }
    std::fs::write(dir.join("few.csv"), csv).unwrap();
    std::fs::write(dir.join("spec.ron"), SPEC).unwrap();
    std::fs::write(
        dir.join("g.dot"),
        "digraph g { A -> Y; X -> Y; A -> Z; B -> Z; X -> Z; Y -> Z; }\n",
    )
    .unwrap();
    let args = [
        "fit",
        "--data",
        "few.csv",
        "--spec",
        "spec.ron",
        "--network",
        "g.dot",
        "-o",
        "few.ron",
    ];
    let (ok, out, err) = run(dir, &[&["--json"], &args[..]].concat());
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["unseen"]["Z"], 1, "{v}");
    assert_eq!(v["unseen"]["Y"], 0, "{v}");
    let ridged = v["ridged"].as_array().unwrap();
    assert_eq!(ridged.len(), 1, "{v}");
    let r = &ridged[0];
    assert_eq!(r["node"], "Z");
    assert_eq!(r["rows"], 2);
    assert_eq!(r["assignment"], serde_json::json!({"A": "a1", "B": "b1"}));
    let msg = r["message"].as_str().unwrap();
    assert!(
        msg.contains("A=a1, B=b1") && msg.contains("ridged"),
        "{msg}"
    );
    assert!(err.contains(&format!("warning: {msg}")), "{err}");
    // The text report too, and the file is a valid mixed network.
    let (ok, text, err) = run(dir, &args);
    assert!(ok && err.contains(&format!("warning: {msg}")), "{err}");
    assert!(
        text.contains("Z: 1 parent configuration(s) never seen") && text.contains("1 ridged"),
        "{text}"
    );
    let net = ClgNet::read(dir.join("few.ron")).unwrap();
    // Configurations over (A, B), B fastest: (a0, b1) is the unseen one.
    let rows: Vec<usize> = regressions(&net, "Z").iter().map(|r| r.rows).collect();
    assert_eq!(rows, [7, 0, 5, 2]);
}
