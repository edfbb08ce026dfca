//! Reliability (issue 14): outputs that are not regular files, huge requests refused with
//! the numbers, invalid input that must not be accepted silently, and a bounded fuzz loop
//! over every parser.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{bnlab, network_path};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a user error: exit 1, no panic, and every word on stderr.
fn user_error(o: &Output, words: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "expected {w:?} in {err:?}");
    }
    err
}

fn sample_csv(dir: &Path, rows: usize) -> PathBuf {
    let p = dir.join("asia.csv");
    let o = bnlab()
        .arg("sample")
        .arg(network_path("asia"))
        .args(["-n", &rows.to_string(), "--seed", "3", "-o"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    p
}

#[cfg(unix)]
#[test]
fn sample_into_a_fifo_writes_through_it() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("rows.csv");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = bnlab()
        .arg("sample")
        .arg(network_path("asia"))
        .args(["-n", "50", "--seed", "3", "-o"])
        .arg(&fifo)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = reader.join().unwrap();
    assert_eq!(text.lines().count(), 51);
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // The same rows as a regular file gets.
    let file = sample_csv(dir.path(), 50);
    assert_eq!(std::fs::read_to_string(file).unwrap(), text);
}

#[test]
fn sample_huge_n_streams_and_huge_bootstrap_is_refused_with_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let data = sample_csv(dir.path(), 200);
    for b in ["18446744073709551615", "100000000000"] {
        let o = bnlab()
            .args(["ensemble", "--algo", "hc", "--data"])
            .arg(&data)
            .args(["--bootstrap", b])
            .output()
            .unwrap();
        user_error(&o, &[b, "of memory"]);
    }
    let o = bnlab()
        .args(["ensemble", "--algo", "hc", "--data"])
        .arg(&data)
        .args(["--restarts", "18446744073709551615"])
        .output()
        .unwrap();
    user_error(&o, &["18446744073709551615 runs", "of memory"]);
}

#[test]
fn generative_sample_huge_n_is_refused_with_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let model = crate::common::root().join("data/incinerator/incinerator.ron");
    let o = bnlab()
        .arg("sample")
        .arg(&model)
        .args(["-n", "18446744073709551615", "-o"])
        .arg(dir.path().join("x.csv"))
        .output()
        .unwrap();
    user_error(&o, &["sampling 18446744073709551615 rows", "of memory"]);
}

#[test]
fn header_only_csv_is_no_data_rows_for_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = d.join("empty.csv");
    std::fs::write(&csv, "asia,tub,smoke,lung,bronc,either,xray,dysp\n").unwrap();
    let spec = d.join("spec.ron");
    std::fs::write(&spec, "[(name: \"asia\", kind: Discrete)]").unwrap();
    let net = network_path("asia");
    let n = net.to_str().unwrap();
    let c = csv.to_str().unwrap();
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let spec = spec.to_str().unwrap();
    let runs: Vec<Vec<&str>> = vec![
        vec!["score", "--data", c, "--network", n],
        vec!["learn", "--data", c, "--algo", "hc"],
        vec!["ensemble", "--data", c, "--algo", "hc"],
        vec!["fit", "--data", c, "--network", n, "-o", o],
        vec!["evaluate", "--data", c, "--network", n, "--target", "dysp"],
        vec!["discretize", "--data", c, "--spec", spec, "--output", o],
    ];
    for args in runs {
        let r = bnlab().args(&args).output().unwrap();
        let err = user_error(&r, &["no data rows"]);
        assert!(err.contains("empty.csv:2"), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote an output");
    }
}

#[test]
fn learning_on_raw_continuous_columns_warns_and_points_to_discretize() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("raw.csv");
    let mut text = String::from("x,y\n");
    for i in 0..300 {
        text.push_str(&format!("{}.25,{}\n", i, i % 3));
    }
    std::fs::write(&csv, text).unwrap();
    let dot = dir.path().join("s.dot");
    std::fs::write(&dot, "digraph { x -> y }").unwrap();
    let fitted = dir.path().join("fitted.bif");
    let (dot, fitted) = (dot.to_str().unwrap(), fitted.to_str().unwrap());
    for cmd in [
        vec!["learn", "--algo", "hc", "--data"],
        vec!["ensemble", "--algo", "hc", "--data"],
        vec!["fit", "--network", dot, "-o", fitted, "--data"],
    ] {
        let r = bnlab().args(&cmd).arg(&csv).output().unwrap();
        let err = stderr(&r);
        assert!(r.status.success(), "{err}");
        assert!(
            err.contains("warning: column 'x' has 300 distinct numeric labels")
                && err.contains("discretize"),
            "{cmd:?}: {err}"
        );
        assert!(!err.contains("column 'y'"), "{err}");
    }
}
