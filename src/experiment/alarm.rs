//! Issue 13's ALARM goal: on seven 20 000-row samples of ALARM (`bnlab sample
//! data/networks/alarm.bif -n 20000 --seed S`, S = 1..7; benches/README.md compares hc with
//! pyAgrum on the same samples), each in a seeded random column order, do GES and
//! `tabu --restarts 20` reach the BIC of the true DAG? hc and plain tabu are listed for
//! comparison. Every learner runs on a cold score cache of its own.

use rayon::prelude::*;

use crate::data::csv::{discrete_from_raw, RawCsv};
use crate::data::dataset::Dataset;
use crate::experiment::{
    dag_by_name, learn_cold, require_file, yes_no, Cell, Options, Report, Table,
};
use crate::learn::hill_climb::TabuParams;
use crate::learn::Algo;
use crate::network::bayesnet::BayesNet;
use crate::network::bif::read_bif;
use crate::network::compare::compare;
use crate::network::sample::sample_csv_to;
use crate::score::{ScoreKind, Scorer};
use crate::Result;

/// The learners compared: (label, algorithm).
pub fn learners() -> Vec<(&'static str, Algo)> {
    vec![
        ("ges", Algo::Ges(Default::default())),
        (
            "tabu --restarts 20",
            Algo::Tabu(TabuParams {
                restarts: 20,
                ..Default::default()
            }),
        ),
        ("hc", Algo::Hc(Default::default())),
        ("tabu", Algo::Tabu(Default::default())),
    ]
}

/// The learners whose results the goal is about (indices into [`learners`]).
pub const GOAL_LEARNERS: [usize; 2] = [0, 1];

/// The data set `bnlab sample NET -n rows --seed seed` writes, read back as a user would
/// (states as observed in the CSV, in the network's order).
pub fn sampled(net: &BayesNet, rows: usize, seed: u64) -> Result<Dataset> {
    let mut csv = Vec::new();
    sample_csv_to(net, rows, seed, &mut csv)?;
    discrete_from_raw(&RawCsv::parse("alarm.csv", &csv[..])?, Some(net))
}

/// A learned DAG's BIC counts as the true DAG's when it is within this much of it (rounding
/// of the per-family sums).
pub const BIC_TOLERANCE: f64 = 1e-6;

/// Runs the experiment.
// Not split: a linear recipe, one block per table of the report in its order, sharing one data set and its matrices.
pub fn run(o: &Options) -> Result<Report> {
    let p = o.data("networks/alarm.bif");
    require_file(&p)?;
    let net = read_bif(&p)?;
    let truth = net.dag.clone();
    let names = net.names();
    let (rows, seeds): (usize, Vec<u64>) = if o.quick {
        (5_000, vec![1, 2])
    } else {
        (20_000, (1..=7).collect())
    };
    let algos = learners();
    // Per sample: the true DAG's BIC and, per learner, (BIC, SHD, CPDAG SHD, seconds).
    type Row = (f64, Vec<(f64, usize, usize, f64)>);
    let res: Vec<Row> = seeds
        .par_iter()
        .map(|&s| -> Result<Row> {
            let canonical = sampled(&net, rows, s)?.aligned_to(&names)?;
            let truth_bic = Scorer::new(&canonical, ScoreKind::Bic).total(&truth);
            let data = o.shuffled(&canonical, s);
            let mut out = Vec::new();
            for (_, algo) in &algos {
                let (dag, bic, secs) = learn_cold(&data, algo, o.seed)?;
                let dag = dag_by_name(&dag, data.names(), &names)?;
                let c = compare(&dag, &truth)?;
                out.push((bic, c.shd, c.cpdag_shd, secs));
            }
            Ok((truth_bic, out))
        })
        .collect::<Result<_>>()?;

    let mut t = Table::new(
        "alarm_bic",
        format!(
            "ALARM, {rows} rows (columns shuffled): BIC of each learner's DAG vs the true DAG's"
        ),
        &[
            "sample seed",
            "learner",
            "BIC",
            "BIC − true",
            "reaches true BIC",
            "SHD",
            "CPDAG SHD",
            "seconds",
        ],
    );
    for (k, &s) in seeds.iter().enumerate() {
        let (tb, out) = &res[k];
        t.push(vec![
            Cell::Int(s as i64),
            "(true DAG)".into(),
            Cell::Num(*tb, 1),
            Cell::Num(0.0, 1),
            Cell::Missing,
            0usize.into(),
            0usize.into(),
        ]);
        for (j, (label, _)) in algos.iter().enumerate() {
            let (bic, shd, cshd, secs) = out[j];
            t.push(vec![
                Cell::Int(s as i64),
                (*label).into(),
                Cell::Num(bic, 1),
                Cell::Num(bic - tb, 1),
                yes_no(bic >= tb - BIC_TOLERANCE),
                shd.into(),
                cshd.into(),
                Cell::Num(secs, 3),
            ]);
        }
    }
    t.note("`seconds`: wall time of one run on a cold score cache of its own (load dependent, not reproducible); every other column is. The samples are exactly what `bnlab sample data/networks/alarm.bif -n ROWS --seed S` writes; the BIC is over the states observed in each sample.");

    let mut sum = Table::new(
        "alarm_summary",
        format!("ALARM, {rows} rows: samples on which each learner reaches the true DAG's BIC"),
        &[
            "learner",
            "reaches true BIC",
            "mean BIC − true",
            "mean SHD",
            "mean CPDAG SHD",
        ],
    );
    let n = seeds.len();
    let mut reached = Vec::new();
    for (j, (label, _)) in algos.iter().enumerate() {
        let k = res
            .iter()
            .filter(|(tb, o)| o[j].0 >= tb - BIC_TOLERANCE)
            .count();
        reached.push(k);
        let mean = |f: &dyn Fn(&Row) -> f64| res.iter().map(f).sum::<f64>() / n as f64;
        sum.push(vec![
            (*label).into(),
            format!("{k} of {n}").into(),
            Cell::Num(mean(&|r| r.1[j].0 - r.0), 1),
            Cell::Num(mean(&|r| r.1[j].1 as f64), 2),
            Cell::Num(mean(&|r| r.1[j].2 as f64), 2),
        ]);
    }
    let need = (5 * n).div_ceil(7);
    let goal: Vec<String> = GOAL_LEARNERS
        .iter()
        .map(|&j| {
            format!(
                "{} {} of {n} ({})",
                algos[j].0,
                reached[j],
                if reached[j] >= need { "met" } else { "not met" }
            )
        })
        .collect();
    let notes = vec![format!(
        "Goal (issue 13): GES and tabu --restarts 20 reach the true DAG's BIC on at least {need} of the {n} samples: {}.",
        goal.join("; ")
    )];
    Ok(Report {
        name: "alarm".into(),
        title: "ALARM (issue 13 goal): do GES and tabu with restarts reach the true DAG's BIC?".into(),
        settings: vec![
            format!(
                "network data/networks/alarm.bif (37 nodes, {} arcs), {rows} rows, sample seeds {seeds:?}, learner seed {}",
                truth.edge_count(),
                o.seed
            ),
            o.columns_setting(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![t, sum],
        notes,
        seconds: 0.0,
    })
}
