//! BIF and DOT: every reference network parses and round-trips, structure facts match
//! `networks.json`, hand-checked CPT entries, dialect variants, and every validation error
//! names file, line, column and variable.

use std::path::PathBuf;

use bnlab::network::bif::{parse_bif, read_bif, write_bif};
use bnlab::network::dot::{read_dot, read_dot_file, read_structure, write_dot};
use bnlab::network::{BayesNet, Cpt, Variable};
use proptest::prelude::*;

use crate::common::{network_path, root};

/// `networks.json` beside the reference networks (shared folder, else `data/networks`).
fn networks_json() -> serde_json::Value {
    let shared = root().join("../shared/networks/networks.json");
    let path = if shared.exists() {
        shared
    } else {
        root().join("data/networks/networks.json")
    };
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn err(text: &str) -> String {
    let e = parse_bif("t.bif", text).unwrap_err().to_string();
    assert!(!e.contains("panicked"));
    e
}

fn assert_prefix(msg: &str, prefix: &str, words: &[&str]) {
    assert!(
        msg.starts_with(prefix),
        "expected prefix {prefix:?} in {msg:?}"
    );
    for w in words {
        assert!(msg.contains(w), "expected {w:?} in {msg:?}");
    }
}

#[test]
fn every_reference_network_matches_networks_json_and_round_trips() {
    let json = networks_json();
    let list = json["networks"].as_array().unwrap();
    assert_eq!(list.len(), 12);
    for entry in list {
        let file = entry["file"].as_str().unwrap();
        let name = file.trim_end_matches(".bif");
        let net = read_bif(network_path(name)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let n = net.n();
        let max_in = (0..n).map(|v| net.dag.parents(v).len()).max().unwrap();
        let entries: usize = net.cpts.iter().map(|c| c.values.len()).sum();
        let max_card = net.cardinalities().into_iter().max().unwrap();
        let facts = [
            ("nodes", n),
            ("edges", net.dag.edge_count()),
            ("max_in_degree", max_in),
            ("free_parameters", net.free_parameters()),
            ("cpt_entries", entries),
            ("max_cardinality", max_card),
        ];
        for (key, got) in facts {
            assert_eq!(got as u64, entry[key].as_u64().unwrap(), "{file}: {key}");
        }
        for v in 0..n {
            let mut sorted = net.cpts[v].parents.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, net.dag.parents(v), "{file}: parents of {v}");
        }
        let text = write_bif(&net);
        let back = parse_bif(&format!("{file} (written)"), &text).unwrap();
        assert!(back == net, "{file}: write-then-read differs");
        assert_eq!(
            write_bif(&back),
            text,
            "{file}: writing is not deterministic"
        );
    }
}

#[test]
fn asia_entries_are_where_the_file_puts_them() {
    let net = read_bif(network_path("asia")).unwrap();
    assert_eq!(net.name, "unknown");
    assert_eq!(
        net.names(),
        ["asia", "tub", "smoke", "lung", "bronc", "either", "xray", "dysp"]
    );
    let either = net.require("either").unwrap();
    let (lung, tub) = (net.require("lung").unwrap(), net.require("tub").unwrap());
    assert_eq!(net.cpts[either].parents, vec![lung, tub]);
    // (lung, tub): (yes,yes) (yes,no) (no,yes) (no,no), last parent fastest.
    assert_eq!(
        net.cpts[either].values,
        vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0]
    );
    let dysp = net.require("dysp").unwrap();
    // "(no, yes) 0.7, 0.3" is bronc=no, either=yes: configuration 1*2 + 0 = 2.
    assert_eq!(net.cpts[dysp].row(2, 2), &[0.7, 0.3]);
    assert_eq!(net.cpts[dysp].row(1, 2), &[0.8, 0.2]);
    assert_eq!(
        net.cpts[net.require("asia").unwrap()].values,
        vec![0.01, 0.99]
    );
}

#[test]
fn mildew_rows_listed_first_parent_fastest_land_in_the_right_configuration() {
    // mildew.bif lists rows with the first parent varying fastest; the reader places each row
    // by its states. Line 1244: (0_25_l_ha, V_dt_og_varmt, 0_5___1__) 0.85, 0.10, 0.05, 0...
    let net = read_bif(network_path("mildew")).unwrap();
    let v = net.require("meldug_2").unwrap();
    let names: Vec<&str> = net.cpts[v]
        .parents
        .iter()
        .map(|&p| net.variables[p].name.as_str())
        .collect();
    assert_eq!(names, ["middel_1", "mikro_1", "meldug_1"]);
    let config = (4 + 3) * 9 + 2;
    assert_eq!(
        net.config_label(v, config),
        "middel_1=0_25_l_ha, mikro_1=V_dt_og_varmt, meldug_1=0_5___1__"
    );
    assert_eq!(
        net.cpts[v].row(config, 9),
        &[0.85, 0.10, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    );
}

const TABLE_WITH_PARENT: &str = "\
network t { }
variable A { type discrete [ 2 ] { a0, a1 }; }
variable B { type discrete [ 2 ] { b0, b1 }; }
variable C { type discrete [ 3 ] { c0, c1, c2 }; }
probability ( A ) { table 0.5, 0.5; }
probability ( B ) { table 0.25, 0.75; }
probability ( C | A, B ) {
  table 0.1, 0.2, 0.3, 0.4,
        0.6, 0.5, 0.4, 0.35,
        0.3, 0.3, 0.3, 0.25;
}
";

#[test]
fn table_with_parents_lists_child_state_slowest_as_pgmpy_reads_it() {
    let net = parse_bif("t.bif", TABLE_WITH_PARENT).unwrap();
    let c = &net.cpts[2];
    assert_eq!(c.parents, vec![0, 1]);
    // P(C | A=a0, B=b0) = (0.1, 0.6, 0.3); P(C | a1, b1) = (0.4, 0.35, 0.25).
    assert_eq!(c.row(0, 3), &[0.1, 0.6, 0.3]);
    assert_eq!(c.row(1, 3), &[0.2, 0.5, 0.3]);
    assert_eq!(c.row(2, 3), &[0.3, 0.4, 0.3]);
    assert_eq!(c.row(3, 3), &[0.4, 0.35, 0.25]);
    // The writer uses rows for C; reading them back gives the same table.
    let text = write_bif(&net);
    assert!(text.contains("  (a1, b0) 0.3, 0.4, 0.3;\n"), "{text}");
    assert_eq!(parse_bif("w.bif", &text).unwrap(), net);
}

#[test]
fn default_fills_the_configurations_not_listed() {
    let text = "\
network t { }
variable A { type discrete [ 3 ] { x, y, z }; }
variable B { type discrete [ 2 ] { on, off }; }
probability ( A ) { table 0.2, 0.3, 0.5; }
probability ( B | A ) {
  default 0.9, 0.1;
  (y) 0.4, 0.6;
}
";
    let net = parse_bif("t.bif", text).unwrap();
    assert_eq!(net.cpts[1].values, vec![0.9, 0.1, 0.4, 0.6, 0.9, 0.1]);
}

#[test]
fn javabayes_style_quotes_comments_properties_and_no_commas() {
    let text = r#"// Bayesian network in the Interchange Format
network "Dog-Problem" { //5 variables
  property "credal set constant 0.2" ;
}
/* a block
   comment */ variable "light-on" {
  type discrete[2] { "true" "false" };
  property position = (218, 195) ;
}
variable "family-out" {
  type discrete[2] { "true" "false" };
}
probability ( "light-on" "family-out" ) { // no '|'
  ("true") 0.6 0.4;
  ("false") 0.05 0.95 ;
  property note = "x; y";
}
probability ( "family-out" ) {
  table 0.15 0.85 ;
}
"#;
    let net = parse_bif("dog.bif", text).unwrap();
    assert_eq!(net.name, "Dog-Problem");
    assert_eq!(net.properties, vec![r#""credal set constant 0.2""#]);
    assert_eq!(net.names(), ["light-on", "family-out"]);
    assert_eq!(net.variables[0].states, ["true", "false"]);
    assert_eq!(
        net.variables[0].properties,
        vec!["position = (218, 195)", r#"note = "x; y""#]
    );
    assert_eq!(net.cpts[0].parents, vec![1]);
    assert_eq!(net.cpts[0].values, vec![0.6, 0.4, 0.05, 0.95]);
    let written = write_bif(&net);
    assert!(written.starts_with("network Dog-Problem {\n  property \"credal set constant 0.2\";\n}\nvariable light-on {\n  type discrete [ 2 ] { true, false };\n  property position = (218, 195);\n"), "{written}");
    assert_eq!(parse_bif("w.bif", &written).unwrap(), net);
}

// ----- validation errors: exact `file:line:column: variable:` prefixes -----

const HEAD: &str = "network t { }\nvariable A {\n  type discrete [ 2 ] { a0, a1 };\n}\nvariable B {\n  type discrete [ 2 ] { b0, b1 };\n}\nprobability ( A ) {\n  table 0.5, 0.5;\n}\n";

#[test]
fn truncated_file_points_at_its_end() {
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5, 0.5;\n  (a1) 0.5"
    ));
    assert_prefix(&m, "t.bif:13:11: B: unexpected end of file", &["line 11"]);
}

#[test]
fn unknown_variable_in_probability_block() {
    let m = err(&format!(
        "{HEAD}probability ( B | Z ) {{\n  (a0) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(&m, "t.bif:11:19: B: unknown variable 'Z'", &[]);
}

#[test]
fn probability_block_for_undeclared_variable() {
    let m = err(&format!("{HEAD}probability ( Q ) {{ table 1.0; }}\n"));
    assert_prefix(
        &m,
        "t.bif:11:15: Q: probability block for 'Q'",
        &["not a declared"],
    );
}

#[test]
fn missing_probability_block_names_the_declaration() {
    let m = err(HEAD);
    assert_prefix(
        &m,
        "t.bif:5:10: B: variable 'B' has no probability block",
        &[],
    );
}

#[test]
fn wrong_number_of_entries_in_row_and_table() {
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5, 0.3, 0.2;\n  (a1) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:12:3: B: the row has 3 probabilities",
        &["2 states"],
    );
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  table 0.5, 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:12:3: B: the table of 'B' has 3 entries, expected 4",
        &[],
    );
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0, b0) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:12:3: B: the row names 2 parent state(s)",
        &["1 parent(s) (A)"],
    );
}

#[test]
fn non_numeric_and_out_of_range_probabilities() {
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5, abc;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:12:13: B: expected a probability, found 'abc'",
        &[],
    );
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 1.5, -0.5;\n}}\n"
    ));
    assert_prefix(&m, "t.bif:12:8: B: probability 1.5 is not in [0, 1]", &[]);
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5 0.5\n  (a1) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:13:3: B: expected a probability or ';', found '('",
        &[],
    );
}

#[test]
fn duplicate_state_variable_and_configuration() {
    let m = err("variable A {\n  type discrete [ 3 ] { x, y, x };\n}\n");
    assert_prefix(
        &m,
        "t.bif:2:31: A: variable 'A' declares state 'x' twice",
        &["line 2"],
    );
    let m = err(&format!(
        "{HEAD}variable A {{\n  type discrete [ 2 ] {{ u, v }};\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:11:10: A: variable 'A' is declared twice (first at line 2)",
        &[],
    );
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5, 0.5;\n  (a0) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:13:3: B: configuration (A=a0) of 'B' is given twice (first at line 12)",
        &[],
    );
    let m = err(&format!("{HEAD}probability ( A ) {{ table 0.5, 0.5; }}\n"));
    assert_prefix(
        &m,
        "t.bif:11:15: A: a second probability block for 'A' (first at line 8)",
        &[],
    );
}

#[test]
fn parent_state_not_declared() {
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5, 0.5;\n  (a2) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:13:4: B: 'a2' is not a state of parent 'A' (states: a0, a1)",
        &[],
    );
}

#[test]
fn missing_configuration_without_default() {
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a1) 0.5, 0.5;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:11:15: B: no probabilities for configuration (A=a0) of 'B'",
        &["default"],
    );
}

#[test]
fn state_count_differs_from_list() {
    let m = err("variable A {\n  type discrete [ 3 ] { x, y };\n}\n");
    assert_prefix(
        &m,
        "t.bif:2:19: A: variable 'A' declares [ 3 ] states but lists 2",
        &[],
    );
}

#[test]
fn rows_not_summing_to_one_name_variable_and_configuration() {
    let m = err(&format!(
        "{HEAD}probability ( B | A ) {{\n  (a0) 0.5, 0.5;\n  (a1) 0.5, 0.4999;\n}}\n"
    ));
    assert_prefix(
        &m,
        "t.bif:13:3: B: probabilities of 'B' given (A=a1) sum to 0.9999",
        &["1e-6"],
    );
    // Within 1e-6 is accepted, as the shared networks' 0.3333333 x 3 needs.
    let ok =
        format!("{HEAD}probability ( B | A ) {{\n  (a0) 0.5, 0.5;\n  (a1) 0.5, 0.4999995;\n}}\n");
    assert!(parse_bif("t.bif", &ok).is_ok());
}

#[test]
fn cycle_shows_the_whole_cycle_and_the_block_that_closed_it() {
    let text = "\
variable A { type discrete [ 2 ] { x, y }; }
variable B { type discrete [ 2 ] { x, y }; }
variable C { type discrete [ 2 ] { x, y }; }
probability ( B | A ) { (x) 0.5, 0.5; (y) 0.5, 0.5; }
probability ( C | B ) { (x) 0.5, 0.5; (y) 0.5, 0.5; }
probability ( A | C ) { (x) 0.5, 0.5; (y) 0.5, 0.5; }
";
    let m = err(text);
    assert_prefix(
        &m,
        "t.bif:6:15: A: arc C -> A would close the cycle C -> A -> B -> C",
        &[],
    );
    let m =
        err("variable A { type discrete [ 1 ] { x }; }\nprobability ( A | A ) { table 1.0; }\n");
    assert_prefix(&m, "t.bif:2:19: A: 'A' is listed as its own parent", &[]);
}

#[test]
fn garbage_and_bad_syntax_are_located() {
    let m = err("netwrok t { }\n");
    assert_prefix(
        &m,
        "t.bif:1:1: expected 'network', 'variable' or 'probability', found 'netwrok'",
        &[],
    );
    let m = err("variable A {\n  type continuous;\n}\n");
    assert_prefix(&m, "t.bif:2:8: A: only discrete variables", &[]);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bin.bif");
    std::fs::write(&p, b"network t {\n}\n\xff\xfe\x00garbage").unwrap();
    let m = read_bif(&p).unwrap_err().to_string();
    assert_prefix(&m, &format!("{}:3: not UTF-8", p.display()), &[]);
}

// ----- write-then-read over random networks -----

fn arb_name() -> impl Strategy<Value = String> {
    prop_oneof![
        "[a-zA-Z_][a-zA-Z0-9_.-]{0,6}",
        // Names that need quoting: spaces, punctuation, quotes, backslashes, comment starts.
        "[a-z \"\\\\{}(),;|/*é]{0,5}",
    ]
}

fn arb_net() -> impl Strategy<Value = BayesNet> {
    (1usize..5)
        .prop_flat_map(|n| {
            (
                proptest::collection::vec(1usize..4, n),
                proptest::collection::vec(proptest::bool::weighted(0.5), n * n),
                proptest::collection::vec(arb_name(), n),
                proptest::collection::vec(0.0f64..1.0, 256),
                "[a-zA-Z \"]{0,8}",
            )
        })
        .prop_map(|(cards, arcs, names, raw, netname)| {
            let n = cards.len();
            let variables: Vec<Variable> = (0..n)
                .map(|v| {
                    let mut var = Variable::new(
                        format!("{}#{v}", names[v]),
                        (0..cards[v])
                            .map(|s| format!("{}{s}", names[(v + s) % n]))
                            .collect(),
                    );
                    if v == 0 {
                        var.properties.push("label = \"first; node\"".into());
                    }
                    var
                })
                .collect();
            let mut k = 0;
            let cpts: Vec<Cpt> = (0..n)
                .map(|v| {
                    // Parents among earlier nodes, in descending order (not sorted).
                    let parents: Vec<usize> = (0..v).rev().filter(|&p| arcs[v * n + p]).collect();
                    let q: usize = parents.iter().map(|&p| cards[p]).product();
                    let r = cards[v];
                    let mut values = Vec::with_capacity(q * r);
                    for _ in 0..q {
                        let row: Vec<f64> = (0..r)
                            .map(|_| {
                                k += 1;
                                raw[k % raw.len()] + 1e-3
                            })
                            .collect();
                        let sum: f64 = row.iter().sum();
                        values.extend(row.iter().map(|x| x / sum));
                    }
                    Cpt { parents, values }
                })
                .collect();
            let mut net = BayesNet::new(netname, variables, cpts).unwrap();
            net.properties.push("author = \"proptest\"".into());
            net
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn write_then_read_is_the_identity(net in arb_net()) {
        let text = write_bif(&net);
        let back = parse_bif("p.bif", &text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(back, net);
    }
}

// ----- DOT -----

#[test]
fn dot_round_trips_names_edges_and_labels() {
    let names: Vec<String> = ["plain", "with space", "quote\"d", "back\\slash", "isolated"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let edges = vec![(0, 1), (1, 2), (0, 3)];
    let labels: Vec<String> = vec!["0.9".into(), "a \"b\"".into(), "1".into()];
    let text = write_dot("G", &names, &edges, Some(&labels));
    assert!(
        text.starts_with("digraph \"G\" {\n  \"plain\";\n"),
        "{text}"
    );
    assert!(
        text.contains("  \"with space\" -> \"quote\\\"d\" [label=\"a \\\"b\\\"\"];\n"),
        "{text}"
    );
    let (n2, e2) = read_dot("g.dot", &text).unwrap();
    assert_eq!(n2, names);
    assert_eq!(e2, edges);
    let plain = write_dot("G", &names, &edges, None);
    assert!(!plain.contains("label"));
    assert_eq!(read_dot("g.dot", &plain).unwrap(), (names, edges));
}

#[test]
fn dot_reads_hand_written_graphviz() {
    let text = r#"
# preprocessor-style comment
strict digraph G {
  graph [rankdir=LR]; node [shape=box];
  "A" -> "B";
  B -> C [label="0.9", color=red]   // trailing comment
  A; D
  /* block */ subgraph cluster_x { label = "x"; E -> A:n }
  F -> G -> C
  A -> B
}
"#;
    let (names, edges) = read_dot("h.dot", text).unwrap();
    assert_eq!(names, ["A", "B", "C", "D", "E", "F", "G"]);
    assert_eq!(edges, vec![(0, 1), (1, 2), (4, 0), (5, 6), (6, 2)]);
}

#[test]
fn dot_errors_are_located() {
    let e = read_dot("u.dot", "graph G {\n  a -- b\n}\n")
        .unwrap_err()
        .to_string();
    assert_prefix(&e, "u.dot:1:1: an undirected graph", &[]);
    let e = read_dot("u.dot", "digraph G {\n  a -- b\n}\n")
        .unwrap_err()
        .to_string();
    assert_prefix(&e, "u.dot:2:5: '--' is an undirected edge", &[]);
    let e = read_dot("u.dot", "digraph G {\n  a -> b;\n")
        .unwrap_err()
        .to_string();
    assert_prefix(&e, "u.dot:3:1: unexpected end of file", &["line 1"]);
    let e = read_dot("u.dot", "digraph G {\n  a -> \"b\n}\n")
        .unwrap_err()
        .to_string();
    assert_prefix(&e, "u.dot:2:8: unterminated quoted string", &[]);
}

#[test]
fn read_structure_dispatches_on_extension_and_names_cycles() {
    let asia = read_bif(network_path("asia")).unwrap();
    let (names, dag) = read_structure(network_path("asia")).unwrap();
    assert_eq!(names, asia.names());
    assert_eq!(dag, asia.dag);

    let dir = tempfile::tempdir().unwrap();
    let dot = dir.path().join("asia.dot");
    std::fs::write(&dot, write_dot("asia", &names, &dag.edges(), None)).unwrap();
    let (n2, d2) = read_structure(&dot).unwrap();
    assert_eq!((n2.clone(), d2), (names.clone(), dag));
    assert_eq!(read_dot_file(&dot).unwrap().0, n2);

    let gv = dir.path().join("cyc.GV");
    std::fs::write(&gv, "digraph {\n  A -> B\n  B -> C\n  C -> A\n}\n").unwrap();
    let e = read_structure(&gv).unwrap_err().to_string();
    assert_prefix(
        &e,
        &format!(
            "{}:4:5: A: arc C -> A would close the cycle C -> A -> B -> C",
            gv.display()
        ),
        &[],
    );
    let other = dir.path().join("x.txt");
    std::fs::write(&other, "").unwrap();
    let e = read_structure(&other).unwrap_err().to_string();
    assert!(e.contains("unknown structure format"), "{e}");
}

/// Parse times of the large networks (release): `cargo test --release -- --ignored bif_parse_times --nocapture`.
#[test]
#[ignore]
fn bif_parse_times() {
    for name in ["mildew", "barley", "alarm", "hailfinder", "water"] {
        let path: PathBuf = network_path(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let reps = 20;
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            std::hint::black_box(parse_bif(name, &text).unwrap());
        }
        let parse = t0.elapsed().as_secs_f64() / reps as f64;
        let net = parse_bif(name, &text).unwrap();
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            std::hint::black_box(write_bif(&net));
        }
        let write = t0.elapsed().as_secs_f64() / reps as f64;
        println!(
            "{name:>10}: {:>8} bytes  parse {:.2} ms  write {:.2} ms",
            text.len(),
            parse * 1e3,
            write * 1e3
        );
    }
}
