//! Posteriors of a target for new rows whose evidence may have gaps.
//!
//! Each row has, per evidence variable, a hard state, a soft (likelihood) finding or nothing
//! (missing: the variable is marginalised). Rows are grouped by their pattern of present
//! variables; each pattern gets its own [`Classifier`] (pruned to what the target depends on
//! given that pattern, so a row with every feature missing gets the prior), and within a
//! pattern rows with the same requisite evidence share one computation. The distinct
//! computations run in parallel, each independently, so results do not depend on the thread
//! count.

use std::collections::HashMap;

use ndarray::Array2;
use rayon::prelude::*;

use crate::infer::classify::Classifier;
use crate::infer::confusion::{argmax, ConfusionMatrix};
use crate::network::bayesnet::BayesNet;
use crate::prep::observe::Observations;
use crate::{Error, Result};

/// The observations of one evidence variable over the rows.
#[derive(Debug, Clone, Copy)]
pub struct EvidenceColumn<'a> {
    /// The network variable.
    pub var: usize,
    /// Hard state per row (ignored where missing or soft).
    pub codes: &'a [usize],
    /// Soft weights per row (rows × states), when the variable gives soft findings.
    pub soft: Option<&'a Array2<f64>>,
    /// Whether the row has no value (`None`: never missing).
    pub missing: Option<&'a [bool]>,
}

/// Posteriors of the target for every row.
#[derive(Debug, Clone, PartialEq)]
pub struct Posteriors {
    /// One posterior per row.
    pub posteriors: Vec<Vec<f64>>,
    /// Distinct posterior computations.
    pub distinct: usize,
    /// Distinct patterns of present evidence variables.
    pub patterns: usize,
    /// Evidence variables the target depends on in at least one pattern (ascending).
    pub requisite: Vec<usize>,
}

/// The posterior of `target` in every one of `rows` rows given `columns` (see the module
/// docs). `row_label(r)` names row `r` in errors (e.g. its file line).
#[expect(
    clippy::too_many_lines,
    reason = "patterns, one classifier per pattern and the distinct evidence keys (commented below) are steps over the same row tables"
)]
pub fn posteriors(
    net: &BayesNet,
    target: usize,
    columns: &[EvidenceColumn],
    rows: usize,
    row_label: &(dyn Fn(usize) -> String + Sync),
) -> Result<Posteriors> {
    let mut cols: Vec<EvidenceColumn> = columns.to_vec();
    cols.sort_by_key(|c| c.var);
    for c in &cols {
        if c.var >= net.n() || c.var == target {
            return Err(Error::inconsistent(format!(
                "evidence variable {} is out of range or the target",
                c.var
            )));
        }
        if c.codes.len() != rows
            || c.missing.is_some_and(|m| m.len() != rows)
            || c.soft.is_some_and(|w| {
                w.nrows() != rows || w.ncols() != net.variables[c.var].cardinality()
            })
        {
            return Err(Error::inconsistent(format!(
                "evidence on '{}' does not have {rows} rows of its {} states",
                net.variables[c.var].name,
                net.variables[c.var].cardinality()
            )));
        }
    }
    // Patterns of present columns.
    let present = |c: &EvidenceColumn, r: usize| !c.missing.is_some_and(|m| m[r]);
    let mut pattern_index: HashMap<Vec<bool>, usize> = HashMap::new();
    let mut patterns: Vec<Vec<bool>> = Vec::new();
    let mut row_pattern = Vec::with_capacity(rows);
    let mut key_buf = Vec::with_capacity(cols.len());
    for r in 0..rows {
        key_buf.clear();
        key_buf.extend(cols.iter().map(|c| present(c, r)));
        let p = match pattern_index.get(&key_buf) {
            Some(&p) => p,
            None => {
                pattern_index.insert(key_buf.clone(), patterns.len());
                patterns.push(key_buf.clone());
                patterns.len() - 1
            }
        };
        row_pattern.push(p);
    }
    // One classifier per pattern.
    let classifiers: Vec<(Classifier, Vec<usize>, Vec<usize>)> = patterns
        .par_iter()
        .map(|pat| {
            let on: Vec<&EvidenceColumn> = cols
                .iter()
                .zip(pat)
                .filter(|(_, &p)| p)
                .map(|(c, _)| c)
                .collect();
            let hard: Vec<usize> = on
                .iter()
                .filter(|c| c.soft.is_none())
                .map(|c| c.var)
                .collect();
            let soft: Vec<usize> = on
                .iter()
                .filter(|c| c.soft.is_some())
                .map(|c| c.var)
                .collect();
            let clf = Classifier::new(net, target, &hard, &soft)?;
            let col_of = |v: usize| cols.iter().position(|c| c.var == v).unwrap_or(0);
            let hc = clf.requisite_hard().iter().map(|&v| col_of(v)).collect();
            let sc = clf.requisite_soft().iter().map(|&v| col_of(v)).collect();
            Ok((clf, hc, sc))
        })
        .collect::<Result<_>>()?;
    // Distinct (pattern, requisite evidence) keys.
    let mut index: HashMap<Vec<u64>, usize> = HashMap::new();
    let mut keys: Vec<(Vec<u64>, usize)> = Vec::new();
    let mut row_key = Vec::with_capacity(rows);
    let mut key: Vec<u64> = Vec::new();
    for (r, &p) in row_pattern.iter().enumerate() {
        let (_, hc, sc) = &classifiers[p];
        key.clear();
        key.push(p as u64);
        key.extend(hc.iter().map(|&c: &usize| cols[c].codes[r] as u64));
        for &c in sc.iter() {
            if let Some(w) = cols[c].soft {
                key.extend(w.row(r).iter().map(|x| x.to_bits()));
            }
        }
        let k = match index.get(&key) {
            Some(&k) => k,
            None => {
                index.insert(key.clone(), keys.len());
                keys.push((key.clone(), r));
                keys.len() - 1
            }
        };
        row_key.push(k);
    }
    let computed: Vec<Result<Vec<f64>>> = keys
        .par_iter()
        .map(|(key, first)| {
            let (clf, hc, sc) = &classifiers[key[0] as usize];
            let hs: Vec<usize> = key[1..1 + hc.len()].iter().map(|&x| x as usize).collect();
            let mut lik: Vec<&[f64]> = Vec::with_capacity(sc.len());
            #[expect(clippy::expect_used, reason = "`sc` holds the columns of the classifier's requisite soft variables, all built from soft columns")]
            let rows_of: Vec<ndarray::ArrayView1<f64>> = sc
                .iter()
                .map(|&c| cols[c].soft.expect("soft column").row(*first))
                .collect();
            for w in &rows_of {
                lik.push(w.as_slice().unwrap_or(&[]));
            }
            clf.posterior(&hs, &lik).map_err(|e| {
                Error::inconsistent(format!(
                    "{}: {e}; a network fitted with a prior (e.g. BDeu) has no zero probabilities",
                    row_label(*first)
                ))
            })
        })
        .collect();
    let mut post_of = Vec::with_capacity(computed.len());
    for c in computed {
        post_of.push(c?);
    }
    let mut requisite: Vec<usize> = classifiers
        .iter()
        .flat_map(|(c, _, _)| {
            c.requisite_hard()
                .iter()
                .chain(c.requisite_soft())
                .copied()
                .collect::<Vec<_>>()
        })
        .collect();
    requisite.sort_unstable();
    requisite.dedup();
    Ok(Posteriors {
        posteriors: row_key.iter().map(|&k| post_of[k].clone()).collect(),
        distinct: keys.len(),
        patterns: patterns.len(),
        requisite,
    })
}

/// Predictions of a target for new rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The target.
    pub target: String,
    /// Its states.
    pub states: Vec<String>,
    /// File line of each row.
    pub lines: Vec<usize>,
    /// Posterior of the target per row.
    pub posteriors: Vec<Vec<f64>>,
    /// Most probable state per row (the first on ties).
    pub predicted: Vec<usize>,
    /// The row's true state, when the file has the target column (`None` where empty).
    pub truth: Option<Vec<Option<usize>>>,
    /// Confusion matrix over the rows with a true state.
    pub confusion: Option<ConfusionMatrix>,
    /// Evidence nodes used.
    pub evidence: Vec<String>,
    /// Evidence nodes the target depends on (in some pattern of present values).
    pub requisite: Vec<String>,
    /// Rows with at least one evidence node missing.
    pub rows_with_gaps: usize,
    /// Distinct posterior computations.
    pub distinct: usize,
    /// Warnings from reading the rows.
    pub warnings: Vec<String>,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl Prediction {
    /// Writes the per-row predictions as CSV: `line` (of the input file), `P(T=s)` per
    /// state, `predicted`, and with true states `truth` and `correct` (1/0; both empty
    /// where the row has no true state).
    pub fn write_csv(&self, out: impl std::io::Write) -> std::io::Result<()> {
        use std::io::Write as _;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
        let mut header = vec!["line".to_string()];
        header.extend(
            self.states
                .iter()
                .map(|s| csv_field(&format!("P({}={s})", self.target))),
        );
        header.push("predicted".into());
        if self.truth.is_some() {
            header.push("truth".into());
            header.push("correct".into());
        }
        writeln!(w, "{}", header.join(","))?;
        let states: Vec<String> = self.states.iter().map(|s| csv_field(s)).collect();
        let mut line = String::new();
        for r in 0..self.posteriors.len() {
            line.clear();
            line.push_str(&self.lines[r].to_string());
            for x in &self.posteriors[r] {
                line.push(',');
                line.push_str(&x.to_string());
            }
            line.push(',');
            line.push_str(&states[self.predicted[r]]);
            if let Some(t) = &self.truth {
                line.push(',');
                if let Some(t) = t[r] {
                    line.push_str(&states[t]);
                }
                line.push(',');
                if let Some(c) = self.correct(r) {
                    line.push(if c { '1' } else { '0' });
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        w.flush()
    }

    /// Whether row `r`'s prediction is right (`None` without a true state).
    pub fn correct(&self, r: usize) -> Option<bool> {
        self.truth
            .as_ref()
            .and_then(|t| t[r])
            .map(|t| t == self.predicted[r])
    }
}

/// The target's true state per row, when the rows have the target (`None` where its cell
/// is empty), and the confusion matrix of `posteriors` over the rows with a true state.
type Truth = (Option<Vec<Option<usize>>>, Option<ConfusionMatrix>);

fn truth_and_confusion(
    obs: &Observations,
    target: &str,
    states: &[String],
    posteriors: &[Vec<f64>],
) -> Result<Truth> {
    let Some(o) = obs.nodes.iter().flatten().find(|o| o.name == target) else {
        return Ok((None, None));
    };
    if o.states != states {
        return Err(Error::inconsistent(format!(
            "target '{target}': the preparation gives states ({}) but the network has ({})",
            o.states.join(", "),
            states.join(", ")
        )));
    }
    let truth: Vec<Option<usize>> = (0..obs.rows())
        .map(|r| (!o.missing[r]).then_some(o.codes[r]))
        .collect();
    let known: Vec<usize> = (0..truth.len()).filter(|&r| truth[r].is_some()).collect();
    let ts: Vec<usize> = known.iter().map(|&r| truth[r].unwrap_or(0)).collect();
    let ps: Vec<Vec<f64>> = known.iter().map(|&r| posteriors[r].clone()).collect();
    let confusion = ConfusionMatrix::from_posteriors(target, states.to_vec(), &ts, &ps)?;
    Ok((Some(truth), Some(confusion)))
}

/// Predicts `target` for observed rows with `net`: evidence from every observed node of
/// `evidence` (names; nodes the rows do not have are an error), soft findings for soft nodes.
/// The target's own observations, when present, are the true states.
pub fn predict(
    net: &BayesNet,
    obs: &Observations,
    target: &str,
    evidence: &[String],
) -> Result<Prediction> {
    let t = net.require(target)?;
    let find = |name: &str| obs.nodes.iter().flatten().find(|o| o.name == name);
    let mut columns = Vec::with_capacity(evidence.len());
    for name in evidence {
        let v = net.require(name)?;
        let o = find(name).ok_or_else(|| {
            Error::inconsistent(format!(
                "{}: evidence node '{name}' has none of its columns in the file",
                obs.file
            ))
        })?;
        if o.states != net.variables[v].states {
            return Err(Error::inconsistent(format!(
                "node '{name}': the preparation gives states ({}) but the network has ({})",
                o.states.join(", "),
                net.variables[v].states.join(", ")
            )));
        }
        columns.push(EvidenceColumn {
            var: v,
            codes: &o.codes,
            soft: o.soft.as_ref(),
            missing: Some(&o.missing),
        });
    }
    let rows = obs.rows();
    let lines = &obs.lines;
    let label = |r: usize| format!("{} line {}", obs.file, lines[r]);
    let p = posteriors(net, t, &columns, rows, &label)?;
    let predicted: Vec<usize> = p.posteriors.iter().map(|q| argmax(q)).collect();
    let states = net.variables[t].states.clone();
    let (truth, confusion) = truth_and_confusion(obs, target, &states, &p.posteriors)?;
    let rows_with_gaps = (0..rows)
        .filter(|&r| columns.iter().any(|c| c.missing.is_some_and(|m| m[r])))
        .count();
    Ok(Prediction {
        target: target.to_string(),
        states,
        lines: obs.lines.clone(),
        posteriors: p.posteriors,
        predicted,
        truth,
        confusion,
        evidence: evidence.to_vec(),
        requisite: p
            .requisite
            .iter()
            .map(|&v| net.variables[v].name.clone())
            .collect(),
        rows_with_gaps,
        distinct: p.distinct,
        warnings: obs.warnings.clone(),
    })
}

/// [`predict`] for a mixed network ([`crate::network::clg`]): evidence from every observed
/// node of `evidence` (a discrete node by its hard state, a Gaussian node by its reduced
/// vector; missing cells are missing evidence), posteriors by exact inference
/// ([`crate::infer::clg_infer::ClgEngine`], one query per row, rows in parallel).
pub fn predict_clg(
    net: &crate::network::clg::ClgNetwork,
    obs: &Observations,
    target: &str,
    evidence: &[String],
) -> Result<Prediction> {
    use crate::infer::clg_infer::{ClgEngine, MixedEvidence};

    let t = net.require(target)?;
    let states = net.states(t).to_vec();
    if net.is_gaussian(t) {
        return Err(Error::bad_param(format!(
            "target '{target}' is Gaussian: predictions need a discrete target"
        )));
    }
    let find = |name: &str| obs.nodes.iter().flatten().find(|o| o.name == name);
    let mut columns = Vec::with_capacity(evidence.len());
    for name in evidence {
        let v = net.require(name)?;
        let o = find(name).ok_or_else(|| {
            Error::inconsistent(format!(
                "{}: evidence node '{name}' has none of its columns in the file",
                obs.file
            ))
        })?;
        match (&o.values, net.dims(v)) {
            (Some(x), Some(d)) if x.ncols() == d => {}
            (None, None) if o.states == net.states(v) => {}
            _ => {
                return Err(Error::inconsistent(format!(
                    "node '{name}': the preparation and the network disagree on its kind, states or dimensions"
                )))
            }
        }
        columns.push((v, o));
    }
    let rows = obs.rows();
    let engine = ClgEngine::new(net, t)?;
    let posteriors: Vec<Vec<f64>> = (0..rows)
        .into_par_iter()
        .map(|r| {
            let mut ev = MixedEvidence::new(net);
            for &(v, o) in &columns {
                if o.missing[r] {
                    continue;
                }
                match &o.values {
                    Some(x) => ev.continuous[v] = Some(x.row(r).to_vec()),
                    None => ev.discrete[v] = Some(o.codes[r]),
                }
            }
            engine
                .posterior(&ev)
                .map_err(|e| e.map_message(|m| format!("{} line {}: {m}", obs.file, obs.lines[r])))
        })
        .collect::<Result<_>>()?;
    let predicted: Vec<usize> = posteriors.iter().map(|q| argmax(q)).collect();
    let (truth, confusion) = truth_and_confusion(obs, target, &states, &posteriors)?;
    let rows_with_gaps = (0..rows)
        .filter(|&r| columns.iter().any(|(_, o)| o.missing[r]))
        .count();
    Ok(Prediction {
        target: target.to_string(),
        states,
        lines: obs.lines.clone(),
        posteriors,
        predicted,
        truth,
        confusion,
        evidence: evidence.to_vec(),
        requisite: evidence.to_vec(),
        rows_with_gaps,
        distinct: rows,
        warnings: obs.warnings.clone(),
    })
}
