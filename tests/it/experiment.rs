//! `bnlab experiment`: every experiment's quick run through the library, table shapes and
//! sane values; a CLI smoke test.

use bnlab::experiment::{self, Options, Report, Table};

use crate::common::{bnlab, root};

fn quick(name: &str) -> Report {
    let o = Options {
        quick: true,
        threads: 2,
        seed: 1,
        data_dir: root().join("data"),
    };
    experiment::run(name, &o).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn table<'a>(r: &'a Report, id: &str) -> &'a Table {
    r.table(id)
        .unwrap_or_else(|| panic!("{}: no table {id}", r.name))
}

/// Every cell of the columns whose header matches `pred` is a number in [0, 100].
fn percents_in_range(t: &Table, pred: impl Fn(&str) -> bool) {
    let mut seen = 0;
    for (k, c) in t.columns.iter().enumerate() {
        if !pred(c) {
            continue;
        }
        for row in &t.rows {
            if let Some(x) = row[k].as_f64() {
                assert!((0.0..=100.0).contains(&x), "{}: {c} = {x}", t.id);
                seen += 1;
            }
        }
    }
    assert!(seen > 0, "{}: no percentages checked", t.id);
}

#[test]
fn incinerator_quick_tables() {
    let r = quick("incinerator");
    let st = table(&r, "states");
    assert_eq!(st.rows.len(), 5);
    // Grids have exactly their product of bins: Eqb1 4 / 8, Eqb3 9 / 27, Eqb4 4 / 16.
    let num = |row: usize, col: &str| st.rows[row][st.column(col).unwrap()].as_f64().unwrap();
    assert_eq!((num(0, "E states"), num(0, "Min states")), (4.0, 8.0));
    assert_eq!((num(1, "E states"), num(1, "Min states")), (6.0, 18.0));
    assert_eq!((num(2, "E states"), num(2, "Min states")), (9.0, 27.0));
    assert_eq!((num(3, "E states"), num(3, "Min states")), (4.0, 16.0));
    let g = (num(4, "E states"), num(4, "Min states"));
    assert!(
        (1.0..=6.0).contains(&g.0) && (1.0..=6.0).contains(&g.1),
        "{g:?}"
    );
    let ex = table(&r, "exact_by_discretization");
    assert_eq!(ex.rows.len(), 5);
    assert_eq!(ex.columns[1..3], ["N=2000", "N=5000"]);
    percents_in_range(ex, |c| {
        c.starts_with("N=") || c.contains('%') || c == "all N"
    });
    let alg = table(&r, "exact_by_algorithm");
    assert_eq!(alg.rows.len(), 20, "10 learners × (Eqb3, Gcomp)");
    percents_in_range(alg, |c| c.starts_with("N=") || c == "all N");
    // GS with and without the cache learn the same DAGs.
    let shd = alg.column("mean SHD").unwrap();
    assert_eq!(alg.rows[1][shd], alg.rows[2][shd]);
    let w = table(&r, "within_k");
    percents_in_range(w, |c| c.starts_with('≤') || c == "SHD=0");
    for row in &w.rows {
        let v: Vec<f64> = row[2..].iter().map(|c| c.as_f64().unwrap()).collect();
        assert!(
            v.windows(2).all(|p| p[0] <= p[1]),
            "SHD ≤ k is monotone in k: {v:?}"
        );
    }
}

#[test]
fn car_quick_tables() {
    let r = quick("car");
    let m = table(&r, "edge_matrix_6000");
    assert_eq!(m.rows.len(), 12);
    assert_eq!(m.columns.len(), 13);
    percents_in_range(m, |c| c != "from \\ to");
    // Opposite directions of a pair share at most 100 % of the runs.
    for i in 0..12 {
        for j in 0..12 {
            if let (Some(a), Some(b)) = (m.rows[i][j + 1].as_f64(), m.rows[j][i + 1].as_f64()) {
                assert!(a + b <= 100.0 + 1e-9);
            }
        }
    }
    let s = table(&r, "summary");
    let shd = s.column("SHD").unwrap();
    let exact = s.column("exact").unwrap();
    for row in &s.rows {
        let d = row[shd].as_f64().unwrap();
        assert_eq!(d == 0.0, row[exact] == "yes".into());
    }
    // The single hc run is there (whether it recovers CAR depends on its seed's tie order).
    assert!(s.rows.iter().any(|r| r[0] == "hc (single run)".into()));
    assert_eq!(table(&r, "per_root").rows.len(), 12);
    percents_in_range(table(&r, "repeated"), |c| c == "% exact");
}

#[test]
fn insurance_quick_tables() {
    let r = quick("insurance");
    let l = table(&r, "learners");
    assert_eq!(l.rows.len(), 10, "9 learners and the true DAG");
    assert!(l.rows.iter().any(|r| r[0] == "ges".into()));
    let exact = l.rows.iter().find(|r| r[0] == "exact".into()).unwrap();
    assert_eq!(exact[1], "refused".into());
    assert!(l.notes.iter().any(|n| n.contains("above the limit")));
    let e = table(&r, "ensemble");
    let runs = e.column("runs").unwrap();
    assert!(e.rows.iter().all(|r| r[runs].as_f64() == Some(27.0)));
}

#[test]
fn grasp_quick_tables() {
    let r = quick("grasp");
    assert_eq!(table(&r, "nodes").rows.len(), 24);
    assert_eq!(table(&r, "study_actions").rows.len(), 7);
    assert_eq!(table(&r, "study_objects").rows.len(), 8);
    assert_eq!(table(&r, "study_constraints").rows.len(), 11);
    let acc = table(&r, "accuracy");
    percents_in_range(acc, |c| {
        ["accuracy", "handover", "pouring", "tooluse"].contains(&c)
    });
    for id in [
        "confusion_learned3",
        "confusion_learned_all",
        "confusion_expert",
        "confusion_truth",
        "confusion_nb",
        "confusion_tan",
    ] {
        let t = table(&r, id);
        assert_eq!(t.rows.len(), 3);
        for row in &t.rows {
            assert_eq!(row[1].as_f64(), Some(50.0), "50 test rows per task");
            let shares: f64 = row[2..5].iter().map(|c| c.as_f64().unwrap()).sum();
            let post: f64 = row[5..8].iter().map(|c| c.as_f64().unwrap()).sum();
            assert!((shares - 1.0).abs() < 1e-9, "{id}: {shares}");
            assert!((post - 1.0).abs() < 1e-9, "{id}: {post}");
        }
    }
    // In the true structure egpc is the one feature d-separated from the task.
    let rel = table(&r, "relevance");
    let col = rel.column("d-connected (truth)").unwrap();
    let no: Vec<&str> = rel
        .rows
        .iter()
        .filter(|r| r[col] == "no".into())
        .map(|r| match &r[0] {
            bnlab::experiment::Cell::Text(s) => s.as_str(),
            _ => "",
        })
        .collect();
    assert_eq!(no, ["egpc"]);
}

#[test]
fn beyond_quick_tables() {
    let r = quick("beyond");
    let t = table(&r, "incinerator_soft");
    assert_eq!(t.rows.len(), 6 * 7, "6 discretizations × 7 learners");
    percents_in_range(t, |c| c.starts_with("N=") || c == "all N");
    let car = table(&r, "car_variants");
    assert_eq!(
        car.columns.len(),
        7,
        "threshold + 4 variants + 2 undirected"
    );
    assert_eq!(car.rows.len(), 7);
}

#[test]
fn unknown_experiment_is_an_error() {
    let e = experiment::run("nope", &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope") && e.contains("incinerator"), "{e}");
}

#[test]
fn cli_car_quick_json() {
    let out = bnlab()
        .args([
            "experiment",
            "car",
            "--quick",
            "--json",
            "--threads",
            "2",
            "--data-dir",
        ])
        .arg(root().join("data"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["experiment"], "car");
    let ids: Vec<&str> = v["tables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [
            "edge_matrix_6000",
            "summary",
            "threshold_sweep",
            "per_root",
            "repeated"
        ]
    );
    assert_eq!(v["tables"][0]["rows"].as_array().unwrap().len(), 12);
}

#[test]
fn results_do_not_depend_on_threads() {
    let run = |threads| {
        let o = Options {
            quick: true,
            threads,
            seed: 5,
            data_dir: root().join("data"),
        };
        experiment::run("car", &o).unwrap()
    };
    let (a, b) = (run(1), run(2));
    for (x, y) in a.tables.iter().zip(&b.tables) {
        assert_eq!(x, y, "table {}", x.id);
    }
}

#[test]
fn study_ensemble_matches_the_runner() {
    use bnlab::ensemble::{Counting, EdgeMatrix, Roots, Subsets, Weighting};
    use bnlab::experiment::incinerator::{all_roots_runs, credit};
    let net = bnlab::network::bif::read_bif(root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, 3000, 9).unwrap();
    let runs = all_roots_runs(&data, 9).unwrap();
    let r = experiment::ensemble_run(
        &data,
        bnlab::learn::Algo::GsMwst(Default::default()),
        Roots::All,
        1,
        Subsets::All,
        9,
        1,
    )
    .unwrap();
    for c in [Counting::Dag, Counting::Equivalence] {
        for w in [Weighting::Uniform, Weighting::Score] {
            let ours = EdgeMatrix::from_runs(data.names().to_vec(), &credit(&runs, c), w).unwrap();
            let theirs = r.matrix(data.names().to_vec(), w, c).unwrap();
            assert_eq!(ours.share, theirs.share, "{c:?} {w:?}");
        }
    }
}
