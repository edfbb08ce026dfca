//! Learning with Gaussian nodes from the command line (issue 26): `learn --spec` keeps nodes
//! Gaussian, scores them with the conditional Gaussian BIC by default, recovers the
//! structure of a CLG generative model up to Markov equivalence, and does not depend on the
//! order of the CSV's columns or of the specs.

use bnlab::network::cpdag::cpdag;
use bnlab::network::dag::Dag;
use bnlab::network::generative::GenerativeModel;

use crate::common::{bnlab, root};

const SPEC: &str = r#"[
    (name: "A", kind: Discrete),
    (name: "B", kind: Discrete),
    (name: "X", kind: Continuous(model: Gaussian)),
    (name: "Y", kind: Continuous(model: Gaussian)),
    (name: "Z", kind: Continuous(model: Gaussian)),
]"#;

/// `clg_tiny` sampled into `dir/s.csv` (5 000 rows), with the spec in `dir/spec.ron`.
fn sampled(dir: &std::path::Path) -> GenerativeModel {
    let model = GenerativeModel::read(root().join("data/clg_tiny/clg_tiny.ron")).unwrap();
    model
        .sample(5000, 3)
        .unwrap()
        .write_csv_file(dir.join("s.csv"), 8)
        .unwrap();
    std::fs::write(dir.join("spec.ron"), SPEC).unwrap();
    model
}

fn learn(dir: &std::path::Path, data: &str, spec: &str, extra: &[&str]) -> serde_json::Value {
    let out = bnlab()
        .current_dir(dir)
        .args(["learn", "--json", "--data", data, "--spec", spec])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{extra:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The learned DAG over `names` (the JSON's arcs by name).
fn dag_of(v: &serde_json::Value, names: &[String]) -> Dag {
    let idx = |s: &serde_json::Value| names.iter().position(|n| n == s.as_str().unwrap()).unwrap();
    let arcs: Vec<(usize, usize)> = v["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (idx(&e[0]), idx(&e[1])))
        .collect();
    Dag::from_edges(names.len(), &arcs).unwrap()
}

fn arcs_by_name(v: &serde_json::Value) -> Vec<(String, String)> {
    let mut a: Vec<(String, String)> = v["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_str().unwrap().into(), e[1].as_str().unwrap().into()))
        .collect();
    a.sort();
    a
}

#[test]
fn score_based_learners_recover_the_clg_truth_up_to_equivalence() {
    let dir = tempfile::tempdir().unwrap();
    let model = sampled(dir.path());
    let names = model.names();
    let truth = cpdag(&model.true_dag());
    for algo in ["boss", "ges", "hc", "tabu", "exact"] {
        let v = learn(dir.path(), "s.csv", "spec.ron", &["--algo", algo]);
        assert_eq!(
            v["score_kind"], "cg-bic",
            "{algo}: the default score with Gaussian nodes"
        );
        let bic = learn(
            dir.path(),
            "s.csv",
            "spec.ron",
            &["--algo", algo, "--score", "bic"],
        );
        assert_eq!(bic["score_kind"], "cg-bic", "{algo}: bic on Gaussian nodes");
        assert_eq!(bic["score"], v["score"]);
        let shd = bnlab::network::compare::cpdag_shd(&cpdag(&dag_of(&v, &names)), &truth).unwrap();
        assert_eq!(shd, 0, "{algo}: {:?}", v["edges"]);
    }
}

#[test]
fn gaussian_parents_of_discrete_nodes_are_opt_in_and_score_at_least_as_high() {
    let dir = tempfile::tempdir().unwrap();
    sampled(dir.path());
    let clg = learn(dir.path(), "s.csv", "spec.ron", &["--algo", "exact"]);
    let cg = learn(
        dir.path(),
        "s.csv",
        "spec.ron",
        &["--algo", "exact", "--gaussian-into-discrete"],
    );
    let gaussian = ["X", "Y", "Z"];
    let into_discrete = |v: &serde_json::Value| {
        arcs_by_name(v)
            .into_iter()
            .filter(|(a, b)| gaussian.contains(&a.as_str()) && !gaussian.contains(&b.as_str()))
            .count()
    };
    assert_eq!(into_discrete(&clg), 0, "{:?}", clg["edges"]);
    // The unrestricted optimum is at least the restricted one; on this data (Z is a mixture
    // over B given A) the conditional Gaussian score does take Gaussian parents for A.
    assert!(cg["score"].as_f64().unwrap() >= clg["score"].as_f64().unwrap());
    assert!(into_discrete(&cg) > 0, "{:?}", cg["edges"]);
}

#[test]
fn the_result_does_not_depend_on_the_column_or_spec_order() {
    let dir = tempfile::tempdir().unwrap();
    sampled(dir.path());
    let text = std::fs::read_to_string(dir.path().join("s.csv")).unwrap();
    // Columns A,B,X,Y,Z.0,Z.1 → Z.1,Y,A,Z.0,X,B.
    let order = [5, 3, 0, 4, 2, 1];
    let permuted: String = text
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            order
                .iter()
                .map(|&i| cells[i])
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect();
    std::fs::write(dir.path().join("p.csv"), permuted).unwrap();
    let mut lines: Vec<&str> = SPEC.lines().filter(|l| l.contains("name:")).collect();
    lines.reverse();
    std::fs::write(
        dir.path().join("p.ron"),
        format!("[\n{}\n]", lines.join("\n")),
    )
    .unwrap();
    for algo in ["boss", "hc", "ges"] {
        let a = learn(
            dir.path(),
            "s.csv",
            "spec.ron",
            &["--algo", algo, "--gaussian-into-discrete"],
        );
        let b = learn(
            dir.path(),
            "p.csv",
            "p.ron",
            &["--algo", algo, "--gaussian-into-discrete"],
        );
        assert_eq!(arcs_by_name(&a), arcs_by_name(&b), "{algo}");
        assert_eq!(
            a["score"].as_f64().unwrap().to_bits(),
            b["score"].as_f64().unwrap().to_bits(),
            "{algo}"
        );
    }
}

#[test]
fn bdeu_and_bif_output_are_refused_and_bic_is_the_conditional_gaussian_bic() {
    let dir = tempfile::tempdir().unwrap();
    sampled(dir.path());
    let run = |extra: &[&str]| {
        let out = bnlab()
            .current_dir(dir.path())
            .args([
                "learn", "--data", "s.csv", "--spec", "spec.ron", "--algo", "hc",
            ])
            .args(extra)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{extra:?}");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let e = run(&["--score", "bdeu"]);
    assert!(
        e.contains("Gaussian node 'X'") && e.contains("cg-bic, cg-aic or cg-ll"),
        "{e}"
    );
    let e = run(&["-o", "net.bif"]);
    assert!(e.contains("BIF cannot hold Gaussian nodes"), "{e}");
}
