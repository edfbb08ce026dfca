//! Continuous nodes: mixed CSV, PCA, discretizers, soft weights, `bnlab discretize`.

use bnlab::data::csv::RawCsv;
use bnlab::data::mixed::MixedTable;
use bnlab::data::Dataset;
use bnlab::network::sample::rng_from_seed;
use bnlab::network::Dag;
use bnlab::prep::gmm::GmmParams;
use bnlab::prep::pipeline::NodeTransform;
use bnlab::prep::soft::normal_cdf;
use bnlab::prep::{parse_specs, prepare, read_specs, Components, FittedDiscretizer};
use bnlab::score::{family_counts, ScoreKind, Scorer};
use ndarray::Array2;
use rand::Rng;

use crate::common::bnlab;

fn table(text: &str) -> MixedTable {
    MixedTable::from_raw(&RawCsv::parse("t.csv", text.as_bytes()).unwrap()).unwrap()
}

/// A standard normal draw (Box–Muller).
fn normal<R: Rng>(rng: &mut R) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// Rows of a 3-component 2-D mixture with well-separated means; returns rows and labels.
fn mixture(n: usize, seed: u64) -> (Array2<f64>, Vec<usize>) {
    let means = [[-6.0, 0.0], [0.0, 6.0], [6.0, -2.0]];
    // Lower Cholesky factors of the covariances.
    let chol = [
        [[1.0, 0.0], [0.0, 1.0]],
        [[1.5, 0.0], [0.8, 0.6]],
        [[0.7, 0.0], [-0.5, 1.2]],
    ];
    let cum = [0.5, 0.8, 1.0];
    let mut rng = rng_from_seed(seed);
    let mut x = Array2::zeros((n, 2));
    let mut labels = Vec::with_capacity(n);
    for i in 0..n {
        let u: f64 = rng.random();
        let k = cum.iter().position(|&c| u < c).unwrap_or(2);
        let (a, b) = (normal(&mut rng), normal(&mut rng));
        let l = chol[k];
        x[[i, 0]] = means[k][0] + l[0][0] * a;
        x[[i, 1]] = means[k][1] + l[1][0] * a + l[1][1] * b;
        labels.push(k);
    }
    (x, labels)
}

fn csv_of(names: &[String], x: &Array2<f64>, extra: Option<(&str, &[String])>) -> String {
    let mut s = names.join(",");
    if let Some((n, _)) = extra {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (i, row) in x.outer_iter().enumerate() {
        let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        s.push_str(&cells.join(","));
        if let Some((_, l)) = extra {
            s.push(',');
            s.push_str(&l[i]);
        }
        s.push('\n');
    }
    s
}

#[test]
fn gmm_recovers_means_and_bic_picks_three() {
    let (x, _) = mixture(1200, 11);
    let g = GmmParams::new(Components::auto(6), 5).fit(&x).unwrap();
    assert_eq!(g.n_states(), 3, "BIC by k: {:?}", g.bic_by_k);
    let best = g
        .bic_by_k
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert_eq!(best.0, 3);
    assert_eq!(g.bic_by_k.len(), 6, "{:?}", g.bic_by_k);
    // Components are sorted by mean: (-6,0), (0,6), (6,-2).
    let want = [[-6.0, 0.0], [0.0, 6.0], [6.0, -2.0]];
    for (c, w) in want.iter().enumerate() {
        for (j, want) in w.iter().enumerate() {
            let got = g.means[[c, j]];
            assert!((got - want).abs() < 0.25, "mean {c},{j}: {got} vs {want}");
        }
    }
    for (c, w) in [0.5, 0.3, 0.2].iter().enumerate() {
        assert!(
            (g.weights[c] - w).abs() < 0.05,
            "weight {c}: {}",
            g.weights[c]
        );
    }
    // Covariance of component 1: L L^T = [[2.25, 1.2], [1.2, 1.0]].
    let c1 = g.covariances.index_axis(ndarray::Axis(0), 1);
    for (got, want) in c1.iter().zip([2.25, 1.2, 1.2, 1.0]) {
        assert!((got - want).abs() < 0.4, "cov: {got} vs {want}");
    }
    // Same seed, same fit; the fit is deterministic.
    let g2 = GmmParams::new(Components::auto(6), 5).fit(&x).unwrap();
    assert_eq!(g, g2);
}

#[test]
fn gmm_node_in_pipeline_labels_components() {
    let (x, labels) = mixture(600, 3);
    let names: Vec<String> = vec!["p.0".into(), "p.1".into()];
    let text = csv_of(&names, &x, None);
    let t = table(&text);
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "p", kind: Continuous(columns: Prefix("p."),
              discretize: Gmm(components: Fixed(3)), soft: Some(1.0)))]"#,
    )
    .unwrap();
    let p = prepare(&t, &specs, 9).unwrap();
    assert_eq!(p.data.states(0), ["c0", "c1", "c2"]);
    // Hard codes match the true component almost everywhere (components sorted by mean
    // follow the true order here).
    let agree = (0..600)
        .filter(|&r| p.data.codes(0).get(r) == labels[r])
        .count();
    assert!(agree >= 594, "{agree} of 600");
    // Soft weights are the posteriors: rows sum to one, and most rows are confident.
    let w = p.data.soft(0).unwrap();
    for row in w.outer_iter() {
        assert!((row.sum() - 1.0).abs() < 1e-12);
    }
    assert!(w.iter().any(|&v| v > 0.01 && v < 0.99));
    assert_eq!(p.reports[0].method, "gmm k=3 (fixed)");
}

#[test]
fn pca_matches_known_eigen_decomposition() {
    // u: all 16 sign patterns in 4 coordinates (mean 0, Σ u uᵀ = 16 I); x = Q diag(sd) u + m
    // with Q a Householder reflection, so cov(x) = Q diag(sd²) Qᵀ · 16/15.
    let sd = [4.0, 2.0, 1.0, 0.5];
    let v = [1.0, 2.0, -1.0, 0.5];
    let vv: f64 = v.iter().map(|a| a * a).sum();
    let q = Array2::from_shape_fn((4, 4), |(i, j)| {
        f64::from(u8::from(i == j)) - 2.0 * v[i] * v[j] / vv
    });
    let mut x = Array2::zeros((16, 4));
    for r in 0..16 {
        for i in 0..4 {
            let mut s = 3.0 * i as f64;
            for j in 0..4 {
                let u = if (r >> j) & 1 == 1 { 1.0 } else { -1.0 };
                s += q[[i, j]] * sd[j] * u;
            }
            x[[r, i]] = s;
        }
    }
    let names: Vec<String> = (0..4).map(|i| format!("v.{i}")).collect();
    let t = table(&csv_of(&names, &x, None));
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "v", kind: Continuous(reduce: Some(Pca(variance: 0.9)),
              discretize: EqualWidth(bins: [2])))]"#,
    )
    .unwrap();
    let p = prepare(&t, &specs, 0).unwrap();
    // Eigenvalues 16, 4, 1, 0.25 (× 16/15): 16/21.25 = 0.753 < 0.9 ≤ 20/21.25 = 0.941.
    assert_eq!(p.reports[0].dims, 2);
    let kept = p.reports[0].variance_kept.unwrap();
    assert!((kept - 20.0 / 21.25).abs() < 1e-12, "{kept}");
    let NodeTransform::Continuous { pca: Some(pca), .. } = &p.prepared.nodes[0].transform else {
        panic!("expected a PCA node");
    };
    let f = 16.0 / 15.0;
    for (got, s) in pca.eigenvalues.iter().zip(sd) {
        assert!((got - s * s * f).abs() < 1e-9, "{got} vs {}", s * s * f);
    }
    for j in 0..2 {
        let d = pca.components.column(j).dot(&q.column(j));
        assert!((d.abs() - 1.0).abs() < 1e-9, "axis {j}: {d}");
    }
    assert_eq!(p.data.cardinality(0), 4);
}

#[test]
fn equal_frequency_bins_hold_equal_counts() {
    let mut rng = rng_from_seed(4);
    let x = Array2::from_shape_fn((120, 2), |_| normal(&mut rng).exp());
    let names: Vec<String> = vec!["e.0".into(), "e.1".into()];
    let t = table(&csv_of(&names, &x, None));
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "e", kind: Continuous(discretize: EqualFrequency(bins: [4, 3])))]"#,
    )
    .unwrap();
    let p = prepare(&t, &specs, 0).unwrap();
    let counts = &p.reports[0].counts;
    assert_eq!(counts.len(), 12);
    // Marginals: 30 per bin of dimension 0, 40 per bin of dimension 1.
    let m0: Vec<usize> = (0..4)
        .map(|a| (0..3).map(|b| counts[a * 3 + b]).sum())
        .collect();
    let m1: Vec<usize> = (0..3)
        .map(|b| (0..4).map(|a| counts[a * 3 + b]).sum())
        .collect();
    assert_eq!(m0, vec![30; 4]);
    assert_eq!(m1, vec![40; 3]);
}

#[test]
fn manual_boundaries_and_names() {
    let t = table("m,task\n-2,a\n0.5,a\n1,b\n7,b\n3,a\n");
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "m", kind: Continuous(discretize: Manual(boundaries: [[0.0, 1.0, 5.0]]))),
            (name: "task", kind: Discrete)]"#,
    )
    .unwrap();
    let p = prepare(&t, &specs, 0).unwrap();
    let labels: Vec<&str> = (0..5).map(|r| p.data.label(r, 0)).collect();
    assert_eq!(labels, ["b0", "b1", "b2", "b3", "b2"]);
    assert_eq!(p.reports[0].method, "manual 4");
    assert!(p.reports[0].empty_states.is_empty());
}

/// Every score kind gives identical totals on two data sets for a few DAGs.
fn assert_same_scores(a: &Dataset, b: &Dataset) {
    let n = a.n();
    let dags = [
        Dag::new(n),
        Dag::from_edges(n, &[(0, 1)]).unwrap(),
        Dag::from_edges(n, &[(1, 0), (2, 0)]).unwrap(),
        Dag::from_edges(n, &[(0, 2), (1, 2), (0, 1)]).unwrap(),
    ];
    for kind in [
        ScoreKind::LogLik,
        ScoreKind::Bic,
        ScoreKind::Aic,
        ScoreKind::K2,
        ScoreKind::BDeu { ess: 10.0 },
    ] {
        for dag in &dags {
            let sa = Scorer::new(a, kind).total(dag);
            let sb = Scorer::new(b, kind).total(dag);
            assert_eq!(sa, sb, "{kind} on {:?}", dag.edges());
        }
    }
}

#[test]
fn soft_factor_zero_equals_hard() {
    let (x, labels) = mixture(300, 21);
    let task: Vec<String> = labels.iter().map(|&k| format!("t{}", k % 2)).collect();
    let names: Vec<String> = vec!["p.0".into(), "p.1".into()];
    let t = table(&csv_of(&names, &x, Some(("task", &task))));
    let spec = |disc: &str, soft: &str| {
        parse_specs(
            "s.ron",
            &format!(
                r#"[(name: "task", kind: Discrete),
                    (name: "p", kind: Continuous(discretize: {disc}, soft: {soft})),
                    (name: "q", kind: Continuous(columns: List(["p.1"]), discretize: EqualWidth(bins: [3]), soft: {soft}))]"#
            ),
        )
        .unwrap()
    };
    for disc in [
        "EqualWidth(bins: [3, 2])",
        "EqualFrequency(bins: [2])",
        "Gmm(components: Fixed(3))",
    ] {
        let hard = prepare(&t, &spec(disc, "None"), 2).unwrap().data;
        let zero = prepare(&t, &spec(disc, "Some(0.0)"), 2).unwrap().data;
        assert!(!hard.has_soft());
        assert!(zero.soft(1).is_some() && zero.soft(2).is_some());
        for v in 0..3 {
            for r in 0..300 {
                assert_eq!(hard.codes(v).get(r), zero.codes(v).get(r));
            }
        }
        assert_same_scores(&hard, &zero);
        // And a positive factor does change the scores.
        let soft = prepare(&t, &spec(disc, "Some(0.5)"), 2).unwrap().data;
        let dag = Dag::from_edges(3, &[(1, 0)]).unwrap();
        assert_ne!(
            Scorer::new(&hard, ScoreKind::Bic).total(&dag),
            Scorer::new(&soft, ScoreKind::Bic).total(&dag),
            "{disc}"
        );
    }
}

#[test]
fn soft_weights_rows_sum_to_one() {
    let (x, _) = mixture(200, 8);
    let names: Vec<String> = vec!["p.0".into(), "p.1".into()];
    let t = table(&csv_of(&names, &x, None));
    for disc in [
        "EqualWidth(bins: [3, 3])",
        "EqualFrequency(bins: [4, 2])",
        "Manual(boundaries: [[0.0], [-1.0, 1.0]])",
        "Gmm(components: Auto(max: 4))",
    ] {
        for f in [0.25, 1.0, 3.0] {
            let specs = parse_specs(
                "s.ron",
                &format!(r#"[(name: "p", kind: Continuous(discretize: {disc}, soft: Some({f})))]"#),
            )
            .unwrap();
            let p = prepare(&t, &specs, 1).unwrap();
            let w = p.data.soft(0).unwrap();
            assert_eq!(w.nrows(), 200);
            for row in w.outer_iter() {
                assert!((row.sum() - 1.0).abs() < 1e-12, "{disc} {f}: {}", row.sum());
                assert!(row.iter().all(|&v| v >= 0.0));
            }
            // Some rows are genuinely spread (tempering by 0.25 makes the well-separated
            // mixture's posteriors all but one-hot, so that case is skipped).
            if !(disc.starts_with("Gmm") && f < 1.0) {
                let spread = w
                    .outer_iter()
                    .filter(|r| r.iter().all(|&v| v < 0.999))
                    .count();
                assert!(spread > 0, "{disc} {f}");
            }
        }
    }
}

#[test]
fn fractional_counts_and_scores_by_hand() {
    // x with manual boundary 0 (bins (-inf,0), [0,inf)); range 4 over 2 bins → unit 2;
    // factor 0.5 → σ = 1. Weights of bin 0: Φ((0 − x)/1).
    let t = table("x,b\n-1,u\n0,u\n1,v\n3,v\n");
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "x", kind: Continuous(discretize: Manual(boundaries: [[0.0]]), soft: Some(0.5))),
            (name: "b", kind: Discrete)]"#,
    )
    .unwrap();
    let p = prepare(&t, &specs, 0).unwrap();
    let w0 = [normal_cdf(1.0), 0.5, normal_cdf(-1.0), normal_cdf(-3.0)];
    let w = p.data.soft(0).unwrap();
    for r in 0..4 {
        assert!((w[[r, 0]] - w0[r]).abs() < 1e-15, "row {r}");
        assert!((w[[r, 1]] - (1.0 - w0[r])).abs() < 1e-15, "row {r}");
    }
    // Counts of x | b: b=u rows 0,1; b=v rows 2,3.
    let n_u0 = w0[0] + w0[1];
    let n_v0 = w0[2] + w0[3];
    let c = family_counts(&p.data, 0, &[1]);
    let want = [n_u0, 2.0 - n_u0, n_v0, 2.0 - n_v0];
    for (got, want) in c.table.iter().zip(want) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    // BIC of x | b: LL − ½ ln 4 · (2 − 1)·2.
    let ll = |a: f64, n: f64| a * (a / n).ln();
    let ll_xb = ll(n_u0, 2.0) + ll(2.0 - n_u0, 2.0) + ll(n_v0, 2.0) + ll(2.0 - n_v0, 2.0);
    let dag = Dag::from_edges(2, &[(1, 0)]).unwrap();
    let bic = Scorer::new(&p.data, ScoreKind::Bic).node_scores(&dag);
    assert!((bic[0] - (ll_xb - 0.5 * 4f64.ln() * 2.0)).abs() < 1e-12);
    // BDeu(ess 1): α_j = 1/2, α_jk = 1/4 for q = 2 configurations of b.
    use statrs::function::gamma::ln_gamma;
    let fam = |n0: f64, n1: f64| {
        ln_gamma(0.5) - ln_gamma(0.5 + n0 + n1) + ln_gamma(0.25 + n0) - ln_gamma(0.25)
            + ln_gamma(0.25 + n1)
            - ln_gamma(0.25)
    };
    let bdeu = Scorer::new(&p.data, ScoreKind::BDeu { ess: 1.0 }).node_scores(&dag);
    let want = fam(n_u0, 2.0 - n_u0) + fam(n_v0, 2.0 - n_v0);
    assert!((bdeu[0] - want).abs() < 1e-10, "{} vs {want}", bdeu[0]);
    // The marginal of x alone: total soft mass per state.
    let m = family_counts(&p.data, 0, &[]);
    let s0: f64 = w0.iter().sum();
    assert!((m.table[0] - s0).abs() < 1e-12 && (m.table[1] - (4.0 - s0)).abs() < 1e-12);
}

#[test]
fn fitted_transforms_apply_to_new_rows() {
    let (x, _) = mixture(400, 5);
    let names: Vec<String> = vec!["p.0".into(), "p.1".into()];
    let all = table(&csv_of(&names, &x, None));
    let train_rows: Vec<usize> = (0..400).filter(|r| r % 4 != 0).collect();
    let train = all.take_rows(&train_rows);
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "p", kind: Continuous(reduce: Some(Pca(components: 2, scale: true)),
               discretize: Gmm(components: Auto(max: 5)), soft: Some(1.0))),
            (name: "w", kind: Continuous(columns: List(["p.1", "p.0"]), discretize: EqualFrequency(bins: [3])))]"#,
    )
    .unwrap();
    let p = prepare(&train, &specs, 17).unwrap();
    let applied = p.prepared.apply(&all).unwrap();
    assert_eq!(applied.rows(), 400);
    for (i, &r) in train_rows.iter().enumerate() {
        for v in 0..2 {
            assert_eq!(applied.codes(v).get(r), p.data.codes(v).get(i));
        }
        let (a, b) = (applied.soft(0).unwrap(), p.data.soft(0).unwrap());
        for s in 0..a.ncols() {
            assert!((a[[r, s]] - b[[i, s]]).abs() < 1e-12);
        }
    }
    assert!(matches!(
        &p.prepared.nodes[0].transform,
        NodeTransform::Continuous { discretizer: FittedDiscretizer::Gmm(g), .. } if g.n_states() == 3
    ));
    // Same seed ⇒ same result; the node order in the spec does not matter.
    let mut rev = specs.clone();
    rev.reverse();
    let q = prepare(&train, &rev, 17).unwrap();
    assert_eq!(q.prepared.nodes[1], p.prepared.nodes[0]);
}

#[test]
fn spec_errors_name_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("spec.ron");
    std::fs::write(
        &path,
        "[\n  (name: \"a\", kind: Discrete),\n  (name: \"b\", kind: Continuous(discretize: EqualWidht(bins: [2]))),\n]\n",
    )
    .unwrap();
    let e = read_specs(&path).unwrap_err().to_string();
    let prefix = format!("{}:3:", path.display());
    assert!(e.starts_with(&prefix), "{e}");
    assert!(e.contains("EqualWidht"), "{e}");
}

#[test]
fn bad_cells_name_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("raw.csv");
    std::fs::write(&path, "a,b,c\n1,2,x\n3,nan,y\n").unwrap();
    let e = MixedTable::read(&path).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:3:2: b:", path.display())), "{e}");
    std::fs::write(&path, "a,b,c\n1,2,x\n3,4,\n").unwrap();
    let e = MixedTable::read(&path).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:3:3: c:", path.display())), "{e}");
    std::fs::write(&path, "a,b,c\n1,-inf,x\n3,4,y\n").unwrap();
    let e = MixedTable::read(&path).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:2:2: b:", path.display())), "{e}");
}

#[test]
fn constant_column_warns_and_node_still_works() {
    let t = table("k.0,k.1\n1,5\n2,5\n3,5\n4,5\n");
    let specs = parse_specs(
        "s.ron",
        r#"[(name: "k", kind: Continuous(discretize: EqualWidth(bins: [2, 2]), soft: Some(0.5)))]"#,
    )
    .unwrap();
    let p = prepare(&t, &specs, 0).unwrap();
    assert!(
        p.warnings.iter().any(|w| w.contains("'k.1' is constant")),
        "{:?}",
        p.warnings
    );
    // The constant dimension puts every row in its upper bin; the other dimension splits 2/2.
    assert_eq!(p.reports[0].counts, vec![0, 2, 0, 2]);
    let w = p.data.soft(0).unwrap();
    assert_eq!(w[[0, 0]], 0.0);
    assert!((w.row(0).sum() - 1.0).abs() < 1e-12);
}

#[test]
fn cli_discretize_writes_labels_and_weights() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("raw.csv");
    let spec = dir.path().join("spec.ron");
    let out = dir.path().join("d.csv");
    let weights = dir.path().join("w.csv");
    let (x, labels) = mixture(150, 2);
    let task: Vec<String> = labels.iter().map(|k| format!("k{k}")).collect();
    let names: Vec<String> = vec!["z.0".into(), "z.1".into()];
    std::fs::write(&raw, csv_of(&names, &x, Some(("task", &task)))).unwrap();
    std::fs::write(
        &spec,
        r#"[ (name: "task", kind: Discrete),
             (name: "z", kind: Continuous(columns: Prefix("z."), discretize: EqualWidth(bins: [2, 2]), soft: Some(0.3))) ]"#,
    )
    .unwrap();
    let o = bnlab()
        .args(["discretize", "--json", "--seed", "3", "--data"])
        .arg(&raw)
        .arg("--spec")
        .arg(&spec)
        .arg("-o")
        .arg(&out)
        .arg("--weights")
        .arg(&weights)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["rows"], 150);
    assert_eq!(j["nodes"][1]["name"], "z");
    assert_eq!(j["nodes"][1]["states"].as_array().unwrap().len(), 4);
    let d = bnlab::data::csv::read_discrete(&out, None).unwrap();
    assert_eq!(d.names(), ["task", "z"]);
    assert_eq!(d.rows(), 150);
    let w = std::fs::read_to_string(&weights).unwrap();
    let mut lines = w.lines();
    assert_eq!(lines.next().unwrap(), "z=b0.0,z=b0.1,z=b1.0,z=b1.1");
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    assert!((first.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    // A bad spec exits 1 naming the file and line.
    std::fs::write(
        &spec,
        "[ (name: \"z\", kind: Continuous(discretize: Gmm(components: Fixed(2)), extra: 1)) ]",
    )
    .unwrap();
    let o = bnlab()
        .args(["discretize", "--data"])
        .arg(&raw)
        .arg("--spec")
        .arg(&spec)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{}:1:", spec.display())) && err.contains("extra"),
        "{err}"
    );
}
