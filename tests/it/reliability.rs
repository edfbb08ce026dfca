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

// ---------------------------------------------------------------------------------------
// A seeded mutation fuzz loop over every text parser: a fixed number of mutants each, so it
// is bounded and reproducible; a panic anywhere fails the test with the seed and the input.

/// A tiny deterministic generator (SplitMix64), so the mutants are the same on every run.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Bytes that matter to the grammars, plus a few hostile ones.
const SPICE: &[&[u8]] = &[
    b"{",
    b"}",
    b"(",
    b")",
    b"[",
    b"]",
    b"<",
    b">",
    b";",
    b",",
    b"\"",
    b"\\",
    b"|",
    b"->",
    b"--",
    b"//",
    b"/*",
    b"*/",
    b"#",
    b"\r",
    b"\n",
    b"\0",
    b"-",
    b".",
    b"e308",
    b"NaN",
    b"-1",
    b"18446744073709551616",
    b"0x10",
    b"1_000",
    "\u{feff}".as_bytes(),
    b"\xff",
    b"subgraph",
    b"variable",
    b"probability",
    b"table",
    b"Some(",
    b"None",
];

fn mutate(seed: &[u8], rng: &mut Mix) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(6) {
            0 if !v.is_empty() => {
                // Delete a span.
                let len = 1 + rng.below(16);
                let end = (at + len).min(v.len());
                v.drain(at.min(end)..end);
            }
            1 => {
                let s = SPICE[rng.below(SPICE.len())];
                v.splice(at..at, s.iter().copied());
            }
            2 if !v.is_empty() => {
                // Duplicate a span (grows nesting and repetition).
                let len = 1 + rng.below(64);
                let end = (at + len).min(v.len());
                let span: Vec<u8> = v[at.min(end)..end].to_vec();
                v.splice(at..at, span);
            }
            3 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] = rng.next() as u8;
            }
            4 => {
                // Deep nesting.
                let s = SPICE[rng.below(6)];
                let n = 1 + rng.below(20_000);
                v.splice(at..at, s.repeat(n));
            }
            _ => v.truncate(at),
        }
    }
    v
}

fn fuzz(name: &str, seeds: &[Vec<u8>], cases: usize, parse: impl Fn(&[u8])) {
    let mut rng = Mix(0xF022 ^ name.len() as u64);
    for k in 0..cases {
        let seed = &seeds[k % seeds.len()];
        let input = mutate(seed, &mut rng);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse(&input)));
        if r.is_err() {
            panic!(
                "{name}: case {k} panicked on input:\n{}",
                String::from_utf8_lossy(&input)
            );
        }
    }
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(crate::common::root().join(rel)).unwrap()
}

#[test]
fn fuzz_dot_bif_csv_and_ron_parsers_never_panic() {
    use bnlab::data::csv::{discrete_from_raw, RawCsv};
    use bnlab::data::mixed::MixedTable;
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    fuzz(
        "dot",
        &[
            read("data/grasp/expert.dot"),
            read("data/incinerator/truth.dot"),
            b"strict digraph g { a -> { b c } -> d; subgraph s { e:p -> f [w=1] } x = y }".to_vec(),
        ],
        1500,
        |b| {
            let _ = bnlab::network::dot::read_dot("f.dot", &text(b));
        },
    );
    fuzz(
        "bif",
        &[read("data/networks/asia.bif"), read("data/car/car.bif")],
        1500,
        |b| {
            let _ = bnlab::network::bif::parse_bif("f.bif", &text(b));
        },
    );
    fuzz(
        "csv",
        &[
            b"A,B,x.0,x.1\na,1,0.5,2\nb,2,1e3,-1\n\"q,r\",3,4,5\n".to_vec(),
            read("tests/fixtures/bad/ragged.csv"),
        ],
        1500,
        |b| {
            if let Ok(raw) = RawCsv::parse("f.csv", b) {
                let _ = discrete_from_raw(&raw, None);
                let _ = MixedTable::from_raw(&raw);
            }
        },
    );
    // The reader the CLI uses (issue 29): CodedCsv, streamed into column codes, for discrete
    // data (into a Dataset, with incomplete rows dropped) and for mixed tables.
    fuzz(
        "coded csv",
        &[
            b"A,B,x.0,x.1\na,1,0.5,2\nb,2,1e3,-1\n\"q,r\",3,4,5\n".to_vec(),
            b"a,b\r\nx,y\r\n\"p\"\"q\",\n,z\n\n".to_vec(),
            read("tests/fixtures/bad/ragged.csv"),
            read("data/samples/alarm5000.csv")[..4000].to_vec(),
        ],
        1500,
        |b| {
            use bnlab::data::coded::{CodedCsv, ReadOptions};
            for numbers in [false, true] {
                if let Ok(mut c) = CodedCsv::parse("f.csv", b, ReadOptions { numbers }) {
                    let _ = c.rows();
                    if numbers {
                        let _ = MixedTable::from_coded(c);
                    } else {
                        let _ = c.drop_incomplete();
                        let _ = c.into_dataset(None);
                    }
                }
            }
        },
    );
    fuzz(
        "session ron",
        &[read("sessions/car.ron"), read("sessions/incinerator.ron")],
        800,
        |b| {
            let _ = bnlab::session::parse("f.ron", &text(b));
        },
    );
    fuzz(
        "node spec ron",
        &[b"[(name: \"task\", kind: Discrete), (name: \"x\", kind: Continuous(columns: Prefix(\"x.\"), discretize: EqualWidth(bins: [3, 2])))]".to_vec()],
        800,
        |b| {
            let _ = bnlab::prep::spec::parse_specs("f.ron", &text(b));
        },
    );
    fuzz(
        "generative ron",
        &[read("data/incinerator/incinerator.ron")],
        800,
        |b| {
            let _ = bnlab::network::generative::GenerativeModel::parse("f.ron", &text(b));
        },
    );
}

#[test]
fn csv_reads_honour_the_input_limit_and_end_on_endless_input() {
    let dir = tempfile::tempdir().unwrap();
    let data = sample_csv(dir.path(), 2000);
    let d = data.to_str().unwrap();
    let net = network_path("asia");
    let n = net.to_str().unwrap();
    // Above the network's size (score reads it too), below the CSV's.
    let limit = (std::fs::metadata(&net).unwrap().len() + 100).to_string();
    assert!(std::fs::metadata(&data).unwrap().len() > 10_000);
    for args in [
        vec!["score", "--data", d, "--network", n],
        vec!["learn", "--data", d, "--algo", "hc"],
        vec!["ensemble", "--data", d, "--algo", "hc"],
    ] {
        let o = bnlab()
            .args(&args)
            .env("BNLAB_MAX_INPUT", &limit)
            .output()
            .unwrap();
        let what = format!("{d}: input is larger than the limit of {limit} bytes");
        user_error(&o, &[&what, "BNLAB_MAX_INPUT"]);
        // Raised, the same file reads.
        let o = bnlab()
            .args(&args)
            .env("BNLAB_MAX_INPUT", "1M")
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    // /dev/zero: no line break, no end.
    let o = bnlab()
        .args(["learn", "--data", "/dev/zero", "--algo", "hc"])
        .env("BNLAB_MAX_INPUT", "8M")
        .output()
        .unwrap();
    user_error(&o, &["/dev/zero", "BNLAB_MAX_INPUT"]);
}

#[cfg(unix)]
#[test]
fn an_endless_fifo_as_csv_ends_at_the_input_limit() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("rows.csv");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            let mut f = std::fs::OpenOptions::new().write(true).open(fifo).unwrap();
            let _ = f.write_all(b"a,b\n");
            // Until the reader goes away (EPIPE).
            while f.write_all(&b"x,y\n".repeat(4096)).is_ok() {}
        })
    };
    let o = bnlab()
        .args(["learn", "--algo", "hc", "--data"])
        .arg(&fifo)
        .env("BNLAB_MAX_INPUT", "4M")
        .output()
        .unwrap();
    user_error(
        &o,
        &["rows.csv", "larger than the limit", "BNLAB_MAX_INPUT"],
    );
    writer.join().unwrap();
}

#[test]
fn a_column_of_too_many_labels_is_an_error_at_its_cell() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ids.csv");
    let mut text = String::from("id,k\n");
    for i in 0..70_000 {
        text.push_str(&format!("r{i},{}\n", i % 3));
    }
    std::fs::write(&csv, text).unwrap();
    let o = bnlab()
        .args(["learn", "--algo", "hc", "--data"])
        .arg(&csv)
        .output()
        .unwrap();
    user_error(
        &o,
        &[":65538:1: id: column 'id' has more than 65536 distinct labels"],
    );
}

#[cfg(unix)]
#[test]
fn two_columns_of_65536_labels_learn_in_bounded_memory() {
    // Dense counting of A | B would be 65 536 × 65 536 cells (32 GiB); under a 4 GiB
    // address-space limit hc and mwst must still finish.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("wide.csv");
    let mut text = String::from("A,B\n");
    for i in 0..65_536u64 {
        text.push_str(&format!("a{i},b{}\n", (i * 7 + i / 3) % 65_536));
    }
    std::fs::write(&csv, text).unwrap();
    for algo in ["hc", "mwst"] {
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v 4000000 && exec \"$0\" learn --algo {algo} --data \"$1\" --json"
            ))
            .arg(env!("CARGO_BIN_EXE_bnlab"))
            .arg(&csv)
            .output()
            .unwrap();
        assert!(o.status.success(), "{algo}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("'A' (65536 states) and 'B' (")
                && stderr(&o).contains("counted sparsely"),
            "{algo}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn huge_restarts_and_bootstrap_in_a_session_are_refused_with_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let src = crate::common::root().join("sessions/alarm.ron");
    let data = crate::common::root().join("data");
    let text = std::fs::read_to_string(src)
        .unwrap()
        .replace("\"../data/", &format!("\"{}/", data.display()));
    for (from, to, words) in [
        (
            "restarts: 1,",
            "restarts: 1000000000000,",
            "a plan of 20000000000000 runs",
        ),
        (
            "bootstrap: Some(20),",
            "bootstrap: Some(100000000000),",
            "a plan of 100000000000 runs",
        ),
    ] {
        assert!(text.contains(from));
        let p = dir.path().join("huge.ron");
        std::fs::write(&p, text.replace(from, to)).unwrap();
        let o = bnlab().arg("replay").arg(&p).output().unwrap();
        user_error(&o, &[words, "of memory"]);
    }
}
