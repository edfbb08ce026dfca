//! Issue 32 §2: a node left with one state is marked in the Nodes pane (its row and the
//! discretizer box say why) and in the HTML report (its states cell and the warnings).

use super::*;

/// The car fixture (with `level`) plus `flat`, a numeric column with one value, as an
/// equal-width node of 3 bins: every training row falls in one bin.
fn with_flat(dir: &Path) -> PathBuf {
    let path = fixture(dir, true);
    let csv = dir.join("car.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut out = String::new();
    for (i, l) in text.lines().enumerate() {
        out.push_str(l);
        out.push_str(if i == 0 { ",flat" } else { ",2.5" });
        out.push('\n');
    }
    std::fs::write(&csv, out).unwrap();
    let mut s = bnlab::session::load(&path).unwrap();
    s.nodes.push(NodeSpec::continuous(
        "flat",
        Columns::Auto,
        Discretize::EqualWidth { bins: vec![3] },
    ));
    bnlab::session::save(&s, &path).unwrap();
    path
}

#[test]
fn the_nodes_pane_marks_a_one_state_node_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let path = with_flat(dir.path());
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    app.color = true;
    update(&mut app, Action::Open);
    drive(&mut app);
    assert!(app.ws.prepared.is_some(), "{:?}", app.message);
    // The preparation's warnings (the constant column first) reach the status line.
    assert!(message(&app).contains("warning:"), "{}", message(&app));
    let w = &app.ws.prepared.as_ref().unwrap().prep.warnings;
    assert!(
        w.iter()
            .any(|x| x.starts_with("node 'flat' has one state: all its training values are equal")),
        "{w:?}"
    );
    update(&mut app, Action::Goto(Pane::Nodes));
    select(&mut app, "level");
    let (screen, _) = render(&app, 100, 40);
    // The table marks flat's state count (3 states, one holding every row) ...
    let row = screen
        .lines()
        .find(|l| l.contains("flat "))
        .unwrap_or_else(|| panic!("{screen}"));
    assert!(row.contains(" 3!"), "{row}");
    let level = screen.lines().find(|l| l.contains("level ")).unwrap();
    assert!(!level.contains('!'), "{level}");
    assert!(!screen.contains("one state"), "level is fine:\n{screen}");
    // ... and the discretizer box of the selected flat node says why.
    select(&mut app, "flat");
    let (screen, buf) = render(&app, 100, 40);
    assert!(screen.contains("! one state: carries nothing"), "{screen}");
    assert!(screen.contains("all its training values"), "{screen}");
    // In the error colour.
    let (y, line) = screen
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains("! one state"))
        .unwrap();
    let x = line.chars().position(|c| c == '!').unwrap() as u16;
    let style = buf[(x, y as u16)].style();
    assert_ne!(style.fg, None, "{style:?}");
}

#[test]
fn the_report_marks_a_one_state_node_and_lists_its_warning() {
    let dir = tempfile::tempdir().unwrap();
    let path = with_flat(dir.path());
    let mut s = bnlab::session::load(&path).unwrap();
    let computed =
        compute::compute_all(&s, dir.path(), &RunOptions::default(), None, None).unwrap();
    s.results = Some(computed.results);
    bnlab::session::save(&s, &path).unwrap();
    let out = dir.path().join("r.html");
    let o = common::bnlab()
        .arg("report")
        .arg(&path)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&out).unwrap();
    let row = html
        .lines()
        .find(|l| l.contains("<tr><td>") && l.contains(">flat<"))
        .unwrap_or_else(|| panic!("no row of flat"));
    assert!(
        row.contains(
            "<span class=\"warn\">one state: all its training values are equal; it carries no information</span>"
        ),
        "{row}"
    );
    let li = html
        .lines()
        .find(|l| l.starts_with("<li class=\"warn\">node ") && l.contains("flat"))
        .unwrap_or_else(|| panic!("no warning line"));
    assert!(
        li.ends_with(
            " has one state: all its training values are equal; it carries no information</li>"
        ),
        "{li}"
    );
    // Only flat is marked.
    assert_eq!(
        html.matches("one state:").count(),
        2,
        "one row, one warning"
    );
}
