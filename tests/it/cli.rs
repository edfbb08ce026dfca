//! The CLI on bad input (exit 1, `file:line` on stderr, never a panic), usage errors (exit 2),
//! seeded sampling and `score --json`.

use std::path::PathBuf;
use std::process::Output;

use crate::common::{bnlab, network_path, root};

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures").join(name)
}

fn bad(name: &str) -> PathBuf {
    fixture("bad").join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `sample FILE` on a bad BIF and checks exit 1 and the `file:line...` prefix.
fn sample_fails(file: &str, location: &str, words: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out_csv = dir.path().join("out.csv");
    let path = bad(file);
    let o = bnlab()
        .arg("sample")
        .arg(&path)
        .args(["-n", "10", "--seed", "1", "-o"])
        .arg(&out_csv)
        .output()
        .unwrap();
    check_user_error(&o, &path, location, words);
    assert!(!out_csv.exists(), "{file}: an output file was written");
}

/// Runs `score --data FILE --network tiny.bif` and checks exit 1 and the prefix.
fn score_fails(file: &str, location: &str, words: &[&str]) {
    let path = bad(file);
    let o = bnlab()
        .arg("score")
        .arg("--data")
        .arg(&path)
        .arg("--network")
        .arg(fixture("tiny.bif"))
        .output()
        .unwrap();
    check_user_error(&o, &path, location, words);
}

fn check_user_error(o: &Output, path: &std::path::Path, location: &str, words: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{}: {err}", path.display());
    assert!(!err.contains("panicked"), "{err}");
    let prefix = format!("error: {}:{location}", path.display());
    assert!(
        err.starts_with(&prefix),
        "expected prefix {prefix:?}, got {err:?}"
    );
    for w in words {
        assert!(err.contains(w), "expected {w:?} in {err:?}");
    }
}

#[test]
fn truncated_bif() {
    sample_fails(
        "truncated.bif",
        "14:18: wet: unexpected end of file",
        &["line 13"],
    );
}

#[test]
fn unknown_variable_in_probability_block() {
    sample_fails(
        "unknown_variable.bif",
        "13:21: wet: unknown variable 'cloud'",
        &[],
    );
}

#[test]
fn wrong_table_length() {
    sample_fails(
        "table_length.bif",
        "11:3: rain: the table of 'rain' has 3 entries, expected 2",
        &[],
    );
}

#[test]
fn non_numeric_probability() {
    sample_fails(
        "non_numeric.bif",
        "15:13: wet: expected a probability, found 'high'",
        &[],
    );
}

#[test]
fn duplicate_state() {
    sample_fails(
        "duplicate_state.bif",
        "5:34: rain: variable 'rain' declares state 'yes' twice",
        &[],
    );
}

#[test]
fn cyclic_bif() {
    sample_fails(
        "cyclic.bif",
        "13:15: wet: arc rain -> wet would close the cycle rain -> wet -> rain",
        &[],
    );
}

#[test]
fn binary_garbage_bif() {
    sample_fails("garbage.bif", "3: not UTF-8", &[]);
}

#[test]
fn ragged_csv_row() {
    score_fails("ragged.csv", "3: row has 3 fields, the header has 2", &[]);
}

#[test]
fn empty_csv() {
    score_fails("empty.csv", "1: empty file", &[]);
}

#[test]
fn label_not_in_the_network() {
    score_fails(
        "unknown_label.csv",
        "3:2: wet: label 'maybe' is not a declared state",
        &["yes, no"],
    );
}

#[test]
fn header_naming_an_unknown_node() {
    score_fails(
        "unknown_header.csv",
        "1:2: snow: column 'snow' is not a variable of network 'tiny'",
        &[],
    );
}

#[test]
fn binary_garbage_csv() {
    score_fails("garbage.csv", "3: not UTF-8", &[]);
}

#[test]
fn utf8_bom_csv_is_accepted_and_scored() {
    let o = bnlab()
        .arg("score")
        .arg("--data")
        .arg(bad("bom.csv"))
        .arg("--network")
        .arg(fixture("tiny.bif"))
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Rows (rain, wet): (yes, yes), (no, no), (no, yes); BIC with ln N = ln 3.
    let ln3 = 3f64.ln();
    let rain = (1.0f64 / 3.0).ln() + 2.0 * (2.0f64 / 3.0).ln() - 0.5 * ln3;
    let wet = 2.0 * 0.5f64.ln() - 0.5 * ln3 * 2.0;
    let got_rain = v["nodes"]["rain"].as_f64().unwrap();
    let got_wet = v["nodes"]["wet"].as_f64().unwrap();
    assert!((got_rain - rain).abs() < 1e-9, "{got_rain} vs {rain}");
    assert!((got_wet - wet).abs() < 1e-9, "{got_wet} vs {wet}");
    assert_eq!(v["rows"], 3);
}

#[test]
fn unknown_flag_is_a_usage_error() {
    let o = bnlab()
        .args(["sample", "--bogus", "x.bif"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--bogus"));
    assert!(!stderr(&o).contains("panicked"));
}

fn sample_to(seed: u64, out: &std::path::Path) {
    let o = bnlab()
        .arg("sample")
        .arg(network_path("asia"))
        .args(["-n", "2000", "--seed", &seed.to_string(), "-o"])
        .arg(out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a.csv"),
        dir.path().join("b.csv"),
        dir.path().join("c.csv"),
    );
    sample_to(7, &a);
    sample_to(7, &b);
    sample_to(8, &c);
    let (a, b, c) = (
        std::fs::read(a).unwrap(),
        std::fs::read(b).unwrap(),
        std::fs::read(c).unwrap(),
    );
    assert_eq!(a, b);
    assert_ne!(a, c);
    let text = String::from_utf8(a).unwrap();
    assert!(text.starts_with("asia,tub,smoke,lung,bronc,either,xray,dysp\n"));
    assert_eq!(text.lines().count(), 2001);
}

#[test]
fn score_json_total_is_the_sum_of_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("asia.csv");
    sample_to(3, &data);
    for score in ["bic", "bdeu:10", "k2"] {
        let o = bnlab()
            .arg("score")
            .arg("--data")
            .arg(&data)
            .arg("--network")
            .arg(network_path("asia"))
            .args(["--score", score, "--json"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let nodes = v["nodes"].as_object().unwrap();
        let names: Vec<&str> = nodes.keys().map(String::as_str).collect();
        assert_eq!(
            names,
            ["asia", "tub", "smoke", "lung", "bronc", "either", "xray", "dysp"]
        );
        let sum: f64 = nodes.values().map(|x| x.as_f64().unwrap()).sum();
        let total = v["total"].as_f64().unwrap();
        assert!(total < 0.0);
        assert!(
            (total - sum).abs() <= 1e-9 * sum.abs(),
            "{score}: {total} vs {sum}"
        );
    }
}

/// `bnlab learn --json` on `data`, parsed.
fn learn_json(data: &std::path::Path, args: &[&str]) -> serde_json::Value {
    let o = bnlab()
        .arg("learn")
        .arg("--data")
        .arg(data)
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The per-learner options reach their learner, and are refused for the others.
#[test]
fn learner_options_reach_the_learner() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("child.csv");
    let o = bnlab()
        .arg("sample")
        .arg(network_path("child"))
        .args(["-n", "3000", "--seed", "4", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let arcs = |v: &serde_json::Value| v["edges"].as_array().unwrap().len();
    // hc: --max-iter bounds the moves (from the empty graph each is an addition).
    let v = learn_json(&csv, &["--algo", "hc", "--max-iter", "3"]);
    assert_eq!((arcs(&v), v["iterations"].as_u64()), (3, Some(3)));
    // hc --no-escape --start from a local optimum of single moves (GS+MWST's result) makes
    // no move and returns it; hc's escape may leave it, never to a lower score.
    let dot = dir.path().join("gs.dot");
    let gs = learn_json(&csv, &["--algo", "gs-mwst", "-o", dot.to_str().unwrap()]);
    let start = dot.to_str().unwrap();
    let v = learn_json(&csv, &["--algo", "hc", "--no-escape", "--start", start]);
    assert_eq!(v["edges"], gs["edges"]);
    assert_eq!(v["iterations"].as_u64(), Some(0));
    let e = learn_json(&csv, &["--algo", "hc", "--start", start]);
    assert!(e["score"].as_f64().unwrap() >= v["score"].as_f64().unwrap());
    assert_eq!(
        e["iterations"].as_u64().unwrap() == 0,
        e["edges"] == gs["edges"]
    );
    // pc: a stricter alpha and a bound on the conditioning sets change the tests made.
    let loose = learn_json(&csv, &["--algo", "pc", "--alpha", "0.2"]);
    let strict = learn_json(&csv, &["--algo", "pc", "--alpha", "0.001"]);
    assert!(
        arcs(&strict) <= arcs(&loose),
        "fewer dependencies at a lower alpha"
    );
    let cond0 = learn_json(&csv, &["--algo", "pc", "--max-cond", "0"]);
    let full = learn_json(&csv, &["--algo", "pc"]);
    assert!(cond0["iterations"].as_u64() < full["iterations"].as_u64());
    assert!(
        arcs(&cond0) >= arcs(&full),
        "marginal tests only remove less"
    );
    // order-search: a beam of 1 is greedy; a wider beam and a look-ahead never score worse.
    let narrow = learn_json(&csv, &["--algo", "order-search", "--beam", "1"]);
    let wide = learn_json(
        &csv,
        &["--algo", "order-search", "--beam", "4", "--depth", "1"],
    );
    assert!(wide["score"].as_f64() >= narrow["score"].as_f64());
    // mwst: both weightings give a spanning tree.
    let mi = learn_json(&csv, &["--algo", "mwst", "--weights", "mi"]);
    let sg = learn_json(&csv, &["--algo", "mwst", "--weights", "score"]);
    assert_eq!((arcs(&mi), arcs(&sg)), (19, 19));
    // tabu: the options parse and the result is never worse than hc's.
    let tabu = learn_json(
        &csv,
        &[
            "--algo",
            "tabu",
            "--tenure",
            "20",
            "--max-no-improve",
            "20",
            "--restarts",
            "2",
            "--perturb",
            "4",
            "--seed",
            "3",
        ],
    );
    let hc = learn_json(&csv, &["--algo", "hc"]);
    assert!(tabu["score"].as_f64() >= hc["score"].as_f64());
    // Refused where they do not apply, and bad values.
    for (args, words) in [
        (
            vec!["--algo", "hc", "--alpha", "0.1"],
            "--alpha applies to pc",
        ),
        (
            vec!["--algo", "pc", "--alpha", "1.5"],
            "pc: alpha 1.5: expected a value in (0, 1)",
        ),
        (
            vec!["--algo", "k2", "--beam", "2"],
            "--beam applies to order-search",
        ),
        (vec!["--algo", "order-search", "--beam", "0"], "at least 1"),
        (
            vec!["--algo", "mwst", "--weights", "gain"],
            "--weights 'gain': expected 'mi' or 'score'",
        ),
        (
            vec!["--algo", "tabu", "--start", "x.dot"],
            "--start applies to hc",
        ),
        (vec!["--algo", "pc", "--root", "Age"], "--root applies to"),
    ] {
        let o = bnlab()
            .arg("learn")
            .arg("--data")
            .arg(&csv)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(words), "{args:?}: {}", stderr(&o));
    }
    // `ensemble` shares the parser: the options reach its learner and are refused alike.
    let ens = |args: &[&str]| {
        bnlab()
            .arg("ensemble")
            .arg("--data")
            .arg(&csv)
            .args(args)
            .arg("--json")
            .output()
            .unwrap()
    };
    let o = ens(&["--algo", "pc", "--alpha", "0.001", "--bootstrap", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ens(&["--algo", "hc", "--alpha", "0.1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--alpha applies to pc"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn show_draws_every_node_and_arc_of_a_bif_or_dot_network() {
    let asia = network_path("asia");
    let o = bnlab()
        .arg("show")
        .arg(&asia)
        .args(["--target", "either"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let net = bnlab::network::bif::read_bif(&asia).unwrap();
    for v in &net.variables {
        assert!(text.contains(&format!("[{}]", v.name)), "{text}");
    }
    // ASIA has 8 arcs: 8 arrowheads.
    assert_eq!(
        text.matches(bnlab::network::draw::ARROW).count(),
        8,
        "{text}"
    );
    assert!(
        text.contains("Markov blanket of either: tub, lung, bronc, xray, dysp\n"),
        "{text}"
    );
    // The same network as DOT, with one arc reversed against the BIF as truth.
    let dir = tempfile::tempdir().unwrap();
    let dot = dir.path().join("a.dot");
    std::fs::write(
        &dot,
        "digraph a { asia -> tub; smoke -> lung; smoke -> bronc; tub -> either; \
         either -> lung; either -> xray; either -> dysp; bronc -> dysp; }",
    )
    .unwrap();
    let o = bnlab()
        .arg("show")
        .arg(&dot)
        .arg("--truth")
        .arg(&asia)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("reversed vs the truth (◆): either -> lung\n"),
        "{text}"
    );
    // An unknown target is a user error naming the node.
    let o = bnlab()
        .arg("show")
        .arg(&asia)
        .args(["--target", "nope"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nope"), "{}", stderr(&o));
}

#[test]
fn learn_with_truth_lists_missing_extra_and_reversed_arcs() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("asia.csv");
    let asia = network_path("asia");
    let o = bnlab()
        .arg("sample")
        .arg(&asia)
        .args(["-n", "3000", "--seed", "3", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let run = |json: bool| {
        let mut c = bnlab();
        c.args(["learn", "--algo", "hc", "--data"])
            .arg(&csv)
            .arg("--truth")
            .arg(&asia);
        if json {
            c.arg("--json");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run(false);
    let v: serde_json::Value = serde_json::from_str(run(true).trim()).unwrap();
    let t = &v["truth"];
    let arcs = |k: &str| -> String {
        let list: Vec<String> = t[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| format!("{} -> {}", a[0].as_str().unwrap(), a[1].as_str().unwrap()))
            .collect();
        if list.is_empty() {
            "-".into()
        } else {
            list.join(", ")
        }
    };
    // The text says what the JSON says, arc for arc.
    assert!(
        text.contains(&format!(
            "vs truth: SHD {} (missing {}, extra {}, reversed {}), CPDAG SHD {}",
            t["shd"], t["missing"], t["extra"], t["reversed"], t["cpdag_shd"]
        )),
        "{text}\n{t}"
    );
    assert!(
        text.contains(&format!("  missing:  {}\n", arcs("missing_arcs"))),
        "{text}\n{t}"
    );
    assert!(
        text.contains(&format!("  extra:    {}\n", arcs("extra_arcs"))),
        "{text}\n{t}"
    );
    assert!(
        text.contains(&format!(
            "  reversed: {} (as in the truth)\n",
            arcs("reversed_arcs")
        )),
        "{text}\n{t}"
    );
}

#[test]
fn ensemble_progress_is_silent_with_json_and_plain_lines_in_a_log() {
    let csv = root().join("data/car/car6000.csv");
    let run = |json: bool| {
        let mut c = bnlab();
        c.args(["ensemble", "--algo", "hc", "--bootstrap", "40", "--data"])
            .arg(&csv);
        if json {
            c.arg("--json");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    assert_eq!(run(true), "", "--json: no progress on stderr");
    // stderr is a pipe here, not a terminal: no `\r`, and the final count on its own line.
    let err = run(false);
    assert!(!err.contains('\r'), "{err:?}");
    assert!(err.ends_with("ensemble: 40/40 runs\n"), "{err:?}");
}

/// The settings flags `--roots`, `--score`, `--threshold`, `--cache` and `--missing` are
/// parsed by clap into their types before any file is read (issue 31 §3): a bad value is a
/// usage error (exit 2) naming the flag, although the data file does not exist (a read would
/// have named it); the same command with a good value does reach the file and names it.
#[test]
fn bad_settings_values_are_usage_errors_before_any_file_is_read() {
    const D: &str = "/nonexistent-bnlab-dir/data.csv";
    const N: &str = "/nonexistent-bnlab-dir/net.bif";
    const O: &str = "/nonexistent-bnlab-dir/out.csv";
    let cases: &[(&[&str], &str, &str)] = &[
        (&["ensemble", "--data", D, "--roots"], "--roots", "a,,b"),
        (&["ensemble", "--data", D, "--score"], "--score", "bogus"),
        (&["ensemble", "--data", D, "--score"], "--score", "bdeu:-1"),
        (
            &["ensemble", "--data", D, "--threshold"],
            "--threshold",
            "high",
        ),
        (
            &["ensemble", "--data", D, "--cache"],
            "--cache",
            "sometimes",
        ),
        (
            &["ensemble", "--data", D, "--missing"],
            "--missing",
            "ignore",
        ),
        (&["learn", "--data", D, "--score"], "--score", "bogus"),
        (&["learn", "--data", D, "--missing"], "--missing", "ignore"),
        (
            &["merge", "/nonexistent-bnlab-dir/a.part", "--threshold"],
            "--threshold",
            "high",
        ),
        (
            &["score", "--data", D, "--network", N, "--score"],
            "--score",
            "bogus",
        ),
        (
            &["fit", "--data", D, "--network", N, "--missing"],
            "--missing",
            "ignore",
        ),
        (
            &["discretize", "--data", D, "-o", O, "--missing"],
            "--missing",
            "ignore",
        ),
        (
            &[
                "evaluate",
                "--data",
                D,
                "--network",
                N,
                "--target",
                "x",
                "--missing",
            ],
            "--missing",
            "ignore",
        ),
        (
            &["slurm", "--data", D, "--shards", "2", "--dir", O, "--cache"],
            "--cache",
            "sometimes",
        ),
    ];
    for &(args, flag, bad) in cases {
        let o = bnlab().args(args).arg(bad).output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?} {bad}: {e}");
        assert!(
            e.contains(&format!("invalid value '{bad}' for '{flag} ")),
            "{args:?} {bad}: {e}"
        );
        assert!(!e.contains("nonexistent-bnlab-dir"), "{args:?} {bad}: {e}");
    }
    // The control: a good value reads the data and fails there (exit 1, the path named).
    let o = bnlab()
        .args([
            "ensemble", "--data", D, "--score", "bdeu:2", "--cache", "off",
        ])
        .args(["--roots", "all", "--algo", "k2", "--threshold", "auto"])
        .args(["--missing", "drop"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("nonexistent-bnlab-dir"),
        "{}",
        stderr(&o)
    );
}
