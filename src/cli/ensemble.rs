//! `bnlab ensemble --data D.csv [--algo ALGO] [--roots all] [--restarts R] [--bootstrap B]
//! [--decompose SIZE] [--threads T] [--seed S] [--threshold T|auto] [--presence directed|undirected]
//! [--truth NET.bif]`

use std::path::{Path, PathBuf};
use std::sync::mpsc;

use bnlab::ensemble::threshold::dot_with_shares;
use bnlab::ensemble::{
    run_ensemble, run_ensemble_em, CacheMode, Counting, EdgeMatrix, EmRuns, EnsembleSpec, Event,
    Presence, Roots, RunOptions, RunSettings, Subsets, Weighting,
};
use bnlab::learn::structural_em::StructuralEmOptions;
use bnlab::learn::Algo;
use bnlab::network::bayesnet::BayesNet;
use bnlab::network::bif;
use bnlab::session::compute::{self, ThresholdSettings, ThresholdedMatrix};
use bnlab::session::model::Threshold;

use bnlab::{Error, Result};

use super::learner::{push_opt, LearnerArgs};
use super::output::{out, outln, print_json, progress_thread, truth_lines};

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
    #[arg(long, value_parser = Roots::parse)]
    pub roots: Option<Roots>,
    /// Runs per root (restarts after the first start from a seeded random perturbation;
    /// for boss, from seeded random orders). Default 1, or 10 without --algo (the default
    /// ensemble).
    #[arg(long)]
    pub restarts: Option<usize>,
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
    /// Score cache: shared (default), per-run or off (for measuring what it saves).
    #[arg(long, default_value = "shared", value_parser = CacheMode::parse)]
    pub cache: CacheMode,
    /// Run only shard K/N (0-based) of the plan, or `auto` (from SLURM_ARRAY_TASK_ID,
    /// SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT), and write its part file
    /// (`--part-out`) instead of the matrix; `bnlab merge` combines the parts.
    #[arg(long, requires = "part_out")]
    pub shard: Option<String>,
    /// The part file a shard writes (with a `.times` sidecar of wall-clock seconds).
    #[arg(long, requires = "shard")]
    pub part_out: Option<PathBuf>,
    /// With --missing em (structural EM in every run): at most this many structure
    /// searches per run.
    #[arg(long, default_value_t = 10)]
    pub em_rounds: usize,
    /// With --missing em: EM's tolerance on the log-likelihood's relative change.
    #[arg(long, default_value_t = 1e-6)]
    pub em_tol: f64,
    /// With --missing em: at most this many EM iterations per round.
    #[arg(long, default_value_t = 100)]
    pub em_iters: usize,
    /// Threshold, counting and output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// What turns a matrix into results: threshold and counting options, ground truth and output
/// files (shared by `ensemble` and `merge`).
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Threshold in [0, 1], or `auto` (Scutari & Nagarajan's L1 method).
    #[arg(long, default_value = "0.5", value_parser = Threshold::parse)]
    pub threshold: Threshold,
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

fn abs(p: &Path) -> Result<String> {
    std::path::absolute(p)
        .map(|p| p.display().to_string())
        .map_err(|e| Error::io(p, e))
}

impl EnsembleArgs {
    /// Runs per root: `--restarts`, else 1 for a learner given with `--algo`, else the
    /// default ensemble's [`bnlab::ensemble::DEFAULT_RUNS`].
    pub fn restarts(&self) -> usize {
        self.restarts.unwrap_or(if self.learner.algo.is_none() {
            bnlab::ensemble::DEFAULT_RUNS
        } else {
            1
        })
    }

    /// The learner, its score and the runs the options give (the score not yet resolved for
    /// the data: [`RunSettings::for_data`]); `--perturb` is refused
    /// ([`refuse_ignored_perturb`]).
    pub fn run_settings(&self) -> Result<RunSettings> {
        let score = self.learner.score_kind()?;
        let algo = self.learner.algo()?;
        refuse_ignored_perturb(self, &algo)?;
        Ok(RunSettings {
            algo,
            score,
            roots: self.roots.clone().unwrap_or_default(),
            restarts: self.restarts(),
            bootstrap: self.bootstrap,
            subsets: match self.decompose {
                Some(size) => Subsets::Cover { size },
                None => Subsets::All,
            },
        })
    }

    /// The options that define the runs, as command-line words with absolute paths (for the
    /// shards of a job script; threads, shard and part are the script's).
    pub fn shard_args(&self) -> Result<Vec<String>> {
        let mut out = vec!["--data".to_string(), abs(&self.data)?];
        out.extend(self.learner.to_args());
        push_opt(
            &mut out,
            "roots",
            &self.roots.as_ref().and_then(Roots::to_arg),
        );
        out.extend(["--restarts".into(), self.restarts().to_string()]);
        push_opt(&mut out, "bootstrap", &self.bootstrap);
        push_opt(&mut out, "decompose", &self.decompose);
        out.extend(["--seed".into(), self.seed.to_string()]);
        out.extend(["--cache".into(), self.cache.name().into()]);
        if self.learner.missing == bnlab::data::Missing::Em {
            // Structural EM's options change every run: the shards run with the same.
            out.extend(["--em-rounds".into(), self.em_rounds.to_string()]);
            out.extend(["--em-tol".into(), format!("{:?}", self.em_tol)]);
            out.extend(["--em-iters".into(), self.em_iters.to_string()]);
        }
        // The truth never changes what is learned (it only scores the result): merge's.
        Ok(out)
    }
}

impl OutputArgs {
    /// The options as command-line words with absolute paths (for a merge job).
    pub fn to_args(&self) -> Result<Vec<String>> {
        let mut out = vec![
            "--threshold".to_string(),
            self.threshold.to_string(),
            "--presence".into(),
            self.presence.clone(),
        ];
        if self.score_weighted {
            out.push("--score-weighted".into());
        }
        if self.equivalence {
            out.push("--equivalence".into());
        }
        for (flag, p) in [
            ("--truth", &self.truth),
            ("--strength-csv", &self.strength_csv),
            ("--out", &self.out),
        ] {
            if let Some(p) = p {
                out.extend([flag.to_string(), abs(p)?]);
            }
        }
        Ok(out)
    }
}

/// Refuses `--perturb`, which an ensemble would ignore: it sizes a learner's own restarts
/// (`bnlab learn --restarts R --perturb P`), while in an ensemble `--restarts` counts runs,
/// the learner keeps no restarts of its own, and each run after a root's first starts from
/// a seeded perturbation of fixed size (`ensemble::runner`).
pub fn refuse_ignored_perturb(a: &EnsembleArgs, algo: &Algo) -> Result<()> {
    if a.learner.perturb.is_none() {
        return Ok(());
    }
    Err(Error::bad_param(format!(
        "ensemble: --perturb has no effect here: --restarts counts runs, and {} keeps no \
         restarts of its own in an ensemble; --perturb sizes the restarts of `bnlab learn \
         --algo {} --restarts R --perturb P`",
        algo.name(),
        algo.name()
    )))
}

/// Runs `ensemble`.
pub fn run(a: &EnsembleArgs, json: bool) -> Result<()> {
    super::output::distinct_outputs(&[
        ("-o", a.output.out.as_deref()),
        ("--strength-csv", a.output.strength_csv.as_deref()),
        ("--part-out", a.part_out.as_deref()),
    ])?;
    // Bad settings fail before any file is read (clap has parsed the values; this checks
    // the learner and the runs, and the plan holds the checked learner).
    let runs = a.run_settings()?;
    runs.check()?;
    let truth = a.output.truth.as_ref().map(bif::read_bif).transpose()?;
    let em = em_data(a)?;
    // The truth is for scoring the result only: the data are read as they are (not with the
    // truth's states or node order), so giving it never changes what is learned.
    let data = em.as_ref().map(|inc| inc.data().clone());
    let data = data.map_or_else(|| a.learner.read_data(&a.data, None), Ok)?;
    for w in bnlab::data::csv::continuous_warnings(&data) {
        eprintln!("warning: {w}");
    }
    if let Some(note) = bnlab::score::counts::sparse_counting_note(&data) {
        eprintln!("note: {note}");
    }
    let names = data.names().to_vec();
    let constraints = a.learner.constraints(&data)?;
    let spec = EnsembleSpec {
        runs: runs.for_data(&data)?,
        constraints,
        seed: a.seed,
    };
    let options = RunOptions {
        threads: a.threads,
        cache: a.cache,
    };
    if let Ok(plan) = spec.plan(&names) {
        if let Some(note) = bnlab::ensemble::runner::effective_threads(a.threads, plan.runs.len()).1
        {
            eprintln!("note: {note}");
        }
    }
    if let Some(shard) = &a.shard {
        return run_as_shard(a, shard, &data, &spec, em.as_ref(), &options, json);
    }
    let (tx, rx) = mpsc::channel::<Event>();
    let progress = progress_thread(rx, json);
    let result = match &em {
        Some(inc) => run_ensemble_em(em_runs(a, inc), &spec, &options, Some(tx), None),
        None => run_ensemble(&data, &spec, &options, Some(tx), None),
    };
    let _ = progress.join();
    let result = result?;
    let matrix = result.matrix(names.clone(), a.output.weighting(), a.output.counting())?;
    let headline = format!(
        "{} runs ({} finished) of {} on {} subset(s), {:.2} s; cache {} hits / {} misses",
        result.plan.runs.len(),
        result.finished(),
        a.learner.algo_name(),
        result.plan.subsets.len(),
        result.seconds,
        result.cache.hits,
        result.cache.misses
    );
    let mut head = serde_json::json!({
        "runs": result.plan.runs.len(),
        "finished": result.finished(),
        "subsets": result.plan.subsets.len(),
    });
    let headline = note_em(em.as_ref(), headline, &mut head);
    let tail = serde_json::json!({
        "seconds": result.seconds,
        "cache": {
            "hits": result.cache.hits,
            "misses": result.cache.misses,
            "entries": result.cache.entries,
            "bytes": result.cache.bytes,
            "evicted": result.cache.evicted,
        },
    });
    report(
        &a.output,
        &Summary {
            names: &names,
            matrix: &matrix,
            required: &spec.constraints.required,
            forbidden: &spec.constraints.forbidden,
            truth: truth.as_ref(),
            headline,
            head,
            tail,
        },
        json,
    )
}

/// `ensemble --shard K/N --part-out P`: runs the shard's runs (by structural EM with
/// `--missing em`, `data` then being `em`'s codes) and writes its part.
fn run_as_shard(
    a: &EnsembleArgs,
    shard: &str,
    data: &bnlab::data::Dataset,
    spec: &EnsembleSpec,
    em: Option<&bnlab::data::missing::Incomplete>,
    options: &RunOptions,
    json: bool,
) -> Result<()> {
    let part_out = a
        .part_out
        .as_deref()
        .ok_or_else(|| Error::bad_param("--shard requires --part-out"))?;
    let data_sha = compute::file_sha256(&a.data)?;
    let src = bnlab::shard::ShardSource {
        data,
        spec,
        data_sha256: &data_sha,
        preparation: &serde_json::Value::Null,
        source: &a.data.display().to_string(),
        em: em.map(|inc| em_runs(a, inc)),
    };
    let shard = bnlab::shard::Shard::from_arg(shard)?;
    super::shard::run_shard(&src, shard, part_out, options, json)
}

/// With `--missing em`: what every shard would refuse (for `bnlab slurm`, before anything
/// is queued): a learner structural EM does not run, and bad EM options. Nothing without
/// `--missing em`.
pub fn check_em_shards(a: &EnsembleArgs) -> Result<()> {
    if a.learner.missing != bnlab::data::Missing::Em {
        return Ok(());
    }
    bnlab::learn::structural_em::check_learner(&a.learner.algo()?)?;
    StructuralEmOptions {
        max_rounds: a.em_rounds,
        em: bnlab::infer::em::EmOptions {
            tol: a.em_tol,
            max_iter: a.em_iters,
        },
    }
    .check()
}

/// With `--missing em`: the data with their empty cells kept (a discrete CSV, or with
/// --spec the raw mixed CSV prepared by the node specs).
fn em_data(a: &EnsembleArgs) -> Result<Option<bnlab::data::missing::Incomplete>> {
    if a.learner.missing != bnlab::data::Missing::Em {
        return Ok(None);
    }
    Ok(Some(a.learner.read_incomplete(&a.data)?))
}

/// The structural EM of every run, from `--em-rounds`, `--em-tol` and `--em-iters`.
fn em_runs<'a>(a: &EnsembleArgs, inc: &'a bnlab::data::missing::Incomplete) -> EmRuns<'a> {
    EmRuns {
        data: inc,
        options: StructuralEmOptions {
            max_rounds: a.em_rounds,
            em: bnlab::infer::em::EmOptions {
                tol: a.em_tol,
                max_iter: a.em_iters,
            },
        },
    }
}

/// The headline and JSON head with `--missing em`'s note (unchanged without it).
fn note_em(
    em: Option<&bnlab::data::missing::Incomplete>,
    headline: String,
    head: &mut serde_json::Value,
) -> String {
    let Some(inc) = em else {
        return headline;
    };
    head["missing"] = "em".into();
    head["missing_cells"] = inc.missing_cells().into();
    format!(
        "{headline}; structural EM in every run ({} missing cells)",
        inc.missing_cells()
    )
}

/// A matrix and what to say about it.
pub struct Summary<'a> {
    /// Node names.
    pub names: &'a [String],
    /// The edge matrix.
    pub matrix: &'a EdgeMatrix,
    /// Required arcs (kept by the threshold).
    pub required: &'a [(usize, usize)],
    /// Forbidden arcs.
    pub forbidden: &'a [(usize, usize)],
    /// Ground truth to compare with.
    pub truth: Option<&'a BayesNet>,
    /// The first line of the text output.
    pub headline: String,
    /// JSON fields after `nodes` (an object).
    pub head: serde_json::Value,
    /// JSON fields after `skipped` (an object).
    pub tail: serde_json::Value,
}

impl OutputArgs {
    /// The run weighting.
    pub fn weighting(&self) -> Weighting {
        if self.score_weighted {
            Weighting::Score
        } else {
            Weighting::Uniform
        }
    }

    /// The arc counting.
    pub fn counting(&self) -> Counting {
        if self.equivalence {
            Counting::Equivalence
        } else {
            Counting::Dag
        }
    }
}

fn extend(out: &mut serde_json::Value, more: &serde_json::Value) {
    if let (Some(o), Some(m)) = (out.as_object_mut(), more.as_object()) {
        for (k, v) in m {
            o.insert(k.clone(), v.clone());
        }
    }
}

/// Thresholds the matrix, compares with the truth, writes the output files and prints the
/// result (shared by `ensemble` and `merge`). The threshold step is the library's
/// ([`compute::threshold_matrix`]), the one sessions and the TUI use.
pub fn report(a: &OutputArgs, r: &Summary, json: bool) -> Result<()> {
    let names = r.names;
    let matrix = r.matrix;
    let presence = Presence::parse(&a.presence)?;
    let settings = ThresholdSettings {
        threshold: a.threshold,
        presence,
        forced: r.required,
        forbidden: r.forbidden,
    };
    let truth = match r.truth {
        Some(net) => {
            let net_names = net.names();
            Some(net.dag.remap(&net_names, names, |_, v| Error::Unknown {
                kind: "node",
                name: net_names[v].clone(),
                hint: Some(format!("nodes are: {}", names.join(", "))),
            })?)
        }
        None => None,
    };
    let out = compute::threshold_matrix(matrix, names, &settings, truth.as_ref())?;
    if let Some(p) = &a.strength_csv {
        bnlab::io_util::write_string_atomic(p, &matrix.strength_csv())?;
    }
    if let Some(p) = &a.out {
        let text = dot_with_shares("ensemble", names, &out.thresholded.dag, Some(&matrix.share));
        bnlab::io_util::write_string_atomic(p, &text)?;
    }
    if json {
        print_json(&report_json(a, r, &out))?;
    } else {
        print_matrix(r)?;
        print_thresholded(names, matrix, &out, presence)?;
    }
    Ok(())
}

/// An arc's share in the threshold output, with the pair's undirected strength when that is
/// what the undirected rule compared with the threshold (the reverse share is not zero).
pub fn arc_strength(matrix: &EdgeMatrix, x: usize, y: usize, presence: Presence) -> String {
    let share = format!("{:.0}%", 100.0 * matrix.share[x][y]);
    if presence == Presence::Undirected && matrix.share[y][x] > 0.0 {
        format!("{share}; pair {:.0}%", 100.0 * matrix.strength(x, y))
    } else {
        share
    }
}

fn arc_names(names: &[String], arcs: &[(usize, usize)]) -> Vec<[String; 2]> {
    arcs.iter()
        .map(|&(x, y)| [names[x].clone(), names[y].clone()])
        .collect()
}

/// `report --json`: nodes, the summary's head, the matrix and the thresholded DAG, the
/// summary's tail, the comparison with the truth.
fn report_json(a: &OutputArgs, r: &Summary, out: &ThresholdedMatrix) -> serde_json::Value {
    let names = r.names;
    let th = &out.thresholded;
    let mut json = serde_json::json!({ "nodes": names });
    extend(&mut json, &r.head);
    extend(
        &mut json,
        &serde_json::json!({
            "matrix": r.matrix.share,
            "threshold": out.threshold,
            "presence": a.presence,
            "edges": arc_names(names, &th.dag.edges()),
            "skipped": arc_names(names, &th.skipped),
        }),
    );
    extend(&mut json, &r.tail);
    if let Some(c) = &out.truth {
        json["truth"] = c.to_json(names);
    }
    json
}

/// The headline, the edge matrix as a table of percentages with a legend, and the pairs the
/// runs orient both ways.
fn print_matrix(r: &Summary) -> Result<()> {
    let (names, matrix) = (r.names, r.matrix);
    let n = names.len();
    let w = 5;
    outln!("{}", r.headline);
    // Rows and columns are numbered (names in the legend below): truncated names are not
    // unique (ALARM has several MINVO..., VENT...). Each cell is a share in % and a mark,
    // `~` when the runs orient the pair both ways.
    let iw = n.to_string().len().max(2);
    outln!(
        "edge matrix (% of runs with row -> column; ~ both ways: each direction in >= {:.0}% of the runs holding the pair):",
        100.0 * bnlab::ensemble::edge_matrix::BOTH_WAYS_SHARE
    );
    out!("{:>iw$} ", "");
    for j in 0..n {
        out!("{:>w$}", j + 1, w = w - 1);
        out!(" ");
    }
    outln!();
    for i in 0..n {
        out!("{:>iw$} ", i + 1);
        for j in 0..n {
            if i == j {
                out!("{:>w$} ", "-", w = w - 1);
            } else {
                let mark = if matrix.both_ways(i, j) { '~' } else { ' ' };
                out!("{:>w$.0}{mark}", 100.0 * matrix.share[i][j], w = w - 1);
            }
        }
        outln!();
    }
    let legend: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, s)| format!("{} {s}", i + 1))
        .collect();
    outln!("nodes: {}", legend.join(", "));
    let both = matrix.both_ways_pairs();
    if !both.is_empty() {
        outln!("oriented both ways by the runs (--require one direction to decide):");
        for (x, y) in both {
            outln!(
                "  {} -- {}  ({:.0}% / {:.0}%)",
                names[x],
                names[y],
                100.0 * matrix.share[x][y],
                100.0 * matrix.share[y][x]
            );
        }
    }
    Ok(())
}

/// The threshold, the DAG's arcs with their shares, the skipped arcs and the comparison
/// with the truth. Under the undirected rule an arc whose pair the runs also drew the other
/// way shows the undirected strength that passed the threshold too:
/// `a -> b  (52%; pair 100%)`.
fn print_thresholded(
    names: &[String],
    matrix: &EdgeMatrix,
    out: &ThresholdedMatrix,
    presence: Presence,
) -> Result<()> {
    let th = &out.thresholded;
    outln!(
        "threshold {:.3}: {} arcs",
        out.threshold,
        th.dag.edge_count()
    );
    for (x, y) in th.dag.edges() {
        outln!(
            "  {} -> {}  ({})",
            names[x],
            names[y],
            arc_strength(matrix, x, y, presence)
        );
    }
    if !th.skipped.is_empty() {
        outln!("skipped (would close a cycle):");
        for &(x, y) in &th.skipped {
            outln!("  {} -> {}", names[x], names[y]);
        }
    }
    if let Some(c) = &out.truth {
        for l in truth_lines(c, names) {
            outln!("{l}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct Wrap {
        #[command(flatten)]
        e: EnsembleArgs,
    }

    #[test]
    fn shard_args_parse_back_to_the_same_ensemble() {
        let full = [
            "x",
            "--data",
            "/d.csv",
            "--algo",
            "tabu",
            "--score",
            "bdeu:2",
            "--max-parents",
            "3",
            "--forbid",
            "A-B",
            "--require",
            "B-C",
            "--perturb",
            "2",
            "--tenure",
            "5",
            "--max-no-improve",
            "4",
            "--weights",
            "score",
            "--alpha",
            "0.01",
            "--max-cond",
            "2",
            "--orient",
            "standard",
            "--beam",
            "3",
            "--depth",
            "1",
            "--forest",
            "--roots",
            "A,B",
            "--restarts",
            "3",
            "--bootstrap",
            "4",
            "--decompose",
            "5",
            "--seed",
            "9",
            "--cache",
            "off",
        ];
        let a = Wrap::try_parse_from(full).unwrap().e;
        let words = a.shard_args().unwrap();
        let b = Wrap::try_parse_from(std::iter::once("x".to_string()).chain(words))
            .unwrap()
            .e;
        assert_eq!(format!("{:?}", a.learner), format!("{:?}", b.learner));
        assert_eq!(
            (
                a.data,
                a.roots,
                a.restarts,
                a.bootstrap,
                a.decompose,
                a.seed,
                a.cache
            ),
            (
                b.data,
                b.roots,
                b.restarts,
                b.bootstrap,
                b.decompose,
                b.seed,
                b.cache
            )
        );
        let o = Wrap::try_parse_from(
            [
                "x",
                "--data",
                "d",
                "--algo",
                "hc",
                "--threshold",
                "auto",
                "--presence",
                "directed",
            ]
            .into_iter()
            .chain(["--score-weighted", "--equivalence", "-o", "/x.dot"]),
        )
        .unwrap()
        .e
        .output;
        let back = Wrap::try_parse_from(
            ["x", "--data", "d", "--algo", "hc"]
                .into_iter()
                .map(String::from)
                .chain(o.to_args().unwrap()),
        )
        .unwrap()
        .e
        .output;
        assert_eq!(format!("{o:?}"), format!("{back:?}"));
    }
}
