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
            "{what}: replay --check differs:\n  {}\nkeys: {}",
            c.differences.join("\n  "),
            log.join(" ")
        ),
        Err(e) => panic!("{what}: replay failed: {e}\nkeys: {}", log.join(" ")),
    }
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

/// `keys` random keys on the CAR fixture from `seed`.
fn monkey(seed: u64, keys: usize) -> Soak {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), true);
    let mut app = open(&path);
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
        if let Some(a) = action {
            soak.actions += 1;
            let save = matches!(a, Action::Save);
            update(&mut app, a);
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
                let at = bnlab::session::autosave::write(&app.session, &app.path).unwrap();
                soak.autosaves += 1;
                soak.replays += 1;
                check_replays(&at, "an autosave", &log);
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
    let mut seed = 100;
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
        seed - 100,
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
