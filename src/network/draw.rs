//! A layered (Sugiyama-style) drawing of a DAG on a character grid, for the TUI's DAG pane
//! and `bnlab show`: node boxes `[name]` on layers, arcs as braille lines from a port on
//! the parent's bottom edge to a port on the child's top edge, ending in an arrowhead.
//!
//! The layout (layering, crossing reduction, coordinates, long arcs through dummy nodes)
//! comes from the `dagre` crate, a port of dagre.js. Crates compared (December 2026):
//! - `dagre` 0.1: the whole dagre pipeline (network-simplex ranks, barycentre crossing
//!   reduction, Brandes–Köpf coordinates) with per-node widths, which a character grid
//!   needs (names differ in length), and routed arc waypoints; no runtime dependencies;
//!   iterates in insertion order, so the layout is deterministic. Chosen.
//! - `rust-sugiyama` 0.4: coordinates of the vertices only (no arc waypoints) with one
//!   spacing for all vertices, so long names would overlap or waste width; pulls petgraph.
//! - `ascii-dag` 0.11: draws to text itself, but needs Rust 1.92 (this crate supports 1.85)
//!   and its own painter leaves no room for the per-arc highlights the workbench needs.
//!
//! The painting is ours (a few lines): braille lines are the simplest way to draw arcs of
//! any slope readably in a terminal, and each cell keeps which arc class painted it, so the
//! TUI can colour highlights and the CLI can print plain text. No terminal code here.

use std::collections::BTreeMap;

use crate::network::dag::Dag;

/// Rows between two layers (room for the arcs).
const RANK_GAP: f64 = 3.0;
/// Columns between two boxes of a layer.
const NODE_GAP: f64 = 2.0;

/// A node's box: the cells `x..x + w` of row `y`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeBox {
    /// Leftmost column.
    pub x: usize,
    /// Row.
    pub y: usize,
    /// Width in cells (the label plus its two brackets).
    pub w: usize,
    /// The layer (0: top).
    pub layer: usize,
}

/// An arc's route in cell coordinates (x to the right, y down; a cell is 1×1): from its
/// port under the parent's box to its port above the child's box.
#[derive(Debug, Clone, PartialEq)]
pub struct ArcRoute {
    /// Parent.
    pub from: usize,
    /// Child.
    pub to: usize,
    /// Waypoints, first on the parent's bottom edge, last on the child's top edge.
    pub points: Vec<(f64, f64)>,
}

/// A DAG's layered layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Node labels, as given.
    pub labels: Vec<String>,
    /// One box per node.
    pub boxes: Vec<NodeBox>,
    /// One route per arc, in the order of [`Dag::edges`].
    pub arcs: Vec<ArcRoute>,
    /// Columns used.
    pub width: usize,
    /// Rows used.
    pub height: usize,
}

/// Lays out `dag` with node labels `names` (one per node).
// Not split: the dagre layout, the snapping of boxes to cells and the arc ports (commented below) share one coordinate table.
pub fn layout(dag: &Dag, names: &[String]) -> Layout {
    use dagre::graph::{Graph, GraphOptions};
    use dagre::{EdgeLabel, LayoutOptions, NodeLabel};
    let n = dag.n();
    let labels: Vec<String> = (0..n)
        .map(|v| names.get(v).cloned().unwrap_or_else(|| v.to_string()))
        .collect();
    let widths: Vec<usize> = labels.iter().map(|l| l.chars().count() + 2).collect();
    let mut g: Graph<NodeLabel, EdgeLabel> = Graph::with_options(GraphOptions {
        directed: true,
        multigraph: false,
        compound: false,
    });
    for v in 0..n {
        let label = NodeLabel {
            width: widths[v] as f64,
            height: 1.0,
            ..NodeLabel::default()
        };
        g.set_node(v.to_string(), Some(label));
    }
    let edges = dag.edges();
    for &(a, b) in &edges {
        g.set_edge(
            a.to_string(),
            b.to_string(),
            Some(EdgeLabel::default()),
            None,
        );
    }
    dagre::layout(
        &mut g,
        Some(LayoutOptions {
            nodesep: NODE_GAP,
            edgesep: 1.0,
            ranksep: RANK_GAP,
            ..LayoutOptions::default()
        }),
    );
    // Boxes: dagre gives centres; layers are the distinct rows (y) of the centres.
    let centre: Vec<(f64, f64)> = (0..n)
        .map(|v| {
            let l = g.node(&v.to_string()).expect("laid-out node");
            (l.x.unwrap_or(0.0), l.y.unwrap_or(0.0))
        })
        .collect();
    let mut rows: Vec<f64> = centre.iter().map(|c| c.1).collect();
    rows.sort_by(f64::total_cmp);
    rows.dedup_by(|a, b| (*a - *b).abs() < 0.25);
    let layer_of = |y: f64| rows.iter().position(|r| (r - y).abs() < 0.25).unwrap_or(0);
    let min_x = (0..n)
        .map(|v| centre[v].0 - widths[v] as f64 / 2.0)
        .fold(f64::INFINITY, f64::min);
    let min_x = if min_x.is_finite() { min_x } else { 0.0 };
    let mut boxes: Vec<NodeBox> = (0..n)
        .map(|v| {
            let layer = layer_of(centre[v].1);
            NodeBox {
                x: (centre[v].0 - widths[v] as f64 / 2.0 - min_x)
                    .round()
                    .max(0.0) as usize,
                y: layer * (RANK_GAP as usize + 1),
                w: widths[v],
                layer,
            }
        })
        .collect();
    // Rounding may bring two boxes of a layer together: keep one free column between them.
    for layer in 0..rows.len() {
        let mut row: Vec<usize> = (0..n).filter(|&v| boxes[v].layer == layer).collect();
        row.sort_by_key(|&v| (boxes[v].x, v));
        for k in 1..row.len() {
            let prev = &boxes[row[k - 1]];
            let min = prev.x + prev.w + 1;
            if boxes[row[k]].x < min {
                boxes[row[k]].x = min;
            }
        }
    }
    let to_cell = |x: f64, y: f64| -> (f64, f64) {
        // dagre's layer k has its centre at k * (1 + gap) + 0.5; a cell row is 1 high.
        (x - min_x, y - rows.first().copied().unwrap_or(0.0) + 0.5)
    };
    // Ports: a node's arcs leave (enter) its box at distinct columns, ordered by where the
    // arc goes next, so parallel arcs stay apart.
    let mut routes: Vec<Vec<(f64, f64)>> = edges
        .iter()
        .map(|&(a, b)| {
            let pts = g
                .edge(&a.to_string(), &b.to_string(), None)
                .map(|e| e.points.clone())
                .unwrap_or_default();
            // The first and last points are where dagre's line meets the boxes; the ports
            // replace them.
            let inner = if pts.len() > 2 {
                &pts[1..pts.len() - 1]
            } else {
                &[][..]
            };
            inner.iter().map(|p| to_cell(p.x, p.y)).collect()
        })
        .collect();
    let port_columns = |v: usize, arcs: Vec<(usize, f64)>| -> Vec<(usize, f64)> {
        let b = &boxes[v];
        let mut arcs = arcs;
        arcs.sort_by(|p, q| p.1.total_cmp(&q.1).then(p.0.cmp(&q.0)));
        let m = arcs.len();
        arcs.iter()
            .enumerate()
            .map(|(k, &(e, _))| {
                // Spread the ports over the label (inside the brackets).
                let inner = (b.w - 2).max(1) as f64;
                let col = b.x as f64 + 1.0 + ((k as f64 + 0.5) * inner / m as f64).floor();
                (e, col.min((b.x + b.w - 2) as f64) + 0.5)
            })
            .collect()
    };
    let mut out_port = vec![0.0; edges.len()];
    let mut in_port = vec![0.0; edges.len()];
    for v in 0..n {
        let next = |e: usize, first: bool| -> f64 {
            let (a, b) = edges[e];
            let r = &routes[e];
            let other = if first { b } else { a };
            let pick = if first { r.first() } else { r.last() };
            pick.map_or_else(
                || boxes[other].x as f64 + boxes[other].w as f64 / 2.0,
                |p| p.0,
            )
        };
        let outs: Vec<(usize, f64)> = (0..edges.len())
            .filter(|&e| edges[e].0 == v)
            .map(|e| (e, next(e, true)))
            .collect();
        for (e, x) in port_columns(v, outs) {
            out_port[e] = x;
        }
        let ins: Vec<(usize, f64)> = (0..edges.len())
            .filter(|&e| edges[e].1 == v)
            .map(|e| (e, next(e, false)))
            .collect();
        for (e, x) in port_columns(v, ins) {
            in_port[e] = x;
        }
    }
    let arcs: Vec<ArcRoute> = edges
        .iter()
        .enumerate()
        .map(|(e, &(a, b))| {
            let mut points = vec![(out_port[e], (boxes[a].y + 1) as f64)];
            points.append(&mut routes[e]);
            points.push((in_port[e], boxes[b].y as f64));
            ArcRoute {
                from: a,
                to: b,
                points,
            }
        })
        .collect();
    let width = boxes.iter().map(|b| b.x + b.w).max().unwrap_or(0);
    let width = arcs
        .iter()
        .flat_map(|a| a.points.iter())
        .map(|p| p.0.ceil() as usize + 1)
        .fold(width, usize::max);
    let height = boxes.iter().map(|b| b.y + 1).max().unwrap_or(0);
    Layout {
        labels,
        boxes,
        arcs,
        width,
        height,
    }
}

/// How a node is highlighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum NodeMark {
    /// Nothing special.
    #[default]
    Plain,
    /// In the target's Markov blanket.
    Blanket,
    /// The target.
    Target,
}

/// How an arc is highlighted; when arcs share a cell, the greatest mark paints it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum ArcMark {
    /// Nothing special.
    #[default]
    Plain,
    /// Both ends in the target's Markov blanket (or the target).
    Blanket,
    /// Forced by the expert.
    Forced,
    /// Forced by the expert although the data put it below the threshold.
    ForcedBelow,
    /// The truth has it the other way round.
    Reversed,
    /// Not in the truth (in either direction).
    Extra,
}

/// The highlights of a drawing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marks {
    /// Per node.
    pub nodes: Vec<NodeMark>,
    /// Per arc (absent: plain).
    pub arcs: BTreeMap<(usize, usize), ArcMark>,
    /// Arcs of the truth the DAG lacks in both directions (they are not drawn).
    pub missing: Vec<(usize, usize)>,
}

/// What the highlights are computed from.
#[derive(Debug, Clone, Copy, Default)]
pub struct Highlight<'a> {
    /// The evaluation target: it and its Markov blanket are marked.
    pub target: Option<usize>,
    /// Arcs the expert forced.
    pub forced: &'a [(usize, usize)],
    /// Of the forced arcs, those below the threshold.
    pub below: &'a [(usize, usize)],
    /// The ground truth over the same nodes.
    pub truth: Option<&'a Dag>,
}

impl Marks {
    /// The marks of `dag` under `h`; an arc gets the strongest mark that applies.
    pub fn new(dag: &Dag, h: &Highlight) -> Marks {
        let n = dag.n();
        let mut nodes = vec![NodeMark::Plain; n];
        let mut arcs = BTreeMap::new();
        if let Some(t) = h.target.filter(|&t| t < n) {
            let mb = dag.markov_blanket(t);
            for &v in &mb {
                nodes[v] = NodeMark::Blanket;
            }
            nodes[t] = NodeMark::Target;
            for (a, b) in dag.edges() {
                if nodes[a] != NodeMark::Plain && nodes[b] != NodeMark::Plain {
                    arcs.insert((a, b), ArcMark::Blanket);
                }
            }
        }
        let mut raise = |arc: (usize, usize), m: ArcMark| {
            let e = arcs.entry(arc).or_insert(m);
            *e = (*e).max(m);
        };
        for &arc in h.forced {
            if dag.has_edge(arc.0, arc.1) {
                let below = h.below.contains(&arc);
                raise(
                    arc,
                    if below {
                        ArcMark::ForcedBelow
                    } else {
                        ArcMark::Forced
                    },
                );
            }
        }
        let mut missing = Vec::new();
        if let Some(t) = h.truth.filter(|t| t.n() == n) {
            for (a, b) in dag.edges() {
                if t.has_edge(b, a) {
                    raise((a, b), ArcMark::Reversed);
                } else if !t.has_edge(a, b) {
                    raise((a, b), ArcMark::Extra);
                }
            }
            missing = t
                .edges()
                .into_iter()
                .filter(|&(a, b)| !dag.adjacent(a, b))
                .collect();
        }
        Marks {
            nodes,
            arcs,
            missing,
        }
    }

    /// The mark of arc `a → b`.
    pub fn arc(&self, a: usize, b: usize) -> ArcMark {
        self.arcs.get(&(a, b)).copied().unwrap_or_default()
    }

    /// The mark of node `v`.
    pub fn node(&self, v: usize) -> NodeMark {
        self.nodes.get(v).copied().unwrap_or_default()
    }
}

/// What painted a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Paint {
    /// Nothing.
    Blank,
    /// Node `v`'s box.
    Node(usize, NodeMark),
    /// An arc line or arrowhead (the strongest mark among the arcs through the cell).
    Arc(ArcMark),
}

/// One character cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell {
    /// The character.
    pub ch: char,
    /// What painted it.
    pub paint: Paint,
}

/// A painted drawing: `height` rows of `width` cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major cells.
    pub cells: Vec<Cell>,
}

/// The arrowhead at the end of every arc.
pub const ARROW: char = '▼';

impl Canvas {
    /// Row `y`.
    pub fn row(&self, y: usize) -> &[Cell] {
        &self.cells[y * self.width..(y + 1) * self.width]
    }

    /// The drawing as plain text, trailing blanks trimmed.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for y in 0..self.height {
            let line: String = self.row(y).iter().map(|c| c.ch).collect();
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out
    }
}

/// Braille dot bit of the dot at (`dx`, `dy`) inside a cell (2 wide, 4 high).
fn braille_bit(dx: usize, dy: usize) -> u8 {
    const BITS: [[u8; 4]; 2] = [[0x01, 0x02, 0x04, 0x40], [0x08, 0x10, 0x20, 0x80]];
    BITS[dx][dy]
}

/// Paints `layout` with `marks`.
pub fn paint(layout: &Layout, marks: &Marks) -> Canvas {
    let (w, h) = (layout.width.max(1), layout.height.max(1));
    let mut dots = vec![0u8; w * h];
    let mut mark: Vec<Option<ArcMark>> = vec![None; w * h];
    let mut node_at: Vec<Option<usize>> = vec![None; w * h];
    for (v, b) in layout.boxes.iter().enumerate() {
        for x in b.x..(b.x + b.w).min(w) {
            node_at[b.y * w + x] = Some(v);
        }
    }
    for arc in &layout.arcs {
        let m = marks.arc(arc.from, arc.to);
        // In dot space a cell is 2 dots wide and 4 high.
        let dot = |p: (f64, f64)| ((p.0 * 2.0).floor() as i64, (p.1 * 4.0).floor() as i64);
        for seg in arc.points.windows(2) {
            let (x0, y0) = dot(seg[0]);
            let (x1, y1) = dot(seg[1]);
            let steps = (x1 - x0).abs().max((y1 - y0).abs()).max(1);
            for s in 0..=steps {
                let x = x0 + (x1 - x0) * s / steps;
                let y = y0 + (y1 - y0) * s / steps;
                let (cx, cy) = (x.div_euclid(2), y.div_euclid(4));
                if cx < 0 || cy < 0 || cx as usize >= w || cy as usize >= h {
                    continue;
                }
                let i = cy as usize * w + cx as usize;
                if node_at[i].is_some() {
                    continue;
                }
                dots[i] |= braille_bit(x.rem_euclid(2) as usize, y.rem_euclid(4) as usize);
                mark[i] = Some(mark[i].map_or(m, |o| o.max(m)));
            }
        }
    }
    let mut cells: Vec<Cell> = (0..w * h)
        .map(|i| match (node_at[i], mark[i]) {
            (Some(_), _) => Cell {
                ch: ' ',
                paint: Paint::Blank,
            },
            (None, Some(m)) if dots[i] != 0 => Cell {
                ch: char::from_u32(0x2800 + dots[i] as u32).unwrap_or(' '),
                paint: Paint::Arc(m),
            },
            _ => Cell {
                ch: ' ',
                paint: Paint::Blank,
            },
        })
        .collect();
    // Arrowheads just above the child's box, at the arc's port.
    for arc in &layout.arcs {
        let (x, y) = arc.points.last().copied().unwrap_or((0.0, 0.0));
        let (cx, cy) = (x.floor() as usize, (y as usize).wrapping_sub(1));
        if cy < h && cx < w && node_at[cy * w + cx].is_none() {
            let m = marks.arc(arc.from, arc.to);
            let c = &mut cells[cy * w + cx];
            let m = match c.paint {
                Paint::Arc(o) if c.ch == ARROW => o.max(m),
                _ => m,
            };
            *c = Cell {
                ch: ARROW,
                paint: Paint::Arc(m),
            };
        }
    }
    for (v, b) in layout.boxes.iter().enumerate() {
        let label = format!("[{}]", layout.labels[v]);
        for (k, ch) in label.chars().enumerate() {
            if b.x + k < w {
                cells[b.y * w + b.x + k] = Cell {
                    ch,
                    paint: Paint::Node(v, marks.node(v)),
                };
            }
        }
    }
    Canvas {
        width: w,
        height: h,
        cells,
    }
}

/// The drawing of `dag` as text, with a legend of the highlights that apply: what
/// `bnlab show` prints. Highlighted arcs and nodes are listed under the drawing, since plain
/// text has no colours.
pub fn to_text(dag: &Dag, names: &[String], marks: &Marks) -> String {
    let lay = layout(dag, names);
    let mut out = paint(&lay, marks).to_text();
    let name = |v: usize| lay.labels[v].as_str();
    let list = |m: ArcMark| -> Vec<String> {
        marks
            .arcs
            .iter()
            .filter(|(_, x)| **x == m)
            .map(|(&(a, b), _)| format!("{} -> {}", name(a), name(b)))
            .collect()
    };
    let mut legend: Vec<(String, Vec<String>)> = Vec::new();
    if let Some(t) = marks.nodes.iter().position(|m| *m == NodeMark::Target) {
        let mb: Vec<String> = (0..lay.labels.len())
            .filter(|&v| marks.node(v) == NodeMark::Blanket)
            .map(|v| name(v).to_string())
            .collect();
        legend.push((format!("Markov blanket of {}", name(t)), mb));
    }
    for (m, what) in [
        (ArcMark::Forced, "forced"),
        (ArcMark::ForcedBelow, "forced below the threshold"),
        (ArcMark::Reversed, "reversed vs the truth"),
        (ArcMark::Extra, "extra vs the truth"),
    ] {
        let l = list(m);
        if !l.is_empty() {
            legend.push((what.to_string(), l));
        }
    }
    if !marks.missing.is_empty() {
        legend.push((
            "missing vs the truth (not drawn)".into(),
            marks
                .missing
                .iter()
                .map(|&(a, b)| format!("{} -> {}", name(a), name(b)))
                .collect(),
        ));
    }
    for (what, items) in legend {
        out.push_str(&format!("{what}: {}\n", items.join(", ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("N{i}")).collect()
    }

    #[test]
    fn a_chain_is_one_column_of_layers_with_arrows() {
        let d = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let lay = layout(&d, &names(3));
        assert_eq!(
            lay.boxes.iter().map(|b| b.layer).collect::<Vec<_>>(),
            vec![0, 1, 2]
        );
        let text = paint(&lay, &Marks::default()).to_text();
        assert_eq!(text.matches(ARROW).count(), 2, "{text}");
        for v in 0..3 {
            assert!(text.contains(&format!("[N{v}]")), "{text}");
        }
    }

    use proptest::prelude::*;

    /// A random DAG over `n` nodes (arcs from lower to higher index, then the indices
    /// shuffled by `perm`) with names of random lengths.
    fn arb_dag() -> impl Strategy<Value = (Dag, Vec<String>)> {
        (2usize..14).prop_flat_map(|n| {
            (
                proptest::collection::vec(proptest::bool::weighted(0.25), n * (n - 1) / 2),
                proptest::collection::vec(1usize..12, n),
                Just(n),
            )
                .prop_map(|(bits, lens, n)| {
                    let mut edges = Vec::new();
                    let mut k = 0;
                    for a in 0..n {
                        for b in a + 1..n {
                            if bits[k] {
                                // Reverse some index pairs so arcs do not all point "right".
                                edges.push(if (a + b) % 3 == 0 { (b, a) } else { (a, b) });
                            }
                            k += 1;
                        }
                    }
                    // (b, a) with a < b can close cycles only through other reversed arcs;
                    // keep those that fit.
                    let mut d = Dag::new(n);
                    for (a, b) in edges {
                        let _ = d.try_add_edge(a, b);
                    }
                    let names = (0..n)
                        .map(|v| format!("{v}{}", "x".repeat(lens[v])))
                        .collect();
                    (d, names)
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn every_arc_is_drawn_boxes_do_not_overlap_and_layers_follow_the_arcs(
            (d, names) in arb_dag()
        ) {
            let lay = layout(&d, &names);
            let canvas = paint(&lay, &Marks::default());
            let text = canvas.to_text();
            // Boxes: one per node, the label's width, disjoint (a free column between).
            for (v, b) in lay.boxes.iter().enumerate() {
                prop_assert_eq!(b.w, names[v].chars().count() + 2);
                let label = format!("[{}]", names[v]);
                prop_assert!(text.contains(&label), "{} missing", label);
                for (u, c) in lay.boxes.iter().enumerate().take(v) {
                    if b.y == c.y {
                        prop_assert!(b.x + b.w < c.x || c.x + c.w < b.x,
                            "boxes {} and {} overlap: {:?} {:?}", u, v, c, b);
                    }
                }
            }
            // Arcs: every arc has a route from under its parent's box to above its child's,
            // ending in an arrowhead, and goes down the layers.
            prop_assert_eq!(lay.arcs.len(), d.edge_count());
            for arc in &lay.arcs {
                prop_assert!(d.has_edge(arc.from, arc.to));
                let (a, b) = (&lay.boxes[arc.from], &lay.boxes[arc.to]);
                prop_assert!(a.layer < b.layer, "{} -> {} goes up", arc.from, arc.to);
                let (x0, y0) = arc.points[0];
                let (x1, y1) = *arc.points.last().unwrap();
                prop_assert_eq!(y0, (a.y + 1) as f64);
                prop_assert!(x0 >= a.x as f64 && x0 < (a.x + a.w) as f64);
                prop_assert_eq!(y1, b.y as f64);
                prop_assert!(x1 >= b.x as f64 && x1 < (b.x + b.w) as f64);
                let cell = canvas.row(b.y - 1)[x1.floor() as usize];
                prop_assert_eq!(cell.ch, ARROW);
            }
            // The drawing is a function of the DAG.
            prop_assert_eq!(layout(&d, &names), lay);
        }
    }

    #[test]
    fn marks_follow_the_blanket_forcing_and_truth() {
        // 0 -> 2 <- 1, 2 -> 3; truth: 0 -> 2, 2 -> 1, 3 -> 4? no: 4 isolated; truth has 4 -> 3.
        let d = Dag::from_edges(5, &[(0, 2), (1, 2), (2, 3)]).unwrap();
        let t = Dag::from_edges(5, &[(0, 2), (2, 1), (4, 3)]).unwrap();
        let h = Highlight {
            target: Some(2),
            forced: &[(0, 2), (2, 3)],
            below: &[(2, 3)],
            truth: Some(&t),
        };
        let m = Marks::new(&d, &h);
        assert_eq!(m.node(2), NodeMark::Target);
        assert_eq!(m.node(0), NodeMark::Blanket);
        assert_eq!(m.node(3), NodeMark::Blanket);
        assert_eq!(m.node(4), NodeMark::Plain);
        assert_eq!(m.arc(0, 2), ArcMark::Forced);
        assert_eq!(m.arc(1, 2), ArcMark::Reversed);
        assert_eq!(m.arc(2, 3), ArcMark::Extra, "extra beats forced-below");
        assert_eq!(m.missing, vec![(4, 3)]);
        let text = to_text(&d, &names(5), &m);
        assert!(
            text.contains("Markov blanket of N2: N0, N1, N3\n"),
            "{text}"
        );
        assert!(text.contains("forced: N0 -> N2\n"), "{text}");
        assert!(
            text.contains("missing vs the truth (not drawn): N4 -> N3\n"),
            "{text}"
        );
    }
}
