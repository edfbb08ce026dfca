//! The report in a real browser: headless Chromium (Debian's `chromium`, installed by
//! `tests/browser/install.sh` when it is missing and can be installed; otherwise the test
//! prints why and returns) renders the grasp and car reports to PNG and dumps their DOM.
//! Checked: no console message (the page has no script, so any is an error; a page with a
//! deliberate script error proves the check sees them), a PNG that is not blank (decoded,
//! its grey levels vary; a blank page proves the check fails on one), one `g.node` per node
//! and one `g.arc:not(.missing)` per arc of the session's DAG, and n × n `rect.cell` in the
//! heat map (`rect.cell[data-row][data-col]`: the legend's swatches share the class),
//! in the DOM the browser built. Every Chromium call has a timeout.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::root;
use crate::report::{count, example, report, temp};

const CHROMIUM: &str = "/usr/bin/chromium";

/// How long one Chromium call may take.
const TIMEOUT: Duration = Duration::from_secs(90);

/// Chromium, installed by the script if missing; `Err(why)` when it cannot be had.
fn chromium() -> Result<(), String> {
    if Path::new(CHROMIUM).exists() {
        return Ok(());
    }
    let script = root().join("tests/browser/install.sh");
    let out = run(Command::new("bash").arg(&script), Duration::from_secs(1500))
        .map_err(|e| format!("{} did not finish: {e}", script.display()))?;
    if Path::new(CHROMIUM).exists() {
        return Ok(());
    }
    Err(format!(
        "{CHROMIUM} is missing and {} could not install it: {}",
        script.display(),
        String::from_utf8_lossy(&out.0).trim()
    ))
}

/// Runs `cmd` in its own process group with stdout and stderr in files, killing the group
/// after `timeout`; returns (stdout, stderr).
fn run(cmd: &mut Command, timeout: Duration) -> Result<(Vec<u8>, Vec<u8>), String> {
    use std::os::unix::process::CommandExt;
    let dir = temp();
    let (out, err) = (dir.path().join("out"), dir.path().join("err"));
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .process_group(0)
        .spawn()
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    loop {
        if child.try_wait().map_err(|e| e.to_string())?.is_some() {
            break;
        }
        if t0.elapsed() > timeout {
            // The group holds Chromium's helper processes too.
            let _ = Command::new("kill")
                .arg("-KILL")
                .arg(format!("-{}", child.id()))
                .status();
            let _ = child.wait();
            return Err(format!("timed out after {} s", timeout.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok((std::fs::read(&out).unwrap(), std::fs::read(&err).unwrap()))
}

/// Headless Chromium on `page` with the machine's flags, a fresh profile and `args`;
/// returns (stdout, the console lines of its log).
fn browse(page: &Path, args: &[String]) -> (String, Vec<String>) {
    let profile = temp();
    let mut cmd = Command::new(CHROMIUM);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.path().display()))
    .args(args)
    .arg(format!("file://{}", page.display()));
    let (out, err) =
        run(&mut cmd, TIMEOUT).unwrap_or_else(|e| panic!("chromium on {}: {e}", page.display()));
    let console = String::from_utf8_lossy(&err)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    (String::from_utf8_lossy(&out).into_owned(), console)
}

/// Renders `page` to a PNG of `w` × `h` and returns its console lines and the variance of
/// its grey levels (0 for a blank page).
fn screenshot(page: &Path, w: u32, h: u32) -> (Vec<String>, f64) {
    let dir = temp();
    let png_path = dir.path().join("shot.png");
    let (_, console) = browse(
        page,
        &[
            format!("--screenshot={}", png_path.display()),
            format!("--window-size={w},{h}"),
            "--hide-scrollbars".into(),
        ],
    );
    let decoder = png::Decoder::new(
        std::fs::File::open(&png_path)
            .unwrap_or_else(|e| panic!("no screenshot of {}: {e}", page.display())),
    );
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (w, h), "{}", page.display());
    let channels = info.color_type.samples();
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let grey: Vec<f64> = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| {
            if channels >= 3 {
                0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64
            } else {
                p[0] as f64
            }
        })
        .collect();
    let mean = grey.iter().sum::<f64>() / grey.len() as f64;
    let var = grey.iter().map(|g| (g - mean) * (g - mean)).sum::<f64>() / grey.len() as f64;
    (console, var)
}

#[test]
fn reports_render_in_chromium_without_errors_and_with_every_node_arc_and_cell() {
    if let Err(why) = chromium() {
        eprintln!("browser test SKIPPED: {why}");
        return;
    }
    let dir = temp();
    // The checks can fail: a script error is seen on the console, a blank page is blank.
    let broken = dir.path().join("broken.html");
    std::fs::write(
        &broken,
        "<!DOCTYPE html><html><body><p>x</p><script>noSuchFunction();</script></body></html>",
    )
    .unwrap();
    let (console, _) = screenshot(&broken, 400, 300);
    assert!(
        console.iter().any(|l| l.contains("noSuchFunction")),
        "the console check does not see a script error: {console:?}"
    );
    let blank = dir.path().join("blank.html");
    std::fs::write(&blank, "<!DOCTYPE html><html><body></body></html>").unwrap();
    let (_, var) = screenshot(&blank, 400, 300);
    assert!(var < 1.0, "a blank page has grey variance {var}");

    for (name, args) in [("car", vec![]), ("grasp", vec!["--no-check"])] {
        let session = example(name);
        let page: PathBuf = dir.path().join(format!("{name}.html"));
        report(&session, &page, &args);
        let (console, var) = screenshot(&page, 1280, 2000);
        assert!(console.is_empty(), "{name}: console: {console:?}");
        assert!(
            var > 100.0,
            "{name}: the page looks blank (grey variance {var})"
        );
        let (dom, console) = browse(&page, &["--dump-dom".to_string()]);
        assert!(console.is_empty(), "{name}: console: {console:?}");
        assert!(dom.contains("</html>"), "{name}: no DOM dumped");
        let s = bnlab::session::load(&session).unwrap();
        let r = s.results.as_ref().unwrap();
        let m = r.edge_matrix.as_ref().unwrap();
        let c = count(&dom);
        let mut nodes = c.nodes.clone();
        nodes.sort();
        let mut want = m.names.clone();
        want.sort();
        assert_eq!(nodes, want, "{name}: one g.node per node");
        assert_eq!(
            c.arcs,
            r.dag.len(),
            "{name}: one g.arc:not(.missing) per arc"
        );
        assert_eq!(
            c.cells,
            m.names.len() * m.names.len(),
            "{name}: n x n rect.cell"
        );
        assert_eq!(c.distinct_cells, c.cells, "{name}: a cell twice");
        eprintln!(
            "{name}: {} nodes, {} arcs ({} missing drawn), {} cells in Chromium's DOM; \
             screenshot grey variance {var:.0}",
            c.nodes.len(),
            c.arcs,
            c.missing,
            c.cells
        );
    }
}
