//! Node specs: how each node of a mixed table becomes a discrete node (RON; ARCHITECTURE.md, "File formats").
//!
//! ```ron
//! [
//!     (name: "task", kind: Discrete),
//!     (name: "zern", kind: Continuous(columns: Prefix("zern."),
//!         reduce: Some(Pca(variance: 0.88)),
//!         discretize: Gmm(components: Auto(max: 6)), soft: Some(0.0))),
//!     (name: "size", kind: Continuous(columns: List(["size.0", "size.1"]),
//!         reduce: Some(Pca(components: 2, scale: true)),
//!         discretize: EqualWidth(bins: [3, 2]))),
//! ]
//! ```
//!
//! * `columns`: `Prefix("p")` (every numeric column whose name starts with `p`, ordered by the
//!   integer after the prefix when there is one, else by file order), `List([..])` (these
//!   columns, in this order) or `Auto` (the default: the `stem.k` group or the column named
//!   like the node).
//! * `reduce`: `None` or `Some(Pca(..))` with exactly one of `variance: f` (keep the fewest
//!   leading components whose share of the total variance reaches `f`, 0 < f ≤ 1) and
//!   `components: k`, plus `scale: bool` (divide each column by its standard deviation
//!   before the PCA; default `false`). Defaults to `None`.
//! * `discretize`: `EqualWidth(bins: [..])`, `EqualFrequency(bins: [..])` (bins per dimension
//!   after reduction; a single entry applies to every dimension; states are grid cells),
//!   `Manual(boundaries: [[..], ..])` (inner boundaries per dimension) or
//!   `Gmm(components: Fixed(k) | Auto(max: m))` (states are mixture components).
//! * `soft`: `None` (hard) or `Some(f)`, the spreading factor (see [`crate::prep::soft`]).
//!   Defaults to `None`.
//!
//! Unknown fields are errors; parse errors name the line and column.

use serde::{Deserialize, Serialize};

use crate::data::mixed::MixedTable;
use crate::error::Location;
use crate::{Error, Result};

/// One node of the prepared data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// The node name.
    pub name: String,
    /// How the node is built.
    pub kind: NodeKind,
}

/// Discrete (one label column) or continuous (numeric columns, discretized).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum NodeKind {
    /// The column named like the node; its states are its sorted distinct labels.
    Discrete,
    /// Numeric columns, optionally reduced, then discretized.
    Continuous {
        /// Which columns make up the node.
        #[serde(default)]
        columns: Columns,
        /// Optional dimension reduction.
        #[serde(default)]
        reduce: Option<Reduce>,
        /// How the (reduced) vectors become states.
        discretize: Discretize,
        /// Soft discretization factor (`None` = hard).
        #[serde(default)]
        soft: Option<f64>,
    },
}

/// Column selection of a continuous node.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Columns {
    /// The `stem.k` group named like the node, or the single column of that name.
    #[default]
    Auto,
    /// Every numeric column whose name starts with the prefix.
    Prefix(String),
    /// These columns, in this order.
    List(Vec<String>),
}

/// Dimension reduction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Reduce {
    /// Principal component analysis on the centred (optionally scaled) columns. Exactly one
    /// of `variance` and `components` must be given.
    Pca {
        /// Keep the fewest leading components explaining at least this share of the variance.
        #[serde(
            default,
            with = "plain_option",
            skip_serializing_if = "Option::is_none"
        )]
        variance: Option<f64>,
        /// Keep this many leading components.
        #[serde(
            default,
            with = "plain_option",
            skip_serializing_if = "Option::is_none"
        )]
        components: Option<usize>,
        /// Divide each column by its standard deviation first.
        #[serde(default, skip_serializing_if = "is_false")]
        scale: bool,
    },
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// Discretization of a (reduced) continuous block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Discretize {
    /// Equal-width bins per dimension over the training range; states are grid cells.
    EqualWidth {
        /// Bins per dimension (one entry applies to all).
        bins: Vec<usize>,
    },
    /// Equal-frequency (quantile) bins per dimension; states are grid cells.
    EqualFrequency {
        /// Bins per dimension (one entry applies to all).
        bins: Vec<usize>,
    },
    /// Given inner boundaries per dimension (`b` boundaries make `b + 1` bins).
    Manual {
        /// Increasing boundaries per dimension (one list applies to all).
        boundaries: Vec<Vec<f64>>,
    },
    /// A Gaussian mixture with full covariances; states are components.
    Gmm {
        /// The number of components.
        components: Components,
    },
}

/// Number of mixture components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Components {
    /// Exactly `k` components.
    Fixed(usize),
    /// Chosen by BIC among 1..=max.
    Auto {
        /// The largest number tried.
        max: usize,
    },
}

/// Serializes `Option<T>` fields as plain values (`variance: 0.88`, not `Some(0.88)`),
/// absent when `None`.
mod plain_option {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<T: Serialize, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => x.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        T::deserialize(d).map(Some)
    }
}

impl NodeSpec {
    /// A discrete node.
    pub fn discrete(name: impl Into<String>) -> NodeSpec {
        NodeSpec {
            name: name.into(),
            kind: NodeKind::Discrete,
        }
    }

    /// A continuous node without reduction or soft weights.
    pub fn continuous(
        name: impl Into<String>,
        columns: Columns,
        discretize: Discretize,
    ) -> NodeSpec {
        NodeSpec {
            name: name.into(),
            kind: NodeKind::Continuous {
                columns,
                reduce: None,
                discretize,
                soft: None,
            },
        }
    }

    /// Checks values that the syntax cannot (bins ≥ 1, PCA options, factors ≥ 0, ...).
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::bad_param(format!("node '{}': {m}", self.name)));
        let NodeKind::Continuous {
            columns,
            reduce,
            discretize,
            soft,
        } = &self.kind
        else {
            return Ok(());
        };
        if let Columns::List(l) = columns {
            if l.is_empty() {
                return bad("List([]) names no columns".into());
            }
        }
        if let Some(Reduce::Pca {
            variance,
            components,
            ..
        }) = reduce
        {
            match (variance, components) {
                (Some(_), Some(_)) => {
                    return bad("Pca takes either `variance` or `components`, not both".into())
                }
                (None, None) => return bad("Pca needs `variance: f` or `components: k`".into()),
                (Some(v), None) if !(*v > 0.0 && *v <= 1.0) => {
                    return bad(format!("Pca variance must be in (0, 1], got {v}"))
                }
                (None, Some(0)) => return bad("Pca components must be at least 1".into()),
                _ => {}
            }
        }
        match discretize {
            Discretize::EqualWidth { bins } | Discretize::EqualFrequency { bins } => {
                if bins.is_empty() {
                    return bad("bins is empty".into());
                }
                if bins.contains(&0) {
                    return bad("every dimension needs at least 1 bin".into());
                }
            }
            Discretize::Manual { boundaries } => {
                if boundaries.is_empty() {
                    return bad("boundaries is empty".into());
                }
                for (j, b) in boundaries.iter().enumerate() {
                    if b.iter().any(|x| !x.is_finite()) {
                        return bad(format!(
                            "boundaries of dimension {} (counting from 1) must be finite",
                            j + 1
                        ));
                    }
                    if b.windows(2).any(|w| w[0] >= w[1]) {
                        return bad(format!(
                            "boundaries of dimension {} (counting from 1) must be strictly increasing",
                            j + 1
                        ));
                    }
                }
            }
            Discretize::Gmm { components } => match components {
                Components::Fixed(0) | Components::Auto { max: 0 } => {
                    return bad("a mixture needs at least 1 component".into())
                }
                _ => {}
            },
        }
        if let Some(f) = soft {
            if !(f.is_finite() && *f >= 0.0) {
                return bad(format!("soft factor must be finite and >= 0, got {f}"));
            }
        }
        Ok(())
    }
}

/// Parses a RON list of node specs; `file` labels errors, which name line and column.
pub fn parse_specs(file: &str, text: &str) -> Result<Vec<NodeSpec>> {
    let specs: Vec<NodeSpec> = ron::from_str(text).map_err(|e| {
        Error::parse(
            Location::new(file, e.span.start.line).column(e.span.start.col),
            e.code.to_string(),
        )
    })?;
    for (i, s) in specs.iter().enumerate() {
        s.validate()?;
        if specs[..i].iter().any(|t| t.name == s.name) {
            return Err(Error::inconsistent(format!(
                "{file}: node '{}' is specified twice",
                s.name
            )));
        }
    }
    Ok(specs)
}

/// Reads a RON spec list file.
pub fn read_specs(path: impl AsRef<std::path::Path>) -> Result<Vec<NodeSpec>> {
    let path = path.as_ref();
    let text = crate::io_util::read_text(path)?;
    parse_specs(&path.display().to_string(), &text)
}

/// Writes specs as pretty RON (the syntax [`parse_specs`] reads).
pub fn specs_to_ron(specs: &[NodeSpec]) -> Result<String> {
    ron::ser::to_string_pretty(specs, ron::ser::PrettyConfig::default())
        .map_err(|e| Error::internal(format!("cannot write specs as RON: {e}")))
}

/// Most distinct values a numeric column may have to be taken as discrete by default.
pub const DISCRETE_MAX_VALUES: usize = 6;

/// Default node specs for a data file: a label column, or a numeric column with at most
/// [`DISCRETE_MAX_VALUES`] distinct values, is a discrete node; another numeric column gets
/// 3 equal-frequency bins; a `stem.k` group of numeric columns gets a PCA to (at most) 2
/// components and a Gaussian mixture of up to 4 components chosen by BIC.
pub fn default_specs(table: &MixedTable) -> Vec<NodeSpec> {
    table
        .default_groups()
        .into_iter()
        .map(|g| {
            if !g.numeric {
                return NodeSpec::discrete(g.name);
            }
            if g.columns.len() == 1 {
                let c = g.columns[0];
                let distinct = table.labels(c).map_or(usize::MAX, <[String]>::len);
                let name = table.columns()[c].name.clone();
                if distinct <= DISCRETE_MAX_VALUES {
                    return NodeSpec::discrete(name);
                }
                return NodeSpec::continuous(
                    name,
                    Columns::Auto,
                    Discretize::EqualFrequency { bins: vec![3] },
                );
            }
            NodeSpec {
                name: g.name,
                kind: NodeKind::Continuous {
                    columns: Columns::Auto,
                    reduce: (g.columns.len() > 2).then_some(Reduce::Pca {
                        variance: None,
                        components: Some(2),
                        scale: false,
                    }),
                    discretize: Discretize::Gmm {
                        components: Components::Auto { max: 4 },
                    },
                    soft: None,
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPECS: &str = r#"[
        (name: "task", kind: Discrete),
        (name: "zern", kind: Continuous(columns: Prefix("zern."),
            reduce: Some(Pca(variance: 0.88)),
            discretize: Gmm(components: Auto(max: 6)), soft: Some(0.0))),
        (name: "size", kind: Continuous(columns: List(["size.0", "size.1"]),
            reduce: Some(Pca(components: 2, scale: true)),
            discretize: EqualWidth(bins: [3, 2]))),
        (name: "m", kind: Continuous(discretize: Manual(boundaries: [[0.0, 1.5]]))),
        (name: "g", kind: Continuous(discretize: Gmm(components: Fixed(3)), soft: Some(1.0))),
    ]"#;

    #[test]
    fn parses_the_documented_syntax() {
        let s = parse_specs("s.ron", SPECS).unwrap();
        assert_eq!(s.len(), 5);
        assert_eq!(s[0], NodeSpec::discrete("task"));
        assert_eq!(
            s[1].kind,
            NodeKind::Continuous {
                columns: Columns::Prefix("zern.".into()),
                reduce: Some(Reduce::Pca {
                    variance: Some(0.88),
                    components: None,
                    scale: false
                }),
                discretize: Discretize::Gmm {
                    components: Components::Auto { max: 6 }
                },
                soft: Some(0.0),
            }
        );
        match &s[2].kind {
            NodeKind::Continuous { reduce, .. } => assert_eq!(
                reduce,
                &Some(Reduce::Pca {
                    variance: None,
                    components: Some(2),
                    scale: true
                })
            ),
            k => panic!("{k:?}"),
        }
        match &s[3].kind {
            NodeKind::Continuous {
                columns,
                reduce,
                soft,
                ..
            } => {
                assert_eq!(columns, &Columns::Auto);
                assert_eq!(reduce, &None);
                assert_eq!(soft, &None);
            }
            k => panic!("{k:?}"),
        }
    }

    #[test]
    fn round_trips_through_ron() {
        let s = parse_specs("s.ron", SPECS).unwrap();
        let text = specs_to_ron(&s).unwrap();
        assert_eq!(parse_specs("t.ron", &text).unwrap(), s, "{text}");
    }

    #[test]
    fn unknown_field_names_line_and_column() {
        let text = "[\n  (name: \"a\", kind: Discrete),\n  (name: \"b\", kind: Continuous(discretize: EqualWidth(bins: [2]), bogus: 1)),\n]";
        let e = parse_specs("s.ron", text).unwrap_err().to_string();
        assert!(e.starts_with("s.ron:3:"), "{e}");
        assert!(e.contains("bogus"), "{e}");
        let e = parse_specs("s.ron", "[(name: \"a\", kind: Discrete, extra: 1)]")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.ron:1:") && e.contains("extra"), "{e}");
    }

    #[test]
    fn invalid_values_are_errors() {
        for (text, needle) in [
            ("[(name: \"a\", kind: Continuous(discretize: EqualWidth(bins: [2, 0])))]", "at least 1 bin"),
            ("[(name: \"a\", kind: Continuous(reduce: Some(Pca(scale: true)), discretize: EqualWidth(bins: [2])))]", "variance"),
            ("[(name: \"a\", kind: Continuous(reduce: Some(Pca(variance: 1.5)), discretize: EqualWidth(bins: [2])))]", "(0, 1]"),
            ("[(name: \"a\", kind: Continuous(discretize: Manual(boundaries: [[1.0, 0.5]])))]", "increasing"),
            ("[(name: \"a\", kind: Continuous(discretize: Gmm(components: Fixed(0))))]", "at least 1 component"),
            ("[(name: \"a\", kind: Continuous(discretize: Gmm(components: Fixed(2)), soft: Some(-1.0)))]", ">= 0"),
            ("[(name: \"a\", kind: Discrete), (name: \"a\", kind: Discrete)]", "twice"),
        ] {
            let e = parse_specs("s.ron", text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
            assert!(e.contains("'a'"), "{text}: {e}");
        }
    }
}
