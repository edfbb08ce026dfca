//! Thesis §3.3.2: the car trouble-shooter network — the decomposition edge matrix at 6 000
//! rows (three covering subsets of 8 of the 12 nodes, GS+MWST from every root) and the
//! thresholded all-roots DAG at 15 000 rows, compared with `data/car/car.bif`; plus what
//! hc and tabu (single runs and restart ensembles) find, threshold sweeps and a per-root
//! breakdown that explains why some roots miss the two v-structures.

use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::ensemble::{
    default_algo, Counting, EdgeMatrix, EnsembleResult, Presence, Roots, Subsets, Weighting,
    DEFAULT_RUNS,
};
use crate::experiment::{
    arc_list, dag_by_name, ensemble_run, job_seed, learn_cold, matrix_by_name, percent,
    require_file, threshold_with, yes_no, Cell, Options, Report, Table,
};
use crate::learn::gs_mwst::GsMwstParams;
use crate::learn::hill_climb::HcParams;
use crate::learn::pc::{Colliders, PcParams};
use crate::learn::Algo;
use crate::network::bayesnet::BayesNet;
use crate::network::bif::read_bif;
use crate::network::compare::compare;
use crate::network::dag::Dag;
use crate::network::sample::sample;
use crate::score::{ScoreKind, Scorer};
use crate::{Error, Result};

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
    let forest = GsMwstParams {
        forest: true,
        ..Default::default()
    };
    vec![
        (
            "gs-mwst all roots",
            Algo::GsMwst(GsMwstParams::default()),
            Roots::All,
            1,
            Subsets::All,
        ),
        (
            "gs-mwst --forest all roots",
            Algo::GsMwst(forest),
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
        (
            DEFAULT_ENSEMBLE,
            default_algo(),
            Roots::Default,
            DEFAULT_RUNS,
            Subsets::All,
        ),
        (
            DEFAULT_ENSEMBLE_COVER,
            default_algo(),
            Roots::Default,
            DEFAULT_RUNS,
            Subsets::Cover { size: 8 },
        ),
    ]
}

/// The default ensemble's label ([`default_algo`], [`DEFAULT_RUNS`] runs).
pub const DEFAULT_ENSEMBLE: &str = "default: boss, 10 runs";

/// The default ensemble on the thesis's cover of 8.
pub const DEFAULT_ENSEMBLE_COVER: &str = "default: boss, 10 runs, cover 8";

/// The single learners of the summary: (label, algorithm).
pub fn singles() -> Vec<(&'static str, Algo)> {
    vec![
        ("hc", Algo::Hc(HcParams::default())),
        ("tabu", Algo::Tabu(Default::default())),
        ("ges", Algo::Ges(Default::default())),
        ("boss", Algo::Boss(Default::default())),
        ("gs-mwst", Algo::GsMwst(GsMwstParams::default())),
        (
            "gs-mwst --forest",
            Algo::GsMwst(GsMwstParams {
                forest: true,
                ..Default::default()
            }),
        ),
        ("pc", Algo::Pc(Default::default())),
        ("pc --orient standard", pc_with(Colliders::Sepset)),
        ("pc --orient conservative", pc_with(Colliders::Conservative)),
        ("exact", Algo::Exact(Default::default())),
    ]
}

/// PC with the collider rule `colliders` (`--orient`), its other parameters the defaults.
pub fn pc_with(colliders: Colliders) -> Algo {
    Algo::Pc(PcParams {
        colliders,
        ..Default::default()
    })
}

/// One learner on (shuffled) `data`, its DAG on the canonical node list `names`.
fn single(data: &Dataset, algo: &Algo, seed: u64, names: &[String]) -> Result<Dag> {
    let (dag, _, _) = learn_cold(data, algo, seed)?;
    dag_by_name(&dag, data.names(), names)
}

/// An ensemble on (shuffled) `data`, its uniform DAG-counting matrix on `names`.
fn ensemble_matrix(
    data: &Dataset,
    e: &(&'static str, Algo, Roots, usize, Subsets),
    seed: u64,
    threads: usize,
    names: &[String],
    weighting: Weighting,
) -> Result<(crate::ensemble::EnsembleResult, EdgeMatrix)> {
    let r = ensemble_run(
        data,
        e.1.clone(),
        e.2.clone(),
        e.3,
        e.4.clone(),
        seed,
        threads,
    )?;
    let m = r.matrix(data.names().to_vec(), weighting, Counting::Dag)?;
    let m = matrix_by_name(&m, names)?;
    Ok((r, m))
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

/// The summary's columns.
pub const SUMMARY_COLUMNS: [&str; 12] = [
    "method",
    "rows",
    "threshold",
    "presence",
    "SHD",
    "missing",
    "extra",
    "reversed",
    "DAG exact",
    "CPDAG exact",
    "CPDAG SHD",
    "thesis",
];

fn cmp_row(
    label: &str,
    rows: usize,
    t: Option<(f64, Presence)>,
    dag: &Dag,
    truth: &Dag,
    thesis: &str,
) -> Result<Vec<Cell>> {
    let c = compare(dag, truth)?;
    Ok(vec![
        label.into(),
        rows.into(),
        t.map_or(Cell::Missing, |x| Cell::Num(x.0, 2)),
        t.map_or(Cell::Missing, |x| presence_name(x.1).into()),
        c.shd.into(),
        c.missing.into(),
        c.extra.into(),
        c.reversed.into(),
        yes_no(c.exact),
        yes_no(c.cpdag_shd == 0),
        c.cpdag_shd.into(),
        thesis.into(),
    ])
}

/// `directed` / `undirected`.
pub fn presence_name(p: Presence) -> &'static str {
    match p {
        Presence::Directed => "directed",
        Presence::Undirected => "undirected",
    }
}

/// The true arcs a thresholded DAG lacks although their pair is in at least `t` of the runs:
/// (arc, share a→b, share b→a).
fn split_arcs(m: &EdgeMatrix, dag: &Dag, truth: &Dag, t: f64) -> Vec<((usize, usize), f64, f64)> {
    truth
        .edges()
        .into_iter()
        .filter(|&(a, b)| !dag.adjacent(a, b) && m.share[a][b] + m.share[b][a] >= t - 1e-12)
        .map(|(a, b)| ((a, b), m.share[a][b], m.share[b][a]))
        .collect()
}

/// An ensemble of [`ensembles`] by its label.
fn listed<'e>(
    all: &'e [(&'static str, Algo, Roots, usize, Subsets)],
    label: &str,
) -> Result<&'e (&'static str, Algo, Roots, usize, Subsets)> {
    all.iter()
        .find(|e| e.0 == label)
        .ok_or_else(|| Error::unknown("car ensemble", label))
}

/// What the tables share: the network and the two data sets (each in its own shuffled
/// column order), built once.
struct Ctx<'o> {
    o: &'o Options,
    net: BayesNet,
    truth: Dag,
    names: Vec<String>,
    d6: Dataset,
    d15: Dataset,
    all: Vec<(&'static str, Algo, Roots, usize, Subsets)>,
}

impl<'o> Ctx<'o> {
    fn new(o: &'o Options) -> Result<Self> {
        let net = load(o)?;
        let truth = net.dag.clone();
        let names = net.names();
        let d6 = o.shuffled(&sample(&net, 6_000, job_seed(o.seed, 6_000))?, 6_000);
        let d15 = o.shuffled(&sample(&net, 15_000, job_seed(o.seed, 15_000))?, 15_000);
        Ok(Ctx {
            o,
            net,
            truth,
            names,
            d6,
            d15,
            all: ensembles(),
        })
    }

    /// The ensemble labelled `label`.
    fn ensemble(&self, label: &str) -> Result<&(&'static str, Algo, Roots, usize, Subsets)> {
        listed(&self.all, label)
    }
}

/// Table edge_matrix_6000: the decomposition edge matrix at 6 000 rows, and the matrix.
fn edge_matrix_6000(c: &Ctx) -> Result<(Table, EdgeMatrix)> {
    let (o, names, d6) = (c.o, &c.names, &c.d6);
    let cover = c.ensemble("gs-mwst all roots, cover 8")?;
    let (r6, m6) = ensemble_matrix(d6, cover, o.seed, o.threads, names, Weighting::Uniform)?;
    let mut mt = matrix_table(
        "edge_matrix_6000",
        format!(
            "Car, 6 000 rows (columns shuffled): edge matrix of GS+MWST from every root on {} covering subsets of 8 nodes (%)",
            r6.plan.subsets.len()
        ),
        &m6,
        &c.truth,
    );
    let mut subsets: Vec<Vec<usize>> = r6
        .plan
        .subsets
        .iter()
        .map(|s| {
            let mut v: Vec<usize> = s
                .iter()
                .filter_map(|&v| names.iter().position(|x| *x == d6.names()[v]))
                .collect();
            v.sort_unstable();
            v
        })
        .collect();
    subsets.sort();
    mt.note(format!(
        "Subsets: {}.",
        subsets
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
    Ok((mt, m6))
}

/// Every ensemble of [`ensembles`] on the 15 000 rows: (label, result, matrix on the
/// network's order), in the list's order.
fn ensembles_15000(c: &Ctx) -> Result<Vec<(&'static str, EnsembleResult, EdgeMatrix)>> {
    c.all
        .iter()
        .map(|e| {
            let (r, m) = ensemble_matrix(
                &c.d15,
                e,
                c.o.seed,
                c.o.threads,
                &c.names,
                Weighting::Uniform,
            )?;
            Ok((e.0, r, m))
        })
        .collect()
}

/// Table summary: the thresholded DAGs at 6 000 and 15 000 rows and the single learners.
fn summary_table(
    c: &Ctx,
    m6: &EdgeMatrix,
    e15: &[(&'static str, EnsembleResult, EdgeMatrix)],
) -> Result<Table> {
    let truth = &c.truth;
    let mut sum = Table::new(
        "summary",
        "Car: learned DAG vs the truth (columns shuffled)",
        &SUMMARY_COLUMNS,
    );
    for p in [Presence::Directed, Presence::Undirected] {
        sum.push(cmp_row(
            "gs-mwst all roots, cover 8",
            6_000,
            Some((0.75, p)),
            &threshold_with(m6, 0.75, p)?,
            truth,
            "–",
        )?);
    }
    for (label, r, m) in e15 {
        let thesis = if *label == "gs-mwst all roots" {
            "exact"
        } else {
            "–"
        };
        for p in [Presence::Directed, Presence::Undirected] {
            sum.push(cmp_row(
                &format!("{label} ({} runs)", r.plan.runs.len()),
                15_000,
                Some((0.75, p)),
                &threshold_with(m, 0.75, p)?,
                truth,
                if p == Presence::Directed {
                    thesis
                } else {
                    "–"
                },
            )?);
        }
    }
    for (label, algo) in singles() {
        let dag = single(&c.d15, &algo, c.o.seed, &c.names)?;
        sum.push(cmp_row(
            &format!("{label} (single run)"),
            15_000,
            None,
            &dag,
            truth,
            "–",
        )?);
    }
    sum.note("`presence`: the thesis's directed rule keeps an arc whose own share reaches the threshold; the undirected rule (bnlab's default, bnlearn's averaged.network) keeps a pair whose share in either direction reaches it, in its majority direction. `CPDAG exact`: Markov equivalent to the truth (the data cannot tell the rest).");
    Ok(sum)
}

/// Table threshold_sweep: the SHD of each 15 000-row ensemble's DAG by threshold and rule.
fn threshold_sweep_table(
    c: &Ctx,
    e15: &[(&'static str, EnsembleResult, EdgeMatrix)],
) -> Result<Table> {
    let mut sweep_cols = vec!["threshold".to_string()];
    let mut sweep_dags: Vec<Vec<usize>> = Vec::new();
    for (label, _, m) in e15 {
        for p in [Presence::Directed, Presence::Undirected] {
            sweep_cols.push(format!("{label}, {}", presence_name(p)));
            let mut col = Vec::new();
            for &t in &SWEEP {
                col.push(compare(&threshold_with(m, t, p)?, &c.truth)?.shd);
            }
            sweep_dags.push(col);
        }
    }
    let mut sw = Table::with_columns(
        "threshold_sweep",
        "Car, 15 000 rows (columns shuffled): SHD of the thresholded DAG by threshold and presence rule",
        sweep_cols,
    );
    for (k, &t) in SWEEP.iter().enumerate() {
        let mut row = vec![Cell::Num(t, 2)];
        row.extend(sweep_dags.iter().map(|c| Cell::from(c[k])));
        sw.push(row);
    }
    Ok(sw)
}

/// What table per_root tells the notes.
struct PerRoot {
    exact_roots: usize,
    cpdag_roots: usize,
    nroots: usize,
    /// The roots that miss a true v-structure.
    stuck: Vec<String>,
}

/// Table per_root: GS+MWST from each root at 15 000 rows (`r15`: the all-roots ensemble).
fn per_root_table(c: &Ctx, r15: &EnsembleResult) -> Result<(Table, PerRoot)> {
    let (truth, names, d15) = (&c.truth, &c.names, &c.d15);
    let mut pr = Table::new(
        "per_root",
        "Car, 15 000 rows (columns shuffled): GS+MWST from each root",
        &[
            "root",
            "SHD",
            "CPDAG exact",
            "BIC",
            "true v-structures found",
            "missed",
        ],
    );
    let mut best = f64::NEG_INFINITY;
    let mut exact_roots = 0;
    let mut cpdag_roots = 0;
    let mut stuck: Vec<String> = Vec::new();
    for (spec, out) in r15.plan.runs.iter().zip(&r15.outcomes) {
        if let crate::ensemble::Outcome::Done { dag, score, .. } = out {
            let dag = dag_by_name(&dag.to_dag(), d15.names(), names)?;
            let (f, m) = v_structures(&dag, truth);
            let c = compare(&dag, truth)?;
            exact_roots += usize::from(c.exact);
            cpdag_roots += usize::from(c.cpdag_shd == 0);
            let root = spec
                .root
                .map_or("–".to_string(), |v| d15.names()[v].clone());
            if !m.is_empty() {
                stuck.push(root.clone());
            }
            best = best.max(*score);
            pr.push(vec![
                root.into(),
                c.shd.into(),
                yes_no(c.cpdag_shd == 0),
                Cell::Num(*score, 1),
                vs_text(names, &f).into(),
                vs_text(names, &m).into(),
            ]);
        }
    }
    let truth_bic =
        Scorer::new(d15, ScoreKind::Bic).total(&dag_by_name(truth, names, d15.names())?);
    let nroots = r15.plan.runs.len();
    pr.note(format!(
        "BIC of the true DAG on these data: {truth_bic:.1}; best run: {best:.1}. {exact_roots} of {nroots} roots give the exact DAG, {cpdag_roots} of {nroots} its equivalence class."
    ));
    Ok((
        pr,
        PerRoot {
            exact_roots,
            cpdag_roots,
            nroots,
            stuck,
        },
    ))
}

/// One fresh data set's results in table `repeated`: SHD, DAG exact, CPDAG exact per method.
type RepRow = Vec<(usize, bool, bool)>;

/// The methods of table repeated: (label, rows), in the order of [`RepRow`].
const METHODS: [(&str, usize); 15] = [
    ("gs-mwst all roots ≥0.75, directed", 15_000),
    ("gs-mwst all roots ≥0.75, undirected", 15_000),
    ("gs-mwst all roots ≥0.75, score-weighted, directed", 15_000),
    ("gs-mwst --forest all roots ≥0.75, directed", 15_000),
    ("gs-mwst --forest all roots ≥0.75, undirected", 15_000),
    ("gs-mwst all roots, cover 8 ≥0.75, directed", 6_000),
    ("gs-mwst all roots, cover 8 ≥0.75, undirected", 6_000),
    ("hc", 15_000),
    ("tabu", 15_000),
    ("ges", 15_000),
    ("boss", 15_000),
    ("default: boss, 10 runs ≥0.75, undirected", 15_000),
    ("default: boss, 10 runs ≥0.75, directed", 15_000),
    ("default: boss, 10 runs ≥0.75, undirected", 6_000),
    ("default: boss, 10 runs, cover 8 ≥0.75, undirected", 6_000),
];

/// One fresh data set's default ensembles under the three ensemble seeds (table
/// default_ensemble): per seed and (rows, cover), (SHD, CPDAG exact) with the undirected
/// and the directed rule.
type SeedRow = Vec<[(usize, bool); 2]>;

/// The repeated fresh data sets of tables repeated and default_ensemble.
struct Fresh {
    reps: usize,
    ens_seeds: [u64; 3],
    /// Per data set, per method of [`METHODS`].
    res: Vec<RepRow>,
    by_seed: Vec<SeedRow>,
}

/// Learns on the repeated fresh data sets (the issue-13 goal for CAR), in parallel.
fn fresh_data_sets(c: &Ctx) -> Result<Fresh> {
    let (o, net, names, truth) = (c.o, &c.net, &c.names, &c.truth);
    let reps = if o.quick { 2 } else { 10 };
    let cover = c.ensemble("gs-mwst all roots, cover 8")?;
    let (plain, forest) = (
        c.ensemble("gs-mwst all roots")?,
        c.ensemble("gs-mwst --forest all roots")?,
    );
    let (def, def_cover) = (
        c.ensemble(DEFAULT_ENSEMBLE)?,
        c.ensemble(DEFAULT_ENSEMBLE_COVER)?,
    );
    let ens_seeds: [u64; 3] = [o.seed, o.seed + 1, o.seed + 2];
    let res: Vec<(RepRow, SeedRow)> = (0..reps)
        .into_par_iter()
        .map(|k| -> Result<(RepRow, SeedRow)> {
            let s = job_seed(o.seed ^ 0xCA2, k);
            let d = o.shuffled(&sample(net, 15_000, s)?, 0xCA2_0000 + k as u64);
            let d6 = o.shuffled(&sample(net, 6_000, s ^ 0x6000)?, 0xCA2_6000 + k as u64);
            let (r, m) = ensemble_matrix(&d, plain, s, 1, names, Weighting::Uniform)?;
            let mw = matrix_by_name(
                &r.matrix(d.names().to_vec(), Weighting::Score, Counting::Dag)?,
                names,
            )?;
            let (_, mf) = ensemble_matrix(&d, forest, s, 1, names, Weighting::Uniform)?;
            let (_, mc) = ensemble_matrix(&d6, cover, s, 1, names, Weighting::Uniform)?;
            let (dir, und) = (Presence::Directed, Presence::Undirected);
            let (_, md) = ensemble_matrix(&d, def, s, 1, names, Weighting::Uniform)?;
            let (_, md6) = ensemble_matrix(&d6, def, s, 1, names, Weighting::Uniform)?;
            let (_, mdc) = ensemble_matrix(&d6, def_cover, s, 1, names, Weighting::Uniform)?;
            let mut seeds_row = Vec::new();
            for es in ens_seeds {
                for (data, e) in [(&d, def), (&d6, def), (&d6, def_cover)] {
                    let (_, m) = ensemble_matrix(data, e, es, 1, names, Weighting::Uniform)?;
                    let mut cell = [(0, false); 2];
                    for (c, p) in cell.iter_mut().zip([und, dir]) {
                        let cmp = compare(&threshold_with(&m, 0.75, p)?, truth)?;
                        *c = (cmp.shd, cmp.cpdag_shd == 0);
                    }
                    seeds_row.push(cell);
                }
            }
            let dags = [
                threshold_with(&m, 0.75, dir)?,
                threshold_with(&m, 0.75, und)?,
                threshold_with(&mw, 0.75, dir)?,
                threshold_with(&mf, 0.75, dir)?,
                threshold_with(&mf, 0.75, und)?,
                threshold_with(&mc, 0.75, dir)?,
                threshold_with(&mc, 0.75, und)?,
                single(&d, &Algo::Hc(HcParams::default()), s, names)?,
                single(&d, &Algo::Tabu(Default::default()), s, names)?,
                single(&d, &Algo::Ges(Default::default()), s, names)?,
                single(&d, &Algo::Boss(Default::default()), s, names)?,
                threshold_with(&md, 0.75, und)?,
                threshold_with(&md, 0.75, dir)?,
                threshold_with(&md6, 0.75, und)?,
                threshold_with(&mdc, 0.75, und)?,
            ];
            let row = dags
                .iter()
                .map(|g| {
                    let c = compare(g, truth)?;
                    Ok((c.shd, c.exact, c.cpdag_shd == 0))
                })
                .collect::<Result<_>>()?;
            Ok((row, seeds_row))
        })
        .collect::<Result<_>>()?;
    let (res, by_seed): (Vec<RepRow>, Vec<SeedRow>) = res.into_iter().unzip();
    Ok(Fresh {
        reps,
        ens_seeds,
        res,
        by_seed,
    })
}

/// Table repeated, and per method of [`METHODS`] the data sets it is CPDAG-exact on.
fn repeated_table(f: &Fresh) -> (Table, Vec<usize>) {
    let (reps, res) = (f.reps, &f.res);
    let mut rep = Table::new(
        "repeated",
        format!("Car: {reps} fresh data sets, each in its own shuffled column order"),
        &[
            "method",
            "rows",
            "% DAG exact",
            "% CPDAG exact",
            "CPDAG exact",
            "mean SHD",
            "max SHD",
        ],
    );
    let mut cpdag_count = Vec::new();
    for (k, (m, rows)) in METHODS.iter().enumerate() {
        let col: Vec<(usize, bool, bool)> = res.iter().map(|r| r[k]).collect();
        let dag_ok = col.iter().filter(|x| x.1).count();
        let cp_ok = col.iter().filter(|x| x.2).count();
        cpdag_count.push(cp_ok);
        rep.push(vec![
            (*m).into(),
            (*rows).into(),
            Cell::Num(percent(dag_ok, reps), 0),
            Cell::Num(percent(cp_ok, reps), 0),
            format!("{cp_ok} of {reps}").into(),
            Cell::Num(
                col.iter().map(|x| x.0).sum::<usize>() as f64 / reps as f64,
                2,
            ),
            col.iter().map(|x| x.0).max().unwrap_or(0).into(),
        ]);
    }
    (rep, cpdag_count)
}

/// Per (rows, subsets, presence) of table default_ensemble, the CPDAG-exact data sets under
/// each ensemble seed.
type DefaultExact = Vec<((usize, &'static str, &'static str), Vec<usize>)>;

/// Table default_ensemble: the default ensemble under three ensemble seeds.
fn default_ensemble_table(f: &Fresh) -> (Table, DefaultExact) {
    let (reps, ens_seeds, by_seed) = (f.reps, f.ens_seeds, &f.by_seed);
    let mut ds = Table::new(
        "default_ensemble",
        format!("Car: the default ensemble ({DEFAULT_RUNS} BOSS runs) at 0.75 on the {reps} fresh data sets of table repeated, under three ensemble seeds"),
        &[
            "rows",
            "subsets",
            "presence",
            &format!("CPDAG exact, seed {}", ens_seeds[0]),
            &format!("CPDAG exact, seed {}", ens_seeds[1]),
            &format!("CPDAG exact, seed {}", ens_seeds[2]),
            "mean SHD",
        ],
    );
    let mut default_exact = Vec::new();
    for (v, (rows, subsets)) in [(15_000, "all"), (6_000, "all"), (6_000, "cover 8")]
        .into_iter()
        .enumerate()
    {
        for (r, p) in ["undirected", "directed"].into_iter().enumerate() {
            let mut row: Vec<Cell> = vec![rows.into(), subsets.into(), p.into()];
            let mut shd = 0;
            let mut counts = Vec::new();
            for j in 0..ens_seeds.len() {
                let cells: Vec<(usize, bool)> = by_seed.iter().map(|b| b[j * 3 + v][r]).collect();
                let ok = cells.iter().filter(|c| c.1).count();
                shd += cells.iter().map(|c| c.0).sum::<usize>();
                counts.push(ok);
                row.push(format!("{ok} of {reps}").into());
            }
            row.push(Cell::Num(shd as f64 / (reps * ens_seeds.len()) as f64, 2));
            ds.push(row);
            default_exact.push(((rows, subsets, p), counts));
        }
    }
    ds.note("The same data sets as table repeated (each in its own shuffled column order); only the ensemble seed changes between the columns. `presence` as in table summary.");
    (ds, default_exact)
}

/// The notes, computed from this run (`m15`: the all-roots matrix at 15 000 rows).
fn notes(
    c: &Ctx,
    m15: &EdgeMatrix,
    roots: &PerRoot,
    fresh: &Fresh,
    cpdag_count: &[usize],
    default_exact: &DefaultExact,
) -> Result<Vec<String>> {
    let (truth, names, reps) = (&c.truth, &c.names, fresh.reps);
    let mut notes = Vec::new();
    let need = (9 * reps).div_ceil(10);
    let verdict = |k: usize| if k >= need { "met" } else { "not met" };
    notes.push(format!(
        "Goal (issue 13): the all-roots GS+MWST ensemble at 0.75 is CPDAG-exact in at least {need} of {reps} fresh data sets at 15 000 rows and at 6 000 rows with the cover of 8. Directed rule: {} and {} of {reps} ({} / {}); undirected rule: {} and {} of {reps} ({} / {}).",
        cpdag_count[0], cpdag_count[5], verdict(cpdag_count[0]), verdict(cpdag_count[5]),
        cpdag_count[1], cpdag_count[6], verdict(cpdag_count[1]), verdict(cpdag_count[6]),
    ));
    let dir15 = threshold_with(m15, 0.75, Presence::Directed)?;
    let und15 = threshold_with(m15, 0.75, Presence::Undirected)?;
    let (cd, cu) = (compare(&dir15, truth)?, compare(&und15, truth)?);
    let split = split_arcs(m15, &dir15, truth, 0.75);
    let split_text = if split.is_empty() {
        "no true arc is lost by splitting its runs between the two directions".to_string()
    } else {
        split
            .iter()
            .map(|&((a, b), ab, ba)| {
                format!(
                    "{}→{} (in {:.0} % of the runs: {:.0} % {}→{}, {:.0} % {}→{})",
                    names[a],
                    names[b],
                    100.0 * (ab + ba),
                    100.0 * ab,
                    names[a],
                    names[b],
                    100.0 * ba,
                    names[b],
                    names[a]
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let und_edges = crate::network::cpdag::cpdag(truth).undirected_edges();
    let PerRoot {
        exact_roots,
        cpdag_roots,
        nroots,
        stuck,
    } = roots;
    notes.push(format!(
        "This data set, 15 000 rows: the thesis reports the all-roots GS+MWST DAG at 0.75 exact. bnlab's thresholded DAG with the thesis's directed rule has SHD {} (CPDAG SHD {}), with the undirected rule SHD {} (CPDAG SHD {}). With the directed rule: {split_text}. CAR's equivalence class has {} reversible edge(s) ({}), which no score-equivalent score can orient, so the runs' orientations of them follow their roots and seeds. {exact_roots} of {nroots} single roots give the exact DAG and {cpdag_roots} of {nroots} its class{}.",
        cd.shd, cd.cpdag_shd, cu.shd, cu.cpdag_shd, und_edges.len(),
        und_edges.iter().map(|&(a, b)| format!("{}–{}", names[a], names[b])).collect::<Vec<_>>().join(", "),
        if stuck.is_empty() { String::new() } else { format!("; the roots that miss a true v-structure: {}", stuck.join(", ")) },
    ));
    let pct = |k: usize| {
        let c = &fresh.res;
        percent(c.iter().filter(|r| r[k].2).count(), reps)
    };
    notes.push(format!(
        "Single learners from the empty graph over the {reps} fresh data sets (table repeated): hc CPDAG-exact in {:.0} %, tabu {:.0} %, ges {:.0} %, boss {:.0} %.",
        pct(7), pct(8), pct(9), pct(10)
    ));
    let goal = |rows: usize, subsets: &str, need: usize| -> Result<String> {
        let c = &default_exact
            .iter()
            .find(|(k, _)| *k == (rows, subsets, "undirected"))
            .ok_or_else(|| Error::unknown("default_ensemble row", format!("{rows} {subsets}")))?
            .1;
        let all = c.iter().all(|&k| k >= need);
        Ok(format!(
            "{} of {reps} at {rows} rows{} ({})",
            c.iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            if subsets == "all" {
                String::new()
            } else {
                format!(" with the {subsets}")
            },
            if all { "met" } else { "not met" }
        ))
    };
    notes.push(format!(
        "Goal (issue 25): the default ensemble at 0.75 (undirected rule, bnlab's default) CPDAG-exact on at least {} of {reps} at 15 000 rows and {} of {reps} at 6 000 rows, under each of three ensemble seeds (table default_ensemble): {}; {}; {}.",
        (9 * reps).div_ceil(10),
        (8 * reps).div_ceil(10),
        goal(15_000, "all", (9 * reps).div_ceil(10))?,
        goal(6_000, "all", (8 * reps).div_ceil(10))?,
        goal(6_000, "cover 8", (8 * reps).div_ceil(10))?,
    ));
    Ok(notes)
}

/// Runs the experiment: one function per table of the report, in its order.
pub fn run(o: &Options) -> Result<Report> {
    let c = Ctx::new(o)?;
    let (edge_matrix, m6) = edge_matrix_6000(&c)?;
    let e15 = ensembles_15000(&c)?;
    let summary = summary_table(&c, &m6, &e15)?;
    let sweep = threshold_sweep_table(&c, &e15)?;
    let (_, r15, m15) = e15
        .iter()
        .find(|e| e.0 == "gs-mwst all roots")
        .ok_or_else(|| Error::unknown("car ensemble", "gs-mwst all roots"))?;
    let (per_root, roots) = per_root_table(&c, r15)?;
    let fresh = fresh_data_sets(&c)?;
    let (repeated, cpdag_count) = repeated_table(&fresh);
    let (default_ensemble, default_exact) = default_ensemble_table(&fresh);
    let notes = notes(&c, m15, &roots, &fresh, &cpdag_count, &default_exact)?;
    let reps = fresh.reps;
    Ok(Report {
        name: "car".into(),
        title: "Car (thesis §3.3.2): decomposition edge matrix and thresholded DAG".into(),
        settings: vec![
            format!("network data/car/car.bif (12 binary nodes, 9 arcs); data sampled with seeds derived from seed {}", o.seed),
            o.columns_setting(),
            "score BIC; ensembles run on the deterministic ensemble runner; single learners each on a cold score cache".into(),
            format!("mode: {} ({reps} repeated data sets)", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![
            edge_matrix,
            summary,
            sweep,
            per_root,
            repeated,
            default_ensemble,
        ],
        notes,
        seconds: 0.0,
    })
}
