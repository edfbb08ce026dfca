//! No option is silently ignored (issue 17): an option that does not change what a command
//! does is refused with a message naming where it applies, or, where it changes only what is
//! reported, the command says so.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{bnlab, network_path};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// ASIA sampled to `dir/asia.csv` (2 000 rows, seed 3).
fn asia_csv(dir: &Path) -> PathBuf {
    let csv = dir.join("asia.csv");
    let o = bnlab()
        .arg("sample")
        .arg(network_path("asia"))
        .args(["-n", "2000", "--seed", "3", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    csv
}

fn run(cmd: &str, data: &Path, args: &[&str]) -> Output {
    bnlab()
        .arg(cmd)
        .arg("--data")
        .arg(data)
        .args(args)
        .arg("--json")
        .output()
        .unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn ensemble_roots_are_refused_for_learners_without_a_root() {
    let dir = tempfile::tempdir().unwrap();
    let csv = asia_csv(dir.path());
    for algo in [
        "hc",
        "tabu",
        "pc",
        "exact",
        "order-search",
        "ges",
        "boss",
        "tan",
    ] {
        for roots in ["all", "asia,smoke"] {
            let mut args = vec!["--algo", algo, "--roots", roots];
            if algo == "tan" {
                args.extend(["--target", "dysp"]);
            }
            let o = run("ensemble", &csv, &args);
            assert_eq!(o.status.code(), Some(1), "{algo} --roots {roots}");
            assert!(
                stderr(&o).contains(&format!(
                    "--roots applies to mwst, k2, gs-mwst only, not {algo}"
                )),
                "{algo}: {}",
                stderr(&o)
            );
        }
    }
    // Where it applies, every root is one run.
    for algo in ["mwst", "k2", "gs-mwst"] {
        let v = json(&run("ensemble", &csv, &["--algo", algo, "--roots", "all"]));
        assert_eq!(v["runs"], 8, "{algo}");
        let v = json(&run(
            "ensemble",
            &csv,
            &["--algo", algo, "--roots", "asia,smoke"],
        ));
        assert_eq!(v["runs"], 2, "{algo}");
    }
}

#[test]
fn ensemble_restarts_are_refused_where_every_run_would_be_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let csv = asia_csv(dir.path());
    for algo in ["pc", "mwst", "exact", "order-search", "ges"] {
        let o = run("ensemble", &csv, &["--algo", algo, "--restarts", "3"]);
        assert_eq!(o.status.code(), Some(1), "{algo}");
        assert!(
            stderr(&o).contains("--restarts applies to k2, hc, tabu, gs-mwst, boss only"),
            "{algo}: {}",
            stderr(&o)
        );
    }
    // One run is still fine for every learner.
    let v = json(&run("ensemble", &csv, &["--algo", "pc", "--restarts", "1"]));
    assert_eq!(v["runs"], 1);
    // Where restarts have random starts, three runs.
    for algo in ["k2", "hc", "tabu", "gs-mwst", "boss"] {
        let v = json(&run("ensemble", &csv, &["--algo", algo, "--restarts", "3"]));
        assert_eq!(v["runs"], 3, "{algo}");
    }
}

#[test]
fn boss_options_are_refused_for_other_learners_and_work_for_boss() {
    let dir = tempfile::tempdir().unwrap();
    let csv = asia_csv(dir.path());
    for (flag, value) in [("--starts", Some("2")), ("--no-bes", None)] {
        for algo in ["hc", "ges", "pc"] {
            let mut args = vec!["--algo", algo, flag];
            args.extend(value);
            let o = run("learn", &csv, &args);
            assert_eq!(o.status.code(), Some(1), "{algo} {flag}");
            assert!(
                stderr(&o).contains(&format!("{flag} applies to boss only, not {algo}")),
                "{algo}: {}",
                stderr(&o)
            );
        }
    }
    let o = run("learn", &csv, &["--algo", "boss", "--starts", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("boss: starts 0: expected 1 to"),
        "{}",
        stderr(&o)
    );
    let score = |v: &serde_json::Value| v["score"].as_f64().unwrap();
    let three = json(&run("learn", &csv, &["--algo", "boss"]));
    let one = json(&run("learn", &csv, &["--algo", "boss", "--starts", "1"]));
    let plain = json(&run("learn", &csv, &["--algo", "boss", "--no-bes"]));
    assert_eq!(three["algo"], "boss");
    assert!(score(&three) >= score(&one));
    assert!(score(&three) >= score(&plain));
    assert!(three["order"].as_array().is_some_and(|o| o.len() == 8));
    // Without --algo: learn runs boss, ensemble the default ensemble (ten boss runs), and
    // giving the same settings explicitly gives the same matrix.
    let default = json(&run("learn", &csv, &[]));
    assert_eq!(default["algo"], "boss");
    assert_eq!(default["edges"], three["edges"]);
    let ens = json(&run("ensemble", &csv, &[]));
    assert_eq!(ens["runs"], 10);
    let explicit = json(&run(
        "ensemble",
        &csv,
        &["--algo", "boss", "--restarts", "10"],
    ));
    assert_eq!(ens["matrix"], explicit["matrix"]);
    // An explicit learner keeps one run per root by default.
    assert_eq!(json(&run("ensemble", &csv, &["--algo", "boss"]))["runs"], 1);
}

#[test]
fn sample_digits_is_refused_for_a_bif_network() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.csv");
    let o = bnlab()
        .arg("sample")
        .arg(network_path("asia"))
        .args(["-n", "10", "--digits", "4", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--digits is for generative models (.ron)"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn learn_says_when_the_score_does_not_drive_the_search() {
    let dir = tempfile::tempdir().unwrap();
    let csv = asia_csv(dir.path());
    let bic = run("learn", &csv, &["--algo", "pc"]);
    assert!(!stderr(&bic).contains("does not search by score"));
    let bdeu = run("learn", &csv, &["--algo", "pc", "--score", "bdeu:5"]);
    assert!(
        stderr(&bdeu).contains(
            "note: pc does not search by score: --score bdeu:5 changes only the reported score"
        ),
        "{}",
        stderr(&bdeu)
    );
    let (bic, bdeu) = (json(&bic), json(&bdeu));
    // The same structure, scored differently.
    assert_eq!(bic["edges"], bdeu["edges"]);
    assert_eq!(bdeu["score_kind"], "bdeu");
    assert_ne!(bic["score"], bdeu["score"]);
    // A learner that searches by score says nothing: the score is what it optimises.
    let hc = run("learn", &csv, &["--algo", "hc", "--score", "bdeu:5"]);
    assert!(hc.status.success(), "{}", stderr(&hc));
    assert!(!stderr(&hc).contains("does not search by score"));
}

/// `--perturb` sizes a learner's own restarts: without `--restarts` (learn) or in an
/// ensemble (where `--restarts` counts runs) it is refused, and with restarts it works.
#[test]
fn perturb_is_refused_where_there_are_no_restarts_to_perturb() {
    let dir = tempfile::tempdir().unwrap();
    let csv = asia_csv(dir.path());
    for algo in ["tabu", "gs-mwst"] {
        let o = run("learn", &csv, &["--algo", algo, "--perturb", "3"]);
        assert_eq!(o.status.code(), Some(1), "learn {algo} --perturb 3");
        assert!(
            stderr(&o).contains(&format!(
                "{algo}: perturb 3: expected 0 while restarts is 0"
            )),
            "{}",
            stderr(&o)
        );
        // With restarts it is accepted.
        let ok = json(&run(
            "learn",
            &csv,
            &["--algo", algo, "--restarts", "2", "--perturb", "3"],
        ));
        assert!(ok["edges"].is_array(), "{ok}");
        for restarts in ["1", "3"] {
            let o = run(
                "ensemble",
                &csv,
                &["--algo", algo, "--restarts", restarts, "--perturb", "3"],
            );
            assert_eq!(o.status.code(), Some(1), "ensemble {algo} --perturb 3");
            assert!(
                stderr(&o).contains("ensemble: --perturb has no effect here"),
                "{}",
                stderr(&o)
            );
        }
        // The SLURM export refuses it too, before writing anything.
        let jd = dir.path().join(format!("jobs-{algo}"));
        let o = bnlab()
            .args(["slurm", "--algo", algo, "--perturb", "3", "--data"])
            .arg(&csv)
            .args(["--shards", "2", "--dir"])
            .arg(&jd)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "slurm {algo} --perturb 3");
        assert!(
            stderr(&o).contains("--perturb has no effect here"),
            "{}",
            stderr(&o)
        );
        assert!(!jd.join("ensemble.sbatch").exists());
    }
    // hc takes no --perturb at all.
    let o = run("learn", &csv, &["--algo", "hc", "--perturb", "3"]);
    assert!(
        stderr(&o).contains("--perturb applies to tabu, gs-mwst only, not hc"),
        "{}",
        stderr(&o)
    );
}

/// `--orient` picks PC's collider rule: refused for every other learner (learn, ensemble and
/// the SLURM export), a value that is not a rule is an error naming the three.
#[test]
fn orient_applies_to_pc_only() {
    let dir = tempfile::tempdir().unwrap();
    let csv = asia_csv(dir.path());
    for algo in bnlab::learn::learner_names()
        .into_iter()
        .filter(|&a| a != "pc")
    {
        let mut args = vec!["--algo", algo, "--orient", "standard"];
        if matches!(algo, "nb" | "tan") {
            args.extend(["--target", "dysp"]);
        }
        for cmd in ["learn", "ensemble"] {
            let o = run(cmd, &csv, &args);
            assert_eq!(o.status.code(), Some(1), "{cmd} {algo}");
            assert!(
                stderr(&o).contains(&format!("--orient applies to pc only, not {algo}")),
                "{cmd} {algo}: {}",
                stderr(&o)
            );
        }
    }
    let jd = dir.path().join("jobs");
    let o = bnlab()
        .args(["slurm", "--algo", "hc", "--orient", "majority", "--data"])
        .arg(&csv)
        .args(["--shards", "2", "--dir"])
        .arg(&jd)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--orient applies to pc only, not hc"),
        "{}",
        stderr(&o)
    );
    assert!(!jd.join("ensemble.sbatch").exists());
    let o = run("learn", &csv, &["--algo", "pc", "--orient", "sepset"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--orient 'sepset': expected 'standard', 'conservative' or 'majority'"),
        "{}",
        stderr(&o)
    );
    for orient in ["standard", "conservative", "majority"] {
        for cmd in ["learn", "ensemble"] {
            let v = json(&run(cmd, &csv, &["--algo", "pc", "--orient", orient]));
            assert!(v["edges"].is_array(), "{cmd} {orient}: {v}");
        }
    }
}
