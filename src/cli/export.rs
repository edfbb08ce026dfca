//! `bnlab export --session S.ron --dir D`: a model bundle for other tools — `network.bif`,
//! `prep.json` (the fitted preparation) and `README.md` (how to use both from Python); for a
//! session with Gaussian nodes `network.ron` (the mixed network) instead of the BIF
//! ([`bnlab::session::bundle`]: one-state nodes are left out of a discrete bundle).

use std::path::PathBuf;

use bnlab::session::bundle::write_bundle;
use bnlab::session::{self, compute};
use bnlab::Result;

use super::output::{outln, print_json};

/// Arguments of `export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// A computed session.
    #[arg(long)]
    pub session: PathBuf,
    /// The bundle directory (created if absent; its three files are replaced).
    #[arg(long)]
    pub dir: PathBuf,
}

/// The bundle's README for a discrete network: the prep.json schema and the Python recipe.
pub const BUNDLE_README: &str = concat!(
    include_str!("bundle_readme_head.md"),
    include_str!("../../tests/python/bundle_predict.py"),
    "```\n"
);

/// The bundle's README for a mixed network (Gaussian nodes): the prep.json schema, the
/// `clg` network's JSON and the numpy recipe.
pub const CLG_BUNDLE_README: &str = concat!(
    include_str!("bundle_readme_clg_head.md"),
    include_str!("../../tests/python/clg_bundle_predict.py"),
    "```\n"
);

/// Runs `export`.
pub fn run(a: &ExportArgs, json: bool) -> Result<()> {
    let s = session::load(&a.session)?;
    let base = bnlab::session::compute::session_base(&a.session);
    let model = compute::session_model(&s, &base)?;
    for w in &model.warnings {
        eprintln!("warning: {w}");
    }
    let written = write_bundle(&model, &s.name, &a.dir)?;
    for (n, state) in &written.dropped {
        eprintln!(
            "note: node '{n}' has one state ({state}): left out of the bundle (listed under \
             \"dropped\" in prep.json)"
        );
    }
    let readme_text = if written.mixed {
        CLG_BUNDLE_README
    } else {
        BUNDLE_README
    };
    let readme = a.dir.join("README.md");
    bnlab::io_util::write_string_atomic(&readme, readme_text)?;
    let (net_file, nodes) = (written.net_file, written.nodes);
    if json {
        print_json(&serde_json::json!({
            "dir": a.dir.display().to_string(),
            "files": [net_file, "prep.json", "README.md"],
            "nodes": nodes,
            "target": model.target,
            "dropped": written.dropped.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        }))?;
    } else {
        outln!(
            "{}: {net_file} ({nodes} nodes), prep.json, README.md",
            a.dir.display(),
        );
    }
    Ok(())
}
