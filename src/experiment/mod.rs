//! The thesis experiments as tables (`bnlab experiment NAME`).
//!
//! Each experiment is a function of [`Options`] (seed, quick or full size, thread count)
//! returning a [`Report`]: markdown tables a researcher can paste into a paper, plus JSON.
//! Every random choice is derived from the seed (data sets by [`job_seed`]), and parallel
//! work is over independent jobs whose results are collected in order, so the tables do
//! not depend on the thread count — except the columns that report wall time or memory.
//!
//! | experiment | thesis | what |
//! | --- | --- | --- |
//! | [`incinerator`] | §3.2 | exact recovery of the mixed incinerator network by discretization, N and learner |
//! | [`car`] | §3.3.2 | the decomposition edge matrix and the thresholded DAG of the car network |
//! | [`insurance`] | §3.2.1 | the all-roots ensemble and every learner on 27 nodes: SHD, BIC, time, memory |
//! | [`grasp`] | ch. 4 | subset studies, learned vs expert network as task classifiers, irrelevant features |
//! | [`beyond`] | future work | soft discretization, score-weighted and equivalence-aware edge matrices |
//! | [`alarm`] | issue 13 | whether GES and tabu with restarts reach the true DAG's BIC on seven ALARM samples |
//! | [`missing`] | issue 32 | deletion, EM and structural EM on ALARM and INSURANCE with cells removed (MCAR, MAR) |
//!
//! Every data set is learned in its own seeded random column order ([`Options::shuffled`])
//! and every result is reported by node name in the network's order, so no table depends on
//! the order in which a file lists its variables (tested by changing
//! [`Options::column_seed`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};

use crate::data::csv::RawCsv;
use crate::data::dataset::Dataset;
use crate::data::mixed::MixedTable;
use crate::ensemble::plan::run_seed;
use crate::ensemble::EdgeMatrix;
use crate::learn::{Algo, Constraints, LearnContext};
use crate::network::dag::Dag;
use crate::network::generative::MixedSample;
use crate::score::{ScoreKind, Scorer};
use crate::{Error, Result};

pub mod alarm;
pub mod beyond;
pub mod car;
pub mod grasp;
pub mod incinerator;
pub mod insurance;
pub mod missing;
pub mod table;

pub use table::{percent, Cell, Table};

/// The experiments, in the order `bnlab experiment all` would run them.
pub const NAMES: [&str; 7] = [
    "incinerator",
    "car",
    "insurance",
    "grasp",
    "beyond",
    "alarm",
    "missing",
];

/// How an experiment runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// CI-sized run (a few seconds) instead of the full one.
    pub quick: bool,
    /// Worker threads (0: rayon's default). Changes wall time only.
    pub threads: usize,
    /// The seed every data set and learner seed is derived from.
    pub seed: u64,
    /// The directory holding `incinerator/`, `car/`, `networks/`, `grasp/` (the crate's `data/`).
    pub data_dir: PathBuf,
    /// The seed of the column permutations (`None`: derived from [`Options::seed`]). Every
    /// data set's columns are shuffled by a permutation drawn from it before learning
    /// ([`Options::shuffled`]); the tables must not depend on it.
    pub column_seed: Option<u64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            quick: false,
            threads: 0,
            seed: 1,
            data_dir: PathBuf::from("data"),
            column_seed: None,
        }
    }
}

impl Options {
    /// A file under the data directory.
    pub fn data(&self, rel: &str) -> PathBuf {
        self.data_dir.join(rel)
    }

    /// The seed the column permutations are drawn from.
    pub fn column_seed(&self) -> u64 {
        self.column_seed
            .unwrap_or_else(|| run_seed(self.seed ^ 0x00C0_105E_u64, 0))
    }

    /// `data` with its columns in the seeded random order of data set `tag` (a number that
    /// tells the experiment's data sets apart): what the learners see, so that no result can
    /// depend on the order in which a file lists its variables.
    pub fn shuffled(&self, data: &Dataset, tag: u64) -> Dataset {
        data.select_nodes(&column_permutation(
            run_seed(self.column_seed(), tag as usize),
            data.n(),
        ))
    }

    /// The settings line that states the column permutation.
    pub fn columns_setting(&self) -> String {
        format!(
            "columns: every data set is learned in its own seeded random column order (column seed {}); results are reported by node name, in the network's order",
            self.column_seed()
        )
    }
}

/// A seeded uniform permutation of `0..n` (Fisher–Yates through `rand`'s `shuffle`).
pub fn column_permutation(seed: u64, n: usize) -> Vec<usize> {
    use rand::seq::SliceRandom;
    let mut p: Vec<usize> = (0..n).collect();
    p.shuffle(&mut crate::network::sample::rng_from_seed(seed));
    p
}

/// `dag` over the nodes named `from`, on the node list `to` (the same names in another order).
pub fn dag_by_name(dag: &Dag, from: &[String], to: &[String]) -> Result<Dag> {
    if from == to {
        return Ok(dag.clone());
    }
    dag.remap(from, to, |_, v| Error::unknown("node", from[v].clone()))
}

/// `m` with its rows and columns in the order of `to` (the same names in another order).
pub fn matrix_by_name(m: &EdgeMatrix, to: &[String]) -> Result<EdgeMatrix> {
    let idx: Vec<usize> = to
        .iter()
        .map(|n| {
            m.names
                .iter()
                .position(|x| x == n)
                .ok_or_else(|| Error::unknown("node", n.clone()))
        })
        .collect::<Result<_>>()?;
    Ok(EdgeMatrix {
        names: to.to_vec(),
        share: idx
            .iter()
            .map(|&i| idx.iter().map(|&j| m.share[i][j]).collect())
            .collect(),
        support: idx
            .iter()
            .map(|&i| idx.iter().map(|&j| m.support[i][j]).collect())
            .collect(),
        runs: m.runs,
    })
}

/// One learner run on a cold score cache of its own: the DAG (on the data's node order),
/// its BIC and the wall seconds of the learning alone.
pub fn learn_cold(data: &Dataset, algo: &Algo, seed: u64) -> Result<(Dag, f64, f64)> {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let c = Constraints::default();
    let mut ctx = LearnContext::new(&scorer, &c)?;
    ctx.seed = seed;
    let t0 = Instant::now();
    let r = algo.learn(&ctx)?;
    let secs = t0.elapsed().as_secs_f64();
    Ok((r.dag, r.score, secs))
}

/// `yes` / `no`.
pub fn yes_no(b: bool) -> Cell {
    (if b { "yes" } else { "no" }).into()
}

/// What an experiment prints.
#[derive(Debug, Clone)]
pub struct Report {
    /// The experiment name.
    pub name: String,
    /// A heading.
    pub title: String,
    /// The settings that produced it (sizes, repetitions, seed).
    pub settings: Vec<String>,
    /// The tables, in order.
    pub tables: Vec<Table>,
    /// Findings and comparisons with the thesis, printed after the tables.
    pub notes: Vec<String>,
    /// Wall time of the whole experiment.
    pub seconds: f64,
}

impl Report {
    /// A table by id.
    pub fn table(&self, id: &str) -> Option<&Table> {
        self.tables.iter().find(|t| t.id == id)
    }

    /// The report as markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("### {}\n\n", self.title);
        for x in &self.settings {
            s.push_str(&format!("- {x}\n"));
        }
        s.push('\n');
        for t in &self.tables {
            s.push_str(&t.to_markdown());
            s.push('\n');
        }
        for n in &self.notes {
            s.push_str(&format!("{n}\n\n"));
        }
        s.push_str(&format!("(wall time {:.1} s)\n", self.seconds));
        s
    }

    /// The report as one JSON object.
    pub fn to_json(&self) -> Value {
        json!({
            "experiment": self.name,
            "title": self.title,
            "settings": self.settings,
            "tables": self.tables.iter().map(Table::to_json).collect::<Vec<_>>(),
            "notes": self.notes,
            "seconds": self.seconds,
        })
    }
}

/// Runs experiment `name` in a pool of `options.threads` threads.
pub fn run(name: &str, options: &Options) -> Result<Report> {
    let f: fn(&Options) -> Result<Report> = match name {
        "incinerator" => incinerator::run,
        "car" => car::run,
        "insurance" => insurance::run,
        "grasp" => grasp::run,
        "beyond" => beyond::run,
        "alarm" => alarm::run,
        "missing" => missing::run,
        _ => {
            return Err(Error::Unknown {
                kind: "experiment",
                name: name.to_string(),
                hint: Some(format!("use one of {}", NAMES.join(", "))),
            })
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads)
        .build()
        .map_err(|e| Error::internal(format!("thread pool: {e}")))?;
    let t0 = Instant::now();
    let mut r = pool.install(|| f(options))?;
    r.seconds = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// The seed of job `k` (a data set, a repetition) of an experiment seeded `seed`.
pub fn job_seed(seed: u64, k: usize) -> u64 {
    run_seed(seed ^ 0x00E7_9E41_u64, k)
}

/// A sampled mixed table as a [`MixedTable`] (through CSV text with 12 significant digits,
/// exactly what `bnlab sample` writes and a user would read back).
pub fn sample_table(sample: &MixedSample, label: &str) -> Result<MixedTable> {
    let text = sample.to_csv_string(12)?;
    MixedTable::from_raw(&RawCsv::parse(label, text.as_bytes())?)
}

/// The process's peak resident memory (`VmHWM` of `/proc/self/status`) in KiB, where the
/// platform has it.
pub fn peak_memory_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|x| x.parse().ok())
}

/// Node indices of `names` in `all` (an error naming a missing one).
pub fn indices(all: &[String], names: &[&str]) -> Result<Vec<usize>> {
    names
        .iter()
        .map(|n| {
            all.iter()
                .position(|x| x == n)
                .ok_or_else(|| Error::unknown("node", *n))
        })
        .collect()
}

/// Arcs as `A→B` text.
pub fn arc_list(names: &[String], arcs: &[(usize, usize)]) -> String {
    if arcs.is_empty() {
        return "–".into();
    }
    arcs.iter()
        .map(|&(a, b)| format!("{}→{}", names[a], names[b]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks that a file exists, with a hint at `--data-dir`.
pub fn require_file(p: &Path) -> Result<()> {
    if p.exists() {
        Ok(())
    } else {
        Err(Error::no_data(format!(
            "{} does not exist (run from the crate root or pass --data-dir)",
            p.display()
        )))
    }
}

/// Runs an ensemble of `algo` (BIC) with the given roots, restarts and subsets.
pub fn ensemble_run(
    data: &crate::data::dataset::Dataset,
    algo: crate::learn::Algo,
    roots: crate::ensemble::Roots,
    restarts: usize,
    subsets: crate::ensemble::Subsets,
    seed: u64,
    threads: usize,
) -> Result<crate::ensemble::EnsembleResult> {
    let spec = crate::ensemble::EnsembleSpec {
        runs: crate::ensemble::RunSettings {
            algo,
            score: crate::score::ScoreKind::Bic,
            roots,
            restarts,
            bootstrap: None,
            subsets,
        },
        constraints: Default::default(),
        seed,
    };
    let opts = crate::ensemble::RunOptions {
        threads,
        cache: crate::ensemble::CacheMode::Shared,
    };
    crate::ensemble::run_ensemble(data, &spec, &opts, None, None)
}

/// The DAG of an edge matrix at threshold `t` (no expert edits).
pub fn threshold(m: &crate::ensemble::EdgeMatrix, t: f64) -> Result<crate::network::dag::Dag> {
    threshold_with(m, t, crate::ensemble::Presence::Directed)
}

/// The DAG that threshold `t` gives under the `presence` rule.
pub fn threshold_with(
    m: &crate::ensemble::EdgeMatrix,
    t: f64,
    presence: crate::ensemble::Presence,
) -> Result<crate::network::dag::Dag> {
    Ok(crate::ensemble::threshold_dag_with(&m.share, t, presence, &[], &[], &m.names)?.dag)
}
