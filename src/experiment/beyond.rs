//! Beyond the thesis: its future-work questions answered with the same tables.
//!
//! - Does soft discretization help? The incinerator study with the grid nodes spread by a
//!   soft factor 0.5 (and the GMM nodes with their plain responsibilities, factor 1).
//! - Do score-weighted (`Weighting::Score`) or equivalence-aware (`Counting::Equivalence`)
//!   edge matrices threshold into better DAGs? The all-roots ensemble on the incinerator data
//!   and on car at 15 000 rows, with every combination, over a threshold sweep.

use crate::ensemble::{Counting, Presence, Roots, Subsets, Weighting};
use crate::experiment::car::{self, SWEEP};
use crate::experiment::incinerator::{self, Case};
use crate::experiment::{
    ensemble_run, job_seed, matrix_by_name, threshold, Cell, Options, Report, Table,
};
use crate::learn::Algo;
use crate::network::compare::compare;
use crate::network::sample::sample;
use crate::{Error, Result};

/// The four edge-matrix variants.
pub fn variants() -> [(Weighting, Counting); 4] {
    [
        (Weighting::Uniform, Counting::Dag),
        (Weighting::Score, Counting::Dag),
        (Weighting::Uniform, Counting::Equivalence),
        (Weighting::Score, Counting::Equivalence),
    ]
}

fn variant_label(w: Weighting, c: Counting) -> String {
    format!(
        "{} / {}",
        if w == Weighting::Score {
            "score-weighted"
        } else {
            "uniform"
        },
        if c == Counting::Equivalence {
            "equivalence"
        } else {
            "DAG"
        }
    )
}

/// Table car_variants: every edge-matrix variant of the all-roots GS+MWST ensemble on the car
/// data set of `bnlab experiment car`, over the threshold sweep.
fn car_variants_table(o: &Options) -> Result<Table> {
    let net = car::load(o)?;
    let names = net.names();
    let d15 = o.shuffled(&sample(&net, 15_000, job_seed(o.seed, 15_000))?, 15_000);
    let r = ensemble_run(
        &d15,
        Algo::GsMwst(Default::default()),
        Roots::All,
        1,
        Subsets::All,
        o.seed,
        o.threads,
    )?;
    let mut cols = vec!["threshold".to_string()];
    let mut shd: Vec<Vec<usize>> = Vec::new();
    for (w, c) in variants() {
        cols.push(variant_label(w, c));
        let m = matrix_by_name(&r.matrix(d15.names().to_vec(), w, c)?, &names)?;
        let mut col = Vec::new();
        for &t in &SWEEP {
            col.push(compare(&threshold(&m, t)?, &net.dag)?.shd);
        }
        shd.push(col);
    }
    for c in [Counting::Dag, Counting::Equivalence] {
        cols.push(format!(
            "{}, undirected",
            variant_label(Weighting::Uniform, c)
        ));
        let m = matrix_by_name(
            &r.matrix(d15.names().to_vec(), Weighting::Uniform, c)?,
            &names,
        )?;
        let mut col = Vec::new();
        for &t in &SWEEP {
            col.push(
                compare(
                    &crate::experiment::threshold_with(&m, t, Presence::Undirected)?,
                    &net.dag,
                )?
                .shd,
            );
        }
        shd.push(col);
    }
    let mut t3 = Table::with_columns(
        "car_variants",
        "Car, 15 000 rows (columns shuffled): SHD of the thresholded all-roots GS+MWST DAG by edge-matrix variant",
        cols,
    );
    for (k, &t) in SWEEP.iter().enumerate() {
        let mut row = vec![Cell::Num(t, 2)];
        row.extend(shd.iter().map(|c| Cell::from(c[k])));
        t3.push(row);
    }
    t3.note("Same data set as `bnlab experiment car` (table summary, 15 000 rows).");
    Ok(t3)
}

/// Runs the experiment.
pub fn run(o: &Options) -> Result<Report> {
    let model = incinerator::load_model(o)?;
    let base = incinerator::thesis_discretizations();
    let pick = |n: &str| {
        base.iter()
            .find(|d| d.name == n)
            .cloned()
            .ok_or_else(|| Error::unknown("discretization", n))
    };
    let discs = vec![
        pick("Eqb2")?,
        pick("Eqb2")?.soft(0.5),
        pick("Eqb3")?,
        pick("Eqb3")?.soft(0.5),
        pick("Gcomp")?,
        pick("Gcomp")?.soft(1.0),
    ];
    let mut cases = vec![Case::GsMwstKnown, Case::Gs];
    for (w, c) in variants() {
        cases.push(Case::Ensemble {
            threshold: 0.75,
            weighting: w,
            counting: c,
            presence: Presence::Directed,
        });
    }
    cases.push(Case::ensemble_with(0.75, Presence::Undirected));
    let all: Vec<Vec<Case>> = discs.iter().map(|_| cases.clone()).collect();
    let (sizes, reps) = incinerator::plan(o);
    let st = incinerator::study(&model, &discs, &all, &sizes, reps, o)?;
    let mut t1 = st.by_algorithm_table("incinerator_soft");
    t1.title =
        "Incinerator (columns shuffled): hard vs soft discretization and the edge-matrix variants (% exact DAG)"
            .into();
    let mut t1c = st.cpdag_by_algorithm_table("incinerator_soft_cpdag");
    t1c.title = "Incinerator (columns shuffled): hard vs soft discretization and the edge-matrix variants (% CPDAG exact)".into();
    let t2 = st.within_table("incinerator_within_k");

    let t3 = car_variants_table(o)?;
    let notes = vec![
        "Equivalence counting credits a reversible (undirected) CPDAG edge half to each direction, so such an edge never reaches a threshold above 0.5 in either direction: at 0.75 the thresholded DAG drops the edges that BIC cannot orient. It is meant for reading the matrix (strength = sum of both directions), not for a high directed threshold.".into(),
        "With the undirected presence rule (bnlearn's averaged.network: a pair is kept when its share in either direction reaches the threshold, in its majority direction) a reversible edge counts fully whichever way the runs orient it, so equivalence counting and a high threshold go together: the last two columns.".into(),
        "Score weighting gives each run the weight exp(BIC − best BIC of the runs on the same data): the ensemble moves towards the best-scoring run, at the price of the averaging that makes an ensemble robust.".into(),
    ];
    Ok(Report {
        name: "beyond".into(),
        title: "Beyond the thesis: soft discretization and edge-matrix variants".into(),
        settings: vec![
            format!(
                "incinerator: N = {sizes:?}, {reps} data sets per N, seed {}",
                o.seed
            ),
            "car: 15 000 rows, GS+MWST from all 12 roots".into(),
            o.columns_setting(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![st.states_table("incinerator_states"), t1, t1c, t2, t3],
        notes,
        seconds: 0.0,
    })
}
