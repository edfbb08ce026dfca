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
