//! Ensembles with structural EM in every run (issue 32 §1): at 0 % missing the matrix is the
//! plain ensemble's exactly, for every kind of run (restarts, roots, bootstraps, subsets);
//! with missing cells it does not depend on the thread count, and it differs from the
//! ensemble on the zero-filled codes.

use bnlab::data::missing::Incomplete;
use bnlab::ensemble::plan::{Roots, Subsets};
use bnlab::ensemble::{
    run_ensemble, run_ensemble_em, Counting, EmRuns, EnsembleSpec, Outcome, RunOptions,
    RunSettings, Weighting,
};
use bnlab::learn::structural_em::StructuralEmOptions;
use bnlab::learn::{Algo, Constraints};
use bnlab::score::ScoreKind;

use super::gaps::{asia_rows as asia, mcar, write_with_gaps};

fn spec(
    algo: &str,
    roots: Roots,
    restarts: usize,
    bootstrap: Option<usize>,
    subsets: Subsets,
) -> EnsembleSpec {
    EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name(algo).unwrap(),
            score: ScoreKind::Bic,
            roots,
            restarts,
            bootstrap,
            subsets,
        },
        constraints: Constraints::default(),
        seed: 5,
    }
}

/// Per run its arcs and score bits; the matrices' bits.
type Fingerprint = (Vec<(Vec<(usize, usize)>, u64)>, Vec<u64>);

/// The runs' DAGs and score bits, and the matrix's bits (uniform and score-weighted).
fn fingerprint(r: &bnlab::ensemble::EnsembleResult, names: &[String]) -> Fingerprint {
    let runs = r
        .outcomes
        .iter()
        .map(|o| match o {
            Outcome::Done { dag, score, .. } => (dag.edges(), score.to_bits()),
            other => panic!("a run did not finish: {other:?}"),
        })
        .collect();
    let mut bits = Vec::new();
    for w in [Weighting::Uniform, Weighting::Score] {
        let m = r.matrix(names.to_vec(), w, Counting::Dag).unwrap();
        bits.extend(m.share.iter().flatten().map(|x| x.to_bits()));
    }
    (runs, bits)
}

fn plans() -> Vec<EnsembleSpec> {
    vec![
        spec("hc", Roots::Default, 3, None, Subsets::All),
        spec("hc", Roots::Default, 2, Some(3), Subsets::All),
        spec("gs-mwst", Roots::All, 1, None, Subsets::All),
        spec("boss", Roots::Default, 2, Some(2), Subsets::All),
        spec("hc", Roots::Default, 1, Some(2), Subsets::Cover { size: 5 }),
    ]
}

#[test]
fn ensemble_em_at_zero_missing_is_the_plain_ensemble() {
    let data = asia(500, 11);
    let inc = Incomplete::complete(data.clone()).unwrap();
    let names = data.names().to_vec();
    for s in plans() {
        let options = RunOptions {
            threads: 2,
            ..RunOptions::default()
        };
        let plain = run_ensemble(&data, &s, &options, None, None).unwrap();
        let em = EmRuns {
            data: &inc,
            options: StructuralEmOptions::default(),
        };
        let with_em = run_ensemble_em(em, &s, &options, None, None).unwrap();
        assert_eq!(plain.plan.runs.len(), with_em.plan.runs.len());
        assert!(plain.finished() > 1);
        assert_eq!(
            fingerprint(&plain, &names),
            fingerprint(&with_em, &names),
            "{:?}",
            s.runs
        );
    }
}

#[test]
fn ensemble_em_with_missing_cells_does_not_depend_on_threads() {
    let data = asia(400, 12);
    let inc = mcar(&data, 0.15, 3);
    assert!(inc.missing_cells() > 300);
    let names = data.names().to_vec();
    // The codes with state 0 in every missing cell, as a complete data set.
    let zero_filled =
        run_ensemble(inc.data(), &plans()[1], &RunOptions::default(), None, None).unwrap();
    for s in [&plans()[1], &plans()[4]] {
        let em = EmRuns {
            data: &inc,
            options: StructuralEmOptions {
                max_rounds: 4,
                ..StructuralEmOptions::default()
            },
        };
        let got: Vec<_> = [1, 2]
            .into_iter()
            .map(|threads| {
                let o = RunOptions {
                    threads,
                    ..RunOptions::default()
                };
                fingerprint(&run_ensemble_em(em, s, &o, None, None).unwrap(), &names)
            })
            .collect();
        assert_eq!(got[0], got[1], "{:?}", s.runs);
        if s.runs.subsets == Subsets::All {
            // EM did something: the runs are not those on the codes with 0 in the gaps.
            assert_ne!(got[0].0, fingerprint(&zero_filled, &names).0);
        }
    }
}

#[test]
fn ensemble_em_refuses_pc_and_bad_options() {
    let data = asia(200, 1);
    let inc = Incomplete::complete(data).unwrap();
    let s = spec("pc", Roots::Default, 1, None, Subsets::All);
    let em = EmRuns {
        data: &inc,
        options: StructuralEmOptions::default(),
    };
    let e = run_ensemble_em(em, &s, &RunOptions::default(), None, None).unwrap_err();
    assert!(e.to_string().contains("score-based"), "{e}");
    let s = spec("hc", Roots::Default, 1, None, Subsets::All);
    let em = EmRuns {
        data: &inc,
        options: StructuralEmOptions {
            max_rounds: 0,
            ..StructuralEmOptions::default()
        },
    };
    let e = run_ensemble_em(em, &s, &RunOptions::default(), None, None).unwrap_err();
    assert!(e.to_string().contains("rounds"), "{e}");
}

fn ensemble_json(csv: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "ensemble",
        "--data",
        csv.to_str().unwrap(),
        "--algo",
        "hc",
        "--restarts",
        "2",
        "--bootstrap",
        "3",
        "--json",
    ];
    args.extend_from_slice(extra);
    let out = super::common::bnlab().args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn ensemble_missing_em_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let data = asia(400, 13);
    let full = dir.path().join("full.csv");
    write_with_gaps(&full, &Incomplete::complete(data.clone()).unwrap());
    // Without missing cells, --missing em gives the plain ensemble's matrix and edges.
    let plain = ensemble_json(&full, &[]);
    let em = ensemble_json(&full, &["--missing", "em"]);
    assert_eq!(plain["matrix"], em["matrix"]);
    assert_eq!(plain["edges"], em["edges"]);
    assert_eq!(em["missing"], "em");
    assert_eq!(em["missing_cells"], 0);
    // With missing cells: the same matrix on 1 and 2 threads, the cells counted.
    let inc = mcar(&data, 0.1, 4);
    let gaps = dir.path().join("gaps.csv");
    write_with_gaps(&gaps, &inc);
    let one = ensemble_json(
        &gaps,
        &["--missing", "em", "--em-rounds", "3", "--threads", "1"],
    );
    let two = ensemble_json(
        &gaps,
        &["--missing", "em", "--em-rounds", "3", "--threads", "2"],
    );
    assert_eq!(one["matrix"], two["matrix"]);
    assert_eq!(one["finished"], 6);
    assert_eq!(
        one["missing_cells"].as_u64().unwrap() as usize,
        inc.missing_cells()
    );
    // `--shard` with em runs structural EM in each shard (tests/it/shards_em.rs), and
    // `--spec` with em runs too (tests/it/missing_em_spec.rs).
    // Without --missing em the gaps are an error.
    let out = super::common::bnlab()
        .args(["ensemble", "--data", gaps.to_str().unwrap(), "--algo", "hc"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}
