//! The preparation pipeline: mixed table + node specs (+ seed) → fitted transforms and a
//! discrete data set.
//!
//! Nodes are fitted independently (in parallel); node `v`'s mixture initialisations are
//! seeded from the run seed and the node's *name*, so results do not depend on the order of
//! the specs or on the thread count.

use ndarray::Array2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::dataset::{Dataset, GAUSSIAN_STATE};
use crate::data::mixed::MixedTable;
use crate::prep::impute::ColumnMoments;
use crate::prep::pca::{FittedPca, PcaKeep, PcaParams};
use crate::prep::spec::{Columns, Components, Discretize, Model, NodeKind, NodeSpec, Reduce};
use crate::prep::{FitNotes, FittedDiscretizer};
use crate::{Error, Result};

/// How one node is built from the table's columns, as fitted on the training rows.
// One value per node, never in a hot loop: the size difference does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum NodeTransform {
    /// A label column; its states were the sorted distinct training labels.
    Discrete {
        /// The column.
        column: String,
        /// The states.
        states: Vec<String>,
    },
    /// Numeric columns → optional PCA → discretizer (→ soft weights).
    Continuous {
        /// The columns, in order.
        columns: Vec<String>,
        /// The fitted PCA, if any.
        pca: Option<FittedPca>,
        /// The fitted discretizer.
        discretizer: FittedDiscretizer,
        /// Soft factor (`None` = hard).
        soft: Option<f64>,
        /// `[min, max]` of each (reduced) dimension over the training rows, to warn about
        /// new rows outside the fitted range (empty in files written before it existed).
        #[serde(default)]
        range: Vec<[f64; 2]>,
        /// Mean and covariance of the columns over the complete training rows, for the
        /// conditional mean of a row's missing columns ([`crate::prep::impute`]); only for
        /// nodes of 2 or more columns (absent in files written before it existed: such a
        /// row is then missing).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        fill: Option<ColumnMoments>,
    },
    /// Numeric columns → optional PCA, kept as a Gaussian node (`model: Gaussian`).
    Gaussian {
        /// The columns, in order.
        columns: Vec<String>,
        /// The fitted PCA, if any.
        pca: Option<FittedPca>,
        /// `[min, max]` of each (reduced) dimension over the training rows.
        range: Vec<[f64; 2]>,
        /// Mean of each (reduced) dimension over the training rows (for plots).
        mean: Vec<f64>,
        /// Standard deviation (maximum likelihood) of each (reduced) dimension.
        sd: Vec<f64>,
        /// As for a discretized node: the moments for missing columns (2 or more columns).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        fill: Option<ColumnMoments>,
    },
}

/// One fitted node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedNode {
    /// The node name.
    pub name: String,
    /// The fitted transform.
    pub transform: NodeTransform,
}

/// Fitted per-node transforms, applicable to new rows with the same columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prepared {
    /// The nodes, in spec order.
    pub nodes: Vec<FittedNode>,
}

/// What the pipeline did to one node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeReport {
    /// The node name.
    pub name: String,
    /// `"discrete"` or `"continuous"`.
    pub kind: String,
    /// The table columns used.
    pub columns: Vec<String>,
    /// Dimensions after reduction (1 for a discrete node).
    pub dims: usize,
    /// Share of the variance the PCA kept (`None` without PCA).
    pub variance_kept: Option<f64>,
    /// A short description of the discretization (e.g. `equal-width 3x3x2`, `gmm k=3`).
    pub method: String,
    /// State names.
    pub states: Vec<String>,
    /// Hard training counts per state.
    pub counts: Vec<usize>,
    /// States no training row falls into (hard assignment).
    pub empty_states: Vec<String>,
    /// Soft factor, if soft.
    pub soft: Option<f64>,
    /// (k, BIC) of each number of mixture components tried (empty for grids).
    pub bic: Vec<(usize, f64)>,
    /// Why the node has a single state holding every training row (it carries nothing),
    /// e.g. `all its training values are equal`; `None` otherwise (and for Gaussian nodes,
    /// whose one state is their model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_state: Option<String>,
}

impl NodeReport {
    /// The one-state warning of this node (see [`NodeReport::one_state`]), as `prepare`
    /// lists it.
    pub fn one_state_warning(&self) -> Option<String> {
        self.one_state.as_ref().map(|why| {
            format!(
                "node '{}' has one state: {why}; it carries no information",
                self.name
            )
        })
    }
}

/// The result of [`prepare`].
#[derive(Debug, Clone)]
pub struct Preparation {
    /// The fitted transforms.
    pub prepared: Prepared,
    /// The discrete data set of the training rows (soft weights where asked).
    pub data: Dataset,
    /// Warnings (constant columns, empty states, ...), for the caller to show.
    pub warnings: Vec<String>,
    /// One report per node, in spec order.
    pub reports: Vec<NodeReport>,
    /// Per node (spec order), whether each training row misses it (every column of the
    /// node empty; [`PrepOptions::missing_cells`] only); an empty list when no row does.
    /// Such a row holds state 0 (and uniform soft weights, zero Gaussian values) in
    /// [`Preparation::data`] as a placeholder: the caller (EM) must treat it as missing.
    pub missing: Vec<Vec<bool>>,
}

/// Options of [`prepare_with`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PrepOptions {
    /// Training rows may have empty cells (`--missing em`): each node is fitted on the rows
    /// that have all its columns; a row missing some of a multi-column node's columns gets
    /// their conditional mean ([`crate::prep::impute`]); a row missing all of them (or a
    /// single-column or discrete node's one cell) misses the node
    /// ([`Preparation::missing`]). Without it an empty cell is an error.
    pub missing_cells: bool,
}

/// FNV-1a hash of a name, to derive per-node seeds.
fn fnv1a(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The seed of node `name` in a run seeded `seed`.
pub fn node_seed(seed: u64, name: &str) -> u64 {
    seed ^ fnv1a(name)
}

fn header_error(table: &MixedTable, node: &str, message: String) -> Error {
    Error::csv(
        crate::error::Location::new(table.file(), 1).field(node.to_string()),
        message,
    )
}

fn find_column(table: &MixedTable, node: &str, col: &str) -> Result<usize> {
    table.column_index(col).ok_or_else(|| {
        let names: Vec<&str> = table.columns().iter().map(|c| c.name.as_str()).collect();
        let shown = if names.len() > 12 {
            format!("{}, … ({} columns)", names[..12].join(", "), names.len())
        } else {
            names.join(", ")
        };
        header_error(
            table,
            node,
            format!("node '{node}': no column '{col}' (columns: {shown})"),
        )
    })
}

/// The column indices a continuous node uses.
pub fn resolve_columns(table: &MixedTable, node: &str, columns: &Columns) -> Result<Vec<usize>> {
    let cols = match columns {
        Columns::Auto => {
            // A `node.k` column with a cell that is not a number would silently leave the
            // node's group (it becomes a label column of its own): report that cell.
            if table.column_index(node).is_none() {
                for (c, col) in table.columns().iter().enumerate() {
                    let of_node = crate::data::mixed::split_stem(&col.name)
                        .is_some_and(|(stem, _)| stem == node);
                    if of_node && !col.is_numeric() {
                        return Err(match table.block(&[c]) {
                            Err(Error::Csv { location, message }) => Error::Csv {
                                location,
                                message: format!(
                                    "{message} (column '{}' of node '{node}', Auto columns)",
                                    col.name
                                ),
                            },
                            Err(e) => e,
                            Ok(_) => header_error(table, node, format!("node '{node}'")),
                        });
                    }
                }
            }
            if let Some(g) = table
                .default_groups()
                .into_iter()
                .find(|g| g.name == node && g.numeric)
            {
                g.columns
            } else {
                vec![find_column(table, node, node)?]
            }
        }
        Columns::List(l) => l
            .iter()
            .map(|c| find_column(table, node, c))
            .collect::<Result<_>>()?,
        Columns::Prefix(p) => {
            let mut found: Vec<(usize, Option<usize>)> = table
                .columns()
                .iter()
                .enumerate()
                .filter_map(|(i, c)| {
                    c.name
                        .strip_prefix(p.as_str())
                        .map(|rest| (i, rest.parse::<usize>().ok()))
                })
                .collect();
            if found.iter().all(|(_, k)| k.is_some()) {
                found.sort_by_key(|&(i, k)| (k, i));
            }
            found.into_iter().map(|(i, _)| i).collect()
        }
    };
    if cols.is_empty() {
        return Err(header_error(
            table,
            node,
            format!("node '{node}': {columns:?} matches no column"),
        ));
    }
    for (i, c) in cols.iter().enumerate() {
        if cols[..i].contains(c) {
            return Err(header_error(
                table,
                node,
                format!(
                    "node '{node}': column '{}' is listed twice",
                    table.columns()[*c].name
                ),
            ));
        }
    }
    Ok(cols)
}

fn method_name(spec: &Discretize, disc: &FittedDiscretizer, notes: &FitNotes) -> String {
    let grid = |what: &str| match disc {
        FittedDiscretizer::Grid(g) => {
            let b: Vec<String> = g.bins().iter().map(usize::to_string).collect();
            format!("{what} {}", b.join("x"))
        }
        FittedDiscretizer::Gmm(_) => what.to_string(),
    };
    match spec {
        Discretize::EqualWidth { .. } => grid("equal-width"),
        Discretize::EqualFrequency { .. } => grid("equal-frequency"),
        Discretize::Manual { .. } => grid("manual"),
        Discretize::Gmm { .. } if notes.fallback.is_some() => {
            format!(
                "{} (fallback: one Gaussian has the best BIC)",
                grid("equal-frequency")
            )
        }
        Discretize::Gmm { components } => {
            let how = match components {
                crate::prep::spec::Components::Fixed(_) => "fixed",
                crate::prep::spec::Components::Auto { .. } => "BIC",
            };
            format!("gmm k={} ({how})", disc.n_states())
        }
    }
}

/// A node's column values as states: codes plus optional soft weights, or the columns of a
/// Gaussian node (whose one state is [`GAUSSIAN_STATE`]).
struct NodeData {
    states: Vec<String>,
    codes: Vec<usize>,
    soft: Option<Array2<f64>>,
    gaussian: Option<Vec<Vec<f64>>>,
    /// Rows missing the node (empty when none).
    missing: Vec<bool>,
}

/// A node's block with its missing cells handled: partial rows of a multi-column node
/// filled by `fill`, and the rows that stay missing (every column empty, or a
/// single-column node's empty cell; an empty list when none) set to `placeholder` (the
/// column means) so the transforms see finite values.
fn filled_block(
    mut x: Array2<f64>,
    fill: Option<&ColumnMoments>,
    placeholder: &[f64],
) -> (Array2<f64>, Vec<bool>) {
    if !x.iter().any(|v| v.is_nan()) {
        return (x, Vec::new());
    }
    let missing = match fill {
        Some(m) => m.fill(&mut x),
        None => crate::prep::impute::incomplete_rows(&x),
    };
    for (mut row, &m) in x.outer_iter_mut().zip(&missing) {
        if m {
            for (v, p) in row.iter_mut().zip(placeholder) {
                *v = *p;
            }
        }
    }
    (x, missing)
}

/// Rows missing the node get the placeholder state 0 and uniform soft weights.
fn mask_missing(missing: &[bool], codes: &mut [usize], soft: Option<&mut Array2<f64>>, k: usize) {
    let rows = missing
        .iter()
        .enumerate()
        .filter(|(_, &m)| m)
        .map(|(r, _)| r);
    match soft {
        Some(w) => rows.for_each(|r| {
            codes[r] = 0;
            w.row_mut(r).fill(1.0 / k as f64);
        }),
        None => rows.for_each(|r| codes[r] = 0),
    }
}

/// The node's columns' training means (the placeholder of missing rows).
fn placeholder_of(fill: Option<&ColumnMoments>, pca: Option<&FittedPca>, d: usize) -> Vec<f64> {
    fill.map(|m| m.mean.clone())
        .or_else(|| pca.map(|p| p.mean.to_vec()))
        .unwrap_or_else(|| vec![0.0; d])
}

/// The reduced block's columns, one `Vec` per dimension.
fn block_columns(y: &Array2<f64>) -> Vec<Vec<f64>> {
    y.columns().into_iter().map(|c| c.to_vec()).collect()
}

/// Mean and maximum-likelihood standard deviation of every column.
fn column_moments(y: &Array2<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = y.nrows().max(1) as f64;
    y.columns()
        .into_iter()
        .map(|c| {
            let m = c.sum() / n;
            let v = c.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
            (m, v.sqrt())
        })
        .unzip()
}

#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one match over a node's preparation kinds"
)]
fn fit_node(
    table: &MixedTable,
    spec: &NodeSpec,
    seed: u64,
    opts: PrepOptions,
) -> Result<(FittedNode, NodeReport)> {
    spec.validate()?;
    let name = spec.name.clone();
    match &spec.kind {
        NodeKind::Discrete => {
            let c = find_column(table, &name, &name)?;
            let labels = table.labels(c)?;
            if !opts.missing_cells && labels.iter().any(String::is_empty) {
                return Err(empty_cell_error(table, c));
            }
            // An empty cell is missing, not a state.
            let states: Vec<String> = labels.iter().filter(|l| !l.is_empty()).cloned().collect();
            let fitted = FittedNode {
                name: name.clone(),
                transform: NodeTransform::Discrete {
                    column: name.clone(),
                    states: states.clone(),
                },
            };
            let nd = apply_node(table, &fitted)?;
            let one_state = (states.len() == 1)
                .then(|| format!("its column holds one label ('{}')", states[0]));
            let report = NodeReport {
                name,
                kind: "discrete".into(),
                columns: vec![table.columns()[c].name.clone()],
                dims: 1,
                variance_kept: None,
                method: "labels".into(),
                counts: counts(&nd.codes, states.len()),
                empty_states: Vec::new(),
                states,
                soft: None,
                bic: Vec::new(),
                one_state,
            };
            Ok((fitted, report))
        }
        NodeKind::Continuous {
            columns,
            reduce,
            discretize,
            soft,
            model,
        } => {
            let ctx = |e: Error| {
                e.map_message(|m| {
                    if m.starts_with("node '") {
                        m
                    } else {
                        format!("node '{name}': {m}")
                    }
                })
            };
            let cols = resolve_columns(table, &name, columns)?;
            let x_all = table.block(&cols)?;
            let incomplete = crate::prep::impute::incomplete_rows(&x_all);
            if let Some(r) = incomplete.iter().position(|&m| m) {
                if !opts.missing_cells {
                    let c = (0..cols.len())
                        .find(|&j| x_all[[r, j]].is_nan())
                        .map_or(cols[0], |j| cols[j]);
                    return Err(empty_cell_error(table, c));
                }
            }
            let any_incomplete = incomplete.iter().any(|&m| m);
            let fill = match ColumnMoments::fit(&x_all) {
                _ if cols.len() < 2 => None,
                Ok(m) => Some(m),
                // Too few complete rows matters only when some row needs filling.
                Err(e) if any_incomplete => return Err(ctx(e)),
                Err(_) => None,
            };
            // Fitted on the complete rows of the node's columns.
            let complete: Vec<usize> = (0..x_all.nrows()).filter(|&r| !incomplete[r]).collect();
            if complete.len() < 2 && complete.len() < x_all.nrows() {
                return Err(ctx(Error::no_data(format!(
                    "{} rows have every column of the node: at least 2 are needed to fit it",
                    complete.len()
                ))));
            }
            let x = if complete.len() == x_all.nrows() {
                x_all
            } else {
                x_all.select(ndarray::Axis(0), &complete)
            };
            let (pca, y) = match reduce {
                None => (None, x),
                Some(Reduce::Pca {
                    variance,
                    components,
                    scale,
                }) => {
                    let keep = match (variance, components) {
                        (Some(v), _) => PcaKeep::Variance(*v),
                        (None, Some(k)) => PcaKeep::Components(*k),
                        (None, None) => PcaKeep::Variance(1.0),
                    };
                    let p = PcaParams {
                        keep,
                        scale: *scale,
                    }
                    .fit(&x)
                    .map_err(ctx)?;
                    let y = p.transform(&x).map_err(ctx)?;
                    (Some(p), y)
                }
            };
            let col_names: Vec<String> = cols
                .iter()
                .map(|&c| table.columns()[c].name.clone())
                .collect();
            let variance_kept = pca.as_ref().map(FittedPca::variance_kept);
            let Some(discretize) = discretize.as_ref().filter(|_| *model == Model::Discretized)
            else {
                let (mean, sd) = column_moments(&y);
                let fitted = FittedNode {
                    name: name.clone(),
                    transform: NodeTransform::Gaussian {
                        columns: col_names.clone(),
                        pca,
                        range: column_ranges(&y),
                        mean,
                        sd,
                        fill,
                    },
                };
                let report = NodeReport {
                    name,
                    kind: "gaussian".into(),
                    columns: col_names,
                    dims: y.ncols(),
                    variance_kept,
                    method: format!("gaussian {}d", y.ncols()),
                    states: vec![GAUSSIAN_STATE.to_string()],
                    counts: vec![y.nrows()],
                    empty_states: Vec::new(),
                    soft: None,
                    bic: Vec::new(),
                    one_state: None,
                };
                return Ok((fitted, report));
            };
            let (disc, notes) =
                FittedDiscretizer::fit_noted(discretize, &y, node_seed(seed, &name))
                    .map_err(ctx)?;
            let states = disc.state_names();
            let cnt = counts(&disc.assign(&y)?, states.len());
            let dims = y.ncols();
            let range = column_ranges(&y);
            let one_state = one_state_reason(discretize, &disc, &notes, &cnt, &states, &range);
            let method = method_name(discretize, &disc, &notes);
            let bic = notes.bic;
            let fitted = FittedNode {
                name: name.clone(),
                transform: NodeTransform::Continuous {
                    columns: cols
                        .iter()
                        .map(|&c| table.columns()[c].name.clone())
                        .collect(),
                    pca,
                    discretizer: disc,
                    soft: *soft,
                    range,
                    fill,
                },
            };
            let report = NodeReport {
                name,
                kind: "continuous".into(),
                columns: cols
                    .iter()
                    .map(|&c| table.columns()[c].name.clone())
                    .collect(),
                dims,
                variance_kept,
                method,
                empty_states: states
                    .iter()
                    .zip(&cnt)
                    .filter(|(_, &n)| n == 0)
                    .map(|(s, _)| s.clone())
                    .collect(),
                counts: cnt,
                states,
                soft: *soft,
                bic,
                one_state,
            };
            Ok((fitted, report))
        }
    }
}

/// `[min, max]` of every column.
pub fn column_ranges(y: &Array2<f64>) -> Vec<[f64; 2]> {
    y.columns()
        .into_iter()
        .map(|c| {
            c.iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &v| {
                    [lo.min(v), hi.max(v)]
                })
        })
        .collect()
}

/// Why a discretized node leaves one state holding every training row, or `None` when two
/// or more states hold rows. `range` is the training range of each (reduced) dimension.
fn one_state_reason(
    spec: &Discretize,
    disc: &FittedDiscretizer,
    notes: &FitNotes,
    counts: &[usize],
    states: &[String],
    range: &[[f64; 2]],
) -> Option<String> {
    let held: Vec<usize> = (0..counts.len()).filter(|&s| counts[s] > 0).collect();
    if held.len() > 1 {
        return None;
    }
    let why = if range.iter().all(|[lo, hi]| lo == hi) {
        "all its training values are equal".to_string()
    } else if let (Discretize::Gmm { components }, FittedDiscretizer::Gmm(g)) = (spec, disc) {
        match *components {
            Components::Fixed(1) => "Gmm(components: Fixed(1)) asks for one component".into(),
            _ if notes.only_one_fitted => "no mixture of 2 or more components could be \
                 fitted (too few distinct values): one Gaussian is used"
                .into(),
            Components::Auto { .. } if notes.capped.is_some_and(|(_, tried)| tried == 1) => {
                "its training rows support only 1 mixture component".into()
            }
            Components::Auto { min: 1, max } if g.n_states() == 1 => {
                format!("BIC chose 1 component (Auto(min: 1, max: {max}) allows it)")
            }
            _ => format!(
                "every training row falls in state {}",
                held.first().map_or("?", |&s| states[s].as_str())
            ),
        }
    } else if disc.n_states() == 1 {
        "its discretization has one bin".to_string()
    } else {
        format!(
            "every training row falls in state {}",
            held.first().map_or("?", |&s| states[s].as_str())
        )
    };
    Some(why)
}

/// The error for an empty cell of column `c` when missing cells are not allowed.
fn empty_cell_error(table: &MixedTable, c: usize) -> Error {
    let r = (0..table.rows())
        .find(|&r| table.is_missing(r, c))
        .unwrap_or(0);
    Error::csv(
        table.cell_location(r, c),
        "empty cell (missing values are not supported here; --missing drop drops such rows)",
    )
}

fn counts(codes: &[usize], states: usize) -> Vec<usize> {
    let mut c = vec![0; states];
    for &s in codes {
        c[s] += 1;
    }
    c
}

#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one match over a node's transform kinds"
)]
fn apply_node(table: &MixedTable, node: &FittedNode) -> Result<NodeData> {
    match &node.transform {
        NodeTransform::Discrete { column, states } => {
            let c = find_column(table, &node.name, column)?;
            let lookup: std::collections::HashMap<&str, usize> = states
                .iter()
                .enumerate()
                .map(|(i, s)| (s.as_str(), i))
                .collect();
            // One look-up per distinct label, then one per row.
            let labels = table.labels(c)?;
            let map: Vec<Option<usize>> = labels
                .iter()
                .map(|l| lookup.get(l.as_str()).copied())
                .collect();
            let Some(cell_codes) = table.label_codes(c) else {
                return Err(Error::internal(format!("column {} keeps no labels", c + 1)));
            };
            let mut codes = Vec::with_capacity(table.rows());
            let mut missing = Vec::new();
            for r in 0..table.rows() {
                let l = cell_codes.get(r);
                match map[l] {
                    Some(i) => codes.push(i),
                    // An empty cell (a table read allowing them): the node is missing.
                    None if labels[l].is_empty() => {
                        if missing.is_empty() {
                            missing = vec![false; table.rows()];
                        }
                        missing[r] = true;
                        codes.push(0);
                    }
                    None => {
                        return Err(Error::csv(
                            table.cell_location(r, c),
                            format!(
                                "label '{}' was not seen when node '{}' was fitted (states: {})",
                                labels[l],
                                node.name,
                                states.join(", ")
                            ),
                        ))
                    }
                }
            }
            Ok(NodeData {
                states: states.clone(),
                codes,
                soft: None,
                gaussian: None,
                missing,
            })
        }
        NodeTransform::Continuous {
            columns,
            pca,
            discretizer,
            soft,
            range,
            fill,
        } => {
            let cols: Vec<usize> = columns
                .iter()
                .map(|c| find_column(table, &node.name, c))
                .collect::<Result<_>>()?;
            let placeholder = placeholder_of(fill.as_ref(), pca.as_ref(), cols.len());
            let (x, missing) = filled_block(table.block(&cols)?, fill.as_ref(), &placeholder);
            let y = match pca {
                Some(p) => p.transform(&x)?,
                None => x,
            };
            // Rows outside the training range (a test split) go to the nearest mean.
            let mut codes = discretizer.assign_ranged(&y, range)?;
            let mut soft = match soft {
                Some(f) => Some(discretizer.soft_ranged(&y, range, *f)?),
                None => None,
            };
            mask_missing(&missing, &mut codes, soft.as_mut(), discretizer.n_states());
            Ok(NodeData {
                states: discretizer.state_names(),
                codes,
                soft,
                gaussian: None,
                missing,
            })
        }
        NodeTransform::Gaussian {
            columns, pca, fill, ..
        } => {
            let cols: Vec<usize> = columns
                .iter()
                .map(|c| find_column(table, &node.name, c))
                .collect::<Result<_>>()?;
            let placeholder = placeholder_of(fill.as_ref(), pca.as_ref(), cols.len());
            let (x, missing) = filled_block(table.block(&cols)?, fill.as_ref(), &placeholder);
            let mut y = match pca {
                Some(p) => p.transform(&x)?,
                None => x,
            };
            for (r, _) in missing.iter().enumerate().filter(|(_, &m)| m) {
                y.row_mut(r).fill(0.0);
            }
            Ok(NodeData {
                states: vec![GAUSSIAN_STATE.to_string()],
                codes: vec![0; y.nrows()],
                soft: None,
                gaussian: Some(block_columns(&y)),
                missing,
            })
        }
    }
}

fn build_dataset(names: Vec<String>, parts: Vec<NodeData>) -> Result<(Dataset, Vec<Vec<bool>>)> {
    let mut states = Vec::with_capacity(parts.len());
    let mut missing = Vec::with_capacity(parts.len());
    let mut codes = Vec::with_capacity(parts.len());
    let mut soft = Vec::with_capacity(parts.len());
    let mut gaussian = Vec::with_capacity(parts.len());
    for p in parts {
        states.push(p.states);
        codes.push(p.codes);
        soft.push(p.soft);
        gaussian.push(p.gaussian);
        missing.push(p.missing);
    }
    let mut data = Dataset::new(names, states, codes)?;
    for (v, w) in soft.into_iter().enumerate() {
        if let Some(w) = w {
            data.set_soft(v, w)?;
        }
    }
    for (v, g) in gaussian.into_iter().enumerate() {
        if let Some(g) = g {
            data.set_gaussian(v, g)?;
        }
    }
    Ok((data, missing))
}

/// Fits every node of `specs` on the rows of `table` and builds the discrete data set.
/// `seed` drives the mixtures' initialisations (same seed ⇒ same result). An empty cell is
/// an error ([`prepare_with`] allows them).
pub fn prepare(table: &MixedTable, specs: &[NodeSpec], seed: u64) -> Result<Preparation> {
    prepare_with(table, specs, seed, PrepOptions::default())
}

/// [`prepare`] with options: with [`PrepOptions::missing_cells`], `table` (read allowing
/// empty cells, e.g. [`MixedTable::from_raw_allowing_missing`]) may have empty cells.
pub fn prepare_with(
    table: &MixedTable,
    specs: &[NodeSpec],
    seed: u64,
    opts: PrepOptions,
) -> Result<Preparation> {
    if specs.is_empty() {
        return Err(Error::no_data("no node specs: nothing to prepare"));
    }
    for (i, s) in specs.iter().enumerate() {
        if specs[..i].iter().any(|t| t.name == s.name) {
            return Err(Error::inconsistent(format!(
                "node '{}' is specified twice",
                s.name
            )));
        }
    }
    let fitted: Vec<(FittedNode, NodeReport)> = specs
        .par_iter()
        .map(|s| fit_node(table, s, seed, opts))
        .collect::<Result<_>>()?;
    let (nodes, reports): (Vec<FittedNode>, Vec<NodeReport>) = fitted.into_iter().unzip();
    let prepared = Prepared { nodes };
    let (data, missing) = prepared.apply_with_missing(table)?;
    let mut warnings = table.warnings.clone();
    for node in &prepared.nodes {
        if let NodeTransform::Continuous {
            discretizer: crate::prep::FittedDiscretizer::Gmm(g),
            ..
        } = &node.transform
        {
            if let Some((asked, tried)) = g.capped {
                warnings.push(format!(
                    "node '{}': Gmm Auto(max: {asked}) tried at most {tried} components: {} \
                     training rows support no more (at least {} rows per free parameter of \
                     the mixture)",
                    node.name,
                    table.rows(),
                    crate::prep::gmm::ROWS_PER_PARAMETER
                ));
            }
        }
    }
    for ((r, s), node) in reports.iter().zip(specs).zip(&prepared.nodes) {
        if let NodeKind::Continuous {
            discretize: Some(Discretize::Gmm { components }),
            ..
        } = &s.kind
        {
            // A mixture spec fitted as a grid: the equal-frequency fallback.
            if let NodeTransform::Continuous {
                discretizer: FittedDiscretizer::Grid(_),
                ..
            } = &node.transform
            {
                let (min, max) = match components {
                    Components::Auto { min, max } => (*min, *max),
                    Components::Fixed(k) => (*k, *k),
                };
                warnings.push(format!(
                    "node '{}': one Gaussian fits its training rows better by BIC than any \
                     mixture of {min} to {max} components: {min} equal-frequency bins per \
                     dimension instead (Gmm(components: Auto(min: 1, max: {max})) keeps one \
                     component)",
                    r.name
                ));
            }
        }
        if let Some(w) = r.one_state_warning() {
            warnings.push(w);
        }
        if !r.empty_states.is_empty() {
            warnings.push(format!(
                "node '{}': {} of {} states hold no training row: {}",
                r.name,
                r.empty_states.len(),
                r.states.len(),
                r.empty_states.join(", ")
            ));
        }
    }
    for (r, m) in reports.iter().zip(&missing) {
        let n = m.iter().filter(|&&x| x).count();
        if n > 0 {
            warnings.push(format!(
                "node '{}': missing in {n} of {} training rows (every column of the node empty)",
                r.name,
                m.len()
            ));
        }
    }
    Ok(Preparation {
        prepared,
        data,
        warnings,
        reports,
        missing,
    })
}

impl Prepared {
    /// Parses a fitted preparation written by [`Prepared::to_ron`]; `file` labels errors,
    /// which name line and column.
    pub fn from_ron(file: &str, text: &str) -> Result<Prepared> {
        crate::io_util::parse_ron(file, text)
    }

    /// Reads a fitted preparation file (RON).
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<Prepared> {
        let path = path.as_ref();
        let text = crate::io_util::read_text(path)?;
        Self::from_ron(&path.display().to_string(), &text)
    }

    /// The fitted preparation as pretty RON: per node its columns, PCA (means, scaling,
    /// components), boundaries or mixture (weights, means, covariances) and soft factor.
    pub fn to_ron(&self) -> Result<String> {
        let cfg = ron::ser::PrettyConfig::new()
            .depth_limit(6)
            .indentor("    ".to_string())
            .struct_names(false);
        ron::ser::to_string_pretty(self, cfg)
            .map(|t| t + "\n")
            .map_err(|e| Error::internal(format!("RON: {e}")))
    }

    /// Node names, in order.
    pub fn names(&self) -> Vec<String> {
        self.nodes.iter().map(|n| n.name.clone()).collect()
    }

    /// Applies the fitted transforms to the rows of `table` (e.g. a test split): the same
    /// columns, PCA, boundaries or components and soft factors as when fitted.
    pub fn apply(&self, table: &MixedTable) -> Result<Dataset> {
        self.apply_with_missing(table).map(|(d, _)| d)
    }

    /// [`Prepared::apply`] to a table that may have empty cells: a row missing some of a
    /// multi-column node's columns gets their conditional mean ([`crate::prep::impute`]);
    /// also returns, per node, which rows miss it (placeholders in the data set, as in
    /// [`Preparation::missing`]).
    pub fn apply_with_missing(&self, table: &MixedTable) -> Result<(Dataset, Vec<Vec<bool>>)> {
        let parts: Vec<NodeData> = self
            .nodes
            .par_iter()
            .map(|n| apply_node(table, n))
            .collect::<Result<_>>()?;
        build_dataset(self.names(), parts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::csv::RawCsv;
    use crate::prep::spec::parse_specs;

    fn table(text: &str) -> MixedTable {
        MixedTable::from_raw(&RawCsv::parse("p.csv", text.as_bytes()).unwrap()).unwrap()
    }

    #[test]
    fn a_non_number_in_an_auto_column_is_an_error_at_the_cell() {
        for bad in ["0x10", "1_000"] {
            let t = table(&format!("task,x.0,x.1\na,0,0\nb,1,{bad}\na,2,5\n"));
            let specs = parse_specs(
                "s.ron",
                "[(name: \"task\", kind: Discrete), (name: \"x\", kind: Continuous(discretize: EqualWidth(bins: [2])))]",
            )
            .unwrap();
            let err = prepare(&t, &specs, 1).unwrap_err();
            assert_eq!(err.kind(), crate::ErrorKind::Format, "{err}");
            let e = err.to_string();
            // Row 2 of the data is line 3; x.1 is column 3.
            assert!(e.starts_with("p.csv:3:3: x.1:"), "{e}");
            assert!(e.contains(bad) && e.contains("node 'x'"), "{e}");
        }
    }

    #[test]
    fn discrete_and_grid_nodes() {
        let t = table("task,x.0,x.1\na,0,0\nb,1,10\na,2,5\nb,3,10\n");
        let specs = parse_specs(
            "s.ron",
            "[(name: \"task\", kind: Discrete), (name: \"x\", kind: Continuous(discretize: EqualWidth(bins: [3, 2])))]",
        )
        .unwrap();
        let p = prepare(&t, &specs, 1).unwrap();
        assert_eq!(p.data.names(), ["task", "x"]);
        assert_eq!(p.data.states(0), ["a", "b"]);
        assert_eq!(p.data.cardinality(1), 6);
        // x.0 bins [0,1),[1,2),[2,3]; x.1 bins [0,5),[5,10].
        let labels: Vec<&str> = (0..4).map(|r| p.data.label(r, 1)).collect();
        assert_eq!(labels, ["b0.0", "b1.1", "b2.1", "b2.1"]);
        let r = &p.reports[1];
        assert_eq!(r.columns, ["x.0", "x.1"]);
        assert_eq!(r.method, "equal-width 3x2");
        assert_eq!(r.counts, vec![1, 0, 0, 1, 0, 2]);
        assert_eq!(r.empty_states, ["b0.1", "b1.0", "b2.0"]);
        assert!(p.warnings.iter().any(|w| w.contains("3 of 6 states")));
        // Applying to new rows reuses the training boundaries.
        let t2 = table("task,x.0,x.1\nb,-9,99\n");
        let d2 = p.prepared.apply(&t2).unwrap();
        assert_eq!(d2.label(0, 1), "b0.1");
        let t3 = table("task,x.0,x.1\nc,1,1\n");
        let err = p.prepared.apply(&t3).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::Format, "{err}");
        let e = err.to_string();
        assert!(e.starts_with("p.csv:2:1: task:"), "{e}");
    }

    #[test]
    fn missing_columns_are_named() {
        let t = table("a,b\n1,2\n3,4\n");
        // At the header line, the data's place where the column is missing.
        let err = prepare(&t, &[NodeSpec::discrete("c")], 0).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::Format, "{err}");
        let e = err.to_string();
        assert!(e.contains("no column 'c'") && e.contains("a, b"), "{e}");
        let s = NodeSpec::continuous(
            "z",
            Columns::Prefix("z.".into()),
            Discretize::EqualWidth { bins: vec![2] },
        );
        let err = prepare(&t, &[s], 0).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::Format, "{err}");
        let e = err.to_string();
        assert!(e.contains("matches no column"), "{e}");
        let t = table("a,b\n1,x\n3,y\n");
        let s = NodeSpec::continuous("b", Columns::Auto, Discretize::EqualWidth { bins: vec![2] });
        let err = prepare(&t, &[s], 0).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::Format, "{err}");
        let e = err.to_string();
        assert!(e.starts_with("p.csv:2:2: b:"), "{e}");
    }

    #[test]
    fn fitting_errors_name_the_node() {
        let t = table("a.0,a.1\n1,2\n3,5\n4,4\n");
        let specs = parse_specs(
            "s.ron",
            "[(name: \"a\", kind: Continuous(reduce: Some(Pca(components: 3)), discretize: EqualWidth(bins: [2])))]",
        )
        .unwrap();
        let err = prepare(&t, &specs, 0).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::BadParameter, "{err}");
        let e = err.to_string();
        assert!(e.starts_with("node 'a': PCA components"), "{e}");
        let specs = parse_specs(
            "s.ron",
            "[(name: \"a\", kind: Continuous(discretize: EqualWidth(bins: [2, 2, 2])))]",
        )
        .unwrap();
        let err = prepare(&t, &specs, 0).unwrap_err();
        // A setting that contradicts the data.
        assert_eq!(err.kind(), crate::ErrorKind::Inconsistent, "{err}");
        let e = err.to_string();
        assert!(e.starts_with("node 'a': bins has 3 entries"), "{e}");
    }

    #[test]
    fn one_state_nodes_are_warnings_that_say_why() {
        // flat: all values equal; bell: one Gaussian (BIC chooses 1 with min: 1, the
        // fallback bins with the default min 2); lab: one label.
        let mut text = String::from("lab,flat,bell,bell2\n");
        for i in 0..200 {
            let p = (i as f64 + 0.5) / 200.0;
            let v = (p / (1.0 - p)).ln();
            text.push_str(&format!("x,7,{v},{v}\n"));
        }
        let t = table(&text);
        let specs = parse_specs(
            "s.ron",
            "[(name: \"lab\", kind: Discrete),
              (name: \"flat\", kind: Continuous(discretize: EqualWidth(bins: [3]))),
              (name: \"bell\", kind: Continuous(discretize: Gmm(components: Auto(min: 1, max: 3)))),
              (name: \"bell2\", kind: Continuous(columns: List([\"bell2\"]), discretize: Gmm(components: Auto(max: 3))))]",
        )
        .unwrap();
        let p = prepare(&t, &specs, 2).unwrap();
        let why: Vec<Option<&str>> = p.reports.iter().map(|r| r.one_state.as_deref()).collect();
        assert_eq!(
            why,
            [
                Some("its column holds one label ('x')"),
                Some("all its training values are equal"),
                Some("BIC chose 1 component (Auto(min: 1, max: 3) allows it)"),
                None,
            ]
        );
        for (node, reason) in [
            ("lab", "its column holds one label"),
            ("flat", "all its training values are equal"),
            ("bell", "BIC chose 1 component"),
        ] {
            let w = format!("node '{node}' has one state: {reason}");
            assert!(
                p.warnings.iter().any(|x| x.starts_with(&w)),
                "{w}: {:?}",
                p.warnings
            );
        }
        // The default min 2 falls back to 2 equal-frequency bins, and says so.
        let r = &p.reports[3];
        assert_eq!(r.states, ["b0", "b1"]);
        assert_eq!(r.counts, [100, 100]);
        assert!(
            r.method.starts_with("equal-frequency 2 (fallback"),
            "{}",
            r.method
        );
        assert!(
            p.warnings
                .iter()
                .any(|w| w.starts_with("node 'bell2': one Gaussian fits")
                    && w.contains("2 equal-frequency bins")),
            "{:?}",
            p.warnings
        );
    }

    fn table_allowing_missing(text: &str) -> MixedTable {
        MixedTable::from_raw_allowing_missing(&RawCsv::parse("p.csv", text.as_bytes()).unwrap())
            .unwrap()
    }

    #[test]
    fn missing_cells_of_a_pca_node_get_the_conditional_mean() {
        // 40 complete rows of 3 correlated columns, then: a row missing x.2, a row missing
        // x.0 and x.1, a row missing all three, and a row with an empty label.
        let mut text = String::from("t,x.0,x.1,x.2\n");
        for i in 0..40 {
            let u = (i as f64 * 0.37).sin() * 3.0;
            let w = (i as f64 * 1.3).cos();
            let e = 0.3 * (i as f64 * 2.1).sin();
            text.push_str(&format!(
                "{},{},{},{}\n",
                i % 2,
                u,
                2.0 * u + w,
                u - w + 0.5 + e
            ));
        }
        text.push_str("0,1.5,2.5,\n1,,,0.25\n0,,,\n,0.5,0.5,0.5\n");
        let specs = parse_specs(
            "s.ron",
            "[(name: \"t\", kind: Discrete), (name: \"x\", kind: Continuous(reduce: Some(Pca(components: 2)), discretize: EqualWidth(bins: [3])))]",
        )
        .unwrap();
        let t = table_allowing_missing(&text);
        // Without the option an empty cell is an error naming it.
        let e = prepare(&t, &specs, 1).unwrap_err().to_string();
        assert!(e.starts_with("p.csv:") && e.contains("empty cell"), "{e}");
        let e = prepare(&t, &specs[1..], 1).unwrap_err().to_string();
        assert!(e.starts_with("p.csv:42:4: x.2: empty cell"), "{e}");
        let p = prepare_with(
            &t,
            &specs,
            1,
            PrepOptions {
                missing_cells: true,
            },
        )
        .unwrap();
        // The fit uses the 41 rows with every x column (the last one's label is empty)
        // only: the same transforms as on those rows.
        let mut lines: Vec<&str> = text.lines().take(41).collect();
        lines.push("0,0.5,0.5,0.5");
        let complete = table(&lines.join("\n"));
        let q = prepare(&complete, &specs, 1).unwrap();
        let (
            NodeTransform::Continuous { pca, fill, .. },
            NodeTransform::Continuous { pca: qp, .. },
        ) = (
            &p.prepared.nodes[1].transform,
            &q.prepared.nodes[1].transform,
        )
        else {
            panic!("not continuous")
        };
        assert_eq!(pca, qp);
        let fill = fill.as_ref().unwrap();
        // By hand: μ, S of the complete rows; x_m = μ_m + S_mo S_oo⁻¹ (x_o − μ_o).
        let x = complete.block(&[1, 2, 3]).unwrap();
        let n = x.nrows() as f64;
        let mu = x.mean_axis(ndarray::Axis(0)).unwrap();
        let c = &x - &mu;
        let cov = c.t().dot(&c) / (n - 1.0);
        let (s00, s01, s11) = (cov[[0, 0]], cov[[0, 1]], cov[[1, 1]]);
        let det = s00 * s11 - s01 * s01;
        let (r0, r1) = (1.5 - mu[0], 2.5 - mu[1]);
        let z = ((s11 * r0 - s01 * r1) / det, (-s01 * r0 + s00 * r1) / det);
        let x2 = mu[2] + cov[[2, 0]] * z.0 + cov[[2, 1]] * z.1;
        // One observed column: x_m = μ_m + S_m2 / S_22 (x_2 − μ_2).
        let x0 = mu[0] + cov[[0, 2]] / cov[[2, 2]] * (0.25 - mu[2]);
        let x1 = mu[1] + cov[[1, 2]] / cov[[2, 2]] * (0.25 - mu[2]);
        let mut row = [1.5, 2.5, f64::NAN];
        fill.fill_row(&mut row);
        assert!((row[2] - x2).abs() < 1e-9, "{} vs {x2}", row[2]);
        let mut row = [f64::NAN, f64::NAN, 0.25];
        fill.fill_row(&mut row);
        assert!(
            (row[0] - x0).abs() < 1e-9 && (row[1] - x1).abs() < 1e-9,
            "{row:?}"
        );
        // The data set: the filled rows get the states of their filled vectors, complete
        // rows are unchanged, the empty row and the empty label are missing.
        let filled = table(&format!(
            "t,x.0,x.1,x.2\n0,1.5,2.5,{x2}\n1,{x0},{x1},0.25\n"
        ));
        let f = q.prepared.apply(&filled).unwrap();
        assert_eq!(p.data.label(40, 1), f.label(0, 1));
        assert_eq!(p.data.label(41, 1), f.label(1, 1));
        for r in 0..40 {
            assert_eq!(p.data.label(r, 1), q.data.label(r, 1), "row {r}");
        }
        let missing_rows = |v: usize| -> Vec<usize> {
            (0..p.missing[v].len())
                .filter(|&r| p.missing[v][r])
                .collect()
        };
        assert_eq!(missing_rows(1), [42]);
        assert_eq!(missing_rows(0), [43]);
        assert_eq!(p.data.states(0), ["0", "1"], "an empty cell is not a state");
        assert!(
            p.warnings.iter().any(|w| w
                == "node 'x': missing in 1 of 44 training rows (every column of the node empty)"),
            "{:?}",
            p.warnings
        );
    }

    #[test]
    fn an_empty_cell_of_a_single_column_node_is_missing_never_filled() {
        let mut text = String::from("t,x.0,x.1,x.2\n");
        for i in 0..40 {
            text.push_str(&format!("{},{i},{},{}\n", i % 2, i * 2, i % 5));
        }
        text.push_str("0,1.5,2.5,\n1,,,0.25\n0,,,\n,0.5,0.5,0.5\n");
        let t = table_allowing_missing(&text);
        let one = parse_specs(
            "s.ron",
            "[(name: \"x.2\", kind: Continuous(discretize: EqualWidth(bins: [2])))]",
        )
        .unwrap();
        let p1 = prepare_with(
            &t,
            &one,
            1,
            PrepOptions {
                missing_cells: true,
            },
        )
        .unwrap();
        assert_eq!(
            (0..44).filter(|&r| p1.missing[0][r]).collect::<Vec<_>>(),
            [40, 42]
        );
        let NodeTransform::Continuous { fill, .. } = &p1.prepared.nodes[0].transform else {
            panic!()
        };
        assert!(fill.is_none());
    }

    #[test]
    fn prefix_orders_by_index() {
        let t = table("z.10,z.2,y\n1,2,3\n4,5,6\n");
        let c = resolve_columns(&t, "z", &Columns::Prefix("z.".into())).unwrap();
        assert_eq!(c, vec![1, 0]);
        let c = resolve_columns(&t, "z", &Columns::Auto).unwrap();
        assert_eq!(c, vec![1, 0]);
        let c = resolve_columns(&t, "q", &Columns::List(vec!["y".into(), "z.10".into()])).unwrap();
        assert_eq!(c, vec![2, 0]);
    }
}
