//! CSV loading: an ALARM sample (37 columns, seed 1) read straight into codes, without a
//! network (states from the data), with the network's declared states, and as a mixed table
//! (numbers kept where every cell is one). `LOAD_BENCH_ROWS=N` sets the rows (default
//! 200 000, about 42 MB); `cargo bench --bench load`.
//!
//! Peak memory is measured outside criterion, with `/usr/bin/time -f %M bnlab score` on a
//! file from `bnlab sample` (see benches/README.md, "CSV loading").

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use criterion::{criterion_group, criterion_main, Criterion};

use bnlab::data::csv::{read_discrete, write_discrete_file};
use bnlab::data::mixed::MixedTable;
use bnlab::network::{bif::read_bif, sample::sample};

fn bench(c: &mut Criterion) {
    let rows: usize = std::env::var("LOAD_BENCH_ROWS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200_000);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let net = read_bif(root.join("data/networks/alarm.bif")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("alarm.csv");
    write_discrete_file(&sample(&net, rows, 1).unwrap(), &path).unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();
    eprintln!("load bench: {rows} rows, {bytes} bytes");
    let mut g = c.benchmark_group("load");
    g.sample_size(10);
    g.bench_function(format!("alarm_{rows}_states_from_data"), |b| {
        b.iter(|| read_discrete(&path, None).unwrap())
    });
    g.bench_function(format!("alarm_{rows}_network_states"), |b| {
        b.iter(|| read_discrete(&path, Some(&net)).unwrap())
    });
    g.bench_function(format!("alarm_{rows}_mixed_table"), |b| {
        b.iter(|| MixedTable::read(&path).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
