//! Sessions: the example sessions replay with `--check`, commands, history, RON io and bad input.

use std::path::{Path, PathBuf};

use bnlab::ensemble::RunOptions;
use bnlab::session::commands::{apply, Command};
use bnlab::session::model::Threshold;
use bnlab::session::{self, compute, replay};

use crate::common::{bnlab, root};

fn sessions() -> Vec<PathBuf> {
    ["grasp", "car", "incinerator", "alarm", "clg_tiny", "car_cv"]
        .iter()
        .map(|n| root().join("sessions").join(format!("{n}.ron")))
        .collect()
}

/// Copies a session into a temp folder, with its data paths made absolute.
fn copy_session(name: &str, dir: &Path) -> PathBuf {
    let src = root().join("sessions").join(format!("{name}.ron"));
    let text = std::fs::read_to_string(&src).unwrap();
    let data = root().join("data");
    let text = text.replace("\"../data/", &format!("\"{}/", data.display()));
    let dst = dir.join(format!("{name}.ron"));
    std::fs::write(&dst, text).unwrap();
    dst
}

#[test]
fn every_example_session_replays_with_check() {
    for s in sessions() {
        let out = bnlab()
            .arg("replay")
            .arg(&s)
            .arg("--check")
            .arg("--json")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{}: {stdout} {}",
            s.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
        assert_eq!(v["matches"], true, "{}", s.display());
    }
}

#[test]
fn replay_results_do_not_depend_on_threads() {
    let s = session::load(&root().join("sessions/car.ron")).unwrap();
    let base = root().join("sessions");
    let one = compute::compute_all(
        &s,
        &base,
        &RunOptions {
            threads: 1,
            ..Default::default()
        },
        None,
        None,
    )
    .unwrap();
    let two = compute::compute_all(
        &s,
        &base,
        &RunOptions {
            threads: 2,
            ..Default::default()
        },
        None,
        None,
    )
    .unwrap();
    assert!(replay::differences(&one.results, &two.results).is_empty());
    assert_eq!(one.results, two.results);
    // And they equal the stored results, with their comparison against the truth.
    assert!(replay::differences(s.results.as_ref().unwrap(), &one.results).is_empty());
    assert!(one.results.shd.is_some());
}

#[test]
fn save_then_load_is_identity_and_keeps_a_backup() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("grasp", dir.path());
    let s = session::load(&p).unwrap();
    session::save(&s, &p).unwrap();
    let back = session::load(&p).unwrap();
    assert_eq!(s, back);
    assert!(session::io::backup_path(&p).exists());
    // Header comments survive a save.
    assert!(std::fs::read_to_string(&p)
        .unwrap()
        .starts_with("// The default session"));
}

#[test]
fn commands_change_settings_invalidate_results_and_log_history() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("car", dir.path());
    let mut s = session::load(&p).unwrap();
    let before = s.history.len();
    apply(
        &mut s,
        Command::SetThreshold(Threshold::Value(0.9)),
        "2026-12-14T00:00:00Z",
    )
    .unwrap();
    assert_eq!(s.edges.threshold, Threshold::Value(0.9));
    let r = s.results.as_ref().unwrap();
    assert!(
        r.edge_matrix.is_some(),
        "a threshold change keeps the matrix"
    );
    assert!(r.dag.is_empty(), "but drops the DAG");
    apply(
        &mut s,
        Command::ForceEdge("Fuel".into(), "Gauge".into()),
        "t1",
    )
    .unwrap();
    apply(
        &mut s,
        Command::ForbidEdge("Fuel".into(), "Gauge".into()),
        "t2",
    )
    .unwrap();
    assert!(s.edges.forced.is_empty() && s.edges.forbidden.len() == 1);
    apply(
        &mut s,
        Command::ClearEdge("Fuel".into(), "Gauge".into()),
        "t3",
    )
    .unwrap();
    assert!(s.edges.forbidden.is_empty());
    assert_eq!(s.history.len(), before + 4);
    assert_eq!(s.history.last().unwrap().time, "t3");
    // Bad commands leave the session unchanged.
    let snapshot = s.clone();
    assert!(apply(&mut s, Command::SetThreshold(Threshold::Value(1.5)), "t").is_err());
    assert!(apply(
        &mut s,
        Command::ForceEdge("Fuel".into(), "Nope".into()),
        "t"
    )
    .is_err());
    assert!(apply(
        &mut s,
        Command::ForceEdge("Fuel".into(), "Fuel".into()),
        "t"
    )
    .is_err());
    assert_eq!(s, snapshot);
    // Recomputing the threshold stage after the edits gives the stored DAG back.
    let base = dir.path();
    let loaded = compute::load_data(&s, base).unwrap();
    let prepared = compute::prepare_stage(&s, dir.path(), &loaded.table).unwrap();
    let m = s.results.as_ref().unwrap().edge_matrix.clone().unwrap();
    apply(&mut s, Command::SetThreshold(Threshold::Value(0.75)), "t4").unwrap();
    let th = compute::threshold_stage(&s, &prepared.prep.data, &m, None).unwrap();
    let names = prepared.prep.data.names();
    let mut got: Vec<(String, String)> = th
        .dag
        .edges()
        .iter()
        .map(|&(a, b)| (names[a].clone(), names[b].clone()))
        .collect();
    got.sort();
    // The DAG stored in the file, before the edits.
    let mut stored = session::load(&p).unwrap().results.unwrap().dag;
    stored.sort();
    assert!(!stored.is_empty());
    assert_eq!(got, stored);
}

fn error_of(name: &str, text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    let out = bnlab()
        .arg("replay")
        .arg(&p)
        .arg("--check")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

fn car_text() -> String {
    std::fs::read_to_string(root().join("sessions/car.ron"))
        .unwrap()
        .replace(
            "\"../data/",
            &format!("\"{}/", root().join("data").display()),
        )
}

#[test]
fn bad_sessions_give_clear_errors() {
    let car = car_text();
    // Unknown field: named with line and column.
    let e = error_of(
        "unknown.ron",
        &car.replacen("    seed: 6,", "    seed: 6,\n    colour: 3,", 1),
    );
    assert!(e.contains("unknown.ron:") && e.contains("colour"), "{e}");
    // Wrong type.
    let e = error_of(
        "type.ron",
        &car.replacen("    seed: 6,", "    seed: \"six\",", 1),
    );
    let line = car.lines().position(|l| l.contains("seed: 6")).unwrap() + 1;
    assert!(e.contains(&format!("type.ron:{line}:")), "{e}");
    // Newer version.
    let e = error_of("newer.ron", &car.replacen("version: 2,", "version: 99,", 1));
    assert!(e.contains("version 99 is newer"), "{e}");
    // Missing data file.
    let e = error_of("missing.ron", &car.replacen("car6000.csv", "nope.csv", 1));
    assert!(
        e.contains("nope.csv") && e.contains("does not exist"),
        "{e}"
    );
    // Changed data hash: a warning, and --check refuses.
    let e = error_of(
        "hash.ron",
        &car.replacen("sha256: Some(\"e3", "sha256: Some(\"00", 1),
    );
    assert!(e.contains("changed since the session was saved"), "{e}");
    // A node not in the data.
    let e = error_of(
        "node.ron",
        &car.replacen("name: \"Gauge\"", "name: \"Gauges\"", 1),
    );
    assert!(e.contains("Gauges"), "{e}");
    // Forced arcs that form a cycle.
    let cyc = car.replacen(
        "forced: [],",
        "forced: [(\"Fuel\", \"Gauge\"), (\"Gauge\", \"Fuel\")],",
        1,
    );
    assert_ne!(cyc, car);
    let e = error_of("cycle.ron", &cyc);
    assert!(e.contains("cycle") && e.contains("Gauge -> Fuel"), "{e}");
    // Threshold outside [0, 1].
    let e = error_of(
        "thr.ron",
        &car.replacen("threshold: Value(0.75)", "threshold: Value(1.5)", 1),
    );
    assert!(
        e.contains("threshold 1.5") && e.contains("in [0, 1]"),
        "{e}"
    );
    // Truncated file.
    let e = error_of("trunc.ron", &car[..car.len() / 2]);
    assert!(e.contains("trunc.ron:"), "{e}");
    // Binary garbage.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bin.ron");
    std::fs::write(&p, [0xff, 0xfe, 0x00, 0x13, 0x80]).unwrap();
    let out = bnlab().arg("replay").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn interrupted_save_keeps_the_old_session_intact() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("car", dir.path());
    let original = std::fs::read(&p).unwrap();
    // A save that fails between writing the temp file and the rename: the old file stays.
    let r = bnlab::io_util::write_atomic(&p, |f| {
        use std::io::Write;
        f.write_all(b"Session(version: 1, name: \"trunc").unwrap();
        Err(bnlab::Error::internal("interrupted"))
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&p).unwrap(), original);
    assert!(session::load(&p).is_ok());
    // No temp file is left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["car.ron".to_string()]);
}

#[test]
fn replay_update_rewrites_results_and_check_then_passes() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("incinerator", dir.path());
    // Change a setting so the stored results are stale.
    let text = std::fs::read_to_string(&p).unwrap().replacen(
        "threshold: Value(0.75)",
        "threshold: Value(0.5)",
        1,
    );
    std::fs::write(&p, text).unwrap();
    let out = bnlab()
        .arg("replay")
        .arg(&p)
        .arg("--check")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("threshold"));
    let out = bnlab()
        .arg("replay")
        .arg(&p)
        .arg("--update")
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = bnlab()
        .arg("replay")
        .arg(&p)
        .arg("--check")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(session::io::backup_path(&p).exists());
}

/// `edges.presence` selects the threshold rule. Version 2 files default to the undirected
/// rule and do not write it; version 1 files, whose default was the directed rule, are
/// migrated on read (and keep meaning `Directed` when saved again).
#[test]
fn presence_field_selects_the_threshold_rule() {
    use bnlab::ensemble::{EdgeMatrix, Presence};
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("car.ron");
    // sessions/car.ron (version 2) says nothing: the undirected rule, not written back.
    assert!(!car_text().contains("presence:"));
    std::fs::write(&p, car_text()).unwrap();
    let mut s = session::load(&p).unwrap();
    assert_eq!(s.edges.presence, Presence::Undirected);
    session::save(&s, &p).unwrap();
    assert!(!std::fs::read_to_string(&p).unwrap().contains("presence:"));
    // The same text as version 1 means the directed rule, written out on save.
    let v1 = car_text().replacen("    version: 2,", "    version: 1,", 1);
    std::fs::write(&p, &v1).unwrap();
    s = session::load(&p).unwrap();
    assert_eq!(s.edges.presence, Presence::Directed);
    assert_eq!(s.version, session::VERSION);
    // Version 1's GsMwst was the pruned-forest start.
    match &s.learning.as_ref().unwrap().runs.algo {
        bnlab::learn::Algo::GsMwst(p) => assert!(p.forest),
        other => panic!("{other:?}"),
    }
    session::save(&s, &p).unwrap();
    let saved = std::fs::read_to_string(&p).unwrap();
    assert!(saved.contains("presence: Directed"), "{saved}");
    assert!(saved.contains("version: 2"));
    // A version 1 file that said Undirected keeps it.
    let v1u = v1.replacen(
        "        forced:",
        "        presence: Undirected,\n        forced:",
        1,
    );
    std::fs::write(&p, &v1u).unwrap();
    assert_eq!(
        session::load(&p).unwrap().edges.presence,
        Presence::Undirected
    );
    s.edges.presence = Presence::Undirected;

    // A matrix whose BatteryAge-Battery arc is in every run but oriented 2:1.
    let loaded = compute::load_data(&s, dir.path()).unwrap();
    let prepared = compute::prepare_stage(&s, dir.path(), &loaded.table).unwrap();
    let data = &prepared.prep.data;
    let n = data.n();
    let mut share = vec![vec![0.0; n]; n];
    share[0][1] = 2.0 / 3.0;
    share[1][0] = 1.0 / 3.0;
    share[1][3] = 0.9;
    let m = EdgeMatrix {
        names: data.names().to_vec(),
        share,
        support: vec![vec![3; n]; n],
        runs: 3,
    };
    let u = compute::threshold_stage(&s, data, &m, None).unwrap();
    assert_eq!(u.dag.edges(), vec![(0, 1), (1, 3)]);
    s.edges.presence = Presence::Directed;
    let d = compute::threshold_stage(&s, data, &m, None).unwrap();
    assert_eq!(d.dag.edges(), vec![(1, 3)]);
}

#[test]
fn json_silences_progress_and_logs_get_no_carriage_returns() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("car", dir.path());
    let out = bnlab()
        .args(["replay", "--check", "--json"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "",
        "--json: no progress"
    );
    // Without --json and with stderr not a terminal (a pipe here): plain lines, no `\r`,
    // at most one every few seconds plus the final count.
    let t = std::time::Instant::now();
    let out = bnlab()
        .args(["replay", "--check"])
        .arg(&p)
        .output()
        .unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains('\r'), "{err:?}");
    let s = session::load(&p).unwrap();
    let (planned, _) = s.results.as_ref().unwrap().runs;
    let counts = err.lines().filter(|l| l.ends_with(" runs")).count();
    assert!(
        counts >= 1 && counts as f64 <= 1.0 + secs / 5.0 + 1.0,
        "{counts} lines in {secs} s: {err}"
    );
    assert!(
        err.contains(&format!("{}: {planned}/{planned} runs\n", s.name)),
        "{err}"
    );
}

/// A misspelt learner parameter inside `algo:` is an error naming the field and its line,
/// not a default silently used instead.
#[test]
fn a_misspelt_learner_parameter_is_an_error_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("car", dir.path());
    let text = std::fs::read_to_string(&p).unwrap();
    let line = text
        .lines()
        .position(|l| l.trim() == "perturb: 0,")
        .expect("car.ron's gs-mwst parameters")
        + 1;
    std::fs::write(&p, text.replacen("perturb: 0,", "perturbs: 0,", 1)).unwrap();
    let e = session::load(&p).unwrap_err();
    assert_eq!(e.kind(), bnlab::ErrorKind::Parse, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("perturbs"), "{msg}");
    assert!(msg.contains(&format!("car.ron:{line}:")), "{msg}");
}

/// car.ron's learner block (its GS+MWST parameters), which the learner tests replace.
const CAR_LEARNER: &str = "algo: GsMwst((\n            root: None,\n            restarts: 0,\n            perturb: 0,\n            forest: false,\n        )),";

/// car.ron copied into `dir`, and its text with the roots set to `Default` (so that any
/// learner may take its place); the block [`CAR_LEARNER`] is checked to be there.
fn car_with_learner_block(dir: &Path) -> (PathBuf, String) {
    let p = copy_session("car", dir);
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains(CAR_LEARNER), "car.ron's learner block");
    (p, text.replace("roots: All,", "roots: Default,"))
}

/// PC's collider rule is the `colliders:` field of its parameters: each of the three values
/// loads, and a session written before the field existed keeps loading with the default
/// (the majority rule), as does one that leaves PC's parameters out altogether.
#[test]
fn pc_colliders_load_from_a_session_and_default_to_majority() {
    use bnlab::learn::pc::{Colliders, PcParams};
    use bnlab::learn::Algo;
    let dir = tempfile::tempdir().unwrap();
    let (_, text) = car_with_learner_block(dir.path());
    let gs = CAR_LEARNER;
    let cases = [
        (
            "Pc((alpha: 0.01, colliders: Sepset))",
            Colliders::Sepset,
            0.01,
        ),
        (
            "Pc((colliders: Conservative))",
            Colliders::Conservative,
            0.05,
        ),
        (
            "Pc((colliders: Majority, max_cond: Some(2)))",
            Colliders::Majority,
            0.05,
        ),
        // Older sessions: no `colliders:` field, or no parameters at all.
        (
            "Pc((alpha: 0.02, max_cond: None, inconclusive_zero_df: true))",
            Colliders::Majority,
            0.02,
        ),
        ("Pc(())", Colliders::Majority, 0.05),
    ];
    for (algo, colliders, alpha) in cases {
        let s = session::parse("car.ron", &text.replace(gs, &format!("algo: {algo},"))).unwrap();
        match &s.learning.as_ref().unwrap().runs.algo {
            Algo::Pc(PcParams {
                colliders: c,
                alpha: a,
                ..
            }) => assert_eq!((*c, *a), (colliders, alpha), "{algo}"),
            other => panic!("{algo}: {other:?}"),
        }
    }
    // A value that is not a rule is an error at its line.
    let bad = text.replace(gs, "algo: Pc((colliders: Standard)),");
    let e = session::parse("car.ron", &bad).unwrap_err();
    assert_eq!(e.kind(), bnlab::ErrorKind::Parse, "{e}");
    assert!(e.to_string().contains("car.ron:"), "{e}");
}

/// A session learns with BOSS like with any learner: its parameters load from RON (left-out
/// ones default), a misspelt one is an error at its line, and the session replays.
#[test]
fn a_boss_session_loads_learns_and_replays() {
    use bnlab::learn::boss::BossParams;
    use bnlab::learn::Algo;
    let dir = tempfile::tempdir().unwrap();
    let (p, text) = car_with_learner_block(dir.path());
    let gs = CAR_LEARNER;
    for (algo, want) in [
        (
            "Boss((starts: 2, bes: false))",
            BossParams {
                starts: 2,
                bes: false,
            },
        ),
        ("Boss(())", BossParams::default()),
    ] {
        let s = session::parse("car.ron", &text.replace(gs, &format!("algo: {algo},"))).unwrap();
        assert_eq!(
            s.learning.as_ref().unwrap().runs.algo,
            Algo::Boss(want),
            "{algo}"
        );
    }
    let bad = text.replace(gs, "algo: Boss((start: 2)),");
    let e = session::parse("car.ron", &bad).unwrap_err();
    assert_eq!(e.kind(), bnlab::ErrorKind::Parse, "{e}");
    assert!(e.to_string().contains("start"), "{e}");
    // Learn with it (five runs), save, and replay: the recomputed results match.
    let boss =
        text.replace(gs, "algo: Boss((starts: 2)),")
            .replacen("restarts: 1,", "restarts: 5,", 1);
    std::fs::write(&p, &boss).unwrap();
    let o = bnlab()
        .args(["replay", "--update"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = session::load(&p).unwrap();
    // car.ron learns on the thesis's three covering subsets of 8 nodes: 3 × 5 runs.
    assert_eq!(s.results.as_ref().unwrap().runs, (15, 15));
    let o = bnlab()
        .args(["replay", "--check"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Hill climbing's escape and old sessions: a session saved before `HcParams::escape`
/// existed (sessions/alarm.ron, `Hc((start: None, max_iter: None))`) loads with the escape
/// off, so it replays as it was learnt (every_example_session_replays_with_check replays it
/// bit for bit; with the escape on its recomputed DAG differs), and saving writes the field
/// out (`escape: false`); a new hc learner (by name, as the CLI and the TUI make it) has
/// the escape on and writes `escape: true`, which loads back as on.
#[test]
fn hc_sessions_without_the_escape_field_replay_the_plain_climb() {
    use bnlab::learn::hill_climb::HcParams;
    use bnlab::learn::Algo;
    let old = session::load(&root().join("sessions/alarm.ron")).unwrap();
    let text = std::fs::read_to_string(root().join("sessions/alarm.ron")).unwrap();
    assert!(
        text.contains("algo: Hc((") && !text.contains("escape"),
        "alarm.ron's old Hc block"
    );
    let plain = Algo::Hc(HcParams {
        escape: false,
        ..HcParams::default()
    });
    assert_eq!(old.learning.as_ref().unwrap().runs.algo, plain);
    let written = bnlab::session::io::to_ron(&old).unwrap();
    assert!(written.contains("escape: false"), "{written}");
    assert_eq!(session::parse("alarm.ron", &written).unwrap(), old);
    // New learners: on, written explicitly, read back on.
    let new = Algo::from_name("hc").unwrap();
    assert_eq!(new, Algo::Hc(HcParams::default()));
    assert!(HcParams::default().escape);
    let mut s = old.clone();
    s.learning.as_mut().unwrap().runs.algo = new.clone();
    let written = bnlab::session::io::to_ron(&s).unwrap();
    assert!(written.contains("escape: true"), "{written}");
    assert_eq!(
        session::parse("alarm.ron", &written)
            .unwrap()
            .learning
            .unwrap()
            .runs
            .algo,
        new
    );
    // An old session replayed with --update is written with the field, and checks.
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("alarm", dir.path());
    let o = bnlab()
        .args(["replay", "--update"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let updated = std::fs::read_to_string(&p).unwrap();
    assert!(updated.contains("escape: false"), "{updated}");
    let (a, b) = (
        session::load(&p).unwrap().results.unwrap(),
        old.results.unwrap(),
    );
    assert_eq!(
        (&a.dag, a.score, &a.edge_matrix),
        (&b.dag, b.score, &b.edge_matrix)
    );
}

/// A failed `replay --check --json` prints exactly one JSON document (the result, carrying
/// the error), and its differences name plain values (`stored 33 but recomputed 8`), never
/// Rust's debug text (`Some(33)`, quoted strings, tuples of names).
#[test]
fn a_failed_check_prints_one_json_document_with_plain_values() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("car", dir.path());
    let text = std::fs::read_to_string(&p).unwrap();
    let stored = session::load(&p).unwrap().results.unwrap();
    let shd = stored.shd.unwrap();
    assert!(text.contains(&format!("shd: Some({shd}),")));
    assert!(text.contains("(\"Battery\", \"BatteryAge\"),"));
    assert!(text.contains("counts: [1673, 4327]"));
    let text = text
        .replacen(
            &format!("shd: Some({shd}),"),
            &format!("shd: Some({}),", shd + 25),
            1,
        )
        .replacen(
            "(\"Battery\", \"BatteryAge\"),",
            "(\"BatteryAge\", \"Battery\"),",
            1,
        )
        .replacen("counts: [1673, 4327]", "counts: [1673, 4326]", 1);
    std::fs::write(&p, text).unwrap();
    let out = bnlab()
        .args(["replay", p.to_str().unwrap(), "--check", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "one document: {stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["matches"], false);
    let error = v["error"].as_str().unwrap();
    assert!(error.contains("3 difference(s)"), "{error}");
    // The error also goes to stderr, as every error does.
    assert!(String::from_utf8_lossy(&out.stderr).contains(error));
    let diffs: Vec<&str> = v["differences"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap())
        .collect();
    let arcs = stored.dag.len();
    assert_eq!(
        diffs,
        [
            "prepared nodes: 1 differ, e.g. Gauge: stored 1 dims, states [empty, full], \
             counts [1673, 4326] but recomputed 1 dims, states [empty, full], counts [1673, 4327]"
                .to_string(),
            format!(
                "DAG arcs: {arcs} stored, {arcs} recomputed; only stored: BatteryAge -> Battery; \
                 only recomputed: Battery -> BatteryAge"
            ),
            format!("SHD: stored {} but recomputed {shd}", shd + 25),
        ]
    );
    // The text output lists the same lines.
    let out = bnlab()
        .args(["replay", p.to_str().unwrap(), "--check"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8(out.stdout).unwrap();
    for d in &diffs {
        assert!(stdout.contains(d), "{stdout}");
    }
    // Without a stored SHD the message says `none`.
    let s = session::load(&p).unwrap();
    let mut a = s.results.clone().unwrap();
    let mut b = a.clone();
    a.shd = None;
    b.shd = Some(4);
    assert_eq!(
        replay::differences(&a, &b),
        ["SHD: stored none but recomputed 4"]
    );
}

/// Older session files marked a stale fit with `model.stale: true`; they read with the one
/// stale marker of the results (`stale: Some(Fit)`) and replay as before.
#[test]
fn an_old_stale_model_flag_becomes_the_results_stale_marker() {
    let dir = tempfile::tempdir().unwrap();
    let p = copy_session("car", dir.path());
    let text = std::fs::read_to_string(&p).unwrap().replacen(
        "model: None,",
        "model: Some((prior: BDeu(ess: 1.0), stale: true)),",
        1,
    );
    let s = session::parse("old.ron", &text).unwrap();
    assert!(!s.model.as_ref().unwrap().stale);
    let r = s.results.as_ref().unwrap();
    assert_eq!(r.stale, Some(bnlab::session::model::Stage::Fit));
    let checked = replay::check(&s, dir.path(), &RunOptions::default(), None).unwrap();
    assert!(checked.matches(), "{:?}", checked.differences);
    assert!(checked.computed.results.parameters.is_none(), "no fit");
    // Saved again, the old flag is gone and the marker is written.
    session::save(&s, &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(!text.contains("stale: true"), "{text}");
    assert!(text.contains("stale: Some(Fit)"), "{text}");
}
