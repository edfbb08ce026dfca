//! Conditional linear Gaussian (CLG) nodes of generative models: sampling recovers the
//! regressions, adding CLG nodes leaves the rest of a model's sample unchanged, errors
//! name the node and the regression, `to_ron` and `to_clg_network` are faithful, and
//! `bnlab sample` writes a CSV the mixed reader takes back.

use bnlab::data::mixed::MixedTable;
use bnlab::network::clg::LocalModel;
use bnlab::network::generative::{GenerativeModel, MixedSample, SampleBlock};
use bnlab::network::sample::sample as sample_bn;
use ndarray::Array2;

use crate::common::{bnlab, root};

fn clg_tiny() -> GenerativeModel {
    GenerativeModel::read(root().join("data/clg_tiny/clg_tiny.ron")).unwrap()
}

/// State codes of an observed discrete node.
fn codes<'a>(t: &'a MixedSample, name: &str) -> &'a [usize] {
    match t.block(name) {
        Some(SampleBlock::Discrete { codes, .. }) => codes,
        other => panic!("{name} is not discrete: {other:?}"),
    }
}

/// Inverse of a small symmetric positive-definite matrix (Gauss–Jordan).
fn inverse(mut a: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = a.len();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for c in 0..n {
        let p = a[c][c];
        assert!(p.abs() > 1e-12, "singular design");
        for j in 0..n {
            a[c][j] /= p;
            inv[c][j] /= p;
        }
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                for j in 0..n {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    inv
}

/// Least squares of every column of `y` on `[1, x]` over the selected rows: the
/// coefficients (`[intercept, slopes…]` per output), `(XᵀX)⁻¹`, the residual covariance
/// and the row count.
struct Fit {
    beta: Vec<Vec<f64>>,
    xtx_inv: Vec<Vec<f64>>,
    resid_cov: Vec<Vec<f64>>,
    n: f64,
}

fn ols(x: &Array2<f64>, y: &Array2<f64>, keep: &[bool]) -> Fit {
    let p = x.ncols() + 1;
    let d = y.ncols();
    let rows: Vec<usize> = (0..x.nrows()).filter(|&r| keep[r]).collect();
    let design = |r: usize, j: usize| if j == 0 { 1.0 } else { x[[r, j - 1]] };
    let mut xtx = vec![vec![0.0; p]; p];
    let mut xty = vec![vec![0.0; d]; p];
    for &r in &rows {
        for i in 0..p {
            for j in 0..p {
                xtx[i][j] += design(r, i) * design(r, j);
            }
            for k in 0..d {
                xty[i][k] += design(r, i) * y[[r, k]];
            }
        }
    }
    let xtx_inv = inverse(xtx);
    let beta: Vec<Vec<f64>> = (0..d)
        .map(|k| {
            (0..p)
                .map(|i| (0..p).map(|j| xtx_inv[i][j] * xty[j][k]).sum())
                .collect()
        })
        .collect();
    let n = rows.len() as f64;
    let mut resid_cov = vec![vec![0.0; d]; d];
    for &r in &rows {
        let e: Vec<f64> = (0..d)
            .map(|k| y[[r, k]] - (0..p).map(|j| beta[k][j] * design(r, j)).sum::<f64>())
            .collect();
        for a in 0..d {
            for b in 0..d {
                resid_cov[a][b] += e[a] * e[b] / (n - p as f64);
            }
        }
    }
    Fit {
        beta,
        xtx_inv,
        resid_cov,
        n,
    }
}

/// Checks a fit against a declared regression (intercept `a`, coefficients `b` as
/// `dim` rows, covariance `sigma`), every estimate within 4.5 standard errors.
fn check_fit(what: &str, fit: &Fit, a: &[f64], b: &[Vec<f64>], sigma: &Array2<f64>) {
    let d = a.len();
    assert!(fit.n > 2000.0, "{what}: only {} rows", fit.n);
    for k in 0..d {
        for (j, want) in std::iter::once(a[k])
            .chain(b.get(k).into_iter().flatten().copied())
            .enumerate()
        {
            let se = (sigma[[k, k]] * fit.xtx_inv[j][j]).sqrt();
            let got = fit.beta[k][j];
            assert!(
                (got - want).abs() <= 4.5 * se,
                "{what}: coefficient [{k}][{j}] estimated {got}, declared {want} (se {se})"
            );
        }
        for l in 0..d {
            let se = ((sigma[[k, k]] * sigma[[l, l]] + sigma[[k, l]].powi(2)) / fit.n).sqrt();
            let got = fit.resid_cov[k][l];
            assert!(
                (got - sigma[[k, l]]).abs() <= 4.5 * se,
                "{what}: residual cov [{k}][{l}] estimated {got}, declared {} (se {se})",
                sigma[[k, l]]
            );
        }
    }
}

#[test]
fn sampled_regressions_match_the_declared_ones_per_configuration() {
    let m = clg_tiny();
    let rows = 50_000;
    let t = m.sample(rows, 21).unwrap();
    assert_eq!(t.header(), ["A", "B", "X", "Y", "Z.0", "Z.1"]);
    let x = t.values("X").unwrap();
    let y = t.values("Y").unwrap();
    let z = t.values("Z").unwrap();
    assert_eq!((x.ncols(), y.ncols(), z.ncols()), (1, 1, 2));
    // X: a root, N(1, 2): its sample mean and variance.
    let n = rows as f64;
    let mean = x.column(0).sum() / n;
    let var = x.column(0).iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    assert!(
        (mean - 1.0).abs() <= 4.0 * (2.0 / n).sqrt(),
        "mean of X {mean}"
    );
    assert!(
        (var - 2.0).abs() <= 4.0 * 2.0 * (2.0 / n).sqrt(),
        "var of X {var}"
    );
    let root = ols(&Array2::zeros((rows, 0)), x, &vec![true; rows]);
    check_fit("X", &root, &[1.0], &[], &ndarray::arr2(&[[2.0]]));
    // Y on X, per state of A; Z on (X, Y), per state of B.
    let vy = m.require("Y").unwrap();
    let vz = m.require("Z").unwrap();
    let a = codes(&t, "A");
    let b = codes(&t, "B");
    let mut xy = Array2::zeros((rows, 2));
    xy.column_mut(0).assign(&x.column(0));
    xy.column_mut(1).assign(&y.column(0));
    for (v, parent, regressors, states) in [(vy, a, x.clone(), 2), (vz, b, xy, 3)] {
        let clg = m.clg(v).unwrap();
        assert_eq!(clg.regressions.len(), states);
        for c in 0..states {
            let keep: Vec<bool> = parent.iter().map(|&s| s == c).collect();
            let values = t.values(&m.names()[v]).unwrap();
            let fit = ols(&regressors, values, &keep);
            let reg = &clg.regressions[c];
            let what = format!("{} in configuration {c}", m.names()[v]);
            check_fit(
                &what,
                &fit,
                &reg.intercept,
                &reg.coefficients,
                &reg.covariance(),
            );
        }
    }
    // The slopes are far apart, so a sampler that ignored the configuration or the
    // regressors would fail: Y's slope is 0.8 given a0 and −0.5 given a1.
    let keep: Vec<bool> = a.iter().map(|&s| s == 1).collect();
    let fit = ols(x, y, &keep);
    assert!((fit.beta[0][1] + 0.5).abs() < 0.05, "{:?}", fit.beta);
}

/// FORMS-like model without CLG nodes, and the same with CLG nodes added (one with a
/// hidden-state parent, one a child of it); the added nodes are listed between old ones.
const BASE: &str = r#"GenerativeModel(name: "base", nodes: [
    (name: "A", states: ["a0", "a1"], cpt: [[0.4, 0.6]]),
    (name: "H", states: ["h0", "h1", "h2"], parents: ["A"],
     cpt: [[0.7, 0.2, 0.1], [0.1, 0.3, 0.6]],
     continuous: Some((dim: 2, gaussians: [
        Full(mean: [1.0, -2.0], cov: [[2.0, 0.8], [0.8, 1.0]]),
        Diagonal(mean: [0.0, 4.0], var: [0.5, 0.5]),
        LowRank(mean: [3.0, 3.0], loadings: [[1.0], [0.5]], noise: 0.3),
     ]))),
    /*CLG*/
    (name: "S", states: ["s0", "s1"], parents: ["H"], cpt: [[0.5, 0.5], [0.9, 0.1], [0.2, 0.8]]),
])"#;

const ADDED: &str = r#"
    (name: "W", parents: ["H"], clg: Some((dim: 1, regressions: [
        (intercept: [-5.0], var: [0.5]),
        (intercept: [0.0], var: [1.0]),
        (intercept: [5.0], var: [2.0]),
    ]))),
    (name: "V", parents: ["W", "S"], clg: Some((dim: 2, regressions: [
        (intercept: [0.0, 0.0], coefficients: [[1.0], [-1.0]], cov: [[1.0, 0.5], [0.5, 1.0]]),
        (intercept: [1.0, 1.0], coefficients: [[0.0], [2.0]], var: [0.1, 0.2]),
    ]))),
"#;

fn with_clg() -> GenerativeModel {
    GenerativeModel::parse("with.ron", &BASE.replace("/*CLG*/", ADDED)).unwrap()
}

#[test]
fn adding_clg_nodes_changes_nothing_else_in_the_sample() {
    let base = GenerativeModel::parse("base.ron", BASE).unwrap();
    let with = with_clg();
    assert_eq!(with.names(), ["A", "H", "W", "V", "S"]);
    let (tb, sb) = base.sample_with_states(2000, 8).unwrap();
    let (tw, sw) = with.sample_with_states(2000, 8).unwrap();
    // The hidden states are the skeleton's forward sample, the same with or without CLG
    // nodes (the skeleton is the same network), and CLG nodes have no states.
    assert_eq!(sb, sw);
    assert_eq!(sw, sample_bn(&with.to_bayes_net(), 2000, 8).unwrap());
    assert_eq!(sw.names(), ["A", "H", "S"]);
    assert_eq!(with.to_bayes_net(), base.to_bayes_net());
    for name in ["A", "H", "S"] {
        assert_eq!(tb.block(name), tw.block(name), "{name}");
    }
    // H's noise stream is 1 + its index, which it keeps; S moved from index 2 to 4 but is
    // discrete (no stream). The observed discrete data set is A and S.
    assert_eq!(tw.discrete().unwrap(), tb.discrete().unwrap());
    assert_eq!(tw.header(), ["A", "H.0", "H.1", "W", "V.0", "V.1", "S"]);
    // The structure has every arc; the skeleton's indices skip the CLG nodes.
    let arcs: Vec<(usize, usize)> = with.true_dag().edges();
    for (p, c) in [(0, 1), (1, 2), (2, 3), (4, 3), (1, 4)] {
        assert!(arcs.contains(&(p, c)), "{p} -> {c} in {arcs:?}");
    }
    assert_eq!(arcs.len(), 5);
    let skel: Vec<Option<usize>> = (0..5).map(|v| with.skeleton_index(v)).collect();
    assert_eq!(skel, [Some(0), Some(1), None, None, Some(2)]);
    assert!(with.is_clg(2) && with.is_continuous(2) && !with.is_clg(1));
    assert_eq!((with.dim(2), with.dim(3)), (1, 2));
    let (d, r) = with.clg_parents(3);
    assert_eq!((d, r), (&[4][..], &[2][..]));
}

#[test]
fn hidden_states_and_discrete_children_configure_clg_regressions() {
    let m = with_clg();
    let (t, states) = m.sample_with_states(30_000, 3).unwrap();
    let h = states.codes(states.require("H").unwrap());
    let w = t.values("W").unwrap();
    for (s, (mean, var)) in [(-5.0, 0.5), (0.0, 1.0), (5.0, 2.0)]
        .into_iter()
        .enumerate()
    {
        let keep: Vec<bool> = (0..t.rows()).map(|r| h.get(r) == s).collect();
        let fit = ols(&Array2::zeros((t.rows(), 0)), w, &keep);
        check_fit(
            &format!("W given H=h{s}"),
            &fit,
            &[mean],
            &[],
            &ndarray::arr2(&[[var]]),
        );
    }
    let sc = codes(&t, "S");
    let v = t.values("V").unwrap();
    let clg = m.clg(m.require("V").unwrap()).unwrap();
    for c in 0..2 {
        let keep: Vec<bool> = sc.iter().map(|&x| x == c).collect();
        let reg = &clg.regressions[c];
        let fit = ols(w, v, &keep);
        let what = format!("V given S=s{c}");
        check_fit(
            &what,
            &fit,
            &reg.intercept,
            &reg.coefficients,
            &reg.covariance(),
        );
    }
}

#[test]
fn to_ron_round_trips_clg_nodes() {
    for m in [clg_tiny(), with_clg()] {
        let text = m.to_ron();
        assert!(text.contains("clg: Some((dim: "), "{text}");
        let again = GenerativeModel::parse("again.ron", &text).unwrap();
        assert_eq!(again.spec(), m.spec());
        assert_eq!(again.to_ron(), text);
        assert_eq!(
            again.sample(50, 4).unwrap(),
            m.sample(50, 4).unwrap(),
            "{}",
            m.name()
        );
    }
    // A CLG node is written without states and cpt, with its regressions readable.
    let text = clg_tiny().to_ron();
    let y = &text[text.find("name: \"Y\"").unwrap()..text.find("name: \"Z\"").unwrap()];
    assert!(!y.contains("states") && !y.contains("cpt"), "{y}");
    assert!(
        y.contains("coefficients: [\n") && y.contains("[-0.5],"),
        "{y}"
    );
}

#[test]
fn to_clg_network_holds_the_declared_parameters() {
    let m = clg_tiny();
    let net = m.to_clg_network().unwrap();
    assert_eq!(net.names(), m.names());
    let sorted = |mut e: Vec<(usize, usize)>| {
        e.sort_unstable();
        e
    };
    assert_eq!(sorted(net.dag().edges()), sorted(m.true_dag().edges()));
    for v in 0..m.n() {
        let node = net.node(v);
        let spec = &m.spec().nodes[v];
        match (&node.model, &spec.clg) {
            (LocalModel::Table { values }, None) => {
                assert_eq!(net.states(v), spec.states);
                let want: Vec<f64> = spec.cpt.iter().flatten().copied().collect();
                assert_eq!(values, &want);
                assert_eq!(node.discrete_parents, spec.parents);
            }
            (LocalModel::Gaussian { regressions }, Some(c)) => {
                assert_eq!(net.dims(v), Some(c.dim));
                let (d, r) = m.clg_parents(v);
                assert_eq!(net.discrete_parents(v), d);
                assert_eq!(net.continuous_parents(v), r);
                assert_eq!(regressions.len(), c.regressions.len());
                let p = net.parent_columns(v);
                for (got, want) in regressions.iter().zip(&c.regressions) {
                    assert_eq!(got.intercept, want.intercept);
                    for i in 0..c.dim {
                        for j in 0..p {
                            assert_eq!(got.coefficients[i * p + j], want.coefficients[i][j]);
                        }
                        for j in 0..c.dim {
                            assert_eq!(got.covariance[i * c.dim + j], want.covariance()[[i, j]]);
                        }
                    }
                }
            }
            other => panic!("node {v}: {other:?}"),
        }
    }
    // Z's regression for B=b1 has a diagonal covariance and the coefficients of X and Y.
    let z = net.require("Z").unwrap();
    let LocalModel::Gaussian { regressions } = &net.node(z).model else {
        panic!()
    };
    assert_eq!(regressions[1].covariance, [0.25, 0.0, 0.0, 1.5]);
    assert_eq!(regressions[1].coefficients, [0.0, 2.0, 0.0, 0.0]);
    assert_eq!(net.names()[net.continuous_parents(z)[1]], "Y");
    // A root's regression has no coefficients.
    let LocalModel::Gaussian { regressions } = &net.node(2).model else {
        panic!()
    };
    assert!(regressions[0].coefficients.is_empty());
    // Hidden-state nodes have no ClgNet counterpart.
    let err = with_clg().to_clg_network().unwrap_err().to_string();
    assert!(err.contains("'H'") && err.contains("hidden-state"), "{err}");
}

#[test]
fn malformed_clg_nodes_give_clear_errors() {
    let ok = std::fs::read_to_string(root().join("data/clg_tiny/clg_tiny.ron")).unwrap();
    let msg = |text: &str| {
        GenerativeModel::parse("m.ron", text)
            .unwrap_err()
            .to_string()
    };
    let cases: Vec<(String, &[&str])> = vec![
        // One regression per configuration of the discrete parents.
        (
            ok.replace(
                "(intercept: [2.0], coefficients: [[-0.5]], cov: [[0.5]]), // A=a1",
                "",
            ),
            &["m.ron", "'Y'", "1 regressions, expected 2", "[A]"],
        ),
        // Wrong sizes.
        (
            ok.replace("intercept: [2.0]", "intercept: [2.0, 1.0]"),
            &["'Y'", "regression 1 (A=a1)", "intercept", "dim 1"],
        ),
        (
            ok.replace("coefficients: [[-0.5]]", "coefficients: [[-0.5, 1.0]]"),
            &["'Y'", "regression 1 (A=a1)", "coefficients", "1 rows (dim) of 1", "[X]"],
        ),
        (
            ok.replace("coefficients: [[1.0, 0.0], [0.5, -1.0]]", "coefficients: [[1.0, 0.0]]"),
            &["'Z'", "regression 0 (B=b0)", "2 rows (dim) of 2", "[X, Y]"],
        ),
        (
            ok.replace("coefficients: [[0.8]], ", ""),
            &["'Y'", "regression 0 (A=a0)", "coefficients"],
        ),
        (
            ok.replace("cov: [[1.0, 0.3], [0.3, 0.5]]", "cov: [[1.0, 0.3]]"),
            &["'Z'", "regression 0 (B=b0)", "cov must be 2 rows of 2"],
        ),
        (
            ok.replace("var: [0.25, 1.5]", "var: [0.25]"),
            &["'Z'", "regression 1 (B=b1)", "var has 1 entries"],
        ),
        // Not positive definite, not symmetric, non-positive variance.
        (
            ok.replace("cov: [[1.0, 0.3], [0.3, 0.5]]", "cov: [[1.0, 2.0], [2.0, 0.5]]"),
            &["'Z'", "regression 0 (B=b0)", "positive definite"],
        ),
        (
            ok.replace("cov: [[1.0, 0.3], [0.3, 0.5]]", "cov: [[1.0, 0.3], [0.2, 0.5]]"),
            &["'Z'", "regression 0", "symmetric"],
        ),
        (
            ok.replace("var: [2.0]", "var: [0.0]"),
            &["'X'", "regression 0 (no parents)", "var[0] = 0", "positive"],
        ),
        // Non-finite numbers.
        (
            ok.replace("intercept: [0.0, 1.0]", "intercept: [0.0, NaN]"),
            &["'Z'", "regression 0", "intercept entry 1", "finite"],
        ),
        (
            ok.replace("coefficients: [[0.8]]", "coefficients: [[inf]]"),
            &["'Y'", "regression 0", "coefficients entry 0", "finite"],
        ),
        (
            ok.replace("cov: [[1.0]]", "cov: [[inf]]"),
            &["'Y'", "regression 0", "cov entry 0", "finite"],
        ),
        // Covariance given twice or not at all.
        (
            ok.replace("var: [2.0]", "var: [2.0], cov: [[2.0]]"),
            &["'X'", "either cov or var"],
        ),
        (
            ok.replace("(intercept: [1.0], var: [2.0])", "(intercept: [1.0])"),
            &["'X'", "no covariance"],
        ),
        // dim 0, states or a cpt on a CLG node.
        (
            ok.replace("(name: \"X\", clg: Some((dim: 1,", "(name: \"X\", clg: Some((dim: 0,"),
            &["'X'", "dim must be at least 1"],
        ),
        (
            ok.replace("(name: \"X\", clg:", "(name: \"X\", states: [\"x\"], clg:"),
            &["'X'", "CLG node", "states"],
        ),
        (
            ok.replace("(name: \"X\", clg:", "(name: \"X\", cpt: [[1.0]], clg:"),
            &["'X'", "CLG node", "cpt"],
        ),
        // A discrete node with a CLG parent: the arc is named.
        (
            ok.replace("parents: [\"A\"],", "parents: [\"A\", \"X\"],"),
            &["'B'", "X -> B", "CLG"],
        ),
        // Unknown parent, cycle among CLG nodes.
        (
            ok.replace("parents: [\"A\", \"X\"]", "parents: [\"A\", \"Q\"]"),
            &["'Y'", "unknown parent 'Q'"],
        ),
        (
            ok.replace(
                "(name: \"X\", clg: Some((dim: 1, regressions: [(intercept: [1.0], var: [2.0])]))),",
                "(name: \"X\", parents: [\"Z\"], clg: Some((dim: 1, regressions: [\
                 (intercept: [1.0], coefficients: [[0.0, 0.0]], var: [2.0])]))),",
            ),
            &["m.ron", "cycle"],
        ),
        // Unknown field in a regression: a RON error with its line.
        (
            ok.replace("(intercept: [1.0], var: [2.0])", "(intercept: [1.0], var: [2.0], sd: 1.0)"),
            &["m.ron:", "sd"],
        ),
    ];
    for (text, needles) in cases {
        assert_ne!(text, ok, "the replacement for {needles:?} did not apply");
        let msg = msg(&text);
        for n in needles {
            assert!(msg.contains(n), "error {msg:?} should mention {n:?}");
        }
    }
}

#[test]
fn cli_sample_of_a_clg_model_reads_back_as_a_mixed_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clg.csv");
    let st = dir.path().join("states.csv");
    let o = bnlab()
        .args(["--json", "sample"])
        .arg(root().join("data/clg_tiny/clg_tiny.ron"))
        .args(["-n", "500", "--seed", "5", "-o"])
        .arg(&out)
        .arg("--states")
        .arg(&st)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["columns"], 6);
    let want = clg_tiny().sample(500, 5).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text, want.to_csv_string(6).unwrap());
    let t = MixedTable::read(&out).unwrap();
    assert_eq!(t.rows(), 500);
    let kinds: Vec<(&str, bool)> = t
        .columns()
        .iter()
        .map(|c| (c.name.as_str(), c.is_numeric()))
        .collect();
    assert_eq!(
        kinds,
        [
            ("A", false),
            ("B", false),
            ("X", true),
            ("Y", true),
            ("Z.0", true),
            ("Z.1", true)
        ]
    );
    let groups: Vec<(String, usize, bool)> = t
        .default_groups()
        .into_iter()
        .map(|g| (g.name, g.columns.len(), g.numeric))
        .collect();
    assert_eq!(groups[4], ("Z".to_string(), 2, true));
    assert_eq!(groups.len(), 5);
    // The numbers are the sample's, to 6 significant digits.
    let z = t.block(&[4, 5]).unwrap();
    let want_z = want.values("Z").unwrap();
    for (a, b) in z.iter().zip(want_z.iter()) {
        assert!((a - b).abs() <= 1e-5 * b.abs().max(1e-3), "{a} vs {b}");
    }
    // --states has the discrete skeleton only: CLG nodes have no states.
    let states = std::fs::read_to_string(&st).unwrap();
    assert_eq!(states.lines().next().unwrap(), "A,B");
}

#[test]
fn a_clg_nodes_noise_is_the_stream_of_its_index() {
    // A CLG root N(m, s²) at index v draws m + s z with z from stream 1 + v, exactly as a
    // one-state hidden-state node with a Diagonal Gaussian at the same index does.
    let model = |node: &str| {
        GenerativeModel::parse(
            "m.ron",
            &format!(
                r#"(name: "m", nodes: [(name: "A", states: ["a0", "a1"], cpt: [[0.5, 0.5]]),
                    {node}])"#
            ),
        )
        .unwrap()
    };
    let hidden = model(
        r#"(name: "Q", states: ["q"], cpt: [[1.0]],
            continuous: Some((dim: 2, gaussians: [Diagonal(mean: [1.0, -1.0], var: [4.0, 0.25])])))"#,
    );
    let clg = model(
        r#"(name: "Q", clg: Some((dim: 2, regressions: [(intercept: [1.0, -1.0], var: [4.0, 0.25])])))"#,
    );
    let a = hidden.sample(300, 12).unwrap();
    let b = clg.sample(300, 12).unwrap();
    assert_eq!(a.values("Q").unwrap(), b.values("Q").unwrap());
    // (A's column differs: the one-state node Q is part of the skeleton and its forward
    // sample draws Q's state too, the CLG node is not.)
    // And a full covariance draws intercept + L ε like a Full Gaussian.
    let hidden = model(
        r#"(name: "Q", states: ["q"], cpt: [[1.0]],
            continuous: Some((dim: 2, gaussians: [Full(mean: [0.5, 0.0], cov: [[2.0, 0.6], [0.6, 1.0]])])))"#,
    );
    let clg = model(
        r#"(name: "Q", clg: Some((dim: 2, regressions: [(intercept: [0.5, 0.0], cov: [[2.0, 0.6], [0.6, 1.0]])])))"#,
    );
    assert_eq!(
        hidden.sample(300, 13).unwrap().values("Q"),
        clg.sample(300, 13).unwrap().values("Q")
    );
}
