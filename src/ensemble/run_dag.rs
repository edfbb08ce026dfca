//! Finished runs held compactly: a run's DAG as its sorted arc list, packed into `u16` pairs
//! (4 bytes per arc) while the run's subset has at most 65 536 nodes.
//!
//! A [`Dag`] holds two lists per node (parents and children, 48 bytes of headers per node
//! before any arc); an ensemble of a million runs on 37 nodes held 1.8 GB of empty list
//! headers. A finished run only needs its arcs back, so it keeps those.

use crate::network::dag::Dag;

/// A finished run's DAG: its node count and sorted arcs (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDag {
    n: u32,
    arcs: Arcs,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Arcs {
    U16(Box<[[u16; 2]]>),
    U32(Box<[[u32; 2]]>),
}

impl RunDag {
    /// Packs the arcs of `dag`.
    pub fn from_dag(dag: &Dag) -> Self {
        let edges = dag.edges();
        let arcs = if dag.n() <= 1 << 16 {
            Arcs::U16(edges.iter().map(|&(a, b)| [a as u16, b as u16]).collect())
        } else {
            Arcs::U32(edges.iter().map(|&(a, b)| [a as u32, b as u32]).collect())
        };
        RunDag {
            n: dag.n() as u32,
            arcs,
        }
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.n as usize
    }

    /// The arcs, sorted (as [`Dag::edges`] gives them).
    pub fn edges(&self) -> Vec<(usize, usize)> {
        match &self.arcs {
            Arcs::U16(v) => v.iter().map(|&[a, b]| (a as usize, b as usize)).collect(),
            Arcs::U32(v) => v.iter().map(|&[a, b]| (a as usize, b as usize)).collect(),
        }
    }

    /// Number of arcs.
    pub fn edge_count(&self) -> usize {
        match &self.arcs {
            Arcs::U16(v) => v.len(),
            Arcs::U32(v) => v.len(),
        }
    }

    /// The DAG back (equal to the one packed: a [`Dag`] keeps its lists sorted).
    pub fn to_dag(&self) -> Dag {
        // The arcs came from a DAG, so they close no cycle; the fallback is never taken.
        Dag::from_edges(self.n(), &self.edges()).unwrap_or_else(|_| Dag::new(self.n()))
    }

    /// Bytes held on the heap (the arcs).
    pub fn heap_bytes(&self) -> usize {
        match &self.arcs {
            Arcs::U16(v) => std::mem::size_of_val(&v[..]),
            Arcs::U32(v) => std::mem::size_of_val(&v[..]),
        }
    }
}

impl From<Dag> for RunDag {
    fn from(dag: Dag) -> Self {
        RunDag::from_dag(&dag)
    }
}

impl From<&Dag> for RunDag {
    fn from(dag: &Dag) -> Self {
        RunDag::from_dag(dag)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packs_and_unpacks_the_same_dag_in_four_bytes_per_arc() {
        let d = Dag::from_edges(5, &[(3, 1), (0, 1), (1, 4), (0, 2)]).unwrap();
        let p = RunDag::from_dag(&d);
        assert_eq!(p.edges(), vec![(0, 1), (0, 2), (1, 4), (3, 1)]);
        assert_eq!(p.to_dag(), d);
        assert_eq!(p.n(), 5);
        assert_eq!(p.heap_bytes(), 16);
        assert_eq!(p.edge_count(), 4);
        let wide = Dag::from_edges(70_000, &[(69_999, 0)]).unwrap();
        let p = RunDag::from_dag(&wide);
        assert_eq!(p.edges(), vec![(69_999, 0)]);
        assert_eq!(p.heap_bytes(), 8);
    }
}
