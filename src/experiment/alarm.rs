//! Issue 13's ALARM goal: on seven 20 000-row samples of ALARM (`bnlab sample
//! data/networks/alarm.bif -n 20000 --seed S`, S = 1..7; benches/README.md compares hc with
//! pyAgrum on the same samples), each in a seeded random column order, do GES and
//! `tabu --restarts 20` reach the BIC of the true DAG? Issue 25 adds BOSS (goal: the true
//! DAG's BIC on every sample) and asks why GES stops below the truth: table `ges_end` lists,
//! at GES's end, the true arcs it misses, the best valid insertion and deletion left on its
//! class ([`ges::best_operators`]) and the best insertion of each missed arc. hc and plain
//! tabu are listed for comparison. Every learner runs on a cold score cache of its own.

use rayon::prelude::*;

use crate::data::csv::{discrete_from_raw, RawCsv};
use crate::data::dataset::Dataset;
use crate::experiment::{
    dag_by_name, learn_cold, require_file, yes_no, Cell, Options, Report, Table,
};
use crate::learn::boss::BossParams;
use crate::learn::hill_climb::{improvement_epsilon, TabuParams};
use crate::learn::{ges, Algo, Constraints};
use crate::network::bayesnet::BayesNet;
use crate::network::bif::read_bif;
use crate::network::compare::compare;
use crate::network::cpdag::cpdag;
use crate::network::sample::sample_csv_to;
use crate::score::{ScoreKind, Scorer};
use crate::{Error, Result};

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
        ("boss", Algo::Boss(BossParams::default())),
        (
            "boss --starts 1",
            Algo::Boss(BossParams {
                starts: 1,
                ..Default::default()
            }),
        ),
        ("hc", Algo::Hc(Default::default())),
        ("tabu", Algo::Tabu(Default::default())),
    ]
}

/// The learners whose results the goals are about (indices into [`learners`]): GES and
/// tabu with restarts (issue 13: at least 5 of 7), BOSS (issue 25: 7 of 7).
pub const GOAL_LEARNERS: [usize; 3] = [0, 1, 2];

/// What is left at the end of GES on one sample (table `ges_end`).
struct GesEnd {
    /// True arcs whose pair GES leaves non-adjacent, by name, with the best valid
    /// insertion's score change for the pair (either direction), if any is valid.
    missed: Vec<(String, String, Option<f64>)>,
    /// The best valid insertion and deletion on GES's final class.
    best_insert: Option<f64>,
    best_delete: Option<f64>,
    /// The improvement epsilon at GES's score.
    eps: f64,
}

/// The end of GES on `data` ([`GesEnd`]), from its DAG `dag` (on `data`'s nodes).
fn ges_end(
    data: &Dataset,
    dag: &crate::network::dag::Dag,
    truth_arcs: &[(String, String)],
) -> Result<GesEnd> {
    let sc = Scorer::new(data, ScoreKind::Bic);
    let cons = Constraints::default();
    let class = cpdag(dag);
    let (ins, del) = ges::best_operators(&sc, &cons, &class);
    let mut missed = Vec::new();
    for (a, b) in truth_arcs {
        let (x, y) = (data.require(a)?, data.require(b)?);
        if class.adjacent(x, y) {
            continue;
        }
        let best = [(x, y), (y, x)]
            .iter()
            .filter_map(|&(u, v)| ges::best_insert(&sc, &cons, &class, u, v))
            .map(|o| o.delta)
            .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))));
        missed.push((a.clone(), b.clone(), best));
    }
    Ok(GesEnd {
        missed,
        best_insert: ins.map(|o| o.delta),
        best_delete: del.map(|o| o.delta),
        eps: improvement_epsilon(sc.total(dag)),
    })
}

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

/// Per sample: the true DAG's BIC and, per learner, (BIC, SHD, CPDAG SHD, seconds).
type Row = (f64, Vec<(f64, usize, usize, f64)>);

/// Every learner on every sample, learned once for all three tables.
struct Samples {
    rows: usize,
    seeds: Vec<u64>,
    algos: Vec<(&'static str, Algo)>,
    /// Per sample seed, in order.
    res: Vec<Row>,
    /// Per sample seed, where GES (the first learner) stopped.
    ends: Vec<GesEnd>,
}

/// Samples ALARM and runs every learner on each sample (in its own shuffled column order).
fn learn_samples(o: &Options) -> Result<(BayesNet, Samples)> {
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
    let truth_arcs: Vec<(String, String)> = truth
        .edges()
        .iter()
        .map(|&(a, b)| (names[a].clone(), names[b].clone()))
        .collect();
    let res: Vec<(Row, GesEnd)> = seeds
        .par_iter()
        .map(|&s| -> Result<(Row, GesEnd)> {
            let canonical = sampled(&net, rows, s)?.aligned_to(&names)?;
            let truth_bic = Scorer::new(&canonical, ScoreKind::Bic).total(&truth);
            let data = o.shuffled(&canonical, s);
            let mut out = Vec::new();
            let mut end = None;
            for (k, (_, algo)) in algos.iter().enumerate() {
                let (dag, bic, secs) = learn_cold(&data, algo, o.seed)?;
                if k == 0 {
                    end = Some(ges_end(&data, &dag, &truth_arcs)?);
                }
                let dag = dag_by_name(&dag, data.names(), &names)?;
                let c = compare(&dag, &truth)?;
                out.push((bic, c.shd, c.cpdag_shd, secs));
            }
            let end = end.ok_or_else(|| Error::internal("alarm: ges must be the first learner"))?;
            Ok(((truth_bic, out), end))
        })
        .collect::<Result<_>>()?;
    let (res, ends): (Vec<Row>, Vec<GesEnd>) = res.into_iter().unzip();
    Ok((
        net,
        Samples {
            rows,
            seeds,
            algos,
            res,
            ends,
        },
    ))
}

/// Table alarm_bic: each learner's BIC, SHD and time per sample.
fn bic_table(s: &Samples) -> Table {
    let (rows, seeds, algos, res) = (s.rows, &s.seeds, &s.algos, &s.res);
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
    t
}

/// Table alarm_summary: the samples on which each learner reaches the true DAG's BIC, and
/// the goal notes of issues 13 and 25.
fn summary_table(s: &Samples) -> (Table, Vec<String>) {
    let (rows, seeds, algos, res) = (s.rows, &s.seeds, &s.algos, &s.res);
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
    let goal: Vec<String> = GOAL_LEARNERS[..2]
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
    let boss = GOAL_LEARNERS[2];
    let slowest = res.iter().map(|r| r.1[boss].3).fold(0.0, f64::max);
    let notes = vec![
        format!(
            "Goal (issue 13): GES and tabu --restarts 20 reach the true DAG's BIC on at least {need} of the {n} samples: {}.",
            goal.join("; ")
        ),
        format!(
            "Goal (issue 25): BOSS reaches the true DAG's BIC on {n} of {n} samples: {} of {n} ({}); its slowest run took {slowest:.2} s (goal: under 2 s; load dependent).",
            reached[boss],
            if reached[boss] == n { "met" } else { "not met" }
        ),
    ];
    (sum, notes)
}

/// Table ges_end: what is left at the end of GES, and its note.
fn ges_end_table(s: &Samples) -> (Table, String) {
    let (seeds, res, ends) = (&s.seeds, &s.res, &s.ends);
    let n = seeds.len();
    let mut ge = Table::new(
        "ges_end",
        "ALARM: what is left at the end of GES (its final class, data of table alarm_bic)"
            .to_string(),
        &[
            "sample seed",
            "GES BIC − true",
            "true arcs missed",
            "best insertion left",
            "best deletion left",
            "missed arcs (best insertion of the pair)",
        ],
    );
    let mut bugs = 0;
    for (k, &s) in seeds.iter().enumerate() {
        let e = &ends[k];
        let opt = |d: Option<f64>| d.map_or(Cell::Missing, |d| Cell::Num(d, 1));
        if e.best_insert.is_some_and(|d| d > e.eps) || e.best_delete.is_some_and(|d| d > e.eps) {
            bugs += 1;
        }
        let arcs: Vec<String> = e
            .missed
            .iter()
            .map(|(a, b, d)| match d {
                Some(d) => format!("{a}→{b} ({d:.1})"),
                None => format!("{a}→{b} (none valid)"),
            })
            .collect();
        ge.push(vec![
            Cell::Int(s as i64),
            Cell::Num(res[k].1[0].0 - res[k].0, 1),
            e.missed.len().into(),
            opt(e.best_insert),
            opt(e.best_delete),
            arcs.join(", ").into(),
        ]);
    }
    ge.note("`best insertion left` / `best deletion left`: the largest score change of any valid Insert(X, Y, T) / Delete(X, Y, H) on GES's final CPDAG (Chickering's validity conditions, every T / H tried); a positive value above the improvement epsilon would mean GES stopped too early (a bug). The missed arcs' figures are the best valid insertion of that pair in either direction: negative means joining the pair alone lowers the BIC.");
    let missed: Vec<&(String, String, Option<f64>)> = ends.iter().flat_map(|e| &e.missed).collect();
    let lowering = missed
        .iter()
        .filter(|m| m.2.is_none_or(|d| d <= 0.0))
        .count();
    let note = if bugs == 0 {
        format!(
            "GES's end (table ges_end): on every sample no valid insertion or deletion improves the BIC, so GES stops at a local optimum of its own operators and the truth's higher BIC is out of its reach by single steps (GES's greediness, not a missed step). Of the {} missed true arcs, {lowering} lower the BIC when inserted alone into GES's class.",
            missed.len()
        )
    } else {
        format!("GES's end (table ges_end): on {bugs} of {n} samples an improving operator is left: a bug.")
    };
    (ge, note)
}

/// Runs the experiment: one function per table of the report, in its order.
pub fn run(o: &Options) -> Result<Report> {
    let (net, s) = learn_samples(o)?;
    let t = bic_table(&s);
    let (sum, mut notes) = summary_table(&s);
    let (ge, note) = ges_end_table(&s);
    notes.push(note);
    let (truth, rows, seeds) = (&net.dag, s.rows, &s.seeds);
    Ok(Report {
        name: "alarm".into(),
        title: "ALARM (issues 13 and 25): do GES, tabu with restarts and BOSS reach the true DAG's BIC, and where does GES stop?".into(),
        settings: vec![
            format!(
                "network data/networks/alarm.bif (37 nodes, {} arcs), {rows} rows, sample seeds {seeds:?}, learner seed {}",
                truth.edge_count(),
                o.seed
            ),
            o.columns_setting(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![t, sum, ge],
        notes,
        seconds: 0.0,
    })
}
