//! PC-stable: hand-computed G² tests, independent data, and recovery of ASIA and CHILD.

use bnlab::data::Dataset;
use bnlab::learn::pc::{g2_test, pc, Colliders, PcParams};
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::compare::{compare_with_cpdag, cpdag_shd, skeleton_diff};
use bnlab::network::cpdag::{cpdag, Pdag};
use bnlab::network::sample::sample;
use bnlab::network::{BayesNet, Cpt, Variable};
use bnlab::score::{ScoreKind, Scorer};

fn yes_no(name: &str) -> Variable {
    Variable::new(name, vec!["yes".into(), "no".into()])
}

/// ASIA as in asia.bif (Lauritzen & Spiegelhalter 1988), built by hand.
pub fn asia() -> BayesNet {
    let names = [
        "asia", "tub", "smoke", "lung", "bronc", "either", "xray", "dysp",
    ];
    let vars = names.iter().map(|n| yes_no(n)).collect();
    let cpt = |parents: Vec<usize>, values: Vec<f64>| Cpt { parents, values };
    // Configurations row-major over the CPT's parents, last parent fastest.
    let cpts = vec![
        cpt(vec![], vec![0.01, 0.99]),
        cpt(vec![0], vec![0.05, 0.95, 0.01, 0.99]),
        cpt(vec![], vec![0.5, 0.5]),
        cpt(vec![2], vec![0.1, 0.9, 0.01, 0.99]),
        cpt(vec![2], vec![0.6, 0.4, 0.3, 0.7]),
        // either | lung, tub: (yes,yes) (yes,no) (no,yes) (no,no).
        cpt(vec![3, 1], vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0]),
        cpt(vec![5], vec![0.98, 0.02, 0.05, 0.95]),
        // dysp | bronc, either.
        cpt(vec![4, 5], vec![0.9, 0.1, 0.8, 0.2, 0.7, 0.3, 0.1, 0.9]),
    ];
    BayesNet::new("asia", vars, cpts).unwrap()
}

fn data(codes: Vec<Vec<usize>>, card: &[usize]) -> Dataset {
    let names = (0..codes.len()).map(|i| format!("X{i}")).collect();
    let states = card
        .iter()
        .map(|&r| (0..r).map(|s| s.to_string()).collect())
        .collect();
    Dataset::new(names, states, codes).unwrap()
}

/// Rows with the given (x, y, z) counts, in a fixed order.
fn table(cells: &[((usize, usize, usize), usize)]) -> Dataset {
    let (mut x, mut y, mut z) = (vec![], vec![], vec![]);
    for &((a, b, c), k) in cells {
        for _ in 0..k {
            x.push(a);
            y.push(b);
            z.push(c);
        }
    }
    data(vec![x, y, z], &[2, 2, 2])
}

/// chi-square(2) upper tail, in closed form.
fn chi2_sf_df2(x: f64) -> f64 {
    (-x / 2.0).exp()
}

#[test]
fn g2_on_a_hand_computed_table() {
    // x, y marginal test: n00 = 10, n01 = 20, n10 = 30, n11 = 40 (z ignored).
    let d = table(&[
        ((0, 0, 0), 10),
        ((0, 1, 0), 20),
        ((1, 0, 0), 30),
        ((1, 1, 0), 40),
    ]);
    // G² = 2 Σ n ln(n N / (n_x n_y)), N = 100, n_x = (30, 70), n_y = (40, 60).
    let expect = 2.0
        * (10.0 * (10.0 * 100.0 / (30.0 * 40.0f64)).ln()
            + 20.0 * (20.0 * 100.0 / (30.0 * 60.0f64)).ln()
            + 30.0 * (30.0 * 100.0 / (70.0 * 40.0f64)).ln()
            + 40.0 * (40.0 * 100.0 / (70.0 * 60.0f64)).ln());
    let t = g2_test(&d, 0, 1, &[]);
    assert!((t.g2 - expect).abs() < 1e-9, "{} vs {}", t.g2, expect);
    assert!((t.g2 - 0.804_348_6).abs() < 1e-6, "{}", t.g2);
    assert_eq!(t.df, 1.0);
    // p for chi2(1) at 0.8043486 = erfc(sqrt(G² / 2)) = 0.369796.
    assert!((t.p_value - 0.369_796_4).abs() < 1e-6, "{}", t.p_value);
    // Symmetric in x and y.
    let u = g2_test(&d, 1, 0, &[]);
    assert!((u.g2 - t.g2).abs() < 1e-9);
}

#[test]
fn g2_conditional_with_adjusted_degrees_of_freedom() {
    // Stratum z = 0: a dependent 2x2 table; stratum z = 1: y is always 0, so that stratum
    // contributes G² = 0 and (2 - 1)(1 - 1) = 0 degrees of freedom: df = 1, not 2.
    let d = table(&[
        ((0, 0, 0), 40),
        ((0, 1, 0), 10),
        ((1, 0, 0), 10),
        ((1, 1, 0), 40),
        ((0, 0, 1), 25),
        ((1, 0, 1), 25),
    ]);
    // Stratum 0: N = 100, all margins 50: G² = 2 (2·40 ln(40·100/2500) + 2·10 ln(10·100/2500)).
    let expect = 2.0 * (80.0 * (1.6f64).ln() + 20.0 * (0.4f64).ln());
    let t = g2_test(&d, 0, 1, &[2]);
    assert!((t.g2 - expect).abs() < 1e-9, "{} vs {}", t.g2, expect);
    assert!((t.g2 - 38.5490).abs() < 1e-3, "{}", t.g2);
    assert_eq!(t.df, 1.0);
    assert!(t.p_value < 1e-9);
    // Two full strata with the same table: G² doubles, df 2, p = exp(-G²/2).
    let d2 = table(&[
        ((0, 0, 0), 6),
        ((0, 1, 0), 4),
        ((1, 0, 0), 4),
        ((1, 1, 0), 6),
        ((0, 0, 1), 6),
        ((0, 1, 1), 4),
        ((1, 0, 1), 4),
        ((1, 1, 1), 6),
    ]);
    let one = 2.0 * (12.0 * (1.2f64).ln() + 8.0 * (0.8f64).ln());
    let t2 = g2_test(&d2, 0, 1, &[2]);
    assert!((t2.g2 - 2.0 * one).abs() < 1e-9);
    assert_eq!(t2.df, 2.0);
    assert!((t2.p_value - chi2_sf_df2(2.0 * one)).abs() < 1e-9);
}

#[test]
fn g2_with_one_hot_soft_weights_equals_hard() {
    let hard = table(&[
        ((0, 0, 0), 7),
        ((0, 1, 1), 3),
        ((1, 0, 1), 5),
        ((1, 1, 0), 9),
    ]);
    let mut soft = hard.clone();
    let rows = hard.rows();
    let mut w = ndarray::Array2::<f64>::zeros((rows, 2));
    for r in 0..rows {
        w[[r, hard.codes(1).get(r)]] = 1.0;
    }
    soft.set_soft(1, w).unwrap();
    let (a, b) = (g2_test(&hard, 0, 1, &[2]), g2_test(&soft, 0, 1, &[2]));
    assert!((a.g2 - b.g2).abs() < 1e-9 && a.df == b.df);
}

#[test]
fn independent_data_gives_no_edges() {
    // Five independent variables with 2-4 states, 20 000 rows.
    let card = [2usize, 3, 4, 2, 3];
    let vars: Vec<Variable> = card
        .iter()
        .enumerate()
        .map(|(i, &r)| Variable::new(format!("V{i}"), (0..r).map(|s| format!("s{s}")).collect()))
        .collect();
    let cpts = card
        .iter()
        .map(|&r| Cpt {
            parents: vec![],
            values: (0..r)
                .map(|s| (s + 1) as f64 / (r * (r + 1) / 2) as f64)
                .collect(),
        })
        .collect();
    let net = BayesNet::new("indep", vars, cpts).unwrap();
    let d = sample(&net, 20_000, 7).unwrap();
    let params = PcParams {
        alpha: 0.001,
        ..Default::default()
    };
    let out = pc(
        &d,
        &Constraints::default(),
        &params.check().unwrap(),
        &|| false,
    )
    .unwrap();
    assert_eq!(out.pdag.edge_count(), 0, "{:?}", out.pdag);
    // Level 0 only: one test per pair.
    assert_eq!(out.tests, 10);
    assert_eq!(out.sepsets.len(), 10);
    assert!(out.sepsets.values().all(|s| s.set.is_empty()));
}

#[test]
fn bad_alpha_is_a_clear_error() {
    let p = PcParams {
        alpha: 1.5,
        ..Default::default()
    };
    // Refused by the check, the only way to parameters `pc` runs with.
    let e = p.check().unwrap_err();
    assert_eq!(e.kind(), bnlab::ErrorKind::BadParameter, "{e}");
    assert!(e.to_string().contains("alpha"), "{e}");
}

/// What a PC run on sampled data got wrong.
struct Outcome {
    /// Skeleton pairs missed.
    missing: Vec<(usize, usize)>,
    /// Skeleton pairs added.
    extra: Vec<(usize, usize)>,
    /// SHD between the learned and the true CPDAG.
    shd: usize,
}

/// Runs PC through `Algo` on `rows` rows sampled from `net` with `seed`.
fn run(net: &BayesNet, rows: usize, seed: u64, params: PcParams) -> Outcome {
    let d = sample(net, rows, seed).unwrap();
    let scorer = Scorer::new(&d, ScoreKind::Bic);
    let cons = Constraints::default();
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let t = std::time::Instant::now();
    let r = Algo::Pc(params).learn(&ctx).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let learned = Pdag::from_edges(
        net.n(),
        &r.dag
            .edges()
            .into_iter()
            .filter(|&(a, b)| !r.undirected.contains(&(a.min(b), a.max(b))))
            .collect::<Vec<_>>(),
        &r.undirected,
    )
    .unwrap();
    let truth = cpdag(&net.dag);
    let diff = skeleton_diff(&learned, &truth).unwrap();
    let shd = cpdag_shd(&learned, &truth).unwrap();
    let c = compare_with_cpdag(&r.dag, &learned, &net.dag).unwrap();
    assert_eq!(c.cpdag_shd, shd);
    eprintln!(
        "PC on {} ({} rows): missing {:?}, extra {:?}, CPDAG-SHD {}, DAG SHD {}, {} tests, {:.2} s",
        net.name, rows, diff.missing, diff.extra, shd, c.shd, r.iterations, secs
    );
    // The returned DAG extends the returned CPDAG.
    assert_eq!(r.dag.edge_count(), learned.edge_count());
    Outcome {
        missing: diff.missing,
        extra: diff.extra,
        shd,
    }
}

#[test]
fn asia_skeleton_and_cpdag_recovered_from_50k_rows() {
    // Measured: no skeleton error and CPDAG-SHD 0 (seeds 1-10 all give the same).
    let o = run(&asia(), 50_000, 1, PcParams::default());
    assert!(o.missing.is_empty() && o.extra.is_empty());
    assert_eq!(o.shd, 0);
}

#[test]
fn asia_deterministic_node_loses_children_without_zero_df_rule() {
    // either = lung OR tub: given {lung, tub} every stratum has one value of either, the
    // test has 0 degrees of freedom and G² = 0. Taking that as independence removes
    // either - xray and either - dysp.
    let p = PcParams {
        inconclusive_zero_df: false,
        ..Default::default()
    };
    let o = run(&asia(), 50_000, 1, p);
    assert_eq!(o.missing, vec![(5, 6), (5, 7)]);
    assert!(o.extra.is_empty());
}

#[test]
fn constraints_are_honoured_on_asia() {
    let net = asia();
    let d = sample(&net, 20_000, 3).unwrap();
    let scorer = Scorer::new(&d, ScoreKind::Bic);
    // Forbid lung -> either (compelled in the truth), require smoke -> lung (reversible).
    let cons = Constraints {
        forbidden: vec![(3, 5)],
        required: vec![(2, 3)],
        max_parents: None,
    };
    let out = pc(&d, &cons, &PcParams::default().check().unwrap(), &|| false).unwrap();
    assert!(out.pdag.is_directed(5, 3) && out.pdag.is_directed(2, 3));
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let r = Algo::Pc(PcParams::default()).learn(&ctx).unwrap();
    assert!(cons.satisfied_by(&r.dag), "{:?}", r.dag);
    assert!((r.score - scorer.total(&r.dag)).abs() < 1e-9);
    // max-parents 1: dysp and either lose their weaker parent.
    let cap = Constraints {
        max_parents: Some(1),
        ..Default::default()
    };
    let ctx = LearnContext::new(&scorer, &cap).unwrap();
    let r = Algo::Pc(PcParams::default()).learn(&ctx).unwrap();
    assert!(cap.satisfied_by(&r.dag));
    assert_eq!(r.dag.edge_count(), 6);
    // Same data, same result.
    let again = Algo::Pc(PcParams::default()).learn(&ctx).unwrap();
    assert_eq!(again, r);
}

#[test]
fn child_skeleton_recovered_from_50k_rows() {
    // Measured: seed 1 adds DuctFlow - CardiacMixing (an extra skeleton edge) and has
    // CPDAG-SHD 3; seeds 2 and 3 recover CHILD's CPDAG exactly (not run, to stay fast).
    let net = bnlab::network::bif::read_bif(crate::common::network_path("child")).unwrap();
    let o = run(&net, 50_000, 1, PcParams::default());
    assert!(o.missing.is_empty());
    assert!(o.extra.len() <= 1, "{:?}", o.extra);
    assert!(o.shd <= 3, "{}", o.shd);
}

/// X (2 states), Z (3), Y (2), 3 000 rows built so that X ⊥ Y holds exactly both marginally
/// and given Z, while X and Y each depend strongly on Z: per stratum of Z (1 000 rows each)
/// P(X = 1) = 0.2, 0.8, 0.5 and P(Y = 1) = 0.2, 0.2, 0.8, independently, and the marginal
/// table (600, 900 / 600, 900) is the product of its margins (1 500 / 1 500, 1 200 / 1 800).
fn disputed_triple() -> Dataset {
    // (x, y) counts per z: (1,1), (1,0), (0,1), (0,0).
    let strata = [
        [40, 160, 160, 640],
        [160, 640, 40, 160],
        [400, 100, 400, 100],
    ];
    let (mut x, mut z, mut y) = (vec![], vec![], vec![]);
    for (zs, cells) in strata.iter().enumerate() {
        for (k, &(a, b)) in [(1, 1), (1, 0), (0, 1), (0, 0)].iter().enumerate() {
            for _ in 0..cells[k] {
                x.push(a);
                z.push(zs);
                y.push(b);
            }
        }
    }
    let states = |r: usize| (0..r).map(|s| s.to_string()).collect::<Vec<_>>();
    Dataset::new(
        vec!["X".into(), "Z".into(), "Y".into()],
        vec![states(2), states(3), states(2)],
        vec![x, z, y],
    )
    .unwrap()
}

#[test]
fn standard_pc_makes_a_collider_of_a_triple_the_rules_call_ambiguous() {
    let d = disputed_triple();
    // The hand-derived tests: X ⊥ Y with G² = 0 marginally and given Z (3 strata, df 3);
    // X - Z and Z - Y dependent marginally and given the third node.
    let (xy, xy_z) = (g2_test(&d, 0, 2, &[]), g2_test(&d, 0, 2, &[1]));
    assert!(xy.g2 < 1e-9 && xy.p_value > 0.999, "{xy:?}");
    assert!(
        xy_z.g2 < 1e-9 && xy_z.df == 3.0 && xy_z.p_value > 0.999,
        "{xy_z:?}"
    );
    for (a, b, s) in [
        (0, 1, vec![]),
        (0, 1, vec![2]),
        (1, 2, vec![]),
        (1, 2, vec![0]),
    ] {
        let t = g2_test(&d, a, b, &s);
        assert!(t.p_value < 1e-12, "{a} - {b} | {s:?}: {t:?}");
    }
    let run = |colliders| {
        let p = PcParams {
            colliders,
            ..Default::default()
        };
        pc(&d, &Constraints::default(), &p.check().unwrap(), &|| false).unwrap()
    };
    // Skeleton X - Z - Y, X - Y removed by the empty set (Z not in it): standard PC orients
    // the collider X -> Z <- Y.
    let standard = run(Colliders::Sepset);
    assert_eq!(standard.sepsets[&(0, 2)].set, Vec::<usize>::new());
    assert_eq!(standard.pdag.directed_edges(), vec![(0, 1), (2, 1)]);
    assert_eq!(standard.ambiguous, 0);
    // The separating sets among the final neighbours are {} and {Z}: Z is in exactly half,
    // which both rules call ambiguous, so nothing is oriented.
    for rule in [Colliders::Majority, Colliders::Conservative] {
        let o = run(rule);
        assert!(o.pdag.directed_edges().is_empty(), "{rule:?}: {:?}", o.pdag);
        assert_eq!(o.pdag.undirected_edges(), vec![(0, 1), (1, 2)], "{rule:?}");
        assert_eq!(o.ambiguous, 1, "{rule:?}");
    }
}

/// `learn --orient` reaches PC: on the same data, `standard` returns the collider and
/// `majority` / `conservative` the undirected triple (whose DAG extension has no collider).
#[test]
fn learn_orient_flag_selects_the_collider_rule() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("triple.csv");
    bnlab::data::csv::write_discrete(&disputed_triple(), std::fs::File::create(&csv).unwrap())
        .unwrap();
    let learn = |orient: &str| -> serde_json::Value {
        let o = crate::common::bnlab()
            .args([
                "learn", "--algo", "pc", "--json", "--orient", orient, "--data",
            ])
            .arg(&csv)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let pairs = |v: &serde_json::Value| -> Vec<(String, String)> {
        let mut p: Vec<(String, String)> = v
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|e| (e[0].as_str().unwrap().into(), e[1].as_str().unwrap().into()))
                    .collect()
            })
            .unwrap_or_default();
        p.sort();
        p
    };
    let s = |a: &str, b: &str| (a.to_string(), b.to_string());
    let standard = learn("standard");
    assert_eq!(pairs(&standard["edges"]), vec![s("X", "Z"), s("Y", "Z")]);
    assert!(standard.get("undirected").is_none(), "{standard}");
    for orient in ["majority", "conservative"] {
        let v = learn(orient);
        let und: Vec<(String, String)> = pairs(&v["undirected"])
            .into_iter()
            .map(|(a, b)| if a < b { (a, b) } else { (b, a) })
            .collect();
        let mut und = und;
        und.sort();
        assert_eq!(und, vec![s("X", "Z"), s("Y", "Z")], "{orient}: {v}");
        let edges = pairs(&v["edges"]);
        assert_eq!(edges.len(), 2, "{orient}: {v}");
        assert!(
            !(edges.contains(&s("X", "Z")) && edges.contains(&s("Y", "Z"))),
            "{orient}: the extension must add no collider: {v}"
        );
    }
    // The default is the majority rule.
    let o = crate::common::bnlab()
        .args(["learn", "--algo", "pc", "--json", "--data"])
        .arg(&csv)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["undirected"], learn("majority")["undirected"]);
}

/// A mixed generative model: A, B discrete, X, Y, Z 1-dimensional Gaussian, W a
/// 2-dimensional Gaussian; A -> B, A -> Y <- X (a v-structure), Y -> Z -> W.
const MIXED: &str = r#"GenerativeModel(
    name: "pc_mixed",
    nodes: [
        (name: "A", states: ["a0", "a1"], cpt: [[0.5, 0.5]]),
        (
            name: "B",
            states: ["b0", "b1", "b2"],
            parents: ["A"],
            cpt: [[0.6, 0.3, 0.1], [0.1, 0.3, 0.6]],
        ),
        (name: "X", clg: Some((dim: 1, regressions: [(intercept: [0.0], var: [1.0])]))),
        (
            name: "Y",
            parents: ["A", "X"],
            clg: Some((dim: 1, regressions: [
                (intercept: [0.0], coefficients: [[0.8]], var: [1.0]),
                (intercept: [1.5], coefficients: [[0.8]], var: [1.0]),
            ])),
        ),
        (
            name: "Z",
            parents: ["Y"],
            clg: Some((dim: 1, regressions: [(intercept: [1.0], coefficients: [[0.7]], var: [1.0])])),
        ),
        (
            name: "W",
            parents: ["Z"],
            clg: Some((dim: 2, regressions: [
                (intercept: [0.0, 2.0], coefficients: [[1.0], [-0.6]], var: [1.0, 0.5]),
            ])),
        ),
    ],
)"#;

/// `rows` sampled from [`MIXED`], through the preparation pipeline (CSV text, the mixed
/// reader, discrete and Gaussian node specs).
fn mixed_data(rows: usize, seed: u64) -> Dataset {
    use bnlab::data::csv::RawCsv;
    use bnlab::data::mixed::MixedTable;
    use bnlab::network::generative::GenerativeModel;
    use bnlab::prep::pipeline::prepare;
    use bnlab::prep::spec::{Columns, NodeSpec};
    let m = GenerativeModel::parse("pc_mixed.ron", MIXED).unwrap();
    let csv = m.sample(rows, seed).unwrap().to_csv_string(12).unwrap();
    let table =
        MixedTable::from_raw(&RawCsv::parse("pc_mixed.csv", csv.as_bytes()).unwrap()).unwrap();
    let mut specs = vec![NodeSpec::discrete("A"), NodeSpec::discrete("B")];
    specs.extend(["X", "Y", "Z", "W"].map(|n| NodeSpec::gaussian(n, Columns::Auto)));
    let d = prepare(&table, &specs, 0).unwrap().data;
    assert_eq!(d.gaussian_nodes().len(), 4);
    assert_eq!(d.gaussian(d.require("W").unwrap()).unwrap().len(), 2);
    d
}

type NamedEdges = std::collections::BTreeSet<(String, String)>;

/// The (directed, undirected) edges of a learned result by name, undirected ones sorted.
fn named_result(r: &bnlab::learn::LearnResult, names: &[String]) -> (NamedEdges, NamedEdges) {
    let directed = r
        .dag
        .edges()
        .iter()
        .filter(|&&(a, b)| !r.undirected.contains(&(a, b)) && !r.undirected.contains(&(b, a)))
        .map(|&(a, b)| (names[a].clone(), names[b].clone()))
        .collect();
    let undirected = r
        .undirected
        .iter()
        .map(|&(a, b)| {
            let (x, y) = (names[a].clone(), names[b].clone());
            if x < y {
                (x, y)
            } else {
                (y, x)
            }
        })
        .collect();
    (directed, undirected)
}

fn edge_set(edges: &[(&str, &str)]) -> NamedEdges {
    edges
        .iter()
        .map(|&(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

#[test]
fn pc_recovers_a_mixed_cpdag_in_any_column_order() {
    let data = mixed_data(5000, 7);
    let names = data.names().to_vec();
    // The CPDAG: the v-structure A -> Y <- X, then Meek's R1 down the chain; A - B stays.
    let want = (
        edge_set(&[("A", "Y"), ("X", "Y"), ("Y", "Z"), ("Z", "W")]),
        edge_set(&[("A", "B")]),
    );
    let o = pc(
        &data,
        &Constraints::default(),
        &PcParams::default().check().unwrap(),
        &|| false,
    )
    .unwrap();
    let id = |s: &str| data.require(s).unwrap();
    assert!(o.pdag.is_directed(id("A"), id("Y")) && o.pdag.is_directed(id("X"), id("Y")));
    assert_eq!(o.ambiguous, 0);
    let perms: [[usize; 6]; 3] = [[5, 4, 3, 2, 1, 0], [3, 0, 5, 1, 4, 2], [1, 2, 0, 4, 5, 3]];
    for colliders in [
        Colliders::Majority,
        Colliders::Sepset,
        Colliders::Conservative,
    ] {
        let algo = Algo::Pc(PcParams {
            colliders,
            ..Default::default()
        });
        let learn = |d: &Dataset| {
            let scorer = Scorer::new(d, ScoreKind::CgBic);
            let none = Constraints::default();
            let ctx = LearnContext::new(&scorer, &none).unwrap();
            algo.learn(&ctx).unwrap()
        };
        let base = learn(&data);
        assert_eq!(named_result(&base, &names), want, "{colliders:?}");
        for perm in perms {
            let pd = data.select_nodes(&perm);
            let r = learn(&pd);
            assert_eq!(
                named_result(&r, pd.names()),
                want,
                "{colliders:?} perm {perm:?}"
            );
            assert_eq!(r.score.to_bits(), base.score.to_bits(), "{colliders:?}");
            assert_eq!(r.iterations, base.iterations, "{colliders:?}");
        }
    }
}
