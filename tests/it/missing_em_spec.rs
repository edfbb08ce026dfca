//! `--missing em` with `--spec` (issue 32 §1): a raw mixed CSV with empty cells, prepared by
//! node specs whose discretization is known (manual boundaries), gives the same EM fit,
//! structural-EM DAG and ensemble as the already-discretized discrete CSV with the same
//! empty cells; at 0 % missing the runs equal the plain `--spec` runs byte for byte; a row
//! missing only some columns of a PCA node is not a missing cell; Gaussian nodes are refused.

use std::path::Path;

use bnlab::data::dataset::Dataset;
use bnlab::network::bif::read_bif;

use super::common::{bnlab, network_path};

/// The nodes of ASIA that the mixed CSV holds as numbers (bin `k` of the sorted states
/// holds values in `[2k, 2k + 0.9)`, so manual boundary 1.5 gives the states back).
const NUMERIC: [&str; 2] = ["either", "xray"];

pub fn asia(rows: usize, seed: u64) -> Dataset {
    let net = read_bif(network_path("asia")).unwrap();
    bnlab::network::sample::sample(&net, rows, seed).unwrap()
}

/// Per row and node: whether the cell is removed (probability `p`, seeded).
pub fn gaps(data: &Dataset, p: f64, seed: u64) -> Vec<Vec<bool>> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..data.rows())
        .map(|_| (0..data.n()).map(|_| rng.random::<f64>() < p).collect())
        .collect()
}

/// The index of `label` among the sorted states of node `v` (the order a CSV reader gives).
fn sorted_index(data: &Dataset, v: usize, label: &str) -> usize {
    let mut st = data.states(v).to_vec();
    st.sort();
    st.iter().position(|s| s == label).unwrap()
}

/// Writes the discrete CSV (the numeric nodes as their bin labels `b0`, `b1`) and the mixed
/// CSV (the numeric nodes as numbers), both with the cells of `gap` empty.
pub fn write_pair(data: &Dataset, gap: &[Vec<bool>], discrete: &Path, mixed: &Path) {
    let mut d = data.names().join(",");
    let mut m = d.clone();
    for r in 0..data.rows() {
        d.push('\n');
        m.push('\n');
        let mut dc = Vec::new();
        let mut mc = Vec::new();
        for v in 0..data.n() {
            if gap[r][v] {
                dc.push(String::new());
                mc.push(String::new());
                continue;
            }
            let label = data.label(r, v);
            if NUMERIC.contains(&data.name(v)) {
                let k = sorted_index(data, v, label);
                dc.push(format!("b{k}"));
                let frac = ((r * 37 + v * 11) % 90) as f64 / 100.0;
                mc.push(format!("{}", 2.0 * k as f64 + frac));
            } else {
                dc.push(label.to_string());
                mc.push(label.to_string());
            }
        }
        d.push_str(&dc.join(","));
        m.push_str(&mc.join(","));
    }
    d.push('\n');
    m.push('\n');
    std::fs::write(discrete, d).unwrap();
    std::fs::write(mixed, m).unwrap();
}

/// The node specs of the mixed CSV: labels for the discrete nodes, manual boundary 1.5 for
/// the numeric ones; `extra` appended.
pub fn write_spec(data: &Dataset, path: &Path, extra: &str) {
    let mut s = String::from("[\n");
    for v in 0..data.n() {
        let name = data.name(v);
        if NUMERIC.contains(&name) {
            s.push_str(&format!(
                "  (name: \"{name}\", kind: Continuous(discretize: Manual(boundaries: [[1.5]]))),\n"
            ));
        } else {
            s.push_str(&format!("  (name: \"{name}\", kind: Discrete),\n"));
        }
    }
    s.push_str(extra);
    s.push_str("]\n");
    std::fs::write(path, s).unwrap();
}

/// ASIA's structure as a DOT file (so that the states come from the data, not a BIF).
fn write_dot(path: &Path, extra_arcs: &[(&str, &str)]) {
    let net = read_bif(network_path("asia")).unwrap();
    let mut names = net.names();
    let mut edges = net.dag.edges();
    for (a, b) in extra_arcs {
        for x in [a, b] {
            if !names.iter().any(|n| n == x) {
                names.push(x.to_string());
            }
        }
        let i = names.iter().position(|n| n == a).unwrap();
        let j = names.iter().position(|n| n == b).unwrap();
        edges.push((i, j));
    }
    std::fs::write(
        path,
        bnlab::network::dot::write_dot("asia", &names, &edges, None),
    )
    .unwrap();
}

pub fn run_ok(args: &[&str]) -> std::process::Output {
    let out = bnlab().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

pub fn run_json(args: &[&str]) -> serde_json::Value {
    let mut a = args.to_vec();
    a.push("--json");
    serde_json::from_slice(&run_ok(&a).stdout).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn spec_with_missing_cells_equals_the_discretized_csv_with_the_same_cells() {
    let dir = tempfile::tempdir().unwrap();
    let data = asia(1200, 21);
    let gap = gaps(&data, 0.15, 5);
    let (disc, mixed) = (dir.path().join("d.csv"), dir.path().join("m.csv"));
    write_pair(&data, &gap, &disc, &mixed);
    let spec = dir.path().join("spec.ron");
    write_spec(&data, &spec, "");
    let dot = dir.path().join("asia.dot");
    write_dot(&dot, &[]);
    let cells: usize = gap.iter().flatten().filter(|&&g| g).count();
    // EM for the CPTs: the same log-likelihood in every iteration and the same BIF.
    let (fd, fm) = (dir.path().join("fd.bif"), dir.path().join("fm.bif"));
    let fit = |csv: &Path, out: &Path, spec_args: &[&str]| {
        let mut args = vec![
            "fit",
            "--data",
            s(csv),
            "--network",
            s(&dot),
            "--missing",
            "em",
            "--em-tol",
            "1e-9",
            "-o",
            s(out),
        ];
        args.extend_from_slice(spec_args);
        run_json(&args)
    };
    let vd = fit(&disc, &fd, &[]);
    let prep_out = dir.path().join("prep.ron");
    let vm = fit(
        &mixed,
        &fm,
        &["--spec", s(&spec), "--fit-out", s(&prep_out)],
    );
    assert_eq!(vd["missing_cells"].as_u64().unwrap() as usize, cells);
    assert_eq!(vm["missing_cells"], vd["missing_cells"]);
    assert_eq!(vm["incomplete_rows"], vd["incomplete_rows"]);
    assert!(vd["iterations"].as_u64().unwrap() > 1, "{vd}");
    assert_eq!(
        vm["log_likelihood_per_iteration"],
        vd["log_likelihood_per_iteration"]
    );
    assert_eq!(read(&fm), read(&fd));
    // The fitted preparation is written, with the manual bins.
    assert!(read(&prep_out).contains("either"));
    // Structural EM: the same rounds and the same DAG file.
    let (ld, lm) = (dir.path().join("ld.dot"), dir.path().join("lm.dot"));
    let learn = |csv: &Path, out: &Path, spec_args: &[&str]| {
        let mut args = vec![
            "learn",
            "--data",
            s(csv),
            "--algo",
            "hc",
            "--missing",
            "em",
            "-o",
            s(out),
        ];
        args.extend_from_slice(spec_args);
        run_json(&args)
    };
    let vd = learn(&disc, &ld, &[]);
    let vm = learn(&mixed, &lm, &["--spec", s(&spec)]);
    assert_eq!(vm["edges"], vd["edges"]);
    assert_eq!(vm["rounds"], vd["rounds"]);
    assert!(!vd["edges"].as_array().unwrap().is_empty());
    assert_eq!(read(&lm), read(&ld));
    // Structural EM in every run of an ensemble: the same matrix.
    let ens = |csv: &Path, spec_args: &[&str]| {
        let mut args = vec![
            "ensemble",
            "--data",
            s(csv),
            "--algo",
            "hc",
            "--restarts",
            "2",
            "--bootstrap",
            "2",
            "--missing",
            "em",
            "--em-rounds",
            "3",
        ];
        args.extend_from_slice(spec_args);
        run_json(&args)
    };
    let vd = ens(&disc, &[]);
    let vm = ens(&mixed, &["--spec", s(&spec)]);
    assert_eq!(vm["matrix"], vd["matrix"]);
    assert_eq!(vm["edges"], vd["edges"]);
    assert_eq!(vm["missing_cells"].as_u64().unwrap() as usize, cells);
}

#[test]
fn spec_with_missing_em_at_zero_missing_is_the_plain_spec_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = asia(600, 22);
    let none = vec![vec![false; data.n()]; data.rows()];
    let (disc, mixed) = (dir.path().join("d.csv"), dir.path().join("m.csv"));
    write_pair(&data, &none, &disc, &mixed);
    let spec = dir.path().join("spec.ron");
    write_spec(&data, &spec, "");
    let dot = dir.path().join("asia.dot");
    write_dot(&dot, &[]);
    let mut outputs = Vec::new();
    for missing in ["error", "em"] {
        let f = dir.path().join(format!("f-{missing}.bif"));
        let p = dir.path().join(format!("p-{missing}.ron"));
        let l = dir.path().join(format!("l-{missing}.dot"));
        run_ok(&[
            "fit",
            "--data",
            s(&mixed),
            "--network",
            s(&dot),
            "--spec",
            s(&spec),
            "--prior",
            "bdeu:2",
            "--missing",
            missing,
            "--fit-out",
            s(&p),
            "-o",
            s(&f),
        ]);
        run_ok(&[
            "learn",
            "--data",
            s(&mixed),
            "--spec",
            s(&spec),
            "--algo",
            "tabu",
            "--missing",
            missing,
            "-o",
            s(&l),
        ]);
        let e = run_json(&[
            "ensemble",
            "--data",
            s(&mixed),
            "--spec",
            s(&spec),
            "--algo",
            "hc",
            "--restarts",
            "2",
            "--bootstrap",
            "2",
            "--missing",
            missing,
        ]);
        outputs.push((read(&f), read(&p), read(&l), e));
    }
    let (a, b) = (&outputs[0], &outputs[1]);
    assert_eq!(a.0, b.0, "fit");
    assert_eq!(a.1, b.1, "fitted preparation");
    assert_eq!(a.2, b.2, "learn");
    assert_eq!(a.3["matrix"], b.3["matrix"], "ensemble");
    assert_eq!(a.3["edges"], b.3["edges"], "ensemble");
    assert_eq!(b.3["missing_cells"], 0);
}

#[test]
fn a_partly_missing_pca_node_is_not_a_missing_cell_and_gaussian_nodes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = asia(500, 23);
    let gap = gaps(&data, 0.1, 6);
    let (disc, mixed) = (dir.path().join("d.csv"), dir.path().join("m.csv"));
    write_pair(&data, &gap, &disc, &mixed);
    // Two correlated columns z.0, z.1 (z following smoke): rows 0..10 miss z.0 only, rows
    // 10..15 miss both.
    let text = read(&mixed);
    let smoke = data.index_of("smoke").unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            out.push_str(&format!("{line},z.0,z.1\n"));
            continue;
        }
        let r = i - 1;
        let base = if data.label(r, smoke) == "yes" {
            3.0
        } else {
            0.0
        };
        let u = base + ((r * 13) % 17) as f64 / 10.0;
        let z0 = if r < 15 {
            String::new()
        } else {
            format!("{u}")
        };
        let z1 = if (10..15).contains(&r) {
            String::new()
        } else {
            format!("{}", 2.0 * u + ((r * 7) % 5) as f64 / 10.0)
        };
        out.push_str(&format!("{line},{z0},{z1}\n"));
    }
    std::fs::write(&mixed, out).unwrap();
    let spec = dir.path().join("spec.ron");
    write_spec(
        &data,
        &spec,
        "  (name: \"z\", kind: Continuous(reduce: Some(Pca(components: 1)), discretize: EqualWidth(bins: [2]))),\n",
    );
    let dot = dir.path().join("asia_z.dot");
    write_dot(&dot, &[("smoke", "z")]);
    let f = dir.path().join("f.bif");
    let v = run_json(&[
        "fit",
        "--data",
        s(&mixed),
        "--network",
        s(&dot),
        "--spec",
        s(&spec),
        "--missing",
        "em",
        "-o",
        s(&f),
    ]);
    let asia_cells: usize = gap.iter().flatten().filter(|&&g| g).count();
    // Only the 5 rows missing both z columns miss node z.
    assert_eq!(
        v["missing_cells"].as_u64().unwrap() as usize,
        asia_cells + 5
    );
    assert_eq!(read_bif(&f).unwrap().n(), data.n() + 1);
    // A Gaussian node is refused, naming it, in fit, learn and ensemble.
    let gspec = dir.path().join("gauss.ron");
    write_spec(
        &data,
        &gspec,
        "  (name: \"z\", kind: Continuous(model: Gaussian)),\n",
    );
    for args in [
        vec![
            "fit",
            "--network",
            s(&dot),
            "-o",
            s(&f),
            "--data",
            s(&mixed),
        ],
        vec!["learn", "--algo", "hc", "--data", s(&mixed)],
        vec!["ensemble", "--algo", "hc", "--data", s(&mixed)],
    ] {
        let out = bnlab()
            .args(&args)
            .args(["--spec", s(&gspec), "--missing", "em"])
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains("node 'z' is Gaussian"), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
    // fit --missing em writes CPTs: a .ron output is refused.
    let out = bnlab()
        .args([
            "fit",
            "--data",
            s(&mixed),
            "--network",
            s(&dot),
            "--spec",
            s(&spec),
            "--missing",
            "em",
            "-o",
            s(&dir.path().join("f.ron")),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains(".bif"), "{e}");
}
