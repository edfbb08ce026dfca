//! EM and structural EM for missing values (issue 32 §1): structural EM on complete data is
//! the complete-data search, every score-based learner runs it, pc is refused, and on ASIA
//! with 20 % of cells missing completely at random it recovers the network at least as well
//! as listwise deletion.

use bnlab::data::dataset::Dataset;
use bnlab::data::missing::Incomplete;
use bnlab::infer::em::EmOptions;
use bnlab::infer::fit::{fit, Prior};
use bnlab::learn::structural_em::{check_learner, search, structural_em, StructuralEmOptions};
use bnlab::learn::{Algo, Constraints};
use bnlab::network::bif::read_bif;
use bnlab::network::compare::shd;
use bnlab::score::ScoreKind;

use super::common::network_path;
use super::gaps::{mcar, write_with_gaps};

fn asia(rows: usize, seed: u64) -> (bnlab::network::BayesNet, Dataset) {
    let net = read_bif(network_path("asia")).unwrap();
    let data = bnlab::network::sample::sample(&net, rows, seed).unwrap();
    (net, data)
}

#[test]
fn structural_em_on_complete_data_is_the_complete_data_search() {
    let (_, data) = asia(1000, 3);
    let inc = Incomplete::complete(data.clone()).unwrap();
    let c = Constraints::default();
    for name in [
        "hc",
        "tabu",
        "gs-mwst",
        "k2",
        "ges",
        "boss",
        "exact",
        "order-search",
        "mwst",
    ] {
        let algo = Algo::from_name(name).unwrap();
        check_learner(&algo).unwrap();
        let plain = search(&algo, ScoreKind::Bic, &c, 7)(&data).unwrap();
        let r = structural_em(
            &inc,
            Prior::Mle,
            &StructuralEmOptions::default(),
            &mut search(&algo, ScoreKind::Bic, &c, 7),
        )
        .unwrap();
        assert_eq!(r.dag, plain, "{name}");
        assert_eq!(
            r.fit.fitted,
            fit(&data, &plain, Prior::Mle).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn pc_is_refused_for_structural_em() {
    let e = check_learner(&Algo::from_name("pc").unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("score-based"), "{e}");
}

#[test]
fn structural_em_recovers_asia_at_20_percent_mcar_at_least_as_well_as_deletion() {
    let (net, data) = asia(3000, 21);
    let inc = mcar(&data, 0.2, 5);
    let kept = inc.drop_incomplete().unwrap();
    // About 0.8^8 = 17 % of the rows are complete.
    assert!(kept.rows() < data.rows() / 4, "{}", kept.rows());
    let c = Constraints::default();
    let algo = Algo::from_name("hc").unwrap();
    let truth = &net.dag;
    let complete = search(&algo, ScoreKind::Bic, &c, 1)(&data).unwrap();
    let deletion = search(&algo, ScoreKind::Bic, &c, 1)(&kept).unwrap();
    let opts = StructuralEmOptions {
        max_rounds: 10,
        em: EmOptions {
            tol: 1e-6,
            max_iter: 50,
        },
    };
    let r = structural_em(
        &inc,
        Prior::Mle,
        &opts,
        &mut search(&algo, ScoreKind::Bic, &c, 1),
    )
    .unwrap();
    let (s_c, s_d, s_em) = (
        shd(&complete, truth).unwrap(),
        shd(&deletion, truth).unwrap(),
        shd(&r.dag, truth).unwrap(),
    );
    assert!(
        s_em <= s_d,
        "structural EM {s_em}, deletion {s_d}, complete {s_c}"
    );
    assert!(r.rounds.len() >= 2, "{:?}", r.rounds);
    for w in r.fit.log_likelihood.windows(2) {
        assert!(w[1] >= w[0] - 1e-9 * w[0].abs());
    }
    // The thread count does not change the result.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            structural_em(
                &inc,
                Prior::Mle,
                &opts,
                &mut search(&algo, ScoreKind::Bic, &c, 1),
            )
            .unwrap()
        });
    assert_eq!(one, r);
    eprintln!("asia 20 % MCAR: SHD complete {s_c}, deletion {s_d} ({} rows), structural EM {s_em} ({} rounds)", kept.rows(), r.rounds.len());
}

fn run_json(args: &[&str]) -> serde_json::Value {
    let out = super::common::bnlab().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn fit_and_learn_with_missing_em_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (net, data) = asia(1500, 8);
    let inc = mcar(&data, 0.2, 2);
    let csv = dir.path().join("gaps.csv");
    write_with_gaps(&csv, &inc);
    let bif = network_path("asia");
    let out = dir.path().join("f.bif");
    let v = run_json(&[
        "fit",
        "--data",
        csv.to_str().unwrap(),
        "--network",
        bif.to_str().unwrap(),
        "--missing",
        "em",
        "--em-tol",
        "1e-8",
        "--em-iters",
        "40",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    let lls: Vec<f64> = v["log_likelihood_per_iteration"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(lls.len(), v["iterations"].as_u64().unwrap() as usize + 1);
    for w in lls.windows(2) {
        assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "{lls:?}");
    }
    assert_eq!(
        v["missing_cells"].as_u64().unwrap() as usize,
        inc.missing_cells()
    );
    // The library's EM on the same cells (read back from the file, the network's states).
    let read = Incomplete::read(&csv, Some(&net)).unwrap();
    assert_eq!(read.missing_cells(), inc.missing_cells());
    let e = bnlab::infer::em::em(
        &read.aligned_to(&net.names()).unwrap(),
        &net.dag,
        Prior::Mle,
        &EmOptions {
            tol: 1e-8,
            max_iter: 40,
        },
    )
    .unwrap();
    assert_eq!(e.log_likelihood, lls);
    let written = read_bif(&out).unwrap();
    for v in 0..net.n() {
        for (a, b) in written.cpts[v]
            .values
            .iter()
            .zip(&e.fitted.net.cpts[v].values)
        {
            assert!((a - b).abs() < 1e-9);
        }
    }
    // Structural EM from the command line.
    let v = run_json(&[
        "learn",
        "--data",
        csv.to_str().unwrap(),
        "--algo",
        "hc",
        "--missing",
        "em",
        "--json",
    ]);
    assert_eq!(v["missing"], "em");
    assert!(!v["rounds"].as_array().unwrap().is_empty());
    // Commands without EM refuse it with a clear error; so does pc.
    for args in [
        vec![
            "score",
            "--data",
            csv.to_str().unwrap(),
            "--network",
            bif.to_str().unwrap(),
            "--missing",
            "em",
        ],
        vec![
            "learn",
            "--data",
            csv.to_str().unwrap(),
            "--algo",
            "pc",
            "--missing",
            "em",
        ],
    ] {
        let out = super::common::bnlab().args(&args).output().unwrap();
        assert!(!out.status.success(), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(
            e.contains("--missing em") || e.contains("structural EM"),
            "{args:?}: {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn fit_with_missing_em_on_complete_data_is_the_plain_fit() {
    let dir = tempfile::tempdir().unwrap();
    let (_, data) = asia(500, 4);
    let csv = dir.path().join("full.csv");
    write_with_gaps(&csv, &Incomplete::complete(data).unwrap());
    let bif = network_path("asia");
    let (a, b) = (dir.path().join("a.bif"), dir.path().join("b.bif"));
    for (out, missing) in [(&a, "em"), (&b, "error")] {
        run_json(&[
            "fit",
            "--data",
            csv.to_str().unwrap(),
            "--network",
            bif.to_str().unwrap(),
            "--missing",
            missing,
            "--prior",
            "bdeu:2",
            "-o",
            out.to_str().unwrap(),
            "--json",
        ]);
    }
    assert_eq!(
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap()
    );
}
