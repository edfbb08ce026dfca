//! Issue 32 §1 and §2 on the CLI: one-state nodes are warnings naming the node and why
//! (`discretize`, `learn`, `fit` with `--spec`; stderr and JSON `warnings`; `ensemble` and
//! `evaluate` with `--spec` on stderr), `predict` fills a
//! row's missing columns of a multi-column node with their conditional mean, and the HTML
//! report marks a one-state node.

use std::path::Path;

use bnlab::prep::pipeline::NodeTransform;
use bnlab::session::{self, compute};

use crate::common::{bnlab, root};

/// `lab` (two labels), `flat` (one value), `bell` (one bell-shaped mode), `y` (depends on
/// `lab`).
fn write_data(dir: &Path) {
    let mut text = String::from("lab,flat,bell,y\n");
    for i in 0..200 {
        let p = (i as f64 + 0.5) / 200.0;
        let v = (p / (1.0 - p)).ln();
        let lab = if i % 3 == 0 { "a" } else { "b" };
        let y = if lab == "a" { 1.0 } else { 5.0 } + (i % 7) as f64 * 0.1;
        text.push_str(&format!("{lab},7,{v},{y}\n"));
    }
    std::fs::write(dir.join("d.csv"), text).unwrap();
    std::fs::write(
        dir.join("spec.ron"),
        r#"[(name: "lab", kind: Discrete),
            (name: "flat", kind: Continuous(discretize: EqualWidth(bins: [3]))),
            (name: "bell", kind: Continuous(discretize: Gmm(components: Auto(min: 1, max: 3)))),
            (name: "y", kind: Continuous(discretize: EqualFrequency(bins: [2])))]"#,
    )
    .unwrap();
}

const FLAT: &str = "node 'flat' has one state: all its training values are equal";
const BELL: &str = "node 'bell' has one state: BIC chose 1 component";

fn run(dir: &Path, args: &[&str]) -> (serde_json::Value, String) {
    let o = bnlab().current_dir(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{args:?}: {err}");
    let v = serde_json::from_slice(&o.stdout).unwrap_or(serde_json::Value::Null);
    (v, err)
}

#[test]
fn one_state_nodes_are_warnings_on_stderr_and_in_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_data(d);
    let (v, err) = run(
        d,
        &[
            "discretize",
            "--json",
            "--data",
            "d.csv",
            "--spec",
            "spec.ron",
            "-o",
            "o.csv",
        ],
    );
    for w in [FLAT, BELL] {
        assert!(err.contains(&format!("warning: {w}")), "{err}");
        let warnings = v["warnings"].as_array().unwrap();
        assert!(
            warnings.iter().any(|x| x.as_str().unwrap().starts_with(w)),
            "{w}: {warnings:?}"
        );
    }
    assert!(!err.contains("node 'y' has one state") && !err.contains("node 'lab' has one"));
    // The nodes' JSON reports say why too.
    let nodes = v["nodes"].as_array().unwrap();
    assert_eq!(nodes[1]["one_state"], "all its training values are equal");
    assert!(nodes[3].get("one_state").is_none());
    // learn and fit run the same preparation: the same warnings on stderr.
    let (_, err) = run(
        d,
        &[
            "learn", "--data", "d.csv", "--spec", "spec.ron", "-o", "dag.dot",
        ],
    );
    assert!(err.contains(FLAT) && err.contains(BELL), "{err}");
    let (_, err) = run(
        d,
        &[
            "fit",
            "--data",
            "d.csv",
            "--spec",
            "spec.ron",
            "--network",
            "dag.dot",
            "-o",
            "net.ron",
        ],
    );
    assert!(err.contains(FLAT) && err.contains(BELL), "{err}");
}

fn copy_session(name: &str, dir: &Path) -> std::path::PathBuf {
    let text =
        std::fs::read_to_string(root().join("sessions").join(format!("{name}.ron"))).unwrap();
    let text = text.replace(
        "\"../data/",
        &format!("\"{}/", root().join("data").display()),
    );
    let dst = dir.join(format!("{name}.ron"));
    std::fs::write(&dst, text).unwrap();
    dst
}

/// The posterior columns of a `predict` output (every column but `line`).
fn predictions(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn predict_fills_missing_columns_of_a_pca_node_with_their_conditional_mean() {
    let dir = tempfile::tempdir().unwrap();
    let sp = copy_session("grasp", dir.path());
    let s = session::load(&sp).unwrap();
    let model = compute::session_model(&s, dir.path()).unwrap();
    // The zern node: PCA over 70+ columns, with the moments of its complete rows.
    let node = model
        .prepared
        .nodes
        .iter()
        .find(|n| n.name == "zern")
        .unwrap();
    let NodeTransform::Continuous { columns, fill, .. } = &node.transform else {
        panic!("zern is discretized")
    };
    let fill = fill
        .as_ref()
        .expect("a multi-column node stores its moments");
    let text = std::fs::read_to_string(root().join("data/grasp/grasp.csv")).unwrap();
    let lines: Vec<&str> = text.lines().take(6).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let gaps = [col(&columns[3]), col(&columns[10])];
    // Row 1: two zern cells empty; the same row with those cells set to the conditional
    // mean of the fitted moments (shortest round-trip text, so the same numbers).
    let mut row: Vec<f64> = columns
        .iter()
        .map(|c| lines[1].split(',').nth(col(c)).unwrap().parse().unwrap())
        .collect();
    row[3] = f64::NAN;
    row[10] = f64::NAN;
    assert!(fill.fill_row(&mut row));
    let mut with_gaps = vec![lines[0].to_string()];
    let mut filled = vec![lines[0].to_string()];
    for (i, l) in lines[1..].iter().enumerate() {
        let mut a: Vec<String> = l.split(',').map(String::from).collect();
        let mut b = a.clone();
        if i == 0 {
            for (&g, k) in gaps.iter().zip([3, 10]) {
                a[g].clear();
                b[g] = format!("{}", row[k]);
            }
        }
        with_gaps.push(a.join(","));
        filled.push(b.join(","));
    }
    let (gp, fp) = (dir.path().join("gaps.csv"), dir.path().join("filled.csv"));
    std::fs::write(&gp, with_gaps.join("\n") + "\n").unwrap();
    std::fs::write(&fp, filled.join("\n") + "\n").unwrap();
    let orig = dir.path().join("orig.csv");
    std::fs::write(&orig, lines.join("\n") + "\n").unwrap();
    let mut out = Vec::new();
    for (csv, name) in [(&gp, "pg.csv"), (&fp, "pf.csv"), (&orig, "po.csv")] {
        let o = bnlab()
            .args(["predict", "--session"])
            .arg(&sp)
            .arg("--data")
            .arg(csv)
            .arg("-o")
            .arg(dir.path().join(name))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.push(predictions(&dir.path().join(name)));
    }
    // The row with gaps predicts as its filled copy; the other rows are unchanged.
    assert_eq!(out[0], out[1]);
    assert_eq!(out[0][2..], out[2][2..]);
}

/// `ensemble` and `evaluate` with `--spec` run the same preparation: the one-state warnings
/// name the nodes on stderr (issue 32 §2).
#[test]
fn ensemble_and_evaluate_with_spec_warn_of_one_state_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_data(d);
    let (v, err) = run(
        d,
        &[
            "--json",
            "ensemble",
            "--data",
            "d.csv",
            "--spec",
            "spec.ron",
            "--algo",
            "hc",
            "--bootstrap",
            "2",
        ],
    );
    assert!(err.contains(FLAT) && err.contains(BELL), "{err}");
    assert!(!err.contains("node 'y' has one state"), "{err}");
    assert_eq!(v["runs"], 2);
    run(
        d,
        &[
            "learn", "--data", "d.csv", "--spec", "spec.ron", "-o", "dag.dot",
        ],
    );
    run(
        d,
        &[
            "fit",
            "--data",
            "d.csv",
            "--spec",
            "spec.ron",
            "--network",
            "dag.dot",
            "-o",
            "net.ron",
        ],
    );
    let (v, err) = run(
        d,
        &[
            "--json",
            "evaluate",
            "--network",
            "net.ron",
            "--data",
            "d.csv",
            "--spec",
            "spec.ron",
            "--target",
            "lab",
        ],
    );
    assert!(err.contains(FLAT) && err.contains(BELL), "{err}");
    assert_eq!(v["target"], "lab");
}
