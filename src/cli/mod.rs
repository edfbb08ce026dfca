//! Command-line interface: one file per subcommand, each a few lines that parse, call the
//! core and print (ARCHITECTURE.md, "Shape" and "File formats"). User errors exit 1 with a message naming file, line and
//! field; usage errors exit 2 (clap's convention).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod compare;
mod discretize;
mod ensemble;
mod evaluate;
mod experiment;
mod export;
mod fit;
mod infer;
mod learn;
mod learner;
mod merge;
mod output;
mod predict;
mod replay;
mod report;
mod sample;
mod score;
mod shard;
mod show;
mod slurm;
#[cfg(feature = "tui")]
mod tui;

/// bnlab: learn Bayesian-network structure from mixed continuous/discrete data.
#[derive(Parser, Debug)]
#[command(name = "bnlab", version, about, long_about = None)]
pub struct Cli {
    /// Print one JSON object on stdout instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Draw samples from a network (BIF) or a generative mixed model (.ron) into a CSV file.
    Sample(sample::SampleArgs),
    /// Score a network's structure on a data set.
    Score(score::ScoreArgs),
    /// Learn a network structure from data.
    Learn(learn::LearnArgs),
    /// Run a learner many times and average the arcs into an edge matrix; threshold it into a DAG.
    Ensemble(ensemble::EnsembleArgs),
    /// Merge the part files of a sharded ensemble into the single-machine result.
    Merge(merge::MergeArgs),
    /// Write (and submit) SLURM job-array scripts that run an ensemble as shards and merge them.
    Slurm(slurm::SlurmArgs),
    /// Recompute a saved session and compare with its stored results.
    Replay(replay::ReplayArgs),
    /// Fit the CPTs of a structure to data (maximum likelihood or a Dirichlet prior).
    Fit(fit::FitArgs),
    /// Posterior of one variable given hard and soft evidence (exact inference).
    Infer(infer::InferArgs),
    /// Classify a test set and print the confusion matrix.
    Evaluate(evaluate::EvaluateArgs),
    /// Predict a target for new raw rows with a computed session's preparation and network.
    Predict(predict::PredictArgs),
    /// Write a computed session's model as a bundle for other tools: network.bif, prep.json, README.md.
    Export(export::ExportArgs),
    /// Turn a mixed (numeric + label) CSV into discrete nodes (PCA, bins, mixtures, soft weights).
    Discretize(discretize::DiscretizeArgs),
    /// Open the terminal workbench on a session (a new one if the file is absent).
    #[cfg(feature = "tui")]
    Tui(tui::TuiArgs),
    /// Draw a network (BIF, DOT or a session's DAG) as text: layers of boxes, arcs in braille.
    Show(show::ShowArgs),
    /// Write a session as one self-contained HTML page (and its figures as SVG files).
    Report(report::ReportArgs),
    /// Compare two networks (DOT, BIF or sessions): SHD, CPDAG SHD, differing arcs and edge-matrix cells.
    Compare(compare::CompareArgs),
    /// Run a thesis experiment and print its tables (markdown, or JSON with --json).
    Experiment(experiment::ExperimentArgs),
}

/// An error for a limit variable (`BNLAB_MAX_INPUT`, `BNLAB_MAX_MEMORY`,
/// `BNLAB_CACHE_BYTES`) that is set but not a size, instead of silently using the default.
fn check_limit_env() -> bnlab::Result<()> {
    for var in [
        bnlab::io_util::INPUT_LIMIT_ENV,
        bnlab::limits::MEMORY_ENV,
        bnlab::score::CACHE_BYTES_ENV,
    ] {
        if let Some(v) = std::env::var_os(var) {
            let text = v.to_string_lossy();
            if bnlab::io_util::parse_size(&text).is_none() {
                return Err(bnlab::Error::bad_param(format!(
                    "{var}={text:?} is not a size: give whole bytes, or a whole number with \
                     K, M, G or T (powers of 1024), e.g. {var}=8G"
                )));
            }
        }
    }
    Ok(())
}

/// Parses the command line, runs the command and maps errors to exit codes.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let json = cli.json;
    if let Err(e) = check_limit_env() {
        output::report_error(&e, json);
        return ExitCode::from(1);
    }
    #[cfg(feature = "tui")]
    let tui = matches!(cli.command, None | Some(Command::Tui(_)));
    #[cfg(not(feature = "tui"))]
    let tui = false;
    if !tui {
        output::clean_temps_on_signals();
    }
    let result = match cli.command {
        #[cfg(feature = "tui")]
        None if tui::have_terminal() => tui::run(
            &tui::TuiArgs {
                session: None,
                data: None,
                recover: false,
            },
            json,
        ),
        None => {
            use clap::CommandFactory;
            #[cfg(feature = "tui")]
            eprintln!("bnlab: no terminal, so no TUI; the commands are:");
            let _ = Cli::command().print_help();
            return ExitCode::SUCCESS;
        }
        Some(Command::Sample(a)) => sample::run(&a, json),
        Some(Command::Score(a)) => score::run(&a, json),
        Some(Command::Learn(a)) => learn::run(&a, json),
        Some(Command::Ensemble(a)) => ensemble::run(&a, json),
        Some(Command::Merge(a)) => merge::run(&a, json),
        Some(Command::Slurm(a)) => slurm::run(&a, json),
        Some(Command::Replay(a)) => replay::run(&a, json),
        Some(Command::Fit(a)) => fit::run(&a, json),
        Some(Command::Infer(a)) => infer::run(&a, json),
        Some(Command::Evaluate(a)) => evaluate::run(&a, json),
        Some(Command::Discretize(a)) => discretize::run(&a, json),
        Some(Command::Predict(a)) => predict::run(&a, json),
        Some(Command::Export(a)) => export::run(&a, json),
        #[cfg(feature = "tui")]
        Some(Command::Tui(a)) => tui::run(&a, json),
        Some(Command::Experiment(a)) => experiment::run(&a, json),
        Some(Command::Show(a)) => show::run(&a, json),
        Some(Command::Compare(a)) => compare::run(&a, json),
        Some(Command::Report(a)) => report::run(&a, json),
    };
    // A closed stdout pipe ends quietly (SIGPIPE, as Unix filters); a full disk is an error.
    match output::ending(&result, &mut std::io::stdout()) {
        (output::Ending::Success, _) => ExitCode::SUCCESS,
        (output::Ending::ClosedPipe, _) => output::die_of_closed_pipe(),
        (output::Ending::Failure, late) => {
            #[expect(
                clippy::unwrap_used,
                reason = "Ending::Failure is only reached with an error, late or in `result`"
            )]
            output::report_error(late.as_ref().or(result.as_ref().err()).unwrap(), json);
            ExitCode::from(1)
        }
    }
}
