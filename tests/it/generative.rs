//! Generative mixed models: sampling recovers the parameters, errors are clear, and the
//! committed data-set models load, sample and match their committed files.

use std::collections::BTreeSet;

use bnlab::network::generative::{GenerativeModel, SampleBlock};
use bnlab::network::sample::sample as sample_bn;
use ndarray::Array2;

use crate::common::{bnlab, root};

fn model(name: &str) -> GenerativeModel {
    GenerativeModel::read(root().join("data").join(name).join(format!("{name}.ron"))).unwrap()
}

fn parse_err(text: &str) -> String {
    GenerativeModel::parse("m.ron", text)
        .unwrap_err()
        .to_string()
}

/// A model with one Gaussian of each form: X (Full, 2-dim), Y (Diagonal, 3-dim),
/// Z (LowRank, 4-dim, k = 2).
const FORMS: &str = r#"
GenerativeModel(
    name: "forms",
    nodes: [
        (name: "A", states: ["a0", "a1"], cpt: [[0.4, 0.6]]),
        (name: "X", states: ["x0", "x1"], parents: ["A"], cpt: [[0.7, 0.3], [0.2, 0.8]],
         continuous: Some((dim: 2, gaussians: [
            Full(mean: [1.0, -2.0], cov: [[2.0, 0.8], [0.8, 1.0]]),
            Full(mean: [-3.0, 0.5], cov: [[0.5, -0.2], [-0.2, 0.3]]),
         ]))),
        (name: "Y", states: ["y0", "y1"], parents: ["X"], cpt: [[0.5, 0.5], [0.1, 0.9]],
         continuous: Some((dim: 3, gaussians: [
            Diagonal(mean: [0.0, 1.0, 2.0], var: [1.0, 0.25, 4.0]),
            Diagonal(mean: [5.0, 5.0, 5.0], var: [0.1, 0.2, 0.3]),
         ]))),
        (name: "Z", states: ["z0"], parents: [],  cpt: [[1.0]],
         continuous: Some((dim: 4, gaussians: [
            LowRank(mean: [1.0, 2.0, 3.0, 4.0],
                    loadings: [[1.0, 0.0], [0.5, 0.5], [0.0, 1.0], [-1.0, 0.3]], noise: 0.7),
         ]))),
        (name: "S", states: ["s0", "s1", "s2"], parents: ["A", "Y"],
         cpt: [[0.2, 0.3, 0.5], [0.6, 0.3, 0.1], [0.1, 0.1, 0.8], [0.3, 0.4, 0.3]]),
    ],
)
"#;

/// Checks every CPT row with enough data against its empirical frequencies (4 standard errors).
fn check_cpts(m: &GenerativeModel, rows: usize, seed: u64) {
    let (_, states) = m.sample_with_states(rows, seed).unwrap();
    let net = m.bayes_net();
    let card = net.cardinalities();
    let mut checked = 0;
    for v in 0..net.n() {
        let cpt = &net.cpts[v];
        let r = card[v];
        let q = cpt.configs(r);
        let mut counts = vec![0.0; q * r];
        for row in 0..rows {
            let mut config = 0;
            for &p in &cpt.parents {
                config = config * card[p] + states.codes(p).get(row);
            }
            counts[config * r + states.codes(v).get(row)] += 1.0;
        }
        for j in 0..q {
            let nj: f64 = counts[j * r..(j + 1) * r].iter().sum();
            if nj < 100.0 {
                continue;
            }
            for s in 0..r {
                let p = cpt.values[j * r + s];
                let phat = counts[j * r + s] / nj;
                let se = (p * (1.0 - p) / nj).sqrt();
                assert!(
                    (phat - p).abs() <= 4.0 * se + 1e-12,
                    "{}: P({}={} | {}) = {p}, estimated {phat} from {nj} rows",
                    m.name(),
                    net.variables[v].name,
                    net.variables[v].states[s],
                    net.config_label(v, j)
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 20, "only {checked} CPT entries had enough data");
}

#[test]
fn discrete_cpts_are_recovered_from_hidden_states() {
    check_cpts(&GenerativeModel::parse("forms", FORMS).unwrap(), 20_000, 3);
    check_cpts(&model("incinerator"), 20_000, 4);
}

#[test]
fn hidden_states_equal_a_forward_sample_of_the_skeleton() {
    let m = model("incinerator");
    let (table, states) = m.sample_with_states(500, 11).unwrap();
    assert_eq!(states, sample_bn(&m.to_bayes_net(), 500, 11).unwrap());
    // Observed discrete columns are the hidden-state columns of the same nodes.
    let obs = table.discrete().unwrap();
    assert_eq!(obs.names(), ["F", "W", "B", "C", "D", "Mout", "L"]);
    for v in 0..obs.n() {
        let w = states.require(obs.name(v)).unwrap();
        assert_eq!(obs.codes(v), states.codes(w));
    }
}

/// Sample mean and covariance of the rows of `x` selected by `keep`.
fn moments(x: &Array2<f64>, keep: &[bool]) -> (Vec<f64>, Array2<f64>, f64) {
    let d = x.ncols();
    let n = keep.iter().filter(|&&k| k).count() as f64;
    let mut mean = vec![0.0; d];
    for (row, _) in x.rows().into_iter().zip(keep).filter(|(_, &k)| k) {
        for i in 0..d {
            mean[i] += row[i] / n;
        }
    }
    let mut cov = Array2::zeros((d, d));
    for (row, _) in x.rows().into_iter().zip(keep).filter(|(_, &k)| k) {
        for i in 0..d {
            for j in 0..d {
                cov[[i, j]] += (row[i] - mean[i]) * (row[j] - mean[j]) / (n - 1.0);
            }
        }
    }
    (mean, cov, n)
}

#[test]
fn gaussian_moments_given_the_state_match() {
    let m = GenerativeModel::parse("forms", FORMS).unwrap();
    let (table, states) = m.sample_with_states(30_000, 5).unwrap();
    for name in ["X", "Y", "Z"] {
        let v = m.require(name).unwrap();
        let x = table.values(name).unwrap();
        assert_eq!(x.ncols(), m.dim(v));
        for s in 0..m.bayes_net().variables[v].cardinality() {
            let g = m.gaussian(v, s).unwrap();
            let keep: Vec<bool> = (0..table.rows())
                .map(|r| states.codes(v).get(r) == s)
                .collect();
            let (mean, cov, n) = moments(x, &keep);
            assert!(n > 3000.0, "{name} state {s}: {n} rows");
            let sigma = g.covariance();
            for i in 0..x.ncols() {
                let se = (sigma[[i, i]] / n).sqrt();
                assert!(
                    (mean[i] - g.mean()[i]).abs() <= 4.0 * se,
                    "{name} state {s} mean[{i}]: {} vs {}",
                    mean[i],
                    g.mean()[i]
                );
                for j in 0..x.ncols() {
                    let se = ((sigma[[i, i]] * sigma[[j, j]] + sigma[[i, j]].powi(2)) / n).sqrt();
                    assert!(
                        (cov[[i, j]] - sigma[[i, j]]).abs() <= 4.0 * se,
                        "{name} state {s} cov[{i}][{j}]: {} vs {}",
                        cov[[i, j]],
                        sigma[[i, j]]
                    );
                }
            }
        }
    }
    // The low-rank form's covariance is W Wᵀ + σ² I: entry [1][3] = 0.5·(−1) + 0.5·0.3.
    let z = m.gaussian(m.require("Z").unwrap(), 0).unwrap();
    assert!((z.covariance()[[1, 3]] - (-0.35)).abs() < 1e-12);
    assert!((z.covariance()[[0, 0]] - 1.49).abs() < 1e-12);
}

#[test]
fn same_seed_same_csv_other_seed_other_csv() {
    let m = model("incinerator");
    let a = m.sample(300, 9).unwrap().to_csv_string(6).unwrap();
    let b = m.sample(300, 9).unwrap().to_csv_string(6).unwrap();
    let c = m.sample(300, 10).unwrap().to_csv_string(6).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    let header = a.lines().next().unwrap();
    assert_eq!(header, "F,W,E.0,E.1,B,C,D,Min.0,Min.1,Min.2,Mout,L");
    assert_eq!(a.lines().count(), 301);
    // Numbers have at most 6 significant digits.
    let cell = a.lines().nth(1).unwrap().split(',').nth(2).unwrap();
    let digits = cell.chars().filter(char::is_ascii_digit).count();
    assert!(digits <= 7, "{cell}"); // a leading "0." adds one digit
}

#[test]
fn one_dimensional_node_is_a_single_column() {
    let m = GenerativeModel::parse(
        "m",
        r#"(name: "m", nodes: [(name: "q", states: ["lo", "hi"], cpt: [[0.5, 0.5]],
            continuous: Some((dim: 1, gaussians: [Diagonal(mean: [0.0], var: [1.0]),
                                                  Full(mean: [3.0], cov: [[0.5]])])))])"#,
    )
    .unwrap();
    assert_eq!(m.columns(), ["q"]);
    let t = m.sample(10, 1).unwrap();
    assert_eq!(t.header(), ["q"]);
    assert!(
        matches!(&t.blocks()[0], SampleBlock::Continuous { values, .. } if values.ncols() == 1)
    );
}

#[test]
fn malformed_models_give_clear_errors() {
    let ok = r#"(name: "m", nodes: [
        (name: "A", states: ["a0", "a1"], cpt: [[0.5, 0.5]]),
        (name: "X", states: ["x0", "x1"], parents: ["A"], cpt: [[0.5, 0.5], [0.1, 0.9]],
         continuous: Some((dim: 2, gaussians: [
            Full(mean: [0.0, 0.0], cov: [[1.0, 0.0], [0.0, 1.0]]),
            Full(mean: [1.0, 1.0], cov: [[1.0, 0.5], [0.5, 1.0]]),
         ]))),
    ])"#;
    GenerativeModel::parse("m.ron", ok).unwrap();
    let cases: Vec<(String, &[&str])> = vec![
        // Unknown field: RON error with line and column.
        (
            ok.replace("cpt: [[0.5, 0.5]]", "cpt: [[0.5, 0.5]], colour: 3"),
            &["m.ron:2:", "colour"],
        ),
        // Syntax error.
        (ok.replace("states: [\"a0\", \"a1\"]", "states: [\"a0\" \"a1\"]"), &["m.ron:2:"]),
        // Not positive definite.
        (
            ok.replace("[[1.0, 0.5], [0.5, 1.0]]", "[[1.0, 2.0], [2.0, 1.0]]"),
            &["'X'", "x1", "positive definite"],
        ),
        // Not symmetric.
        (
            ok.replace("[[1.0, 0.5], [0.5, 1.0]]", "[[1.0, 0.5], [0.4, 1.0]]"),
            &["'X'", "symmetric"],
        ),
        // Wrong dimension of a mean and of a covariance.
        (ok.replace("mean: [1.0, 1.0]", "mean: [1.0, 1.0, 1.0]"), &["'X'", "mean", "dim 2"]),
        (
            ok.replace("[[1.0, 0.5], [0.5, 1.0]]", "[[1.0, 0.5, 0.0], [0.5, 1.0, 0.0]]"),
            &["'X'", "cov", "2 rows of 2"],
        ),
        // Cycle.
        (
            ok.replace(
                "(name: \"A\", states: [\"a0\", \"a1\"], cpt: [[0.5, 0.5]])",
                "(name: \"A\", states: [\"a0\", \"a1\"], parents: [\"X\"], cpt: [[0.5, 0.5], [0.5, 0.5]])",
            ),
            &["m.ron", "cycle A -> X -> A"],
        ),
        // Row not summing to one, naming the configuration.
        (ok.replace("[0.1, 0.9]", "[0.1, 0.8]"), &["'X'", "A=a1", "sum"]),
        // Wrong number of rows.
        (ok.replace("cpt: [[0.5, 0.5], [0.1, 0.9]]", "cpt: [[0.5, 0.5]]"), &["'X'", "expected 2"]),
        // Unknown parent.
        (ok.replace("parents: [\"A\"]", "parents: [\"B\"]"), &["unknown parent 'B'"]),
        // One Gaussian per state.
        (
            ok.replace(
                "Full(mean: [1.0, 1.0], cov: [[1.0, 0.5], [0.5, 1.0]]),",
                "",
            ),
            &["'X'", "2 states but 1 gaussians"],
        ),
        // Numeric-looking labels of a discrete node.
        (ok.replace("[\"a0\", \"a1\"]", "[\"0\", \"1\"]"), &["'A'", "looks like a number"]),
        // Low-rank noise must be positive.
        (
            ok.replace(
                "Full(mean: [0.0, 0.0], cov: [[1.0, 0.0], [0.0, 1.0]])",
                "LowRank(mean: [0.0, 0.0], loadings: [[1.0], [1.0]], noise: 0.0)",
            ),
            &["'X'", "noise"],
        ),
    ];
    for (text, needles) in cases {
        let msg = parse_err(&text);
        for n in needles {
            assert!(msg.contains(n), "error {msg:?} should mention {n:?}");
        }
    }
}

#[test]
fn to_ron_round_trips() {
    for m in [
        model("incinerator"),
        model("grasp"),
        GenerativeModel::parse("forms", FORMS).unwrap(),
    ] {
        let again = GenerativeModel::parse("again", &m.to_ron()).unwrap();
        assert_eq!(again.spec(), m.spec());
    }
}

#[test]
fn incinerator_has_the_cowell_structure() {
    let m = model("incinerator");
    let names = m.names();
    assert_eq!(names, ["F", "W", "E", "B", "C", "D", "Min", "Mout", "L"]);
    // Arcs by the 1-based numbering of Cowell et al. (1999) p. 145.
    let want: BTreeSet<(usize, usize)> = [
        (1, 3),
        (2, 3),
        (2, 7),
        (2, 6),
        (3, 6),
        (4, 5),
        (4, 6),
        (6, 9),
        (6, 8),
        (7, 8),
    ]
    .into_iter()
    .map(|(a, b)| (a - 1, b - 1))
    .collect();
    let got: BTreeSet<(usize, usize)> = m.true_dag().edges().into_iter().collect();
    assert_eq!(got, want);
    let dims: Vec<usize> = (0..m.n()).map(|v| m.dim(v)).collect();
    assert_eq!(dims, [0, 0, 2, 0, 0, 0, 3, 0, 0]);
}

/// Eigenvalues of a symmetric matrix by cyclic Jacobi rotations, descending.
fn eigenvalues(mut a: Array2<f64>) -> Vec<f64> {
    let n = a.nrows();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[[i, j]].powi(2))
            .sum();
        let diag: f64 = (0..n).map(|i| a[[i, i]].powi(2)).sum();
        if off <= 1e-22 * diag {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[[p, q]];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[[q, q]] - a[[p, p]]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[[k, p]], a[[k, q]]);
                    a[[k, p]] = c * akp - s * akq;
                    a[[k, q]] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[[p, k]], a[[q, k]]);
                    a[[p, k]] = c * apk - s * aqk;
                    a[[q, k]] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut ev: Vec<f64> = (0..n).map(|i| a[[i, i]]).collect();
    ev.sort_by(|x, y| y.total_cmp(x));
    ev
}

#[test]
fn jacobi_eigenvalues_of_a_known_matrix() {
    // [[2, 1], [1, 2]] has eigenvalues 3 and 1.
    let ev = eigenvalues(ndarray::arr2(&[[2.0, 1.0], [1.0, 2.0]]));
    assert!(
        (ev[0] - 3.0).abs() < 1e-12 && (ev[1] - 1.0).abs() < 1e-12,
        "{ev:?}"
    );
}

#[test]
fn grasp_high_dimensional_nodes_reduce_to_few_components() {
    let m = model("grasp");
    let t = m.sample(3150, 2012).unwrap();
    for (name, dim) in [
        ("zern", 121),
        ("pzern", 121),
        ("shcv", 5),
        ("pshcv", 5),
        ("fcon", 4),
    ] {
        let x = t.values(name).unwrap();
        assert_eq!(x.ncols(), dim);
        let (_, cov, _) = moments(x, &vec![true; x.nrows()]);
        let ev = eigenvalues(cov);
        let total: f64 = ev.iter().sum();
        let mut acc = 0.0;
        let mut need = Vec::new();
        for target in [0.85, 0.90] {
            let k = ev
                .iter()
                .position(|e| {
                    acc += e;
                    acc >= target * total
                })
                .unwrap()
                + 1;
            acc = 0.0;
            need.push(k);
        }
        assert!(
            need.iter().all(|&k| (1..=6).contains(&k)),
            "{name}: components for 85 % / 90 % variance: {need:?}, eigenvalues {:?}",
            &ev[..8.min(ev.len())]
        );
    }
}

#[test]
fn grasp_ground_truth_as_documented() {
    let m = model("grasp");
    let names = m.names();
    assert_eq!(names.len(), 24);
    let dag = m.true_dag();
    assert_eq!(dag.edge_count(), 31);
    let id = |s: &str| m.require(s).unwrap();
    let task = id("task");
    // Markov blanket of the task: parents, children and the children's other parents.
    let mut mb: BTreeSet<usize> = dag.parents(task).iter().copied().collect();
    for &c in dag.children(task) {
        mb.insert(c);
        mb.extend(dag.parents(c).iter().filter(|&&p| p != task));
    }
    let mb: BTreeSet<&str> = mb.iter().map(|&v| names[v].as_str()).collect();
    assert_eq!(
        mb,
        ["dir", "fvol", "obcl", "shcl", "upos"]
            .into_iter()
            .collect()
    );
    // egpc is relevant to nothing about the task: it has no parents and its only child's
    // descendants are not the task's.
    assert!(dag.parents(id("egpc")).is_empty());
    assert!(!dag.has_path(id("egpc"), task) && !dag.has_path(task, id("fcon")));
    // Dimensions and discrete nodes as in data/grasp/README.md.
    let dims: Vec<(String, usize)> = (0..m.n()).map(|v| (names[v].clone(), m.dim(v))).collect();
    for (n, d) in [
        ("zern", 121),
        ("pzern", 121),
        ("size", 3),
        ("dir", 4),
        ("upos", 3),
    ] {
        assert!(dims.contains(&(n.to_string(), d)), "{n}");
    }
    for n in ["task", "obcl", "shcl", "pshcl", "isbx", "g1bx"] {
        assert!(!m.is_continuous(id(n)), "{n}");
    }
}

#[test]
fn grasp_truth_dot_is_the_generative_models_structure() {
    let m = model("grasp");
    let (names, dag) =
        bnlab::network::dot::read_structure(root().join("data/grasp/truth.dot")).unwrap();
    let arcs = |names: &[String], d: &bnlab::network::dag::Dag| {
        let mut v: Vec<(String, String)> = d
            .edges()
            .into_iter()
            .map(|(a, b)| (names[a].clone(), names[b].clone()))
            .collect();
        v.sort();
        v
    };
    let truth = arcs(&m.names(), &m.true_dag());
    assert_eq!(truth.len(), 31);
    assert_eq!(arcs(&names, &dag), truth);
}

#[test]
fn committed_grasp_csv_is_the_documented_sample() {
    let m = model("grasp");
    let fresh = m.sample(3150, 2012).unwrap().to_csv_string(4).unwrap();
    let committed = std::fs::read_to_string(root().join("data/grasp/grasp.csv")).unwrap();
    assert!(
        fresh == committed,
        "data/grasp/grasp.csv differs from `bnlab sample data/grasp/grasp.ron -n 3150 --seed 2012 --digits 4`"
    );
    // At least 50 test rows per task are available.
    let (_, states) = m.sample_with_states(3150, 2012).unwrap();
    let task = states.require("task").unwrap();
    for s in 0..3 {
        let n = (0..3150)
            .filter(|&r| states.codes(task).get(r) == s)
            .count();
        assert!(n > 500, "task state {s}: {n} rows");
    }
}

#[test]
fn expert_network_is_a_dag_over_grasp_nodes() {
    let (names, dag) =
        bnlab::network::dot::read_structure(root().join("data/grasp/expert.dot")).unwrap();
    let m = model("grasp");
    for n in &names {
        m.require(n).unwrap();
    }
    let got: BTreeSet<&str> = names.iter().map(String::as_str).collect();
    let want: BTreeSet<&str> = [
        "task", "fvol", "qeps", "size", "conv", "upos", "egpc", "dir",
    ]
    .into_iter()
    .collect();
    assert_eq!(got, want);
    assert_eq!(dag.edge_count(), 9);
    let id = |s: &str| names.iter().position(|n| n == s).unwrap();
    assert!(dag.has_edge(id("task"), id("fvol")) && dag.has_edge(id("egpc"), id("qeps")));
}

#[test]
fn car_network_parses_with_the_documented_structure() {
    let net = bnlab::network::bif::read_bif(root().join("data/car/car.bif")).unwrap();
    let names = [
        "BatteryAge",
        "Battery",
        "Starter",
        "Lights",
        "TurnsOver",
        "FuelPump",
        "FuelLine",
        "FuelSubsys",
        "Fuel",
        "Spark",
        "Starts",
        "Gauge",
    ];
    assert_eq!(net.names(), names);
    assert!(net.cardinalities().iter().all(|&r| r == 2));
    let want: BTreeSet<(usize, usize)> = [
        (1, 2),
        (2, 4),
        (2, 5),
        (3, 5),
        (6, 8),
        (7, 8),
        (8, 11),
        (9, 12),
        (10, 11),
    ]
    .into_iter()
    .map(|(a, b)| (a - 1, b - 1))
    .collect();
    let got: BTreeSet<(usize, usize)> = net.dag.edges().into_iter().collect();
    assert_eq!(got, want);
    // P(TurnsOver = no | Battery = bad, Starter = faulty) = 0.95.
    let v = net.require("TurnsOver").unwrap();
    let b = net.require("Battery").unwrap();
    let s = net.require("Starter").unwrap();
    let order: Vec<usize> = net.cpts[v].parents.clone();
    let states: Vec<usize> = order
        .iter()
        .map(|&p| if p == b || p == s { 1 } else { 0 })
        .collect();
    let j = net.config_index(v, &states);
    assert!((net.cpts[v].row(j, 2)[1] - 0.95).abs() < 1e-12);
}

#[test]
fn cli_samples_a_generative_model() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("inc.csv");
    let st = dir.path().join("states.csv");
    let model_path = root().join("data/incinerator/incinerator.ron");
    let o = bnlab()
        .args(["--json", "sample"])
        .arg(&model_path)
        .args(["-n", "200", "--seed", "7", "-o"])
        .arg(&out)
        .arg("--states")
        .arg(&st)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["columns"], 12);
    let want = model("incinerator")
        .sample(200, 7)
        .unwrap()
        .to_csv_string(6)
        .unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), want);
    let states = std::fs::read_to_string(&st).unwrap();
    assert_eq!(states.lines().next().unwrap(), "F,W,E,B,C,D,Min,Mout,L");
    // A malformed model is a user error (exit 1) naming the file and the problem.
    let bad = dir.path().join("bad.ron");
    std::fs::write(
        &bad,
        "(name: \"m\", nodes: [(name: \"A\", states: [\"a\"], cpt: [[0.5]])])",
    )
    .unwrap();
    let o = bnlab()
        .arg("sample")
        .arg(&bad)
        .args(["-n", "5", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.ron") && err.contains("'A'") && err.contains("sum"),
        "{err}"
    );
}
