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

/// How much room a layout leaves: rows between two layers (for the arcs) and columns
/// between two boxes of a layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Spacing {
    /// Rows between two layers.
    pub rank_gap: usize,
    /// Columns between two boxes of a layer.
    pub node_gap: usize,
}

impl Spacing {
    /// The default: three rows between layers, two columns between boxes.
    pub const NORMAL: Spacing = Spacing {
        rank_gap: 3,
        node_gap: 2,
    };
    /// The compact zoom level: two rows between layers, one column between boxes (the TUI
    /// also cuts the labels, [`short_labels`]).
    pub const COMPACT: Spacing = Spacing {
        rank_gap: 2,
        node_gap: 1,
    };
}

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

/// The most nodes the layered drawing takes. dagre's crossing reduction recurses once per
/// node of a path (a 25 000-node chain overflows an 8 MiB stack) and its time grows faster
/// than the graph (a 500-node, 1 000-arc graph takes seconds), so larger graphs are listed
/// instead ([`fits`], [`list_layout`], [`list_text`]).
pub const LAYOUT_MAX_NODES: usize = 500;

/// The most arcs the layered drawing takes (see [`LAYOUT_MAX_NODES`]).
pub const LAYOUT_MAX_ARCS: usize = 1000;

/// Whether `dag` is small enough for the layered drawing ([`LAYOUT_MAX_NODES`],
/// [`LAYOUT_MAX_ARCS`]).
pub fn fits(dag: &Dag) -> bool {
    dag.n() <= LAYOUT_MAX_NODES && dag.edge_count() <= LAYOUT_MAX_ARCS
}

/// Why `dag` is listed instead of drawn (when it does not [`fits`]).
pub fn too_big_message(dag: &Dag) -> String {
    format!(
        "{} nodes and {} arcs: more than the drawing takes ({LAYOUT_MAX_NODES} nodes, \
         {LAYOUT_MAX_ARCS} arcs), so the nodes are listed in topological order with their parents",
        dag.n(),
        dag.edge_count()
    )
}

/// One list line per node: `name <- parent, parent` (`name` alone for a root).
fn list_line(dag: &Dag, labels: &[String], v: usize) -> String {
    let ps = dag.parents(v);
    if ps.is_empty() {
        labels[v].clone()
    } else {
        let ps: Vec<&str> = ps.iter().map(|&p| labels[p].as_str()).collect();
        format!("{} <- {}", labels[v], ps.join(", "))
    }
}

fn labels_of(dag: &Dag, names: &[String]) -> Vec<String> {
    (0..dag.n())
        .map(|v| names.get(v).cloned().unwrap_or_else(|| v.to_string()))
        .collect()
}

/// The list view of a graph too large to draw: one row per node in topological order, each
/// box labelled `name <- parents`, no arcs (what the TUI's DAG pane shows; ↑↓ step through
/// the rows).
pub fn list_layout(dag: &Dag, names: &[String]) -> Layout {
    let labels = labels_of(dag, names);
    let order = dag.topological_order();
    let mut boxes = vec![
        NodeBox {
            x: 0,
            y: 0,
            w: 0,
            layer: 0
        };
        dag.n()
    ];
    let mut shown = labels.clone();
    for (row, &v) in order.iter().enumerate() {
        shown[v] = list_line(dag, &labels, v);
        boxes[v] = NodeBox {
            x: 0,
            y: row,
            w: shown[v].chars().count() + 2,
            layer: row,
        };
    }
    Layout {
        width: boxes.iter().map(|b| b.w).max().unwrap_or(0),
        height: dag.n(),
        labels: shown,
        boxes,
        arcs: Vec::new(),
    }
}

/// The list view of `dag` as text (see [`list_layout`]), with the highlighted nodes tagged:
/// `(target)`, `(blanket)`.
pub fn list_text(dag: &Dag, names: &[String], marks: &Marks) -> String {
    let labels = labels_of(dag, names);
    let mut out = String::new();
    for v in dag.topological_order() {
        out.push_str(&list_line(dag, &labels, v));
        match marks.node(v) {
            NodeMark::Target => out.push_str("  (target)"),
            NodeMark::Blanket => out.push_str("  (blanket)"),
            NodeMark::Plain => {}
        }
        out.push('\n');
    }
    out
}

/// Lays out `dag` with node labels `names` (one per node), with [`Spacing::NORMAL`].
pub fn layout(dag: &Dag, names: &[String]) -> Layout {
    layout_with(dag, names, Spacing::NORMAL)
}

/// Lays out `dag` with node labels `names` (one per node) and the given spacing; a graph that
/// does not [`fits`] gets the [`list_layout`] instead (never a stack overflow).
#[expect(
    clippy::too_many_lines,
    reason = "the dagre layout, the snapping of boxes to cells and the arc ports (commented below) share one coordinate table"
)]
pub fn layout_with(dag: &Dag, names: &[String], spacing: Spacing) -> Layout {
    if !fits(dag) {
        return list_layout(dag, names);
    }
    let rank_gap = spacing.rank_gap.max(1) as f64;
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
            nodesep: spacing.node_gap.max(1) as f64,
            edgesep: 1.0,
            ranksep: rank_gap,
            ..LayoutOptions::default()
        }),
    );
    // Boxes: dagre gives centres; layers are the distinct rows (y) of the centres.
    #[expect(
        clippy::expect_used,
        reason = "every node was added to the dagre graph above"
    )]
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
                y: layer * (rank_gap as usize + 1),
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
    /// An arc of the reference the DAG lacks in both directions: drawn dashed, as in the
    /// reference, ending in [`ARROW_MISSING`].
    Missing,
    /// The reference has it the other way round (its arrowhead is [`ARROW_REVERSED`]).
    Reversed,
    /// Not in the reference (in either direction).
    Extra,
    /// Forced by the expert (shown as forced whatever the reference says).
    Forced,
    /// Forced by the expert although the data put it below the threshold.
    ForcedBelow,
}

/// The highlights of a drawing.
///
/// `arcs` holds the mark each drawn arc is painted with: a forced arc is painted as forced
/// even when it also differs from the reference. The lists count every arc of each kind
/// whatever it is painted with, so a legend built from them (`forced`, `extra`, ...) misses
/// none: `missing.len() + extra.len() + reversed.len()` is the SHD against the reference
/// over the nodes it covers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marks {
    /// Per node.
    pub nodes: Vec<NodeMark>,
    /// Per drawn arc (absent: plain): the DAG's arcs and the missing arcs that are drawn.
    pub arcs: BTreeMap<(usize, usize), ArcMark>,
    /// Whether a reference was compared with.
    pub compared: bool,
    /// Arcs of the reference the DAG lacks in both directions, as in the reference, sorted.
    pub missing: Vec<(usize, usize)>,
    /// Of `missing`, those not drawn: added to the drawing they would close a cycle.
    pub hidden: Vec<(usize, usize)>,
    /// Arcs of the DAG the reference lacks in both directions, sorted.
    pub extra: Vec<(usize, usize)>,
    /// Arcs of the DAG the reference has the other way round, as in the DAG, sorted.
    pub reversed: Vec<(usize, usize)>,
    /// Forced arcs of the DAG, sorted.
    pub forced: Vec<(usize, usize)>,
    /// Of `forced`, those below the threshold.
    pub forced_below: Vec<(usize, usize)>,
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
    /// The network to compare with (the ground truth, an expert's network, another DAG),
    /// over the same nodes.
    pub reference: Option<&'a Dag>,
    /// Which nodes the reference has (`None`: all of them); an arc touching a node it lacks
    /// is not compared.
    pub covered: Option<&'a [bool]>,
}

impl Marks {
    /// The marks of `dag` under `h`. An arc's mark is, from weakest to strongest: plain,
    /// in the target's blanket, its comparison with the reference (reversed, extra), forced
    /// (below the threshold or not).
    pub fn new(dag: &Dag, h: &Highlight) -> Marks {
        let n = dag.n();
        let mut m = Marks {
            nodes: vec![NodeMark::Plain; n],
            ..Marks::default()
        };
        if let Some(t) = h.target.filter(|&t| t < n) {
            for v in dag.markov_blanket(t) {
                m.nodes[v] = NodeMark::Blanket;
            }
            m.nodes[t] = NodeMark::Target;
            for (a, b) in dag.edges() {
                if m.nodes[a] != NodeMark::Plain && m.nodes[b] != NodeMark::Plain {
                    m.arcs.insert((a, b), ArcMark::Blanket);
                }
            }
        }
        if let Some(r) = h.reference.filter(|r| r.n() == n) {
            m.compared = true;
            let covered = |v: usize| h.covered.is_none_or(|c| c.get(v).copied().unwrap_or(false));
            for (a, b) in dag.edges() {
                if !(covered(a) && covered(b)) {
                    continue;
                }
                if r.has_edge(b, a) {
                    m.reversed.push((a, b));
                    m.arcs.insert((a, b), ArcMark::Reversed);
                } else if !r.has_edge(a, b) {
                    m.extra.push((a, b));
                    m.arcs.insert((a, b), ArcMark::Extra);
                }
            }
            m.missing = r
                .edges()
                .into_iter()
                .filter(|&(a, b)| !dag.adjacent(a, b))
                .collect();
            // Missing arcs are drawn where they keep the drawing a DAG (the layout needs one).
            let mut drawn = dag.clone();
            for &(a, b) in &m.missing {
                if drawn.try_add_edge(a, b).is_ok() {
                    m.arcs.insert((a, b), ArcMark::Missing);
                } else {
                    m.hidden.push((a, b));
                }
            }
        }
        for &arc in h.forced {
            if dag.has_edge(arc.0, arc.1) {
                let below = h.below.contains(&arc);
                m.forced.push(arc);
                if below {
                    m.forced_below.push(arc);
                }
                m.arcs.insert(
                    arc,
                    if below {
                        ArcMark::ForcedBelow
                    } else {
                        ArcMark::Forced
                    },
                );
            }
        }
        m.forced.sort_unstable();
        m.forced.dedup();
        m.forced_below.sort_unstable();
        m.forced_below.dedup();
        m
    }

    /// The mark of arc `a → b`.
    pub fn arc(&self, a: usize, b: usize) -> ArcMark {
        self.arcs.get(&(a, b)).copied().unwrap_or_default()
    }

    /// The mark of node `v`.
    pub fn node(&self, v: usize) -> NodeMark {
        self.nodes.get(v).copied().unwrap_or_default()
    }

    /// The SHD against the reference (missing + extra + reversed), when one was compared.
    pub fn shd(&self) -> Option<usize> {
        self.compared
            .then(|| self.missing.len() + self.extra.len() + self.reversed.len())
    }

    /// The graph the drawing shows: `dag` and the missing arcs that are drawn.
    pub fn drawn_graph(&self, dag: &Dag) -> Dag {
        let mut g = dag.clone();
        for (&(a, b), &m) in &self.arcs {
            if m == ArcMark::Missing {
                // `new` drew only missing arcs that keep the whole drawing acyclic, so each
                // of them can be added, in any order.
                let _ = g.try_add_edge(a, b);
            }
        }
        g
    }

    /// The marks of the subgraph induced by `nodes`, renumbered `0..nodes.len()` in the given
    /// order (as [`Dag::induced`]); arcs with an end outside `nodes` are dropped.
    pub fn induced(&self, nodes: &[usize]) -> Marks {
        let pos = |v: usize| nodes.iter().position(|&x| x == v);
        let arc = |&(a, b): &(usize, usize)| Some((pos(a)?, pos(b)?));
        let list = |v: &[(usize, usize)]| -> Vec<(usize, usize)> {
            let mut out: Vec<_> = v.iter().filter_map(arc).collect();
            out.sort_unstable();
            out
        };
        Marks {
            nodes: nodes.iter().map(|&v| self.node(v)).collect(),
            arcs: self
                .arcs
                .iter()
                .filter_map(|(k, &m)| Some((arc(k)?, m)))
                .collect(),
            compared: self.compared,
            missing: list(&self.missing),
            hidden: list(&self.hidden),
            extra: list(&self.extra),
            reversed: list(&self.reversed),
            forced: list(&self.forced),
            forced_below: list(&self.forced_below),
        }
    }
}

/// Labels of at most `max` characters (at least 2) for `names`: a name that is longer is
/// cut and ends in `~`; where two cut labels would be equal, both are cut longer, until
/// every label is unique (distinct names give distinct labels).
pub fn short_labels(names: &[String], max: usize) -> Vec<String> {
    let max = max.max(2);
    let chars: Vec<Vec<char>> = names.iter().map(|n| n.chars().collect()).collect();
    let mut len: Vec<usize> = vec![max; names.len()];
    let label = |v: usize, len: usize| -> String {
        if chars[v].len() <= len {
            names[v].clone()
        } else {
            let mut s: String = chars[v][..len - 1].iter().collect();
            s.push('~');
            s
        }
    };
    loop {
        let labels: Vec<String> = (0..names.len()).map(|v| label(v, len[v])).collect();
        let mut seen: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (v, l) in labels.iter().enumerate() {
            seen.entry(l.as_str()).or_default().push(v);
        }
        let mut grew = false;
        for group in seen.values().filter(|g| g.len() > 1) {
            for &v in group {
                if chars[v].len() > len[v] {
                    len[v] += 1;
                    grew = true;
                }
            }
        }
        if !grew {
            return labels;
        }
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

/// The arrowhead at the end of an arc.
pub const ARROW: char = '▼';
/// The arrowhead of a missing arc (in the reference, not in the DAG; its line is dashed).
pub const ARROW_MISSING: char = '▽';
/// The arrowhead of a reversed arc (the reference has it the other way round).
pub const ARROW_REVERSED: char = '◆';

/// The arrowhead of an arc with mark `m`.
pub fn arrowhead(m: ArcMark) -> char {
    match m {
        ArcMark::Missing => ARROW_MISSING,
        ArcMark::Reversed => ARROW_REVERSED,
        _ => ARROW,
    }
}

fn is_arrowhead(c: char) -> bool {
    matches!(c, ARROW | ARROW_MISSING | ARROW_REVERSED)
}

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
                // Missing arcs are dashed: two dots drawn, two left out.
                if m == ArcMark::Missing && (s / 2) % 2 == 1 {
                    continue;
                }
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
                Paint::Arc(o) if is_arrowhead(c.ch) => o.max(m),
                _ => m,
            };
            *c = Cell {
                ch: arrowhead(m),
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

/// The drawing of `dag` (with the missing arcs `marks` draws) as text, with a legend of the
/// highlights that apply: what `bnlab show` prints. Highlighted arcs and nodes are listed
/// under the drawing, since plain text has no colours; `vs` names the reference ("the
/// truth").
/// A graph that does not [`fits`] is listed ([`list_text`]) under the [`too_big_message`].
pub fn to_text(dag: &Dag, names: &[String], marks: &Marks, vs: &str) -> String {
    let drawn = marks.drawn_graph(dag);
    let labels = labels_of(dag, names);
    let mut out = if fits(&drawn) {
        paint(&layout(&drawn, names), marks).to_text()
    } else {
        format!(
            "{}:\n{}",
            too_big_message(&drawn),
            list_text(dag, names, marks)
        )
    };
    let name = |v: usize| labels[v].as_str();
    let arcs = |v: &[(usize, usize)], tag: &dyn Fn((usize, usize)) -> &'static str| {
        v.iter()
            .map(|&(a, b)| format!("{} -> {}{}", name(a), name(b), tag((a, b))))
            .collect::<Vec<_>>()
    };
    let none = |_| "";
    let mut legend: Vec<(String, Vec<String>)> = Vec::new();
    if let Some(t) = marks.nodes.iter().position(|m| *m == NodeMark::Target) {
        let mb: Vec<String> = (0..labels.len())
            .filter(|&v| marks.node(v) == NodeMark::Blanket)
            .map(|v| name(v).to_string())
            .collect();
        legend.push((format!("Markov blanket of {}", name(t)), mb));
    }
    let below = |arc| {
        if marks.forced_below.contains(&arc) {
            " (below the threshold)"
        } else {
            ""
        }
    };
    legend.push(("forced".into(), arcs(&marks.forced, &below)));
    if let Some(shd) = marks.shd() {
        legend.push((
            format!("vs {vs}"),
            vec![format!(
                "SHD {shd} (missing {}, extra {}, reversed {})",
                marks.missing.len(),
                marks.extra.len(),
                marks.reversed.len()
            )],
        ));
    }
    let forced = |arc| {
        if marks.forced.contains(&arc) {
            " (forced)"
        } else {
            ""
        }
    };
    legend.push((format!("extra vs {vs}"), arcs(&marks.extra, &forced)));
    legend.push((
        format!("reversed vs {vs} ({ARROW_REVERSED})"),
        arcs(&marks.reversed, &forced),
    ));
    let drawn: Vec<(usize, usize)> = marks
        .missing
        .iter()
        .copied()
        .filter(|a| !marks.hidden.contains(a))
        .collect();
    legend.push((
        format!("missing vs {vs} (dashed, {ARROW_MISSING})"),
        arcs(&drawn, &none),
    ));
    legend.push((
        format!("missing vs {vs}, not drawn (they would close a cycle)"),
        arcs(&marks.hidden, &none),
    ));
    for (what, items) in legend {
        if !items.is_empty() {
            out.push_str(&format!("{what}: {}\n", items.join(", ")));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain longer than the bound (25 000 nodes overflowed dagre's recursion on an
    /// 8 MiB stack) gets the list layout, even on a 2 MiB thread: one row per node in
    /// topological order, each labelled with its parent; no arcs.
    #[test]
    fn a_graph_too_large_gets_the_list_layout_without_overflowing() {
        let n = 25_000;
        let chain: Vec<(usize, usize)> = (1..n).map(|i| (i - 1, i)).collect();
        let dag = Dag::from_edges(n, &chain).unwrap();
        let names: Vec<String> = (0..n).map(|i| format!("n{i}")).collect();
        assert!(!fits(&dag));
        let lay = std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || layout_with(&dag, &names, Spacing::NORMAL))
            .unwrap()
            .join()
            .unwrap();
        assert!(lay.arcs.is_empty());
        assert_eq!(lay.height, n);
        for v in 0..n {
            assert_eq!(lay.boxes[v].y, v);
            assert_eq!(lay.boxes[v].layer, v);
        }
        assert_eq!(lay.labels[0], "n0");
        assert_eq!(lay.labels[7], "n7 <- n6");
        // The bound is on nodes and on arcs.
        let at = Dag::from_edges(LAYOUT_MAX_NODES, &[]).unwrap();
        assert!(fits(&at));
        assert!(!fits(&Dag::new(LAYOUT_MAX_NODES + 1)));
    }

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
        // DAG 0 -> 2 <- 1, 2 -> 3; truth 0 -> 2, 2 -> 1, 4 -> 3.
        let d = Dag::from_edges(5, &[(0, 2), (1, 2), (2, 3)]).unwrap();
        let t = Dag::from_edges(5, &[(0, 2), (2, 1), (4, 3)]).unwrap();
        let h = Highlight {
            target: Some(2),
            forced: &[(0, 2), (2, 3)],
            below: &[(2, 3)],
            reference: Some(&t),
            covered: None,
        };
        let m = Marks::new(&d, &h);
        assert_eq!(m.node(2), NodeMark::Target);
        assert_eq!(m.node(0), NodeMark::Blanket);
        assert_eq!(m.node(3), NodeMark::Blanket);
        assert_eq!(m.node(4), NodeMark::Plain);
        assert_eq!(m.arc(0, 2), ArcMark::Forced);
        assert_eq!(m.arc(1, 2), ArcMark::Reversed);
        // 2 -> 3 is forced below the threshold and not in the truth: it shows as forced,
        // and is still counted as extra.
        assert_eq!(m.arc(2, 3), ArcMark::ForcedBelow, "forced beats extra");
        assert_eq!(m.forced, vec![(0, 2), (2, 3)]);
        assert_eq!(m.forced_below, vec![(2, 3)]);
        assert_eq!(m.extra, vec![(2, 3)]);
        assert_eq!(m.reversed, vec![(1, 2)]);
        assert_eq!(m.missing, vec![(4, 3)]);
        assert_eq!(m.arc(4, 3), ArcMark::Missing, "drawn");
        assert!(m.hidden.is_empty());
        assert_eq!(m.shd(), Some(3));
        let text = to_text(&d, &names(5), &m, "the truth");
        assert!(
            text.contains("Markov blanket of N2: N0, N1, N3\n"),
            "{text}"
        );
        assert!(
            text.contains("forced: N0 -> N2, N2 -> N3 (below the threshold)\n"),
            "{text}"
        );
        assert!(
            text.contains("vs the truth: SHD 3 (missing 1, extra 1, reversed 1)\n"),
            "{text}"
        );
        assert!(
            text.contains("extra vs the truth: N2 -> N3 (forced)\n"),
            "{text}"
        );
        assert!(
            text.contains("missing vs the truth (dashed, ▽): N4 -> N3\n"),
            "{text}"
        );
        // The drawing: N4 is drawn above N3 with a missing arc's arrowhead, N1 -> N2 ends in
        // the reversed arrowhead, the two others in plain ones.
        let drawing: String = text.lines().take_while(|l| !l.contains(':')).collect();
        assert_eq!(drawing.matches(ARROW_MISSING).count(), 1, "{text}");
        assert_eq!(drawing.matches(ARROW_REVERSED).count(), 1, "{text}");
        assert_eq!(drawing.matches(ARROW).count(), 2, "{text}");
    }

    #[test]
    fn missing_arcs_that_would_close_a_cycle_are_listed_not_drawn() {
        // DAG 0 -> 1 -> 2; reference 2 -> 0 (0 and 2 not adjacent in the DAG: missing, but
        // drawing it would close a cycle) and 1 -> 3.
        let d = Dag::from_edges(4, &[(0, 1), (1, 2)]).unwrap();
        let r = Dag::from_edges(4, &[(2, 0), (1, 3)]).unwrap();
        let m = Marks::new(
            &d,
            &Highlight {
                reference: Some(&r),
                ..Highlight::default()
            },
        );
        assert_eq!(m.missing, vec![(1, 3), (2, 0)]);
        assert_eq!(m.hidden, vec![(2, 0)]);
        assert_eq!(m.extra, vec![(0, 1), (1, 2)]);
        let g = m.drawn_graph(&d);
        assert_eq!(g.edges(), vec![(0, 1), (1, 2), (1, 3)]);
        let text = to_text(&d, &names(4), &m, "B");
        assert!(
            text.contains("missing vs B, not drawn (they would close a cycle): N2 -> N0\n"),
            "{text}"
        );
        // The dashed line has gaps: fewer braille dots than the same arc drawn plain.
        let lay = layout(&g, &names(4));
        let dots = |marks: &Marks| -> u32 {
            paint(&lay, marks)
                .cells
                .iter()
                .filter(|c| {
                    c.paint == Paint::Arc(ArcMark::Missing) || c.paint == Paint::Arc(ArcMark::Plain)
                })
                .filter(|c| ('\u{2800}'..='\u{28ff}').contains(&c.ch))
                .map(|c| (c.ch as u32 - 0x2800).count_ones())
                .sum()
        };
        let mut plain = m.clone();
        plain.arcs.clear();
        assert!(dots(&m) < dots(&plain), "{} vs {}", dots(&m), dots(&plain));
    }

    #[test]
    fn arcs_touching_nodes_the_reference_lacks_are_not_compared() {
        // Node 2 is not in the reference: 1 -> 2 is neither extra nor missing.
        let d = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let r = Dag::from_edges(3, &[(1, 0)]).unwrap();
        let covered = [true, true, false];
        let m = Marks::new(
            &d,
            &Highlight {
                reference: Some(&r),
                covered: Some(&covered),
                ..Highlight::default()
            },
        );
        assert_eq!(m.reversed, vec![(0, 1)]);
        assert!(m.extra.is_empty() && m.missing.is_empty());
        assert_eq!(m.arc(1, 2), ArcMark::Plain);
        assert_eq!(m.shd(), Some(1));
    }

    #[test]
    fn induced_marks_keep_the_arcs_inside() {
        let d = Dag::from_edges(4, &[(0, 1), (1, 2), (2, 3)]).unwrap();
        let r = Dag::from_edges(4, &[(1, 0), (1, 2), (0, 3)]).unwrap();
        let m = Marks::new(
            &d,
            &Highlight {
                target: Some(1),
                forced: &[(1, 2)],
                reference: Some(&r),
                ..Highlight::default()
            },
        );
        // Nodes 2, 1, 0 (in that order): 1 -> 2 becomes 1 -> 0, 0 -> 1 becomes 2 -> 1.
        let local = m.induced(&[2, 1, 0]);
        assert_eq!(
            local.nodes,
            vec![NodeMark::Blanket, NodeMark::Target, NodeMark::Blanket]
        );
        assert_eq!(local.arc(1, 0), ArcMark::Forced);
        assert_eq!(local.arc(2, 1), ArcMark::Reversed);
        assert_eq!(local.reversed, vec![(2, 1)]);
        assert_eq!(local.forced, vec![(1, 0)]);
        assert!(local.missing.is_empty(), "0 -> 3 leaves the nodes");
        assert_eq!(
            local.extra,
            Vec::<(usize, usize)>::new(),
            "2 -> 3 leaves the nodes"
        );
    }

    #[test]
    fn short_labels_are_unique_and_cut() {
        let names: Vec<String> = ["MINVOL", "MINVOLSET", "VENTMACH", "VENTMASK", "HR", "HRBP"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let l = short_labels(&names, 6);
        assert_eq!(
            l,
            vec!["MINVOL", "MINVO~", "VENTMACH", "VENTMASK", "HR", "HRBP"]
        );
        let mut u = l.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), names.len());
    }

    #[test]
    fn the_compact_spacing_is_smaller() {
        let d = Dag::from_edges(5, &[(0, 1), (1, 2), (2, 3), (0, 4)]).unwrap();
        let normal = layout(&d, &names(5));
        let compact = layout_with(&d, &names(5), Spacing::COMPACT);
        assert_eq!(normal.height, 3 * 4 + 1, "4 layers");
        assert_eq!(compact.height, 3 * 3 + 1);
        assert!(compact.width <= normal.width);
        let text = paint(&compact, &Marks::default()).to_text();
        assert_eq!(text.matches(ARROW).count(), 4, "{text}");
    }
}
