//! Thesis §3.2.1: INSURANCE (27 nodes), where the thesis's all-roots GS+MWST learning was
//! "unacceptable in time and memory". bnlab runs the full all-roots ensemble (time, peak
//! memory, SHD of the thresholded DAG) and every single learner (SHD, BIC, time); exact
//! search refuses 27 nodes and the refusal is shown.

use std::time::Instant;

use crate::ensemble::{Counting, Roots, Subsets, Weighting};
use crate::experiment::{
    ensemble_run, job_seed, peak_memory_kib, require_file, threshold, Cell, Options, Report, Table,
};
use crate::learn::{Algo, Constraints, LearnContext};
use crate::network::bif::read_bif;
use crate::network::compare::compare;
use crate::network::sample::sample;
use crate::score::{ScoreKind, Scorer};
use crate::Result;

/// Runs the experiment.
pub fn run(o: &Options) -> Result<Report> {
    let p = o.data("networks/insurance.bif");
    require_file(&p)?;
    let net = read_bif(&p)?;
    let truth = net.dag.clone();
    let names = net.names();
    let rows = if o.quick { 5_000 } else { 20_000 };
    let data = sample(&net, rows, job_seed(o.seed, rows))?;
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let truth_bic = scorer.total(&truth);

    // The ensemble.
    let t0 = Instant::now();
    let r = ensemble_run(
        &data,
        Algo::GsMwst(Default::default()),
        Roots::All,
        1,
        Subsets::All,
        o.seed,
        o.threads,
    )?;
    let secs = t0.elapsed().as_secs_f64();
    let mem = peak_memory_kib();
    let m = r.matrix(names.clone(), Weighting::Uniform, Counting::Dag)?;
    let mut ens = Table::new(
        "ensemble",
        format!("INSURANCE, {rows} rows: GS+MWST from all 27 roots"),
        &[
            "threshold",
            "runs",
            "SHD",
            "missing",
            "extra",
            "reversed",
            "BIC",
            "seconds",
            "peak MiB",
        ],
    );
    let auto =
        crate::ensemble::auto_threshold(&crate::ensemble::threshold::pair_strengths(&m.share));
    for t in [0.5, 0.75, 0.9, auto] {
        let dag = threshold(&m, t)?;
        let c = compare(&dag, &truth)?;
        ens.push(vec![
            Cell::Num(t, 3),
            r.plan.runs.len().into(),
            c.shd.into(),
            c.missing.into(),
            c.extra.into(),
            c.reversed.into(),
            Cell::Num(scorer.total(&dag), 1),
            Cell::Num(secs, 2),
            mem.map_or(Cell::Missing, |k| Cell::Num(k as f64 / 1024.0, 1)),
        ]);
    }
    ens.note(format!(
        "The last row is the automatic (L1) threshold. `seconds` is the wall time of the 27 runs on {} thread(s) (load dependent); `peak MiB` is the process's VmHWM after the ensemble (including the data and the binary). BIC of the true DAG: {truth_bic:.1}.",
        if o.threads == 0 { rayon::current_num_threads() } else { o.threads }
    ));

    // Every learner.
    let mut lt = Table::new(
        "learners",
        format!("INSURANCE, {rows} rows: every learner (BIC)"),
        &[
            "learner", "SHD", "missing", "extra", "reversed", "BIC", "seconds",
        ],
    );
    let c = Constraints::default();
    let mut refusal = None;
    for name in [
        "mwst",
        "k2",
        "hc",
        "tabu",
        "gs-mwst",
        "pc",
        "order-search",
        "ges",
        "exact",
    ] {
        let algo = Algo::from_name(name)?;
        let ctx = {
            let mut ctx = LearnContext::new(&scorer, &c);
            ctx.seed = o.seed;
            ctx
        };
        let t0 = Instant::now();
        match algo.learn(&ctx) {
            Ok(res) => {
                let s = t0.elapsed().as_secs_f64();
                let cmp = compare(&res.dag, &truth)?;
                lt.push(vec![
                    name.into(),
                    cmp.shd.into(),
                    cmp.missing.into(),
                    cmp.extra.into(),
                    cmp.reversed.into(),
                    Cell::Num(scorer.total(&res.dag), 1),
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
        Cell::Num(truth_bic, 1),
    ]);
    if let Some(e) = &refusal {
        lt.note(format!("exact: `{e}`"));
    }
    lt.note("Roots: mwst, k2 and gs-mwst use their default root (the first node, Age); the MWST order for k2. Times are wall seconds of one run (load dependent).");
    Ok(Report {
        name: "insurance".into(),
        title: "INSURANCE (thesis §3.2.1): the all-roots ensemble on 27 nodes".into(),
        settings: vec![
            format!("network data/networks/insurance.bif (27 nodes, {} arcs), {rows} rows sampled, seed {}", truth.edge_count(), o.seed),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![ens, lt],
        notes: vec!["The thesis could not complete this ensemble (time and memory); bnlab's runs share one score cache and count over contiguous code columns, so the 27 runs take seconds and little memory.".into()],
        seconds: 0.0,
    })
}
