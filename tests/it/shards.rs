//! Sharded ensembles: parts merged in any grouping give the single-machine matrix bit for
//! bit; missing, foreign and truncated parts are named; the SLURM scripts, run by hand with
//! the array variables set, give the single-machine result; sessions merge and replay.

use std::path::Path;

use bnlab::data::Dataset;
use bnlab::ensemble::{
    run_ensemble, Counting, EnsembleSpec, Outcome, Roots, RunOptions, RunSettings, Subsets,
    Weighting,
};
use bnlab::learn::{Algo, Constraints};
use bnlab::network::{bif::read_bif, sample::sample};
use bnlab::score::ScoreKind;
use bnlab::shard::merge::merge_parts;
use bnlab::shard::{run_shard, Part, Shard, ShardSource};

use crate::common::{bnlab, network_path, root};

fn data(name: &str, rows: usize, seed: u64) -> Dataset {
    let net = read_bif(network_path(name)).unwrap();
    sample(&net, rows, seed).unwrap()
}

fn spec(algo: &str, roots: Roots, restarts: usize, bootstrap: Option<usize>) -> EnsembleSpec {
    EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name(algo).unwrap(),
            score: ScoreKind::Bic,
            roots,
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

/// What a test shard runs on: `d` and `s`, with `sha` as the data's hash.
fn source<'a>(d: &'a Dataset, s: &'a EnsembleSpec, sha: &'a str) -> ShardSource<'a> {
    ShardSource {
        data: d,
        spec: s,
        data_sha256: sha,
        preparation: &serde_json::Value::Null,
        source: "test",
        em: None,
    }
}

fn opts(threads: usize) -> RunOptions {
    RunOptions {
        threads,
        ..Default::default()
    }
}

/// The parts of `count` shards, each written to text and read back.
fn parts(d: &Dataset, s: &EnsembleSpec, count: usize, threads: usize) -> Vec<(String, Part)> {
    (0..count)
        .map(|index| {
            let shard = Shard { index, count };
            let src = source(d, s, "0123");
            let (p, _) = run_shard(&src, shard, &opts(threads), None, None).unwrap();
            let name = format!("shard-{index}.part");
            let back = Part::parse(&name, &p.to_text().unwrap()).unwrap();
            assert!(back.header == p.header, "the header reads back as written");
            for (x, y) in back.runs.iter().zip(&p.runs) {
                // Read back, a DAG is over all nodes; merge puts it back on its subset.
                let same = match (&x.outcome, &y.outcome) {
                    (
                        Outcome::Done {
                            dag: a,
                            score: s,
                            undirected: u,
                            ..
                        },
                        Outcome::Done {
                            dag: b,
                            score: t,
                            undirected: v,
                            ..
                        },
                    ) => a.edges() == b.edges() && s.to_bits() == t.to_bits() && u == v,
                    (a, b) => a == b,
                };
                assert!(
                    same && x.index == y.index && x.seed == y.seed,
                    "run {} reads back as written: {:?} vs {:?}",
                    x.index,
                    x.outcome,
                    y.outcome
                );
            }
            assert_eq!(back.runs.len(), p.runs.len());
            (name, back)
        })
        .collect()
}

#[test]
fn merged_parts_give_the_single_machine_matrix_bit_for_bit() {
    let asia = data("asia", 1500, 5);
    let mut cover = spec("hc", Roots::Default, 2, Some(2));
    cover.runs.subsets = Subsets::Cover { size: 4 };
    let cases = [
        (
            "gs-mwst roots x restarts x bootstrap",
            &asia,
            spec("gs-mwst", Roots::All, 2, Some(2)),
        ),
        (
            "pc (undirected edges)",
            &asia,
            spec("pc", Roots::Default, 1, Some(4)),
        ),
        ("hc on covering subsets", &asia, cover),
    ];
    for (what, d, s) in cases {
        let single = run_ensemble(d, &s, &opts(2), None, None).unwrap();
        let runs = single.plan.runs.len();
        for count in [1, 3, runs + 2] {
            let ps = parts(d, &s, count, 1);
            // Any order of the part files.
            let mut rev = ps.clone();
            rev.reverse();
            let merged = merge_parts(&rev).unwrap();
            assert!(merged.complete(), "{what}");
            assert_eq!(merged.finished(), single.finished(), "{what}");
            for w in [Weighting::Uniform, Weighting::Score] {
                for c in [Counting::Dag, Counting::Equivalence] {
                    let a = single.matrix(d.names().to_vec(), w, c).unwrap();
                    let b = merged.matrix(w, c).unwrap();
                    assert_eq!(
                        bits(&a.share),
                        bits(&b.share),
                        "{what}, {count} shards, {w:?} {c:?}"
                    );
                    assert_eq!(a.support, b.support);
                    assert_eq!(a.runs, b.runs);
                }
            }
        }
    }
}

#[test]
fn a_rerun_shard_gives_the_same_bytes_on_any_thread_count() {
    let d = data("asia", 1000, 2);
    let s = spec("k2", Roots::All, 2, None);
    let a = parts(&d, &s, 3, 1);
    let b = parts(&d, &s, 3, 3);
    for ((_, x), (_, y)) in a.iter().zip(&b) {
        assert_eq!(x.to_text().unwrap(), y.to_text().unwrap());
    }
}

#[test]
fn a_missing_shard_names_its_runs() {
    let d = data("asia", 1000, 2);
    let s = spec("k2", Roots::All, 2, None); // 8 roots x 2 restarts = 16 runs
    let mut ps = parts(&d, &s, 5, 1);
    ps.remove(3);
    let m = merge_parts(&ps).unwrap();
    assert!(!m.complete());
    assert_eq!(m.missing_shards, vec![3]);
    // Brute force: the runs i with i mod 5 = 3.
    let expected: Vec<usize> = (0..16).filter(|i| i % 5 == 3).collect();
    assert_eq!(m.missing_runs, expected);
    assert_eq!(m.missing_runs, vec![3, 8, 13]);
    let e = m.missing_error().to_string();
    assert!(e.contains("runs 3, 8, 13 are missing"), "{e}");
    // A partial merge is the matrix of the runs that are there.
    let full = run_ensemble(&d, &s, &opts(1), None, None).unwrap();
    assert_eq!(m.finished(), full.finished() - 3);
}

#[test]
fn a_part_of_another_plan_is_refused_naming_the_difference() {
    let d = data("asia", 1000, 2);
    let s = spec("k2", Roots::All, 1, None);
    let ps = parts(&d, &s, 2, 1);
    // Other settings (seed): the settings and the plan differ.
    let mut s2 = s.clone();
    s2.seed = 10;
    let other = parts(&d, &s2, 2, 1);
    let e = merge_parts(&[ps[0].clone(), other[1].clone()]).unwrap_err();
    // A part-file error naming the part and the header field that differs.
    match &e {
        bnlab::Error::Part { location, .. } => {
            assert_eq!(location.file, "shard-1.part");
            assert_eq!(location.field.as_deref(), Some("fingerprint"));
        }
        e => panic!("not a part-file error: {e:?}"),
    }
    assert_eq!(e.kind(), bnlab::ErrorKind::Format);
    let e = e.to_string();
    assert!(
        e.contains("from another plan than shard-0.part")
            && e.contains("the learner settings differ")
            && e.contains("the run plan differs")
            && !e.contains("data file"),
        "{e}"
    );
    // Other data bytes.
    let src = source(&d, &s, "other");
    let (p, _) = run_shard(&src, Shard { index: 1, count: 2 }, &opts(1), None, None).unwrap();
    let e = merge_parts(&[ps[0].clone(), ("x.part".into(), p)])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the data file differs") && !e.contains("settings"),
        "{e}"
    );
    // Another shard count.
    let three = parts(&d, &s, 3, 1);
    let e = merge_parts(&[ps[0].clone(), three[1].clone()]).unwrap_err();
    assert!(
        matches!(&e, bnlab::Error::Part { location, .. } if location.field.as_deref() == Some("shard")),
        "{e:?}"
    );
    assert!(e.to_string().contains("the shard counts differ"), "{e}");
}

#[test]
fn a_truncated_part_is_reported_with_file_and_line() {
    let d = data("asia", 1000, 2);
    let s = spec("k2", Roots::All, 1, None);
    let ps = parts(&d, &s, 2, 1);
    let text = ps[0].1.to_text().unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cut = lines[..lines.len() - 1].join("\n");
    let e = Part::parse("p.part", &cut).unwrap_err();
    assert!(
        matches!(&e, bnlab::Error::Part { location, .. } if location.file == "p.part"),
        "{e:?}"
    );
    let e = e.to_string();
    assert!(e.starts_with("p.part:") && e.contains("truncated"), "{e}");
    // A run line of another shard.
    let other = ps[1].1.to_text().unwrap();
    let bad = format!("{}\n{}", lines[0], other.lines().nth(1).unwrap());
    let e = Part::parse("p.part", &bad).unwrap_err().to_string();
    assert!(
        e.starts_with("p.part:2") && e.contains("not the next run"),
        "{e}"
    );
}

#[test]
fn shards_parse_and_come_from_the_slurm_variables() {
    assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
    for bad in ["5/5", "1", "a/b", "0/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    let env = |vars: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let s = Shard::from_slurm(env(&[
        ("SLURM_ARRAY_TASK_ID", "7"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "6"),
    ]))
    .unwrap();
    assert_eq!(s, Shard { index: 3, count: 6 });
    // A resubmitted subset (--array=1,3) keeps the shard count of BNLAB_SHARDS.
    let s = Shard::from_slurm(env(&[
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
        ("BNLAB_SHARDS", "4"),
    ]))
    .unwrap();
    assert_eq!(s, Shard { index: 3, count: 4 });
    let e = Shard::from_slurm(env(&[])).unwrap_err().to_string();
    assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
    assert_eq!(Shard { index: 1, count: 3 }.runs(8), vec![1, 4, 7]);
}

fn json_matrix(text: &str) -> &str {
    let a = text.find("\"matrix\":").expect("a matrix");
    let b = text[a..].find("]],").expect("end of the matrix");
    &text[a..a + b + 2]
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

#[test]
fn cli_merge_matches_ensemble_and_names_missing_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = root().join("data/samples/alarm5000.csv");
    let args = |c: &mut std::process::Command| {
        c.arg("--data")
            .arg(&csv)
            .args(["--algo", "hc", "--bootstrap", "5", "--seed", "3"]);
    };
    let mut c = bnlab();
    c.args(["--json", "ensemble"]);
    args(&mut c);
    c.args(["--threshold", "0.3", "-o"]).arg(d.join("one.dot"));
    let single = run_ok(&mut c);
    for k in 0..3 {
        let mut c = bnlab();
        c.arg("ensemble");
        args(&mut c);
        c.args(["--threads", "1", "--shard", &format!("{k}/3"), "--part-out"])
            .arg(d.join(format!("s{k}.part")));
        run_ok(&mut c);
    }
    let parts: Vec<_> = (0..3).map(|k| d.join(format!("s{k}.part"))).collect();
    let merged = run_ok(
        bnlab()
            .args(["--json", "merge", "--threshold", "0.3", "-o"])
            .arg(d.join("merged.dot"))
            .args(&parts),
    );
    assert_eq!(json_matrix(&single), json_matrix(&merged));
    let v: serde_json::Value = serde_json::from_str(&merged).unwrap();
    let s: serde_json::Value = serde_json::from_str(&single).unwrap();
    assert_eq!(v["edges"], s["edges"]);
    assert_eq!(v["runs"], 5);
    assert_eq!(v["partial"], false);
    assert_eq!(
        std::fs::read(d.join("one.dot")).unwrap(),
        std::fs::read(d.join("merged.dot")).unwrap()
    );
    // Shard 1 missing: runs 1 and 4.
    let o = bnlab()
        .arg("merge")
        .args([&parts[0], &parts[2]])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("runs 1, 4 are missing"), "{err}");
    let partial = run_ok(
        bnlab()
            .args(["--json", "merge", "--allow-partial"])
            .args([&parts[0], &parts[2]]),
    );
    let v: serde_json::Value = serde_json::from_str(&partial).unwrap();
    assert_eq!(v["partial"], true);
    assert_eq!(v["shards"]["missing_runs"], serde_json::json!([1, 4]));
    assert_eq!(v["finished"], 3);
}

/// Runs a generated sbatch script with bash as SLURM would, with the array variables set.
fn run_script(script: &Path, task: Option<usize>, count: usize) {
    let mut c = std::process::Command::new("bash");
    c.arg(script);
    if let Some(k) = task {
        c.env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_COUNT", count.to_string());
    }
    run_ok(&mut c);
}

#[test]
fn slurm_scripts_run_by_hand_give_the_single_machine_result() {
    let dir = tempfile::tempdir().unwrap();
    let jd = dir.path().join("job");
    let csv = root().join("data/samples/alarm5000.csv");
    let common = [
        "--algo",
        "tabu",
        "--bootstrap",
        "3",
        "--restarts",
        "2",
        "--seed",
        "5",
    ];
    let single = run_ok(
        bnlab()
            .args(["--json", "ensemble", "--data"])
            .arg(&csv)
            .args(common)
            .args(["--threshold", "auto"]),
    );
    run_ok(
        bnlab()
            .arg("slurm")
            .args(common)
            .arg("--data")
            .arg(&csv)
            .args(["--shards", "4", "--time", "1:00:00", "--mem", "2G", "--dir"])
            .arg(&jd)
            .args(["--threshold", "auto"]),
    );
    let script = std::fs::read_to_string(jd.join("ensemble.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3\n"), "{script}");
    assert!(script.contains("#SBATCH --time=1:00:00\n") && script.contains("#SBATCH --mem=2G\n"));
    assert!(script.contains("--shard auto --part-out"), "{script}");
    let submit = std::fs::read_to_string(jd.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:"), "{submit}");
    // Shards 0, 1 and 3 only: status and merge name shard 2.
    for k in [0, 1, 3] {
        run_script(&jd.join("ensemble.sbatch"), Some(k), 4);
    }
    let st = run_ok(bnlab().arg("merge").arg("--status").arg(&jd));
    assert!(
        st.contains("shard 2: missing") && st.contains("shard 3: done"),
        "{st}"
    );
    let o = bnlab().arg("merge").arg("--dir").arg(&jd).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("runs 2 are missing"), "{err}");
    run_script(&jd.join("ensemble.sbatch"), Some(2), 4);
    run_script(&jd.join("merge.sbatch"), None, 4);
    let merged = std::fs::read_to_string(jd.join("result.json")).unwrap();
    assert_eq!(json_matrix(&single), json_matrix(&merged));
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&single).unwrap(),
        serde_json::from_str(&merged).unwrap(),
    );
    assert_eq!(a["edges"], b["edges"]);
    assert_eq!(a["threshold"], b["threshold"]);
}

#[test]
fn a_session_learns_as_shards_merges_and_replays() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for sub in ["sessions", "data/samples", "data/networks"] {
        std::fs::create_dir_all(d.join(sub)).unwrap();
    }
    for f in [
        "sessions/alarm.ron",
        "data/samples/alarm5000.csv",
        "data/networks/alarm.bif",
    ] {
        std::fs::copy(root().join(f), d.join(f)).unwrap();
    }
    let sess = d.join("sessions/alarm.ron");
    // Forget the stored results: the merge must write them, as one machine computes them.
    let mut s = bnlab::session::load(&sess).unwrap();
    s.results = None;
    bnlab::session::save(&s, &sess).unwrap();
    let stored = bnlab::session::compute::compute_all(
        &s,
        &d.join("sessions"),
        &RunOptions::default(),
        None,
        None,
    )
    .unwrap()
    .results;
    for k in 0..2 {
        run_ok(
            bnlab()
                .arg("replay")
                .arg(&sess)
                .args(["--threads", "1", "--shard", &format!("{k}/2"), "--part-out"])
                .arg(d.join(format!("p{k}.part"))),
        );
    }
    run_ok(
        bnlab()
            .args(["merge", "--session"])
            .arg(&sess)
            .arg(d.join("p0.part"))
            .arg(d.join("p1.part")),
    );
    let merged = bnlab::session::load(&sess).unwrap();
    let r = merged.results.as_ref().unwrap();
    assert!(bnlab::session::replay::differences(&stored, r).is_empty());
    let o = bnlab()
        .arg("replay")
        .arg(&sess)
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    // Changed settings since the shards ran: refused, naming what changed.
    let mut s = merged.clone();
    s.seed += 1;
    bnlab::session::save(&s, &sess).unwrap();
    let o = bnlab()
        .args(["merge", "--session"])
        .arg(&sess)
        .arg(d.join("p0.part"))
        .arg(d.join("p1.part"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("another plan than the session") && err.contains("settings differ"),
        "{err}"
    );
    // A partial merge records which runs it holds (shard 0 of 2: the even ones), and replay
    // recomputes exactly those, so the session still passes the check.
    bnlab::session::save(&merged, &sess).unwrap();
    run_ok(
        bnlab()
            .args(["merge", "--allow-partial", "--session"])
            .arg(&sess)
            .arg(d.join("p0.part")),
    );
    let part = bnlab::session::load(&sess).unwrap();
    let r = part.results.as_ref().unwrap();
    let planned = r.runs.0;
    let even: Vec<usize> = (0..planned).step_by(2).collect();
    assert_eq!(r.runs, (planned, even.len()));
    assert_eq!(r.finished_runs.as_ref().unwrap().indices(), even);
    let o = bnlab()
        .arg("replay")
        .arg(&sess)
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
}

/// `run_to_file` (what `ensemble --shard` and `replay --shard` call) keeps the progress file
/// while the shard runs, a first line with the shard and its run count, then `{"i": run}`
/// for each ended run before that run's event goes on; then it writes the part (the bytes
/// `run_shard` gives), its timing sidecar, and removes the progress file.
#[test]
fn a_shard_written_to_file_keeps_its_progress_file_until_the_part_is_there() {
    use bnlab::ensemble::Event;
    use bnlab::shard::part::{partial_path, times_path};
    let d = data("asia", 500, 5);
    let s = spec("hc", Roots::Default, 1, Some(5));
    let src = source(&d, &s, "0123");
    let shard = Shard { index: 1, count: 2 };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("parts").join("shard-1.part");
    let partial = partial_path(&out);
    let (tx, rx) = std::sync::mpsc::channel::<Event>();
    let mut seen = Vec::new();
    let written = std::thread::scope(|scope| {
        let job = scope.spawn(|| bnlab::shard::run_to_file(&src, shard, &out, &opts(1), Some(tx)));
        for e in rx {
            if let Event::Finished { run, .. } = e {
                let text = std::fs::read_to_string(&partial).unwrap();
                let mut lines = text.lines();
                let head: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
                assert_eq!(head["shard"], serde_json::json!({"index": 1, "count": 2}));
                assert_eq!(head["runs"], 2, "runs 1 and 3 of the 5");
                assert!(lines.any(|l| l == format!("{{\"i\":{run}}}")), "{text}");
                seen.push(run);
            }
        }
        job.join().unwrap()
    });
    let (part, _) = written.unwrap();
    seen.sort_unstable();
    assert_eq!(seen, [1, 3]);
    assert!(!partial.exists(), "the progress file is removed");
    assert!(times_path(&out).exists());
    let (same, _) = run_shard(&src, shard, &opts(2), None, None).unwrap();
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        same.to_text().unwrap()
    );
    assert_eq!(Part::read(&out).unwrap().header, part.header);
}
