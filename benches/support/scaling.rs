//! The scaling curves of issue 30 §2, shared by `benches/scaling.rs` and the test that runs
//! them at a tiny size (`tests/it/scaling.rs`), both by `#[path]`.
//!
//! A [`Case`] is one learner on one seeded random network: [`network`] draws it (ALARM-like,
//! about 1.5 arcs per node, in-degree ≤ 4, 2-4 states), [`measure`] samples the rows, learns
//! with a fresh scorer (empty cache) on the learner's seeded internal order, as `bnlab learn`
//! does, and returns a [`Row`]: wall and CPU seconds of the search alone, the process's peak
//! resident memory, the learned and the true DAG's BIC, SHD and CPDAG SHD.
//!
//! Each case runs in a process of its own ([`run_child`]): the parent re-runs its own
//! executable with the case in the [`CASE_ENV`] variable, the child measures it and prints
//! one [`ROW_PREFIX`] line of JSON, so no learner runs on a cache, an allocator or a peak
//! memory another one left behind.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::bayesnet::BayesNet;
use bnlab::network::compare::{cpdag_shd, shd};
use bnlab::network::cpdag::cpdag;
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};
use serde::{Deserialize, Serialize};

#[allow(clippy::duplicate_mod)] // tests/it also includes it for another test
#[path = "random_net.rs"]
mod random_net;

/// The environment variable that makes a process a child measuring one case
/// (`nodes,rows,method,seed`).
pub const CASE_ENV: &str = "BNLAB_SCALING_CASE";

/// The prefix of the child's one line of output that holds its [`Row`] as JSON.
pub const ROW_PREFIX: &str = "SCALING_ROW ";

/// The prefix of the child's line when its case fails.
pub const ERROR_PREFIX: &str = "SCALING_ERROR ";

/// One learner on one seeded random network.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Case {
    /// Nodes of the random network.
    pub nodes: usize,
    /// Rows sampled from it.
    pub rows: usize,
    /// The learner's CLI name (`hc`, `tabu`, `ges`, `boss`, ...), default parameters.
    pub method: String,
    /// Seed of the network, of the sample and of the learner's internal order.
    pub seed: u64,
}

impl Case {
    /// The case as [`CASE_ENV`] holds it.
    pub fn to_env(&self) -> String {
        format!("{},{},{},{}", self.nodes, self.rows, self.method, self.seed)
    }

    /// The case from [`CASE_ENV`]'s value, or a message saying what is wrong.
    pub fn from_env(s: &str) -> Result<Case, String> {
        let f: Vec<&str> = s.split(',').collect();
        let [nodes, rows, method, seed] = f[..] else {
            return Err(format!("{CASE_ENV}={s:?}: expected nodes,rows,method,seed"));
        };
        let num = |what: &str, x: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("{CASE_ENV}: {what} {x:?} is not a number"))
        };
        Ok(Case {
            nodes: num("nodes", nodes)? as usize,
            rows: num("rows", rows)? as usize,
            method: method.trim().to_string(),
            seed: num("seed", seed)?,
        })
    }
}

/// What one case measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The learner's CLI name.
    pub method: String,
    /// Nodes of the network.
    pub nodes: usize,
    /// Arcs of the true DAG.
    pub true_arcs: usize,
    /// Rows sampled.
    pub rows: usize,
    /// Arcs of the learned DAG.
    pub arcs: usize,
    /// Wall seconds of the search (sampling and scorer set-up excluded).
    pub wall: f64,
    /// CPU seconds (user + system, all threads) of the search.
    pub cpu: f64,
    /// Peak resident memory of the whole process (`VmHWM`), KiB.
    pub peak_kib: u64,
    /// Resident memory just before the search (network, data, scorer), KiB.
    pub before_kib: u64,
    /// BIC (natural log) of the learned DAG.
    pub bic: f64,
    /// BIC of the true DAG on the same rows.
    pub true_bic: f64,
    /// Structural Hamming distance to the true DAG.
    pub shd: usize,
    /// SHD between the CPDAGs of the learned and the true DAG.
    pub cpdag_shd: usize,
    /// Local scores computed (cache misses).
    pub local_scores: u64,
    /// Rayon threads.
    pub threads: usize,
}

/// The seeded random network of a case: `alarm_like(nodes, 1.5 nodes, seed)`.
pub fn network(nodes: usize, seed: u64) -> BayesNet {
    random_net::alarm_like(nodes, nodes * 3 / 2, seed)
}

/// CPU seconds (user + system) of this process so far, from `/proc/self/stat` (0 elsewhere).
pub fn cpu_seconds() -> f64 {
    stat_cpu(&std::fs::read_to_string("/proc/self/stat").unwrap_or_default())
}

/// User + system CPU seconds in the text of a `/proc/PID/stat` (0 if it cannot be read).
fn stat_cpu(s: &str) -> f64 {
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 of stat (utime, stime) are 11 and 12 after the command name.
    (ticks(11) + ticks(12)) / 100.0
}

/// A `kB` field of `/proc/self/status` (`VmHWM`, `VmRSS`), 0 where it cannot be read.
pub fn status_kib(field: &str) -> u64 {
    field_kib(
        &std::fs::read_to_string("/proc/self/status").unwrap_or_default(),
        field,
    )
}

/// A `kB` field in the text of a `/proc/PID/status` (0 if absent).
fn field_kib(s: &str, field: &str) -> u64 {
    s.lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Measures one case in this process: samples the rows (seed `case.seed`), learns with the
/// learner's default parameters on a fresh BIC scorer with `ctx.seed = case.seed`, and
/// compares the result with the true DAG.
pub fn measure(case: &Case) -> Result<Row, String> {
    let algo = Algo::from_name(&case.method).map_err(|e| e.to_string())?;
    if case.nodes < 2 || case.rows == 0 {
        return Err(format!(
            "{} nodes and {} rows: need at least 2 nodes and 1 row",
            case.nodes, case.rows
        ));
    }
    let net = network(case.nodes, case.seed);
    let data = sample(&net, case.rows, case.seed).map_err(|e| e.to_string())?;
    let cons = Constraints::default();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
    ctx.seed = case.seed;
    let before_kib = status_kib("VmRSS");
    let (t, c) = (Instant::now(), cpu_seconds());
    let r = algo.learn(&ctx).map_err(|e| e.to_string())?;
    let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
    let local_scores = scorer.stats().misses;
    let true_bic = scorer.total(&net.dag);
    Ok(Row {
        method: case.method.clone(),
        nodes: case.nodes,
        true_arcs: net.dag.edge_count(),
        rows: case.rows,
        arcs: r.dag.edge_count(),
        wall,
        cpu,
        peak_kib: status_kib("VmHWM"),
        before_kib,
        bic: r.score,
        true_bic,
        shd: shd(&r.dag, &net.dag).map_err(|e| e.to_string())?,
        cpdag_shd: cpdag_shd(&cpdag(&r.dag), &cpdag(&net.dag)).map_err(|e| e.to_string())?,
        local_scores: local_scores as u64,
        threads: rayon::current_num_threads(),
    })
}

/// The child's side: if [`CASE_ENV`] is set, measures its case and prints the
/// [`ROW_PREFIX`] line (or an [`ERROR_PREFIX`] line); returns whether it was a child.
pub fn child_main() -> bool {
    let Ok(spec) = std::env::var(CASE_ENV) else {
        return false;
    };
    match Case::from_env(&spec).and_then(|c| measure(&c)) {
        Ok(row) => println!(
            "{ROW_PREFIX}{}",
            serde_json::to_string(&row).expect("a row serialises")
        ),
        Err(e) => println!("{ERROR_PREFIX}{e}"),
    }
    true
}

/// Why a child gave no row.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// It ran longer than the time limit and was killed: wall seconds, the child's CPU
    /// seconds and peak resident KiB when it was killed (0 where `/proc` cannot tell).
    Timeout(f64, f64, u64),
    /// It failed: its error line, or its exit status and last output.
    Failed(String),
}

/// Runs `exe args...` with `case` in [`CASE_ENV`] and reads its row; kills it after
/// `limit` (wall).
pub fn run_child(exe: &Path, args: &[&str], case: &Case, limit: Duration) -> Result<Row, Failure> {
    let mut child = Command::new(exe)
        .args(args)
        .env(CASE_ENV, case.to_env())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| Failure::Failed(format!("cannot start {}: {e}", exe.display())))?;
    let mut out = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let t = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(st)) => break st,
            Ok(None) if t.elapsed() > limit => {
                let proc = format!("/proc/{}", child.id());
                let cpu =
                    stat_cpu(&std::fs::read_to_string(format!("{proc}/stat")).unwrap_or_default());
                let peak = field_kib(
                    &std::fs::read_to_string(format!("{proc}/status")).unwrap_or_default(),
                    "VmHWM",
                );
                let _ = child.kill();
                let _ = child.wait();
                return Err(Failure::Timeout(t.elapsed().as_secs_f64(), cpu, peak));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => return Err(Failure::Failed(format!("waiting for the child: {e}"))),
        }
    };
    let text = reader.join().unwrap_or_default();
    // The line may follow other output on the same line (a test harness's "test name ...").
    let after = |tag: &str| {
        text.lines()
            .find_map(|l| l.find(tag).map(|i| l[i + tag.len()..].to_string()))
    };
    if let Some(json) = after(ROW_PREFIX) {
        return serde_json::from_str(&json).map_err(|e| Failure::Failed(format!("bad row: {e}")));
    }
    if let Some(e) = after(ERROR_PREFIX) {
        return Err(Failure::Failed(e));
    }
    let tail: Vec<&str> = text.lines().rev().take(5).collect();
    Err(Failure::Failed(format!(
        "{status}, no row; last output: {:?}",
        tail
    )))
}

/// The table's header (Markdown).
pub const HEADER: &str = "| nodes | true arcs | method | arcs | BIC | true DAG BIC | BIC − true | \
SHD | CPDAG SHD | local scores | wall s | CPU s | peak MiB | before search MiB |\n\
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |";

/// One Markdown table line of a case: its row, or what stopped it.
pub fn line(case: &Case, r: &Result<Row, Failure>) -> String {
    let mib = |k: u64| k as f64 / 1024.0;
    match r {
        Ok(r) => format!(
            "| {} | {} | {} | {} | {:.1} | {:.1} | {:+.1} | {} | {} | {} | {:.2} | {:.2} | {:.0} | {:.0} |",
            r.nodes,
            r.true_arcs,
            r.method,
            r.arcs,
            r.bic,
            r.true_bic,
            r.bic - r.true_bic,
            r.shd,
            r.cpdag_shd,
            r.local_scores,
            r.wall,
            r.cpu,
            mib(r.peak_kib),
            mib(r.before_kib)
        ),
        Err(Failure::Timeout(s, cpu, peak)) => format!(
            "| {} | – | {} | – | – | – | – | – | – | – | > {s:.0} (killed) | > {cpu:.0} | ≥ {:.0} | – |",
            case.nodes,
            case.method,
            mib(*peak)
        ),
        Err(Failure::Failed(e)) => format!(
            "| {} | – | {} | failed: {} | – | – | – | – | – | – | – | – | – | – |",
            case.nodes,
            case.method,
            e.replace('|', "/")
        ),
    }
}
