//! Plot data of a prepared continuous node, for a user to judge its discretization: the
//! rows projected on the first one or two components (after the node's reduction), their
//! hard states, the discretizer's boundaries on those components and where each state lies,
//! plus a histogram of the first component.
//!
//! [`node_view`] does the heavy part (the PCA and the assignment of every row) once, after a
//! preparation; [`Histogram::new`] is cheap enough to redo at every drawing width.

use ndarray::Array2;

use crate::data::mixed::MixedTable;
use crate::prep::pipeline::{FittedNode, NodeTransform};
use crate::prep::FittedDiscretizer;
use crate::{Error, Result};

/// Where a state's name belongs on a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct StateMark {
    /// The state name (`b1.0`, `c2`; `b1.0.*` for the first two dimensions of a larger grid).
    pub name: String,
    /// First component.
    pub x: f64,
    /// Second component (0 for a one-dimensional node).
    pub y: f64,
}

/// A continuous node's rows on its first one or two components.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeView {
    /// The node.
    pub name: String,
    /// Dimensions after reduction.
    pub dims: usize,
    /// First component of every row.
    pub x: Vec<f64>,
    /// Second component of every row (nodes with at least two dimensions).
    pub y: Option<Vec<f64>>,
    /// Hard state of every row.
    pub states: Vec<usize>,
    /// State names, in state order.
    pub state_names: Vec<String>,
    /// Smallest and largest first component.
    pub x_range: (f64, f64),
    /// Smallest and largest second component.
    pub y_range: Option<(f64, f64)>,
    /// Boundaries between states along the first component: a grid's inner boundaries of
    /// dimension 0, or, for a one-dimensional mixture, the points where the most likely
    /// component changes. Empty for a mixture in two or more dimensions, whose states are
    /// not cut along one axis.
    pub boundaries_x: Vec<f64>,
    /// A grid's inner boundaries of dimension 1 (empty otherwise).
    pub boundaries_y: Vec<f64>,
    /// A grid's inner boundaries of every dimension (`None` for a mixture).
    pub grid: Option<Vec<Vec<f64>>>,
    /// Where each state lies: grid cells at their centre (clipped to the data range),
    /// mixture components at their mean.
    pub marks: Vec<StateMark>,
    /// The fitted densities along the first component: a mixture's components in state
    /// order (each the marginal of its Gaussian), or a Gaussian node's one normal (the rows'
    /// mean and standard deviation); empty for a grid.
    pub components: Vec<Component>,
}

/// One fitted normal density along a view's first component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// Mixing weight (1 for a Gaussian node).
    pub weight: f64,
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
}

fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .filter(|x| x.is_finite())
        .fold(None, |acc: Option<(f64, f64)>, &x| match acc {
            None => Some((x, x)),
            Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
        })
        .unwrap_or((0.0, 0.0))
}

/// Centres of the bins cut by `bounds` within `(lo, hi)`, with their bin index; bins that
/// hold no part of the range are left out.
fn bin_centres(bounds: &[f64], (lo, hi): (f64, f64)) -> Vec<(usize, f64)> {
    let mut edges = Vec::with_capacity(bounds.len() + 2);
    edges.push(lo);
    edges.extend(bounds.iter().map(|b| b.clamp(lo, hi)));
    edges.push(hi);
    (0..=bounds.len())
        .filter(|&i| edges[i + 1] > edges[i] || (lo == hi && i == 0))
        .map(|i| (i, 0.5 * (edges[i] + edges[i + 1])))
        .collect()
}

/// Points along `(lo, hi)` where a one-dimensional discretizer's state changes (the
/// midpoints of a 512-step scan).
fn change_points(d: &FittedDiscretizer, (lo, hi): (f64, f64)) -> Result<Vec<f64>> {
    const STEPS: usize = 512;
    if hi <= lo {
        return Ok(Vec::new());
    }
    let step = (hi - lo) / STEPS as f64;
    let grid = Array2::from_shape_fn((STEPS + 1, 1), |(i, _)| lo + i as f64 * step);
    let s = d.assign(&grid)?;
    Ok((1..s.len())
        .filter(|&i| s[i] != s[i - 1])
        .map(|i| lo + (i as f64 - 0.5) * step)
        .collect())
}

/// The plot data of one fitted node over the rows of `table` (`None` for a discrete
/// node). Applies the node's PCA and discretizer to every row, so call it off the UI thread.
pub fn node_view(table: &MixedTable, node: &FittedNode) -> Result<Option<NodeView>> {
    if let NodeTransform::Gaussian { columns, pca, .. } = &node.transform {
        return gaussian_view(table, node, columns, pca.as_ref()).map(Some);
    }
    let NodeTransform::Continuous {
        columns,
        pca,
        discretizer,
        ..
    } = &node.transform
    else {
        return Ok(None);
    };
    let z = reduced_block(table, &node.name, columns, pca.as_ref())?;
    let dims = z.ncols();
    let states = discretizer.assign(&z)?;
    let x: Vec<f64> = z.column(0).to_vec();
    let y: Option<Vec<f64>> = (dims >= 2).then(|| z.column(1).to_vec());
    let x_range = range(&x);
    let y_range = y.as_deref().map(range);
    let components = match discretizer {
        FittedDiscretizer::Gmm(g) => (0..g.weights.len())
            .map(|c| Component {
                weight: g.weights[c],
                mean: g.means[[c, 0]],
                sd: g.covariances[[c, 0, 0]].max(0.0).sqrt(),
            })
            .collect(),
        FittedDiscretizer::Grid(_) => Vec::new(),
    };
    let (boundaries_x, boundaries_y, grid, marks) = match discretizer {
        FittedDiscretizer::Grid(g) => {
            let bx = g.boundaries[0].clone();
            let by = g.boundaries.get(1).cloned().unwrap_or_default();
            let tail = if dims > 2 { ".*" } else { "" };
            let mut marks = Vec::new();
            for (i, cx) in bin_centres(&bx, x_range) {
                match y_range {
                    None => marks.push(StateMark {
                        name: format!("b{i}"),
                        x: cx,
                        y: 0.0,
                    }),
                    Some(yr) => {
                        for (j, cy) in bin_centres(&by, yr) {
                            marks.push(StateMark {
                                name: format!("b{i}.{j}{tail}"),
                                x: cx,
                                y: cy,
                            });
                        }
                    }
                }
            }
            (bx, by, Some(g.boundaries.clone()), marks)
        }
        FittedDiscretizer::Gmm(g) => {
            let names = g.state_names();
            let marks = names
                .iter()
                .enumerate()
                .map(|(c, n)| StateMark {
                    name: n.clone(),
                    x: g.means[[c, 0]],
                    y: if dims >= 2 { g.means[[c, 1]] } else { 0.0 },
                })
                .collect();
            let bx = if dims == 1 {
                change_points(discretizer, x_range)?
            } else {
                Vec::new()
            };
            (bx, Vec::new(), None, marks)
        }
    };
    Ok(Some(NodeView {
        name: node.name.clone(),
        dims,
        x,
        y,
        states,
        state_names: discretizer.state_names(),
        x_range,
        y_range,
        boundaries_x,
        boundaries_y,
        grid,
        marks,
        components,
    }))
}

/// The node's columns of `table` as a block, reduced by its fitted PCA if it has one.
fn reduced_block(
    table: &MixedTable,
    node: &str,
    columns: &[String],
    pca: Option<&crate::prep::pca::FittedPca>,
) -> Result<ndarray::Array2<f64>> {
    let cols: Vec<usize> = columns
        .iter()
        .map(|c| {
            table
                .column_index(c)
                .ok_or_else(|| Error::inconsistent(format!("node '{node}': no column '{c}'")))
        })
        .collect::<Result<_>>()?;
    let raw = table.block(&cols)?;
    match pca {
        Some(p) => p.transform(&raw),
        None => Ok(raw),
    }
}
/// The plot data of a Gaussian node: its (reduced) values with one state, and as marks the
/// fitted Gaussian's mean and the points one standard deviation either side of it along
/// the first dimension (the mean alone in a two-dimensional scatter). The mean and standard
/// deviation are those of the rows shown, the maximum-likelihood fit of a Gaussian node
/// without parents.
fn gaussian_view(
    table: &MixedTable,
    node: &FittedNode,
    columns: &[String],
    pca: Option<&crate::prep::pca::FittedPca>,
) -> Result<NodeView> {
    let z = reduced_block(table, &node.name, columns, pca)?;
    let dims = z.ncols();
    let x: Vec<f64> = z.column(0).to_vec();
    let y: Option<Vec<f64>> = (dims >= 2).then(|| z.column(1).to_vec());
    let moments = |v: &[f64]| {
        let n = v.len().max(1) as f64;
        let m = v.iter().sum::<f64>() / n;
        (
            m,
            (v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / n).sqrt(),
        )
    };
    let (mx, sx) = moments(&x);
    let my = y.as_deref().map(|v| moments(v).0);
    let mut marks = vec![StateMark {
        name: "mean".into(),
        x: mx,
        y: my.unwrap_or(0.0),
    }];
    if y.is_none() {
        marks.insert(
            0,
            StateMark {
                name: "-1sd".into(),
                x: mx - sx,
                y: 0.0,
            },
        );
        marks.push(StateMark {
            name: "+1sd".into(),
            x: mx + sx,
            y: 0.0,
        });
    }
    Ok(NodeView {
        name: node.name.clone(),
        dims,
        states: vec![0; x.len()],
        state_names: vec![crate::data::dataset::GAUSSIAN_STATE.to_string()],
        x_range: range(&x),
        y_range: y.as_deref().map(range),
        x,
        y,
        boundaries_x: Vec::new(),
        boundaries_y: Vec::new(),
        grid: None,
        marks,
        components: vec![Component {
            weight: 1.0,
            mean: mx,
            sd: sx,
        }],
    })
}

/// Plot data of every continuous node of a preparation, in node order (`None` for
/// discrete nodes).
pub fn node_views(
    table: &MixedTable,
    prepared: &crate::prep::pipeline::Prepared,
) -> Result<Vec<Option<NodeView>>> {
    prepared.nodes.iter().map(|n| node_view(table, n)).collect()
}

/// Counts of values in equal-width bins over `[lo, hi]`, with the most frequent state of
/// each bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Left edge of the first bin.
    pub lo: f64,
    /// Right edge of the last bin.
    pub hi: f64,
    /// Values per bin.
    pub counts: Vec<usize>,
    /// The most frequent state per bin (`None` for an empty bin; ties go to the lower state).
    pub dominant: Vec<Option<usize>>,
}

impl Histogram {
    /// Bins `x` (with the hard `states` of the same rows, `n_states` of them) into `bins`
    /// equal-width bins over `[lo, hi]`; values outside, and non-finite values, are left out.
    /// A degenerate range (`hi <= lo`) puts every value equal to `lo` in the first bin.
    pub fn new(
        x: &[f64],
        states: &[usize],
        n_states: usize,
        (lo, hi): (f64, f64),
        bins: usize,
    ) -> Histogram {
        let bins = bins.max(1);
        let mut h = Histogram {
            lo,
            hi,
            counts: vec![0; bins],
            dominant: vec![None; bins],
        };
        let mut by_state = vec![0usize; bins * n_states.max(1)];
        for (i, &v) in x.iter().enumerate() {
            let Some(b) = h.bin_of(v) else { continue };
            h.counts[b] += 1;
            if let Some(&s) = states.get(i) {
                if s < n_states {
                    by_state[b * n_states + s] += 1;
                }
            }
        }
        if n_states > 0 {
            for b in 0..bins {
                let row = &by_state[b * n_states..(b + 1) * n_states];
                #[expect(clippy::expect_used, reason = "the row has n_states > 0 entries")]
                let (best, &c) = row
                    .iter()
                    .enumerate()
                    .rev()
                    .max_by_key(|(_, &c)| c)
                    .expect("at least one state");
                h.dominant[b] = (c > 0).then_some(best);
            }
        }
        h
    }

    /// The bin of a value (`None` outside `[lo, hi]` or not finite); `hi` is in the last bin.
    pub fn bin_of(&self, v: f64) -> Option<usize> {
        let n = self.counts.len();
        if !v.is_finite() || v < self.lo || v > self.hi {
            return None;
        }
        if self.hi <= self.lo {
            return Some(0);
        }
        let b = ((v - self.lo) / (self.hi - self.lo) * n as f64).floor() as usize;
        Some(b.min(n - 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::csv::RawCsv;
    use crate::prep::pipeline::prepare;
    use crate::prep::spec::parse_specs;

    fn table(text: &str) -> MixedTable {
        MixedTable::from_raw(&RawCsv::parse("v.csv", text.as_bytes()).unwrap()).unwrap()
    }

    #[test]
    fn histogram_counts_and_dominant_states() {
        let x = [0.0, 0.5, 1.0, 2.9, 3.0, 3.0, 9.0, f64::NAN];
        let s = [0, 0, 1, 1, 1, 0, 1, 0];
        let h = Histogram::new(&x, &s, 2, (0.0, 3.0), 3);
        // Bins [0,1) [1,2) [2,3]; 9 and NaN are out.
        assert_eq!(h.counts, vec![2, 1, 3]);
        assert_eq!(h.dominant, vec![Some(0), Some(1), Some(1)]);
        assert_eq!(h.bin_of(1.0), Some(1));
        assert_eq!(h.bin_of(3.0), Some(2));
        assert_eq!(h.bin_of(-0.1), None);
        let h = Histogram::new(&[1.0, 1.0], &[0, 1], 2, (1.0, 1.0), 4);
        assert_eq!(h.counts, vec![2, 0, 0, 0]);
        assert_eq!(h.dominant[0], Some(0), "a tie goes to the lower state");
        assert_eq!(h.dominant[1], None);
    }

    #[test]
    fn grid_view_has_the_boundaries_and_cell_centres() {
        // x.0 in 0..=9, x.1 = 10 * (x.0 is odd): equal width 3 x 2.
        let mut text = String::from("x.0,x.1,t\n");
        for i in 0..10 {
            text.push_str(&format!("{i},{},a\n", 10 * (i % 2)));
        }
        let t = table(&text);
        let specs = parse_specs(
            "s.ron",
            "[(name: \"x\", kind: Continuous(discretize: EqualWidth(bins: [3, 2]))), (name: \"t\", kind: Discrete)]",
        )
        .unwrap();
        let p = prepare(&t, &specs, 1).unwrap();
        let views = node_views(&t, &p.prepared).unwrap();
        assert!(views[1].is_none(), "discrete");
        let v = views[0].as_ref().unwrap();
        assert_eq!(v.dims, 2);
        assert_eq!(v.x, (0..10).map(f64::from).collect::<Vec<_>>());
        assert_eq!(v.x_range, (0.0, 9.0));
        assert_eq!(v.y_range, Some((0.0, 10.0)));
        assert_eq!(v.boundaries_x, vec![3.0, 6.0]);
        assert_eq!(v.boundaries_y, vec![5.0]);
        assert_eq!(v.grid, Some(vec![vec![3.0, 6.0], vec![5.0]]));
        // Rows 0..9: cells b0.0 b0.1 b0.0 b1.1 b1.0 b1.1 b2.0 b2.1 b2.0 b2.1.
        assert_eq!(v.states, vec![0, 1, 0, 3, 2, 3, 4, 5, 4, 5]);
        let states: Vec<usize> = (0..10).map(|r| p.data.codes(0).get(r)).collect();
        assert_eq!(v.states, states, "the same states as the preparation");
        assert_eq!(v.marks.len(), 6);
        assert_eq!(
            v.marks[3],
            StateMark {
                name: "b1.1".into(),
                x: 4.5,
                y: 7.5
            }
        );
        assert_eq!(v.state_names[3], "b1.1");
    }

    #[test]
    fn one_dimensional_mixture_boundaries_separate_the_clusters() {
        // Two tight clusters near 0 and near 10 (and a PCA that keeps one component).
        let mut text = String::from("y.0,y.1\n");
        for i in 0..40 {
            let base = if i % 2 == 0 { 0.0 } else { 10.0 };
            let e = (i % 5) as f64 * 0.1;
            text.push_str(&format!("{},{}\n", base + e, base + e));
        }
        let t = table(&text);
        let specs = parse_specs(
            "s.ron",
            "[(name: \"y\", kind: Continuous(reduce: Some(Pca(components: 1)), discretize: Gmm(components: Fixed(2))))]",
        )
        .unwrap();
        let p = prepare(&t, &specs, 3).unwrap();
        let v = node_view(&t, &p.prepared.nodes[0]).unwrap().unwrap();
        assert_eq!(v.dims, 1);
        assert!(v.y.is_none() && v.grid.is_none());
        // PCA on (y, y): the component is ±(y.0 + y.1)/√2 centred, so the clusters are
        // about 10·√2 ≈ 14.1 apart and the one boundary lies between them.
        let (lo, hi) = v.x_range;
        assert!((hi - lo - 0.4 * 2f64.sqrt() - 10.0 * 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(v.boundaries_x.len(), 1, "{:?}", v.boundaries_x);
        let b = v.boundaries_x[0];
        let below: Vec<bool> = v.x.iter().map(|&x| x < b).collect();
        // Every row is on its cluster's side, and the sides are the two states.
        for (i, &x) in v.x.iter().enumerate() {
            assert_eq!(x < b, below[i % 2], "row {i}");
            assert_eq!(v.states[i], v.states[i % 2]);
        }
        assert_ne!(v.states[0], v.states[1]);
        assert_eq!(v.marks.len(), 2);
        assert!(v.marks.iter().any(|m| m.x < b) && v.marks.iter().any(|m| m.x > b));
        // The components: half the rows each, at the marks, as narrow as the clusters
        // (the spread within a cluster is 0.4·√2 along the first axis).
        assert_eq!(v.components.len(), 2);
        for (c, m) in v.components.iter().zip(&v.marks) {
            assert!((c.weight - 0.5).abs() < 1e-6, "{c:?}");
            assert_eq!(c.mean, m.x);
            assert!(c.sd > 0.0 && c.sd < 0.4 * 2f64.sqrt(), "{c:?}");
        }
    }
}
