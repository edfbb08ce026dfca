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
//!   `Gmm(components: Fixed(k) | Auto(max: m) | Auto(min: 1, max: m))` (states are mixture
//!   components; `Auto` chooses by BIC among `min..=max`, `min` defaulting to 2).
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
    /// Numeric columns, optionally reduced, then discretized, or kept as a Gaussian node
    /// (`model: Gaussian`).
    Continuous {
        /// Which columns make up the node.
        #[serde(default)]
        columns: Columns,
        /// Optional dimension reduction.
        #[serde(default)]
        reduce: Option<Reduce>,
        /// How the (reduced) vectors become states (`None` exactly for a Gaussian node).
        #[serde(
            default,
            with = "plain_option",
            skip_serializing_if = "Option::is_none"
        )]
        discretize: Option<Discretize>,
        /// Soft discretization factor (`None` = hard).
        #[serde(default)]
        soft: Option<f64>,
        /// Discretized (the default) or Gaussian.
        #[serde(default, skip_serializing_if = "Model::is_discretized")]
        model: Model,
    },
}

/// What a continuous node becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Model {
    /// States from its `discretize` (the default).
    #[default]
    Discretized,
    /// A (multivariate) Gaussian node over its (reduced) columns: linear Gaussian in its
    /// continuous parents, one regression per configuration of its discrete parents.
    Gaussian,
}

impl Model {
    /// Whether this is the default, [`Model::Discretized`].
    pub fn is_discretized(&self) -> bool {
        *self == Model::Discretized
    }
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
    /// Chosen by BIC among `min..=max` (`min` defaults to 2: `Auto(max: m)` never leaves
    /// a one-state node unless the mixture cannot be fitted; `Auto(min: 1, max: m)` lets
    /// BIC choose one component). When every mixture of `min ≥ 2` or more components has
    /// a worse BIC than one Gaussian, the node falls back to equal-frequency bins (see
    /// [`crate::prep::gmm`]).
    Auto {
        /// The smallest number tried (default 2).
        #[serde(default = "auto_min", skip_serializing_if = "is_auto_min")]
        min: usize,
        /// The largest number tried.
        max: usize,
    },
}

/// The default smallest number of components of [`Components::Auto`].
pub const AUTO_MIN: usize = 2;

fn auto_min() -> usize {
    AUTO_MIN
}

// serde's `skip_serializing_if` passes a reference.
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_auto_min(m: &usize) -> bool {
    *m == AUTO_MIN
}

impl Components {
    /// `Auto` with the default minimum ([`AUTO_MIN`]).
    pub fn auto(max: usize) -> Components {
        Components::Auto { min: AUTO_MIN, max }
    }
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
                discretize: Some(discretize),
                soft: None,
                model: Model::Discretized,
            },
        }
    }

    /// A Gaussian node over these columns, without reduction.
    pub fn gaussian(name: impl Into<String>, columns: Columns) -> NodeSpec {
        NodeSpec {
            name: name.into(),
            kind: NodeKind::Continuous {
                columns,
                reduce: None,
                discretize: None,
                soft: None,
                model: Model::Gaussian,
            },
        }
    }

    /// Whether the node is Gaussian (`model: Gaussian`).
    pub fn is_gaussian(&self) -> bool {
        matches!(
            self.kind,
            NodeKind::Continuous {
                model: Model::Gaussian,
                ..
            }
        )
    }

    /// Checks values that the syntax cannot (bins ≥ 1, PCA options, factors ≥ 0, ...). A
    /// refused value is an [`Error::Param`] owned by `node 'NAME'`, naming the field.
    pub fn validate(&self) -> Result<()> {
        let owner = format!("node '{}'", self.name);
        let param = |p: &str, v: String, e: &str| Err(Error::param(owner.clone(), p, v, e));
        let NodeKind::Continuous {
            columns,
            reduce,
            discretize,
            soft,
            model,
        } = &self.kind
        else {
            return Ok(());
        };
        let discretize = match (model, discretize) {
            (Model::Gaussian, None) if soft.is_none() => None,
            (Model::Gaussian, Some(_)) => {
                return param(
                    "discretize",
                    "Some(..)".into(),
                    "none: a Gaussian node (model: Gaussian) takes no `discretize` and no `soft`",
                )
            }
            (Model::Gaussian, None) => {
                return param(
                    "soft",
                    soft.map_or(String::new(), |f| f.to_string()),
                    "none: a Gaussian node (model: Gaussian) takes no `discretize` and no `soft`",
                )
            }
            (Model::Discretized, Some(d)) => Some(d),
            (Model::Discretized, None) => return param(
                "discretize",
                "None".into(),
                "a discretizer (a continuous node needs `discretize: ...` or `model: Gaussian`)",
            ),
        };
        if let Columns::List(l) = columns {
            if l.is_empty() {
                return param(
                    "columns",
                    "List([])".into(),
                    "a list naming at least one column",
                );
            }
        }
        if let Some(Reduce::Pca {
            variance,
            components,
            ..
        }) = reduce
        {
            check_pca(&owner, *variance, *components)?;
        }
        match discretize {
            None => {}
            Some(Discretize::EqualWidth { bins } | Discretize::EqualFrequency { bins }) => {
                if bins.is_empty() {
                    return param("bins", "[]".into(), "a number of bins per dimension");
                }
                if bins.contains(&0) {
                    return param(
                        "bins",
                        format!("{bins:?}"),
                        "at least 1 bin in every dimension",
                    );
                }
            }
            Some(Discretize::Manual { boundaries }) => {
                if boundaries.is_empty() {
                    return param(
                        "boundaries",
                        "[]".into(),
                        "a list of boundaries per dimension",
                    );
                }
                for (j, b) in boundaries.iter().enumerate() {
                    let field = format!("boundaries of dimension {} (counting from 1)", j + 1);
                    if b.iter().any(|x| !x.is_finite()) {
                        return param(&field, format!("{b:?}"), "finite numbers");
                    }
                    if b.windows(2).any(|w| w[0] >= w[1]) {
                        return param(&field, format!("{b:?}"), "strictly increasing numbers");
                    }
                }
            }
            Some(Discretize::Gmm { components }) => check_components(&owner, *components)?,
        }
        if let Some(f) = soft {
            if !(f.is_finite() && *f >= 0.0) {
                return param("soft", f.to_string(), "a finite factor >= 0");
            }
        }
        Ok(())
    }
}

/// Checks a PCA's settings: a variance share in (0, 1] or a number of components >= 1, one
/// of the two (`owner` names the node).
fn check_pca(owner: &str, variance: Option<f64>, components: Option<usize>) -> Result<()> {
    let param = |p: &str, v: String, e: &str| Err(Error::param(owner.to_string(), p, v, e));
    match (variance, components) {
        (Some(v), Some(c)) => param(
            "Pca",
            format!("variance: {v}, components: {c}"),
            "either `variance` or `components`, not both",
        ),
        (None, None) => param(
            "Pca",
            "neither variance nor components".into(),
            "`variance: f` or `components: k`",
        ),
        (Some(v), None) if !(v > 0.0 && v <= 1.0) => {
            param("Pca variance", v.to_string(), "a share in (0, 1]")
        }
        (None, Some(0)) => param("Pca components", "0".into(), "at least 1"),
        _ => Ok(()),
    }
}

/// Checks a mixture's numbers of components (`owner` names the node).
fn check_components(owner: &str, components: Components) -> Result<()> {
    let param = |p: &str, v: String, e: &str| Err(Error::param(owner.to_string(), p, v, e));
    match components {
        Components::Fixed(0) | Components::Auto { max: 0, .. } => {
            param("Gmm components", "0".into(), "at least 1 component")
        }
        Components::Auto { min: 0, .. } => {
            param("Gmm components min", "0".into(), "at least 1 component")
        }
        Components::Auto { min, max } if min > max => param(
            "Gmm components",
            format!("Auto(min: {min}, max: {max})"),
            "min <= max (Auto(max: 1) needs min: 1; or use Fixed(1))",
        ),
        _ => Ok(()),
    }
}

/// Most bins per dimension the editing steps go to ([`NodeSpec::step_states`]).
pub const MAX_STEP_BINS: usize = 50;

/// The PCA variance share one [`NodeSpec::step_pca`] moves (and the smallest it goes to).
pub const PCA_VARIANCE_STEP: f64 = 0.02;

/// The soft factor one [`NodeSpec::step_soft`] moves.
pub const SOFT_STEP: f64 = 0.1;

/// `v` rounded to `1 / scale` (`scale` 100: hundredths), so repeated steps stay on the grid.
fn on_grid(v: f64, scale: f64) -> f64 {
    (v * scale).round() / scale
}

/// Editing rules: the steps the TUI's Nodes pane applies to a spec (one key each), kept here
/// so they are tested with the spec. Every step refuses a discrete node (there is nothing to
/// discretize) and leaves the spec unchanged when it returns an error; none validates (the
/// caller applies the result through `SetDiscretization`, which does).
impl NodeSpec {
    /// The continuous node's reduction, discretizer and soft factor, or the error for a
    /// discrete or a Gaussian node.
    fn continuous_mut(
        &mut self,
    ) -> Result<(&mut Option<Reduce>, &mut Discretize, &mut Option<f64>)> {
        let name = self.name.clone();
        match &mut self.kind {
            NodeKind::Continuous {
                reduce,
                discretize: Some(discretize),
                soft,
                ..
            } => Ok((reduce, discretize, soft)),
            NodeKind::Continuous { .. } => Err(Error::bad_param(format!(
                "{name} is Gaussian: nothing to discretize (c cycles to a discretizer)"
            ))),
            NodeKind::Discrete => Err(Error::bad_param(format!(
                "{name} is discrete: nothing to discretize"
            ))),
        }
    }

    /// The continuous node's reduction (discretized or Gaussian), or the error for a
    /// discrete node.
    fn reduce_mut(&mut self) -> Result<&mut Option<Reduce>> {
        match &mut self.kind {
            NodeKind::Continuous { reduce, .. } => Ok(reduce),
            NodeKind::Discrete => Err(Error::bad_param(format!(
                "{} is discrete: nothing to discretize",
                self.name
            ))),
        }
    }

    /// The next discretizer: equal width → equal frequency (same bins) → mixture with
    /// `Auto { max: 6 }` → mixture with 3 components → Gaussian node (no discretization, no
    /// soft factor) → equal width with 3 bins (manual boundaries also go to equal width with
    /// 3 bins).
    pub fn cycle_discretizer(&mut self) -> Result<()> {
        let name = self.name.clone();
        let NodeKind::Continuous {
            discretize,
            soft,
            model,
            ..
        } = &mut self.kind
        else {
            return Err(Error::bad_param(format!(
                "{name} is discrete: nothing to discretize"
            )));
        };
        let next = match discretize.as_ref() {
            Some(Discretize::EqualWidth { bins }) => {
                Some(Discretize::EqualFrequency { bins: bins.clone() })
            }
            Some(Discretize::EqualFrequency { .. }) => Some(Discretize::Gmm {
                components: Components::auto(6),
            }),
            Some(Discretize::Gmm {
                components: Components::Auto { .. },
            }) => Some(Discretize::Gmm {
                components: Components::Fixed(3),
            }),
            Some(Discretize::Gmm {
                components: Components::Fixed(_),
            }) => None,
            _ => Some(Discretize::EqualWidth { bins: vec![3] }),
        };
        if next.is_none() {
            *soft = None;
            *model = Model::Gaussian;
        } else {
            *model = Model::Discretized;
        }
        *discretize = next;
        Ok(())
    }

    /// One state more (`up`) or fewer: every dimension's bins, at least 1 and (going up) at
    /// most [`MAX_STEP_BINS`], or the mixture's (maximum) number of components, at least 1.
    /// Manual boundaries are typed, not stepped: an error.
    pub fn step_states(&mut self, up: bool) -> Result<()> {
        let (_, d, _) = self.continuous_mut()?;
        let down = |v: usize| v.saturating_sub(1).max(1);
        match d {
            Discretize::EqualWidth { bins } | Discretize::EqualFrequency { bins } => {
                for b in bins {
                    *b = if up {
                        (*b + 1).min(MAX_STEP_BINS)
                    } else {
                        down(*b)
                    };
                }
            }
            Discretize::Gmm { components } => {
                let step = |v: usize| if up { v + 1 } else { down(v) };
                *components = match *components {
                    Components::Fixed(c) => Components::Fixed(step(c)),
                    // `max` stays at least `min`.
                    Components::Auto { min, max } => Components::Auto {
                        min,
                        max: step(max).max(min),
                    },
                }
            }
            Discretize::Manual { .. } => {
                return Err(Error::bad_param("manual boundaries: b types them"))
            }
        }
        Ok(())
    }

    /// PCA on (keeping 90 % of the variance, unscaled) or off.
    pub fn toggle_pca(&mut self) -> Result<()> {
        let reduce = self.reduce_mut()?;
        *reduce = match reduce {
            None => Some(Reduce::Pca {
                variance: Some(0.9),
                components: None,
                scale: false,
            }),
            Some(_) => None,
        };
        Ok(())
    }

    /// The PCA keeps more (`up`) or less: the variance share by [`PCA_VARIANCE_STEP`]
    /// (rounded to hundredths, within [`PCA_VARIANCE_STEP`]..=1), or one component more or
    /// fewer (at least 1). An error without PCA.
    pub fn step_pca(&mut self, up: bool) -> Result<()> {
        let reduce = self.reduce_mut()?;
        match reduce {
            Some(Reduce::Pca {
                variance: Some(v), ..
            }) => {
                let step = if up {
                    PCA_VARIANCE_STEP
                } else {
                    -PCA_VARIANCE_STEP
                };
                *v = on_grid(*v + step, 100.0).clamp(PCA_VARIANCE_STEP, 1.0);
                Ok(())
            }
            Some(Reduce::Pca {
                components: Some(c),
                ..
            }) => {
                *c = if up {
                    *c + 1
                } else {
                    c.saturating_sub(1).max(1)
                };
                Ok(())
            }
            _ => Err(Error::bad_param("no PCA on this node (p turns it on)")),
        }
    }

    /// Scaling before the PCA on or off; an error without PCA.
    pub fn toggle_pca_scale(&mut self) -> Result<()> {
        match self.reduce_mut()? {
            Some(Reduce::Pca { scale, .. }) => {
                *scale = !*scale;
                Ok(())
            }
            None => Err(Error::bad_param("no PCA on this node (p turns it on)")),
        }
    }

    /// A PCA keeping `variance` or `components` (the other `None`), with the scaling the node
    /// had (none without a PCA before).
    pub fn set_pca(&mut self, variance: Option<f64>, components: Option<usize>) -> Result<()> {
        let reduce = self.reduce_mut()?;
        let scale = matches!(reduce, Some(Reduce::Pca { scale: true, .. }));
        *reduce = Some(Reduce::Pca {
            variance,
            components,
            scale,
        });
        Ok(())
    }

    /// Soft discretization on (factor 0.5) or off (hard).
    pub fn toggle_soft(&mut self) -> Result<()> {
        let (_, _, soft) = self.continuous_mut()?;
        *soft = match soft {
            None => Some(0.5),
            Some(_) => None,
        };
        Ok(())
    }

    /// The soft factor up or down by [`SOFT_STEP`] (rounded to tenths, at least 0); an
    /// error for a hard discretization.
    pub fn step_soft(&mut self, up: bool) -> Result<()> {
        let (_, _, soft) = self.continuous_mut()?;
        match soft {
            Some(f) => {
                let step = if up { SOFT_STEP } else { -SOFT_STEP };
                *f = on_grid(*f + step, 10.0).max(0.0);
                Ok(())
            }
            None => Err(Error::bad_param("hard discretization (s turns soft on)")),
        }
    }

    /// Manual boundaries (one list per dimension, or one for all), checked by
    /// [`NodeSpec::validate`]; on an error the spec is unchanged.
    pub fn set_boundaries(&mut self, boundaries: Vec<Vec<f64>>) -> Result<()> {
        let mut edited = self.clone();
        match &mut edited.kind {
            NodeKind::Continuous {
                discretize, model, ..
            } => {
                *discretize = Some(Discretize::Manual { boundaries });
                *model = Model::Discretized;
            }
            NodeKind::Discrete => {
                return Err(Error::bad_param(format!(
                    "{} is discrete: no boundaries",
                    self.name
                )))
            }
        }
        edited.validate()?;
        *self = edited;
        Ok(())
    }
}

/// What a typed list of boundaries takes (the prompt's and the errors' words).
const BOUNDARIES_TYPED: &str =
    "numbers: values by ',' (or spaces), dimensions by ';' (e.g. '0.5, 1.2' or '0.5; 1, 2')";

/// Parses typed boundaries: values separated by ',' (or spaces), dimensions by ';'. A
/// refused text is an [`Error::Param`] naming the dimension and the token
/// (`boundaries of dimension 2 (counting from 1) 'x': expected a finite number`).
pub fn parse_boundaries(text: &str) -> Result<Vec<Vec<f64>>> {
    if text.trim().is_empty() {
        return Err(Error::param(
            "",
            "boundaries",
            format!("'{text}'"),
            BOUNDARIES_TYPED,
        ));
    }
    text.split(';')
        .enumerate()
        .map(|(j, dim)| {
            dim.split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| {
                    t.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            Error::param(
                                "",
                                format!("boundaries of dimension {} (counting from 1)", j + 1),
                                format!("'{t}'"),
                                "a finite number",
                            )
                        })
                })
                .collect()
        })
        .collect()
}

/// What a typed PCA variance takes.
const PCA_VARIANCE_TYPED: &str = "a share in (0, 1] or a percentage in (1, 100]";

/// Parses a typed PCA variance share: a fraction in (0, 1] or a percentage in (1, 100]
/// (`90` and `90%` are 0.9); anything else is an [`Error::Param`] on `PCA variance`.
pub fn parse_pca_variance(text: &str) -> Result<f64> {
    let refused = || Error::param("", "PCA variance", format!("'{text}'"), PCA_VARIANCE_TYPED);
    let t = text.trim_end_matches('%').trim();
    let v: f64 = t.parse().map_err(|_| refused())?;
    let v = if v > 1.0 && v <= 100.0 { v / 100.0 } else { v };
    if !(v > 0.0 && v <= 1.0) {
        return Err(refused());
    }
    Ok(v)
}

/// Parses a typed number of PCA components (a whole number ≥ 1); anything else is an
/// [`Error::Param`] on `PCA components`.
pub fn parse_pca_components(text: &str) -> Result<usize> {
    match text.parse::<usize>() {
        Ok(c) if c >= 1 => Ok(c),
        _ => Err(Error::param(
            "",
            "PCA components",
            format!("'{text}'"),
            "a whole number >= 1",
        )),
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
                    discretize: Some(Discretize::Gmm {
                        components: Components::auto(4),
                    }),
                    soft: None,
                    model: Model::Discretized,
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
    fn gaussian_nodes_parse_write_back_and_refuse_discretizer_fields() {
        let text = r#"[(name: "y", kind: Continuous(columns: Prefix("y."), reduce: Some(Pca(variance: 0.9)), model: Gaussian))]"#;
        let s = parse_specs("s.ron", text).unwrap();
        assert!(s[0].is_gaussian());
        let out = specs_to_ron(&s).unwrap();
        assert!(
            out.contains("model: Gaussian") && !out.contains("discretize"),
            "{out}"
        );
        assert_eq!(parse_specs("s.ron", &out).unwrap(), s);
        // A discretized node writes no `model` (old files keep their text).
        let d = specs_to_ron(&[node(Discretize::EqualWidth { bins: vec![2] })]).unwrap();
        assert!(!d.contains("model"), "{d}");
        for (bad, msg) in [
            (
                r#"[(name: "y", kind: Continuous(model: Gaussian, discretize: EqualWidth(bins: [2])))]"#,
                "takes no `discretize`",
            ),
            (
                r#"[(name: "y", kind: Continuous(model: Gaussian, soft: Some(0.5)))]"#,
                "takes no `discretize`",
            ),
            (r#"[(name: "y", kind: Continuous())]"#, "needs `discretize"),
        ] {
            let e = parse_specs("s.ron", bad).unwrap_err().to_string();
            assert!(e.contains(msg) && e.contains("node 'y'"), "{e}");
        }
    }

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
                discretize: Some(Discretize::Gmm {
                    components: Components::auto(6)
                }),
                soft: Some(0.0),
                model: Model::Discretized,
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
    fn auto_reads_min_two_by_default_and_writes_it_back_unchanged() {
        let parse = |t: &str| {
            parse_specs(
                "s.ron",
                &format!("[(name: \"a\", kind: Continuous(discretize: Gmm(components: {t})))]"),
            )
        };
        let gmm = |s: &[NodeSpec]| discretizer(&s[0]).clone();
        let old = parse("Auto(max: 4)").unwrap();
        assert_eq!(
            gmm(&old),
            Discretize::Gmm {
                components: Components::Auto { min: 2, max: 4 }
            }
        );
        let text = specs_to_ron(&old).unwrap();
        assert!(text.contains("max: 4") && !text.contains("min"), "{text}");
        let one = parse("Auto(min: 1, max: 4)").unwrap();
        assert_eq!(
            gmm(&one),
            Discretize::Gmm {
                components: Components::Auto { min: 1, max: 4 }
            }
        );
        let text = specs_to_ron(&one).unwrap();
        assert!(text.contains("min: 1"), "{text}");
        assert_eq!(parse_specs("t.ron", &text).unwrap(), one);
        for bad in [
            "Auto(max: 1)",
            "Auto(min: 3, max: 2)",
            "Auto(min: 0, max: 2)",
        ] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(
                e.contains("node 'a'") && e.contains("Gmm components"),
                "{bad}: {e}"
            );
        }
        assert!(parse("Auto(min: 1, max: 1)").is_ok());
        // Stepping the maximum down stops at the minimum.
        let mut s = parse("Auto(max: 3)").unwrap().remove(0);
        for _ in 0..3 {
            s.step_states(false).unwrap();
        }
        assert_eq!(
            discretizer(&s),
            &Discretize::Gmm {
                components: Components::Auto { min: 2, max: 2 }
            }
        );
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
        // The values out of range are parameter errors naming the node and the field.
        for (text, field) in [
            ("[(name: \"a\", kind: Continuous(discretize: EqualWidth(bins: [2, 0])))]", "bins"),
            ("[(name: \"a\", kind: Continuous(reduce: Some(Pca(variance: 1.5)), discretize: EqualWidth(bins: [2])))]", "Pca variance"),
            ("[(name: \"a\", kind: Continuous(discretize: Gmm(components: Fixed(0))))]", "Gmm components"),
            ("[(name: \"a\", kind: Continuous(discretize: Gmm(components: Fixed(2)), soft: Some(-1.0)))]", "soft"),
        ] {
            match parse_specs("s.ron", text).unwrap_err() {
                Error::Param(p) => {
                    assert_eq!((p.owner.as_str(), p.param.as_str()), ("node 'a'", field));
                }
                e => panic!("{text}: not a parameter error: {e:?}"),
            }
        }
    }

    fn node(discretize: Discretize) -> NodeSpec {
        NodeSpec::continuous("x", Columns::Auto, discretize)
    }

    fn discretizer(s: &NodeSpec) -> &Discretize {
        match &s.kind {
            NodeKind::Continuous {
                discretize: Some(d),
                ..
            } => d,
            _ => panic!("not discretized"),
        }
    }

    fn reduce(s: &NodeSpec) -> Option<Reduce> {
        match &s.kind {
            NodeKind::Continuous { reduce, .. } => reduce.clone(),
            NodeKind::Discrete => panic!("discrete"),
        }
    }

    fn soft(s: &NodeSpec) -> Option<f64> {
        match &s.kind {
            NodeKind::Continuous { soft, .. } => *soft,
            NodeKind::Discrete => panic!("discrete"),
        }
    }

    #[test]
    fn cycling_the_discretizer_visits_the_six_settings_in_order() {
        let mut s = node(Discretize::EqualWidth { bins: vec![4, 2] });
        if let NodeKind::Continuous { soft, .. } = &mut s.kind {
            *soft = Some(0.5);
        }
        let mut seen = Vec::new();
        for _ in 0..6 {
            s.cycle_discretizer().unwrap();
            s.validate().unwrap();
            seen.push(match &s.kind {
                NodeKind::Continuous { discretize, .. } => discretize.clone(),
                NodeKind::Discrete => unreachable!(),
            });
            if seen.len() == 4 {
                // The Gaussian node: no discretizer, no soft factor, nothing to step.
                assert!(s.is_gaussian() && soft(&s).is_none());
                assert!(s.step_states(true).is_err() && s.toggle_soft().is_err());
                s.toggle_pca().unwrap();
                s.toggle_pca().unwrap();
            } else {
                assert!(!s.is_gaussian());
            }
        }
        assert_eq!(
            seen,
            [
                Some(Discretize::EqualFrequency { bins: vec![4, 2] }),
                Some(Discretize::Gmm {
                    components: Components::auto(6)
                }),
                Some(Discretize::Gmm {
                    components: Components::Fixed(3)
                }),
                None,
                Some(Discretize::EqualWidth { bins: vec![3] }),
                Some(Discretize::EqualFrequency { bins: vec![3] }),
            ]
        );
        let mut m = node(Discretize::Manual {
            boundaries: vec![vec![0.5]],
        });
        m.cycle_discretizer().unwrap();
        assert_eq!(discretizer(&m), &Discretize::EqualWidth { bins: vec![3] });
    }

    #[test]
    fn stepping_states_keeps_bins_and_components_in_range() {
        let mut s = node(Discretize::EqualFrequency {
            bins: vec![1, 7, MAX_STEP_BINS],
        });
        s.step_states(true).unwrap();
        assert_eq!(
            discretizer(&s),
            &Discretize::EqualFrequency {
                bins: vec![2, 8, MAX_STEP_BINS]
            }
        );
        for _ in 0..3 {
            s.step_states(false).unwrap();
        }
        assert_eq!(
            discretizer(&s),
            &Discretize::EqualFrequency {
                bins: vec![1, 5, MAX_STEP_BINS - 3]
            }
        );
        let mut g = node(Discretize::Gmm {
            components: Components::Fixed(1),
        });
        g.step_states(false).unwrap();
        assert_eq!(
            discretizer(&g),
            &Discretize::Gmm {
                components: Components::Fixed(1)
            }
        );
        let mut a = node(Discretize::Gmm {
            components: Components::auto(4),
        });
        a.step_states(true).unwrap();
        assert_eq!(
            discretizer(&a),
            &Discretize::Gmm {
                components: Components::auto(5)
            }
        );
        let mut m = node(Discretize::Manual {
            boundaries: vec![vec![0.5]],
        });
        let before = m.clone();
        let e = m.step_states(true).unwrap_err();
        assert!(e.to_string().contains("b types them"), "{e}");
        assert_eq!(m, before);
    }

    #[test]
    fn pca_steps_stay_on_the_hundredths_grid_and_in_range() {
        let mut s = node(Discretize::EqualWidth { bins: vec![3] });
        let e = s.step_pca(true).unwrap_err();
        assert!(e.to_string().contains("no PCA"), "{e}");
        assert!(s.toggle_pca_scale().is_err());
        s.toggle_pca().unwrap();
        let pca = |variance, components, scale| {
            Some(Reduce::Pca {
                variance,
                components,
                scale,
            })
        };
        assert_eq!(reduce(&s), pca(Some(0.9), None, false));
        for _ in 0..4 {
            s.step_pca(true).unwrap();
        }
        assert_eq!(reduce(&s), pca(Some(0.98), None, false));
        s.step_pca(true).unwrap();
        s.step_pca(true).unwrap();
        assert_eq!(reduce(&s), pca(Some(1.0), None, false), "at most 1");
        s.set_pca(Some(0.03), None).unwrap();
        s.step_pca(false).unwrap();
        assert_eq!(reduce(&s), pca(Some(0.02), None, false), "at least 0.02");
        s.toggle_pca_scale().unwrap();
        s.set_pca(None, Some(2)).unwrap();
        assert_eq!(reduce(&s), pca(None, Some(2), true), "scaling is kept");
        s.step_pca(false).unwrap();
        s.step_pca(false).unwrap();
        assert_eq!(reduce(&s), pca(None, Some(1), true));
        s.toggle_pca().unwrap();
        assert_eq!(reduce(&s), None);
    }

    #[test]
    fn soft_steps_stay_on_the_tenths_grid_and_non_negative() {
        let mut s = node(Discretize::EqualWidth { bins: vec![3] });
        assert!(s.step_soft(true).is_err(), "hard: nothing to step");
        s.toggle_soft().unwrap();
        assert_eq!(soft(&s), Some(0.5));
        for _ in 0..3 {
            s.step_soft(true).unwrap();
        }
        assert_eq!(soft(&s), Some(0.8));
        for _ in 0..10 {
            s.step_soft(false).unwrap();
        }
        assert_eq!(soft(&s), Some(0.0));
        s.toggle_soft().unwrap();
        assert_eq!(soft(&s), None);
    }

    #[test]
    fn edits_refuse_a_discrete_node_and_leave_it_unchanged() {
        let mut d = NodeSpec::discrete("task");
        let edits: [fn(&mut NodeSpec) -> Result<()>; 8] = [
            NodeSpec::cycle_discretizer,
            |s| s.step_states(true),
            NodeSpec::toggle_pca,
            |s| s.step_pca(false),
            NodeSpec::toggle_pca_scale,
            NodeSpec::toggle_soft,
            |s| s.step_soft(true),
            |s| s.set_pca(Some(0.5), None),
        ];
        for edit in edits {
            let e = edit(&mut d).unwrap_err();
            assert_eq!(e.to_string(), "task is discrete: nothing to discretize");
            assert_eq!(d, NodeSpec::discrete("task"));
        }
        let e = d.set_boundaries(vec![vec![1.0]]).unwrap_err();
        assert_eq!(e.to_string(), "task is discrete: no boundaries");
    }

    #[test]
    fn typed_boundaries_and_pca_values_parse_or_name_the_problem() {
        assert_eq!(
            parse_boundaries("0.5, 1.2; -3 4").unwrap(),
            vec![vec![0.5, 1.2], vec![-3.0, 4.0]]
        );
        // A refused text names the dimension and the token (issue 31 §5).
        let field = |r: Result<Vec<Vec<f64>>>| match r {
            Err(Error::Param(p)) => (p.param, p.value),
            other => panic!("{other:?}"),
        };
        let dim2 = "boundaries of dimension 2 (counting from 1)".to_string();
        assert_eq!(field(parse_boundaries("1; 2, x")), (dim2, "'x'".into()));
        assert_eq!(
            parse_boundaries("1; 2, x").unwrap_err().to_string(),
            "boundaries of dimension 2 (counting from 1) 'x': expected a finite number"
        );
        assert_eq!(
            field(parse_boundaries("  ")),
            ("boundaries".into(), "'  '".into())
        );
        let dim1 = "boundaries of dimension 1 (counting from 1)".to_string();
        assert_eq!(
            field(parse_boundaries("inf")),
            (dim1.clone(), "'inf'".into())
        );
        let mut s = node(Discretize::EqualWidth { bins: vec![3] });
        match s.set_boundaries(vec![vec![2.0, 1.0]]).unwrap_err() {
            Error::Param(p) => {
                assert_eq!((p.owner.as_str(), &p.param), ("node 'x'", &dim1));
                assert_eq!(p.expected, "strictly increasing numbers");
            }
            e => panic!("{e:?}"),
        }
        assert_eq!(discretizer(&s), &Discretize::EqualWidth { bins: vec![3] });
        s.set_boundaries(vec![vec![1.0, 2.0]]).unwrap();
        assert_eq!(
            discretizer(&s),
            &Discretize::Manual {
                boundaries: vec![vec![1.0, 2.0]]
            }
        );
        assert_eq!(parse_pca_variance("0.88").unwrap(), 0.88);
        assert_eq!(parse_pca_variance("90%").unwrap(), 0.9);
        assert_eq!(parse_pca_variance("90").unwrap(), 0.9);
        assert_eq!(parse_pca_variance("1").unwrap(), 1.0);
        for bad in ["0", "150", "-0.5", "x"] {
            match parse_pca_variance(bad) {
                Err(Error::Param(p)) => {
                    assert_eq!(
                        (p.param.as_str(), p.value),
                        ("PCA variance", format!("'{bad}'"))
                    )
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
        assert_eq!(parse_pca_components("3").unwrap(), 3);
        for bad in ["0", "2.5", "-1"] {
            match parse_pca_components(bad) {
                Err(Error::Param(p)) => assert_eq!(p.param, "PCA components", "{bad}"),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }
}
