//! Merging shard parts into the result one machine gives.
//!
//! The parts must share one fingerprint and one shard count, and structural EM's settings
//! (a part of `ensemble --missing em` never merges with a complete-data part or one with
//! other EM options; the error names the part file). Their runs are put back into
//! plan order and the plan is expanded again from the spec in the header (and checked
//! against the plan hash); the edge matrix is then [`aggregate`] over those outcomes, the
//! same function a single-machine ensemble calls, so the matrices are bit-identical.

use crate::ensemble::plan::RunPlan;
use crate::ensemble::runner::{aggregate, Outcome};
use crate::ensemble::{Counting, EdgeMatrix, Weighting};
use crate::error::Location;
use crate::network::dag::Dag;
use crate::shard::fingerprint::plan_sha256;
use crate::shard::fingerprint::EmSettings;
use crate::shard::part::{Part, PartHeader, PART_FORMAT};
use crate::{Error, Result};

/// The union of some parts of one plan.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The header of the first part (its `shard` is that part's).
    pub header: PartHeader,
    /// The plan, expanded again from the header's spec.
    pub plan: RunPlan,
    /// One outcome per run of the plan; runs of absent shards are [`Outcome::NotRun`].
    pub outcomes: Vec<Outcome>,
    /// Shards with a part, ascending.
    pub present: Vec<usize>,
    /// Shards without a part, ascending.
    pub missing_shards: Vec<usize>,
    /// Runs of the missing shards, ascending.
    pub missing_runs: Vec<usize>,
}

/// Merges `parts` (each with the file it came from, for messages).
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): the checks that the parts belong together, then their merge"
)]
pub fn merge_parts(parts: &[(String, Part)]) -> Result<Merged> {
    let Some((file0, first)) = parts.first() else {
        return Err(Error::no_data("merge: no part files given"));
    };
    let h0 = &first.header;
    debug_assert_eq!(h0.bnlab_part, PART_FORMAT);
    for (file, p) in &parts[1..] {
        let h = &p.header;
        if h.em != h0.em {
            return Err(Error::part(
                Location::new(file.as_str(), 1).field("em"),
                format!(
                    "learned with {} but {file0} with {}: parts of runs with and without \
                     structural EM, or with other EM options, do not merge",
                    EmSettings::describe(h.em.as_ref()),
                    EmSettings::describe(h0.em.as_ref())
                ),
            ));
        }
        if let Some(what) = h0.fingerprint.mismatch(&h.fingerprint) {
            return Err(Error::part(
                Location::new(file.as_str(), 0).field("fingerprint"),
                format!("from another plan than {file0}: {what}"),
            ));
        }
        if h.shard.count != h0.shard.count {
            return Err(Error::part(
                Location::new(file.as_str(), 1).field("shard"),
                format!(
                    "shard {}/{} but {file0} is shard {}/{}: the shard counts differ",
                    h.shard.index, h.shard.count, h0.shard.index, h0.shard.count
                ),
            ));
        }
        if h.runs != h0.runs || h.names != h0.names || h.spec != h0.spec {
            return Err(Error::part(
                Location::new(file.as_str(), 1).field("header"),
                format!("the same fingerprint as {file0} but a different header"),
            ));
        }
    }
    let plan = h0.spec.plan(&h0.names)?;
    if plan.runs.len() != h0.runs || plan_sha256(&plan)? != h0.fingerprint.plan_sha256 {
        return Err(Error::part(Location::new(file0.as_str(), 1).field("spec"), format!(
            "this bnlab ({}) expands the plan differently from the bnlab that wrote the part ({}); merge with that version",
            env!("CARGO_PKG_VERSION"),
            h0.bnlab
        )));
    }
    let count = h0.shard.count;
    let mut owner: Vec<Option<usize>> = vec![None; count];
    let mut outcomes = vec![Outcome::NotRun; plan.runs.len()];
    for (pi, (file, p)) in parts.iter().enumerate() {
        let k = p.header.shard.index;
        if let Some(prev) = owner[k] {
            if parts[prev].1.runs != p.runs {
                return Err(Error::part(
                    Location::new(file.as_str(), 0).field("runs"),
                    format!(
                        "shard {k}/{count}, as {} is, but with different runs",
                        parts[prev].0
                    ),
                ));
            }
            continue;
        }
        owner[k] = Some(pi);
        for r in &p.runs {
            let spec = &plan.runs[r.index];
            if spec.seed != r.seed {
                return Err(Error::part(
                    Location::new(file.as_str(), 0).field("seed"),
                    format!(
                        "run {} has seed {} but the plan gives it {}",
                        r.index, r.seed, spec.seed
                    ),
                ));
            }
            let size = plan.subsets[spec.subset].len();
            outcomes[r.index] = match &r.outcome {
                Outcome::Done {
                    dag,
                    score,
                    undirected,
                    seconds,
                } => {
                    let edges = dag.edges();
                    if edges
                        .iter()
                        .chain(undirected)
                        .any(|&(a, b)| a >= size || b >= size)
                    {
                        return Err(Error::part(
                            Location::new(file.as_str(), 0).field("arcs"),
                            format!(
                                "run {} names a node outside its subset of {size} nodes",
                                r.index
                            ),
                        ));
                    }
                    let dag = Dag::from_edges(size, &edges).map_err(|_| {
                        Error::part(
                            Location::new(file.as_str(), 0).field("arcs"),
                            format!("run {} is not acyclic", r.index),
                        )
                    })?;
                    Outcome::Done {
                        dag: dag.into(),
                        score: *score,
                        undirected: undirected.clone(),
                        seconds: *seconds,
                    }
                }
                other => other.clone(),
            };
        }
    }
    let present: Vec<usize> = (0..count).filter(|&k| owner[k].is_some()).collect();
    let missing_shards: Vec<usize> = (0..count).filter(|&k| owner[k].is_none()).collect();
    let mut missing_runs: Vec<usize> = (0..plan.runs.len())
        .filter(|&i| owner[i % count].is_none())
        .collect();
    missing_runs.sort_unstable();
    Ok(Merged {
        header: h0.clone(),
        plan,
        outcomes,
        present,
        missing_shards,
        missing_runs,
    })
}

impl Merged {
    /// Runs that finished (failed runs inside a part count as unfinished, as on one machine).
    pub fn finished(&self) -> usize {
        self.outcomes
            .iter()
            .filter(|o| matches!(o, Outcome::Done { .. }))
            .count()
    }

    /// Whether every shard is there.
    pub fn complete(&self) -> bool {
        self.missing_shards.is_empty()
    }

    /// The edge matrix of the runs present.
    pub fn matrix(&self, weighting: Weighting, counting: Counting) -> Result<EdgeMatrix> {
        aggregate(
            &self.plan,
            &self.outcomes,
            self.header.names.clone(),
            weighting,
            counting,
        )
    }

    /// The error for an incomplete merge: the missing shards and their runs.
    pub fn missing_error(&self) -> Error {
        Error::no_data(format!(
            "{} of {} shards missing ({}): runs {} are missing; rerun those shards or merge with --allow-partial",
            self.missing_shards.len(),
            self.header.shard.count,
            list(&self.missing_shards, 50),
            list(&self.missing_runs, 200)
        ))
    }
}

/// `a, b, c` with at most `max` items and "... (N more)".
pub fn list(v: &[usize], max: usize) -> String {
    let mut s: Vec<String> = v.iter().take(max).map(|x| x.to_string()).collect();
    if v.len() > max {
        s.push(format!("... ({} more)", v.len() - max));
    }
    s.join(", ")
}
