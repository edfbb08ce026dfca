//! The soak test (issue 29 §5): a seeded random-key "monkey" through the key map and the
//! update loop (no terminal), with resizes (renders at random sizes) and signals (the
//! autosave a SIGTERM or SIGHUP makes) mixed in. Nothing may panic, every save and every
//! autosave must pass `replay --check`, and a quit reopens the saved file. The bounded
//! version runs in CI; `monkey_long` (ignored) sends many more keys (benches/README.md).

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use rand::Rng;

use super::*;

/// What a monkey run did.
#[derive(Debug, Default)]
struct Soak {
    keys: usize,
    actions: usize,
    saves: usize,
    autosaves: usize,
    replays: usize,
    resizes: usize,
    reopens: usize,
}

fn check_replays(path: &Path, what: &str, log: &[String]) {
    let s = bnlab::session::load(path).unwrap_or_else(|e| {
        panic!(
            "{what}: {} does not load: {e}\n{}",
            path.display(),
            log.join(" ")
        )
    });
    let base = bnlab::session::compute::session_base(path);
    match bnlab::session::replay::check(&s, &base, &RunOptions::default(), None) {
        Ok(c) if c.matches() => {}
        Ok(c) => panic!(
            "{what}: replay --check differs:\n  {}\n(session {}, data {:?} from {})\nkeys: {}",
            c.differences.join("\n  "),
            path.display(),
            s.data.path,
            base.display(),
            log.join(" ")
        ),
        Err(e) => panic!("{what}: replay failed: {e}\nkeys: {}", log.join(" ")),
    }
}

/// Panics unless the session's recorded digest of its data file (when it holds one) is the
/// file's digest now.
fn assert_digest_is_the_files(app: &App, when: &str, log: &[String]) {
    let Some(sha) = &app.session.data.sha256 else {
        return;
    };
    let file = bnlab::session::compute::resolve(
        &bnlab::session::compute::session_base(&app.path),
        &app.session.data.path,
    );
    let now = bnlab::session::compute::file_sha256(&file).ok();
    assert_eq!(
        now.as_deref(),
        Some(sha.as_str()),
        "{when}: the session's sha of {} ({}) is not the file's\nkeys: {}",
        app.session.data.path,
        file.display(),
        log.join(" ")
    );
}

fn random_key(rng: &mut impl Rng) -> KeyEvent {
    const CHARS: &[u8] = b"abcdefghijklmnopqrstuvwxyz0123456789?+-<>/.=, ";
    let none = KeyModifiers::NONE;
    match rng.random_range(0..10) {
        0..=4 => KeyEvent::new(
            KeyCode::Char(CHARS[rng.random_range(0..CHARS.len())] as char),
            none,
        ),
        5 => KeyEvent::new(
            KeyCode::Char(CHARS[rng.random_range(0..26)] as char),
            KeyModifiers::SHIFT,
        ),
        6 => KeyEvent::new(
            KeyCode::Char(['s', 'z', 'y', 'r', 'u'][rng.random_range(0..5)]),
            KeyModifiers::CONTROL,
        ),
        _ => {
            let codes = [
                KeyCode::Enter,
                KeyCode::Esc,
                KeyCode::Tab,
                KeyCode::BackTab,
                KeyCode::Up,
                KeyCode::Down,
                KeyCode::Left,
                KeyCode::Right,
                KeyCode::PageUp,
                KeyCode::PageDown,
                KeyCode::Home,
                KeyCode::End,
                KeyCode::Backspace,
                KeyCode::Delete,
                KeyCode::F(1),
            ];
            KeyEvent::new(codes[rng.random_range(0..codes.len())], none)
        }
    }
}

fn open(path: &Path) -> App {
    let mut app = App::new(bnlab::session::load(path).unwrap(), path.to_path_buf());
    app.learn.threads = 1;
    update(&mut app, Action::Open);
    drive(&mut app);
    app
}

/// Keeps a path prompt's text inside `dir`, so the monkey's exports, SLURM job folders and
/// data paths never reach the working directory or a system path (typed `/`, `..` and
/// completions included).
fn keep_paths_inside(app: &mut App, dir: &Path) {
    let base = dir.display().to_string();
    if let Some(p) = app.prompt.as_mut() {
        if p.kind.is_path() && (!p.text.starts_with(&base) || p.text.contains("..")) {
            let rest = p.text.replace("..", "__");
            p.text = format!("{base}/{}", rest.trim_start_matches('/'));
            p.cursor = p.text.chars().count();
        }
    }
}

/// `keys` random keys on the CAR fixture from `seed`.
fn monkey(seed: u64, keys: usize) -> Soak {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), true);
    let mut app = open(&path);
    let data = dir.path().join("car.csv");
    let original_data = std::fs::read(&data).unwrap();
    let mut rng = bnlab::rng::rng_from_seed(seed);
    let mut soak = Soak::default();
    let mut log: Vec<String> = Vec::new();
    for _ in 0..keys {
        let ev = random_key(&mut rng);
        soak.keys += 1;
        log.push(format!(
            "{:?}{}",
            ev.code,
            if ev.modifiers.is_empty() {
                String::new()
            } else {
                format!("+{:?}", ev.modifiers)
            }
        ));
        if log.len() > 200 {
            log.remove(0);
        }
        let action = bnlab::tui::keymap::map_key(&app, ev);
        keep_paths_inside(&mut app, dir.path());
        if let Some(a) = action {
            soak.actions += 1;
            let save = matches!(a, Action::Save);
            let what = format!("{a:?}");
            update(&mut app, a);
            // The session's record of its data file stays true.
            assert_digest_is_the_files(&app, &format!("seed {seed}: after {what}"), &log);
            // Whatever the keys, the TUI never writes over its data file.
            if std::fs::read(&data).ok().as_deref() != Some(&original_data[..]) {
                panic!(
                    "seed {seed}: {what} changed {}\nkeys: {}",
                    data.display(),
                    log.join(" ")
                );
            }
            if save {
                soak.saves += 1;
                soak.replays += 1;
                check_replays(&path, "after a save", &log);
            }
        }
        if !app.pending.is_empty() && rng.random_range(0..3) == 0 {
            drive(&mut app);
        }
        match rng.random_range(0..40) {
            // A resize: the next frame at a random size (tiny ones included).
            0 | 1 => {
                let (w, h) = (rng.random_range(1..200u16), rng.random_range(1..70u16));
                let _ = render(&app, w, h);
                soak.resizes += 1;
            }
            // A signal: the autosave the TUI writes on SIGTERM/SIGHUP must replay.
            2 => {
                drive(&mut app);
                assert_digest_is_the_files(&app, &format!("seed {seed}: after the jobs ran"), &log);
                let at = bnlab::session::autosave::write(&app.session, &app.path).unwrap();
                soak.autosaves += 1;
                soak.replays += 1;
                check_replays(&at, &format!("seed {seed}: an autosave"), &log);
                let _ = std::fs::remove_file(&at);
            }
            _ => {}
        }
        if app.quit {
            // What `bnlab tui` does next time: open the file as saved.
            app = open(&path);
            soak.reopens += 1;
        }
    }
    drive(&mut app);
    update(&mut app, Action::Save);
    soak.saves += 1;
    soak.replays += 1;
    check_replays(&path, "the last save", &log);
    soak
}

#[test]
fn monkey_keys_resizes_and_signals_never_panic_and_every_save_replays() {
    for seed in [1, 2] {
        let s = monkey(seed, 400);
        assert_eq!(s.keys, 400);
        assert!(s.actions > 100, "{s:?}");
        assert!(s.replays >= 1, "{s:?}");
    }
}

#[test]
#[ignore]
fn monkey_long() {
    let minutes: u64 = std::env::var("MONKEY_MINUTES")
        .ok()
        .and_then(|m| m.parse().ok())
        .unwrap_or(10);
    let t0 = std::time::Instant::now();
    let mut total = Soak::default();
    // MONKEY_FIRST_SEED starts at a given seed (to replay a failure the log names).
    let mut seed: u64 = std::env::var("MONKEY_FIRST_SEED")
        .ok()
        .and_then(|m| m.parse().ok())
        .unwrap_or(100);
    let first = seed;
    while t0.elapsed() < std::time::Duration::from_secs(60 * minutes) {
        let s = monkey(seed, 2000);
        total.keys += s.keys;
        total.actions += s.actions;
        total.saves += s.saves;
        total.autosaves += s.autosaves;
        total.replays += s.replays;
        total.resizes += s.resizes;
        total.reopens += s.reopens;
        seed += 1;
    }
    println!(
        "monkey: {} runs, {} keys, {} actions, {} saves, {} autosaves, {} replays, {} resizes, {} reopens in {:.0} s",
        seed - first,
        total.keys,
        total.actions,
        total.saves,
        total.autosaves,
        total.replays,
        total.resizes,
        total.reopens,
        t0.elapsed().as_secs_f64()
    );
}

/// Key names tmux's `send-keys` understands, for the monkey in a real terminal. No `/` and
/// no Tab (path completion): a typed path stays a name inside the test's folder, which is
/// the TUI's working directory.
const TMUX_KEYS: &[&str] = &[
    "a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k", "l", "m", "n", "o", "p", "r", "s", "t",
    "u", "v", "w", "x", "y", "z", "0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "?", "+", "-",
    "<", ">", ".", "=", ",", "[", "]", "Up", "Down", "Left", "Right", "BTab", "Enter", "Escape",
    "BSpace", "DC", "PPage", "NPage", "Home", "End", "F1", "C-s", "C-z", "C-y", "C-r", "C-u",
    "C-c", "q", "Q",
];

/// What a monkey run in a real terminal did.
#[derive(Debug, Default)]
struct TerminalSoak {
    keys: usize,
    resizes: usize,
    winches: usize,
    /// How the TUI ended: "quit" (a key), "SIGTERM" or "SIGHUP".
    ended_by: &'static str,
}

/// `keys` seeded random keys to `bnlab tui` in a tmux pane, with window resizes and
/// SIGWINCH mixed in and a SIGTERM or SIGHUP at the end unless a key quit first. Then the
/// terminal must be restored (cooked mode, echo, the alternate screen left), the exit
/// status must not be a panic's, stderr must hold no panic, and whatever was saved or
/// autosaved must replay. `None` when tmux is missing.
fn terminal_monkey(seed: u64, keys: usize) -> Option<TerminalSoak> {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), true);
    let original = std::fs::read(&path).unwrap();
    let out = |name: &str| dir.path().join(name).display().to_string();
    let cmd = format!(
        "cd {} && {} tui {} 2>{}; echo $? >{}; stty -a >{}; sleep 120",
        dir.path().display(),
        env!("CARGO_BIN_EXE_bnlab"),
        path.display(),
        out("stderr.txt"),
        out("status.txt"),
        out("stty.txt"),
    );
    let t = Tmux::start(&format!("monkey{seed}"), &cmd)?;
    t.wait_for("data ready");
    let shell = t.pid();
    let child = || -> Option<String> {
        let o = std::process::Command::new("pgrep")
            .args(["-P", &shell])
            .output()
            .ok()?;
        let s = String::from_utf8_lossy(&o.stdout).trim().to_string();
        (!s.is_empty() && dir.path().join("status.txt").metadata().is_err()).then_some(s)
    };
    let pid = child().expect("the TUI runs under the pane's shell");
    let mut rng = bnlab::rng::rng_from_seed(seed);
    let mut soak = TerminalSoak::default();
    for _ in 0..keys {
        if child().is_none() {
            soak.ended_by = "quit";
            break;
        }
        let key = TMUX_KEYS[rng.random_range(0..TMUX_KEYS.len())];
        // Quitting ends the run early: let it through only now and then.
        if matches!(key, "q" | "Q" | "C-c") && rng.random_range(0..8) != 0 {
            continue;
        }
        t.run(&["send-keys", "-t", "s", key]);
        soak.keys += 1;
        match rng.random_range(0..30) {
            0 => {
                let (w, h) = (rng.random_range(20..160u16), rng.random_range(5..60u16));
                t.run(&[
                    "resize-window",
                    "-t",
                    "s",
                    "-x",
                    &w.to_string(),
                    "-y",
                    &h.to_string(),
                ]);
                soak.resizes += 1;
            }
            1 => {
                let _ = std::process::Command::new("kill")
                    .args(["-WINCH", &pid])
                    .status();
                soak.winches += 1;
            }
            _ => {}
        }
        std::thread::sleep(std::time::Duration::from_millis(15));
    }
    if soak.ended_by.is_empty() {
        let sig = if rng.random_range(0..2) == 0 {
            "TERM"
        } else {
            "HUP"
        };
        let _ = std::process::Command::new("kill")
            .args([&format!("-{sig}"), &pid])
            .status();
        soak.ended_by = if sig == "TERM" { "SIGTERM" } else { "SIGHUP" };
    }
    assert!(wait_gone(&pid), "the TUI exits ({soak:?})");
    let status_file = dir.path().join("status.txt");
    for _ in 0..100 {
        if dir
            .path()
            .join("stty.txt")
            .metadata()
            .is_ok_and(|m| m.len() > 0)
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = std::fs::read_to_string(&status_file).unwrap();
    let stderr = std::fs::read_to_string(dir.path().join("stderr.txt")).unwrap();
    let stty = std::fs::read_to_string(dir.path().join("stty.txt")).unwrap();
    assert!(!stderr.contains("panicked"), "{soak:?}: {stderr}");
    assert_ne!(status.trim(), "101", "{soak:?}: a panic's status\n{stderr}");
    let words: Vec<&str> = stty.split_whitespace().collect();
    for flag in ["icanon", "echo", "isig", "opost"] {
        assert!(
            words.contains(&flag),
            "{soak:?}: the terminal is not restored ({flag} is off): {stty}"
        );
    }
    let alt = t.run(&["display-message", "-p", "-t", "s", "#{alternate_on}"]);
    assert_eq!(
        String::from_utf8_lossy(&alt.stdout).trim(),
        "0",
        "{soak:?}: the alternate screen is left"
    );
    // Only what the TUI wrote: the fixture as written has no results to check.
    let saved = std::fs::read(&path).unwrap() != original;
    for (file, written) in [
        (path.clone(), saved),
        (dir.path().join("car.autosave.ron"), true),
    ] {
        if written && file.exists() {
            check_replays(
                &file,
                &format!("{} after the terminal monkey", file.display()),
                &[],
            );
        }
    }
    Some(soak)
}

#[test]
fn monkey_in_a_real_terminal_restores_it_and_every_save_replays() {
    for seed in [7, 8] {
        let Some(s) = terminal_monkey(seed, 150) else {
            return;
        };
        println!("terminal monkey, seed {seed}: {s:?}");
        assert!(s.keys > 20, "{s:?}");
    }
}

#[test]
#[ignore]
fn monkey_in_a_real_terminal_long() {
    let runs: u64 = std::env::var("MONKEY_TERMINAL_RUNS")
        .ok()
        .and_then(|m| m.parse().ok())
        .unwrap_or(20);
    let (mut keys, mut resizes, mut winches, mut quits) = (0, 0, 0, 0);
    for seed in 0..runs {
        let Some(s) = terminal_monkey(1000 + seed, 1500) else {
            return;
        };
        keys += s.keys;
        resizes += s.resizes;
        winches += s.winches;
        quits += usize::from(s.ended_by == "quit");
    }
    println!(
        "terminal monkey: {runs} runs, {keys} keys, {resizes} resizes, {winches} SIGWINCH, \
         {quits} quit by a key, the rest by SIGTERM/SIGHUP"
    );
}
