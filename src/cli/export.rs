//! `bnlab export --session S.ron --dir D`: a model bundle for other tools — `network.bif`,
//! `prep.json` (the fitted preparation) and `README.md` (how to use both from Python); for a
//! session with Gaussian nodes `network.ron` (the mixed network) instead of the BIF.

use std::path::PathBuf;

use bnlab::network::bif::write_bif;
use bnlab::session::{self, compute};
use bnlab::{Error, Result};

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
    std::fs::create_dir_all(&a.dir).map_err(|e| Error::io(&a.dir, e))?;
    let evidence: Vec<String> = if model.evidence.is_empty() {
        model
            .prepared
            .names()
            .into_iter()
            .filter(|n| Some(n) != model.target.as_ref())
            .collect()
    } else {
        model.evidence.clone()
    };
    let (net_file, nodes, network_json, readme_text) = match &model.net {
        compute::FittedNet::Discrete(f) => {
            let mut net = f.net.clone();
            if net.name.is_empty() {
                net.name = s.name.clone();
            }
            bnlab::io_util::write_string_atomic(&a.dir.join("network.bif"), &write_bif(&net))?;
            // The CPTs at full precision: some BIF readers (pyAgrum's) keep only ~7 digits.
            let cpts: serde_json::Map<String, serde_json::Value> = net
                .variables
                .iter()
                .zip(&net.cpts)
                .map(|(var, cpt)| {
                    let parents: Vec<&str> = cpt
                        .parents
                        .iter()
                        .map(|&p| net.variables[p].name.as_str())
                        .collect();
                    (
                        var.name.clone(),
                        serde_json::json!({ "parents": parents, "values": cpt.values }),
                    )
                })
                .collect();
            (
                "network.bif",
                net.n(),
                ("cpts", serde_json::Value::Object(cpts)),
                BUNDLE_README,
            )
        }
        compute::FittedNet::Mixed(f) => {
            // BIF cannot hold Gaussian nodes: the mixed network in its RON format, and the
            // same structure (every regression at full precision) in prep.json.
            bnlab::io_util::write_string_atomic(&a.dir.join("network.ron"), &f.net.to_ron()?)?;
            let value = serde_json::to_value(f.net.net())
                .map_err(|e| Error::internal(format!("prep.json: {e}")))?;
            ("network.ron", f.net.n(), ("clg", value), CLG_BUNDLE_README)
        }
    };
    let prep = serde_json::json!({
        "format": "bnlab-prep",
        "version": 1,
        "session": s.name,
        "target": model.target,
        "evidence": evidence,
        "nodes": model.prepared.nodes,
    });
    let mut prep = prep;
    prep[network_json.0] = network_json.1;
    let prep_path = a.dir.join("prep.json");
    let text = serde_json::to_string_pretty(&prep)
        .map_err(|e| Error::internal(format!("prep.json: {e}")))?;
    bnlab::io_util::write_string_atomic(&prep_path, &(text + "\n"))?;
    let readme = a.dir.join("README.md");
    bnlab::io_util::write_string_atomic(&readme, readme_text)?;
    if json {
        print_json(&serde_json::json!({
            "dir": a.dir.display().to_string(),
            "files": [net_file, "prep.json", "README.md"],
            "nodes": nodes,
            "target": model.target,
        }))?;
    } else {
        outln!(
            "{}: {net_file} ({nodes} nodes), prep.json, README.md",
            a.dir.display(),
        );
    }
    Ok(())
}
