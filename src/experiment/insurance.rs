//! Thesis §3.2.1: INSURANCE (27 nodes), where the thesis's all-roots GS+MWST learning was
//! "unacceptable in time and memory". bnlab runs the full all-roots ensemble (time, peak
//! memory, SHD of the thresholded DAG) and every single learner (SHD, BIC, time); exact
//! search refuses 27 nodes and the refusal is shown.

use std::time::Instant;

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

/// Runs the experiment.
#[expect(
    clippy::too_many_lines,
    reason = "a linear recipe, one block per table of the report in its order; later blocks reuse the earlier ones' data and matrices"
)]
pub fn run(o: &Options) -> Result<Report> {
    let p = o.data("networks/insurance.bif");
    require_file(&p)?;
    let net = read_bif(&p)?;
    let truth = net.dag.clone();
    let names = net.names();
    let rows = if o.quick { 5_000 } else { 20_000 };
    let canonical = sample(&net, rows, job_seed(o.seed, rows))?;
    let truth_bic = Scorer::new(&canonical, ScoreKind::Bic).total(&truth);
    let data = o.shuffled(&canonical, rows as u64);
    // BIC of a DAG over the network's order, on the data.
    let bic_of = |d: &Dag| -> Result<f64> { Ok(Scorer::new(&canonical, ScoreKind::Bic).total(d)) };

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
    let m = matrix_by_name(
        &r.matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)?,
        &names,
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
            let c = compare(&dag, &truth)?;
            if t == 0.75 {
                shd_at_075.push(c.shd);
            }
            ens.push(vec![
                Cell::Num(t, 3),
                presence_name(p).into(),
                r.plan.runs.len().into(),
                c.shd.into(),
                c.missing.into(),
                c.extra.into(),
                c.reversed.into(),
                yes_no(c.exact),
                yes_no(c.cpdag_shd == 0),
                c.cpdag_shd.into(),
                Cell::Num(bic_of(&dag)?, 1),
                Cell::Num(secs, 2),
                mem.map_or(Cell::Missing, |k| Cell::Num(k as f64 / 1024.0, 1)),
            ]);
        }
    }
    let threads = if o.threads == 0 {
        rayon::current_num_threads()
    } else {
        o.threads
    };
    ens.note(format!(
        "The last two rows are the automatic (L1) threshold. `seconds` is the wall time of the 27 runs on {threads} thread(s) (load dependent); `peak MiB` is the process's VmHWM after the ensemble (including the data and the binary). BIC of the true DAG: {truth_bic:.1}."
    ));

    // Every learner, each on a cold score cache of its own.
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
    let mut results: Vec<(&str, usize, usize, f64, f64)> = Vec::new();
    let mut roots = Vec::new();
    for (name, algo) in learners()? {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let c = Constraints::default();
        let mut ctx = LearnContext::new(&scorer, &c);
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
                let dag = dag_by_name(&res.dag, data.names(), &names)?;
                let cmp = compare(&dag, &truth)?;
                let bic = bic_of(&dag)?;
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

    // Notes from this run.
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
        mem.map_or(String::new(), |k| format!(", peak memory {:.0} MiB", k as f64 / 1024.0)),
        shd_at_075.first().copied().unwrap_or(0),
        shd_at_075.get(1).copied().unwrap_or(0),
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
