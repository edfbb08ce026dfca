//! The commands `benches/peers/search_quality.py` runs, on a small input: sample, learn with
//! each score-based learner to DOT, fit the DOT structure, and score the fitted network. The
//! score that `bnlab score` gives the learned structure must be the learner's own score, so
//! the driver scores bnlab's and pyAgrum's DAGs the same way as bnlab's learners do.

use crate::common::{bnlab, network_path};

fn json(args: &[&str]) -> serde_json::Value {
    let o = bnlab().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn ok(args: &[&str]) {
    let o = bnlab().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn the_drivers_commands_score_a_learned_dag_as_the_learner_does() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("asia.csv");
    let csv = csv.to_str().unwrap();
    let net = network_path("asia");
    ok(&[
        "sample",
        net.to_str().unwrap(),
        "-n",
        "800",
        "--seed",
        "1",
        "-o",
        csv,
    ]);
    let learners: [&[&str]; 4] = [
        &["--algo", "hc"],
        &["--algo", "tabu"],
        &["--algo", "tabu", "--restarts", "2"],
        &["--algo", "ges"],
    ];
    for (k, algo) in learners.iter().enumerate() {
        let dot = dir.path().join(format!("l{k}.dot"));
        let bif = dir.path().join(format!("l{k}.bif"));
        let (dot, bif) = (dot.to_str().unwrap(), bif.to_str().unwrap());
        let mut args = vec!["learn", "--data", csv];
        args.extend_from_slice(algo);
        args.extend_from_slice(&["--json", "-o", dot]);
        let learned = json(&args);
        assert!(learned["seconds"].as_f64().unwrap() >= 0.0);
        ok(&["fit", "--data", csv, "--network", dot, "-o", bif]);
        let scored = json(&["score", "--data", csv, "--network", bif, "--json"]);
        let (a, b) = (
            learned["score"].as_f64().unwrap(),
            scored["total"].as_f64().unwrap(),
        );
        assert!(
            (a - b).abs() <= 1e-9 * a.abs(),
            "{algo:?}: learn {a} vs score {b}"
        );
    }
}
