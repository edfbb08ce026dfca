//! Thesis §3.3.2: the car trouble-shooter network — the decomposition edge matrix at 6 000
//! rows (three covering subsets of 8 of the 12 nodes, GS+MWST from every root) and the
//! thresholded all-roots DAG at 15 000 rows, compared with `data/car/car.bif`; plus what
//! hc and tabu (single runs and restart ensembles) find, threshold sweeps and a per-root
//! breakdown that explains why some roots miss the two v-structures.

use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::ensemble::{Counting, EdgeMatrix, Presence, Roots, Subsets, Weighting};
use crate::experiment::{
    arc_list, ensemble_run, job_seed, percent, require_file, threshold, threshold_with, Cell,
    Options, Report, Table,
};
use crate::learn::gs_mwst::GsMwstParams;
use crate::learn::hill_climb::HcParams;
use crate::learn::{Algo, Constraints, LearnContext};
use crate::network::bayesnet::BayesNet;
use crate::network::bif::read_bif;
use crate::network::compare::compare;
use crate::network::dag::Dag;
use crate::network::sample::sample;
use crate::score::{ScoreKind, Scorer};
use crate::Result;

/// Thresholds of the sweeps.
pub const SWEEP: [f64; 7] = [0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0];

/// The car network.
pub fn load(o: &Options) -> Result<BayesNet> {
    let p = o.data("car/car.bif");
    require_file(&p)?;
    read_bif(&p)
}

/// The ensembles compared on one data set: (label, algorithm, roots, restarts, subsets).
pub fn ensembles() -> Vec<(&'static str, Algo, Roots, usize, Subsets)> {
    vec![
        (
            "gs-mwst all roots",
            Algo::GsMwst(GsMwstParams::default()),
            Roots::All,
            1,
            Subsets::All,
        ),
        (
            "gs-mwst all roots, cover 8",
            Algo::GsMwst(GsMwstParams::default()),
            Roots::All,
            1,
            Subsets::Cover { size: 8 },
        ),
        (
            "hc, 12 restarts",
            Algo::Hc(HcParams::default()),
            Roots::Default,
            12,
            Subsets::All,
        ),
        (
            "tabu, 12 restarts",
            Algo::Tabu(Default::default()),
            Roots::Default,
            12,
            Subsets::All,
        ),
    ]
}

fn single(data: &Dataset, algo: Algo, seed: u64) -> Result<(Dag, f64)> {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let c = Constraints::default();
    let mut ctx = LearnContext::new(&scorer, &c);
    ctx.seed = seed;
    let r = algo.learn(&ctx)?;
    Ok((r.dag, r.score))
}

/// A v-structure a → c ← b as (a, c, b).
pub type VStructure = (usize, usize, usize);

/// The v-structures a → c ← b of `truth` that `dag` has too, and those it misses.
pub fn v_structures(dag: &Dag, truth: &Dag) -> (Vec<VStructure>, Vec<VStructure>) {
    let mut found = Vec::new();
    let mut missed = Vec::new();
    for c in 0..truth.n() {
        let p = truth.parents(c);
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let (a, b) = (p[i], p[j]);
                if truth.adjacent(a, b) {
                    continue;
                }
                let v = (a, c, b);
                if dag.has_edge(a, c) && dag.has_edge(b, c) && !dag.adjacent(a, b) {
                    found.push(v);
                } else {
                    missed.push(v);
                }
            }
        }
    }
    (found, missed)
}

fn vs_text(names: &[String], v: &[VStructure]) -> String {
    if v.is_empty() {
        return "–".into();
    }
    v.iter()
        .map(|&(a, c, b)| format!("{}→{}←{}", names[a], names[c], names[b]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The edge matrix in percent (row = from, column = to), true arcs listed in a note.
pub fn matrix_table(id: &str, title: String, m: &EdgeMatrix, truth: &Dag) -> Table {
    let mut cols = vec!["from \\ to".to_string()];
    cols.extend(m.names.iter().cloned());
    let mut t = Table::with_columns(id, title, cols);
    for i in 0..m.n() {
        let mut row: Vec<Cell> = vec![m.names[i].clone().into()];
        for j in 0..m.n() {
            row.push(if i == j {
                Cell::Missing
            } else {
                Cell::Num(100.0 * m.share[i][j], 0)
            });
        }
        t.push(row);
    }
    t.note(format!(
        "Percent of the runs covering both nodes that contain the arc ({} runs). True arcs: {}.",
        m.runs,
        arc_list(&m.names, &truth.edges())
    ));
    t
}

fn cmp_row(
    label: &str,
    rows: usize,
    t: Option<f64>,
    dag: &Dag,
    truth: &Dag,
    thesis: &str,
) -> Result<Vec<Cell>> {
    let c = compare(dag, truth)?;
    Ok(vec![
        label.into(),
        rows.into(),
        t.map_or(Cell::Missing, |x| Cell::Num(x, 2)),
        c.shd.into(),
        c.missing.into(),
        c.extra.into(),
        c.reversed.into(),
        (if c.exact { "yes" } else { "no" }).into(),
        c.cpdag_shd.into(),
        thesis.into(),
    ])
}

/// Runs the experiment.
pub fn run(o: &Options) -> Result<Report> {
    let net = load(o)?;
    let truth = net.dag.clone();
    let names = net.names();
    let d6 = sample(&net, 6_000, job_seed(o.seed, 6_000))?;
    let d15 = sample(&net, 15_000, job_seed(o.seed, 15_000))?;
    let mut tables = Vec::new();
    let mut notes = Vec::new();

    // 1. The decomposition edge matrix at 6 000 rows.
    let r6 = ensemble_run(
        &d6,
        Algo::GsMwst(GsMwstParams::default()),
        Roots::All,
        1,
        Subsets::Cover { size: 8 },
        o.seed,
        o.threads,
    )?;
    let m6 = r6.matrix(names.clone(), Weighting::Uniform, Counting::Dag)?;
    let mut mt = matrix_table(
        "edge_matrix_6000",
        format!(
            "Car, 6 000 rows: edge matrix of GS+MWST from every root on {} covering subsets of 8 nodes (%)",
            r6.plan.subsets.len()
        ),
        &m6,
        &truth,
    );
    mt.note(format!(
        "Subsets: {}.",
        r6.plan
            .subsets
            .iter()
            .map(|s| format!(
                "{{{}}}",
                s.iter()
                    .map(|&v| names[v].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    tables.push(mt);

    // 2. Summary: thresholded DAGs and single learners.
    let mut sum = Table::new(
        "summary",
        "Car: learned DAG vs the truth",
        &[
            "method",
            "rows",
            "threshold",
            "SHD",
            "missing",
            "extra",
            "reversed",
            "exact",
            "CPDAG SHD",
            "thesis",
        ],
    );
    sum.push(cmp_row(
        "gs-mwst all roots, cover 8",
        6_000,
        Some(0.75),
        &threshold(&m6, 0.75)?,
        &truth,
        "–",
    )?);
    sum.push(cmp_row(
        "gs-mwst all roots, cover 8, undirected presence",
        6_000,
        Some(0.75),
        &threshold_with(&m6, 0.75, Presence::Undirected)?,
        &truth,
        "–",
    )?);
    let mut sweep_cols = vec!["threshold".to_string()];
    let mut sweep_dags: Vec<Vec<usize>> = Vec::new();
    let mut all_roots_15: Option<crate::ensemble::EnsembleResult> = None;
    for (label, algo, roots, restarts, subsets) in ensembles() {
        let r = ensemble_run(&d15, algo, roots, restarts, subsets, o.seed, o.threads)?;
        let m = r.matrix(names.clone(), Weighting::Uniform, Counting::Dag)?;
        let thesis = if label == "gs-mwst all roots" {
            "exact"
        } else {
            "–"
        };
        sum.push(cmp_row(
            &format!("{label} ({} runs)", r.plan.runs.len()),
            15_000,
            Some(0.75),
            &threshold(&m, 0.75)?,
            &truth,
            thesis,
        )?);
        if label == "gs-mwst all roots" {
            sum.push(cmp_row(
                &format!("{label} ({} runs), undirected presence", r.plan.runs.len()),
                15_000,
                Some(0.75),
                &threshold_with(&m, 0.75, Presence::Undirected)?,
                &truth,
                thesis,
            )?);
        }
        sweep_cols.push(label.to_string());
        let mut col = Vec::new();
        for &t in &SWEEP {
            col.push(compare(&threshold(&m, t)?, &truth)?.shd);
        }
        sweep_dags.push(col);
        if label == "gs-mwst all roots" {
            all_roots_15 = Some(r);
        }
    }
    for (label, algo) in [
        ("hc (single run)", Algo::Hc(HcParams::default())),
        ("tabu (single run)", Algo::Tabu(Default::default())),
        (
            "gs-mwst root BatteryAge (single run)",
            Algo::GsMwst(GsMwstParams::default()),
        ),
        ("exact", Algo::Exact(Default::default())),
    ] {
        let (dag, _) = single(&d15, algo, o.seed)?;
        sum.push(cmp_row(label, 15_000, None, &dag, &truth, "–")?);
    }
    tables.push(sum);

    // 3. Threshold sweep.
    let mut sw = Table::with_columns(
        "threshold_sweep",
        "Car, 15 000 rows: SHD of the thresholded DAG by threshold",
        sweep_cols,
    );
    for (k, &t) in SWEEP.iter().enumerate() {
        let mut row = vec![Cell::Num(t, 2)];
        row.extend(sweep_dags.iter().map(|c| Cell::from(c[k])));
        sw.push(row);
    }
    tables.push(sw);

    // 4. Per root.
    let r15 = all_roots_15.expect("the first ensemble is gs-mwst all roots");
    let mut pr = Table::new(
        "per_root",
        "Car, 15 000 rows: GS+MWST from each root",
        &["root", "SHD", "BIC", "true v-structures found", "missed"],
    );
    let mut best = f64::NEG_INFINITY;
    let mut exact_roots = 0;
    for (spec, out) in r15.plan.runs.iter().zip(&r15.outcomes) {
        if let crate::ensemble::Outcome::Done { dag, score, .. } = out {
            let (f, m) = v_structures(dag, &truth);
            let shd = compare(dag, &truth)?.shd;
            exact_roots += usize::from(shd == 0);
            best = best.max(*score);
            pr.push(vec![
                names[spec.root.unwrap_or(0)].clone().into(),
                shd.into(),
                Cell::Num(*score, 1),
                vs_text(&names, &f).into(),
                vs_text(&names, &m).into(),
            ]);
        }
    }
    let truth_bic = Scorer::new(&d15, ScoreKind::Bic).total(&truth);
    pr.note(format!(
        "BIC of the true DAG on these data: {truth_bic:.1}; best run: {best:.1}. {exact_roots} of {} roots give the exact DAG.",
        r15.plan.runs.len()
    ));
    tables.push(pr);

    // 5. Repeated fresh data sets.
    let reps = if o.quick { 2 } else { 10 };
    let methods = [
        "gs-mwst all roots ≥0.75",
        "gs-mwst all roots ≥0.75, score-weighted",
        "gs-mwst all roots ≥0.75, undirected presence",
        "hc",
        "tabu",
    ];
    let res: Vec<Vec<usize>> = (0..reps)
        .into_par_iter()
        .map(|k| -> Result<Vec<usize>> {
            let s = job_seed(o.seed ^ 0xCA2, k);
            let d = sample(&net, 15_000, s)?;
            let r = ensemble_run(
                &d,
                Algo::GsMwst(GsMwstParams::default()),
                Roots::All,
                1,
                Subsets::All,
                s,
                1,
            )?;
            let a = threshold(
                &r.matrix(names.clone(), Weighting::Uniform, Counting::Dag)?,
                0.75,
            )?;
            let b = threshold(
                &r.matrix(names.clone(), Weighting::Score, Counting::Dag)?,
                0.75,
            )?;
            let u = threshold_with(
                &r.matrix(names.clone(), Weighting::Uniform, Counting::Dag)?,
                0.75,
                Presence::Undirected,
            )?;
            let (h, _) = single(&d, Algo::Hc(HcParams::default()), s)?;
            let (tb, _) = single(&d, Algo::Tabu(Default::default()), s)?;
            [a, b, u, h, tb]
                .iter()
                .map(|g| Ok(compare(g, &truth)?.shd))
                .collect()
        })
        .collect::<Result<_>>()?;
    let mut rep = Table::new(
        "repeated",
        format!("Car: {reps} fresh data sets of 15 000 rows"),
        &["method", "% exact", "mean SHD", "max SHD"],
    );
    for (k, m) in methods.iter().enumerate() {
        let shd: Vec<usize> = res.iter().map(|r| r[k]).collect();
        rep.push(vec![
            (*m).into(),
            Cell::Num(percent(shd.iter().filter(|&&x| x == 0).count(), reps), 0),
            Cell::Num(shd.iter().sum::<usize>() as f64 / reps as f64, 2),
            shd.iter().copied().max().unwrap_or(0).into(),
        ]);
    }
    tables.push(rep);

    notes.push("The thesis reports the all-roots GS+MWST DAG at threshold 75 % exact at 15 000 rows. With the thesis's (directed) rule bnlab's all-roots DAG misses one arc, BatteryAge→Battery: it is in every run, but it is a reversible arc of CAR's equivalence class (no score-equivalent score can orient it), and the runs orient it by their root, 8 of 12 one way, so neither direction reaches 75 %. The undirected presence rule (bnlearn's averaged.network: keep a pair whose share in either direction is ≥ t, in its majority direction) keeps it and gives the true DAG, at 15 000 rows and at 6 000 rows with the cover of 8; table repeated shows how often over fresh data sets. Roots whose MWST orients the fuel branch away from FuelSubsys / Starts can still miss a v-structure (table per_root): greedy search would need two consecutive zero-gain reversals to turn a chain into a collider.".into());
    Ok(Report {
        name: "car".into(),
        title: "Car (thesis §3.3.2): decomposition edge matrix and thresholded DAG".into(),
        settings: vec![
            format!("network data/car/car.bif (12 binary nodes, 9 arcs); data sampled with seeds derived from seed {}", o.seed),
            "score BIC; ensembles run on the deterministic ensemble runner".into(),
            format!("mode: {} ({reps} repeated data sets)", if o.quick { "quick" } else { "full" }),
        ],
        tables,
        notes,
        seconds: 0.0,
    })
}
