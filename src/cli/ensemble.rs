//! `bnlab ensemble --data D.csv --algo ALGO [--roots all] [--restarts R] [--bootstrap B]
//! [--decompose SIZE] [--threads T] [--seed S] [--threshold T|auto] [--presence directed|undirected]
//! [--truth NET.bif]`

use std::path::PathBuf;
use std::sync::mpsc;

use bnlab::data::csv::read_discrete;
use bnlab::ensemble::{
    auto_threshold, run_ensemble, threshold::pair_strengths_with, threshold_dag_with, CacheMode,
    Counting, EnsembleSpec, Event, Presence, Roots, RunOptions, Subsets, Weighting,
};

use bnlab::network::{bif, compare, dot};

use bnlab::{Error, Result};

use super::learner::LearnerArgs;
use super::output::print_json;

/// Arguments of `ensemble`.
#[derive(clap::Args, Debug)]
pub struct EnsembleArgs {
    /// Data (CSV of state labels).
    #[arg(long)]
    pub data: PathBuf,
    /// The learner, its score, constraints and parameters.
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Roots for mwst / k2 / gs-mwst: `all`, or a comma-separated list of nodes.
    #[arg(long)]
    pub roots: Option<String>,
    /// Runs per root (restarts after the first start from a seeded random perturbation).
    #[arg(long, default_value_t = 1)]
    pub restarts: usize,
    /// Number of bootstrap resamples.
    #[arg(long)]
    pub bootstrap: Option<usize>,
    /// Learn on covering subsets of this many nodes (the decomposition approach).
    #[arg(long)]
    pub decompose: Option<usize>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Ensemble seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threshold in [0, 1], or `auto` (Scutari & Nagarajan's L1 method).
    #[arg(long, default_value = "0.5")]
    pub threshold: String,
    /// What the threshold is compared with: `undirected` (the default: the pair's share in
    /// either direction, bnlearn's averaged.network; the kept pair gets its stronger
    /// direction) or `directed` (the stronger direction's share, the thesis's rule).
    #[arg(long, default_value = "undirected")]
    pub presence: String,
    /// Weight runs by score (exp(score - best)) instead of uniformly.
    #[arg(long)]
    pub score_weighted: bool,
    /// Count each run's CPDAG (undirected edges credit both directions by half).
    #[arg(long)]
    pub equivalence: bool,
    /// Score cache: shared (default), per-run or off (for measuring what it saves).
    #[arg(long, default_value = "shared")]
    pub cache: String,
    /// Ground-truth network (BIF) to compare the thresholded DAG with.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Write the bnlab-style strength table (`from,to,strength,direction`) here.
    #[arg(long)]
    pub strength_csv: Option<PathBuf>,
    /// Write the thresholded DAG as DOT, with the shares as edge labels.
    #[arg(short = 'o', long = "out")]
    pub out: Option<PathBuf>,
}

fn abbreviate(name: &str, w: usize) -> String {
    name.chars().take(w).collect()
}

/// Runs `ensemble`.
pub fn run(a: &EnsembleArgs, json: bool) -> Result<()> {
    let score = a.learner.score_kind()?;
    let algo = a.learner.algo()?;
    let truth = a.truth.as_ref().map(bif::read_bif).transpose()?;
    // The truth is for scoring the result only: the data are read as they are (not with the
    // truth's states or node order), so giving it never changes what is learned.
    let data = read_discrete(&a.data, None)?;
    let names = data.names().to_vec();
    let roots = match a.roots.as_deref() {
        None => Roots::Default,
        Some("all") => Roots::All,
        Some(list) => Roots::List(list.split(',').map(|s| s.trim().to_string()).collect()),
    };
    let constraints = a.learner.constraints(&data)?;
    let spec = EnsembleSpec {
        algo,
        score,
        roots,
        restarts: a.restarts,
        bootstrap: a.bootstrap,
        subsets: match a.decompose {
            Some(size) => Subsets::Cover { size },
            None => Subsets::All,
        },
        constraints,
        seed: a.seed,
    };
    let cache = match a.cache.as_str() {
        "shared" => CacheMode::Shared,
        "per-run" => CacheMode::PerRun,
        "off" => CacheMode::Off,
        other => return Err(Error::unknown("cache mode", other)),
    };
    let options = RunOptions {
        threads: a.threads,
        cache,
    };
    let (tx, rx) = mpsc::channel::<Event>();
    let show = !json;
    let progress = std::thread::spawn(move || {
        let mut bar: Option<indicatif::ProgressBar> = None;
        let mut done = 0u64;
        for e in rx {
            match e {
                Event::Planned { runs } if show => {
                    let b = indicatif::ProgressBar::new(runs as u64);
                    b.set_style(
                        indicatif::ProgressStyle::with_template(
                            "{bar:40} {pos}/{len} runs  {per_sec}  eta {eta}  {msg}",
                        )
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                    );
                    bar = Some(b);
                }
                Event::Finished { score, .. } => {
                    done += 1;
                    if let Some(b) = &bar {
                        b.set_position(done);
                        b.set_message(format!("last score {score:.1}"));
                    }
                }
                Event::Failed { run, error } => {
                    done += 1;
                    if let Some(b) = &bar {
                        b.set_position(done);
                        b.println(format!("run {run} failed: {error}"));
                    }
                }
                _ => {}
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
    });
    let result = run_ensemble(&data, &spec, &options, Some(tx), None);
    let _ = progress.join();
    let result = result?;
    let weighting = if a.score_weighted {
        Weighting::Score
    } else {
        Weighting::Uniform
    };
    let counting = if a.equivalence {
        Counting::Equivalence
    } else {
        Counting::Dag
    };
    let matrix = result.matrix(names.clone(), weighting, counting)?;
    let presence = Presence::parse(&a.presence)?;
    let t = if a.threshold == "auto" {
        auto_threshold(&pair_strengths_with(&matrix.share, presence))
    } else {
        let t: f64 = a.threshold.parse().map_err(|_| {
            Error::invalid(format!(
                "threshold '{}' is not a number or 'auto'",
                a.threshold
            ))
        })?;
        t
    };
    let th = threshold_dag_with(
        &matrix.share,
        t,
        presence,
        &spec.constraints.required,
        &spec.constraints.forbidden,
        &names,
    )?;
    let cmp = match &truth {
        Some(net) => {
            let net_names = net.names();
            let true_dag = net.dag.remap(&net_names, &names, |_, v| {
                // The data's own "unknown node" error (with its list of nodes).
                data.require(&net_names[v])
                    .err()
                    .unwrap_or_else(|| Error::unknown("node", net_names[v].clone()))
            })?;
            Some(compare::compare(&th.dag, &true_dag)?)
        }
        None => None,
    };
    if let Some(p) = &a.strength_csv {
        bnlab::io_util::write_string_atomic(p, &matrix.strength_csv())?;
    }
    if let Some(p) = &a.out {
        let edges = th.dag.edges();
        let labels: Vec<String> = edges
            .iter()
            .map(|&(x, y)| format!("{:.2}", matrix.share[x][y]))
            .collect();
        let text = dot::write_dot("ensemble", &names, &edges, Some(&labels));
        bnlab::io_util::write_string_atomic(p, &text)?;
    }
    let arc_names = |arcs: &[(usize, usize)]| -> Vec<[String; 2]> {
        arcs.iter()
            .map(|&(x, y)| [names[x].clone(), names[y].clone()])
            .collect()
    };
    if json {
        let mut out = serde_json::json!({
            "nodes": names,
            "runs": result.plan.runs.len(),
            "finished": result.finished(),
            "subsets": result.plan.subsets.len(),
            "matrix": matrix.share,
            "threshold": t,
            "presence": a.presence,
            "edges": arc_names(&th.dag.edges()),
            "skipped": arc_names(&th.skipped),
            "seconds": result.seconds,
            "cache": {"hits": result.cache.hits, "misses": result.cache.misses},
        });
        if let Some(c) = &cmp {
            out["truth"] = c.to_json(&names);
        }
        print_json(&out);
        return Ok(());
    }
    let n = names.len();
    let w = 5;
    println!(
        "{} runs ({} finished) of {} on {} subset(s), {:.2} s; cache {} hits / {} misses",
        result.plan.runs.len(),
        result.finished(),
        a.learner.algo,
        result.plan.subsets.len(),
        result.seconds,
        result.cache.hits,
        result.cache.misses
    );
    println!("edge matrix (% of runs with row -> column):");
    print!("{:>w$} ", "");
    for j in 0..n {
        print!("{:>w$}", abbreviate(&names[j], w - 1));
    }
    println!();
    for i in 0..n {
        print!("{:>w$} ", abbreviate(&names[i], w));
        for j in 0..n {
            if i == j {
                print!("{:>w$}", "-");
            } else {
                print!("{:>w$.0}", 100.0 * matrix.share[i][j]);
            }
        }
        println!();
    }
    println!("threshold {t:.3}: {} arcs", th.dag.edge_count());
    for (x, y) in th.dag.edges() {
        println!(
            "  {} -> {}  ({:.0}%)",
            names[x],
            names[y],
            100.0 * matrix.share[x][y]
        );
    }
    if !th.skipped.is_empty() {
        println!("skipped (would close a cycle):");
        for &(x, y) in &th.skipped {
            println!("  {} -> {}", names[x], names[y]);
        }
    }
    if let Some(c) = &cmp {
        println!(
            "vs truth: SHD {} (missing {}, extra {}, reversed {}){}",
            c.shd,
            c.missing,
            c.extra,
            c.reversed,
            if c.exact { ", exact" } else { "" }
        );
    }
    Ok(())
}
