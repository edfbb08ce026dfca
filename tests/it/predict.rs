//! Using a learned model on new data: `predict`, fitted preparations as files
//! (`discretize --fit-out/--apply`), `--missing drop`, the nb/tan learners on the CLI.

use std::path::{Path, PathBuf};

use bnlab::infer::predict::{posteriors, EvidenceColumn};
use bnlab::network::bif::parse_bif;
use bnlab::session::{self, compute};

use crate::common::{bnlab, root};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// T -> X, T -> Y with known tables.
const NET: &str = r#"network t { }
variable T { type discrete [ 2 ] { t0, t1 }; }
variable X { type discrete [ 2 ] { x0, x1 }; }
variable Y { type discrete [ 3 ] { y0, y1, y2 }; }
probability ( T ) { table 0.3, 0.7; }
probability ( X | T ) { (t0) 0.9, 0.1; (t1) 0.2, 0.8; }
probability ( Y | T ) { (t0) 0.5, 0.3, 0.2; (t1) 0.1, 0.1, 0.8; }
"#;

#[test]
fn posteriors_with_gaps_and_soft_evidence_match_hand_computation() {
    let net = parse_bif("t.bif", NET).unwrap();
    // Rows: (X=x1, Y=y2), (X missing, Y=y0), (both missing), (X soft [.25,.75], Y missing).
    let x_codes = vec![1, 0, 0, 0];
    let x_missing = vec![false, true, true, false];
    let y_codes = vec![2, 0, 0, 0];
    let y_missing = vec![false, false, true, true];
    // X as soft evidence in every row (hard rows one-hot), to exercise the soft path.
    let x_soft = ndarray::array![[0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.25, 0.75]];
    let cols = [
        EvidenceColumn {
            var: 1,
            codes: &x_codes,
            soft: Some(&x_soft),
            missing: Some(&x_missing),
        },
        EvidenceColumn {
            var: 2,
            codes: &y_codes,
            soft: None,
            missing: Some(&y_missing),
        },
    ];
    let p = posteriors(&net, 0, &cols, 4, &|r| format!("row {r}")).unwrap();
    // By hand: P(T | x1, y2) ∝ (0.3·0.1·0.2, 0.7·0.8·0.8) = (0.006, 0.448);
    // P(T | y0) ∝ (0.3·0.5, 0.7·0.1) = (0.15, 0.07); no evidence: the prior (0.3, 0.7);
    // soft X: (0.3·(0.9·0.25 + 0.1·0.75), 0.7·(0.2·0.25 + 0.8·0.75)) = (0.09, 0.455).
    let expect = [
        [0.006 / 0.454, 0.448 / 0.454],
        [0.15 / 0.22, 0.07 / 0.22],
        [0.3, 0.7],
        [0.09 / 0.545, 0.455 / 0.545],
    ];
    for (r, e) in expect.iter().enumerate() {
        for s in 0..2 {
            assert!(
                (p.posteriors[r][s] - e[s]).abs() < 1e-12,
                "row {r}: {:?} vs {e:?}",
                p.posteriors[r]
            );
        }
    }
    assert_eq!(p.patterns, 4);
}

/// Copies a session into `dir` with absolute data paths.
fn copy_session(name: &str, dir: &Path) -> PathBuf {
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

/// The lines of the session's data file that are its test rows, as a CSV with the header;
/// `edit(row, cells)` may change cells (header in `cells` order).
fn test_rows_csv(
    session_path: &Path,
    out: &Path,
    edit: impl Fn(usize, &[String], &mut Vec<String>),
) -> usize {
    let s = session::load(session_path).unwrap();
    let base = session_path.parent().unwrap();
    let loaded = compute::load_data(&s, base).unwrap();
    let (_, test) = compute::split_tables(&s, base, &loaded.table).unwrap();
    let test = test.unwrap();
    let data = compute::resolve(base, &s.data.path);
    let text = std::fs::read_to_string(data).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<String> = lines[0].split(',').map(String::from).collect();
    let mut csv = String::from(lines[0]);
    csv.push('\n');
    for (r, &l) in test.lines().iter().enumerate() {
        let mut cells: Vec<String> = lines[l - 1].split(',').map(String::from).collect();
        edit(r, &header, &mut cells);
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    std::fs::write(out, csv).unwrap();
    test.rows()
}

#[test]
fn predict_on_the_sessions_test_rows_reproduces_its_confusion_matrix() {
    // grasp has PCA, mixtures and soft nodes (the only example session with a split).
    let name = "grasp";
    {
        let dir = tempfile::tempdir().unwrap();
        let sp = copy_session(name, dir.path());
        let csv = dir.path().join("new.csv");
        let n = test_rows_csv(&sp, &csv, |_, _, _| {});
        let o = bnlab()
            .args(["predict", "--json", "--session"])
            .arg(&sp)
            .arg("--data")
            .arg(&csv)
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["rows"], n as u64);
        let s = session::load(&sp).unwrap();
        let stored = s.results.unwrap().confusion.unwrap();
        let counts: Vec<Vec<u64>> =
            serde_json::from_value(v["confusion"]["counts"].clone()).unwrap();
        assert_eq!(counts, stored.counts, "{name}");
        let preds = v["predictions"].as_array().unwrap();
        assert_eq!(preds.len(), n);
    }
}

#[test]
fn missing_cells_marginalise_and_all_missing_gives_the_prior() {
    let dir = tempfile::tempdir().unwrap();
    let sp = copy_session("grasp", dir.path());
    let csv = dir.path().join("gaps.csv");
    // Row 0: every cell empty; row 1: only the target's cell kept; others unchanged.
    test_rows_csv(&sp, &csv, |r, header, cells| {
        for (c, h) in header.iter().enumerate() {
            if r == 0 || (r == 1 && h != "task") {
                cells[c].clear();
            }
        }
    });
    let s = session::load(&sp).unwrap();
    let model = compute::session_model(&s, dir.path()).unwrap();
    let p = model
        .predict(&csv, None, None, bnlab::prep::observe::UnknownLabel::Error)
        .unwrap();
    // The prior of the target, by exact inference without evidence.
    let compute::FittedNet::Discrete(fitted) = &model.net else {
        panic!("a discretized session fits a discrete network")
    };
    let jt = bnlab::infer::JunctionTree::compile(&fitted.net).unwrap();
    let t = fitted.net.require("task").unwrap();
    let prior = jt.posterior(t, &bnlab::infer::Evidence::new()).unwrap();
    for r in 0..2 {
        for (a, b) in p.posteriors[r].iter().zip(&prior) {
            assert!(
                (a - b).abs() < 1e-12,
                "row {r}: {:?} vs {prior:?}",
                p.posteriors[r]
            );
        }
    }
    assert_eq!(p.truth.as_ref().unwrap()[0], None);
    assert!(p.truth.as_ref().unwrap()[1].is_some());
    assert!(p.rows_with_gaps >= 2);
    // The confusion matrix counts only rows with a true state.
    let c = p.confusion.unwrap();
    assert_eq!(c.rows() as usize, p.posteriors.len() - 1);
}

/// Runs `predict` of session `sp` on `csv`, writing the predictions to `out`.
fn predict(sp: &Path, csv: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    bnlab()
        .arg("predict")
        .arg("--session")
        .arg(sp)
        .arg("--data")
        .arg(csv)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn bad_new_rows_get_the_documented_rules() {
    let dir = tempfile::tempdir().unwrap();
    let sp = copy_session("grasp", dir.path());
    let run = |csv: &Path, extra: &[&str]| predict(&sp, csv, &dir.path().join("out.csv"), extra);
    // An unknown label: an error naming file, line, column and field ...
    let csv = dir.path().join("label.csv");
    test_rows_csv(&sp, &csv, |r, header, cells| {
        if r == 2 {
            let c = header.iter().position(|h| h == "obcl").unwrap();
            cells[c] = "teapot".into();
        }
    });
    let o = run(&csv, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    // obcl is the first column of grasp.csv; the third test row is on line 4.
    assert!(
        e.contains("label.csv:4:1: obcl:") && e.contains("teapot"),
        "{e}"
    );
    // ... or missing evidence with a warning.
    let o = run(&csv, &["--unknown-labels", "missing"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 cells hold labels"), "{}", stderr(&o));
    // A non-number in a continuous node's column.
    let csv = dir.path().join("num.csv");
    test_rows_csv(&sp, &csv, |r, header, cells| {
        if r == 0 {
            let c = header.iter().position(|h| h == "size.1").unwrap();
            cells[c] = "big".into();
        }
    });
    let o = run(&csv, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains(":2:") && e.contains("size.1") && e.contains("'big'"),
        "{e}"
    );
    // A column missing from a multi-column node.
    let csv = dir.path().join("cols.csv");
    let text = std::fs::read_to_string(dir.path().join("num.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let drop = header.iter().position(|h| *h == "size.1").unwrap();
    let cut: String = text
        .lines()
        .map(|l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.remove(drop);
            c.join(",") + "\n"
        })
        .collect();
    std::fs::write(&csv, cut).unwrap();
    let o = run(&csv, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("needs column 'size.1'"), "{e}");
    // Values far outside the training range: nearest state, with a warning.
    let csv = dir.path().join("far.csv");
    test_rows_csv(&sp, &csv, |r, header, cells| {
        if r < 3 {
            let c = header.iter().position(|h| h == "size.0").unwrap();
            cells[c] = "1e6".into();
        }
    });
    let o = run(&csv, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("node 'size': 3 rows lie outside the range"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn discretize_fit_out_then_apply_reproduces_and_auto_is_the_default() {
    let dir = tempfile::tempdir().unwrap();
    let data = root().join("data/grasp/grasp.csv");
    let d = |name: &str| dir.path().join(name);
    let ok = |args: &[&std::ffi::OsStr]| {
        let o = bnlab().arg("discretize").args(args).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    };
    ok(&[
        "--data".as_ref(),
        data.as_os_str(),
        "-o".as_ref(),
        d("a.csv").as_os_str(),
        "--fit-out".as_ref(),
        d("prep.ron").as_os_str(),
    ]);
    ok(&[
        "--data".as_ref(),
        data.as_os_str(),
        "--spec".as_ref(),
        "auto".as_ref(),
        "-o".as_ref(),
        d("b.csv").as_os_str(),
    ]);
    ok(&[
        "--data".as_ref(),
        data.as_os_str(),
        "--apply".as_ref(),
        d("prep.ron").as_os_str(),
        "-o".as_ref(),
        d("c.csv").as_os_str(),
    ]);
    let a = std::fs::read(d("a.csv")).unwrap();
    assert_eq!(a, std::fs::read(d("b.csv")).unwrap());
    assert_eq!(a, std::fs::read(d("c.csv")).unwrap());
    // The file is what the library fits with the default specs: read back equal.
    let table = bnlab::data::mixed::MixedTable::read(&data).unwrap();
    let fitted = bnlab::prep::prepare(&table, &bnlab::prep::spec::default_specs(&table), 1)
        .unwrap()
        .prepared;
    let read = bnlab::prep::Prepared::read(d("prep.ron")).unwrap();
    assert_eq!(read, fitted);
    // A damaged file names the line.
    let text = std::fs::read_to_string(d("prep.ron")).unwrap();
    std::fs::write(d("bad.ron"), text.replacen("columns", "colums", 1)).unwrap();
    let o = bnlab()
        .args(["discretize", "--data"])
        .arg(&data)
        .arg("--apply")
        .arg(d("bad.ron"))
        .arg("-o")
        .arg(d("x.csv"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bad.ron:"), "{}", stderr(&o));
}

#[test]
fn missing_drop_reports_the_dropped_rows() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("gaps.csv");
    std::fs::write(&csv, "a,b,c\nx,1,p\ny,,q\nx,0,p\n,1,q\ny,0,q\nx,1,p\n").unwrap();
    // Without --missing drop: an error naming the cell.
    let o = bnlab()
        .args(["learn", "--algo", "hc", "--data"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("gaps.csv:5:1: a:"), "{}", stderr(&o));
    for cmd in [
        vec!["learn", "--algo", "nb", "--target", "a"],
        vec!["ensemble", "--algo", "hc"],
        vec!["discretize", "-o"],
    ] {
        let mut c = bnlab();
        c.args(&cmd);
        if cmd[0] == "discretize" {
            c.arg(dir.path().join("d.csv"));
        }
        let o = c
            .arg("--data")
            .arg(&csv)
            .args(["--missing", "drop", "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{cmd:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("dropped 2 rows with missing cells"),
            "{cmd:?}: {}",
            stderr(&o)
        );
    }
    let o = bnlab()
        .args(["discretize", "--missing", "drop", "--json", "-o"])
        .arg(dir.path().join("d.csv"))
        .arg("--data")
        .arg(&csv)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rows"], 4);
    assert_eq!(v["dropped_rows"], 2);
}

#[test]
fn nb_and_tan_on_the_cli_need_a_target() {
    let data = root().join("data/car/car6000.csv");
    let o = bnlab()
        .args(["learn", "--algo", "nb", "--data"])
        .arg(&data)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--target"), "{}", stderr(&o));
    for algo in ["nb", "tan"] {
        let o = bnlab()
            .args([
                "learn", "--json", "--algo", algo, "--target", "Starts", "--data",
            ])
            .arg(&data)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let edges = v["edges"].as_array().unwrap();
        let n = v["nodes"].as_array().unwrap().len();
        let from_target = edges.iter().filter(|a| a[0] == "Starts").count();
        // The class is a parent of every feature; TAN adds a tree of n - 2 feature arcs.
        assert_eq!(from_target, n - 1, "{v}");
        let expect = if algo == "nb" { n - 1 } else { 2 * n - 3 };
        assert_eq!(edges.len(), expect, "{v}");
    }
}

/// A CRLF file's rows keep their file lines: in the output's `line` column and in errors,
/// as in the same file with LF line ends (issue 32 §3: they were one too low).
#[test]
fn crlf_rows_keep_their_file_lines() {
    let dir = tempfile::tempdir().unwrap();
    let sp = copy_session("grasp", dir.path());
    let run = |csv: &Path, out: &str| predict(&sp, csv, &dir.path().join(out), &[]);
    let lf = dir.path().join("rows.csv");
    test_rows_csv(&sp, &lf, |_, _, _| {});
    let crlf = dir.path().join("rows_crlf.csv");
    let text = std::fs::read_to_string(&lf).unwrap();
    std::fs::write(&crlf, text.replace('\n', "\r\n")).unwrap();
    assert!(run(&lf, "lf.csv").status.success());
    let o = run(&crlf, "crlf.csv");
    assert!(o.status.success(), "{}", stderr(&o));
    let lines = |f: &str| -> Vec<String> {
        std::fs::read_to_string(dir.path().join(f))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_string())
            .collect()
    };
    let (a, b) = (lines("lf.csv"), lines("crlf.csv"));
    assert_eq!(
        a.first().map(String::as_str),
        Some("2"),
        "the first row is on line 2"
    );
    assert_eq!(a, b);
    // An error in the third row names line 4 in both.
    let bad = dir.path().join("bad_crlf.csv");
    let mut rows: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = rows[0].split(',').collect();
    let c = header.iter().position(|h| *h == "obcl").unwrap();
    let mut cells: Vec<String> = rows[3].split(',').map(str::to_string).collect();
    cells[c] = "teapot".into();
    rows[3] = cells.join(",");
    std::fs::write(&bad, rows.join("\r\n") + "\r\n").unwrap();
    let e = stderr(&run(&bad, "bad.csv"));
    assert!(e.contains("bad_crlf.csv:4:1: obcl:"), "{e}");
}

/// `score --missing drop` (its error suggests the option): the score of the rows left,
/// equal to the score of a file holding only those rows; without it, the error names the
/// cell (issue 32 §3).
#[test]
fn score_takes_missing_drop() {
    let dir = tempfile::tempdir().unwrap();
    let bif = dir.path().join("ab.bif");
    std::fs::write(
        &bif,
        "network n { }\nvariable a { type discrete [ 2 ] { x, y }; }\n\
         variable b { type discrete [ 2 ] { 0, 1 }; }\nprobability ( a ) { table 0.5, 0.5; }\n\
         probability ( b | a ) { (x) 0.5, 0.5; (y) 0.5, 0.5; }\n",
    )
    .unwrap();
    let gaps = dir.path().join("gaps.csv");
    std::fs::write(&gaps, "a,b\nx,1\ny,\nx,0\n,1\ny,0\nx,1\n").unwrap();
    let kept = dir.path().join("kept.csv");
    std::fs::write(&kept, "a,b\nx,1\nx,0\ny,0\nx,1\n").unwrap();
    let score = |csv: &Path, extra: &[&str]| {
        bnlab()
            .args(["score", "--json", "--network"])
            .arg(&bif)
            .arg("--data")
            .arg(csv)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = score(&gaps, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("gaps.csv:5:1: a: empty cell") && stderr(&o).contains("--missing drop"),
        "{}",
        stderr(&o)
    );
    let o = score(&gaps, &["--missing", "drop"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("dropped 2 rows with missing cells"),
        "{}",
        stderr(&o)
    );
    let dropped: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = score(&kept, &[]);
    let full: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(dropped["rows"], 4);
    assert_eq!(dropped["total"], full["total"]);
    // BIC by hand on the 4 rows: a = (x, x, y, x): 3 ln(3/4) + ln(1/4) - ln(4)/2; b | a=x is
    // (1, 0, 1): 2 ln(2/3) + ln(1/3), b | a=y is (0): 0, minus 2 ln(4)/2.
    let ln = f64::ln;
    let hand =
        3.0 * ln(0.75) + ln(0.25) - ln(4.0) / 2.0 + 2.0 * ln(2.0 / 3.0) + ln(1.0 / 3.0) - ln(4.0);
    let got = dropped["total"].as_f64().unwrap();
    assert!((got - hand).abs() < 1e-9, "{got} vs {hand}");
}

/// A cell of only spaces or tabs is an empty (missing) cell: in training data (an error
/// naming it, or dropped with `--missing drop`) and in `predict` (the same posteriors as an
/// empty cell) (issue 32 §3).
#[test]
fn whitespace_only_cells_are_missing() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ws.csv");
    std::fs::write(&csv, "a,b\nx,1\ny,  \nx,0\ny,\t\nx,1\ny,0\n").unwrap();
    let o = bnlab()
        .args(["learn", "--algo", "hc", "--data"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("ws.csv:3:2: b: empty cell"),
        "{}",
        stderr(&o)
    );
    let o = bnlab()
        .args(["learn", "--algo", "hc", "--missing", "drop", "--data"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("dropped 2 rows with missing cells"),
        "{}",
        stderr(&o)
    );
    // predict: spaces, a tab and an empty cell in the same column give the same posteriors.
    let sp = copy_session("grasp", dir.path());
    let rows = dir.path().join("rows.csv");
    test_rows_csv(&sp, &rows, |r, header, cells| {
        let c = header.iter().position(|h| h == "obcl").unwrap();
        match r {
            0 => cells[c] = String::new(),
            1 => cells[c] = "   ".into(),
            2 => cells[c] = "\t".into(),
            _ => {}
        }
    });
    let text = std::fs::read_to_string(&rows).unwrap();
    let mut lines: Vec<String> = text.lines().take(4).map(str::to_string).collect();
    // Rows 2 and 3 become copies of row 1 apart from their obcl cell.
    let header: Vec<&str> = lines[0].split(',').collect();
    let c = header.iter().position(|h| *h == "obcl").unwrap();
    let first: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    for k in [2, 3] {
        let mut cells = first.clone();
        cells[c] = lines[k].split(',').nth(c).unwrap().to_string();
        lines[k] = cells.join(",");
    }
    std::fs::write(&rows, lines.join("\n") + "\n").unwrap();
    let out = dir.path().join("out.csv");
    let o = predict(&sp, &rows, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = std::fs::read_to_string(&out).unwrap();
    let posts: Vec<Vec<String>> = got
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(str::to_string).collect())
        .collect();
    assert_eq!(posts.len(), 3);
    assert_eq!(posts[0], posts[1]);
    assert_eq!(posts[0], posts[2]);
}
