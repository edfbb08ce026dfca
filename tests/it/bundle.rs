//! The model bundle round trip: `bnlab export` + `tests/python/bundle_predict.py` (numpy and
//! pyAgrum in a throwaway virtual environment) give the posteriors of `bnlab predict`; for a
//! session with Gaussian nodes, `tests/python/clg_bundle_predict.py` (numpy alone, an
//! enumeration written independently of bnlab's inference) does.
//!
//! pgmpy (`tests/python/bundle_predict_pgmpy.py`) reads the same bundles, and both read a
//! bundle of a session with one-state nodes (left out of the bundle, issue 32 §4) and
//! mixtures with an automatic number of components (`Gmm(Auto)`, grasp's); a mixed
//! session's bundle is for numpy (no BIF can hold its Gaussian nodes).
//!
//! Each environment is cached in the temp directory, keyed by the pinned pyAgrum or pgmpy
//! version, so only the first run pays for the install. Without python3, venv or a
//! reachable package index the test is skipped with the reason printed.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{bnlab, root};

const PYAGRUM: &str = "3.3.1";
const PGMPY: &str = "1.1.2";

fn skip(why: &str) {
    eprintln!("bundle round trip skipped: {why}");
}

/// A python with numpy and pyAgrum, or why there is none.
fn python_env() -> Result<PathBuf, String> {
    venv("pyagrum", PYAGRUM)
}

/// A python with numpy and pgmpy, or why there is none.
fn pgmpy_env() -> Result<PathBuf, String> {
    venv("pgmpy", PGMPY)
}

/// A cached virtual environment with numpy and `package==version`.
fn venv(package: &str, version: &str) -> Result<PathBuf, String> {
    // One install at a time within this process (the temporary directory is per process).
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let dir = std::env::temp_dir().join(format!("bnlab-venv-{package}-{version}"));
    let py = dir.join("bin").join("python");
    let ready = dir.join("bnlab-ready");
    if ready.exists() && py.exists() {
        return Ok(py);
    }
    let ok = |c: &mut Command, what: &str| -> Result<(), String> {
        let o = c.output().map_err(|e| format!("{what}: {e}"))?;
        if o.status.success() {
            Ok(())
        } else {
            Err(format!(
                "{what} failed: {}",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            ))
        }
    };
    // A fresh directory per attempt, renamed into place when complete (parallel runs).
    let tmp = std::env::temp_dir().join(format!(
        "bnlab-venv-{package}-{version}.{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&tmp);
    ok(
        Command::new("python3").args(["-m", "venv"]).arg(&tmp),
        "python3 -m venv",
    )?;
    ok(
        Command::new(tmp.join("bin/pip")).args([
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--timeout",
            "30",
            &format!("{package}=={version}"),
            "numpy",
        ]),
        &format!("pip install {package} numpy"),
    )?;
    std::fs::write(tmp.join("bnlab-ready"), version).map_err(|e| e.to_string())?;
    if ready.exists() && !py.exists() {
        // A broken cache (its interpreter gone): replaced.
        let _ = std::fs::remove_dir_all(&dir);
    }
    if std::fs::rename(&tmp, &dir).is_err() {
        // Another run finished first; use its environment.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    if ready.exists() && py.exists() {
        Ok(py)
    } else {
        Err("the environment did not appear".into())
    }
}

fn read_posteriors(path: &Path, skip_header: bool, states: usize) -> Vec<(usize, Vec<f64>)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(usize::from(skip_header))
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[0].parse().unwrap(),
                c[1..=states].iter().map(|x| x.parse().unwrap()).collect(),
            )
        })
        .collect()
}

#[test]
fn python_and_pyagrum_reproduce_bnlab_predict() {
    let py = match python_env() {
        Ok(p) => p,
        Err(why) => return skip(&why),
    };
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("sessions/grasp.ron")).unwrap();
    let text = text.replace(
        "\"../data/",
        &format!("\"{}/", root().join("data").display()),
    );
    let session = dir.path().join("grasp.ron");
    std::fs::write(&session, text).unwrap();
    let bundle = dir.path().join("bundle");
    let o = bnlab()
        .args(["export", "--session"])
        .arg(&session)
        .arg("--dir")
        .arg(&bundle)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["network.bif", "prep.json", "README.md"] {
        assert!(bundle.join(f).exists(), "{f}");
    }
    // 100 rows of the data, with some cells emptied (missing evidence, hard and soft nodes).
    let data = std::fs::read_to_string(root().join("data/grasp/grasp.csv")).unwrap();
    let mut lines = data.lines();
    let header = lines.next().unwrap();
    let mut csv = format!("{header}\n");
    for (i, l) in lines.step_by(31).take(100).enumerate() {
        let mut cells: Vec<&str> = l.split(',').collect();
        for (c, cell) in cells.iter_mut().enumerate() {
            if (i * 7 + c * 3) % 11 == 0 {
                *cell = "";
            }
        }
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    let new = dir.path().join("new.csv");
    std::fs::write(&new, csv).unwrap();
    let ours = dir.path().join("bnlab.csv");
    let o = bnlab()
        .args(["predict", "--session"])
        .arg(&session)
        .arg("--data")
        .arg(&new)
        .arg("-o")
        .arg(&ours)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let theirs = dir.path().join("python.csv");
    let o = Command::new(&py)
        .arg(root().join("tests/python/bundle_predict.py"))
        .arg(&bundle)
        .arg(&new)
        .arg(&theirs)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = read_posteriors(&ours, true, 3);
    let b = read_posteriors(&theirs, false, 3);
    assert_eq!(a.len(), 100);
    assert_eq!(b.len(), 100);
    for ((la, pa), (lb, pb)) in a.iter().zip(&b) {
        assert_eq!(la, lb);
        for (x, y) in pa.iter().zip(pb) {
            assert!((x - y).abs() <= 1e-9, "line {la}: {pa:?} vs {pb:?}");
        }
    }
}

/// Exports `session`, predicts 100 rows of `clg_tiny` (some cells emptied, never column
/// `keep`) with bnlab and with the numpy recipe, and checks both agree to 1e-9. Returns the
/// bundle's `network.ron`.
fn clg_round_trip(py: &Path, dir: &Path, session: &Path, keep: Option<usize>) -> String {
    let bundle = dir.join("bundle");
    let o = bnlab()
        .args(["export", "--session"])
        .arg(session)
        .arg("--dir")
        .arg(&bundle)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!bundle.join("network.bif").exists());
    let readme = std::fs::read_to_string(bundle.join("README.md")).unwrap();
    let script =
        std::fs::read_to_string(root().join("tests/python/clg_bundle_predict.py")).unwrap();
    assert!(
        readme.contains(&script),
        "the README carries the tested recipe"
    );
    // 100 rows of the data, some cells emptied: missing discrete nodes, missing Gaussian
    // nodes and a missing half of the 2-dimensional Z.
    let data = std::fs::read_to_string(root().join("data/clg_tiny/clg_tiny3000.csv")).unwrap();
    let mut lines = data.lines();
    let header = lines.next().unwrap();
    let mut csv = format!("{header}\n");
    for (i, l) in lines.step_by(29).take(100).enumerate() {
        let mut cells: Vec<&str> = l.split(',').collect();
        for (c, cell) in cells.iter_mut().enumerate() {
            if Some(c) != keep && (i * 7 + c * 3) % 11 == 0 {
                *cell = "";
            }
        }
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    let new = dir.join("new.csv");
    std::fs::write(&new, csv).unwrap();
    let ours = dir.join("bnlab.csv");
    let o = bnlab()
        .args(["predict", "--session"])
        .arg(session)
        .arg("--data")
        .arg(&new)
        .arg("-o")
        .arg(&ours)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let theirs = dir.join("python.csv");
    let o = Command::new(py)
        .arg(root().join("tests/python/clg_bundle_predict.py"))
        .arg(&bundle)
        .arg(&new)
        .arg(&theirs)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = read_posteriors(&ours, true, 2);
    let b = read_posteriors(&theirs, false, 2);
    assert_eq!(a.len(), 100);
    assert_eq!(b.len(), 100);
    let mut spread = 0.0f64;
    for ((la, pa), (lb, pb)) in a.iter().zip(&b) {
        assert_eq!(la, lb);
        for (x, y) in pa.iter().zip(pb) {
            assert!((x - y).abs() <= 1e-9, "line {la}: {pa:?} vs {pb:?}");
            spread = spread.max((x - 0.5).abs());
        }
    }
    // Not a constant answer: the evidence moves the posterior.
    assert!(spread > 0.3, "{spread}");
    std::fs::read_to_string(bundle.join("network.ron")).unwrap()
}

/// A session with Gaussian nodes (`sessions/clg_tiny.ron`): the bundle holds `network.ron`
/// and a README with the numpy recipe, and that recipe, run on rows with missing discrete
/// and Gaussian cells, gives `bnlab predict`'s posteriors. Then the same with a Gaussian
/// parent of the discrete target (arcs into discrete nodes allowed, X -> A forced): the
/// target's conditional Gaussian (`Mixture`) model, with X always observed.
#[test]
fn the_numpy_recipe_reproduces_bnlab_predict_on_a_mixed_session() {
    let py = match python_env() {
        Ok(p) => p,
        Err(why) => return skip(&why),
    };
    let text = std::fs::read_to_string(root().join("sessions/clg_tiny.ron")).unwrap();
    let text = text.replace(
        "\"../data/",
        &format!("\"{}/", root().join("data").display()),
    );
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("clg.ron");
    std::fs::write(&session, &text).unwrap();
    let net = clg_round_trip(&py, dir.path(), &session, None);
    assert!(net.contains("Gaussian(") && !net.contains("Mixture("));

    let dir = tempfile::tempdir().unwrap();
    let edges = text.find("edges: (").unwrap();
    let forced = edges + text[edges..].find("forced: []").unwrap();
    let text = format!(
        "{}forced: [(\"X\", \"A\")]{}",
        &text[..forced],
        &text[forced + "forced: []".len()..]
    )
    .replacen(
        "counting: Dag,",
        "counting: Dag,\n        gaussian_into_discrete: true,",
        1,
    );
    let session = dir.path().join("mix.ron");
    std::fs::write(&session, &text).unwrap();
    let o = bnlab()
        .arg("replay")
        .arg(&session)
        .arg("--update")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let net = clg_round_trip(&py, dir.path(), &session, Some(2));
    assert!(
        net.contains("Mixture("),
        "X -> A gives the target a Mixture model"
    );
}

/// Runs `script` of `py` on `bundle` and `rows`, and checks its posteriors against
/// `bnlab predict --bundle` to 1e-9.
fn recipe_equals_bnlab(
    py: &Path,
    script: &str,
    bundle: &Path,
    rows: &Path,
    dir: &Path,
    states: usize,
) {
    let ours = dir.join("bnlab.csv");
    let o = bnlab()
        .args(["predict", "--bundle"])
        .arg(bundle)
        .arg("--data")
        .arg(rows)
        .arg("-o")
        .arg(&ours)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let theirs = dir.join(format!("{script}.csv"));
    let o = Command::new(py)
        .arg(root().join("tests/python").join(script))
        .arg(bundle)
        .arg(rows)
        .arg(&theirs)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{script}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let a = read_posteriors(&ours, true, states);
    let b = read_posteriors(&theirs, false, states);
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    for ((la, pa), (lb, pb)) in a.iter().zip(&b) {
        assert_eq!(la, lb);
        for (x, y) in pa.iter().zip(pb) {
            assert!(
                (x - y).abs() <= 1e-9,
                "{script}, line {la}: {pa:?} vs {pb:?}"
            );
        }
    }
}

/// grasp (mixtures with `Auto` components, PCA, soft nodes) and grasp with two one-state
/// nodes (a parent and a child of the target): pyAgrum and pgmpy load both bundles and give
/// `bnlab predict --bundle`'s posteriors.
#[test]
fn pyagrum_and_pgmpy_load_bundles_with_one_state_and_gmm_auto_nodes() {
    use crate::predict_stored::{computed_session, one_state, rows_with_gaps};
    let envs: Vec<(PathBuf, &str)> = [
        (python_env(), "bundle_predict.py"),
        (pgmpy_env(), "bundle_predict_pgmpy.py"),
    ]
    .into_iter()
    .filter_map(|(env, script)| match env {
        Ok(py) => Some((py, script)),
        Err(why) => {
            skip(&format!("{script}: {why}"));
            None
        }
    })
    .collect();
    if envs.is_empty() {
        return;
    }
    for (what, edit) in [
        ("gmm auto", (|t| t) as fn(String) -> String),
        ("one-state", one_state),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let sp = computed_session("grasp", "grasp", dir.path(), edit);
        let bundle = dir.path().join("bundle");
        let o = bnlab()
            .args(["export", "--session"])
            .arg(&sp)
            .arg("--dir")
            .arg(&bundle)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let bif = std::fs::read_to_string(bundle.join("network.bif")).unwrap();
        assert!(
            !bif.contains("[ 1 ]"),
            "{what}: a one-state variable in the BIF"
        );
        let rows = dir.path().join("rows.csv");
        rows_with_gaps(&root().join("data/grasp/grasp.csv"), &rows, 41, 60, None);
        for (py, script) in &envs {
            recipe_equals_bnlab(py, script, &bundle, &rows, dir.path(), 3);
        }
    }
}
