//! `bnlab compare A B`: a BIF against a DOT with known missing, extra and reversed arcs, two
//! sessions with hand-made edge matrices (their DAGs, SHDs and the matrix cells that differ
//! most worked out by hand below), different node sets, `--json`, and errors naming the
//! file. Also: a session read as a network has the DAG its stored results hold.

use std::path::{Path, PathBuf};
use std::process::Output;

use bnlab::ensemble::EdgeMatrix;
use bnlab::prep::spec::NodeSpec;
use bnlab::session::model::{DataSource, Edges, Results, Session, Threshold};

use crate::common::{bnlab, root};

fn run(args: &[&str]) -> Output {
    bnlab().args(args).output().unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// CAR (data/car/car.bif) with Spark -> Starts left out, Battery -> Gauge and
/// Lights -> Starts added and Battery -> TurnsOver reversed.
const CAR_EDITED: &str = "digraph car {
  BatteryAge -> Battery; Battery -> Lights; TurnsOver -> Battery; Starter -> TurnsOver;
  FuelPump -> FuelSubsys; FuelLine -> FuelSubsys; FuelSubsys -> Starts; Fuel -> Gauge;
  Battery -> Gauge; Lights -> Starts; Spark;
}
";

fn car_edited(dir: &Path) -> PathBuf {
    let p = dir.join("edited.dot");
    std::fs::write(&p, CAR_EDITED).unwrap();
    p
}

#[test]
fn a_bif_against_a_dot_with_known_differences() {
    let dir = tempfile::tempdir().unwrap();
    let dot = car_edited(dir.path());
    let bif = root().join("data/car/car.bif");
    let o = run(&["compare", bif.to_str().unwrap(), dot.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    // SHD: 1 only in A (Spark -> Starts), 2 only in B, 1 reversed.
    //
    // CPDAG SHD, by hand. CPDAG(CAR): v-structures Battery -> TurnsOver <- Starter,
    // FuelPump -> FuelSubsys <- FuelLine, FuelSubsys -> Starts <- Spark; nothing else is
    // compelled, so BatteryAge - Battery, Battery - Lights and Fuel - Gauge are undirected.
    // CPDAG(edited): v-structures at Battery (BatteryAge, TurnsOver), FuelSubsys, Starts
    // (FuelSubsys, Lights) and Gauge (Fuel, Battery); Meek's first rule orients
    // Battery -> Lights (BatteryAge -> Battery, BatteryAge and Lights not adjacent);
    // Starter - TurnsOver stays undirected. Pairs that differ: BatteryAge-Battery,
    // Battery-Lights, Battery-TurnsOver, Starter-TurnsOver, Fuel-Gauge (mark), Spark-Starts,
    // Battery-Gauge, Lights-Starts (adjacency): 8.
    assert!(
        text.contains("SHD 4 (only in A 1, only in B 2, reversed 1), CPDAG SHD 8, over 12 nodes\n"),
        "{text}"
    );
    assert!(text.contains("  only in A: Spark -> Starts\n"), "{text}");
    assert!(
        text.contains("  only in B: Battery -> Gauge, Lights -> Starts\n"),
        "{text}"
    );
    assert!(
        text.contains("  reversed:  Battery -> TurnsOver (as in A)\n"),
        "{text}"
    );
    assert!(text.contains("(BIF, 12 nodes, 9 arcs)"), "{text}");
    assert!(text.contains("(DOT, 12 nodes, 10 arcs)"), "{text}");
    assert!(!text.contains("edge-matrix"), "no matrices: {text}");
    // The other way round: A and B swap, the reversed arc is named as in A (the DOT).
    let o = run(&["compare", dot.to_str().unwrap(), bif.to_str().unwrap()]);
    let text = stdout(&o);
    assert!(
        text.contains("  only in A: Battery -> Gauge, Lights -> Starts\n"),
        "{text}"
    );
    assert!(
        text.contains("  reversed:  TurnsOver -> Battery (as in A)\n"),
        "{text}"
    );
    // --json: one object, arcs by name.
    let o = run(&[
        "--json",
        "compare",
        bif.to_str().unwrap(),
        dot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(j["shd"], 4);
    assert_eq!(j["cpdag_shd"], 8);
    assert_eq!(j["only_in_a"], serde_json::json!([["Spark", "Starts"]]));
    assert_eq!(
        j["only_in_b"],
        serde_json::json!([["Battery", "Gauge"], ["Lights", "Starts"]])
    );
    assert_eq!(j["reversed"], serde_json::json!([["Battery", "TurnsOver"]]));
    assert_eq!(j["identical"], false);
    assert_eq!(j["equivalent"], false);
    assert_eq!(j["a"]["format"], "BIF");
    assert_eq!(j["b"]["arcs"], 10);
    assert_eq!(j["matrix_differences"], serde_json::Value::Null);
    // A network against itself.
    let o = run(&["compare", bif.to_str().unwrap(), bif.to_str().unwrap()]);
    assert!(
        stdout(&o).contains("SHD 0 (only in A 0, only in B 0, reversed 0), CPDAG SHD 0, identical")
    );
}

/// A session over `names` whose stored edge matrix has `shares` (`(from, to, share)`),
/// thresholded at 0.5 (undirected rule) with `forced` arcs; no data is read.
fn session(
    dir: &Path,
    file: &str,
    names: &[&str],
    shares: &[(&str, &str, f64)],
    forced: &[(&str, &str)],
) -> PathBuf {
    let n = names.len();
    let at = |x: &str| names.iter().position(|y| *y == x).unwrap();
    let mut share = vec![vec![0.0; n]; n];
    for &(a, b, v) in shares {
        share[at(a)][at(b)] = v;
    }
    let s = Session {
        version: bnlab::session::VERSION,
        name: file.trim_end_matches(".ron").into(),
        seed: 1,
        data: DataSource {
            path: "none.csv".into(),
            sha256: None,
        },
        missing: Default::default(),
        nodes: names.iter().map(|x| NodeSpec::discrete(*x)).collect(),
        split: None,
        truth: None,
        reference: None,
        learning: None,
        edges: Edges {
            threshold: Threshold::Value(0.5),
            forced: forced
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
            ..Edges::default()
        },
        model: None,
        results: Some(Results {
            edge_matrix: Some(EdgeMatrix {
                names: names.iter().map(|x| x.to_string()).collect(),
                share,
                support: vec![vec![8; n]; n],
                runs: 8,
            }),
            ..Results::default()
        }),
        history: vec![],
        redo: Vec::new(),
    };
    let p = dir.join(file);
    bnlab::session::save(&s, &p).unwrap();
    p
}

#[test]
fn two_sessions_with_hand_made_matrices() {
    let dir = tempfile::tempdir().unwrap();
    // A: X -> Y 0.875 and Y -> Z 0.625 pass 0.5; Z -> W 0.25 and X -> W 0.125 do not.
    // DAG A: X -> Y, Y -> Z.
    let a = session(
        dir.path(),
        "a.ron",
        &["X", "Y", "Z", "W"],
        &[
            ("X", "Y", 0.875),
            ("Y", "Z", 0.625),
            ("Z", "W", 0.25),
            ("X", "W", 0.125),
        ],
        &[],
    );
    // B, its nodes in another order: the pair X-Y has strength 0.875, kept as the stronger
    // Y -> X; Z -> W 0.75 passes; Y -> Z 0.25 does not; X -> W is forced (share 0).
    // DAG B: X -> W, Y -> X, Z -> W.
    let b = session(
        dir.path(),
        "b.ron",
        &["W", "X", "Y", "Z"],
        &[
            ("Y", "X", 0.75),
            ("X", "Y", 0.125),
            ("Z", "W", 0.75),
            ("Y", "Z", 0.25),
        ],
        &[("X", "W")],
    );
    let o = run(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    // Reversed X-Y; only in A Y -> Z; only in B X -> W, Z -> W: SHD 4. CPDAGs: A is a chain
    // (X - Y - Z undirected); B has the v-structure X -> W <- Z and X - Y undirected: the
    // pairs that differ are Y-Z, X-W and Z-W (X-Y is undirected in both): 3.
    assert!(
        text.contains("SHD 4 (only in A 1, only in B 2, reversed 1), CPDAG SHD 3, over 4 nodes\n"),
        "{text}"
    );
    assert!(text.contains("  only in A: Y -> Z\n"), "{text}");
    assert!(text.contains("  only in B: X -> W, Z -> W\n"), "{text}");
    assert!(text.contains("  reversed:  X -> Y (as in A)\n"), "{text}");
    assert!(text.contains("(session, 4 nodes, 2 arcs)"), "{text}");
    assert!(text.contains("(session, 4 nodes, 3 arcs)"), "{text}");
    // Cells, by |A - B|: X->Y 0.75 (0.875 vs 0.125) and Y->X 0.75 (0 vs 0.75), tied, in
    // A's order; Z->W 0.5; Y->Z 0.375; X->W 0.125.
    let cells: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("edge-matrix cells"))
        .skip(1)
        .collect();
    let rows: Vec<Vec<&str>> = cells
        .iter()
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(
        rows,
        vec![
            vec!["X", "->", "Y", "88%", "12%", "+75"],
            vec!["Y", "->", "X", "0%", "75%", "-75"],
            vec!["Z", "->", "W", "25%", "75%", "-50"],
            vec!["Y", "->", "Z", "62%", "25%", "+38"],
            vec!["X", "->", "W", "12%", "0%", "+12"],
        ],
        "{text}"
    );
    // --top 2 and --json carry the exact shares.
    let o = run(&[
        "--json",
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--top",
        "2",
    ]);
    let j: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(
        j["matrix_differences"],
        serde_json::json!([
            {"from": "X", "to": "Y", "a": 0.875, "b": 0.125},
            {"from": "Y", "to": "X", "a": 0.0, "b": 0.75},
        ])
    );
    assert_eq!(
        (j["shd"].as_u64(), j["cpdag_shd"].as_u64()),
        (Some(4), Some(3))
    );
    assert_eq!(j["a"]["format"], "session");
    // A session against a DOT of B's DAG: no matrix cells, SHD as before.
    let dot = dir.path().join("b.dot");
    std::fs::write(&dot, "digraph { X -> W; Y -> X; Z -> W; }").unwrap();
    let o = run(&["compare", a.to_str().unwrap(), dot.to_str().unwrap()]);
    let text = stdout(&o);
    assert!(
        text.contains("SHD 4 (only in A 1, only in B 2, reversed 1), CPDAG SHD 3"),
        "{text}"
    );
    assert!(!text.contains("edge-matrix"), "{text}");
    let o = run(&["compare", b.to_str().unwrap(), dot.to_str().unwrap()]);
    assert!(
        stdout(&o).contains(", identical, over 4 nodes"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn different_node_sets_are_an_error_unless_common() {
    let dir = tempfile::tempdir().unwrap();
    let part = dir.path().join("part.dot");
    // Four CAR nodes and one it does not have; Lights -> Battery is reversed.
    std::fs::write(
        &part,
        "digraph { Lights -> Battery; Lights -> Headlamp; Fuel -> Gauge; }",
    )
    .unwrap();
    let bif = root().join("data/car/car.bif");
    let o = run(&["compare", bif.to_str().unwrap(), part.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("have different nodes"), "{e}");
    assert!(
        e.contains(&format!(
            "only in {}: BatteryAge, Starter, TurnsOver, FuelPump, FuelLine, FuelSubsys, Spark, Starts;",
            bif.display()
        )),
        "{e}"
    );
    assert!(
        e.contains(&format!("only in {}: Headlamp", part.display())),
        "{e}"
    );
    assert!(e.contains("--common"), "{e}");
    let o = run(&[
        "compare",
        bif.to_str().unwrap(),
        part.to_str().unwrap(),
        "--common",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: compared over the 4 nodes both have"),
        "{e}"
    );
    assert!(e.contains("Headlamp"), "{e}");
    // Over Battery, Lights, Fuel, Gauge: CAR has Battery -> Lights and Fuel -> Gauge.
    assert!(
        stdout(&o).contains("SHD 1 (only in A 0, only in B 0, reversed 1), CPDAG SHD 0, Markov equivalent, over 4 nodes"),
        "{}",
        stdout(&o)
    );
    let o = run(&[
        "--json",
        "compare",
        bif.to_str().unwrap(),
        part.to_str().unwrap(),
        "--common",
    ]);
    let j: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(j["only_in_b_nodes"], serde_json::json!(["Headlamp"]));
    assert_eq!(j["nodes"], 4);
    // No node in common.
    let other = dir.path().join("other.dot");
    std::fs::write(&other, "digraph { P -> Q; }").unwrap();
    let o = run(&[
        "compare",
        bif.to_str().unwrap(),
        other.to_str().unwrap(),
        "--common",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("have no node in common"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bif = root().join("data/car/car.bif");
    let absent = dir.path().join("absent.dot");
    let o = run(&["compare", bif.to_str().unwrap(), absent.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(&absent.display().to_string()),
        "{}",
        stderr(&o)
    );
    let txt = dir.path().join("net.txt");
    std::fs::write(&txt, "X").unwrap();
    let o = run(&["compare", txt.to_str().unwrap(), bif.to_str().unwrap()]);
    assert!(
        stderr(&o).contains(&format!("{}: unknown network format", txt.display())),
        "{}",
        stderr(&o)
    );
    // A cyclic DOT: the file, line and the cycle.
    let cyc = dir.path().join("cyc.dot");
    std::fs::write(&cyc, "digraph {\n a -> b;\n b -> a;\n}\n").unwrap();
    let o = run(&["compare", cyc.to_str().unwrap(), bif.to_str().unwrap()]);
    assert!(
        stderr(&o).contains(&format!("{}:3", cyc.display())),
        "{}",
        stderr(&o)
    );
    // A session that has learned nothing.
    let s = dir.path().join("new.ron");
    let mut fresh = bnlab::session::load(&root().join("sessions/car.ron")).unwrap();
    fresh.results = None;
    bnlab::session::save(&fresh, &s).unwrap();
    let o = run(&[
        "--json",
        "compare",
        s.to_str().unwrap(),
        bif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains(&format!(
            "{}: the session has no edge matrix yet",
            s.display()
        )),
        "{e}"
    );
    let j: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert!(
        j["error"].as_str().unwrap().contains("no edge matrix"),
        "one JSON document"
    );
}

/// The DAG `read_network` gives for a session (from its edge matrix and edge settings) is
/// the DAG the session stores, for every bundled session: what `compare`, `show` and the
/// DAG pane take for a session is what the TUI showed when it was saved.
#[test]
fn a_sessions_network_is_its_stored_dag() {
    for name in ["car", "grasp", "alarm", "incinerator", "clg_tiny"] {
        let path = root().join(format!("sessions/{name}.ron"));
        let s = bnlab::session::load(&path).unwrap();
        let net = bnlab::session::reference::read_network(&path).unwrap();
        let stored = &s.results.as_ref().unwrap().dag;
        let mut got: Vec<(String, String)> = net
            .dag
            .edges()
            .into_iter()
            .map(|(a, b)| (net.names[a].clone(), net.names[b].clone()))
            .collect();
        let mut want = stored.clone();
        got.sort();
        want.sort();
        assert_eq!(got, want, "{name}");
        assert!(!want.is_empty(), "{name}");
    }
    // `show` draws a session's DAG.
    let o = run(&["show", root().join("sessions/car.ron").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("[Starts]"), "{}", stdout(&o));
}

/// The README's `compare` example output is what the command prints.
#[test]
fn the_readme_example_is_what_compare_prints() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme.find("### `compare`").expect("a compare section");
    let sec = &readme[start..];
    let sec = &sec[..sec[4..].find("\n### ").map_or(sec.len(), |e| e + 4)];
    let quoted = sec
        .split("```text\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a text block");
    let o = bnlab()
        .args(["compare", "sessions/car.ron", "data/car/car.bif"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o), quoted);
}
