//! The run engine: executes a [`RunPlan`] on a rayon pool, deterministically.
//!
//! Runs are independent and their outcomes are collected in plan order, so the edge matrix
//! is bit-identical for any number of threads. Each (subset, resample) data variant is built
//! once and its [`Scorer`] (with its cache) is shared by all runs on it; a bootstrap
//! resample is built by the first of its runs and dropped when the last one ends
//! (`lazy_variants`), so only the resamples of running runs are held. Local scores are
//! pure functions of their key, so sharing changes speed, never results. Events go to an
//! optional channel the caller may ignore; a cancel flag stops runs that have not finished
//! (finished runs are kept); a panic inside a run becomes a failed run.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use rand::Rng as _;
use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::data::missing::Incomplete;
use crate::ensemble::edge_matrix::{Counting, EdgeMatrix, MatrixBuilder, RunArcs, Weighting};
use crate::ensemble::plan::{resample_seed, EnsembleSpec, RunPlan, RunSpec};
use crate::ensemble::run_dag::RunDag;
use crate::infer::fit::Prior;
use crate::learn::order::Internal;
use crate::learn::structural_em::{structural_em, StructuralEmOptions};
use crate::learn::{
    Algo, Checked, CheckedConstraints, Constraints, LearnContext, LearnResult, RunStart,
};
use crate::network::dag::Dag;
use crate::network::sample::rng_from_seed;
use crate::score::cache::CacheHandle;
use crate::score::{CacheStats, Scorer};
use crate::{Error, Result};

/// How the score cache is shared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CacheMode {
    /// One cache per data variant, shared by all its runs (default).
    #[default]
    Shared,
    /// One cache per run.
    PerRun,
    /// No cache at all.
    Off,
}

impl CacheMode {
    /// Parses the command line's `--cache`: `shared`, `per-run` or `off`.
    pub fn parse(text: &str) -> Result<CacheMode> {
        match text {
            "shared" => Ok(CacheMode::Shared),
            "per-run" => Ok(CacheMode::PerRun),
            "off" => Ok(CacheMode::Off),
            other => Err(Error::unknown("cache mode", other)),
        }
    }

    /// The word [`CacheMode::parse`] reads back as this mode.
    pub fn name(self) -> &'static str {
        match self {
            CacheMode::Shared => "shared",
            CacheMode::PerRun => "per-run",
            CacheMode::Off => "off",
        }
    }
}

/// Options of the engine that do not change results.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads (0: rayon's default, the number of cores).
    pub threads: usize,
    /// Cache sharing.
    pub cache: CacheMode,
}

/// Something that happened in the engine.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The plan is ready: total number of runs.
    Planned {
        /// Number of runs.
        runs: usize,
    },
    /// A run started on a worker.
    Started {
        /// Run index.
        run: usize,
        /// Worker thread index.
        worker: usize,
    },
    /// Progress inside a run (throttled to a few per second per run).
    Progress {
        /// Run index.
        run: usize,
        /// Learner iteration.
        iteration: usize,
        /// Current score.
        score: f64,
    },
    /// A run finished.
    Finished {
        /// Run index.
        run: usize,
        /// Final score.
        score: f64,
        /// Arcs in global indices.
        arcs: Vec<(usize, usize)>,
        /// Wall time of the run.
        seconds: f64,
        /// The statistics of the run's cache when it finished (the shared cache of its data
        /// variant, or its own with [`CacheMode::PerRun`]): how the cache grows as runs go.
        cache: CacheStats,
    },
    /// A run failed (error or panic).
    Failed {
        /// Run index.
        run: usize,
        /// What went wrong.
        error: String,
    },
    /// A run was cancelled before it finished.
    Cancelled {
        /// Run index.
        run: usize,
    },
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The run finished.
    Done {
        /// The DAG over the run's subset (local indices: node k is `subsets[spec.subset][k]`),
        /// held compactly as packed arcs.
        dag: RunDag,
        /// Its score.
        score: f64,
        /// Undirected edges of a CPDAG result (local indices), for constraint-based learners.
        undirected: Vec<(usize, usize)>,
        /// Wall time (not part of the results that must reproduce).
        seconds: f64,
    },
    /// The run failed.
    Failed(String),
    /// The run was cancelled.
    Cancelled,
    /// The run was not asked for (it belongs to another shard, see [`run_ensemble_only`]).
    NotRun,
}

/// The whole ensemble's result.
#[derive(Debug, Clone)]
pub struct EnsembleResult {
    /// The plan that ran.
    pub plan: RunPlan,
    /// One outcome per run, in plan order.
    pub outcomes: Vec<Outcome>,
    /// Cache statistics summed over the data variants' shared caches at the end; with
    /// [`CacheMode::PerRun`], hits, misses and evictions summed over the runs and entries and
    /// bytes of the largest run's cache.
    pub cache: CacheStats,
    /// Wall time.
    pub seconds: f64,
}

/// Maps global-index constraints to a subset's local indices (arcs outside are dropped):
/// [`Constraints::restricted`].
pub fn local_constraints(c: &Constraints, subset: &[usize]) -> Constraints {
    c.restricted(subset)
}

/// Runs one run: the plan's checked learner moved onto the run's internal order, started
/// by its registry entry ([`crate::learn::Learner::start_run`]: the run's root, and for a
/// restart above 0 a seeded random start).
fn run_algo(
    checked: &Checked<Algo>,
    run: &RunSpec,
    local_root: Option<usize>,
    ctx: &LearnContext,
    int: &Internal,
    weights: &OnceLock<Vec<f64>>,
    outer: &Scorer,
) -> Result<LearnResult> {
    let start = RunStart {
        ctx,
        root: local_root,
        restart: run.restart,
        seed: run.seed,
        internal: int,
        weights,
        outer,
    };
    checked
        .learner()
        .start_run(checked.to_internal(int), &start)
}

/// At most this many worker threads per core (more only adds switching and memory).
pub const THREADS_PER_CORE: usize = 4;

/// The worker threads a plan of `runs` runs gets for a request of `requested` (0: one per
/// core): at most one per run and at most [`THREADS_PER_CORE`] per core. The note says so
/// when the request was cut.
pub fn effective_threads(requested: usize, runs: usize) -> (usize, Option<String>) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let wanted = if requested == 0 { cores } else { requested };
    let cap = runs.max(1).min(cores * THREADS_PER_CORE);
    if wanted <= cap {
        return (wanted, None);
    }
    let why = if cap == runs.max(1) {
        format!("the plan has {runs} run(s)")
    } else {
        format!("{THREADS_PER_CORE} per core on {cores} core(s)")
    };
    let note = (requested != 0).then(|| format!("--threads {requested} capped at {cap}: {why}"));
    (cap, note)
}

/// Runs the whole plan of `spec` on `data`.
pub fn run_ensemble(
    data: &Dataset,
    spec: &EnsembleSpec,
    options: &RunOptions,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<EnsembleResult> {
    run_ensemble_only(data, spec, options, None, events, cancel)
}

/// Runs the runs of the plan whose indices `only` holds (all runs when `None`); the others
/// get [`Outcome::NotRun`]. Each run's outcome is the same as in a full run: seeds, data
/// variants and learners depend on the run alone. `Planned` reports the runs that will run.
pub fn run_ensemble_only(
    data: &Dataset,
    spec: &EnsembleSpec,
    options: &RunOptions,
    only: Option<&[usize]>,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<EnsembleResult> {
    run_plan(data, None, spec, options, only, events, cancel)
}

/// Structural EM in every run of an ensemble (issue 32 §1).
#[derive(Debug, Clone, Copy)]
pub struct EmRuns<'a> {
    /// The data with their missing cells (over the plan's nodes).
    pub data: &'a Incomplete,
    /// Rounds and EM's tolerance and budget of every run.
    pub options: StructuralEmOptions,
}

/// Runs the whole plan of `spec` with structural EM ([`crate::learn::structural_em`]) in
/// every run: each run takes its subset's columns of `em.data` and, for a bootstrap run,
/// the resample's rows (the rows the complete-data ensemble draws, missing cells and all),
/// and alternates EM with its learner (its root, restart start and seed in every round)
/// until the structure stops changing. A run's score is its last search's, on the last
/// soft completion. The outcomes are in plan order and each run is deterministic, so the
/// matrix does not depend on the thread count; without missing cells every run is one
/// search on the data, and the outcomes equal [`run_ensemble`]'s.
pub fn run_ensemble_em(
    em: EmRuns<'_>,
    spec: &EnsembleSpec,
    options: &RunOptions,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<EnsembleResult> {
    run_ensemble_em_only(em, spec, options, None, events, cancel)
}

/// [`run_ensemble_em`] on the runs whose indices `only` holds (all when `None`; the others
/// get [`Outcome::NotRun`]), as [`run_ensemble_only`] is to [`run_ensemble`]: each run's
/// outcome is the one it has in the whole plan (a shard of `ensemble --missing em`, or a
/// session with `missing: Em` whose cancelled learning recomputes exactly its finished runs).
pub fn run_ensemble_em_only(
    em: EmRuns<'_>,
    spec: &EnsembleSpec,
    options: &RunOptions,
    only: Option<&[usize]>,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<EnsembleResult> {
    em.options.em.check()?;
    if em.options.max_rounds == 0 {
        return Err(Error::param("structural EM", "rounds", 0, "at least 1"));
    }
    crate::learn::structural_em::check_learner(&spec.runs.algo)?;
    run_plan(
        em.data.data(),
        Some(em),
        spec,
        options,
        only,
        events,
        cancel,
    )
}

/// [`run_ensemble_only`], with structural EM in every run when `em` is given.
fn run_plan(
    data: &Dataset,
    em: Option<EmRuns<'_>>,
    spec: &EnsembleSpec,
    options: &RunOptions,
    only: Option<&[usize]>,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<EnsembleResult> {
    let t0 = Instant::now();
    let names = data.names().to_vec();
    // The one check of the constraints: every run's context holds them checked.
    let constraints = spec.constraints.check(data.n(), &names)?;
    let plan = spec.plan(&names)?;
    let events = Events(events.map(Mutex::new));
    let wanted = wanted_runs(&plan, only)?;
    events.send(Event::Planned {
        runs: wanted.iter().filter(|&&w| w).count(),
    });
    let keys = variant_keys(&plan, &wanted);
    // With EM every run builds its own variant (no shared data, scorers or slots).
    let lazy = match em {
        Some(_) => vec![false; keys.len()],
        None => lazy_variants(&keys),
    };
    let threads = effective_threads(options.threads, plan.runs.len()).0;
    check_variant_memory(data, &plan, &keys, &lazy, threads)?;
    let variants = match em {
        Some(_) => Vec::new(),
        None => build_variants(data, &plan, spec.seed, &keys, &lazy),
    };
    let slots = lazy_slots(&plan, &wanted, &keys, &lazy);
    let engine = Engine {
        spec,
        options,
        plan: &plan,
        scorers: variants
            .iter()
            .map(|v| Scorer::with_cache(v, spec.runs.score, options.cache == CacheMode::Shared))
            .collect(),
        variants: &variants,
        keys: &keys,
        weights: variants.iter().map(|_| OnceLock::new()).collect(),
        locals: plan
            .subsets
            .iter()
            .map(|s| constraints.restricted(s))
            .collect(),
        per_run_stats: Mutex::new(CacheStats::default()),
        lazy,
        slots,
        lazy_stats: Mutex::new(CacheStats::default()),
        events: &events,
        cancel,
        em,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::internal(format!("thread pool: {e}")))?;
    let outcomes: Vec<Outcome> = pool.install(|| {
        plan.runs
            .par_iter()
            .map(|run| {
                if wanted[run.index] {
                    engine.execute(run)
                } else {
                    Outcome::NotRun
                }
            })
            .collect()
    });
    let cache = engine.cache_stats();
    drop(engine);
    Ok(EnsembleResult {
        plan,
        outcomes,
        cache,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The optional event channel, shared by the workers.
struct Events(Option<Mutex<Sender<Event>>>);

impl Events {
    /// Sends an event if there is a channel (a closed channel is ignored).
    fn send(&self, e: Event) {
        if let Some(tx) = &self.0 {
            let _ = tx.lock().unwrap_or_else(|p| p.into_inner()).send(e);
        }
    }
}

/// Which runs of `plan` to run: all, or those `only` lists (an index outside is an error).
fn wanted_runs(plan: &RunPlan, only: Option<&[usize]>) -> Result<Vec<bool>> {
    let Some(list) = only else {
        return Ok(vec![true; plan.runs.len()]);
    };
    let mut w = vec![false; plan.runs.len()];
    for &i in list {
        if i >= w.len() {
            return Err(Error::inconsistent(format!(
                "run {i} is not in the plan (it has {} runs)",
                w.len()
            )));
        }
        w[i] = true;
    }
    Ok(w)
}

/// The data variants the wanted runs use: one per (subset, resample), sorted.
fn variant_keys(plan: &RunPlan, wanted: &[bool]) -> Vec<(usize, Option<usize>)> {
    let mut keys: Vec<(usize, Option<usize>)> = plan
        .runs
        .iter()
        .filter(|r| wanted[r.index])
        .map(|r| (r.subset, r.resample))
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// Checks that the variants fit the memory budget: each held variant holds its rows' codes
/// (1 or 2 bytes per cell) and a cache. Lazy variants (resamples) are held only while their
/// runs run: at most a few per thread ([`LIVE_PER_THREAD`]), the largest ones counted.
fn check_variant_memory(
    data: &Dataset,
    plan: &RunPlan,
    keys: &[(usize, Option<usize>)],
    lazy: &[bool],
    threads: usize,
) -> Result<()> {
    let bytes = |s: usize| data.rows() as u128 * 2 * plan.subsets[s].len() as u128 + (1 << 16);
    let eager: u128 = keys
        .iter()
        .zip(lazy)
        .filter(|(_, &l)| !l)
        .map(|(&(s, _), _)| bytes(s))
        .sum();
    let mut lazy_bytes: Vec<u128> = keys
        .iter()
        .zip(lazy)
        .filter(|(_, &l)| l)
        .map(|(&(s, _), _)| bytes(s))
        .collect();
    lazy_bytes.sort_unstable_by(|a, b| b.cmp(a));
    let live: u128 = lazy_bytes
        .iter()
        .take(threads.max(1) * LIVE_PER_THREAD)
        .sum();
    crate::limits::check_memory(
        &format!(
            "{} data variants (subsets × bootstrap resamples) of {} rows",
            keys.len(),
            data.rows()
        ),
        eager + live,
        1,
    )
}

/// How many lazy variants one worker thread may hold at once, for the memory check: its
/// current run's, and those whose remaining runs another thread stole (rayon splits the
/// plan's runs, which are grouped by variant, into ranges).
const LIVE_PER_THREAD: usize = 4;

/// Which variants are built by the first run that uses them and dropped, with their cache,
/// when the last one ends: the bootstrap resamples (`--bootstrap B`, with or without
/// restarts, roots or subsets). Built up front, 1 000 resamples of 20 000 rows × 200 nodes
/// would hold 8 GB of codes and 1 000 caches until the end; built lazily, only those of
/// running runs are held (the plan groups a variant's runs, so a thread finishes one before
/// it starts the next). The runs of one resample still share its cache. The data are the
/// same rows either way and a cache never changes a score, so results are the same.
fn lazy_variants(keys: &[(usize, Option<usize>)]) -> Vec<bool> {
    let on = LAZY_RESAMPLES.load(Ordering::Relaxed);
    keys.iter().map(|&(_, b)| on && b.is_some()).collect()
}

/// Whether resamples are built by their runs ([`lazy_variants`], the default) or all up
/// front; the results are the same, so this only changes memory (for benchmarks).
static LAZY_RESAMPLES: AtomicBool = AtomicBool::new(true);

/// Sets whether an ensemble builds each bootstrap resample when its first run starts and
/// drops it when its last run ends (`true`, the default) or builds all of them before the
/// first run; results are the same.
#[doc(hidden)]
pub fn set_lazy_resamples(on: bool) {
    LAZY_RESAMPLES.store(on, Ordering::Relaxed);
}

/// A lazy variant while its runs run: its resampled data, its cache and its MWST weights.
#[derive(Clone)]
struct Live {
    data: Dataset,
    cache: CacheHandle,
    weights: std::sync::Arc<OnceLock<Vec<f64>>>,
}

/// The slot of one variant: built by its first run ([`Slot::acquire`]), dropped by its
/// last ([`Slot::release`]).
#[derive(Default)]
struct Slot {
    live: Mutex<Option<Live>>,
    /// Wanted runs of the variant that have not ended.
    left: AtomicUsize,
}

/// One slot per variant, counting the wanted runs of the lazy ones.
fn lazy_slots(
    plan: &RunPlan,
    wanted: &[bool],
    keys: &[(usize, Option<usize>)],
    lazy: &[bool],
) -> Vec<Slot> {
    let slots: Vec<Slot> = keys.iter().map(|_| Slot::default()).collect();
    for r in plan.runs.iter().filter(|r| wanted[r.index]) {
        if let Ok(k) = keys.binary_search(&(r.subset, r.resample)) {
            if lazy[k] {
                slots[k].left.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    slots
}

/// The data of each variant: the subset's columns, resampled with the resample's seed (a
/// lazy variant, [`lazy_variants`], keeps the subset's columns, which share the data's, and
/// is resampled by its run).
fn build_variants(
    data: &Dataset,
    plan: &RunPlan,
    seed: u64,
    keys: &[(usize, Option<usize>)],
    lazy: &[bool],
) -> Vec<Dataset> {
    keys.iter()
        .zip(lazy)
        .map(|(&(s, b), &lazy)| {
            let sub = data.select_nodes(&plan.subsets[s]);
            match b {
                Some(b) if !lazy => resample(&sub, seed, b),
                _ => sub,
            }
        })
        .collect()
}

/// Bootstrap resample `b` of `sub`'s rows under the ensemble's `seed`.
fn resample(sub: &Dataset, seed: u64, b: usize) -> Dataset {
    sub.take_rows(&resample_rows(sub.rows(), seed, b))
}

/// The rows of bootstrap resample `b` of `rows` rows under the ensemble's `seed`.
fn resample_rows(rows: usize, seed: u64, b: usize) -> Vec<usize> {
    let mut rng = rng_from_seed(resample_seed(seed, b));
    (0..rows).map(|_| rng.random_range(0..rows)).collect()
}

/// Everything a worker needs to execute runs: the variants, their shared scorers and MWST
/// weights, the subsets' constraints, the events and the cancel flag.
struct Engine<'e, 'd> {
    spec: &'e EnsembleSpec,
    options: &'e RunOptions,
    plan: &'e RunPlan,
    variants: &'d [Dataset],
    keys: &'e [(usize, Option<usize>)],
    scorers: Vec<Scorer<'d>>,
    weights: Vec<OnceLock<Vec<f64>>>,
    locals: Vec<CheckedConstraints>,
    /// Statistics of the per-run caches (mode [`CacheMode::PerRun`]), summed as runs end.
    per_run_stats: Mutex<CacheStats>,
    /// The variants built by their runs ([`lazy_variants`]).
    lazy: Vec<bool>,
    /// The lazy variants while their runs run.
    slots: Vec<Slot>,
    /// The summed statistics of the lazy variants' scorers (modes [`CacheMode::Shared`] and
    /// [`CacheMode::Off`]) as their last runs end: what they would report at the end had
    /// they been kept.
    lazy_stats: Mutex<CacheStats>,
    events: &'e Events,
    cancel: Option<&'e AtomicBool>,
    /// Structural EM in every run ([`run_ensemble_em`]).
    em: Option<EmRuns<'e>>,
}

impl Engine<'_, '_> {
    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Executes one run and reports it.
    fn execute(&self, run: &RunSpec) -> Outcome {
        let vi = self
            .keys
            .binary_search(&(run.subset, run.resample))
            .unwrap_or(0);
        // Ends the run's use of a lazy variant however the run ends.
        let _release = self.lazy[vi].then_some(Release { engine: self, vi });
        if self.cancelled() {
            self.events.send(Event::Cancelled { run: run.index });
            return Outcome::Cancelled;
        }
        self.events.send(Event::Started {
            run: run.index,
            worker: rayon::current_thread_index().unwrap_or(0),
        });
        let started = Instant::now();
        if let Some(em) = &self.em {
            return self.execute_em(run, em, started);
        }
        let live = self.lazy[vi].then(|| self.acquire(vi));
        let (data, weights) = match &live {
            Some(l) => (&l.data, &*l.weights),
            None => (&self.variants[vi], &self.weights[vi]),
        };
        let own;
        let scorer: &Scorer = match (self.options.cache, &live) {
            (CacheMode::PerRun, _) => {
                own = Scorer::new(data, self.spec.runs.score);
                &own
            }
            (_, Some(l)) => {
                own = Scorer::with_handle(data, self.spec.runs.score, &l.cache);
                &own
            }
            _ => &self.scorers[vi],
        };
        let result = catch_unwind(AssertUnwindSafe(|| self.learn(run, data, weights, scorer)));
        let cache = scorer.stats();
        if self.options.cache == CacheMode::PerRun {
            let mut t = self.per_run_stats.lock().unwrap_or_else(|e| e.into_inner());
            t.hits += cache.hits;
            t.misses += cache.misses;
            t.evicted += cache.evicted;
            t.entries = t.entries.max(cache.entries);
            t.bytes = t.bytes.max(cache.bytes);
        }
        let seconds = started.elapsed().as_secs_f64();
        if self.cancelled() {
            self.events.send(Event::Cancelled { run: run.index });
            return Outcome::Cancelled;
        }
        let result = match result {
            Ok(r) => r.map_err(|e| e.to_string()),
            Err(panic) => Err(format!("the run panicked: {}", panic_message(&*panic))),
        };
        self.outcome(run, result, seconds, cache)
    }

    /// Executes one run with structural EM ([`run_ensemble_em`]) and reports it.
    fn execute_em(&self, run: &RunSpec, em: &EmRuns<'_>, started: Instant) -> Outcome {
        let result = catch_unwind(AssertUnwindSafe(|| self.structural_em_run(run, em)));
        let seconds = started.elapsed().as_secs_f64();
        if self.cancelled() {
            self.events.send(Event::Cancelled { run: run.index });
            return Outcome::Cancelled;
        }
        let (result, cache) = match result {
            Ok(Ok((r, cache))) => (Ok(r), cache),
            Ok(Err(e)) => (Err(e.to_string()), CacheStats::default()),
            Err(panic) => (
                Err(format!("the run panicked: {}", panic_message(&*panic))),
                CacheStats::default(),
            ),
        };
        self.outcome(run, result, seconds, cache)
    }

    /// Structural EM on the run's columns and rows of `em.data`, every round's search the
    /// run's learner ([`Engine::learn`]) on the soft completion with a cache of its own;
    /// the last search's result, and the rounds' summed cache statistics.
    fn structural_em_run(
        &self,
        run: &RunSpec,
        em: &EmRuns<'_>,
    ) -> Result<(LearnResult, CacheStats)> {
        let sub = em.data.select_nodes(&self.plan.subsets[run.subset]);
        let inc = match run.resample {
            Some(b) => sub.take_rows(&resample_rows(sub.data().rows(), self.spec.seed, b)),
            None => sub,
        };
        let kind = self.spec.runs.score;
        let cache_on = self.options.cache != CacheMode::Off;
        let mut last = None;
        let mut stats = CacheStats::default();
        structural_em(&inc, Prior::Mle, &em.options, &mut |data: &Dataset| {
            let scorer = Scorer::with_cache(data, kind, cache_on);
            let r = self.learn(run, data, &OnceLock::new(), &scorer)?;
            stats.add(&scorer.stats());
            let dag = r.dag.clone();
            last = Some(r);
            Ok(dag)
        })?;
        self.lazy_stats
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .add(&stats);
        let r = last.ok_or_else(|| Error::internal("internal: structural EM ran no search"))?;
        Ok((r, stats))
    }

    /// The lazy variant `vi`, built by the first run that asks (under its slot's lock, so
    /// it is built once) and shared by the others until the last ends ([`Release`]).
    fn acquire(&self, vi: usize) -> Live {
        let mut g = self.slots[vi]
            .live
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some(l) = &*g {
            return l.clone();
        }
        let data = match self.keys[vi].1 {
            Some(b) => resample(&self.variants[vi], self.spec.seed, b),
            None => self.variants[vi].clone(),
        };
        let shared = self.options.cache == CacheMode::Shared;
        let cache = Scorer::with_cache(&data, self.spec.runs.score, shared).handle();
        let l = Live {
            data,
            cache,
            weights: std::sync::Arc::new(OnceLock::new()),
        };
        *g = Some(l.clone());
        l
    }

    /// The run's learner on its seeded internal order, its result mapped back to the
    /// subset's order and scored there.
    fn learn(
        &self,
        run: &RunSpec,
        data: &Dataset,
        weights: &OnceLock<Vec<f64>>,
        scorer: &Scorer,
    ) -> Result<LearnResult> {
        let subset = &self.plan.subsets[run.subset];
        let local_root = run.root.and_then(|g| subset.iter().position(|&x| x == g));
        let last = Mutex::new(Instant::now() - Duration::from_secs(1));
        let progress = |p: crate::learn::Progress| {
            let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
            if l.elapsed() >= Duration::from_millis(100) {
                *l = Instant::now();
                self.events.send(Event::Progress {
                    run: run.index,
                    iteration: p.iteration,
                    score: p.score,
                });
            }
        };
        let int = Internal::new(data, run.seed);
        let inner = int.scorer(scorer);
        let ctx = LearnContext {
            scorer: &inner,
            constraints: int.checked_constraints(&self.locals[run.subset]),
            seed: run.seed,
            progress: Some(&progress),
            cancel: self.cancel,
        };
        let root = local_root.map(|r| int.to_inner(r));
        run_algo(&self.plan.algo, run, root, &ctx, &int, weights, scorer).map(|r| {
            let mut r = int.result_out(r);
            r.score = scorer.total(&r.dag);
            r
        })
    }

    /// The outcome of a run that ended (not cancelled), reported as an event.
    fn outcome(
        &self,
        run: &RunSpec,
        result: std::result::Result<LearnResult, String>,
        seconds: f64,
        cache: CacheStats,
    ) -> Outcome {
        match result {
            Ok(r) => {
                let subset = &self.plan.subsets[run.subset];
                self.events.send(Event::Finished {
                    run: run.index,
                    score: r.score,
                    arcs: r
                        .dag
                        .edges()
                        .into_iter()
                        .map(|(a, b)| (subset[a], subset[b]))
                        .collect(),
                    seconds,
                    cache,
                });
                Outcome::Done {
                    dag: RunDag::from(r.dag),
                    score: r.score,
                    undirected: r.undirected,
                    seconds,
                }
            }
            Err(error) => {
                self.events.send(Event::Failed {
                    run: run.index,
                    error: error.clone(),
                });
                Outcome::Failed(error)
            }
        }
    }

    /// The cache statistics of the whole ensemble: the shared scorers' summed, or the
    /// per-run caches' (hits, misses and evictions summed; entries and bytes of the largest).
    fn cache_stats(&self) -> CacheStats {
        let mut cache = *self.per_run_stats.lock().unwrap_or_else(|e| e.into_inner());
        cache.add(&self.lazy_stats.lock().unwrap_or_else(|e| e.into_inner()));
        if self.options.cache != CacheMode::PerRun {
            for slot in &self.slots {
                if let Some(l) = &*slot.live.lock().unwrap_or_else(|e| e.into_inner()) {
                    cache.add(&l.cache.stats());
                }
            }
        }
        for s in &self.scorers {
            cache.add(&s.stats());
        }
        cache
    }
}

/// A run's use of a lazy variant: when the variant's last run ends, the variant and its
/// cache are dropped and the cache's statistics kept.
struct Release<'a, 'e, 'd> {
    engine: &'a Engine<'e, 'd>,
    vi: usize,
}

impl Drop for Release<'_, '_, '_> {
    fn drop(&mut self) {
        let e = self.engine;
        let slot = &e.slots[self.vi];
        if slot.left.fetch_sub(1, Ordering::AcqRel) != 1 {
            return;
        }
        let live = slot.live.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(l) = live {
            if e.options.cache != CacheMode::PerRun {
                let st = l.cache.stats();
                e.lazy_stats
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .add(&st);
            }
        }
    }
}

/// The message of a caught panic.
fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

impl EnsembleResult {
    /// Number of finished runs.
    pub fn finished(&self) -> usize {
        self.outcomes
            .iter()
            .filter(|o| matches!(o, Outcome::Done { .. }))
            .count()
    }

    /// The per-run arc credits of the finished runs, in plan order.
    pub fn run_arcs(&self, counting: Counting) -> Vec<RunArcs> {
        run_arcs(&self.plan, &self.outcomes, counting)
    }

    /// The edge matrix of the finished runs.
    pub fn matrix(
        &self,
        names: Vec<String>,
        weighting: Weighting,
        counting: Counting,
    ) -> Result<EdgeMatrix> {
        aggregate(&self.plan, &self.outcomes, names, weighting, counting)
    }
}

/// The edge matrix of the finished runs among `outcomes` (one per run of `plan`, in plan
/// order). This is the one aggregation of the crate: a single-machine ensemble and a merge
/// of shard parts both call it on the outcomes in plan order, so their floating-point sums
/// run in the same order and the matrices are bit-identical.
pub fn aggregate(
    plan: &RunPlan,
    outcomes: &[Outcome],
    names: Vec<String>,
    weighting: Weighting,
    counting: Counting,
) -> Result<EdgeMatrix> {
    // One run's credits at a time: the runs' arc lists are never all held at once.
    let scores = plan
        .runs
        .iter()
        .zip(outcomes)
        .filter_map(|(run, o)| match o {
            Outcome::Done { score, .. } => Some((group_of(run), *score)),
            _ => None,
        });
    let mut m = MatrixBuilder::new(names, weighting, scores)?;
    for (run, o) in plan.runs.iter().zip(outcomes) {
        if let Some(arcs) = run_arc(plan, run, o, counting) {
            m.add(&arcs);
        }
    }
    Ok(m.finish())
}

/// The weighting group of a run: runs on the same data variant (subset and resample).
fn group_of(run: &RunSpec) -> usize {
    run.subset * 1_000_003 + run.resample.map_or(0, |b| b + 1)
}

/// The per-run arc credits of the finished runs among `outcomes`, in plan order.
pub fn run_arcs(plan: &RunPlan, outcomes: &[Outcome], counting: Counting) -> Vec<RunArcs> {
    plan.runs
        .iter()
        .zip(outcomes)
        .filter_map(|(run, o)| run_arc(plan, run, o, counting))
        .collect()
}

/// The arc credits of one run, if it finished.
fn run_arc(plan: &RunPlan, run: &RunSpec, o: &Outcome, counting: Counting) -> Option<RunArcs> {
    {
        let Outcome::Done {
            dag,
            score,
            undirected,
            ..
        } = o
        else {
            return None;
        };
        let subset = &plan.subsets[run.subset];
        let group = group_of(run);
        let mut arcs = RunArcs::from_edges(&dag.edges(), subset, group, *score);
        match counting {
            Counting::Dag => {
                // A CPDAG's undirected edges are in `dag` in one direction; credit them half each way.
                if !undirected.is_empty() {
                    arcs.credits = credits_with_undirected(&dag.to_dag(), undirected, subset);
                }
            }
            Counting::Equivalence => {
                let dag = dag.to_dag();
                let cp = crate::network::cpdag::cpdag(&dag);
                let und: Vec<(usize, usize)> = cp.undirected_edges();
                arcs.credits = credits_with_undirected(&dag, &und, subset);
            }
        }
        Some(arcs)
    }
}

fn credits_with_undirected(
    dag: &Dag,
    undirected: &[(usize, usize)],
    subset: &[usize],
) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for (a, b) in dag.edges() {
        let und = undirected.contains(&(a.min(b), a.max(b)));
        if und {
            out.push((subset[a], subset[b], 0.5));
            out.push((subset[b], subset[a], 0.5));
        } else {
            out.push((subset[a], subset[b], 1.0));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_are_capped_by_runs_and_cores() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let (t, note) = effective_threads(100_000, 1);
        assert_eq!(t, 1);
        assert!(note
            .unwrap()
            .contains("--threads 100000 capped at 1: the plan has 1 run"));
        let (t, note) = effective_threads(100_000, 1_000_000);
        assert_eq!(t, cores * THREADS_PER_CORE);
        assert!(note.unwrap().contains("per core"));
        assert_eq!(effective_threads(1, 10), (1, None));
    }

    /// Resamples built by their first runs (and dropped by their last) give the results,
    /// matrices and cache totals of resamples built up front, in every cache mode, on 1 and 2
    /// threads, with one run or several (restarts) on each resample.
    #[test]
    fn resamples_built_per_run_give_the_same_results() {
        use crate::ensemble::plan::{Roots, Subsets};
        use crate::score::ScoreKind;
        // Eight ternary nodes, each a noisy copy of an earlier one (seeded xorshift).
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let (n, rows) = (8, 600);
        let mut codes: Vec<Vec<usize>> = Vec::new();
        for v in 0..n {
            let col = (0..rows)
                .map(|r| match v {
                    0 => (next() % 3) as usize,
                    _ if next() % 4 == 0 => (next() % 3) as usize,
                    _ => codes[(v - 1) / 2][r],
                })
                .collect();
            codes.push(col);
        }
        let data = Dataset::new(
            (0..n).map(|v| format!("V{v}")).collect(),
            vec![vec!["a".into(), "b".into(), "c".into()]; n],
            codes,
        )
        .unwrap();
        let mk = |algo: &str, restarts: usize| EnsembleSpec {
            runs: crate::ensemble::RunSettings {
                algo: Algo::from_name(algo).unwrap(),
                score: ScoreKind::Bic,
                roots: Roots::Default,
                restarts,
                bootstrap: Some(6),
                subsets: Subsets::All,
            },
            constraints: Constraints::default(),
            seed: 4,
        };
        let plan = mk("hc", 2).plan(data.names()).unwrap();
        let wanted = vec![true; plan.runs.len()];
        let keys = variant_keys(&plan, &wanted);
        assert_eq!(lazy_variants(&keys), vec![true; 6]);
        let slots = lazy_slots(&plan, &wanted, &keys, &lazy_variants(&keys));
        let left: Vec<usize> = slots
            .iter()
            .map(|s| s.left.load(Ordering::Relaxed))
            .collect();
        assert_eq!(left, vec![2; 6], "two restarts on each resample");
        for (algo, restarts) in [("hc", 1), ("gs-mwst", 1), ("hc", 3), ("boss", 2)] {
            let spec = mk(algo, restarts);
            for (threads, cache) in [
                (1, CacheMode::Shared),
                (2, CacheMode::Shared),
                (2, CacheMode::PerRun),
                (2, CacheMode::Off),
            ] {
                let mut got = Vec::new();
                for lazy in [false, true] {
                    set_lazy_resamples(lazy);
                    let r = run_ensemble(&data, &spec, &RunOptions { threads, cache }, None, None)
                        .unwrap();
                    set_lazy_resamples(true);
                    assert_eq!(r.finished(), 6 * restarts);
                    let m = r
                        .matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)
                        .unwrap();
                    let runs: Vec<(Vec<(usize, usize)>, u64)> = r
                        .outcomes
                        .iter()
                        .map(|x| match x {
                            Outcome::Done { dag, score, .. } => (dag.edges(), score.to_bits()),
                            _ => panic!("{algo}: a run did not finish"),
                        })
                        .collect();
                    let bits: Vec<u64> = m.share.iter().flatten().map(|x| x.to_bits()).collect();
                    // Misses and entries do not depend on the thread that computes a
                    // family; on one thread neither do hits.
                    let c = r.cache;
                    got.push((runs, bits, c.misses + c.hits, c.entries));
                }
                assert!(
                    got[0] == got[1],
                    "{algo} x{restarts}, {threads} threads, {cache:?}"
                );
            }
        }
    }
}
