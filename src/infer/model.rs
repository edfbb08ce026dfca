//! A fitted network of either kind: discrete ([`Fitted`], a `BayesNet` with CPTs) or mixed
//! ([`ClgFitted`], a CLG network with Gaussian nodes). The session's fit, evaluate and
//! predict stages and the TUI hold one of these and call the kind's own functions, so a
//! session with Gaussian nodes goes through the same stages as a discretized one.

use crate::data::dataset::Dataset;
use crate::infer::classify::evaluate;
use crate::infer::clg_fit::{evaluate_clg, fit_clg, ClgFitOptions, ClgFitted};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::{fit, log_likelihood, Fitted, Prior};
use crate::infer::predict::{predict, predict_clg, Prediction};
use crate::network::clg::{ClgNetwork, LocalModel};
use crate::network::dag::Dag;
use crate::prep::observe::Observations;
use crate::Result;

/// A fitted network, discrete or mixed.
#[derive(Debug, Clone)]
pub enum FittedNet {
    /// Every node discrete: CPTs.
    Discrete(Fitted),
    /// Some node Gaussian: a CLG network.
    Mixed(ClgFitted),
}

impl FittedNet {
    /// Fits `dag` on `data`: CPTs when every node is discrete, else a CLG network
    /// ([`fit_clg`] with the default ridge).
    pub fn fit(data: &Dataset, dag: &Dag, prior: Prior) -> Result<FittedNet> {
        if data.has_gaussian() {
            Ok(FittedNet::Mixed(fit_clg(
                data,
                dag,
                prior,
                &ClgFitOptions::default(),
            )?))
        } else {
            Ok(FittedNet::Discrete(fit(data, dag, prior)?))
        }
    }

    /// The free parameters: CPT entries less one per row; for a Gaussian node per
    /// configuration `d` intercepts, `d · P` coefficients and `d (d + 1) / 2` covariance
    /// entries; for a discrete node with Gaussian parents per configuration `r − 1`
    /// probabilities and per cell `P` means and `P (P + 1) / 2` covariance entries.
    pub fn free_parameters(&self) -> usize {
        match self {
            FittedNet::Discrete(f) => f.net.free_parameters(),
            FittedNet::Mixed(f) => clg_free_parameters(&f.net),
        }
    }

    /// Parent configurations (cells, for the CG model) the training data never showed.
    pub fn unseen(&self) -> usize {
        match self {
            FittedNet::Discrete(f) => f.unseen.iter().sum(),
            FittedNet::Mixed(f) => f.unseen.iter().map(Vec::len).sum(),
        }
    }

    /// The log-likelihood of `data` under the network.
    pub fn log_likelihood(&self, data: &Dataset) -> Result<f64> {
        match self {
            FittedNet::Discrete(f) => log_likelihood(&f.net, data),
            FittedNet::Mixed(f) => crate::infer::clg_fit::clg_log_likelihood(&f.net, data),
        }
    }

    /// The confusion matrix of `target` on `test` ([`evaluate`] or [`evaluate_clg`]).
    pub fn evaluate(
        &self,
        test: &Dataset,
        target: &str,
        evidence: Option<&[String]>,
    ) -> Result<ConfusionMatrix> {
        match self {
            FittedNet::Discrete(f) => evaluate(&f.net, test, target, evidence),
            FittedNet::Mixed(f) => evaluate_clg(&f.net, test, target, evidence),
        }
    }

    /// Predictions of `target` for observed new rows ([`predict`] or [`predict_clg`]).
    pub fn predict(
        &self,
        obs: &Observations,
        target: &str,
        evidence: &[String],
    ) -> Result<Prediction> {
        match self {
            FittedNet::Discrete(f) => predict(&f.net, obs, target, evidence),
            FittedNet::Mixed(f) => predict_clg(&f.net, obs, target, evidence),
        }
    }

    /// The network as a file: BIF for a discrete network, the mixed-network RON
    /// ([`crate::network::clg`]) otherwise; with the file extension to use.
    pub fn to_file(&self) -> Result<(String, &'static str)> {
        match self {
            FittedNet::Discrete(f) => Ok((crate::network::bif::write_bif(&f.net), "bif")),
            FittedNet::Mixed(f) => Ok((f.net.to_ron()?, "ron")),
        }
    }

    /// Ridged fits (near-singular covariances), as lines for the user; empty for a
    /// discrete network.
    pub fn ridged(&self) -> Vec<String> {
        match self {
            FittedNet::Discrete(_) => Vec::new(),
            FittedNet::Mixed(f) => f
                .ridged
                .iter()
                .map(|r| {
                    let at = match (&r.configuration, &r.state) {
                        (None, _) => "pooled over every row".to_string(),
                        (Some(_), state) => {
                            let a: Vec<String> = r
                                .assignment
                                .iter()
                                .map(|(n, s)| format!("{n}={s}"))
                                .collect();
                            let mut t = a.join(", ");
                            if let Some(s) = state {
                                t.push_str(&format!(" (state {s})"));
                            }
                            t
                        }
                    };
                    format!(
                        "node '{}': a near-singular covariance at {at} ({} rows) was ridged",
                        r.node, r.rows
                    )
                })
                .collect(),
        }
    }
}

/// The free parameters of a CLG network (see [`FittedNet::free_parameters`]).
pub fn clg_free_parameters(net: &ClgNetwork) -> usize {
    (0..net.n())
        .map(|v| {
            let q = net.configs(v);
            let p = net.parent_columns(v);
            match (&net.node(v).model, net.cardinality(v), net.dims(v)) {
                (LocalModel::Table { .. }, Some(r), _) => q * (r - 1),
                (LocalModel::Mixture { .. }, Some(r), _) => {
                    q * (r - 1) + q * r * (p + p * (p + 1) / 2)
                }
                (_, _, Some(d)) => q * (d + d * p + d * (d + 1) / 2),
                _ => 0,
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::clg::ClgNet;

    #[test]
    fn free_parameters_count_every_kind_of_local_model() {
        let net = ClgNet::from_ron(
            "t.ron",
            r#"ClgNet(name: "t", nodes: [
                (name: "T", kind: Discrete(states: ["a", "b", "c"]), model: Table(values: [0.2, 0.3, 0.5])),
                (name: "Y", kind: Gaussian(dims: 2), discrete_parents: ["T"], model: Gaussian(regressions: [
                    (intercept: [0, 0], coefficients: [], covariance: [1, 0, 0, 1]),
                    (intercept: [0, 0], coefficients: [], covariance: [1, 0, 0, 1]),
                    (intercept: [0, 0], coefficients: [], covariance: [1, 0, 0, 1])])),
                (name: "B", kind: Discrete(states: ["x", "y"]), continuous_parents: ["Y"], model: Mixture(
                    probabilities: [0.5, 0.5],
                    gaussians: [(mean: [0, 0], covariance: [1, 0, 0, 1]), (mean: [1, 1], covariance: [1, 0, 0, 1])])),
            ])"#,
        )
        .unwrap();
        // T: 2; Y: 3 configurations × (2 intercepts + 3 covariance entries);
        // B: 1 probability + 2 cells × (2 means + 3 covariance entries).
        assert_eq!(clg_free_parameters(&net), 2 + 3 * 5 + (1 + 2 * 5));
    }
}
