//! `bnlab ensemble` against the library: the thresholded DAG, the automatic threshold, the
//! skipped arcs, the truth comparison and the DOT with shares that the command prints and
//! writes are the values the library computes for the same data and settings.

use std::path::Path;

use bnlab::data::csv::{read_discrete, write_discrete};
use bnlab::ensemble::threshold::pair_strengths_with;
use bnlab::ensemble::{
    auto_threshold, run_ensemble, threshold_dag_with, CacheMode, Counting, EdgeMatrix,
    EnsembleSpec, Presence, Roots, RunOptions, RunSettings, Subsets, Thresholded, Weighting,
};
use bnlab::learn::{Algo, Constraints};
use bnlab::network::compare::{compare, Comparison};
use bnlab::network::{bif::read_bif, dot::write_dot, sample::sample};
use bnlab::score::ScoreKind;

use crate::common::{bnlab, network_path};

/// What the library gives for the settings the command is run with.
struct Expected {
    names: Vec<String>,
    matrix: EdgeMatrix,
    runs: usize,
    threshold: f64,
    th: Thresholded,
    truth: Option<Comparison>,
    presence: Presence,
}

const BOOTSTRAP: usize = 6;
const SEED: u64 = 4;

fn arc(names: &[String], a: &str, b: &str) -> (usize, usize) {
    let i = |n: &str| names.iter().position(|x| x == n).unwrap();
    (i(a), i(b))
}

/// The library path: `run_ensemble`, the matrix, the threshold (fixed or L1), the DAG with
/// `smoke -> lung` required and `either -> xray` forbidden, and the comparison with the truth.
fn expected(csv: &Path, threshold: Option<f64>, presence: Presence, truth: bool) -> Expected {
    let data = read_discrete(csv, None).unwrap();
    let names = data.names().to_vec();
    let required = vec![arc(&names, "smoke", "lung")];
    let forbidden = vec![arc(&names, "either", "xray")];
    let spec = EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name("hc").unwrap(),
            score: ScoreKind::Bic,
            roots: Roots::Default,
            restarts: 1,
            bootstrap: Some(BOOTSTRAP),
            subsets: Subsets::All,
        },
        constraints: Constraints {
            forbidden: forbidden.clone(),
            required: required.clone(),
            max_parents: None,
        },
        seed: SEED,
    };
    let options = RunOptions {
        threads: 1,
        cache: CacheMode::Shared,
    };
    let r = run_ensemble(&data, &spec, &options, None, None).unwrap();
    let matrix = r
        .matrix(names.clone(), Weighting::Uniform, Counting::Dag)
        .unwrap();
    let t =
        threshold.unwrap_or_else(|| auto_threshold(&pair_strengths_with(&matrix.share, presence)));
    let th = threshold_dag_with(&matrix.share, t, presence, &required, &forbidden, &names).unwrap();
    let truth = truth.then(|| {
        let net = read_bif(network_path("asia")).unwrap();
        let d = net
            .dag
            .remap(&net.names(), &names, |_, _| -> bnlab::Error {
                unreachable!()
            })
            .unwrap();
        compare(&th.dag, &d).unwrap()
    });
    Expected {
        names,
        matrix,
        runs: r.plan.runs.len(),
        threshold: t,
        th,
        truth,
        presence,
    }
}

/// Runs the command; returns stdout and the DOT file.
fn run(
    dir: &Path,
    csv: &Path,
    threshold: &str,
    presence: &str,
    truth: bool,
    json: bool,
) -> (String, String) {
    let dot = dir.join(format!("out-{threshold}-{presence}-{truth}-{json}.dot"));
    let mut c = bnlab();
    c.arg("ensemble")
        .arg("--data")
        .arg(csv)
        .args(["--algo", "hc", "--bootstrap", &BOOTSTRAP.to_string()])
        .args(["--seed", &SEED.to_string(), "--threads", "1"])
        .args(["--require", "smoke-lung", "--forbid", "either-xray"])
        .args(["--threshold", threshold, "--presence", presence, "-o"])
        .arg(&dot);
    if truth {
        c.arg("--truth").arg(network_path("asia"));
    }
    if json {
        c.arg("--json");
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&dot).unwrap();
    (String::from_utf8(o.stdout).unwrap(), text)
}

fn arc_names(names: &[String], arcs: &[(usize, usize)]) -> serde_json::Value {
    serde_json::json!(arcs
        .iter()
        .map(|&(a, b)| [names[a].clone(), names[b].clone()])
        .collect::<Vec<_>>())
}

fn check_json(out: &str, e: &Expected, presence: &str) {
    let v: serde_json::Value = serde_json::from_str(out).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    let mut want = vec![
        "nodes",
        "runs",
        "finished",
        "subsets",
        "matrix",
        "threshold",
        "presence",
        "edges",
        "skipped",
        "seconds",
        "cache",
    ];
    if e.truth.is_some() {
        want.push("truth");
    }
    assert_eq!(keys, want);
    // The cache's statistics: every entry was a miss once, and nothing is evicted here.
    let c = &v["cache"];
    for k in ["hits", "misses", "entries", "bytes", "evicted"] {
        assert!(c[k].is_u64(), "{k} in {c}");
    }
    assert!(c["entries"].as_u64() <= c["misses"].as_u64(), "{c}");
    assert_eq!(c["evicted"], 0, "{c}");
    assert_eq!(v["nodes"], serde_json::json!(e.names));
    assert_eq!(v["runs"], serde_json::json!(e.runs));
    assert_eq!(v["finished"], serde_json::json!(e.runs));
    assert_eq!(v["subsets"], serde_json::json!(1));
    assert_eq!(v["matrix"], serde_json::json!(e.matrix.share));
    assert_eq!(
        v["threshold"].as_f64().unwrap().to_bits(),
        e.threshold.to_bits()
    );
    assert_eq!(v["presence"], serde_json::json!(presence));
    assert_eq!(v["edges"], arc_names(&e.names, &e.th.dag.edges()));
    assert_eq!(v["skipped"], arc_names(&e.names, &e.th.skipped));
    match &e.truth {
        Some(c) => assert_eq!(v["truth"], c.to_json(&e.names)),
        None => assert!(v.get("truth").is_none()),
    }
}

fn check_text(out: &str, e: &Expected) {
    let names = &e.names;
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].starts_with(&format!(
            "{} runs ({} finished) of hc on 1 subset(s), ",
            e.runs, e.runs
        )),
        "{out}"
    );
    let head = format!(
        "threshold {:.3}: {} arcs",
        e.threshold,
        e.th.dag.edge_count()
    );
    let at = lines
        .iter()
        .position(|l| *l == head)
        .unwrap_or_else(|| panic!("{head:?} in\n{out}"));
    let mut want: Vec<String> =
        e.th.dag
            .edges()
            .iter()
            .map(|&(x, y)| {
                // Under the undirected rule a pair drawn both ways shows the strength that
                // passed the threshold: the sum of its two shares.
                let (fwd, back) = (e.matrix.share[x][y], e.matrix.share[y][x]);
                let extra = if e.presence == Presence::Undirected && back > 0.0 {
                    format!("; pair {:.0}%", 100.0 * (fwd + back).min(1.0))
                } else {
                    String::new()
                };
                format!(
                    "  {} -> {}  ({:.0}%{extra})",
                    names[x],
                    names[y],
                    100.0 * fwd
                )
            })
            .collect();
    if !e.th.skipped.is_empty() {
        want.push("skipped (would close a cycle):".into());
        want.extend(
            e.th.skipped
                .iter()
                .map(|&(x, y)| format!("  {} -> {}", names[x], names[y])),
        );
    }
    if let Some(c) = &e.truth {
        want.push(format!(
            "vs truth: SHD {} (missing {}, extra {}, reversed {}), CPDAG SHD {}{}",
            c.shd,
            c.missing,
            c.extra,
            c.reversed,
            c.cpdag_shd,
            if c.exact { ", exact" } else { "" }
        ));
    }
    let got: Vec<&str> = lines[at + 1..].iter().take(want.len()).copied().collect();
    assert_eq!(got, want, "{out}");
    let rest = lines.len() - (at + 1 + want.len());
    // The truth's three arc lines follow its headline; nothing else.
    assert_eq!(rest, if e.truth.is_some() { 3 } else { 0 }, "{out}");
    // The matrix: one row per node, each cell the share in %.
    for (i, row) in e.matrix.share.iter().enumerate() {
        let l = lines[3 + i];
        let cells: Vec<&str> = l.split_whitespace().collect();
        assert_eq!(cells[0], (i + 1).to_string(), "{l}");
        let pct: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(j, s)| {
                if i == j {
                    "-".into()
                } else {
                    format!("{:.0}", 100.0 * s)
                }
            })
            .collect();
        let got: Vec<String> = cells[1..]
            .iter()
            .map(|c| c.trim_end_matches('~').to_string())
            .collect();
        assert_eq!(got, pct, "{l}");
    }
}

fn check_dot(dot: &str, e: &Expected) {
    let edges = e.th.dag.edges();
    let labels: Vec<String> = edges
        .iter()
        .map(|&(x, y)| format!("{:.2}", e.matrix.share[x][y]))
        .collect();
    assert_eq!(dot, write_dot("ensemble", &e.names, &edges, Some(&labels)));
}

#[test]
fn ensemble_prints_and_writes_what_the_library_computes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("asia.csv");
    let net = read_bif(network_path("asia")).unwrap();
    let mut f = std::fs::File::create(&csv).unwrap();
    write_discrete(&sample(&net, 400, 11).unwrap(), &mut f).unwrap();
    drop(f);
    let mut saw_skipped = false;
    let mut saw_pair = false;
    for (threshold, presence) in [
        ("auto", "undirected"),
        ("0.3", "directed"),
        ("0", "undirected"),
    ] {
        let p = Presence::parse(presence).unwrap();
        for truth in [false, true] {
            let e = expected(&csv, threshold.parse().ok(), p, truth);
            saw_skipped |= !e.th.skipped.is_empty();
            let (out, dot) = run(dir.path(), &csv, threshold, presence, truth, true);
            check_json(&out, &e, presence);
            check_dot(&dot, &e);
            let (out, dot) = run(dir.path(), &csv, threshold, presence, truth, false);
            check_text(&out, &e);
            check_dot(&dot, &e);
            saw_pair |= out.contains("; pair ");
        }
    }
    assert!(saw_skipped, "some setting should skip an arc");
    assert!(
        saw_pair,
        "some undirected arc should show its pair's strength"
    );
}
