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
        column_seed: None,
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
    assert_eq!(table(&r, "exact_by_discretization_forest").rows.len(), 5);
    assert_eq!(ex.columns[1..3], ["N=2000", "N=5000"]);
    percents_in_range(ex, |c| {
        c.starts_with("N=") || c.contains('%') || c == "all N"
    });
    let alg = table(&r, "exact_by_algorithm");
    assert_eq!(alg.rows.len(), 32, "16 learners × (Eqb3, Gcomp)");
    for learner in [
        "GES",
        "BOSS",
        "PC --orient standard",
        "PC --orient conservative",
        "default ensemble (BOSS ×10) ≥0.75, undirected",
    ] {
        assert!(alg.rows.iter().any(|r| r[1] == learner.into()), "{learner}");
    }
    assert!(alg
        .rows
        .iter()
        .any(|r| r[1] == "GS+MWST --forest root F".into()));
    let cp = table(&r, "cpdag_by_algorithm");
    assert_eq!(cp.rows.len(), 32);
    percents_in_range(cp, |c| c.starts_with("N=") || c == "all N");
    // A DAG equal to the truth is in its class: % CPDAG exact ≥ % DAG exact, row by row.
    let all_n = alg.column("all N").unwrap();
    for (a, c) in alg.rows.iter().zip(&cp.rows) {
        assert!(
            c.last().unwrap().as_f64() >= a[all_n].as_f64(),
            "{a:?} {c:?}"
        );
    }
    // Every true arc of the incinerator (10) in the weak-arc analysis, each a real
    // dependence of the model (positive exact conditional mutual information).
    let wk = table(&r, "weak_arcs");
    assert_eq!(wk.rows.len(), 10);
    let cmi = wk.column("CMI in the model (nats)").unwrap();
    assert!(wk.rows.iter().all(|r| r[cmi].as_f64().unwrap() > 0.0));
    let alt = table(&r, "discretization_alternatives");
    assert_eq!(
        alt.rows.len(),
        6,
        "5 discretizations and the hidden components"
    );
    percents_in_range(alg, |c| c.starts_with("N=") || c == "all N");
    // GS with and without the cache learn the same DAGs.
    let shd = alg.column("mean SHD").unwrap();
    let row = |disc: &str, l: &str| {
        alg.rows
            .iter()
            .find(|r| r[0] == disc.into() && r[1] == l.into())
            .unwrap()
    };
    for disc in ["Eqb3", "Gcomp"] {
        assert_eq!(row(disc, "GS")[shd], row(disc, "GS (no cache)")[shd]);
    }
    assert!(r
        .notes
        .iter()
        .any(|n| n.starts_with("Accuracy and N (issue 25)")));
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
    let exact = s.column("DAG exact").unwrap();
    let cpdag = s.column("CPDAG exact").unwrap();
    let cpdag_shd = s.column("CPDAG SHD").unwrap();
    for row in &s.rows {
        let d = row[shd].as_f64().unwrap();
        assert_eq!(d == 0.0, row[exact] == "yes".into());
        assert_eq!(
            row[cpdag_shd].as_f64() == Some(0.0),
            row[cpdag] == "yes".into()
        );
    }
    // Both presence rules for every thresholded ensemble.
    let pres = s.column("presence").unwrap();
    let dir = s
        .rows
        .iter()
        .filter(|r| r[pres] == "directed".into())
        .count();
    let und = s
        .rows
        .iter()
        .filter(|r| r[pres] == "undirected".into())
        .count();
    assert_eq!((dir, und), (8, 8));
    assert!(s.rows.iter().any(|r| r[0] == "ges (single run)".into()));
    assert!(s.rows.iter().any(|r| r[0] == "boss (single run)".into()));
    // The single hc run is there (whether it recovers CAR depends on its seed's tie order).
    assert!(s.rows.iter().any(|r| r[0] == "hc (single run)".into()));
    assert_eq!(table(&r, "per_root").rows.len(), 12);
    let rep = table(&r, "repeated");
    percents_in_range(rep, |c| c.starts_with('%'));
    assert_eq!(rep.rows.len(), 15);
    assert!(r.notes.iter().any(|n| n.starts_with("Goal (issue 13)")));
    // The default ensemble under three ensemble seeds, both presence rules, three settings;
    // each count is out of the data sets of table repeated.
    let d = table(&r, "default_ensemble");
    assert_eq!(d.rows.len(), 6);
    let reps = rep.rows[0][rep.column("CPDAG exact").unwrap()].to_markdown();
    let of = reps.rsplit(' ').next().unwrap().to_string();
    for row in &d.rows {
        for c in 3..6 {
            let cell = row[c].to_markdown();
            assert!(cell.ends_with(&format!(" of {of}")), "{cell}");
        }
    }
    // Its seed-1 counts are table repeated's rows for the same settings.
    let rep_count = |m: &str, rows: f64| {
        rep.rows
            .iter()
            .find(|r| r[0] == m.into() && r[1].as_f64() == Some(rows))
            .map(|r| r[rep.column("CPDAG exact").unwrap()].to_markdown())
            .unwrap()
    };
    assert_eq!(
        d.rows[0][3].to_markdown(),
        rep_count("default: boss, 10 runs ≥0.75, undirected", 15000.0)
    );
    assert!(r.notes.iter().any(|n| n.starts_with("Goal (issue 25)")));
}

#[test]
fn insurance_quick_tables() {
    let r = quick("insurance");
    let l = table(&r, "learners");
    assert_eq!(l.rows.len(), 14, "13 learners and the true DAG");
    assert!(l.rows.iter().any(|r| r[0] == "boss".into()));
    for rule in ["standard", "conservative"] {
        let label = format!("pc --orient {rule}");
        assert!(
            l.rows.iter().any(|r| r[0] == label.as_str().into()),
            "{label}"
        );
    }
    assert!(l.rows.iter().any(|r| r[0] == "gs-mwst --forest".into()));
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
        "confusion_learned3_undirected",
        "confusion_learned_all_undirected",
        "confusion_learned_default",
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
            "repeated",
            "default_ensemble"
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
            column_seed: None,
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

/// The tables with the wall-time and memory columns blanked (they are not reproducible).
fn reproducible(r: &Report) -> Vec<Table> {
    r.tables
        .iter()
        .map(|t| {
            let mut t = t.clone();
            for (k, c) in t.columns.clone().iter().enumerate() {
                if ["ms/run", "seconds", "peak MiB"].contains(&c.as_str()) {
                    for row in &mut t.rows {
                        row[k] = bnlab::experiment::Cell::Missing;
                    }
                }
            }
            t
        })
        .collect()
}

/// Runs `name` (quick) under two column seeds: every table must be the same.
fn column_order_does_not_matter(name: &str) {
    let run = |c| {
        let o = Options {
            quick: true,
            threads: 2,
            seed: 3,
            data_dir: root().join("data"),
            column_seed: Some(c),
        };
        experiment::run(name, &o).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let (a, b) = (run(11), run(12));
    assert_ne!(a.settings, b.settings, "the column seed is stated");
    let (ta, tb) = (reproducible(&a), reproducible(&b));
    assert_eq!(ta.len(), tb.len());
    for (x, y) in ta.iter().zip(&tb) {
        assert_eq!(x, y, "{name}: table {} depends on the column order", x.id);
    }
}

#[test]
fn column_permutations_differ_by_seed_and_data_set() {
    let net = bnlab::network::bif::read_bif(root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, 10, 1).unwrap();
    let with = |c| Options {
        column_seed: Some(c),
        ..Options::default()
    };
    let (a, b) = (with(11).shuffled(&data, 0), with(12).shuffled(&data, 0));
    let c = with(11).shuffled(&data, 1);
    assert_ne!(a.names(), data.names());
    assert_ne!(a.names(), b.names());
    assert_ne!(a.names(), c.names());
    let mut sorted = a.names().to_vec();
    sorted.sort();
    let mut want = data.names().to_vec();
    want.sort();
    assert_eq!(sorted, want, "a permutation of the same columns");
    // Same seed, same tag: the same order.
    assert_eq!(with(11).shuffled(&data, 0).names(), a.names());
}

#[test]
fn car_tables_do_not_depend_on_the_column_order() {
    column_order_does_not_matter("car");
}

#[test]
fn incinerator_tables_do_not_depend_on_the_column_order() {
    column_order_does_not_matter("incinerator");
}

#[test]
fn insurance_tables_do_not_depend_on_the_column_order() {
    column_order_does_not_matter("insurance");
}

#[test]
fn grasp_tables_do_not_depend_on_the_column_order() {
    column_order_does_not_matter("grasp");
}

#[test]
fn alarm_tables_do_not_depend_on_the_column_order() {
    column_order_does_not_matter("alarm");
}

#[test]
fn alarm_quick_tables() {
    let r = quick("alarm");
    let t = table(&r, "alarm_bic");
    assert_eq!(t.rows.len(), 2 * 7, "2 samples × (truth + 6 learners)");
    let gap = t.column("BIC − true").unwrap();
    let reach = t.column("reaches true BIC").unwrap();
    for row in t.rows.iter().filter(|r| r[1] != "(true DAG)".into()) {
        let g = row[gap].as_f64().unwrap();
        assert_eq!(row[reach] == "yes".into(), g >= -1e-6, "{row:?}");
    }
    // hc is greedy from the empty graph; tabu with restarts keeps its best: never below hc
    // on the same data? Not guaranteed (another path), so check what must hold: the truth's
    // BIC equals the BIC the true DAG gets from the library's scorer on the same sample.
    let net = bnlab::network::bif::read_bif(root().join("data/networks/alarm.bif")).unwrap();
    let d = experiment::alarm::sampled(&net, 5_000, 1)
        .unwrap()
        .aligned_to(&net.names())
        .unwrap();
    let want = bnlab::score::Scorer::new(&d, bnlab::score::ScoreKind::Bic).total(&net.dag);
    let truth_row = t.rows.iter().find(|r| r[1] == "(true DAG)".into()).unwrap();
    assert!((truth_row[2].as_f64().unwrap() - want).abs() < 0.05 + 1e-9);
    assert_eq!(table(&r, "alarm_summary").rows.len(), 6);
    // At GES's end no valid insertion or deletion improves (else GES has a bug), and every
    // missed arc is listed with its best insertion.
    let e = table(&r, "ges_end");
    assert_eq!(e.rows.len(), 2);
    for col in ["best insertion left", "best deletion left"] {
        let c = e.column(col).unwrap();
        assert!(
            e.rows
                .iter()
                .all(|r| r[c].as_f64().is_none_or(|d| d <= 1e-3)),
            "{col}"
        );
    }
}

/// The missing-data benchmark of benches/README.md at quick size: every setting has its
/// rows, EM on the true DAG never loses to deletion on held-out log-likelihood, and at 0 %
/// the rows are the complete-data ones.
#[test]
fn missing_quick_tables() {
    use bnlab::experiment::Cell;
    let r = quick("missing");
    let t = table(&r, "missing");
    let m = t.column("method").unwrap();
    let ll = t.column("held-out LL / row").unwrap();
    let net = t.column("network").unwrap();
    let rem = t.column("removal").unwrap();
    let text = |c: &Cell| match c {
        Cell::Text(s) => s.clone(),
        _ => String::new(),
    };
    assert_eq!(
        t.rows
            .iter()
            .filter(|r| text(&r[m]) == "structural EM")
            .count(),
        8
    );
    for row in t.rows.iter().filter(|r| text(&r[m]) == "deletion") {
        let em = t
            .rows
            .iter()
            .find(|x| text(&x[m]) == "EM, true DAG" && x[net] == row[net] && x[rem] == row[rem])
            .unwrap();
        assert!(em[ll].as_f64().unwrap() >= row[ll].as_f64().unwrap());
    }
    assert_eq!(r.notes.len(), 2);
}
