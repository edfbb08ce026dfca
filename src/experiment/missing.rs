//! Issue 32 §1's missing-data benchmark: on ALARM and INSURANCE samples with cells removed
//! completely at random (5, 20 and 40 %) or depending on another variable's value (MAR),
//! compare listwise deletion, EM for the parameters (on the true DAG and on the DAG learned
//! after deletion) and structural EM with the complete-data result: SHD to the true DAG,
//! the mean log-likelihood of held-out complete rows, and the accuracy of predicting a
//! target from the other nodes on those rows. The structure learner is hc with BIC; every
//! fit uses BDeu (ESS 1), so held-out rows never have probability zero.
//!
//! Goal of the issue: structural EM at 20 % MCAR within 10 % of the complete-data SHD.

use rand::{Rng, SeedableRng};

use crate::data::dataset::Dataset;
use crate::data::missing::Incomplete;
use crate::experiment::{job_seed, require_file, Cell, Options, Report, Table};
use crate::infer::em::{em, EmOptions};
use crate::infer::fit::{fit, log_likelihood, Prior};
use crate::learn::structural_em::{search, structural_em, StructuralEmOptions};
use crate::learn::{Algo, Constraints};
use crate::network::bayesnet::BayesNet;
use crate::network::bif::read_bif;
use crate::network::compare::shd;
use crate::network::dag::Dag;
use crate::score::ScoreKind;
use crate::Result;

/// How cells are removed.
#[derive(Debug, Clone, Copy)]
enum Removal {
    /// Each cell with this probability.
    Mcar(f64),
    /// A cell of node `v` with probability 0.1 when node `(v + 1) mod n` is in its first
    /// state, else 0.4.
    Mar,
}

impl Removal {
    fn label(self) -> String {
        match self {
            Removal::Mcar(p) => format!("MCAR {:.0} %", p * 100.0),
            Removal::Mar => "MAR (0.1 / 0.4 by the next node's state)".into(),
        }
    }

    fn apply(self, data: &Dataset, seed: u64) -> Result<Incomplete> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = data.n();
        let missing = (0..n)
            .map(|v| {
                (0..data.rows())
                    .filter(|&r| {
                        let p = match self {
                            Removal::Mcar(p) => p,
                            Removal::Mar if data.codes((v + 1) % n).get(r) == 0 => 0.1,
                            Removal::Mar => 0.4,
                        };
                        rng.random::<f64>() < p
                    })
                    .collect()
            })
            .collect();
        Incomplete::new(data.clone(), missing)
    }
}

/// The held-out figures of a fitted network.
fn held_out(net: &BayesNet, test: &Dataset, target: &str) -> Result<(f64, f64)> {
    let ll = log_likelihood(net, test)? / test.rows() as f64;
    let c = crate::infer::classify(net, test, target, None)?;
    let truth = c.truth.clone().unwrap_or_default();
    let right = c
        .posteriors
        .iter()
        .zip(&truth)
        .filter(|(p, &t)| crate::infer::argmax(p) == t)
        .count();
    Ok((ll, right as f64 / test.rows().max(1) as f64))
}

/// Runs the benchmark.
#[expect(
    clippy::too_many_lines,
    reason = "one loop over networks and removals fills the one table, each method a few lines"
)]
pub fn run(o: &Options) -> Result<Report> {
    let (rows, test_rows) = if o.quick { (400, 300) } else { (1500, 1000) };
    let nets: &[(&str, &str)] = &[("alarm", "BP"), ("insurance", "PropCost")];
    let removals = [
        Removal::Mcar(0.05),
        Removal::Mcar(0.2),
        Removal::Mcar(0.4),
        Removal::Mar,
    ];
    let prior = Prior::BDeu { ess: 1.0 };
    let em_opts = EmOptions {
        tol: 1e-5,
        max_iter: if o.quick { 15 } else { 30 },
    };
    let sem_opts = StructuralEmOptions {
        max_rounds: if o.quick { 4 } else { 6 },
        em: em_opts,
    };
    let algo = Algo::from_name("hc")?;
    let constraints = Constraints::default();
    let learner_seed = o.seed;
    let mut table = Table::new(
        "missing",
        "Missing values: listwise deletion, EM (true DAG / deletion DAG) and structural EM (hc, BIC) against complete data",
        &[
            "network",
            "removal",
            "missing cells %",
            "complete rows %",
            "method",
            "SHD",
            "held-out LL / row",
            "accuracy",
            "rounds",
        ],
    );
    let mut goal_notes = Vec::new();
    for (k, &(name, target)) in nets.iter().enumerate() {
        let path = o.data(&format!("networks/{name}.bif"));
        require_file(&path)?;
        let net = read_bif(&path)?;
        let data = crate::network::sample::sample(&net, rows, job_seed(o.seed, 2 * k))?;
        let test = crate::network::sample::sample(&net, test_rows, job_seed(o.seed, 2 * k + 1))?;
        let truth = &net.dag;
        let learn = |d: &Dataset| -> Result<Dag> {
            search(&algo, ScoreKind::Bic, &constraints, learner_seed)(d)
        };
        let complete = learn(&data)?;
        let complete_shd = shd(&complete, truth)?;
        let (ll, acc) = held_out(&fit(&data, &complete, prior)?.net, &test, target)?;
        let row = |removal: &str,
                   miss: f64,
                   kept: f64,
                   method: &str,
                   s: Option<usize>,
                   ll: f64,
                   acc: f64,
                   rounds: Option<usize>| {
            vec![
                Cell::text(name),
                Cell::text(removal),
                Cell::Num(miss, 1),
                Cell::Num(kept, 1),
                Cell::text(method),
                s.map_or(Cell::Missing, |s| Cell::Int(s as i64)),
                Cell::Num(ll, 3),
                Cell::Num(acc * 100.0, 1),
                rounds.map_or(Cell::Missing, |r| Cell::Int(r as i64)),
            ]
        };
        table.push(row(
            "none",
            0.0,
            100.0,
            "complete data",
            Some(complete_shd),
            ll,
            acc,
            None,
        ));
        let (ll, acc) = held_out(&fit(&data, truth, prior)?.net, &test, target)?;
        table.push(row("none", 0.0, 100.0, "true DAG", Some(0), ll, acc, None));
        for (j, removal) in removals.iter().enumerate() {
            let inc = removal.apply(&data, job_seed(o.seed ^ 0x5EED, 10 * k + j))?;
            let label = removal.label();
            let miss = 100.0 * inc.missing_cells() as f64 / (data.rows() * data.n()) as f64;
            let kept_rows = inc.complete_rows();
            let kept = 100.0 * kept_rows as f64 / data.rows() as f64;
            let deletion = if kept_rows > 0 {
                let d = inc.drop_incomplete()?;
                let dag = learn(&d)?;
                let (ll, acc) = held_out(&fit(&d, &dag, prior)?.net, &test, target)?;
                table.push(row(
                    &label,
                    miss,
                    kept,
                    "deletion",
                    Some(shd(&dag, truth)?),
                    ll,
                    acc,
                    None,
                ));
                Some(dag)
            } else {
                table.push(vec![
                    Cell::text(name),
                    Cell::text(label.as_str()),
                    Cell::Num(miss, 1),
                    Cell::Num(kept, 1),
                    Cell::text("deletion (no complete row)"),
                ]);
                None
            };
            let e = em(&inc, truth, prior, &em_opts)?;
            let (ll, acc) = held_out(&e.fitted.net, &test, target)?;
            table.push(row(
                &label,
                miss,
                kept,
                "EM, true DAG",
                Some(0),
                ll,
                acc,
                None,
            ));
            if let Some(dag) = &deletion {
                let e = em(&inc, dag, prior, &em_opts)?;
                let (ll, acc) = held_out(&e.fitted.net, &test, target)?;
                table.push(row(
                    &label,
                    miss,
                    kept,
                    "EM, deletion DAG",
                    Some(shd(dag, truth)?),
                    ll,
                    acc,
                    None,
                ));
            }
            let r = structural_em(&inc, prior, &sem_opts, &mut |d: &Dataset| learn(d))?;
            let s = shd(&r.dag, truth)?;
            let (ll, acc) = held_out(&r.fit.fitted.net, &test, target)?;
            table.push(row(
                &label,
                miss,
                kept,
                "structural EM",
                Some(s),
                ll,
                acc,
                Some(r.rounds.len()),
            ));
            if matches!(removal, Removal::Mcar(p) if (*p - 0.2).abs() < 1e-9) {
                let met = (s as f64) <= 1.1 * complete_shd as f64;
                goal_notes.push(format!(
                    "{name}, 20 % MCAR: structural EM SHD {s} against the complete-data SHD {complete_shd}: the goal (within 10 %) is {}",
                    if met { "met" } else { "not met" }
                ));
            }
        }
    }
    Ok(Report {
        name: "missing".into(),
        title: "Missing values (issue 32 §1): deletion, EM and structural EM on ALARM and INSURANCE".into(),
        settings: vec![
            format!(
                "networks data/networks/alarm.bif (target BP) and insurance.bif (target PropCost); {rows} training rows, {test_rows} held-out complete rows; seed {}",
                o.seed
            ),
            format!(
                "hc with BIC (learner seed {learner_seed}); CPTs by BDeu (ESS 1); EM tolerance {} and at most {} iterations; structural EM at most {} rounds from the empty DAG",
                em_opts.tol, em_opts.max_iter, sem_opts.max_rounds
            ),
            "columns in the network's order".into(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables: vec![table],
        notes: goal_notes,
        seconds: 0.0,
    })
}
