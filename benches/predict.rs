//! Prediction on new rows (issue 32 §3): `bnlab predict`'s library path (session file read,
//! stored network, preparation applied, exact inference) on fresh grasp rows.
//!
//! The rows are not repeats: every row is a real row of `data/grasp/grasp.csv` (drawn with a
//! seeded generator) whose numeric cells are each multiplied by `1 + 0.05 z`, `z` standard
//! normal, written with 6 significant digits. The session is `sessions/grasp.ron` computed
//! once (so its results store the fitted network) and saved to a temporary folder; the
//! training file is then not read by the timed calls.
//!
//! Run: `cargo bench --bench predict [-- ROWS...]` (default 1 and 100000). It prints, per
//! row count, the wall time and the process CPU time (user + system) of three runs.
//! Figures are recorded in benches/README.md ("Prediction on new rows").

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::cast_precision_loss,
    missing_docs
)]

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use bnlab::ensemble::RunOptions;
use bnlab::prep::observe::UnknownLabel;
use bnlab::session::{self, compute};
use rand::{Rng, SeedableRng};

fn cpu_seconds() -> f64 {
    // SAFETY: getrusage fills the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut impl Rng) -> f64 {
    let u: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// `rows` fresh rows (see the module docs) written to `out`.
fn fresh_rows(root: &Path, rows: usize, seed: u64, out: &Path) {
    let text = std::fs::read_to_string(root.join("data/grasp/grasp.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let body: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let numeric: Vec<bool> = (0..body[0].len())
        .map(|c| body.iter().take(50).all(|r| r[c].parse::<f64>().is_ok()))
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut w = std::io::BufWriter::new(std::fs::File::create(out).unwrap());
    writeln!(w, "{header}").unwrap();
    let mut line = String::new();
    for _ in 0..rows {
        let r = &body[rng.random_range(0..body.len())];
        line.clear();
        for (c, cell) in r.iter().enumerate() {
            if c > 0 {
                line.push(',');
            }
            match (numeric[c], cell.parse::<f64>()) {
                (true, Ok(x)) => {
                    let y = x * (1.0 + 0.05 * normal(&mut rng));
                    line.push_str(&format!("{y:.5e}"));
                }
                _ => line.push_str(cell),
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes()).unwrap();
    }
    w.flush().unwrap();
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let counts: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let counts = if counts.is_empty() {
        vec![1, 100_000]
    } else {
        counts
    };
    let dir = tempfile::tempdir().unwrap();
    // The session, computed once so that its results store the network.
    let text = std::fs::read_to_string(root.join("sessions/grasp.ron")).unwrap();
    let text = text.replace("\"../data/", &format!("\"{}/", root.join("data").display()));
    let sp = dir.path().join("grasp.ron");
    std::fs::write(&sp, text).unwrap();
    let mut s = session::load(&sp).unwrap();
    let c = compute::compute_all(&s, dir.path(), &RunOptions::default(), None, None).unwrap();
    s.results = Some(c.results);
    s.data.sha256 = Some(c.sha256);
    session::save(&s, &sp).unwrap();
    println!(
        "threads {} (rayon), session {}",
        rayon::current_num_threads(),
        sp.display()
    );
    for &n in &counts {
        let csv = dir.path().join(format!("fresh{n}.csv"));
        fresh_rows(&root, n, 32, &csv);
        let bytes = std::fs::metadata(&csv).unwrap().len();
        for run in 1..=3 {
            let (t0, c0) = (Instant::now(), cpu_seconds());
            let s = session::load(&sp).unwrap();
            let model = compute::session_model(&s, dir.path()).unwrap();
            assert_eq!(model.source, compute::ModelSource::Stored);
            let p = model
                .predict(&csv, None, None, UnknownLabel::Error)
                .unwrap();
            let mut out = Vec::new();
            p.write_csv(&mut out).unwrap();
            let (wall, cpu) = (t0.elapsed().as_secs_f64(), cpu_seconds() - c0);
            println!(
                "rows {n:>7} ({:.1} MB) run {run}: {wall:.3} s wall, {cpu:.3} s CPU, {} distinct posteriors",
                bytes as f64 / 1e6,
                p.distinct
            );
        }
    }
}
