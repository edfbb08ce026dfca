//! Reliability, third round (issue 29): a closed stdout is a quiet exit, huge graphs are
//! refused or listed instead of overflowing the layout's stack, per-pair tables are bounded,
//! budgets that cannot finish are refused, and the leftovers of §4.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use crate::common::{bnlab, network_path, root};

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

fn sample_csv(dir: &Path, net: &str, rows: usize) -> PathBuf {
    let p = dir.join(format!("{net}.csv"));
    let o = bnlab()
        .arg("sample")
        .arg(network_path(net))
        .args(["-n", &rows.to_string(), "--seed", "3", "-o"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    p
}

/// Runs `c` with a stdout whose reader is gone before the command writes (as when `head`
/// has its line and exits); returns the output (stderr only) of the child.
fn with_closed_stdout(mut c: Command) -> Output {
    // The pipe's read end is closed before the child starts, so its first write fails
    // whatever the scheduling (closing it after the spawn raced with small outputs under
    // load: the child could write into the pipe's buffer first and exit 0).
    #[cfg(unix)]
    {
        use std::os::fd::FromRawFd;
        let mut fds = [0; 2];
        // SAFETY: `fds` has room for the two descriptors pipe(2) writes.
        assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
        // SAFETY: both descriptors are ours; the read end is closed once, the write end is
        // owned by the `File` handed to the child.
        unsafe { libc::close(fds[0]) };
        let write_end = unsafe { std::fs::File::from_raw_fd(fds[1]) };
        c.stdout(Stdio::from(write_end));
    }
    c.stdin(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

/// A closed pipe ends the command as it ends `cat` or `grep`: killed by SIGPIPE (the shell
/// reports 141), nothing on stderr, no panic.
#[cfg(unix)]
fn assert_quiet_pipe_exit(what: &str, o: &Output) {
    use std::os::unix::process::ExitStatusExt;
    let err = stderr(o);
    assert!(!err.contains("panicked"), "{what}: {err}");
    assert_eq!(o.status.signal(), Some(13), "{what}: {:?} {err}", o.status);
    assert!(
        !err.contains("error") && !err.contains("Broken pipe"),
        "{what}: {err}"
    );
}

/// Every text command (and `--json`), its name and arguments, with its inputs in `dir`.
fn text_commands(dir: &tempfile::TempDir) -> Vec<(&'static str, Vec<String>)> {
    let asia = network_path("asia");
    let alarm = network_path("alarm");
    let csv = sample_csv(dir.path(), "asia", 300);
    let session = dir.path().join("car.ron");
    std::fs::write(
        &session,
        std::fs::read_to_string(root().join("sessions/car.ron"))
            .unwrap()
            .replace("\"../data/", &format!("\"{}/data/", root().display())),
    )
    .unwrap();
    let s = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let p = |x: &Path| x.display().to_string();
    let mut cases: Vec<(&str, Vec<String>)> = vec![
        ("show", vec!["show".into(), p(&alarm)]),
        (
            "score",
            [
                s(&["score", "--data"]),
                vec![p(&csv)],
                s(&["--network"]),
                vec![p(&asia)],
            ]
            .concat(),
        ),
        ("learn", [s(&["learn", "--data"]), vec![p(&csv)]].concat()),
        (
            "infer",
            [
                s(&["infer", "--network"]),
                vec![p(&asia)],
                s(&["--query", "lung", "--evidence", "smoke=yes"]),
            ]
            .concat(),
        ),
        (
            "ensemble",
            [
                s(&["ensemble", "--bootstrap", "3", "--data"]),
                vec![p(&csv)],
            ]
            .concat(),
        ),
        (
            "evaluate",
            [
                s(&["evaluate", "--network"]),
                vec![p(&asia)],
                s(&["--data"]),
                vec![p(&csv)],
                s(&["--target", "either"]),
            ]
            .concat(),
        ),
        ("replay", vec!["replay".into(), p(&session)]),
        (
            "fit",
            [
                s(&["fit", "--data"]),
                vec![p(&csv)],
                s(&["--network"]),
                vec![p(&asia), "-o".into(), p(&dir.path().join("f.bif"))],
            ]
            .concat(),
        ),
        ("compare", vec!["compare".into(), p(&asia), p(&asia)]),
        ("show --svg", vec!["show".into(), p(&alarm), "--svg".into()]),
        (
            "report",
            vec![
                "report".into(),
                p(&session),
                "-o".into(),
                p(&dir.path().join("r.html")),
                "--no-check".into(),
            ],
        ),
    ];
    let json: Vec<(&str, Vec<String>)> = cases
        .iter()
        .filter(|(w, _)| *w != "show --svg")
        .map(|(w, a)| (*w, [a.clone(), vec!["--json".into()]].concat()))
        .collect();
    cases.extend(json);
    cases
}

/// Every text command (and `--json`) with a reader that goes away.
#[cfg(unix)]
#[test]
fn every_text_command_exits_quietly_on_a_closed_stdout() {
    let dir = tempfile::tempdir().unwrap();
    for (what, args) in &text_commands(&dir) {
        let mut c = bnlab();
        c.args(args);
        let o = with_closed_stdout(c);
        assert_quiet_pipe_exit(&format!("{what} {}", args.join(" ")), &o);
    }
}

/// Every text command with stdout on a full disk: a character device like `/dev/full`
/// (made with `mknod` inside the test's folder; skipped where mknod is not allowed) makes
/// every write fail with ENOSPC. Each command ends with a clean error naming stdout, status
/// 1, no panic (`println!` panicked here with status 101).
#[cfg(unix)]
#[test]
fn every_text_command_reports_a_full_disk_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    let made = Command::new("mknod")
        .arg(&full)
        .args(["c", "1", "7"])
        .status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("mknod is not allowed here: skipped");
        return;
    }
    for (what, args) in &text_commands(&dir) {
        let out = std::fs::OpenOptions::new().write(true).open(&full).unwrap();
        let o = bnlab()
            .args(args)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&o);
        let what = format!("{what} {}", args.join(" "));
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert_eq!(o.status.code(), Some(1), "{what}: {err}");
        assert!(err.contains("stdout"), "{what}: {err}");
    }
}

/// `show` of a 25 000-node chain (which overflowed dagre's recursive search, SIGABRT): the
/// list view under a message naming the limits, every node once with its parent.
#[test]
fn show_lists_a_graph_too_large_to_draw() {
    use bnlab::network::draw::{LAYOUT_MAX_ARCS, LAYOUT_MAX_NODES};
    let dir = tempfile::tempdir().unwrap();
    let n = 25_000;
    let dot = dir.path().join("chain.dot");
    let names: Vec<String> = (0..n).map(|i| format!("n{i}")).collect();
    std::fs::write(&dot, format!("digraph {{ {} }}\n", names.join(" -> "))).unwrap();
    let o = bnlab().arg("show").arg(&dot).output().unwrap();
    assert!(o.status.success(), "{:?} {}", o.status, stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap();
    assert!(head.contains("25000 nodes and 24999 arcs"), "{head}");
    assert!(
        head.contains(&format!("{LAYOUT_MAX_NODES} nodes, {LAYOUT_MAX_ARCS} arcs")),
        "{head}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), n);
    // Topological order of a chain is the chain itself.
    assert_eq!(rows[0], "n0");
    for i in 1..n {
        assert_eq!(rows[i], format!("n{i} <- n{}", i - 1));
    }
}

/// A graph just inside the limits is still drawn (boxes and arcs, no list).
#[test]
fn show_still_draws_a_graph_inside_the_limits() {
    let o = bnlab()
        .arg("show")
        .arg(network_path("alarm"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(!text.contains("more than the drawing takes"));
    assert!(text.contains("[HISTORY]") && text.contains('▼'), "{text}");
}

/// Two columns of 65 536 labels each (B a copy of A, so the tree joins them): a CSV of
/// 65 536 rows.
fn wide_pair(dir: &Path) -> PathBuf {
    let p = dir.join("wide.csv");
    let mut s = String::from("A,B\n");
    for i in 0..65_536 {
        s.push_str(&format!("a{i},b{i}\n"));
    }
    std::fs::write(&p, s).unwrap();
    p
}

/// Runs bnlab under a 4 GiB address-space limit (so a table that skips the limit fails at
/// once instead of swapping the machine).
#[cfg(unix)]
fn bnlab_in_4g(args: &[&std::ffi::OsStr]) -> Output {
    let bin = crate::common::bnlab().get_program().to_owned();
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg("ulimit -v 4194304 && exec \"$@\"")
        .arg("sh")
        .arg(bin)
        .args(args);
    c.output().unwrap()
}

/// `learn -o x.bif` on two 65 536-label columns: the CPT of B given A would have 2^32
/// entries; refused with `fit`'s limit (it aborted with a 32 GiB allocation).
#[cfg(unix)]
#[test]
fn learn_output_applies_the_table_limit() {
    let dir = tempfile::tempdir().unwrap();
    let csv = wide_pair(dir.path());
    let out = dir.path().join("x.bif");
    let o = bnlab_in_4g(&[
        "learn".as_ref(),
        "--algo".as_ref(),
        "mwst".as_ref(),
        "--data".as_ref(),
        csv.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    user_error(&o, &["entries", "the limit is"]);
    assert!(!out.exists());
}

/// Budgets that cannot finish are refused before any work, on the CLI and in a session's
/// ensemble learner (both ran for ever).
#[test]
fn budgets_that_cannot_finish_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = sample_csv(dir.path(), "asia", 200);
    let huge = u64::MAX.to_string();
    for args in [
        vec!["--algo", "tabu", "--max-no-improve", &huge],
        vec!["--algo", "tabu", "--restarts", &huge],
        vec!["--algo", "gs-mwst", "--restarts", &huge],
    ] {
        let o = bnlab()
            .arg("learn")
            .arg("--data")
            .arg(&csv)
            .args(&args)
            .output()
            .unwrap();
        user_error(&o, &["cannot finish", "1000000"]);
    }
    let o = bnlab()
        .args([
            "ensemble",
            "--algo",
            "tabu",
            "--max-no-improve",
            &huge,
            "--bootstrap",
            "2",
            "--data",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    user_error(&o, &["cannot finish"]);
}

/// A limit variable set to something that is not a size is an error naming it (each fell
/// back to its default without a word); valid sizes still work.
#[test]
fn bad_limit_values_are_errors() {
    let asia = network_path("asia");
    for var in ["BNLAB_MAX_INPUT", "BNLAB_MAX_MEMORY", "BNLAB_CACHE_BYTES"] {
        for value in ["1.5G", "abc", "-1", ""] {
            let o = bnlab()
                .env(var, value)
                .args(["show"])
                .arg(&asia)
                .output()
                .unwrap();
            user_error(&o, &[var, "is not a size"]);
        }
        let o = bnlab()
            .env(var, "2G")
            .args(["show"])
            .arg(&asia)
            .output()
            .unwrap();
        assert!(o.status.success(), "{var}: {}", stderr(&o));
    }
}

/// Two outputs on one path (also spelled differently, or through a symlink) are refused
/// before anything is written; one was silently lost.
#[test]
fn two_outputs_on_one_path_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = sample_csv(dir.path(), "asia", 200);
    let x = dir.path().join("x.out");
    let same = dir.path().join(".").join("x.out");
    let o = bnlab()
        .arg("discretize")
        .arg("--data")
        .arg(&csv)
        .arg("-o")
        .arg(&x)
        .arg("--fit-out")
        .arg(&same)
        .output()
        .unwrap();
    user_error(&o, &["-o", "--fit-out", "same file"]);
    assert!(!x.exists());
    let o = bnlab()
        .args(["ensemble", "--bootstrap", "2", "--data"])
        .arg(&csv)
        .arg("-o")
        .arg(&x)
        .arg("--strength-csv")
        .arg(&x)
        .output()
        .unwrap();
    user_error(&o, &["-o", "--strength-csv", "same file"]);
    assert!(!x.exists());
    #[cfg(unix)]
    {
        let target = dir.path().join("t.dot");
        std::fs::write(&target, "digraph { }\n").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let o = bnlab()
            .args(["ensemble", "--bootstrap", "2", "--data"])
            .arg(&csv)
            .arg("-o")
            .arg(&target)
            .arg("--strength-csv")
            .arg(&link)
            .output()
            .unwrap();
        user_error(&o, &["same file"]);
    }
    // Different paths are fine.
    let o = bnlab()
        .args(["ensemble", "--bootstrap", "2", "--data"])
        .arg(&csv)
        .arg("-o")
        .arg(dir.path().join("e.dot"))
        .arg("--strength-csv")
        .arg(dir.path().join("e.csv"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Constraint errors name the nodes (`constraint arc (0, 0)` before).
#[test]
fn constraint_errors_name_the_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = sample_csv(dir.path(), "asia", 100);
    for (flag, arc, kind) in [
        ("--forbid", "asia-asia", "forbidden"),
        ("--require", "lung-lung", "required"),
    ] {
        let o = bnlab()
            .arg("learn")
            .arg("--data")
            .arg(&csv)
            .args([flag, arc])
            .output()
            .unwrap();
        let node = arc.split('-').next().unwrap();
        let err = user_error(&o, &[kind, &format!("'{node}' -> '{node}'"), "self-loop"]);
        assert!(!err.contains("(0, 0)") && !err.contains("arc (0"), "{err}");
    }
}

/// `-o /proc/version` (a kernel file that exists but whose folder takes no new files) says
/// so instead of "No such file".
#[cfg(target_os = "linux")]
#[test]
fn an_output_in_proc_says_why_it_cannot_be_written() {
    if !Path::new("/proc/version").exists() {
        return;
    }
    let o = bnlab()
        .arg("sample")
        .arg(network_path("asia"))
        .args(["-n", "10", "-o", "/proc/version"])
        .output()
        .unwrap();
    let err = user_error(
        &o,
        &["/proc/version", "cannot be written", "takes no new files"],
    );
    assert!(err.contains("cannot be replaced"), "{err}");
}

/// A symlinked session resolves its relative data path against the real file's folder (as
/// its `.bak` is), not the link's.
#[cfg(unix)]
#[test]
fn a_symlinked_session_finds_its_data_beside_the_real_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink(root().join("data"), d.join("data")).unwrap();
    std::fs::create_dir_all(d.join("real")).unwrap();
    std::fs::create_dir_all(d.join("elsewhere/deeper")).unwrap();
    std::fs::copy(root().join("sessions/car.ron"), d.join("real/car.ron")).unwrap();
    let link = d.join("elsewhere/deeper/car.ron");
    std::os::unix::fs::symlink("../../real/car.ron", &link).unwrap();
    let o = bnlab()
        .args(["replay", "--check"])
        .arg(&link)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("match"));
}

/// `sample` of a generative model streams its rows: under a 1 MiB memory budget it writes
/// 200 000 rows (it needed the whole table in memory and refused), and the streamed file is
/// byte for byte the in-memory one (the `--states` path) across chunk boundaries.
#[test]
fn sampling_a_generative_model_streams_in_constant_memory() {
    let dir = tempfile::tempdir().unwrap();
    let model = root().join("data/clg_tiny/clg_tiny.ron");
    let out = dir.path().join("big.csv");
    let o = bnlab()
        .env("BNLAB_MAX_MEMORY", "1M")
        .arg("sample")
        .arg(&model)
        .args(["-n", "200000", "--seed", "1", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 200_001);
    let streamed = dir.path().join("s.csv");
    let held = dir.path().join("h.csv");
    for (path, states) in [(&streamed, None), (&held, Some(dir.path().join("st.csv")))] {
        let mut c = bnlab();
        c.arg("sample")
            .arg(&model)
            .args(["-n", "9000", "--seed", "4", "-o"])
            .arg(path);
        if let Some(s) = &states {
            c.arg("--states").arg(s);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(&streamed).unwrap(),
        std::fs::read(&held).unwrap()
    );
    // The first 9 000 rows of the big sample with the same seed are a prefix of a longer
    // sample with that seed too (one stream per node, continued across chunks).
    let o = bnlab()
        .arg("sample")
        .arg(&model)
        .args(["-n", "5000", "--seed", "1", "-o"])
        .arg(&held)
        .output()
        .unwrap();
    assert!(o.status.success());
    let short = std::fs::read_to_string(&held).unwrap();
    assert!(text.starts_with(&short));
}

/// An interrupted `sample -o` (SIGINT or SIGTERM) removes its hidden temp file and dies of
/// the signal; the target is not created.
#[cfg(unix)]
#[test]
fn an_interrupted_sample_leaves_no_temp_file() {
    use std::os::unix::process::ExitStatusExt;
    for (sig, name) in [(2, "INT"), (15, "TERM")] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("rows.csv");
        let child = bnlab()
            .arg("sample")
            .arg(network_path("alarm"))
            .args(["-n", "100000000", "--seed", "1", "-o"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let temps = || -> Vec<PathBuf> {
            std::fs::read_dir(dir.path())
                .unwrap()
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.to_string_lossy().ends_with(".tmp"))
                .collect()
        };
        // Wait (at most a minute) until the temp file holds rows.
        let mut seen = false;
        for _ in 0..600 {
            if temps()
                .iter()
                .any(|p| std::fs::metadata(p).is_ok_and(|m| m.len() > 100_000))
            {
                seen = true;
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        assert!(seen, "no temp file appeared");
        let k = Command::new("kill")
            .args([&format!("-{name}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.signal(), Some(sig), "{}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
        assert_eq!(temps(), Vec::<PathBuf>::new(), "SIG{name} left a temp file");
        assert!(!out.exists());
    }
}

/// Peak resident memory (KiB) of `c`, run to its end with its output discarded, from the
/// kernel's accounting of the child (`wait4`'s `ru_maxrss`).
#[cfg(target_os = "linux")]
#[expect(clippy::zombie_processes, reason = "the child is reaped by wait4")]
fn peak_kib(mut c: Command) -> i64 {
    let child = c
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Reaped by `wait4` below, which the lint cannot see.
    let mut status = 0;
    // SAFETY: an all-zero rusage is valid, and the pointers live across the call.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    // SAFETY: `pid` is our child, not yet waited for.
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(got, pid);
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0);
    usage.ru_maxrss
}

/// Learning's memory grows with the rows at most 3 times as fast as the coded data (37
/// bytes a row for ALARM): the peak resident memory of `learn` at 100 000 and 400 000 rows,
/// for the learners of the issue and more (hc peaked at 5.9 times the codes at 2 M rows,
/// about 218 bytes a row: a copy of the codes per internal node order, the configuration
/// scratch and the column cells that grew with the rows, and the codes' spare capacity).
#[cfg(target_os = "linux")]
#[test]
fn learning_memory_grows_at_most_three_times_the_coded_data() {
    let dir = tempfile::tempdir().unwrap();
    let (small, large) = (100_000usize, 400_000usize);
    let files: Vec<PathBuf> = [small, large]
        .iter()
        .map(|&rows| {
            let sub = dir.path().join(rows.to_string());
            std::fs::create_dir(&sub).unwrap();
            sample_csv(&sub, "alarm", rows)
        })
        .collect();
    let coded_per_row = 37.0;
    for algo in ["hc", "tabu", "gs-mwst", "ges", "k2", "mwst"] {
        let peaks: Vec<i64> = files
            .iter()
            .map(|f| {
                let mut c = bnlab();
                c.args(["learn", "--algo", algo, "--data"]).arg(f);
                peak_kib(c)
            })
            .collect();
        let per_row = (peaks[1] - peaks[0]) as f64 * 1024.0 / (large - small) as f64;
        println!(
            "{algo}: peak {} KiB at {small} rows, {} KiB at {large}: {per_row:.1} bytes a row",
            peaks[0], peaks[1]
        );
        assert!(
            per_row <= 3.0 * coded_per_row,
            "{algo}: {per_row:.1} bytes a row ({peaks:?} KiB) against 3 x {coded_per_row}"
        );
    }
}
