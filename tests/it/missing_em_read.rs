//! The reader of `--missing em` (`Incomplete::read`): its errors name file, line and column
//! like the other CSV readers, with the same line numbers for LF and CRLF files (blank lines
//! and quoted line breaks counted).

use bnlab::data::missing::Incomplete;
use bnlab::network::bif::read_bif;

use crate::common::{bnlab, network_path};

const HEAD: &str = "asia,tub,smoke,lung,bronc,either,xray,dysp";

/// The file's text with `\n` or `\r\n` line ends.
fn write(dir: &std::path::Path, name: &str, lines: &[&str], crlf: bool) -> std::path::PathBuf {
    let end = if crlf { "\r\n" } else { "\n" };
    let p = dir.join(name);
    std::fs::write(&p, lines.join(end) + end).unwrap();
    p
}

#[test]
fn incomplete_read_errors_name_file_line_and_column_in_lf_and_crlf_files() {
    let dir = tempfile::tempdir().unwrap();
    let net = read_bif(network_path("asia")).unwrap();
    // Line 3 is blank; line 5 holds the undeclared label `maybe` in column 4 (lung).
    let lines = [
        HEAD,
        "no,no,yes,no,yes,no,no,yes",
        "",
        "no,,yes,no,yes,no,no,yes",
        "no,no,yes,maybe,yes,no,no,yes",
    ];
    for crlf in [false, true] {
        let name = if crlf { "crlf.csv" } else { "lf.csv" };
        let csv = write(dir.path(), name, &lines, crlf);
        let e = Incomplete::read(&csv, Some(&net)).unwrap_err().to_string();
        assert!(e.contains(&format!("{name}:5:4: lung")), "{e}");
        assert!(e.contains("label 'maybe' is not a declared state"), "{e}");
        // The command line says the same.
        let o = bnlab()
            .args(["fit", "--data"])
            .arg(&csv)
            .arg("--network")
            .arg(network_path("asia"))
            .args(["--missing", "em", "-o"])
            .arg(dir.path().join("x.bif"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(err.contains(&format!("{name}:5:4: lung")), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // A quoted cell spanning two lines moves the later lines down by one, in both files.
    for crlf in [false, true] {
        let csv = write(
            dir.path(),
            "q.csv",
            &["a,b", "\"x", "y\",1", "z,", "z,2", ",w"],
            crlf,
        );
        let inc = Incomplete::read(&csv, None).unwrap();
        assert_eq!(inc.missing(1), [1]);
        assert_eq!(inc.missing(0), [3]);
        let mut states = std::collections::HashMap::new();
        states.insert("a".to_string(), vec!["z".to_string()]);
        states.insert("b".to_string(), vec!["1".to_string(), "2".to_string()]);
        let declared = Declared(states);
        let e = Incomplete::read(&csv, Some(&declared))
            .unwrap_err()
            .to_string();
        assert!(e.contains("q.csv:2:1: a"), "{e}");
        let e = Incomplete::read(
            write(dir.path(), "w.csv", &["a,b", "z,1", "z,w"], crlf),
            Some(&declared),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("w.csv:3:2: b") && e.contains("'w'"), "{e}");
    }
    // A column with no observed value and a file without rows name their place too.
    let e = Incomplete::read(write(dir.path(), "e.csv", &["a,b", "1,", "2,"], true), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("e.csv:1:2: b") && e.contains("no observed value"),
        "{e}"
    );
    let e = Incomplete::read(write(dir.path(), "h.csv", &["a,b"], true), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("h.csv:2") && e.contains("no data rows"), "{e}");
}

/// Declared states by column name (a stand-in for a network).
struct Declared(std::collections::HashMap<String, Vec<String>>);

impl bnlab::data::DeclaredStates for Declared {
    fn declared_states(&self, name: &str) -> Option<&[String]> {
        self.0.get(name).map(Vec::as_slice)
    }

    fn source_name(&self) -> &str {
        "test"
    }
}
