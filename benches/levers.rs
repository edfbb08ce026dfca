//! Issue 30's speed levers, each timed against the code path it replaced in the same
//! process (the machine is shared, so the figures are ratios within one run), with a check
//! that both paths give the same DAG and score bits (`cargo bench --bench levers`).
//!
//! The data are benches/README.md's 200-node case: `alarm_like(200, 300, 3)`, 20 000 rows
//! sampled with seed 1 (`LEVERS_NODES` changes the node count).
//!
//! 1. **Popcount kernel** (`score::bitsets`): the AND-popcount of two 313-word bitsets (one
//!    20 000-row cell against one state) by the AVX2 table look-up against the AVX2
//!    Harley-Seal carry-save count; then cold hill-climbing runs (a fresh scorer each, so
//!    every family is counted) with each kernel, alternated `LEVERS_ROUNDS` times (default 2).
//! 2. **Move selection** (`learn::hill_climb`): hill-climbing runs with seeds
//!    1..=`LEVERS_SEEDS` (default 4) on a scorer whose cache already holds every family they
//!    score (each seed is run once before timing), with the full n² scan and with the
//!    column-bound pruning, alternated, on 1 and 2 threads.
//!
//! 3. **Both, in ensembles**: `LEVERS_RUNS` (default 40) runs of the hc plan (restarts) and
//!    of the gs-mwst plan (the first `RUNS / 5` nodes as roots × 5), 2 threads, shared
//!    cache, with both levers off (look-up kernel, full scan) and on, alternated; the edge
//!    matrices must be bit-identical.
//!
//! 4. **Shared columns** (`learn::order::Internal`, issue 29's `Arc` columns): the per-run
//!    setup of an ensemble run, moving the data onto the run's internal node order, now a
//!    view that shares the columns, against the same view plus the deep copy of every
//!    column's codes that the copying `select_nodes` made, for `LEVERS_SETUPS` seeds
//!    (default 1 000, one per run of a 1 000-run ensemble); with the bytes one copy holds and
//!    the resident-set growth while two copies (two threads' runs) are held.
//!
//! 5. **Counted draws and looked-up logarithms** (`learn::hill_climb::perturb`,
//!    `score::local::log_likelihood`): the perturbed starts of the ensembles' restarts
//!    (200 moves from the empty DAG as hc's, 100 from a tree as gs-mwst's) drawn from per-row
//!    counts against indexing the full list of legal moves, the same DAGs checked; BIC of
//!    `LEVERS_FAMILIES` (default 4 000) random families of 0-3 parents with the logarithm
//!    table and without, the same bits checked; then `LEVERS_RUNS` runs of the hc and gs-mwst
//!    plans (as part 3) with both off and on, alternated, the matrices compared.
//!
//! 6. **This session's levers on plans (b) and (c)** (issue 30 §1, second round): the
//!    AND-popcount of two 313-word bitsets by the AVX2 Harley-Seal count and by AVX-512
//!    `VPOPCNTQ` (where the CPU has it); then `LEVERS_RUNS` runs of `hc --bootstrap RUNS` and
//!    of `boss --restarts RUNS`, 2 threads, shared cache, with the lever named by
//!    `LEVERS_LEVER` (default `kernel`; `batch`: a column's candidate additions counted in
//!    one pass over its cells, `Scorer::local_adding_many`, against one by one; `traces`: BOSS's
//!    moves reuse the traces they cannot change, against tracing every one; `wide`: bitset counting of families up to 256 cells per
//!    member where AVX-512 counts, against 64; `all`: the four) off and on, alternated `LEVERS_ROUNDS` times, the
//!    matrices compared. Not in the default parts.
//!
//! 7. **GES at scale** (issue 30 §2): cold GES runs (a fresh scorer each) on the scaling
//!    bench's case, `alarm_like(LEVERS_GES_NODES, 1.5 n, 1)` (default 300 nodes),
//!    `LEVERS_GES_ROWS` rows (default 50 000) sampled with seed 1, `ctx.seed` 1, 2 threads,
//!    with the lever named by `LEVERS_GES_LEVER` off and on, alternated `LEVERS_ROUNDS`
//!    times: `extension` (operators' PDAGs completed by the heap-driven
//!    `ges::consistent_extension` against `cpdag::extend`'s scan), `grouped` (insertions scored
//!    grouped by family, `ges::grouped_inserts`, against tail by tail with per-head columns)
//!    or `ges` (both, the default); the DAG, BIC bits and local scores checked equal.
//!    Not in the default parts.
//!
//! 8. **Hill climbing's addition bounds** (issue 30 §1, lever 5): cold hc runs on the
//!    scaling bench's case at `LEVERS_HC_NODES` nodes (default 200; `LEVERS_GES_ROWS` rows,
//!    seeds as part 7), 2 threads, with the column bounds of `Engine::best_move` over the
//!    additions from non-adjacent nodes only (`hill_climb::set_addition_bounds`) and over
//!    every usable entry, alternated `LEVERS_ROUNDS` times; then warm runs (the cache
//!    already holding every family, so the move selection is most of the time); the DAG,
//!    BIC bits and local scores checked equal. Not in the default parts.
//!
//! `LEVERS_PARTS` picks the parts (digits, default `12345`). Each line gives wall and process
//! CPU seconds; `uptime` is the caller's to record.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::hint::black_box;
use std::time::Instant;

use bnlab::data::dataset::{Codes, Dataset};
use bnlab::ensemble::{
    run_ensemble, CacheMode, Counting, EnsembleSpec, Roots, RunOptions, RunSettings, Weighting,
};
use bnlab::learn::hill_climb::{perturb, set_counted_draws, set_move_pruning, HcParams};
use bnlab::learn::order::Internal;
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::dag::Dag;
use bnlab::network::sample::sample;
use bnlab::score::bitsets::{and_count, set_kernel, Kernel};
use bnlab::score::local::set_ln_table;
use bnlab::score::{family_counts, local_score, FamilyCounts, ScoreKind, Scorer};
use rand::Rng;

#[path = "support/random_net.rs"]
mod random_net;
use random_net::alarm_like;

/// User + system CPU seconds of this process so far (Linux `/proc/self/stat`).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let Some(close) = stat.rfind(')') else {
        return f64::NAN;
    };
    let f: Vec<&str> = stat[close + 2..].split_whitespace().collect();
    let tick = |k: usize| {
        f.get(k)
            .and_then(|x| x.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (tick(11) + tick(12)) / 100.0
}

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// A field of `/proc/self/status` in KiB (`VmRSS`, `VmHWM`).
fn status_kib(field: &str) -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// The deep copy of the codes of `data`'s nodes in `order`: what the copying
/// `Dataset::select_nodes` allocated and filled per run before the columns were shared.
fn copy_codes(data: &Dataset, order: &[usize]) -> Vec<Codes> {
    order.iter().map(|&v| data.codes(v).clone()).collect()
}

/// Part 4: per-run setup with shared columns against the copy it replaced.
fn shared_columns(data: &Dataset) {
    let setups = env("LEVERS_SETUPS", 1000) as u64;
    let bytes: usize = (0..data.n())
        .map(|v| match data.codes(v) {
            Codes::U8(c) => c.len(),
            Codes::U16(c) => 2 * c.len(),
        })
        .sum();
    let mut secs = [0.0f64; 2];
    for round in 0..2 {
        for (k, copy) in [true, false].into_iter().enumerate() {
            let (cpu, t) = (cpu_seconds(), Instant::now());
            let mut check = 0usize;
            for seed in 0..setups {
                let int = Internal::new(black_box(data), seed);
                if copy {
                    let codes = copy_codes(data, &int.order);
                    check += black_box(&codes).len();
                }
                check += black_box(&int).order[0];
            }
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
            black_box(check);
            secs[k] += wall;
            eprintln!(
                "setup, round {round}, {}: {setups} runs in {wall:.3} s wall, {cpu:.3} s CPU ({:.3} ms per run)",
                if copy { "copy (before)" } else { "shared (now)" },
                wall / setups as f64 * 1e3
            );
        }
    }
    // The same internal data either way: the view's columns are the outer columns.
    let int = Internal::new(data, 7);
    let codes = copy_codes(data, &int.order);
    assert!(
        (0..data.n()).all(|k| *int.data.codes(k) == codes[k]),
        "views differ"
    );
    let rss = status_kib("VmRSS");
    let held: Vec<Vec<Codes>> = (0..2)
        .map(|s| copy_codes(data, &Internal::new(data, s).order))
        .collect();
    let grown = status_kib("VmRSS").saturating_sub(rss);
    black_box(&held);
    eprintln!(
        "setup, copy / shared = {:.1} per run ({:.3} vs {:.4} ms); one copy holds {:.1} MiB, two held (2 threads) grew the RSS by {:.1} MiB",
        secs[0] / secs[1],
        secs[0] / 2.0 / setups as f64 * 1e3,
        secs[1] / 2.0 / setups as f64 * 1e3,
        bytes as f64 / (1 << 20) as f64,
        grown as f64 / 1024.0
    );
}

fn kernel_name(k: Kernel) -> &'static str {
    match k {
        Kernel::Lookup => "look-up",
        Kernel::HarleySeal => "harley-seal",
        Kernel::Vpopcnt => "vpopcnt",
    }
}

fn main() {
    let n = env("LEVERS_NODES", 200);
    let rounds = env("LEVERS_ROUNDS", 2);
    let seeds = env("LEVERS_SEEDS", 4) as u64;
    let net = alarm_like(n, n * 3 / 2, 3);
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();
    let parts = std::env::var("LEVERS_PARTS").unwrap_or_else(|_| "12345".into());
    if parts.contains('4') {
        shared_columns(&data);
    }
    if parts.contains('1') {
        kernels(&data, &cons, rounds);
    }
    if parts.contains('2') {
        selections(&data, &cons, seeds);
    }
    if parts.contains('3') {
        ensembles(&data, rounds);
    }
    if parts.contains('5') {
        draws_and_logs(&data, rounds);
    }
    if parts.contains('6') {
        second_round(&data, rounds);
    }
    if parts.contains('7') {
        ges_at_scale(rounds);
    }
    if parts.contains('8') {
        hc_addition_bounds(rounds);
    }
}

/// Part 8: hill climbing with the addition bounds off and on, cold then warm.
fn hc_addition_bounds(rounds: usize) {
    let n = env("LEVERS_HC_NODES", 200);
    let rows = env("LEVERS_GES_ROWS", 50_000);
    let net = alarm_like(n, n * 3 / 2, 1);
    let data = sample(&net, rows, 1).expect("sampling");
    let cons = Constraints::default();
    let warm = Scorer::new(&data, ScoreKind::Bic);
    for cold in [true, false] {
        if !cold {
            // Fill the shared cache with every family the runs score.
            let mut ctx = LearnContext::new(&warm, &cons).unwrap();
            ctx.seed = 1;
            Algo::from_name("hc").expect("hc").learn(&ctx).expect("hc");
        }
        let mut seen = Vec::new();
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        for _ in 0..rounds.max(1) {
            for (k, on) in [false, true].into_iter().enumerate() {
                bnlab::learn::hill_climb::set_addition_bounds(on);
                let fresh;
                let scorer = if cold {
                    fresh = Scorer::new(&data, ScoreKind::Bic);
                    &fresh
                } else {
                    &warm
                };
                let before = scorer.stats().misses;
                let mut ctx = LearnContext::new(scorer, &cons).unwrap();
                ctx.seed = 1;
                let (cpu, t) = (cpu_seconds(), Instant::now());
                let r = Algo::from_name("hc").expect("hc").learn(&ctx).expect("hc");
                let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
                let misses = scorer.stats().misses - before;
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                eprintln!(
                    "hc, {n} nodes, {rows} rows, {}, 2 threads, addition bounds {}: {wall:.2} s wall, {cpu:.2} s CPU, {} arcs, BIC {:.1}, {misses} local scores",
                    if cold { "cold" } else { "warm" },
                    if on { "on" } else { "off" },
                    r.dag.edge_count(),
                    r.score
                );
                seen.push((r.dag, r.score.to_bits(), if cold { misses } else { 0 }));
            }
        }
        bnlab::learn::hill_climb::set_addition_bounds(true);
        assert!(seen.windows(2).all(|w| w[0] == w[1]), "hc: results differ");
        eprintln!(
            "hc, {n} nodes, {}, addition bounds off / on: CPU {:.3}, wall {:.3} (same DAG, BIC bits{})",
            if cold { "cold" } else { "warm" },
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1],
            if cold { ", local scores" } else { "" }
        );
    }
}

/// Part 7's levers: `on` = the new path.
fn set_ges_lever(name: &str, on: bool) {
    match name {
        "extension" => bnlab::learn::ges::set_fast_extension(on),
        "grouped" => bnlab::learn::ges::set_grouped_inserts(on),
        "ges" => {
            set_ges_lever("extension", on);
            set_ges_lever("grouped", on);
        }
        other => panic!("unknown GES lever {other}"),
    }
}

/// Part 7: GES's levers on the scaling bench's case, cold runs off and on.
fn ges_at_scale(rounds: usize) {
    let n = env("LEVERS_GES_NODES", 300);
    let rows = env("LEVERS_GES_ROWS", 50_000);
    let lever = std::env::var("LEVERS_GES_LEVER").unwrap_or_else(|_| "ges".into());
    let net = alarm_like(n, n * 3 / 2, 1);
    let data = sample(&net, rows, 1).expect("sampling");
    let cons = Constraints::default();
    let mut seen = Vec::new();
    let mut cpu_sum = [0.0f64; 2];
    let mut wall_sum = [0.0f64; 2];
    for _ in 0..rounds.max(1) {
        for (k, on) in [false, true].into_iter().enumerate() {
            set_ges_lever(&lever, on);
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
            ctx.seed = 1;
            let (cpu, t) = (cpu_seconds(), Instant::now());
            let r = Algo::from_name("ges")
                .expect("ges")
                .learn(&ctx)
                .expect("ges");
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
            cpu_sum[k] += cpu;
            wall_sum[k] += wall;
            let misses = scorer.stats().misses;
            eprintln!(
                "ges, {n} nodes, {rows} rows, cold, 2 threads, {lever} {}: {wall:.2} s wall, {cpu:.2} s CPU, {} arcs, BIC {:.1}, {misses} local scores",
                if on { "on" } else { "off" },
                r.dag.edge_count(),
                r.score
            );
            seen.push((r.dag, r.score.to_bits(), misses));
        }
    }
    set_ges_lever(&lever, true);
    assert!(
        seen.windows(2)
            .all(|w| w[0].0 == w[1].0 && w[0].1 == w[1].1),
        "ges: results differ"
    );
    let same_misses = seen.windows(2).all(|w| w[0].2 == w[1].2);
    eprintln!(
        "ges, {n} nodes, {lever} off / on: CPU {:.3}, wall {:.3} (same DAG and BIC bits; local scores {})",
        cpu_sum[0] / cpu_sum[1],
        wall_sum[0] / wall_sum[1],
        if same_misses { "equal" } else { "differ" }
    );
}

/// Part 6's levers: `on` = the new path.
fn set_lever(name: &str, on: bool) {
    match name {
        "kernel" => set_kernel(if on {
            Kernel::Vpopcnt
        } else {
            Kernel::HarleySeal
        }),
        "batch" => bnlab::score::cache::set_batch_counting(on),
        "traces" => bnlab::learn::boss::set_trace_reuse(on),
        "wide" => bnlab::score::bitsets::set_wide_bitsets(on),
        "all" => {
            for lever in ["kernel", "batch", "traces", "wide"] {
                set_lever(lever, on);
            }
        }
        other => panic!("unknown lever {other}"),
    }
}

/// Part 6: this session's levers, alone and on plans (b) and (c).
fn second_round(data: &Dataset, rounds: usize) {
    let lever = std::env::var("LEVERS_LEVER").unwrap_or_else(|_| "kernel".into());
    if lever == "kernel" {
        let mut rng = bnlab::network::sample::rng_from_seed(3);
        let words = 20_000usize.div_ceil(64);
        let a: Vec<u64> = (0..words).map(|_| rng.random()).collect();
        let b: Vec<u64> = (0..words).map(|_| rng.random()).collect();
        let calls = 400_000;
        let mut per_call = [0.0f64; 2];
        for _ in 0..3 {
            for (k, kernel) in [Kernel::HarleySeal, Kernel::Vpopcnt]
                .into_iter()
                .enumerate()
            {
                set_kernel(kernel);
                let t = Instant::now();
                let mut sum = 0u64;
                for _ in 0..calls {
                    sum += u64::from(and_count(black_box(&a), black_box(&b)));
                }
                black_box(sum);
                per_call[k] += t.elapsed().as_secs_f64() / calls as f64 / 3.0;
            }
        }
        set_kernel(Kernel::Vpopcnt);
        eprintln!(
            "kernel, {words} words: harley-seal {:.1} ns, vpopcnt {:.1} ns per AND-popcount (ratio {:.2}; AVX-512 in use: {})",
            per_call[0] * 1e9,
            per_call[1] * 1e9,
            per_call[0] / per_call[1],
            bnlab::score::bitsets::uses_vpopcnt()
        );
    }
    // GES, one cold run (a fresh scorer each time), as `bnlab learn --algo ges`.
    let mut ges = Vec::new();
    let mut ges_cpu = [0.0f64; 2];
    for _ in 0..rounds.max(1) {
        for (k, on) in [false, true].into_iter().enumerate() {
            set_lever(&lever, on);
            let scorer = Scorer::new(data, ScoreKind::Bic);
            let cons = Constraints::default();
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            let (cpu, t) = (cpu_seconds(), Instant::now());
            let r = Algo::from_name("ges")
                .expect("ges")
                .learn(&ctx)
                .expect("ges");
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
            ges_cpu[k] += cpu;
            eprintln!(
                "ges, cold, 2 threads, {lever} {}: {wall:.2} s wall, {cpu:.2} s CPU, {} misses, BIC {:.1}",
                if on { "on" } else { "off" },
                scorer.stats().misses,
                r.score
            );
            ges.push((r.dag, r.score.to_bits()));
        }
    }
    set_lever(&lever, true);
    assert!(ges.windows(2).all(|w| w[0] == w[1]), "ges: results differ");
    eprintln!(
        "ges, {lever} off / on: CPU {:.3} (same DAG and BIC bits)",
        ges_cpu[0] / ges_cpu[1]
    );
    let runs = env("LEVERS_RUNS", 40);
    for plan in ["hc-bootstrap", "boss"] {
        let (algo, restarts, bootstrap) = if plan == "boss" {
            ("boss", runs, None)
        } else {
            ("hc", 1, Some(runs))
        };
        let spec = EnsembleSpec {
            runs: RunSettings {
                algo: Algo::from_name(algo).expect("learner"),
                score: ScoreKind::Bic,
                roots: Roots::Default,
                restarts,
                bootstrap,
                subsets: bnlab::ensemble::Subsets::All,
            },
            constraints: Constraints::default(),
            seed: 1,
        };
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        let mut matrices = Vec::new();
        for _ in 0..rounds.max(1) {
            for (k, on) in [false, true].into_iter().enumerate() {
                set_lever(&lever, on);
                let (wall, cpu, bits) = timed_ensemble(data, &spec);
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                eprintln!(
                    "{plan}, {runs} runs, 2 threads, {lever} {}: {wall:.2} s wall, {cpu:.2} s CPU",
                    if on { "on" } else { "off" }
                );
                matrices.push(bits);
            }
        }
        set_lever(&lever, true);
        assert!(
            matrices.windows(2).all(|w| w[0] == w[1]),
            "{plan}: matrices differ"
        );
        eprintln!(
            "{plan}, {lever} off / on: CPU {:.3}, wall {:.3} (identical matrices)",
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1]
        );
    }
}

/// Part 5: counted draws and the logarithm table, alone and in ensembles.
fn draws_and_logs(data: &Dataset, rounds: usize) {
    let n = data.n();
    let cons = Constraints::default();
    // 5a. Perturbed starts: hc's (2 × n / 2 moves from the empty DAG) and gs-mwst's (n / 2
    // from a tree: a random recursive tree here).
    let mut rng = bnlab::network::sample::rng_from_seed(9);
    let mut tree = Dag::new(n);
    for v in 1..n {
        let _ = tree.try_add_edge(rng.random_range(0..v), v);
    }
    let starts = env("LEVERS_STARTS", 20) as u64;
    for (name, base, moves) in [("hc", Dag::new(n), n), ("gs-mwst", tree, n / 2)] {
        let mut secs = [0.0f64; 2];
        let mut dags = [Vec::new(), Vec::new()];
        for _ in 0..rounds.max(1) {
            for (k, on) in [false, true].into_iter().enumerate() {
                set_counted_draws(on);
                let (cpu, t) = (cpu_seconds(), Instant::now());
                for seed in 0..starts {
                    let mut r = bnlab::network::sample::rng_from_seed(seed);
                    dags[k].push(perturb(&base, &cons, moves, &mut r));
                }
                let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
                secs[k] += cpu;
                eprintln!(
                    "{name} starts, {starts} × {moves} moves, {}: {wall:.3} s wall, {cpu:.3} s CPU ({:.2} ms per start)",
                    if on { "counted" } else { "listed" },
                    wall / starts as f64 * 1e3
                );
            }
        }
        set_counted_draws(true);
        assert!(dags[0] == dags[1], "{name}: the draws differ");
        eprintln!(
            "{name} starts, listed / counted CPU = {:.1} (the same {} DAGs)",
            secs[0] / secs[1],
            dags[0].len()
        );
    }
    // 5b. The logarithm table on the tables of random families.
    let families = env("LEVERS_FAMILIES", 4000);
    let tables: Vec<FamilyCounts> = (0..families)
        .map(|f| {
            let child = rng.random_range(0..n);
            let k = f % 4;
            let mut ps: Vec<usize> = Vec::new();
            while ps.len() < k {
                let p = rng.random_range(0..n);
                if p != child && !ps.contains(&p) {
                    ps.push(p);
                }
            }
            family_counts(data, child, &ps)
        })
        .collect();
    let mut secs = [0.0f64; 2];
    let mut bits = [Vec::new(), Vec::new()];
    for _ in 0..3 {
        for (k, on) in [false, true].into_iter().enumerate() {
            set_ln_table(on);
            let t = Instant::now();
            bits[k] = tables
                .iter()
                .map(|c| local_score(ScoreKind::Bic, black_box(c), 20_000.0).to_bits())
                .collect();
            secs[k] += t.elapsed().as_secs_f64();
        }
    }
    set_ln_table(true);
    assert!(bits[0] == bits[1], "the logarithm table changed a score");
    eprintln!(
        "BIC of {families} families: computed {:.2} µs, looked up {:.2} µs per family (ratio {:.2}, the same bits)",
        secs[0] / 3.0 / families as f64 * 1e6,
        secs[1] / 3.0 / families as f64 * 1e6,
        secs[0] / secs[1]
    );
    // 5c. Both in ensembles (levers 1 and 2 on in both).
    let runs = env("LEVERS_RUNS", 40);
    for plan in ["hc", "gs-mwst"] {
        let spec = plan_spec(data, plan, runs);
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        let mut matrices = Vec::new();
        for _ in 0..rounds.clamp(1, 2) {
            for (k, on) in [false, true].into_iter().enumerate() {
                set_counted_draws(on);
                set_ln_table(on);
                let (wall, cpu, bits) = timed_ensemble(data, &spec);
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                eprintln!(
                    "ensemble {plan}, {runs} runs, 2 threads, draws and logs {}: {wall:.2} s wall, {cpu:.2} s CPU",
                    if on { "on" } else { "off" }
                );
                matrices.push(bits);
            }
        }
        set_counted_draws(true);
        set_ln_table(true);
        assert!(
            matrices.windows(2).all(|w| w[0] == w[1]),
            "{plan}: matrices differ"
        );
        eprintln!(
            "ensemble {plan}, draws and logs off / on: CPU {:.3}, wall {:.3} (identical matrices)",
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1]
        );
    }
}

/// The spec of the hc plan (`runs` restarts) or the gs-mwst plan (the first `runs / 5`
/// nodes as roots × 5).
fn plan_spec(data: &Dataset, plan: &str, runs: usize) -> EnsembleSpec {
    let (roots, restarts) = if plan == "hc" {
        (Roots::Default, runs)
    } else {
        let k = (runs / 5).clamp(1, data.n());
        (Roots::List(data.names()[..k].to_vec()), 5)
    };
    EnsembleSpec {
        runs: RunSettings {
            roots,
            restarts,
            ..RunSettings::single(Algo::from_name(plan).expect("learner"), ScoreKind::Bic)
        },
        constraints: Constraints::default(),
        seed: 1,
    }
}

/// One ensemble on 2 threads with a shared cache: wall and CPU seconds and the edge
/// matrix's bits.
fn timed_ensemble(data: &Dataset, spec: &EnsembleSpec) -> (f64, f64, Vec<u64>) {
    let opts = RunOptions {
        threads: 2,
        cache: CacheMode::Shared,
    };
    let (cpu, t) = (cpu_seconds(), Instant::now());
    let r = run_ensemble(data, spec, &opts, None, None).expect("ensemble");
    let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
    let m = r
        .matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)
        .expect("matrix");
    (
        wall,
        cpu,
        m.share.iter().flatten().map(|x| x.to_bits()).collect(),
    )
}

/// Part 1: the popcount kernels, alone and in cold hill-climbing runs.
fn kernels(data: &Dataset, cons: &Constraints, rounds: usize) {
    // 1a. The kernel alone.
    let mut rng = bnlab::network::sample::rng_from_seed(3);
    let words = 20_000usize.div_ceil(64);
    let a: Vec<u64> = (0..words).map(|_| rng.random()).collect();
    let b: Vec<u64> = (0..words).map(|_| rng.random()).collect();
    let calls = 400_000;
    let mut per_call = [0.0f64; 2];
    for _ in 0..3 {
        for (k, kernel) in [Kernel::Lookup, Kernel::HarleySeal].into_iter().enumerate() {
            set_kernel(kernel);
            let t = Instant::now();
            let mut sum = 0u64;
            for _ in 0..calls {
                sum += u64::from(and_count(black_box(&a), black_box(&b)));
            }
            black_box(sum);
            per_call[k] += t.elapsed().as_secs_f64() / calls as f64 / 3.0;
        }
    }
    eprintln!(
        "kernel, {words} words: look-up {:.1} ns, harley-seal {:.1} ns per AND-popcount (look-up / harley-seal = {:.2})",
        per_call[0] * 1e9,
        per_call[1] * 1e9,
        per_call[0] / per_call[1]
    );

    // 1b. Cold hill-climbing runs with each kernel.
    let mut results = Vec::new();
    let mut cpu_sum = [0.0f64; 2];
    for round in 0..rounds {
        for (k, kernel) in [Kernel::Lookup, Kernel::HarleySeal].into_iter().enumerate() {
            set_kernel(kernel);
            let scorer = Scorer::new(data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, cons).unwrap();
            let (cpu, t) = (cpu_seconds(), Instant::now());
            let r = Algo::Hc(HcParams::default()).learn(&ctx).expect("hc");
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
            cpu_sum[k] += cpu;
            eprintln!(
                "cold hc, round {round}, {}: {wall:.2} s wall, {cpu:.2} s CPU, {} misses, BIC {:.1}, {} moves",
                kernel_name(kernel),
                scorer.stats().misses,
                r.score,
                r.iterations
            );
            results.push((r.dag, r.score.to_bits()));
        }
    }
    set_kernel(Kernel::Vpopcnt);
    assert!(results.windows(2).all(|w| w[0] == w[1]), "kernels differ");
    eprintln!(
        "cold hc CPU, look-up / harley-seal = {:.3} (same DAG and BIC bits in all {} runs)",
        cpu_sum[0] / cpu_sum[1],
        results.len()
    );
}

/// Part 2: the move selections on a warm cache, 1 and 2 threads.
fn selections(data: &Dataset, cons: &Constraints, seeds: u64) {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let run = |seed: u64| {
        let mut ctx = LearnContext::new(&scorer, cons).unwrap();
        ctx.seed = seed;
        Algo::Hc(HcParams::default()).learn(&ctx).expect("hc")
    };
    for seed in 1..=seeds {
        run(seed);
    }
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        for seed in 1..=seeds {
            let mut got = Vec::new();
            for (k, on) in [false, true].into_iter().enumerate() {
                set_move_pruning(on);
                let misses = scorer.stats().misses;
                let (cpu, t) = (cpu_seconds(), Instant::now());
                let r = pool.install(|| run(seed));
                let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                eprintln!(
                    "warm hc, {threads} thread(s), seed {seed}, {}: {wall:.3} s wall, {cpu:.3} s CPU, {} misses, BIC {:.1}, {} moves",
                    if on { "pruned" } else { "full scan" },
                    scorer.stats().misses - misses,
                    r.score,
                    r.iterations
                );
                got.push((r.dag, r.score.to_bits(), r.iterations));
            }
            assert!(got[0] == got[1], "seed {seed}: the selections differ");
        }
        set_move_pruning(true);
        eprintln!(
            "warm hc, {threads} thread(s), full scan / pruned: CPU {:.3}, wall {:.3} (same DAGs, BIC bits and moves)",
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1]
        );
    }
}

/// Part 3: both levers in ensembles.
fn ensembles(data: &Dataset, rounds: usize) {
    let runs = env("LEVERS_RUNS", 40);
    for plan in ["hc", "gs-mwst"] {
        let spec = plan_spec(data, plan, runs);
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        let mut matrices = Vec::new();
        for _ in 0..rounds.min(2) {
            for (k, on) in [false, true].into_iter().enumerate() {
                set_move_pruning(on);
                set_kernel(if on {
                    Kernel::HarleySeal
                } else {
                    Kernel::Lookup
                });
                let (wall, cpu, bits) = timed_ensemble(data, &spec);
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                eprintln!(
                    "ensemble {plan}, {} runs, 2 threads, levers {}: {wall:.2} s wall, {cpu:.2} s CPU",
                    spec.plan(data.names()).expect("plan").runs.len(),
                    if on { "on" } else { "off" }
                );
                matrices.push(bits);
            }
        }
        set_move_pruning(true);
        set_kernel(Kernel::Vpopcnt);
        assert!(
            matrices.windows(2).all(|w| w[0] == w[1]),
            "{plan}: matrices differ"
        );
        eprintln!(
            "ensemble {plan}, levers off / on: CPU {:.3}, wall {:.3} (identical matrices)",
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1]
        );
    }
}
