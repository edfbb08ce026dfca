//! No import cycles between sibling modules (ARCHITECTURE.md, "Module dependencies"): the
//! `crate::`, `super::` and `self::` paths of every file under `src/` (use lines, `pub use`
//! re-exports, paths in code, test modules included) give a graph between the children of
//! each module, which must be acyclic.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::common::root;

/// Which crate a module belongs to: the binary holds `main` and `cli` (the TUI is in the
/// library, behind the `tui` feature).
fn krate(module: &[String]) -> &'static str {
    match module.first().map(String::as_str) {
        None | Some("cli") => "bin",
        _ => "lib",
    }
}

/// The module path of a file under `src/` (`session/model.rs` → `["session", "model"]`).
fn module_of(rel: &Path) -> Vec<String> {
    let mut m: Vec<String> = rel
        .with_extension("")
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// The text without comments, string and char literals (so paths in docs do not count).
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
            }
            b'r' if b.get(i + 1) == Some(&b'#')
                || (b.get(i + 1) == Some(&b'"') && (i == 0 || !is_ident(b[i - 1]))) =>
            {
                // Raw string r"..." / r#"..."#.
                let mut j = i + 1;
                let mut hashes = 0;
                while b.get(j) == Some(&b'#') {
                    hashes += 1;
                    j += 1;
                }
                if b.get(j) != Some(&b'"') {
                    out.push('r');
                    i += 1;
                    continue;
                }
                j += 1;
                loop {
                    if j >= b.len() {
                        break;
                    }
                    if b[j] == b'"'
                        && b[j + 1..]
                            .iter()
                            .take(hashes)
                            .filter(|&&c| c == b'#')
                            .count()
                            == hashes
                    {
                        j += 1 + hashes;
                        break;
                    }
                    j += 1;
                }
                out.push_str("\"\"");
                i = j;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("\"\"");
            }
            b'\'' if b.get(i + 2) == Some(&b'\'') || (b.get(i + 1) == Some(&b'\\')) => {
                // A char literal ('x', '\n', '\''), not a lifetime.
                i += 1;
                while i < b.len() && b[i] != b'\'' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("' '");
            }
            c => {
                out.push(c as char);
                i += 1;
            }
        }
    }
    out
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// Reads `a::b::c` from `i`; returns the segments and where they end.
fn path_at(b: &[u8], mut i: usize) -> (Vec<String>, usize) {
    let mut segs = Vec::new();
    loop {
        let start = i;
        while i < b.len() && is_ident(b[i]) {
            i += 1;
        }
        if i == start {
            break;
        }
        segs.push(String::from_utf8_lossy(&b[start..i]).into_owned());
        if b[i..].starts_with(b"::") && b.get(i + 2).is_some_and(|&c| is_ident(c)) {
            i += 2;
        } else {
            break;
        }
    }
    (segs, i)
}

/// The module paths one file refers to (absolute, from the crate root), each as far as
/// written: resolution to a module happens later.
fn references(module: &[String], code: &str) -> Vec<Vec<String>> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    // Inline modules (`mod tests { ... }`) with the brace depth they close at.
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'{' {
            depth += 1;
            i += 1;
            continue;
        }
        if c == b'}' {
            depth = depth.saturating_sub(1);
            while inline.last().is_some_and(|(_, d)| *d > depth) {
                inline.pop();
            }
            i += 1;
            continue;
        }
        if !is_ident(c) || (i > 0 && (is_ident(b[i - 1]) || b[i - 1] == b':')) {
            i += 1;
            continue;
        }
        let (segs, end) = path_at(b, i);
        if segs.first().is_some_and(|s| s == "mod") {
            // `mod name {`
            let mut j = end;
            while j < b.len() && b[j].is_ascii_whitespace() {
                j += 1;
            }
            let (name, e2) = path_at(b, j);
            let mut k = e2;
            while k < b.len() && b[k].is_ascii_whitespace() {
                k += 1;
            }
            if name.len() == 1 && b.get(k) == Some(&b'{') {
                inline.push((name[0].clone(), depth + 1));
            }
            i = end;
            continue;
        }
        let here: Vec<String> = module
            .iter()
            .cloned()
            .chain(inline.iter().map(|(n, _)| n.clone()))
            .collect();
        let base: Option<(Vec<String>, &[String])> = match segs.first().map(String::as_str) {
            Some("crate") => Some((Vec::new(), &segs[1..])),
            Some("self") => Some((here.clone(), &segs[1..])),
            Some("super") => {
                let mut m = here.clone();
                let mut rest = &segs[..];
                while rest.first().is_some_and(|s| s == "super") {
                    m.pop();
                    rest = &rest[1..];
                }
                Some((m, rest))
            }
            _ => None,
        };
        // A path through a macro's metavariable (`super::panes::$folder::view::$view`, the
        // app's expansion of the pane registry, which reaches each pane's `view`) names no
        // module the text can resolve: it is left out.
        let through_metavariable = b[end..].starts_with(b"::$");
        if let Some((mut abs, rest)) = base.filter(|_| !through_metavariable) {
            abs.extend(rest.iter().cloned());
            // A use group: `crate::a::{b::X, c}` refers to a::b and a::c.
            if b[end..].starts_with(b"::{") {
                let mut j = end + 3;
                let mut level = 1;
                let mut item_start = true;
                while j < b.len() && level > 0 {
                    match b[j] {
                        b'{' => level += 1,
                        b'}' => level -= 1,
                        b',' => item_start = level == 1,
                        c if is_ident(c) && item_start && level == 1 => {
                            let (s, e) = path_at(b, j);
                            let mut p = abs.clone();
                            if s.first().is_some_and(|x| x != "self") {
                                p.extend(s);
                            }
                            out.push(p);
                            item_start = false;
                            j = e;
                            continue;
                        }
                        _ => {}
                    }
                    j += 1;
                }
            }
            out.push(abs);
        }
        i = end.max(i + 1);
    }
    out
}

/// Whether a module is a pane's view state, `tui::panes::<pane>::view` (issue 31 §4).
fn is_pane_view(module: &[String]) -> bool {
    module.len() == 4 && module[..2] == ["tui", "panes"] && module[3] == "view"
}

/// The node a module counts as in the sibling graphs: a pane's view module
/// (`tui::panes::dag::view`) is its own node, a child of `tui` named `panes::dag::view`
/// beside `app` and `panes`, so that `app` may hold the views without `app` and `panes`
/// importing each other; every other module is itself.
fn node_of(module: &[String]) -> Vec<String> {
    if is_pane_view(module) {
        vec![module[0].clone(), module[1..].join("::")]
    } else {
        module.to_vec()
    }
}

/// Cycles between sibling modules, each as `parent: a, b, c` (sorted names of one strongly
/// connected component), for files given as (path under `src/`, text).
fn sibling_cycles(files: &[(String, String)]) -> Vec<String> {
    let modules: BTreeSet<Vec<String>> =
        files.iter().map(|(p, _)| module_of(Path::new(p))).collect();
    // parent (crate, path) → child → children it uses
    let mut graph: BTreeMap<(String, Vec<String>), BTreeMap<String, BTreeSet<String>>> =
        BTreeMap::new();
    for (p, text) in files {
        let from = module_of(Path::new(p));
        let k = krate(&from);
        for r in references(&from, &code_only(text)) {
            // The longest prefix that is a module of the same crate.
            let Some(to) = (1..=r.len())
                .rev()
                .map(|n| r[..n].to_vec())
                .find(|m| modules.contains(m) && krate(m) == k)
            else {
                continue;
            };
            let (from, to) = (node_of(&from), node_of(&to));
            let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
            if common < from.len() && common < to.len() {
                graph
                    .entry((k.to_string(), from[..common].to_vec()))
                    .or_default()
                    .entry(from[common].clone())
                    .or_default()
                    .insert(to[common].clone());
            }
        }
    }
    let mut out = Vec::new();
    for ((_, parent), g) in &graph {
        for comp in components(g) {
            if comp.len() > 1 {
                let name = if parent.is_empty() {
                    "crate".to_string()
                } else {
                    parent.join("::")
                };
                out.push(format!("{name}: {}", comp.join(", ")));
            }
        }
    }
    out.sort();
    out
}

/// The strongly connected components of `g` (each sorted), by mutual reachability.
fn components(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&String> = g.keys().chain(g.values().flatten()).collect();
    let reach = |a: &String| -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![a.clone()];
        while let Some(v) = stack.pop() {
            for w in g.get(&v).into_iter().flatten() {
                if seen.insert(w.clone()) {
                    stack.push(w.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<&String, BTreeSet<String>> =
        nodes.iter().map(|&n| (n, reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for &n in &nodes {
        if done.contains(n) {
            continue;
        }
        let comp: Vec<String> = nodes
            .iter()
            .filter(|&&m| m == n || (reaches[n].contains(m) && reaches[m].contains(n)))
            .map(|m| (*m).clone())
            .collect();
        done.extend(comp.iter().cloned());
        out.push(comp);
    }
    out
}

fn source_files(dir: &Path, src: &Path, out: &mut Vec<(String, String)>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            source_files(&p, src, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p.strip_prefix(src).unwrap().to_string_lossy().into_owned();
            out.push((rel, std::fs::read_to_string(&p).unwrap()));
        }
    }
}

#[test]
fn the_checker_finds_cycles_through_uses_groups_re_exports_and_test_modules() {
    let f = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = [
        f("lib.rs", "pub mod a; pub mod b; pub mod c; pub mod d;"),
        f("a/mod.rs", "pub mod x; pub mod y;"),
        f("a/x.rs", "pub use crate::a::y::Y;"),
        f(
            "a/y.rs",
            "#[cfg(test)]\nmod tests {\n    use super::super::x::X;\n}\n",
        ),
        f(
            "b.rs",
            "use crate::{c::C, d};\n// crate::a::x in a comment\nfn f() { let s = \"crate::a\"; }",
        ),
        f("c.rs", "fn g() { crate::b::f(); }"),
        f("d.rs", "use crate::a::x::X;"),
        f("cli/mod.rs", "mod learn; mod learner;"),
        f("cli/learn.rs", "use super::learner::L;"),
        f(
            "cli/learner.rs",
            "#[cfg(test)]\nmod tests {\n    use super::*;\n    use bnlab::a;\n}\n",
        ),
    ];
    assert_eq!(sibling_cycles(&files), ["a: x, y", "crate: b, c"]);
}

#[test]
fn no_import_cycle_between_sibling_modules() {
    let src = root().join("src");
    let mut files = Vec::new();
    source_files(&src, &src, &mut files);
    files.sort();
    let cycles = sibling_cycles(&files);
    assert!(
        cycles.is_empty(),
        "import cycles between sibling modules (see ARCHITECTURE.md, Module dependencies): {cycles:#?}"
    );
}

/// What the panes' view modules (`tui/panes/<pane>/view.rs`) import that a leaf must not:
/// `tui::app`, `tui::ops` or anything under `tui::panes` (another pane, or its own folder's
/// handlers and drawing), each as `file: module`.
fn view_imports(files: &[(String, String)]) -> Vec<String> {
    let mut out = Vec::new();
    for (p, text) in files {
        let from = module_of(Path::new(p));
        if !is_pane_view(&from) {
            continue;
        }
        for r in references(&from, &code_only(text)) {
            let bad = r.len() >= 2
                && r[0] == "tui"
                && matches!(r[1].as_str(), "app" | "ops" | "panes")
                && r != from;
            if bad {
                out.push(format!("{p}: {}", r.join("::")));
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn the_view_checker_finds_what_a_view_must_not_import_and_the_cycles_it_hides() {
    let f = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = [
        f(
            "tui/mod.rs",
            "pub mod action; pub mod app; pub mod ops; pub mod panes;",
        ),
        f("tui/action.rs", "pub enum Pane {}"),
        f(
            "tui/app.rs",
            "pub use super::panes::{dag::view::DagView, edges::view::EdgesView};",
        ),
        f("tui/ops/mod.rs", "use crate::tui::app::App;"),
        f(
            "tui/panes/mod.rs",
            "pub mod dag; pub mod edges; use super::app::App;",
        ),
        f("tui/panes/dag/mod.rs", "pub mod draw; pub mod view;"),
        f("tui/panes/dag/draw.rs", "use crate::tui::app::App;"),
        f(
            "tui/panes/dag/view.rs",
            "use crate::tui::action::Pane;
use crate::network::dag::Dag;
// crate::tui::app in a comment
",
        ),
        f("tui/panes/edges/mod.rs", "pub mod view;"),
        f(
            "tui/panes/edges/view.rs",
            "use crate::tui::{app::App, ops};
use super::draw::x;
fn f() { crate::tui::panes::dag::view::g(); }",
        ),
    ];
    assert_eq!(
        view_imports(&files),
        [
            "tui/panes/edges/view.rs: tui::app::App",
            "tui/panes/edges/view.rs: tui::ops",
            "tui/panes/edges/view.rs: tui::panes::dag::view::g",
            "tui/panes/edges/view.rs: tui::panes::edges::draw::x",
        ]
    );
    // The edges view importing `app`, `ops` and its own folder closes a cycle through its
    // own node; the dag view, which `app` holds too, does not.
    assert_eq!(
        sibling_cycles(&files),
        ["tui: app, ops, panes, panes::edges::view"]
    );
}

/// Every pane's view module is a leaf below `app` (issue 31 §4): it imports the library and
/// `tui::action`, never `tui::app`, `tui::ops` or `tui::panes`.
#[test]
fn pane_views_are_leaves() {
    let src = root().join("src");
    let mut files = Vec::new();
    source_files(&src, &src, &mut files);
    files.sort();
    let views = files
        .iter()
        .filter(|(p, _)| is_pane_view(&module_of(Path::new(p))))
        .count();
    assert!(
        views >= 6,
        "only {views} pane view modules under src/tui/panes"
    );
    let bad = view_imports(&files);
    assert!(
        bad.is_empty(),
        "pane view modules import what a leaf must not (ARCHITECTURE.md, Panes): {bad:#?}"
    );
}

/// The paragraphs of a Markdown text: blocks between blank lines, a table being one block
/// and every bullet (with its indented continuation lines) its own.
fn paragraphs(doc: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let mut in_table = false;
    for line in doc.lines() {
        let t = line.trim_start();
        let table = t.starts_with('|');
        let starts = t.is_empty() || t.starts_with("- ") || table != in_table;
        if starts && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        in_table = table;
        cur.push_str(line);
        cur.push('\n');
    }
    out.push(cur);
    out
}

/// ARCHITECTURE.md names every source file: by its path under `src/` (`learn/boss.rs`), by
/// its module path (`learn::boss`), or by its file name (`` `boss.rs` ``) in a paragraph
/// that also names its folder (`` `learn` `` or `learn/`; top-level files by name alone).
/// A new file without a place in the design document fails here.
#[test]
fn architecture_names_every_source_file() {
    let src = root().join("src");
    let doc = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let paras = paragraphs(&doc);
    let mut files = Vec::new();
    source_files(&src, &src, &mut files);
    let missing: Vec<&String> = files
        .iter()
        .map(|(rel, _)| rel)
        .filter(|rel| {
            let module = module_of(Path::new(rel.as_str())).join("::");
            let parts: Vec<&str> = rel.split('/').collect();
            let file = format!("`{}`", parts[parts.len() - 1]);
            let by_name = match parts.len() {
                1 => doc.contains(&file),
                k => {
                    let dir = parts[k - 2];
                    let (tick, slash) = (format!("`{dir}`"), format!("{dir}/"));
                    paras
                        .iter()
                        .any(|p| p.contains(&file) && (p.contains(&tick) || p.contains(&slash)))
                }
            };
            !(doc.contains(rel.as_str())
                || (module.contains("::") && doc.contains(&module))
                || by_name)
        })
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md does not name these source files: {missing:#?}"
    );
}

/// The cells of one Markdown table row; a `|` inside a code span does not split.
fn row_cells(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut code = false;
    for c in line.trim().trim_start_matches('|').chars() {
        match c {
            '`' => {
                code = !code;
                cur.push(c);
            }
            '|' if !code => cells.push(std::mem::take(&mut cur).trim().to_string()),
            _ => cur.push(c),
        }
    }
    if !cur.trim().is_empty() {
        cells.push(cur.trim().to_string());
    }
    cells
}

/// The module map of ARCHITECTURE.md (the table under `## Module map`) as (module, files
/// cell) pairs: a row with an empty module cell continues the module above, and a module
/// cell's first code span names the module (`` `tui::update` `` for `src/tui/update/`,
/// `` `crate` `` for `lib.rs` and `main.rs`).
fn module_map(doc: &str) -> Vec<(String, String)> {
    let start = doc
        .find("\n## Module map")
        .expect("ARCHITECTURE.md has a Module map");
    let rest = &doc[start + 1..];
    let end = rest[3..].find("\n## ").map_or(rest.len(), |e| e + 3);
    let mut rows = Vec::new();
    let mut module = String::new();
    for line in rest[..end]
        .lines()
        .filter(|l| l.trim_start().starts_with('|'))
    {
        let cells = row_cells(line);
        if cells.len() < 2 || cells[0] == "module" || cells[0].starts_with("---") {
            continue;
        }
        if let Some(name) = cells[0].split('`').nth(1) {
            module = name.to_string();
        }
        rows.push((module.clone(), cells[1].clone()));
    }
    rows
}

/// The files of the module map the checker finds missing, for a list of paths under `src/`.
fn missing_from_map(doc: &str, files: &[String]) -> Vec<String> {
    let rows = module_map(doc);
    files
        .iter()
        .filter(|rel| {
            let parts: Vec<&str> = rel.split('/').collect();
            let (dirs, file) = parts.split_at(parts.len() - 1);
            let module = if dirs.is_empty() {
                match file[0] {
                    "lib.rs" | "main.rs" => "crate".to_string(),
                    f => f.trim_end_matches(".rs").to_string(),
                }
            } else {
                dirs.join("::")
            };
            let name = format!("`{}`", file[0]);
            !rows
                .iter()
                .any(|(m, cell)| *m == module && cell.contains(&name))
        })
        .cloned()
        .collect()
}

#[test]
fn the_module_map_checker_finds_a_file_left_out() {
    let doc = "# x\n\n## Module map\n\n| module | files | holds |\n| --- | --- | --- |\n\
               | `crate` | `lib.rs`, `main.rs` | roots |\n\
               | `learn` | `mod.rs` | the `a | b` interface |\n\
               | | `boss.rs`, `ges.rs` | learners |\n\
               | `tui::update` | `common.rs` | shared |\n\n\
               ## Next\n\n`tan.rs` in `learn` and `learn/k2.rs` elsewhere\n";
    let files: Vec<String> = [
        "lib.rs",
        "main.rs",
        "learn/mod.rs",
        "learn/boss.rs",
        "learn/ges.rs",
        "learn/tan.rs",
        "learn/k2.rs",
        "tui/update/common.rs",
        "tui/update/learn.rs",
        "tui/common.rs",
        "error.rs",
    ]
    .map(String::from)
    .to_vec();
    assert_eq!(
        missing_from_map(doc, &files),
        [
            "learn/tan.rs",
            "learn/k2.rs",
            "tui/update/learn.rs",
            "tui/common.rs",
            "error.rs"
        ]
    );
}

/// Every file under `src/` has its row in ARCHITECTURE.md's module map: its file name in
/// the files cell of a row of its module (issue 31 §7). Naming it elsewhere in the document
/// (what `architecture_names_every_source_file` accepts) is not enough.
#[test]
fn the_module_map_names_every_source_file() {
    let src = root().join("src");
    let doc = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut files = Vec::new();
    source_files(&src, &src, &mut files);
    let mut rels: Vec<String> = files.into_iter().map(|(rel, _)| rel).collect();
    rels.sort();
    let missing = missing_from_map(&doc, &rels);
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's module map has no row naming these files: {missing:#?}"
    );
}

/// The learner registry's lines (`learners!` in `src/learn/mod.rs`): for each learner its
/// `Algo` variant, its file's module, its params type and its registry entry.
fn registry(mod_rs: &str) -> Vec<[String; 4]> {
    let start = mod_rs
        .find("\nlearners! {")
        .expect("src/learn/mod.rs invokes learners! { .. }");
    let body = &mod_rs[start + 1..];
    let body = &body[..body.find("\n}\n").expect("the registry block ends")];
    body.lines()
        .skip(1)
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("//"))
        .map(|l| {
            // `Variant(module::Params) => module::Learner,`
            let (variant, rest) = l.split_once('(').expect("Variant(params) => learner");
            let (params, learner) = rest.split_once(") =>").expect("=> learner");
            let (module, params) = params.split_once("::").expect("module::Params");
            let learner = learner.trim().trim_end_matches(',');
            let learner = learner.rsplit("::").next().unwrap_or(learner);
            [variant, module, params, learner].map(|s| s.trim().to_string())
        })
        .collect()
}

/// The places in `files` (path, text) that dispatch on a learner's `Algo` variant outside
/// `own` (the variant's file): a pattern `Algo::V(..)` followed by `=>` or `|`, or after
/// `let` or `matches!(`. Building a value (`Algo::V(params)` as an expression) is not
/// dispatch and is not listed.
fn dispatch_sites(files: &[(String, String)], variant: &str, own: &str) -> Vec<String> {
    let needle = format!("Algo::{variant}(");
    let mut out = Vec::new();
    for (path, text) in files.iter().filter(|(p, _)| p != own) {
        let code = code_only(text);
        let mut from = 0;
        while let Some(k) = code[from..].find(&needle) {
            let at = from + k;
            from = at + needle.len();
            let mut depth = 1;
            let mut end = from;
            for (i, c) in code[from..].char_indices() {
                match c {
                    '(' => depth += 1,
                    ')' => depth -= 1,
                    _ => {}
                }
                if depth == 0 {
                    end = from + i + 1;
                    break;
                }
            }
            let after = code[end..].trim_start();
            let before = code[..at].trim_end();
            let arm =
                after.starts_with("=>") || (after.starts_with('|') && !after.starts_with("||"));
            let statement = &before[before.rfind([';', '{', '}']).map_or(0, |i| i + 1)..];
            let bound = before.ends_with("let") || statement.contains("matches!(");
            if arm || bound {
                out.push(format!("{path}: {needle}..)"));
            }
        }
    }
    out
}

#[test]
fn the_dispatch_checker_finds_arms_and_bindings_but_not_values() {
    let f = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = [
        f("learn/pc.rs", "match a { Algo::Pc(p) => 1, _ => 0 }"),
        f(
            "cli/a.rs",
            "match a { Algo::Pc(PcParams { alpha, .. }) => 1, _ => 0 }",
        ),
        f("cli/b.rs", "if let Algo::Pc(p) = &mut a { p.alpha = 1.0; }"),
        f(
            "cli/c.rs",
            "match a { Algo::Pc(_) | Algo::Nb(_) => 1, _ => 0 }",
        ),
        f(
            "cli/d.rs",
            "let a = Algo::Pc(PcParams::default()); // Algo::Pc(p) =>",
        ),
        f("cli/e.rs", "let ok = matches!(a, Algo::Pc(_));"),
    ];
    assert_eq!(
        dispatch_sites(&files, "Pc", "learn/pc.rs"),
        [
            "cli/a.rs: Algo::Pc(..)",
            "cli/b.rs: Algo::Pc(..)",
            "cli/c.rs: Algo::Pc(..)",
            "cli/e.rs: Algo::Pc(..)"
        ]
    );
}

/// ARCHITECTURE.md, "A learner": a learner is its file plus its registry line. For every
/// registered learner this checks the recipe's places: the registry line names its file's
/// params type and registry entry, the file implements `Learner` and `Params` for them,
/// and no other file under `src/` dispatches on its `Algo` variant (a `match` arm or an
/// `if let`), so the CLI, sessions, the TUI's Learn pane and the ensemble engine reach it
/// only through the registry.
#[test]
fn a_learner_is_its_file_and_one_registry_line() {
    let src = root().join("src");
    let mut files = Vec::new();
    source_files(&src, &src, &mut files);
    files.sort();
    let mod_rs = &files.iter().find(|(p, _)| p == "learn/mod.rs").unwrap().1;
    let lines = registry(mod_rs);
    assert!(lines.len() >= 12, "{lines:?}");
    let mut stray = Vec::new();
    for [variant, module, params, learner] in &lines {
        let own = format!("learn/{module}.rs");
        let text = &files
            .iter()
            .find(|(p, _)| *p == own)
            .unwrap_or_else(|| panic!("{variant}: its file src/{own} is missing"))
            .1;
        for item in [
            format!("pub struct {params}"),
            format!("pub struct {learner};"),
            format!("impl Learner for {learner}"),
            format!("Params for {params}"),
        ] {
            assert!(text.contains(&item), "src/{own} lacks `{item}`");
        }
        stray.extend(dispatch_sites(&files, variant, &own));
    }
    assert!(
        stray.is_empty(),
        "per-learner dispatch outside the learner files (move it behind `Params` or \
         `Learner`, ARCHITECTURE.md \"A learner\"): {stray:#?}"
    );
}

/// The pane registry's lines (`tui_panes!` in `src/tui/panes/mod.rs`): for each pane its
/// `Pane` variant, its folder, its unit struct and its view-state type.
pub(crate) fn pane_registry(mod_rs: &str) -> Vec<[String; 4]> {
    let start = mod_rs
        .find("panes: [")
        .expect("src/tui/panes/mod.rs holds the registry tui_panes! { panes: [ .. ] }");
    let body = &mod_rs[start + "panes: [".len()..];
    let body = &body[..body.find(']').expect("the registry's list ends")];
    body.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("//"))
        .map(|l| {
            // `Variant: folder::Unit, ViewState, "title", "doc";`
            let (variant, rest) = l.split_once(':').expect("Variant: folder::Unit");
            let mut parts = rest.split(',');
            let path = parts.next().expect("folder::Unit").trim();
            let (folder, unit) = path.split_once("::").expect("folder::Unit");
            let view = parts.next().expect("ViewState");
            [variant, folder, unit, view].map(|s| s.trim().to_string())
        })
        .collect()
}

/// Whether `word` occurs in `code` as a whole path segment (not inside a longer name).
fn names(code: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    code.match_indices(word)
        .any(|(i, _)| !code[..i].ends_with(ident) && !code[i + word.len()..].starts_with(ident))
}

/// The files of `files` (path under `src/`, text) outside the pane's own folder (`own`,
/// `tui/panes/<folder>/`) and the registry (`tui/panes/mod.rs`) whose code, test modules
/// (`#[cfg(test)]` onwards) aside, names the pane's id variant (`Pane::Variant`) or its
/// view-state type.
fn pane_naming_sites(
    files: &[(String, String)],
    variant: &str,
    view: &str,
    own: &str,
) -> Vec<String> {
    let id = format!("Pane::{variant}");
    let mut out = Vec::new();
    for (path, text) in files {
        if path.starts_with(own) || path == "tui/panes/mod.rs" {
            continue;
        }
        let code = code_only(text);
        let code = &code[..code.find("#[cfg(test)]").unwrap_or(code.len())];
        for w in [&id, view] {
            if names(code, w) {
                out.push(format!("{path}: {w}"));
            }
        }
    }
    out
}

#[test]
fn the_pane_naming_checker_finds_ids_and_view_types_outside_the_folder() {
    let f = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = [
        f(
            "tui/panes/dag/handle.rs",
            "app.pane == Pane::Dag; let v: DagView;",
        ),
        f("tui/panes/mod.rs", "Dag: dag::Dag, DagView, \"DAG\";"),
        f("tui/keymap.rs", "if app.pane == Pane::Dag { }"),
        f("tui/app.rs", "pub dag: DagView,"),
        f(
            "tui/ops/a.rs",
            "// Pane::Dag in a comment; \"DagView\" in a string",
        ),
        f("tui/ops/b.rs", "Pane::DagLike; MyDagView; Pane::DATA"),
        f(
            "tui/ops/c.rs",
            "fn f() {}\n#[cfg(test)]\nmod tests { Pane::Dag; }",
        ),
    ];
    assert_eq!(
        pane_naming_sites(&files, "Dag", "DagView", "tui/panes/dag/"),
        ["tui/keymap.rs: Pane::Dag", "tui/app.rs: DagView"]
    );
}

/// ARCHITECTURE.md, "A pane": a pane is its folder plus its registry line. For every
/// registered pane this checks the recipe's places: `panes/mod.rs` declares its folder, the
/// folder holds the five files, its `mod.rs` implements `Pane` for the registry line's unit
/// struct, its `view.rs` defines the view state, and no other file under `src/` (the
/// registry aside) names its id variant or its view-state type, so the app state, the
/// keymap, the help, `update` and the shared handlers reach it only through the registry
/// (the `Pane` trait, the generated `App` fields and `Pane` roles). The table `PANES` lists
/// the panes in the registry's order.
#[test]
fn a_pane_is_its_folder_and_one_registry_line() {
    let src = root().join("src");
    let mut files = Vec::new();
    source_files(&src, &src, &mut files);
    files.sort();
    let mod_rs = &files
        .iter()
        .find(|(p, _)| p == "tui/panes/mod.rs")
        .unwrap()
        .1;
    let lines = pane_registry(mod_rs);
    assert!(lines.len() >= 6, "{lines:?}");
    let mut stray = Vec::new();
    for [variant, folder, unit, view] in &lines {
        assert!(
            mod_rs.contains(&format!("\npub mod {folder};")),
            "src/tui/panes/mod.rs lacks `pub mod {folder};`"
        );
        let own = format!("tui/panes/{folder}/");
        let text = |part: &str| {
            &files
                .iter()
                .find(|(p, _)| *p == format!("{own}{part}"))
                .unwrap_or_else(|| panic!("{variant}: src/{own}{part} is missing"))
                .1
        };
        for part in ["keys.rs", "handle.rs", "draw.rs"] {
            text(part);
        }
        for (part, item) in [
            ("mod.rs", format!("pub struct {unit};")),
            ("mod.rs", format!("impl super::Pane for {unit}")),
            ("view.rs", format!("pub struct {view}")),
        ] {
            assert!(text(part).contains(&item), "src/{own}{part} lacks `{item}`");
        }
        stray.extend(pane_naming_sites(&files, variant, view, &own));
    }
    assert!(
        stray.is_empty(),
        "a pane's id or view state named outside its folder and the registry (go through \
         the `Pane` trait or a `Pane` role, ARCHITECTURE.md \"A pane\"): {stray:#?}"
    );
    // The table of trait objects follows the registry: the same panes in the same order.
    let ids: Vec<String> = bnlab::tui::panes::PANES
        .iter()
        .map(|p| format!("{:?}", p.id()))
        .collect();
    let want: Vec<String> = lines.iter().map(|l| l[0].clone()).collect();
    assert_eq!(ids, want);
    assert_eq!(
        bnlab::tui::action::Pane::ALL
            .map(|p| format!("{p:?}"))
            .to_vec(),
        want
    );
}
