//! Applying a fitted preparation to new raw rows, as evidence: rows may have gaps.
//!
//! [`observe`] reads a CSV file of new rows (the raw columns the preparation was fitted on;
//! more columns are ignored) and turns each row into one observation per requested node:
//!
//! * **Empty cell** — the node is *missing* in that row (missing evidence, marginalised by
//!   inference) when it is a discrete or single-column node, or when every column of a
//!   multi-column node is empty. A row missing only some of a multi-column node's columns
//!   gets their conditional mean given the others ([`crate::prep::impute`]), then the PCA
//!   and discretizer, as a complete row (preparations written before the moments were
//!   stored: the node is missing, as before).
//! * **Unknown label** of a discrete node — an error naming the cell (the default, as when a
//!   test split is prepared), or with [`UnknownLabel::Missing`] the node is missing in that
//!   row and a warning counts such cells.
//! * **Not a number** in a column a continuous node uses (other than an empty cell,
//!   including `NaN` and infinities) — an error naming the cell.
//! * **Outside the fitted range** (a reduced value beyond the training rows' minimum or
//!   maximum in some dimension) — the nearest state, with a warning counting the rows: a grid
//!   puts the value in its outer bin, a mixture in the component whose mean is nearest in
//!   Mahalanobis distance under the mixture's pooled covariance (not the most probable one:
//!   far out, a wide component wins by density on both sides); soft nodes spread such a row
//!   over those distances (`exp(−d²/2)`, tempered as in training).
//! * **Absent column** — a node is [`None`] when the file has none of its columns (the
//!   caller decides whether that node was needed); a continuous node with only some of its
//!   columns is an error naming the first absent one.
//!
//! Speed: the file is cut into chunks of whole lines that are parsed in parallel (the `csv`
//! crate, no per-cell allocation; a file with quotes is one chunk, as a quoted field may
//! span lines), only the requested columns are parsed, and each node is transformed in
//! parallel.

use std::collections::HashMap;

use ndarray::Array2;
use rayon::prelude::*;

use crate::error::Location;
use crate::prep::pipeline::{FittedNode, NodeTransform, Prepared};
use crate::{Error, Result};

/// What to do with a label a discrete node was not fitted with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum UnknownLabel {
    /// An error naming the cell.
    #[default]
    Error,
    /// The node is missing in that row (with a warning).
    Missing,
}

/// The observations of one node over the new rows.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeObservations {
    /// The node name.
    pub name: String,
    /// Its states.
    pub states: Vec<String>,
    /// Whether the row has no value for the node.
    pub missing: Vec<bool>,
    /// The hard state of every row (0 where missing).
    pub codes: Vec<usize>,
    /// Soft weights (rows × states) of a soft node (zero rows where missing).
    pub soft: Option<Array2<f64>>,
    /// The (reduced) vectors of a Gaussian node, rows × dimensions (zero rows where
    /// missing); `None` for a discretized or discrete node.
    pub values: Option<Array2<f64>>,
}

impl NodeObservations {
    /// Number of rows where the node is missing.
    pub fn missing_count(&self) -> usize {
        self.missing.iter().filter(|&&m| m).count()
    }
}

/// New rows as observations of the fitted nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Observations {
    /// The file label.
    pub file: String,
    /// 1-based file line of each row.
    pub lines: Vec<usize>,
    /// One entry per node of the preparation (same order): `None` when the node was not
    /// requested or the file has none of its columns.
    pub nodes: Vec<Option<NodeObservations>>,
    /// Warnings (unknown labels made missing, rows outside the fitted range, ignored
    /// columns).
    pub warnings: Vec<String>,
}

impl Observations {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }
}

/// How one requested node reads its columns.
enum Plan {
    Discrete {
        col: usize,
        lookup: HashMap<Vec<u8>, usize>,
    },
    Continuous {
        cols: Vec<usize>,
    },
}

/// Reads new rows from `path` and observes the nodes of `prepared` for which `wanted` is
/// true (see the module docs for the rules).
pub fn observe(
    prepared: &Prepared,
    path: &std::path::Path,
    wanted: &[bool],
    unknown: UnknownLabel,
) -> Result<Observations> {
    let bytes = crate::io_util::read_bytes(path)?;
    observe_bytes(
        prepared,
        &path.display().to_string(),
        &bytes,
        wanted,
        unknown,
    )
}

fn csv_error(file: &str, line_offset: usize, e: csv::Error) -> Error {
    let line = e.position().map_or(0, |p| p.line() as usize + line_offset);
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("row has {len} fields, the header has {expected_len}"),
        _ => e.to_string(),
    };
    Error::csv(Location::new(file, line), message)
}

/// Bytes per parallel parsing chunk.
const CHUNK: usize = 4 << 20;

/// The cells of one chunk of rows, for the requested nodes.
#[derive(Default)]
struct ChunkCells {
    lines: Vec<usize>,
    /// Per plan: discrete codes (`MISSING`, `UNKNOWN` or a state) or numeric values (NaN
    /// where empty), row-major.
    codes: Vec<Vec<u32>>,
    values: Vec<Vec<f64>>,
    /// First unknown label per plan: (line, label).
    first_unknown: Vec<Option<(usize, String)>>,
}

/// One node's cells: (plan index, codes, values, first unknown label).
type NodeCells = (usize, Vec<u32>, Vec<f64>, Option<(usize, String)>);
/// One node's observations and warnings.
type Observed = (NodeObservations, Vec<String>);

const MISSING: u32 = u32::MAX;
const UNKNOWN: u32 = u32::MAX - 1;

/// [`observe`] on the bytes of a CSV file; `file` labels errors.
#[expect(
    clippy::too_many_lines,
    reason = "the header checks, the chunked parallel parse and the merge of the chunks share the column map and the label tables"
)]
pub fn observe_bytes(
    prepared: &Prepared,
    file: &str,
    bytes: &[u8],
    wanted: &[bool],
    unknown: UnknownLabel,
) -> Result<Observations> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let header: Vec<String> = rdr
        .byte_headers()
        .map_err(|e| csv_error(file, 0, e))?
        .iter()
        .map(|h| {
            String::from_utf8_lossy(h)
                .trim_start_matches('\u{feff}')
                .to_string()
        })
        .collect();
    let body_start = rdr.position().byte() as usize;
    let header_lines = rdr.position().line() as usize - 1;
    let col_of = |name: &str| header.iter().position(|h| h == name);
    let mut plans: Vec<Option<Plan>> = Vec::with_capacity(prepared.nodes.len());
    let mut used = vec![false; header.len()];
    for (v, node) in prepared.nodes.iter().enumerate() {
        if !wanted.get(v).copied().unwrap_or(false) {
            plans.push(None);
            continue;
        }
        plans.push(match &node.transform {
            NodeTransform::Discrete { column, states } => col_of(column).map(|col| {
                used[col] = true;
                Plan::Discrete {
                    col,
                    lookup: states
                        .iter()
                        .enumerate()
                        .map(|(i, s)| (s.as_bytes().to_vec(), i))
                        .collect(),
                }
            }),
            NodeTransform::Continuous { columns, .. } | NodeTransform::Gaussian { columns, .. } => {
                let found: Vec<Option<usize>> = columns.iter().map(|c| col_of(c)).collect();
                if found.iter().all(Option::is_none) {
                    None
                } else if let Some(k) = found.iter().position(Option::is_none) {
                    return Err(Error::csv(
                        Location::new(file, 1).field(node.name.clone()),
                        format!(
                            "node '{}' needs column '{}', which the file does not have",
                            node.name, columns[k]
                        ),
                    ));
                } else {
                    let cols: Vec<usize> = found.into_iter().flatten().collect();
                    for &c in &cols {
                        used[c] = true;
                    }
                    Some(Plan::Continuous { cols })
                }
            }
        });
    }
    // Chunks of whole lines, parsed in parallel. A quoted field may hold a line break, so a
    // file with quotes is parsed as one chunk.
    let body = &bytes[body_start.min(bytes.len())..];
    let mut bounds = vec![0usize];
    if !body.contains(&b'"') {
        let mut at = CHUNK;
        while at < body.len() {
            match body[at..].iter().position(|&b| b == b'\n') {
                Some(k) => {
                    bounds.push(at + k + 1);
                    at += k + 1 + CHUNK;
                }
                None => break,
            }
        }
    }
    bounds.push(body.len());
    bounds.dedup();
    let line_offsets: Vec<usize> = {
        let counts: Vec<usize> = bounds
            .par_windows(2)
            .map(|w| body[w[0]..w[1]].iter().filter(|&&b| b == b'\n').count())
            .collect();
        let mut off = header_lines;
        let mut v = Vec::with_capacity(counts.len());
        for c in counts {
            v.push(off);
            off += c;
        }
        v
    };
    let ncols = header.len();
    let chunks: Vec<Result<ChunkCells>> = bounds
        .par_windows(2)
        .zip(line_offsets.par_iter())
        .map(|(w, &offset)| {
            parse_chunk(
                &body[w[0]..w[1]],
                offset,
                ncols,
                file,
                &header,
                &plans,
                unknown,
                &prepared.nodes,
            )
        })
        .collect();
    let mut cells = ChunkCells {
        codes: vec![Vec::new(); plans.len()],
        values: vec![Vec::new(); plans.len()],
        first_unknown: vec![None; plans.len()],
        ..Default::default()
    };
    let mut unknown_counts = vec![0usize; plans.len()];
    for c in chunks {
        let mut c = c?;
        cells.lines.append(&mut c.lines);
        for p in 0..plans.len() {
            unknown_counts[p] += c.codes[p].iter().filter(|&&x| x == UNKNOWN).count();
            cells.codes[p].append(&mut c.codes[p]);
            cells.values[p].append(&mut c.values[p]);
            if cells.first_unknown[p].is_none() {
                cells.first_unknown[p] = c.first_unknown[p].take();
            }
        }
    }
    if cells.lines.is_empty() {
        return Err(Error::csv(
            Location::new(file, 2),
            "no data rows after the header",
        ));
    }
    let lines = std::mem::take(&mut cells.lines);
    let ChunkCells {
        codes,
        values,
        first_unknown,
        ..
    } = cells;
    let inputs: Vec<NodeCells> = codes
        .into_iter()
        .zip(values)
        .zip(first_unknown)
        .enumerate()
        .map(|(p, ((c, v), f))| (p, c, v, f))
        .collect();
    let nodes: Vec<Result<Option<Observed>>> = inputs
        .into_par_iter()
        .map(|(p, codes, values, first)| {
            let Some(plan) = &plans[p] else { return Ok(None) };
            let node = &prepared.nodes[p];
            let mut warnings = Vec::new();
            if let Some((line, label)) = first {
                warnings.push(format!(
                    "node '{}': {} cells hold labels it was not fitted with (first: '{label}' on line {line}); taken as missing",
                    node.name, unknown_counts[p]
                ));
            }
            let (o, w) = observe_node(node, plan, codes, values, &lines)?;
            warnings.extend(w);
            Ok(Some((o, warnings)))
        })
        .collect();
    let mut out_nodes = Vec::with_capacity(nodes.len());
    let mut warnings = Vec::new();
    for n in nodes {
        match n? {
            Some((o, w)) => {
                warnings.extend(w);
                out_nodes.push(Some(o));
            }
            None => out_nodes.push(None),
        }
    }
    let ignored: Vec<&str> = header
        .iter()
        .zip(&used)
        .filter(|(_, &u)| !u)
        .map(|(h, _)| h.as_str())
        .collect();
    if !ignored.is_empty() {
        let shown = if ignored.len() > 8 {
            format!("{}, … ({} columns)", ignored[..8].join(", "), ignored.len())
        } else {
            ignored.join(", ")
        };
        warnings.push(format!("{file}: columns not used: {shown}"));
    }
    Ok(Observations {
        file: file.to_string(),
        lines,
        nodes: out_nodes,
        warnings,
    })
}

/// Parses one chunk of whole lines (`offset` lines precede it in the file).
#[allow(clippy::too_many_arguments)]
fn parse_chunk(
    chunk: &[u8],
    offset: usize,
    ncols: usize,
    file: &str,
    header: &[String],
    plans: &[Option<Plan>],
    unknown: UnknownLabel,
    nodes: &[FittedNode],
) -> Result<ChunkCells> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(chunk);
    let mut out = ChunkCells {
        codes: vec![Vec::new(); plans.len()],
        values: vec![Vec::new(); plans.len()],
        first_unknown: vec![None; plans.len()],
        ..Default::default()
    };
    let mut rec = csv::ByteRecord::new();
    let cell_error = |line: usize, col: usize, message: String| {
        Error::csv(
            Location::new(file, line)
                .column(col + 1)
                .field(header[col].clone()),
            message,
        )
    };
    while rdr
        .read_byte_record(&mut rec)
        .map_err(|e| csv_error(file, offset, e))?
    {
        // After a CRLF line the reader stops at its '\r', so the next record's position
        // is the '\n', still counted on the line before: such a record is one line further.
        let line = rec.position().map_or(0, |p| {
            let crlf = chunk.get(p.byte() as usize) == Some(&b'\n');
            p.line() as usize + usize::from(crlf)
        }) + offset;
        if rec.len() != ncols {
            return Err(Error::csv(
                Location::new(file, line),
                format!("row has {} fields, the header has {ncols}", rec.len()),
            ));
        }
        out.lines.push(line);
        for (p, plan) in plans.iter().enumerate() {
            match plan {
                None => {}
                Some(Plan::Discrete { col, lookup }) => {
                    let cell = rec.get(*col).unwrap_or(b"");
                    let code = if cell.is_empty() {
                        MISSING
                    } else {
                        match lookup.get(cell) {
                            Some(&s) => s as u32,
                            None => {
                                let label = String::from_utf8_lossy(cell).to_string();
                                if unknown == UnknownLabel::Error {
                                    let NodeTransform::Discrete { states, .. } =
                                        &nodes[p].transform
                                    else {
                                        unreachable!("a discrete plan is for a discrete node")
                                    };
                                    return Err(cell_error(
                                        line,
                                        *col,
                                        format!(
                                            "label '{label}' was not seen when node '{}' was fitted (states: {}); --unknown-labels missing takes it as missing",
                                            nodes[p].name,
                                            states.join(", ")
                                        ),
                                    ));
                                }
                                out.first_unknown[p].get_or_insert((line, label));
                                UNKNOWN
                            }
                        }
                    };
                    out.codes[p].push(code);
                }
                Some(Plan::Continuous { cols }) => {
                    for &c in cols {
                        let cell = rec.get(c).unwrap_or(b"");
                        if cell.is_empty() {
                            out.values[p].push(f64::NAN);
                            continue;
                        }
                        let v = std::str::from_utf8(cell)
                            .ok()
                            .and_then(|s| s.parse::<f64>().ok())
                            .filter(|v| v.is_finite());
                        match v {
                            Some(v) => out.values[p].push(v),
                            None => {
                                return Err(cell_error(
                                    line,
                                    c,
                                    format!(
                                        "'{}' is not a finite number in a column of continuous node '{}' (write an empty cell for a missing value)",
                                        String::from_utf8_lossy(cell),
                                        nodes[p].name
                                    ),
                                ))
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

/// The rows of a continuous node's columns (`values`, `d` per row, NaN where a cell was
/// empty): which rows miss a value, the rows that do not, and those rows reduced by the
/// node's PCA.
fn reduced_rows(
    mut values: Vec<f64>,
    d: usize,
    n: usize,
    pca: Option<&crate::prep::pca::FittedPca>,
    fill: Option<&crate::prep::impute::ColumnMoments>,
) -> Result<(Vec<bool>, Vec<usize>, Array2<f64>)> {
    // A multi-column node fills a row's missing columns with their conditional mean
    // (a row with every column empty stays missing); without the moments (files written
    // before they were stored) and for one column, an empty cell makes the row missing.
    let missing: Vec<bool> = values
        .chunks_exact_mut(d.max(1))
        .map(|row| {
            if !row.iter().any(|v| v.is_nan()) {
                return false;
            }
            match fill.filter(|m| m.dims() == row.len()) {
                Some(m) => !m.fill_row(row),
                None => true,
            }
        })
        .collect();
    let present: Vec<usize> = (0..n).filter(|&r| !missing[r]).collect();
    let mut x = Array2::zeros((present.len(), d));
    for (i, &r) in present.iter().enumerate() {
        for j in 0..d {
            x[[i, j]] = values[r * d + j];
        }
    }
    drop(values);
    let y = match pca {
        Some(p) => p.transform(&x)?,
        None => x,
    };
    Ok((missing, present, y))
}

/// The rows (indices into all rows, via `present`) whose reduced values `y` lie outside the
/// fitted `range` in some dimension; none when the range does not match (files written
/// before it was stored).
fn rows_outside(y: &Array2<f64>, range: &[[f64; 2]], present: &[usize]) -> Vec<usize> {
    if range.len() != y.ncols() {
        return Vec::new();
    }
    y.outer_iter()
        .enumerate()
        .filter(|(_, row)| {
            row.iter()
                .zip(range)
                .any(|(&v, &[lo, hi])| v < lo || v > hi)
        })
        .map(|(i, _)| present[i])
        .collect()
}

#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one node's observation from its columns"
)]
fn observe_node(
    node: &FittedNode,
    plan: &Plan,
    raw_codes: Vec<u32>,
    values: Vec<f64>,
    lines: &[usize],
) -> Result<(NodeObservations, Vec<String>)> {
    let n = lines.len();
    let mut warnings = Vec::new();
    match (plan, &node.transform) {
        (Plan::Discrete { .. }, NodeTransform::Discrete { states, .. }) => {
            let missing: Vec<bool> = raw_codes.iter().map(|&c| c >= UNKNOWN).collect();
            let codes: Vec<usize> = raw_codes
                .iter()
                .map(|&c| if c >= UNKNOWN { 0 } else { c as usize })
                .collect();
            Ok((
                NodeObservations {
                    name: node.name.clone(),
                    states: states.clone(),
                    missing,
                    codes,
                    soft: None,
                    values: None,
                },
                warnings,
            ))
        }
        (
            Plan::Continuous { cols },
            NodeTransform::Gaussian {
                pca, range, fill, ..
            },
        ) => {
            let (missing, present, y) =
                reduced_rows(values, cols.len(), n, pca.as_ref(), fill.as_ref())?;
            let mut full = Array2::zeros((n, y.ncols()));
            for (i, &r) in present.iter().enumerate() {
                full.row_mut(r).assign(&y.row(i));
            }
            {
                let outside = rows_outside(&y, range, &present);
                if let Some(&first) = outside.first() {
                    warnings.push(format!(
                        "node '{}': {} rows lie outside the range of the training rows (first on line {}); the Gaussian model extrapolates",
                        node.name,
                        outside.len(),
                        lines[first],
                    ));
                }
            }
            Ok((
                NodeObservations {
                    name: node.name.clone(),
                    states: vec![crate::data::dataset::GAUSSIAN_STATE.to_string()],
                    missing,
                    codes: vec![0; n],
                    soft: None,
                    values: Some(full),
                },
                warnings,
            ))
        }
        (
            Plan::Continuous { cols },
            NodeTransform::Continuous {
                pca,
                discretizer,
                soft,
                range,
                fill,
                ..
            },
        ) => {
            let (missing, present, y) =
                reduced_rows(values, cols.len(), n, pca.as_ref(), fill.as_ref())?;
            let k = discretizer.n_states();
            let mut codes = vec![0usize; n];
            let hard = discretizer.assign_ranged(&y, range)?;
            for (&r, &s) in present.iter().zip(&hard) {
                codes[r] = s;
            }
            let weights = match soft {
                Some(f) => {
                    let w = discretizer.soft_ranged(&y, range, *f)?;
                    let mut full = Array2::zeros((n, k));
                    for (i, &r) in present.iter().enumerate() {
                        full.row_mut(r).assign(&w.row(i));
                    }
                    Some(full)
                }
                None => None,
            };
            {
                let outside = rows_outside(&y, range, &present);
                if let Some(&first) = outside.first() {
                    warnings.push(format!(
                        "node '{}': {} rows lie outside the range of the training rows (first on line {}); they get the nearest state ({})",
                        node.name,
                        outside.len(),
                        lines[first],
                        match discretizer {
                            crate::prep::FittedDiscretizer::Grid(_) => "the outer bin",
                            crate::prep::FittedDiscretizer::Gmm(_) => "the component whose mean is nearest in Mahalanobis distance under the mixture's pooled covariance",
                        }
                    ));
                }
            }
            Ok((
                NodeObservations {
                    name: node.name.clone(),
                    states: discretizer.state_names(),
                    missing,
                    codes,
                    soft: weights,
                    values: None,
                },
                warnings,
            ))
        }
        _ => Err(Error::internal(format!(
            "node '{}': internal plan mismatch",
            node.name
        ))),
    }
}
