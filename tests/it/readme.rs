//! The README's quoted results come from commands this test runs: the quick tour's commands
//! are taken from the README itself, run, and every line of the quoted output and every arc
//! and accuracy the prose names are checked against what the commands print and the ground
//! truth, so the README cannot drift from the program.

use std::collections::BTreeSet;

use crate::common::{bnlab, root};

/// The text of the README section titled `title` (up to the next `## ` heading).
fn section(readme: &str, title: &str) -> String {
    let start = readme
        .find(&format!("\n## {title}\n"))
        .unwrap_or_else(|| panic!("README has no section '{title}'"));
    let rest = &readme[start + 1..];
    let end = rest[3..].find("\n## ").map_or(rest.len(), |e| e + 3);
    rest[..end].to_string()
}

/// The fenced blocks of `text` with the given info string, in order.
fn blocks(text: &str, info: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    for line in text.lines() {
        match &mut cur {
            None if line.trim_end() == format!("```{info}") => cur = Some(String::new()),
            Some(b) if line.trim_end() == "```" => {
                out.push(std::mem::take(b));
                cur = None;
            }
            Some(b) => {
                b.push_str(line);
                b.push('\n');
            }
            None => {}
        }
    }
    out
}

/// The arcs `a → b` written in `text`.
fn arcs(text: &str) -> Vec<(String, String)> {
    let words: Vec<&str> = text
        .split(|c: char| c.is_whitespace() || ",.:;()".contains(c))
        .filter(|w| !w.is_empty())
        .collect();
    words
        .windows(3)
        .filter(|w| w[1] == "→")
        .map(|w| (w[0].to_string(), w[2].to_string()))
        .collect()
}

#[test]
fn quick_tour_output_and_claims_are_what_the_commands_give() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let tour = section(&readme, "Quick tour");
    let script = blocks(&tour, "sh").remove(0);
    let quoted = blocks(&tour, "text").remove(0);
    let dir = tempfile::tempdir().unwrap();
    let tmp = dir.path().display().to_string();
    // The commands as the README gives them, with /tmp/bn in a fresh directory and the
    // bnlab built for the tests first on the PATH.
    let bin = std::path::PathBuf::from(bnlab().get_program());
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = std::process::Command::new("sh")
        .args(["-e", "-c", &script.replace("/tmp/bn", &tmp)])
        .current_dir(root())
        .env("PATH", path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).replace(&tmp, "/tmp/bn");
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let printed: BTreeSet<&str> = stdout.lines().map(str::trim_end).collect();
    for line in quoted.lines().filter(|l| !l.trim().is_empty()) {
        assert!(
            printed.contains(line.trim_end()),
            "the README quotes '{line}', the commands print:\n{stdout}"
        );
    }
    // The DAG the ensemble printed: its `  a -> b  (NN%)` lines.
    let dag: BTreeSet<(String, String)> = stdout
        .lines()
        .filter_map(|l| {
            let l = l.strip_prefix("  ")?;
            let (arc, rest) = l.split_once("  (")?;
            rest.ends_with("%)").then_some(())?;
            let (a, b) = arc.split_once(" -> ")?;
            Some((a.to_string(), b.to_string()))
        })
        .collect();
    assert!(!dag.is_empty(), "{stdout}");
    let (names, truth) =
        bnlab::network::dot::read_structure(root().join("data/grasp/truth.dot")).unwrap();
    let truth: BTreeSet<(String, String)> = truth
        .edges()
        .into_iter()
        .map(|(a, b)| (names[a].clone(), names[b].clone()))
        .collect();
    // The prose after the quote, sentence by sentence.
    let prose = &tour[tour.rfind("```").unwrap() + 3..];
    let sentences: Vec<&str> = prose.split(". ").collect();
    let printed_acc: Vec<f64> = stdout
        .lines()
        .filter_map(|l| l.split("accuracy ").nth(1)?.trim().parse().ok())
        .collect();
    let mut checked = 0;
    for s in &sentences {
        let s = s.replace('\n', " ");
        let named = arcs(&s);
        if s.contains("are in the ground truth") {
            // "Four of the six arcs are in the ground truth: ..." — every one listed is in
            // the printed DAG and in the truth, and the counts are right.
            for a in &named {
                assert!(dag.contains(a) && truth.contains(a), "{a:?}: {s}");
            }
            let count = ["One", "Two", "Three", "Four", "Five", "Six"]
                .iter()
                .position(|w| s.trim_start().starts_with(w))
                .map(|i| i + 1);
            assert_eq!(count, Some(named.len()), "{s}");
            assert!(
                s.contains(&format!("of the {} arcs", number(dag.len()))),
                "{s}"
            );
            let in_truth = dag.iter().filter(|a| truth.contains(a)).count();
            assert_eq!(in_truth, named.len(), "{s}");
            checked += 1;
        } else if s.contains("is not in it") {
            let a = &named[0];
            assert!(dag.contains(a) && !truth.contains(a), "{a:?}: {s}");
            checked += 1;
        } else if s.contains("reversed") {
            let (a, b) = (&named[0], &named[1]);
            assert!(dag.contains(a) && truth.contains(b), "{s}");
            assert_eq!((&a.0, &a.1), (&b.1, &b.0), "{s}");
            checked += 1;
        }
        // Every accuracy the prose names is a printed accuracy, rounded to its digits.
        for claim in s.split("accuracy ").skip(1) {
            let word = claim.split_whitespace().next().unwrap_or("");
            let claimed: f64 = word.trim_end_matches([',', '.']).parse().unwrap();
            assert!(
                printed_acc
                    .iter()
                    .any(|p| (p * 100.0).round() / 100.0 == claimed),
                "{claimed} not among {printed_acc:?}"
            );
            checked += 1;
        }
    }
    // Three arc sentences and two accuracies.
    assert!(checked >= 5, "the README's claims were not found: {prose}");
}

/// The English word for a small count, as the README writes it.
fn number(n: usize) -> &'static str {
    [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine",
    ]
    .get(n)
    .copied()
    .unwrap_or("many")
}

/// The text between the first backquoted `start`… and its closing backquote in `text`.
fn quoted_after<'a>(text: &'a str, start: &str) -> &'a str {
    let at = text
        .find(&format!("`{start}"))
        .unwrap_or_else(|| panic!("README quotes no `{start}…`"));
    let rest = &text[at + 1..];
    &rest[..rest.find('`').unwrap()]
}

/// The error message the README gives as its example is what `bnlab` prints for that cell:
/// the README's own sample command, then its line 6 with `maybe` in column 4 (lung).
#[test]
fn error_example_is_what_score_prints() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let quoted = quoted_after(&readme, "error: /tmp/bn/bad.csv");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("asia.csv");
    let net = root().join("data/networks/asia.bif");
    let o = bnlab()
        .args([
            "sample",
            net.to_str().unwrap(),
            "-n",
            "5000",
            "--seed",
            "1",
            "-o",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.get(3), Some(&"lung"), "column 4 is lung");
    let mut cells: Vec<String> = lines[5].split(',').map(String::from).collect();
    cells[3] = "maybe".into();
    lines[5] = cells.join(",");
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let o = bnlab()
        .args(["score", "--data"])
        .arg(&bad)
        .args(["--network", net.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err =
        String::from_utf8_lossy(&o.stderr).replace(&dir.path().display().to_string(), "/tmp/bn");
    assert_eq!(err.trim_end(), quoted, "the README quotes: {quoted}");
}

/// The README's `replay ... --json` example prints what its comment shows (the fields it
/// quotes, with their values).
#[test]
fn replay_json_example_is_what_replay_prints() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let sec = section(&readme, "Sessions and replay");
    let block = blocks(&sec, "sh")
        .into_iter()
        .find(|b| b.contains("--json"))
        .expect("a replay --json example");
    let lines: Vec<&str> = block.lines().collect();
    let k = lines.iter().position(|l| l.contains("--json")).unwrap();
    let args: Vec<&str> = lines[k].split_whitespace().collect();
    assert_eq!(&args[..2], ["bnlab", "replay"]);
    let comment = lines[k + 1]
        .strip_prefix("# ")
        .expect("the output as a comment");
    let o = bnlab()
        .args(&args[1..])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The comment is the start of the object; `...` stands for the fields it leaves out.
    let fields = comment.trim_end_matches("...}").trim_end_matches(',');
    let quoted: serde_json::Value = serde_json::from_str(&format!("{fields}}}")).unwrap();
    let quoted = quoted.as_object().unwrap();
    assert!(!quoted.is_empty());
    for (key, value) in quoted {
        assert_eq!(&got[key], value, "{key}: the README quotes {comment}");
    }
}

/// The figures the README quotes for `exact` (parent sets to score on CHILD, unbounded and
/// with `--max-parents 3`) are the ones `bnlab learn --algo exact` prints before it starts.
#[test]
fn exact_figures_are_what_exact_prints() {
    use std::io::BufRead;
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let row = readme
        .lines()
        .find(|l| l.starts_with("| `exact` |"))
        .expect("the exact row");
    let claim = row
        .split("(CHILD, 20 nodes: ")
        .nth(1)
        .expect("the CHILD figures");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("child.csv");
    let o = bnlab()
        .arg("sample")
        .arg(crate::common::network_path("child"))
        .args(["-n", "300", "--seed", "1", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success());
    // The estimate comes first; the search itself is not waited for.
    let mut child = bnlab()
        .args(["learn", "--algo", "exact", "--data"])
        .arg(&csv)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    child.kill().ok();
    child.wait().ok();
    let numbers: Vec<f64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|w| !w.is_empty())
        .map(|w| w.parse().unwrap())
        .collect();
    // "exact: N parent sets to score on 20 nodes x 300 rows; ... (--max-parents 3 needs M)"
    assert!(line.starts_with("exact: "), "{line}");
    let (all, bounded) = (numbers[0], *numbers.last().unwrap());
    assert_eq!(numbers[1], 20.0, "{line}");
    let millions = format!("{:.1} million unbounded", all / 1e6);
    assert!(claim.contains(&millions), "{millions} vs {claim}");
    let grouped = group_thousands(bounded as u64);
    assert!(
        claim.contains(&format!("{grouped} with `--max-parents 3`")),
        "{grouped} vs {claim}"
    );
}

/// `23200` as the README writes it: `23 200`.
fn group_thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// The README's table of example sessions says what each session file holds: its learner,
/// roots, subsets, resamples, threshold, truth, split and prior, as the session has them.
#[test]
fn example_sessions_table_matches_the_session_files() {
    use bnlab::ensemble::{Roots, Subsets};
    use bnlab::learn::Algo;
    use bnlab::session::model::Threshold;
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let row = |name: &str| -> String {
        readme
            .lines()
            .find(|l| l.starts_with(&format!("| `sessions/{name}.ron` |")))
            .unwrap_or_else(|| panic!("no README row for {name}"))
            .to_string()
    };
    let mut checked = 0;
    for name in ["grasp", "car", "incinerator", "alarm"] {
        let s = bnlab::session::load(&root().join(format!("sessions/{name}.ron"))).unwrap();
        let text = row(name);
        let l = s.learning.as_ref().unwrap();
        let mut claims: Vec<String> = Vec::new();
        match &l.runs.algo {
            Algo::GsMwst(_) => claims.push("GS+MWST".into()),
            Algo::Hc(_) => claims.push("hill climbing".into()),
            other => panic!("{name}: the table has no wording for {other:?}"),
        }
        if l.runs.roots == Roots::All {
            claims.push("every root".into());
        }
        if let Some(b) = l.runs.bootstrap {
            claims.push(format!("{b} bootstrap resamples"));
        }
        match &l.runs.subsets {
            Subsets::All => {}
            Subsets::Cover { size } => {
                let k = bnlab::ensemble::decompose::cover(s.nodes.len(), *size)
                    .unwrap()
                    .subsets
                    .len();
                claims.push(format!("{} covering subsets of {size} nodes", number(k)));
            }
            Subsets::Manual(sets) => {
                let all = sets.iter().filter(|v| v.len() == s.nodes.len()).count();
                claims.push(format!("{} subset studies", number(sets.len() - all)));
                if all == 1 {
                    claims.push("plus all nodes".into());
                }
            }
        }
        match s.edges.threshold {
            Threshold::Value(t) => claims.push(format!("threshold {t}")),
            Threshold::Auto => claims.push("the automatic threshold".into()),
        }
        if !s.edges.forced.is_empty() || !s.edges.forbidden.is_empty() {
            claims.push("expert edits".into());
        }
        if let Some(t) = &s.truth {
            if name == "grasp" {
                claims.push(format!("ground truth `{}`", t.trim_start_matches("../")));
            }
        }
        // Which nodes get a PCA and which soft weights, by name in file order.
        let pca: Vec<&str> = s
            .nodes
            .iter()
            .filter(|n| {
                matches!(
                    &n.kind,
                    bnlab::prep::spec::NodeKind::Continuous {
                        reduce: Some(_),
                        ..
                    }
                )
            })
            .map(|n| n.name.as_str())
            .collect();
        let soft: Vec<&str> = s
            .nodes
            .iter()
            .filter(|n| {
                matches!(
                    &n.kind,
                    bnlab::prep::spec::NodeKind::Continuous { soft: Some(f), .. } if *f > 0.0
                )
            })
            .map(|n| n.name.as_str())
            .collect();
        if !pca.is_empty() {
            claims.push(format!("PCA on {}", pca.join(", ")));
        }
        if !soft.is_empty() {
            let (last, rest) = soft.split_last().unwrap();
            claims.push(format!("soft weights on {} and {last}", rest.join(", ")));
        }
        if let Some(sp) = &s.split {
            if let bnlab::session::model::SplitMethod::PerState(n) = sp.method {
                claims.push(format!("{n} test grasps per {}", sp.target));
            }
        }
        if let Some(m) = &s.model {
            if let bnlab::infer::fit::Prior::BDeu { .. } = m.prior {
                claims.push("BDeu-fitted parameters".into());
            }
        }
        for c in claims {
            assert!(
                text.contains(&c),
                "{name}: the README row lacks '{c}': {text}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 12, "{checked}");
}

/// `text` with what depends on the machine masked: cells of time and memory columns (by
/// their header) and, in prose, numbers followed by a time or memory unit.
fn mask_volatile(text: &str) -> Vec<String> {
    let volatile = |h: &str| {
        let h = h.trim();
        h.contains("seconds") || h.contains("ms/run") || h.contains("MiB") || h == "wall"
    };
    let unit =
        |w: &str| ["s", "ms", "MiB", "GiB"].contains(&w.trim_end_matches([')', ',', '.', ';']));
    let mut out = Vec::new();
    let mut header: Option<Vec<bool>> = None;
    for line in text.lines().map(str::trim_end) {
        if line.is_empty() {
            continue;
        }
        if let Some(cells) = line.strip_prefix('|') {
            let cells: Vec<&str> = cells.trim_end_matches('|').split('|').collect();
            let mask = header.get_or_insert_with(|| cells.iter().map(|c| volatile(c)).collect());
            let row: Vec<String> = cells
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    if mask.get(k).copied().unwrap_or(false) && !c.trim().starts_with('-') {
                        "#".to_string()
                    } else {
                        c.split_whitespace().collect::<Vec<_>>().join(" ")
                    }
                })
                .collect();
            out.push(format!("|{}|", row.join("|")));
            continue;
        }
        header = None;
        // Headings are compared by their text: the record nests them one level deeper.
        let line = line.trim_start_matches('#');
        let words: Vec<&str> = line.split_whitespace().collect();
        let masked: Vec<String> = words
            .iter()
            .enumerate()
            .map(|(k, w)| {
                let number = w
                    .trim_start_matches(['(', '≈', '~'])
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit());
                if number && words.get(k + 1).is_some_and(|u| unit(u)) {
                    "#".to_string()
                } else {
                    w.to_string()
                }
            })
            .collect();
        out.push(masked.join(" "));
    }
    out
}

/// The section of benches/EXPERIMENTS.md that records `bnlab experiment NAME`.
fn recorded_experiment(name: &str) -> String {
    let doc = std::fs::read_to_string(root().join("benches/EXPERIMENTS.md")).unwrap();
    section(&doc, &format!("`bnlab experiment {name}`"))
        .lines()
        .skip(1)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Runs `bnlab experiment NAME` (full size, as recorded) and requires its output to be the
/// recorded section line for line, times and memory aside.
fn experiment_is_as_recorded(name: &str) {
    let o = bnlab()
        .args(["experiment", name, "--threads", "2"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = mask_volatile(&String::from_utf8_lossy(&o.stdout));
    let want = mask_volatile(&recorded_experiment(name));
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(
            g, w,
            "benches/EXPERIMENTS.md, `bnlab experiment {name}`, line {k} of the section"
        );
    }
    assert_eq!(got.len(), want.len(), "{name}: number of lines");
}

/// The CAR, INSURANCE and grasp tables that benches/EXPERIMENTS.md (and so the README)
/// quote are what the commands print (a few seconds each).
#[test]
fn car_insurance_grasp_experiments_are_as_recorded() {
    for name in ["car", "insurance", "grasp"] {
        experiment_is_as_recorded(name);
    }
}

/// The same for the long experiments (minutes each): `cargo test --release -- --ignored
/// experiments_are_as_recorded`.
#[test]
#[ignore]
fn long_experiments_are_as_recorded() {
    for name in ["alarm", "incinerator", "beyond"] {
        experiment_is_as_recorded(name);
    }
}

/// A markdown table: the bold title above it, the header and the rows (cells trimmed).
struct MdTable {
    title: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl MdTable {
    /// The cell in the row whose first cells are `key` and column `col`.
    fn cell(&self, key: &[&str], col: &str) -> &str {
        let c = self
            .header
            .iter()
            .position(|h| h == col)
            .unwrap_or_else(|| panic!("{}: no column {col}", self.title));
        let r = self
            .rows
            .iter()
            .find(|r| r.iter().zip(key).all(|(a, b)| a == b))
            .unwrap_or_else(|| panic!("{}: no row {key:?}", self.title));
        &r[c]
    }
}

/// The markdown tables of `text`.
fn md_tables(text: &str) -> Vec<MdTable> {
    let mut out: Vec<MdTable> = Vec::new();
    let mut title = String::new();
    let mut cur: Option<MdTable> = None;
    for line in text.lines() {
        let l = line.trim();
        if let Some(body) = l.strip_prefix('|') {
            let cells: Vec<String> = body
                .trim_end_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect();
            match &mut cur {
                None => {
                    cur = Some(MdTable {
                        title: title.clone(),
                        header: cells,
                        rows: Vec::new(),
                    })
                }
                Some(t) if cells.iter().all(|c| c.chars().all(|ch| ch == '-')) => {
                    let _ = t;
                }
                Some(t) => t.rows.push(cells),
            }
        } else {
            out.extend(cur.take());
            if l.starts_with("**") {
                title = l.trim_matches('*').to_string();
            }
        }
    }
    out.extend(cur);
    out
}

/// The table of `text` whose title starts with `title`.
fn md_table<'a>(tables: &'a [MdTable], title: &str) -> &'a MdTable {
    tables
        .iter()
        .find(|t| t.title.starts_with(title))
        .unwrap_or_else(|| panic!("no table titled '{title}…'"))
}

/// The numbers the README's "Where bnlab differs" summary quotes are those of the recorded
/// experiment tables (which `car_insurance_grasp_experiments_are_as_recorded` and the
/// ignored `long_experiments_are_as_recorded` tie to the commands).
#[test]
fn readme_experiment_summary_matches_the_recorded_tables() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let summary = section(&readme, "Performance and experiments").replace('\n', " ");
    let summary = summary.split_whitespace().collect::<Vec<_>>().join(" ");
    let has = |claim: String| {
        assert!(summary.contains(&claim), "the README should say: {claim}");
    };
    // CAR: the all-roots ensemble at 0.75 over ten data sets, and the single learners.
    let car = md_tables(&recorded_experiment("car"));
    let rep = md_table(&car, "Car: 10 fresh data sets");
    let of10 = |m: &str| {
        rep.cell(&[m], "CPDAG exact")
            .split_whitespace()
            .next()
            .unwrap()
            .to_string()
    };
    has(format!(
        "CPDAG-exact in {} (directed rule) and {} (undirected rule) of ten",
        of10("gs-mwst all roots ≥0.75, directed"),
        of10("gs-mwst all roots ≥0.75, undirected")
    ));
    assert_eq!(of10("tabu"), of10("ges"));
    has(format!(
        "tabu and GES from the empty graph in {} of 10",
        of10("tabu")
    ));
    let roots = md_table(
        &car,
        "Car, 15 000 rows (columns shuffled): GS+MWST from each root",
    );
    let miss = roots.rows.iter().filter(|r| r[5] != "–").count();
    has(format!(
        "on CAR {} of the {} roots miss one",
        miss,
        roots.rows.len()
    ));
    // INSURANCE: PC is the closest single learner.
    let ins = md_tables(&recorded_experiment("insurance"));
    let learners = md_table(
        &ins,
        "INSURANCE, 20000 rows (columns shuffled): every learner",
    );
    let closest = learners
        .rows
        .iter()
        .filter(|r| r[0] != "(true DAG)")
        .filter_map(|r| Some((r[1].parse::<u32>().ok()?, r[0].clone())))
        .min()
        .unwrap()
        .1;
    // The learner family (a PC variant counts as PC).
    let family = closest.split_whitespace().next().unwrap().to_uppercase();
    has(format!("{family} is the closest"));
    // Incinerator: how often exact shields F→E←W, the oracle discretization, and from which
    // N the BIC optimum is the true class.
    let inc = md_tables(&recorded_experiment("incinerator"));
    let alt = md_table(
        &inc,
        "Incinerator, N=5000 (columns shuffled): other discretizations",
    );
    let errors = alt.cell(&["Gcomp"], "exact's errors (data sets)");
    let fw = errors
        .split("extra W→F (")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .unwrap();
    has(format!("in most data sets ({fw} of 10)"));
    has(format!(
        "from {} % to {} %",
        alt.cell(&["Gcomp"], "exact % CPDAG exact"),
        alt.cell(&["hidden components (oracle)"], "exact % CPDAG exact")
    ));
    let cp = md_table(
        &inc,
        "Incinerator (columns shuffled): % of data sets where the learned DAG is Markov",
    );
    let ns = ["N=5000", "N=10000", "N=20000", "N=50000"];
    let first_all = ns
        .iter()
        .position(|n| {
            ns[ns.iter().position(|m| m == n).unwrap()..]
                .iter()
                .all(|m| cp.cell(&["Gcomp", "exact"], m) == "100")
        })
        .map(|k| ns[k].trim_start_matches("N="))
        .expect("exact reaches the true class at some N");
    let n: u64 = first_all.parse().unwrap();
    has(format!("From N = {} on", group_thousands(n)));
}

/// The benchmark figures the README quotes are the ones benches/README.md records (which
/// gives the command, machine and load of each), and its search-quality counts are what
/// that file's table gives.
#[test]
fn readme_benchmark_figures_are_the_recorded_ones() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let benches = std::fs::read_to_string(root().join("benches/README.md")).unwrap();
    let perf = section(&readme, "Performance and experiments");
    let para = perf.split("\n\n").nth(1).unwrap().replace('\n', " ");
    // Every time the paragraph quotes is written the same way in the record.
    let mut times = 0;
    let words: Vec<&str> = para.split_whitespace().collect();
    for w in words.windows(2) {
        let num = w[0].trim_start_matches('(');
        if w[1].trim_end_matches([',', ')', '.']) == "s" && num.parse::<f64>().is_ok() {
            assert!(
                benches.contains(&format!("{num} s"))
                    || benches.contains(&format!("**{num}**"))
                    || benches.contains(&format!("| {num} ")),
                "README quotes {num} s, benches/README.md does not have it"
            );
            times += 1;
        }
    }
    assert!(times >= 4, "{para}");
    // The search-quality table: per network, bnlab hc's and GES's mean BIC vs pyAgrum's.
    let tables = md_tables(&benches);
    let t = tables
        .iter()
        .find(|t| t.header.iter().any(|h| h == "mean BIC (orders)"))
        .expect("the search-quality table");
    let col = |h: &str| t.header.iter().position(|x| x == h).unwrap();
    let (net, tool, learner, bic) = (
        col("network"),
        col("tool"),
        col("learner"),
        col("mean BIC (orders)"),
    );
    let mean = |n: &str, tl: &str, l: &str| -> f64 {
        t.rows
            .iter()
            .find(|r| r[net] == n && r[tool] == tl && r[learner] == l)
            .unwrap_or_else(|| panic!("{n} {tl} {l}"))[bic]
            .parse()
            .unwrap()
    };
    let nets: BTreeSet<&str> = t.rows.iter().map(|r| r[net].as_str()).collect();
    let at_least = |l: &str| {
        nets.iter()
            .filter(|n| mean(n, "bnlab", l) >= mean(n, "pyagrum", "hc"))
            .count()
    };
    let k = nets.len();
    assert!(
        para.contains(&format!(
            "hc's mean BIC is at least pyAgrum's hill climbing on {} of {k} networks, GES's on {} of {k}",
            at_least("hc"),
            at_least("ges")
        )),
        "{para}"
    );
}

/// Every file under /tmp/bn that a README block reads is written earlier in the same block or
/// in the Quick tour (no example needs a file no command creates); the command that writes
/// `/tmp/bn/new-grasps.csv` runs and gives rows of the grasp data's columns.
#[test]
fn readme_examples_create_the_new_rows_they_predict() {
    let readme = std::fs::read_to_string(crate::common::root().join("README.md")).unwrap();
    let mut checked = 0;
    for b in blocks(&readme, "sh") {
        let mut written = Vec::new();
        for line in b.lines() {
            let reads_new = line.contains("--data /tmp/bn/new-grasps.csv");
            if line.contains("> /tmp/bn/new-grasps.csv") {
                written.push(line.to_string());
            }
            if reads_new {
                assert!(!written.is_empty(), "read before it is written: {line}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 3, "{checked}");
    let line = readme
        .lines()
        .find(|l| l.contains("> /tmp/bn/new-grasps.csv"))
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let tmp = dir.path().display().to_string();
    let o = std::process::Command::new("sh")
        .current_dir(crate::common::root())
        .args(["-e", "-c", &line.replace("/tmp/bn", &tmp)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let new = std::fs::read_to_string(dir.path().join("new-grasps.csv")).unwrap();
    let data = std::fs::read_to_string(crate::common::root().join("data/grasp/grasp.csv")).unwrap();
    assert_eq!(new.lines().next(), data.lines().next(), "the data's header");
    assert_eq!(new.lines().count(), 21);
}
