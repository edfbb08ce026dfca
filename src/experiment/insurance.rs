//! Thesis §3.2.1: INSURANCE (27 nodes), where the thesis's all-roots GS+MWST learning was
//! "unacceptable in time and memory". bnlab runs the full all-roots ensemble (time, peak
//! memory, SHD of the thresholded DAG) and every single learner (SHD, BIC, time); exact
//! search refuses 27 nodes and the refusal is shown.

use std::time::Instant;

use crate::data::dataset::Dataset;
use crate::ensemble::{Counting, Presence, Roots, Subsets, Weighting};
use crate::experiment::car::{pc_with, presence_name};
use crate::experiment::{
    dag_by_name, ensemble_run, job_seed, matrix_by_name, peak_memory_kib, require_file,
    threshold_with, yes_no, Cell, Options, Report, Table,
};
use crate::learn::gs_mwst::GsMwstParams;
use crate::learn::pc::Colliders;
use crate::learn::{Algo, Constraints, LearnContext};
use crate::network::bif::read_bif;
use crate::network::compare::compare;
use crate::network::dag::Dag;
use crate::network::sample::sample;
use crate::score::{ScoreKind, Scorer};
use crate::Result;

/// The learners of table `learners`: (label, algorithm).
pub fn learners() -> Result<Vec<(&'static str, Algo)>> {
    let mut v = Vec::new();
    for name in ["mwst", "k2", "hc", "tabu", "gs-mwst"] {
        v.push((name, Algo::from_name(name)?));
    }
    v.push((
        "gs-mwst --forest",
        Algo::GsMwst(GsMwstParams {
            forest: true,
            ..Default::default()
        }),
    ));
    v.push(("pc", Algo::from_name("pc")?));
    v.push(("pc --orient standard", pc_with(Colliders::Sepset)));
    v.push(("pc --orient conservative", pc_with(Colliders::Conservative)));
    for name in ["order-search", "ges", "boss", "exact"] {
        v.push((name, Algo::from_name(name)?));
    }
    Ok(v)
}

/// What the tables share: the network and one sample of it, built once.
struct Ctx<'o> {
    o: &'o Options,
    truth: Dag,
    names: Vec<String>,
    rows: usize,
    /// The sample in the network's column order.
    canonical: Dataset,
    /// The BIC of the true DAG on the sample.
    truth_bic: f64,
    /// What the learners see: the sample in a seeded random column order.
    data: Dataset,
}

impl<'o> Ctx<'o> {
    fn new(o: &'o Options) -> Result<Self> {
        let p = o.data("networks/insurance.bif");
        require_file(&p)?;
        let net = read_bif(&p)?;
        let truth = net.dag.clone();
        let names = net.names();
        let rows = if o.quick { 5_000 } else { 20_000 };
        let canonical = sample(&net, rows, job_seed(o.seed, rows))?;
        let truth_bic = Scorer::new(&canonical, ScoreKind::Bic).total(&truth);
        let data = o.shuffled(&canonical, rows as u64);
        Ok(Ctx {
            o,
            truth,
            names,
            rows,
            canonical,
            truth_bic,
            data,
        })
    }

    /// BIC of a DAG over the network's order, on the data.
    fn bic_of(&self, d: &Dag) -> f64 {
        Scorer::new(&self.canonical, ScoreKind::Bic).total(d)
    }

    /// The worker threads the ensemble ran on.
    fn threads(&self) -> usize {
        if self.o.threads == 0 {
            rayon::current_num_threads()
        } else {
            self.o.threads
        }
    }
}

/// What table ensemble tells the notes.
struct EnsembleRun {
    /// Wall seconds and peak memory (KiB) of the ensemble.
    secs: f64,
    mem: Option<u64>,
    /// SHD at 0.75, directed then undirected rule.
    shd_at_075: Vec<usize>,
}

/// Table ensemble: GS+MWST from all 27 roots, thresholded.
fn ensemble_table(c: &Ctx) -> Result<(Table, EnsembleRun)> {
    let (o, rows, data) = (c.o, c.rows, &c.data);
    let t0 = Instant::now();
    let r = ensemble_run(
        data,
        Algo::GsMwst(Default::default()),
        Roots::All,
        1,
        Subsets::All,
        o.seed,
        o.threads,
    )?;
    let secs = t0.elapsed().as_secs_f64();
    let mem = peak_memory_kib();
    let m = matrix_by_name(
        &r.matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)?,
        &c.names,
    )?;
    let mut ens = Table::new(
        "ensemble",
        format!("INSURANCE, {rows} rows (columns shuffled): GS+MWST from all 27 roots"),
        &[
            "threshold",
            "presence",
            "runs",
            "SHD",
            "missing",
            "extra",
            "reversed",
            "DAG exact",
            "CPDAG exact",
            "CPDAG SHD",
            "BIC",
            "seconds",
            "peak MiB",
        ],
    );
    let auto =
        crate::ensemble::auto_threshold(&crate::ensemble::threshold::pair_strengths(&m.share));
    let mut shd_at_075 = Vec::new();
    for t in [0.5, 0.75, 0.9, auto] {
        for p in [Presence::Directed, Presence::Undirected] {
            let dag = threshold_with(&m, t, p)?;
            let cmp = compare(&dag, &c.truth)?;
            if t == 0.75 {
                shd_at_075.push(cmp.shd);
            }
            ens.push(vec![
                Cell::Num(t, 3),
                presence_name(p).into(),
                r.plan.runs.len().into(),
                cmp.shd.into(),
                cmp.missing.into(),
                cmp.extra.into(),
                cmp.reversed.into(),
                yes_no(cmp.exact),
                yes_no(cmp.cpdag_shd == 0),
                cmp.cpdag_shd.into(),
                Cell::Num(c.bic_of(&dag), 1),
                Cell::Num(secs, 2),
                mem.map_or(Cell::Missing, |k| Cell::Num(k as f64 / 1024.0, 1)),
            ]);
        }
    }
    ens.note(format!(
        "The last two rows are the automatic (L1) threshold. `seconds` is the wall time of the 27 runs on {} thread(s) (load dependent); `peak MiB` is the process's VmHWM after the ensemble (including the data and the binary). BIC of the true DAG: {:.1}.",
        c.threads(),
        c.truth_bic
    ));
    Ok((
        ens,
        EnsembleRun {
            secs,
            mem,
            shd_at_075,
        },
    ))
}

/// One learner's result in table learners: (name, SHD, CPDAG SHD, BIC, seconds).
type LearnerRow = (&'static str, usize, usize, f64, f64);

/// Table learners: every learner, each on a cold score cache of its own.
fn learners_table(c: &Ctx) -> Result<(Table, Vec<LearnerRow>)> {
    let (o, rows, data, names, truth_bic) = (c.o, c.rows, &c.data, &c.names, c.truth_bic);
    let mut lt = Table::new(
        "learners",
        format!("INSURANCE, {rows} rows (columns shuffled): every learner (BIC), each on a cold score cache"),
        &[
            "learner",
            "SHD",
            "missing",
            "extra",
            "reversed",
            "DAG exact",
            "CPDAG exact",
            "CPDAG SHD",
            "BIC",
            "BIC − true",
            "seconds",
        ],
    );
    let mut refusal = None;
    let mut results: Vec<LearnerRow> = Vec::new();
    let mut roots = Vec::new();
    for (name, algo) in learners()? {
        let scorer = Scorer::new(data, ScoreKind::Bic);
        let cons = Constraints::default();
        let mut ctx = LearnContext::new(&scorer, &cons)?;
        ctx.seed = o.seed;
        let t0 = Instant::now();
        match algo.learn(&ctx) {
            Ok(res) => {
                let s = t0.elapsed().as_secs_f64();
                if let (Some(order), "mwst" | "k2" | "gs-mwst" | "gs-mwst --forest") =
                    (&res.order, name)
                {
                    if let Some(&r0) = order.first() {
                        roots.push(format!("{name} {}", data.names()[r0]));
                    }
                }
                let dag = dag_by_name(&res.dag, data.names(), names)?;
                let cmp = compare(&dag, &c.truth)?;
                let bic = c.bic_of(&dag);
                results.push((name, cmp.shd, cmp.cpdag_shd, bic, s));
                lt.push(vec![
                    name.into(),
                    cmp.shd.into(),
                    cmp.missing.into(),
                    cmp.extra.into(),
                    cmp.reversed.into(),
                    yes_no(cmp.exact),
                    yes_no(cmp.cpdag_shd == 0),
                    cmp.cpdag_shd.into(),
                    Cell::Num(bic, 1),
                    Cell::Num(bic - truth_bic, 1),
                    Cell::Num(s, 3),
                ]);
            }
            Err(e) => {
                lt.push(vec![name.into(), "refused".into()]);
                refusal = Some(e.to_string());
            }
        }
    }
    lt.push(vec![
        "(true DAG)".into(),
        0usize.into(),
        0usize.into(),
        0usize.into(),
        0usize.into(),
        yes_no(true),
        yes_no(true),
        0usize.into(),
        Cell::Num(truth_bic, 1),
        Cell::Num(0.0, 1),
    ]);
    if let Some(e) = &refusal {
        lt.note(format!("exact: `{e}`"));
    }
    lt.note(format!(
        "mwst, k2 and gs-mwst start from their default root, the first node of the seeded internal order (here: {}); k2 uses the MWST order. Times are wall seconds of one run on a cold score cache (load dependent).",
        if roots.is_empty() { "–".to_string() } else { roots.join(", ") }
    ));
    Ok((lt, results))
}

/// The notes, computed from this run.
fn notes(c: &Ctx, e: &EnsembleRun, results: &[LearnerRow]) -> Vec<String> {
    let (truth_bic, secs, threads) = (c.truth_bic, e.secs, c.threads());
    let above: Vec<String> = results
        .iter()
        .filter(|r| r.3 > truth_bic)
        .map(|r| format!("{} ({:+.1})", r.0, r.3 - truth_bic))
        .collect();
    let closest = results.iter().min_by_key(|r| r.2);
    let (lo, hi) = results
        .iter()
        .fold((usize::MAX, 0), |(a, b), r| (a.min(r.1), b.max(r.1)));
    let mut notes = vec![format!(
        "The thesis could not complete this ensemble (time and memory); here the 27 runs take {secs:.2} s on {threads} thread(s){}. The thresholded DAG at 0.75 has SHD {} (directed rule) and {} (undirected rule).",
        e.mem.map_or(String::new(), |k| format!(", peak memory {:.0} MiB", k as f64 / 1024.0)),
        e.shd_at_075.first().copied().unwrap_or(0),
        e.shd_at_075.get(1).copied().unwrap_or(0),
    )];
    notes.push(format!(
        "Single learners: SHD {lo}–{hi}; closest CPDAG: {}. {}",
        closest.map_or("–".to_string(), |r| format!("{} (CPDAG SHD {})", r.0, r.2)),
        if above.is_empty() {
            "No learner found a DAG with a higher BIC than the true DAG's.".to_string()
        } else {
            format!(
                "Learners whose DAG has a higher BIC than the true DAG ({truth_bic:.1}) on these data: {}; there the BIC optimum itself differs from INSURANCE.",
                above.join(", ")
            )
        }
    ));
    notes
}

/// Runs the experiment: one function per table of the report, in its order.
pub fn run(o: &Options) -> Result<Report> {
    let c = Ctx::new(o)?;
    let (ens, e) = ensemble_table(&c)?;
    let (lt, results) = learners_table(&c)?;
    let notes = notes(&c, &e, &results);
    let (truth, rows) = (&c.truth, c.rows);
    Ok(Report {
        name: "insurance".into(),
        title: "INSURANCE (thesis §3.2.1): the all-roots ensemble on 27 nodes".into(),
        settings: vec![
            format!("network data/networks/insurance.bif (27 nodes, {} arcs), {rows} rows sampled, seed {}", truth.edge_count(), o.seed),
            o.columns_setting(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![ens, lt],
        notes,
        seconds: 0.0,
    })
}
