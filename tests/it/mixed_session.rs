//! A session with Gaussian nodes (issue 26): `sessions/clg_tiny.ron` learns the true
//! structure with the conditional Gaussian BIC, fits a CLG network, beats its naive-Bayes
//! baseline, and predicts new raw rows (gaps included) as exact inference on the fitted
//! network does.

use bnlab::infer::clg_infer::{ClgEngine, MixedEvidence};
use bnlab::network::generative::GenerativeModel;
use bnlab::prep::observe::UnknownLabel;
use bnlab::session::{self, compute};

use crate::common::root;

#[test]
fn the_clg_session_recovers_the_truth_and_predicts_raw_rows_by_exact_inference() {
    let path = root().join("sessions/clg_tiny.ron");
    let s = session::load(&path).unwrap();
    let r = s.results.as_ref().unwrap();
    assert_eq!(r.shd, Some(0));
    let acc = |c: &bnlab::session::model::Confusion| {
        let n: u64 = c.counts.iter().flatten().sum();
        (0..c.counts.len()).map(|i| c.counts[i][i]).sum::<u64>() as f64 / n as f64
    };
    let learned = acc(r.confusion.as_ref().unwrap());
    let nb = r.baselines.iter().find(|b| b.algo == "nb").unwrap();
    assert!(learned > acc(&nb.confusion), "{learned}");

    // The README's worked example quotes these results.
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let tan = r.baselines.iter().find(|b| b.algo == "tan").unwrap();
    let quoted = format!(
        "classified with {:.1} % accuracy on the {} test rows, against {:.1} % for naive Bayes and {:.1} %\nfor TAN",
        100.0 * learned,
        r.rows.1,
        100.0 * acc(&nb.confusion),
        100.0 * acc(&tan.confusion)
    );
    assert!(readme.contains(&quoted), "README should quote: {quoted}");
    let model = compute::session_model(&s, &root().join("sessions")).unwrap();
    let compute::FittedNet::Mixed(fitted) = &model.net else {
        panic!("a session with Gaussian nodes fits a CLG network")
    };
    // New rows from the model, one with an empty Y cell.
    let dir = tempfile::tempdir().unwrap();
    let gen = GenerativeModel::read(root().join("data/clg_tiny/clg_tiny.ron")).unwrap();
    let csv = dir.path().join("new.csv");
    gen.sample(40, 77).unwrap().write_csv_file(&csv, 8).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    cells[3].clear(); // A,B,X,Y,Z.0,Z.1: Y missing in the first row
    lines[1] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let p = model
        .predict(&csv, None, None, UnknownLabel::Error)
        .unwrap();
    assert_eq!(p.target, "A");
    assert_eq!(p.rows_with_gaps, 1);
    // The same posteriors by hand: the preparation has no PCA, so the raw values are the
    // evidence.
    let net = &fitted.net;
    let engine = ClgEngine::new(net, net.require("A").unwrap()).unwrap();
    for (r, line) in lines[1..].iter().enumerate() {
        let c: Vec<&str> = line.split(',').collect();
        let b = net.require("B").unwrap();
        let mut ev = MixedEvidence::new(net);
        ev.discrete[b] = Some(net.states(b).iter().position(|s| s == c[1]).unwrap());
        for (name, cols) in [("X", &c[2..3]), ("Y", &c[3..4]), ("Z", &c[4..6])] {
            if cols.iter().all(|x| !x.is_empty()) {
                let v = net.require(name).unwrap();
                ev.continuous[v] = Some(cols.iter().map(|x| x.parse().unwrap()).collect());
            }
        }
        let want = engine.posterior(&ev).unwrap();
        for (a, b) in p.posteriors[r].iter().zip(&want) {
            assert!(
                (a - b).abs() < 1e-12,
                "row {r}: {:?} vs {want:?}",
                p.posteriors[r]
            );
        }
    }
}
