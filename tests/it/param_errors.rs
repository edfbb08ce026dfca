//! Values refused as `Error::Param` naming their parameter (issue 31 §5): the CLI's
//! `--shard`, a BDeu score's equivalent sample size, a threshold outside [0, 1], a split's
//! test fraction and a cross-validation's folds. Matched by variant and field, not text.

use bnlab::data::split::{stratified, stratified_folds, TestSize};
use bnlab::ensemble::threshold::{threshold_dag_with, Presence};
use bnlab::network::bif::read_bif;
use bnlab::score::ScoreKind;
use bnlab::shard::Shard;
use bnlab::Error;

use super::common::network_path;

/// The refused parameter's name, or a panic naming the error.
fn param(e: Error) -> String {
    match e {
        Error::Param(p) => p.param,
        other => panic!("not a parameter error: {other}"),
    }
}

#[test]
fn refused_values_are_parameter_errors_naming_their_field() {
    for bad in ["3/2", "1/0", "x/4", "2"] {
        assert_eq!(param(Shard::parse(bad).unwrap_err()), "--shard", "{bad}");
    }
    assert_eq!(Shard::parse("1/4").unwrap(), Shard { index: 1, count: 4 });
    for bad in ["bdeu:0", "bdeu:-1", "bdeu:inf"] {
        assert_eq!(
            param(ScoreKind::parse(bad).unwrap_err()),
            "equivalent sample size",
            "{bad}"
        );
    }
    assert_eq!(
        ScoreKind::parse("bdeu:5").unwrap(),
        ScoreKind::BDeu { ess: 5.0 }
    );
    let share = vec![vec![0.0, 0.7], vec![0.2, 0.0]];
    let names = vec!["a".to_string(), "b".to_string()];
    for t in [1.5, -0.1, f64::NAN] {
        let e = threshold_dag_with(&share, t, Presence::Directed, &[], &[], &names).unwrap_err();
        assert_eq!(param(e), "threshold", "{t}");
    }
    let ok = threshold_dag_with(&share, 0.5, Presence::Directed, &[], &[], &names).unwrap();
    assert_eq!(ok.dag.edges(), vec![(0, 1)]);
    let net = read_bif(network_path("asia")).unwrap();
    let data = bnlab::network::sample::sample(&net, 100, 1).unwrap();
    let e = stratified(&data, 0, TestSize::Fraction(1.5), 1).unwrap_err();
    assert_eq!(param(e), "test fraction");
    let e = stratified_folds(&data, 0, 1, 1).unwrap_err();
    assert_eq!(param(e), "folds");
    assert_eq!(stratified_folds(&data, 0, 2, 1).unwrap().k(), 2);
}
