//! `predict` without the training file (issue 32 §3/§4): the network a session's results
//! store, the export bundle (`--bundle`), the one-state rule of bundles, and `--evidence`.

use std::path::{Path, PathBuf};
use std::process::Output;

use bnlab::session::{self, compute};

use crate::common::{bnlab, root};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// `dir/sessions/NAME.ron` (the example session after `edit`) beside a copy of its data
/// folder `dir/data/DATA`, so that the data can be moved away; computed with
/// `replay --update` (so it stores its network).
pub fn computed_session(
    name: &str,
    data: &str,
    dir: &Path,
    edit: impl Fn(String) -> String,
) -> PathBuf {
    copy_dir(
        &root().join("data").join(data),
        &dir.join("data").join(data),
    );
    std::fs::create_dir_all(dir.join("sessions")).unwrap();
    let text =
        std::fs::read_to_string(root().join("sessions").join(format!("{name}.ron"))).unwrap();
    let sp = dir.join("sessions").join(format!("{name}.ron"));
    std::fs::write(&sp, edit(text)).unwrap();
    let o = bnlab()
        .arg("replay")
        .arg(&sp)
        .arg("--update")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    sp
}

/// `rows` lines of `csv` (every `step`-th), with some cells emptied (never column `keep`).
pub fn rows_with_gaps(csv: &Path, out: &Path, step: usize, rows: usize, keep: Option<&str>) {
    let data = std::fs::read_to_string(csv).unwrap();
    let mut lines = data.lines();
    let header = lines.next().unwrap();
    let names: Vec<&str> = header.split(',').collect();
    let mut text = format!("{header}\n");
    for (i, l) in lines.step_by(step).take(rows).enumerate() {
        let mut cells: Vec<&str> = l.split(',').collect();
        for (c, cell) in cells.iter_mut().enumerate() {
            if Some(names[c]) != keep && (i * 7 + c * 3) % 11 == 0 {
                *cell = "";
            }
        }
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(out, text).unwrap();
}

/// `bnlab predict --MODE FROM --data CSV -o OUT EXTRA...`.
fn predict(mode: &str, from: &Path, csv: &Path, out: &Path, extra: &[&str]) -> Output {
    bnlab()
        .arg("predict")
        .arg(format!("--{mode}"))
        .arg(from)
        .arg("--data")
        .arg(csv)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// (line, posteriors) per row of a predictions CSV.
pub fn posteriors(path: &Path) -> Vec<(usize, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().filter(|h| h.starts_with("P(")).count();
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[0].parse().unwrap(),
                c[1..=k].iter().map(|x| x.parse().unwrap()).collect(),
            )
        })
        .collect()
}

fn assert_close(a: &[(usize, Vec<f64>)], b: &[(usize, Vec<f64>)], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    assert!(!a.is_empty(), "{what}");
    for ((la, pa), (lb, pb)) in a.iter().zip(b) {
        assert_eq!(la, lb, "{what}");
        assert_eq!(pa.len(), pb.len(), "{what}");
        for (x, y) in pa.iter().zip(pb) {
            assert!((x - y).abs() <= tol, "{what}, line {la}: {pa:?} vs {pb:?}");
        }
    }
}

/// A copy of session `sp` without its stored network (`refit.ron` beside it): its
/// predictions refit the network on the training rows, as before networks were stored.
fn without_network(sp: &Path) -> PathBuf {
    let mut s = session::load(sp).unwrap();
    let r = s.results.as_mut().unwrap();
    assert!(r.network.is_some(), "replay --update stores the network");
    r.network = None;
    let out = sp.with_file_name("refit.ron");
    session::save(&s, &out).unwrap();
    out
}

/// Refit, stored network and bundle give the same posteriors, the last two with the
/// training data moved away; `tol` 0 asks for equal bits.
fn stored_and_bundle_equal_refit(
    name: &str,
    data: &str,
    csv: &str,
    keep: Option<&str>,
    edit: impl Fn(String) -> String,
    tol: f64,
) -> PathBuf {
    let dir = tempfile::tempdir().unwrap().keep();
    let sp = computed_session(name, data, &dir, edit);
    let new = dir.join("new.csv");
    rows_with_gaps(&dir.join("data").join(data).join(csv), &new, 29, 150, keep);
    let refit = without_network(&sp);
    let o = predict("session", &refit, &new, &dir.join("refit.csv"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("stores no fitted network") && stderr(&o).contains("refitted"),
        "{}",
        stderr(&o)
    );
    let bundle = dir.join("bundle");
    let o = bnlab()
        .args(["export", "--session"])
        .arg(&sp)
        .arg("--dir")
        .arg(&bundle)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // The training data gone: the stored network and the bundle need none.
    std::fs::rename(dir.join("data"), dir.join("away")).unwrap();
    let o = predict("session", &sp, &new, &dir.join("stored.csv"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("refitted"), "{}", stderr(&o));
    let o = predict("bundle", &bundle, &new, &dir.join("bundle.csv"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The refit does need it.
    let o = predict("session", &refit, &new, &dir.join("x.csv"), &[]);
    assert!(!o.status.success());
    let a = posteriors(&dir.join("refit.csv"));
    assert_close(
        &a,
        &posteriors(&dir.join("stored.csv")),
        tol,
        "stored network",
    );
    assert_close(&a, &posteriors(&dir.join("bundle.csv")), tol, "bundle");
    std::fs::rename(dir.join("away"), dir.join("data")).unwrap();
    dir
}

#[test]
fn stored_network_and_bundle_predict_as_refitting_without_the_training_file() {
    // Discrete (PCA, mixtures, soft nodes): equal bits.
    let dir = stored_and_bundle_equal_refit("grasp", "grasp", "grasp.csv", None, |t| t, 0.0);
    let _ = std::fs::remove_dir_all(dir);
    // Mixed (Gaussian nodes).
    let dir =
        stored_and_bundle_equal_refit("clg_tiny", "clg_tiny", "clg_tiny3000.csv", None, |t| t, 0.0);
    let _ = std::fs::remove_dir_all(dir);
}

/// grasp with two one-state nodes: `ecce` (one equal-frequency bin) forced as a parent of
/// the target and `shcv` (a one-component mixture) forced as its child.
pub fn one_state(text: String) -> String {
    text.replacen(
        "discretize: EqualFrequency(bins: [3]), soft: None),",
        "discretize: EqualFrequency(bins: [1]), soft: None),",
        1,
    )
    .replacen(
        "reduce: Some(Pca(variance: 0.88)), discretize: Gmm(components: Fixed(3)), soft: None),",
        "reduce: Some(Pca(variance: 0.88)), discretize: Gmm(components: Fixed(1)), soft: None),",
        1,
    )
    .replace(
        "            (\"task\", \"upos\"),\n",
        "            (\"task\", \"upos\"),\n            (\"ecce\", \"task\"),\n            (\"task\", \"shcv\"),\n",
    )
}

#[test]
fn a_bundle_leaves_one_state_nodes_out_and_predicts_the_same() {
    let dir = stored_and_bundle_equal_refit("grasp", "grasp", "grasp.csv", None, one_state, 1e-12);
    let sp = dir.join("sessions/grasp.ron");
    let s = session::load(&sp).unwrap();
    let r = s.results.as_ref().unwrap();
    for n in ["ecce", "shcv"] {
        let node = r.nodes.iter().find(|x| x.name == n).unwrap();
        assert_eq!(node.states.len(), 1, "{n}");
    }
    assert!(r.dag.contains(&("ecce".into(), "task".into())));
    assert!(r.dag.contains(&("task".into(), "shcv".into())));
    let bif = std::fs::read_to_string(dir.join("bundle/network.bif")).unwrap();
    assert!(!bif.contains("variable ecce") && !bif.contains("variable shcv"));
    assert!(!bif.contains("[ 1 ]"), "no one-state variable is left");
    let prep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bundle/prep.json")).unwrap())
            .unwrap();
    let dropped: Vec<&str> = prep["dropped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["node"].as_str().unwrap())
        .collect();
    assert_eq!(dropped, ["shcv", "ecce"]);
    assert!(prep["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .all(|n| n["name"] != "ecce" && n["name"] != "shcv"));
    assert!(prep["cpts"].get("ecce").is_none());
    assert_eq!(prep["cpts"]["task"]["parents"], serde_json::json!(["obcl"]));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_stored_network_of_other_settings_is_refitted_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let sp = computed_session("grasp", "grasp", dir.path(), |t| t);
    let base = compute::session_base(&sp);
    let s = session::load(&sp).unwrap();
    let m = compute::session_model(&s, &base).unwrap();
    assert_eq!(m.source, compute::ModelSource::Stored);
    assert!(m.warnings.is_empty());
    // A hand-edited prior: the stored CPTs are not the session's any more.
    let text = std::fs::read_to_string(&sp).unwrap();
    let i = text.find("prior: BDeu(").unwrap();
    let j = i + text[i..].find("ess: ").unwrap() + "ess: ".len();
    let k = j + text[j..]
        .find(|c: char| c != '.' && !c.is_ascii_digit())
        .unwrap();
    let edited = format!("{}7.5{}", &text[..j], &text[k..]);
    std::fs::write(&sp, edited).unwrap();
    let s = session::load(&sp).unwrap();
    let m = compute::session_model(&s, &base).unwrap();
    match &m.source {
        compute::ModelSource::Refitted(why) => assert!(why.contains("fingerprint"), "{why}"),
        x => panic!("{x:?}"),
    }
    assert!(m.warnings[0].contains("refitted"), "{:?}", m.warnings);
}

/// The columns of each evidence node of a computed session (from its stored preparation).
fn node_columns(sp: &Path) -> Vec<(String, Vec<String>)> {
    let s = session::load(sp).unwrap();
    let prep = s.results.unwrap().prep.unwrap();
    let v = serde_json::to_value(&prep.nodes).unwrap();
    v.as_array()
        .unwrap()
        .iter()
        .map(|n| {
            let (_, t) = n["transform"].as_object().unwrap().iter().next().unwrap();
            let cols: Vec<String> = match t.get("column") {
                Some(c) => vec![c.as_str().unwrap().to_string()],
                None => serde_json::from_value(t["columns"].clone()).unwrap(),
            };
            (n["name"].as_str().unwrap().to_string(), cols)
        })
        .collect()
}

/// `csv` with some columns removed, or emptied when `empty`.
fn edit_columns(csv: &Path, out: &Path, cols: &[String], empty: bool) {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let hit: Vec<bool> = header.iter().map(|h| cols.iter().any(|c| c == h)).collect();
    let keep = |cells: Vec<&str>, head: bool| -> String {
        cells
            .into_iter()
            .zip(&hit)
            .filter(|(_, &h)| empty || !h)
            .map(|(c, &h)| if h && empty && !head { "" } else { c })
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut s = keep(header.clone(), true) + "\n";
    for l in lines {
        s.push_str(&keep(l.split(',').collect(), false));
        s.push('\n');
    }
    std::fs::write(out, s).unwrap();
}

#[test]
fn evidence_lists_the_nodes_read_and_absent_irrelevant_columns_are_no_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sp = computed_session("grasp", "grasp", d, |t| t);
    let full = d.join("full.csv");
    rows_with_gaps(
        &root().join("data/grasp/grasp.csv"),
        &full,
        37,
        80,
        Some("task"),
    );
    let nodes = node_columns(&sp);

    // --evidence obcl,size on a file with only their columns and the target's = the full
    // file with every other evidence cell emptied (missing evidence is marginalised).
    let mut others: Vec<String> = Vec::new();
    for (n, cols) in &nodes {
        if !["obcl", "size", "task"].contains(&n.as_str()) {
            others.extend(cols.iter().cloned());
        }
    }
    let only = d.join("only.csv");
    edit_columns(&full, &only, &others, false);
    let emptied = d.join("emptied.csv");
    edit_columns(&full, &emptied, &others, true);
    let o = predict(
        "session",
        &sp,
        &only,
        &d.join("a.csv"),
        &["--evidence", "obcl,size"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = predict("session", &sp, &emptied, &d.join("b.csv"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_close(
        &posteriors(&d.join("a.csv")),
        &posteriors(&d.join("b.csv")),
        1e-12,
        "--evidence",
    );
    // The same nodes from the full file: the other columns are not read.
    let o = predict(
        "session",
        &sp,
        &full,
        &d.join("c.csv"),
        &["--evidence", "obcl,size"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_close(
        &posteriors(&d.join("a.csv")),
        &posteriors(&d.join("c.csv")),
        0.0,
        "full file",
    );
    // Without --evidence, the reduced file is an error naming a node that matters.
    let o = predict("session", &sp, &only, &d.join("x.csv"), &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--evidence"), "{}", stderr(&o));
    // An unknown name is an error naming it; so is the target.
    let o = predict(
        "session",
        &sp,
        &full,
        &d.join("x.csv"),
        &["--evidence", "obcl,nosuch"],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nosuch"), "{}", stderr(&o));
    let o = predict(
        "session",
        &sp,
        &full,
        &d.join("x.csv"),
        &["--evidence", "task"],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("target"), "{}", stderr(&o));

    // Each evidence node's columns removed from complete rows, without --evidence: either
    // it is left out with a warning, and then the posteriors equal the complete file's (it
    // could not affect the target), or it is an error naming it, and then emptying its
    // cells does change some posterior (it could).
    let full = d.join("complete.csv");
    let text = std::fs::read_to_string(root().join("data/grasp/grasp.csv")).unwrap();
    let mut lines = text.lines();
    let mut complete = format!("{}\n", lines.next().unwrap());
    for l in lines.step_by(37).take(80) {
        complete.push_str(l);
        complete.push('\n');
    }
    std::fs::write(&full, complete).unwrap();
    let o = predict("session", &sp, &full, &d.join("f.csv"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = posteriors(&d.join("f.csv"));
    let (mut left_out, mut refused) = (0, 0);
    for (n, cols) in &nodes {
        if n == "task" {
            continue;
        }
        let without = d.join("without.csv");
        edit_columns(&full, &without, cols, false);
        let o = predict("session", &sp, &without, &d.join("w.csv"), &[]);
        if o.status.success() {
            left_out += 1;
            assert!(
                stderr(&o).contains(&format!("no columns for node ({n})")),
                "{n}: {}",
                stderr(&o)
            );
            assert_close(&f, &posteriors(&d.join("w.csv")), 1e-12, n);
        } else {
            refused += 1;
            assert!(
                stderr(&o).contains(&format!("'{n}'")),
                "{n}: {}",
                stderr(&o)
            );
            let e = d.join("e.csv");
            edit_columns(&full, &e, cols, true);
            let o = predict("session", &sp, &e, &d.join("we.csv"), &[]);
            assert!(o.status.success(), "{}", stderr(&o));
            let we = posteriors(&d.join("we.csv"));
            let differs = f
                .iter()
                .zip(&we)
                .any(|((_, a), (_, b))| a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-12));
            assert!(differs, "{n} was refused but does not change any posterior");
        }
    }
    assert!(
        left_out > 0 && refused > 0,
        "{left_out} left out, {refused} refused"
    );
}

#[test]
fn predictions_are_the_same_bytes_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sp = computed_session("grasp", "grasp", d, |t| t);
    let rows = d.join("rows.csv");
    rows_with_gaps(&root().join("data/grasp/grasp.csv"), &rows, 3, 1000, None);
    let mut outs = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = d.join(format!("p{threads}.csv"));
        let o = bnlab()
            .env("RAYON_NUM_THREADS", threads)
            .arg("predict")
            .arg("--session")
            .arg(&sp)
            .arg("--data")
            .arg(&rows)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        outs.push(std::fs::read(&out).unwrap());
    }
    assert!(outs[0].len() > 1000);
    assert_eq!(outs[0], outs[1]);
    assert_eq!(outs[0], outs[2]);
}
