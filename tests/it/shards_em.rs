//! Sharded ensembles with structural EM (issue 32, `ensemble --missing em --shard`): the
//! parts of 2 or 3 shards merge into the one-process `ensemble --missing em` matrix bit for
//! bit, in the library and on the command line (and through `bnlab slurm`'s scripts); a part
//! learned without EM, or with other EM options, is refused by merge naming its file.

use std::path::Path;

use bnlab::ensemble::{
    run_ensemble_em, Counting, EmRuns, EnsembleSpec, Roots, RunOptions, RunSettings, Subsets,
    Weighting,
};
use bnlab::learn::structural_em::StructuralEmOptions;
use bnlab::learn::{Algo, Constraints};
use bnlab::score::ScoreKind;
use bnlab::shard::merge::merge_parts;
use bnlab::shard::{run_shard, Part, Shard, ShardSource};

use super::gaps::{asia_rows as asia, mcar, write_with_gaps};
use crate::common::bnlab;

fn spec(algo: &str, restarts: usize, bootstrap: Option<usize>) -> EnsembleSpec {
    EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name(algo).unwrap(),
            score: ScoreKind::Bic,
            roots: Roots::Default,
            restarts,
            bootstrap,
            subsets: Subsets::All,
        },
        constraints: Constraints::default(),
        seed: 9,
    }
}

fn bits(m: &[Vec<f64>]) -> Vec<u64> {
    m.iter().flatten().map(|x| x.to_bits()).collect()
}

fn opts(threads: usize) -> RunOptions {
    RunOptions {
        threads,
        ..RunOptions::default()
    }
}

#[test]
fn em_shards_merge_into_the_one_process_em_matrix_bit_for_bit() {
    let inc = mcar(&asia(300, 21), 0.15, 5);
    assert!(inc.missing_cells() > 100);
    let names = inc.data().names().to_vec();
    let options = StructuralEmOptions {
        max_rounds: 3,
        ..StructuralEmOptions::default()
    };
    let em = EmRuns {
        data: &inc,
        options,
    };
    for s in [spec("hc", 2, Some(3)), spec("tabu", 5, None)] {
        let one = run_ensemble_em(em, &s, &opts(2), None, None).unwrap();
        assert_eq!(one.finished(), one.plan.runs.len());
        for count in [2, 3] {
            let parts: Vec<(String, Part)> = (0..count)
                .map(|index| {
                    let src = ShardSource {
                        data: inc.data(),
                        spec: &s,
                        data_sha256: "00",
                        preparation: &serde_json::Value::Null,
                        source: "test",
                        em: Some(em),
                    };
                    let (p, _) =
                        run_shard(&src, Shard { index, count }, &opts(1), None, None).unwrap();
                    let h = p.header.em.expect("an EM part records its EM settings");
                    assert_eq!((h.rounds, h.iters), (3, 100));
                    assert_eq!(h.missing_cells, inc.missing_cells());
                    let name = format!("em-{index}.part");
                    let back = Part::parse(&name, &p.to_text().unwrap()).unwrap();
                    assert!(back.header == p.header, "the EM header reads back");
                    (name, back)
                })
                .collect();
            let merged = merge_parts(&parts).unwrap();
            assert!(merged.complete());
            for (w, c) in [
                (Weighting::Uniform, Counting::Dag),
                (Weighting::Score, Counting::Dag),
                (Weighting::Uniform, Counting::Equivalence),
            ] {
                let a = one.matrix(names.clone(), w, c).unwrap();
                let b = merged.matrix(w, c).unwrap();
                assert_eq!(
                    bits(&a.share),
                    bits(&b.share),
                    "{:?} in {count} shards, {w:?} {c:?}",
                    s.runs.algo.name()
                );
            }
        }
    }
    // A shard whose data are not the incomplete data's codes is refused, not run.
    let other = asia(300, 22);
    let s = spec("hc", 2, None);
    let src = ShardSource {
        data: &other,
        spec: &s,
        data_sha256: "00",
        preparation: &serde_json::Value::Null,
        source: "test",
        em: Some(em),
    };
    assert!(run_shard(&src, Shard { index: 0, count: 2 }, &opts(1), None, None).is_err());
}

fn run_ok(c: &mut std::process::Command) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{c:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// `bnlab ARGS --data CSV` with the ensemble options of these tests.
fn ensemble(csv: &Path, extra: &[&str]) -> std::process::Command {
    let mut c = bnlab();
    c.arg("ensemble").arg("--data").arg(csv).args([
        "--algo",
        "hc",
        "--restarts",
        "2",
        "--bootstrap",
        "3",
        "--seed",
        "4",
        "--missing",
        "em",
        "--em-rounds",
        "3",
    ]);
    c.args(extra);
    c
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

#[test]
fn cli_em_shards_merge_as_one_process_and_mixed_parts_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = d.join("gaps.csv");
    let inc = mcar(&asia(300, 23), 0.1, 6);
    write_with_gaps(&csv, &inc);
    let single = json(&run_ok(
        ensemble(&csv, &["--threads", "2", "--threshold", "0.3"]).arg("--json"),
    ));
    assert_eq!(single["missing"], "em");
    assert_eq!(single["finished"], 6);
    let part = |name: &str| d.join(name);
    for k in 0..3 {
        run_ok(
            ensemble(&csv, &["--threads", "1", "--shard", &format!("{k}/3")])
                .arg("--part-out")
                .arg(part(&format!("s{k}.part"))),
        );
    }
    let parts: Vec<_> = (0..3).map(|k| part(&format!("s{k}.part"))).collect();
    let merged = json(&run_ok(
        bnlab()
            .args(["--json", "merge", "--threshold", "0.3"])
            .args(&parts),
    ));
    assert_eq!(single["matrix"], merged["matrix"]);
    assert_eq!(single["edges"], merged["edges"]);
    assert_eq!(merged["runs"], 6);
    assert_eq!(merged["missing"], "em");
    assert_eq!(
        merged["missing_cells"].as_u64().unwrap() as usize,
        inc.missing_cells()
    );
    let text = run_ok(bnlab().arg("merge").args(&parts));
    assert!(text.contains("structural EM in every run"), "{text}");
    // Shard 1 with other EM options, and shard 1 learned by listwise deletion (no EM):
    // merge refuses each, naming the part file and what differs.
    run_ok(
        ensemble(&csv, &["--em-iters", "7", "--shard", "1/3"])
            .arg("--part-out")
            .arg(part("iters.part")),
    );
    let mut plain = bnlab();
    plain.arg("ensemble").arg("--data").arg(&csv).args([
        "--algo",
        "hc",
        "--restarts",
        "2",
        "--bootstrap",
        "3",
        "--seed",
        "4",
        "--missing",
        "drop",
        "--shard",
        "1/3",
        "--part-out",
    ]);
    run_ok(plain.arg(part("drop.part")));
    for (odd, says) in [
        ("iters.part", "--em-iters 7"),
        ("drop.part", "no EM (complete data)"),
    ] {
        let o = bnlab()
            .arg("merge")
            .args([&parts[0], &part(odd), &parts[2]])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{odd}: {err}");
        assert!(err.contains(odd) && err.contains(says), "{odd}: {err}");
        assert!(err.contains("structural EM (--em-rounds 3"), "{odd}: {err}");
    }
}

#[test]
fn slurm_em_scripts_run_by_hand_give_the_one_process_result() {
    let dir = tempfile::tempdir().unwrap();
    let jd = dir.path().join("job");
    let csv = dir.path().join("gaps.csv");
    write_with_gaps(&csv, &mcar(&asia(250, 24), 0.1, 7));
    let common = [
        "--algo",
        "tabu",
        "--restarts",
        "4",
        "--seed",
        "2",
        "--missing",
        "em",
        "--em-rounds",
        "2",
        "--em-tol",
        "0.0001",
    ];
    let single = json(&run_ok(
        bnlab()
            .args(["--json", "ensemble", "--data"])
            .arg(&csv)
            .args(common),
    ));
    run_ok(
        bnlab()
            .arg("slurm")
            .args(common)
            .arg("--data")
            .arg(&csv)
            .args(["--shards", "2", "--dir"])
            .arg(&jd),
    );
    let script = std::fs::read_to_string(jd.join("ensemble.sbatch")).unwrap();
    assert!(
        script.contains("--missing em") && script.contains("--em-rounds 2"),
        "{script}"
    );
    for k in 0..2 {
        let mut c = std::process::Command::new("bash");
        c.arg(jd.join("ensemble.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_COUNT", "2");
        run_ok(&mut c);
    }
    run_ok(std::process::Command::new("bash").arg(jd.join("merge.sbatch")));
    let merged = json(&std::fs::read_to_string(jd.join("result.json")).unwrap());
    assert_eq!(single["matrix"], merged["matrix"]);
    assert_eq!(single["edges"], merged["edges"]);
    assert_eq!(merged["missing"], "em");
    // What every shard would refuse is refused before anything is written.
    let o = bnlab()
        .arg("slurm")
        .args(["--algo", "pc", "--missing", "em", "--data"])
        .arg(&csv)
        .args(["--shards", "2", "--dir"])
        .arg(dir.path().join("pc"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("score-based"), "{err}");
    assert!(!dir.path().join("pc").exists());
}
