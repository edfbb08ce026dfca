//! EM's column-order invariance (issue 32; ARCHITECTURE.md, "Determinism and column-order
//! invariance"): with the same seed, `fit --missing em` (CPTs, log-likelihoods),
//! `learn --missing em` (DAG, rounds, log-likelihoods, CPTs by name) and
//! `ensemble --missing em` (matrix by names, score-weighted too) give the same results to
//! the bit when the CSV's columns are permuted.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use bnlab::network::bayesnet::BayesNet;
use bnlab::network::bif::read_bif;

use crate::common::{bnlab, network_path};

/// A sample of asia with 15 % of its cells emptied (seeded), written in three column
/// orders: as drawn, shuffled and reversed.
fn csvs(dir: &Path) -> Vec<PathBuf> {
    use rand::{Rng, SeedableRng};
    let net = read_bif(network_path("asia")).unwrap();
    let d = bnlab::network::sample::sample(&net, 600, 31).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    let cells: Vec<Vec<String>> = (0..d.rows())
        .map(|r| {
            (0..d.n())
                .map(|v| {
                    if rng.random::<f64>() < 0.15 {
                        String::new()
                    } else {
                        d.label(r, v).to_string()
                    }
                })
                .collect()
        })
        .collect();
    let n = d.n();
    let orders: Vec<Vec<usize>> = vec![
        (0..n).collect(),
        vec![3, 6, 0, 4, 5, 1, 7, 2],
        (0..n).rev().collect(),
    ];
    orders
        .iter()
        .enumerate()
        .map(|(k, order)| {
            let mut s: Vec<String> = vec![order
                .iter()
                .map(|&v| d.name(v))
                .collect::<Vec<_>>()
                .join(",")];
            for row in &cells {
                s.push(
                    order
                        .iter()
                        .map(|&v| row[v].as_str())
                        .collect::<Vec<_>>()
                        .join(","),
                );
            }
            let p = dir.join(format!("order{k}.csv"));
            std::fs::write(&p, s.join("\n") + "\n").unwrap();
            p
        })
        .collect()
}

fn json(args: &[&str]) -> serde_json::Value {
    let o = bnlab().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Every CPT entry by names: (child, its parents' `name=state` sorted, child state) -> bits.
fn cpts_by_name(net: &BayesNet) -> BTreeMap<(String, Vec<String>, String), u64> {
    let mut out = BTreeMap::new();
    for v in 0..net.n() {
        let var = &net.variables[v];
        let r = var.cardinality();
        for k in 0..net.cpts[v].values.len() / r {
            let mut cfg: Vec<String> = net.cpts[v]
                .parents
                .iter()
                .zip(net.config_states(v, k))
                .map(|(&p, s)| format!("{}={}", net.variables[p].name, net.variables[p].states[s]))
                .collect();
            cfg.sort();
            for s in 0..r {
                out.insert(
                    (var.name.clone(), cfg.clone(), var.states[s].clone()),
                    net.cpts[v].values[k * r + s].to_bits(),
                );
            }
        }
    }
    out
}

/// The matrix of an `ensemble --json` output by names, as bits.
fn matrix_by_name(v: &serde_json::Value) -> BTreeMap<(String, String), u64> {
    let names: Vec<String> = serde_json::from_value(v["nodes"].clone()).unwrap();
    let m: Vec<Vec<f64>> = serde_json::from_value(v["matrix"].clone()).unwrap();
    let mut out = BTreeMap::new();
    for (i, a) in names.iter().enumerate() {
        for (j, b) in names.iter().enumerate() {
            out.insert((a.clone(), b.clone()), m[i][j].to_bits());
        }
    }
    out
}

fn edges_by_name(v: &serde_json::Value) -> Vec<(String, String)> {
    let mut e: Vec<(String, String)> = serde_json::from_value(v["edges"].clone()).unwrap();
    e.sort();
    e
}

#[test]
fn fit_learn_and_ensemble_with_missing_em_do_not_depend_on_the_column_order() {
    let dir = tempfile::tempdir().unwrap();
    let files = csvs(dir.path());
    let bif = network_path("asia");
    let mut fits = Vec::new();
    let mut learns = Vec::new();
    let mut ensembles = Vec::new();
    for (k, csv) in files.iter().enumerate() {
        let csv = csv.to_str().unwrap();
        let f_out = dir.path().join(format!("fit{k}.bif"));
        let f = json(&[
            "fit",
            "--data",
            csv,
            "--network",
            bif.to_str().unwrap(),
            "--missing",
            "em",
            "-o",
            f_out.to_str().unwrap(),
            "--json",
        ]);
        fits.push((
            f["log_likelihood_per_iteration"].clone(),
            f["patterns"].clone(),
            cpts_by_name(&read_bif(&f_out).unwrap()),
        ));
        let l_out = dir.path().join(format!("learn{k}.bif"));
        let l = json(&[
            "learn",
            "--data",
            csv,
            "--algo",
            "hc",
            "--missing",
            "em",
            "-o",
            l_out.to_str().unwrap(),
            "--json",
        ]);
        assert!(l["missing_cells"].as_u64().unwrap() > 400);
        learns.push((
            edges_by_name(&l),
            l["rounds"].clone(),
            l["log_likelihood_per_iteration"].clone(),
            cpts_by_name(&read_bif(&l_out).unwrap()),
        ));
        let mut per_weighting = Vec::new();
        for weighted in [false, true] {
            let mut args = vec![
                "ensemble",
                "--data",
                csv,
                "--algo",
                "tabu",
                "--restarts",
                "3",
                "--bootstrap",
                "2",
                "--missing",
                "em",
                "--em-rounds",
                "3",
                "--json",
            ];
            if weighted {
                args.push("--score-weighted");
            }
            let e = json(&args);
            assert_eq!(e["finished"], 6);
            per_weighting.push((matrix_by_name(&e), edges_by_name(&e)));
        }
        ensembles.push(per_weighting);
    }
    assert!(!learns[0].0.is_empty());
    // learn's CPTs (EM over the name-sorted nodes, moved back to the CSV's order) are EM's
    // on the learned DAG as `fit` computes them in the network's order (to rounding).
    let learned = dir.path().join("learn0.bif");
    let refit = dir.path().join("refit.bif");
    json(&[
        "fit",
        "--data",
        files[0].to_str().unwrap(),
        "--network",
        learned.to_str().unwrap(),
        "--missing",
        "em",
        "-o",
        refit.to_str().unwrap(),
        "--json",
    ]);
    let a = cpts_by_name(&read_bif(&refit).unwrap());
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        learns[0].3.keys().collect::<Vec<_>>()
    );
    for (k, &bits) in &a {
        let (x, y) = (f64::from_bits(bits), f64::from_bits(learns[0].3[k]));
        assert!((x - y).abs() < 1e-9, "{k:?}: fit {x} vs learn {y}");
    }
    for k in 1..files.len() {
        assert!(fits[k] == fits[0], "fit --missing em, column order {k}");
        assert_eq!(learns[k].0, learns[0].0, "learn's DAG, column order {k}");
        assert_eq!(learns[k].1, learns[0].1, "learn's rounds, column order {k}");
        assert_eq!(
            learns[k].2, learns[0].2,
            "learn's log-likelihoods, order {k}"
        );
        assert!(learns[k].3 == learns[0].3, "learn's CPTs, column order {k}");
        assert!(
            ensembles[k] == ensembles[0],
            "ensemble's matrices, column order {k}"
        );
    }
}
