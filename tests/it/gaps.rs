//! Test data with gaps, shared by the missing-value tests: ASIA samples, cells removed
//! completely at random (seeded), and the CSV with those cells left empty.

use std::path::Path;

use bnlab::data::dataset::Dataset;
use bnlab::data::missing::Incomplete;
use bnlab::network::bif::read_bif;

use super::common::network_path;

/// `rows` rows sampled from ASIA with `seed`.
pub fn asia_rows(rows: usize, seed: u64) -> Dataset {
    let net = read_bif(network_path("asia")).unwrap();
    bnlab::network::sample::sample(&net, rows, seed).unwrap()
}

/// `data` with each cell removed with probability `p` (seeded, node by node).
pub fn mcar(data: &Dataset, p: f64, seed: u64) -> Incomplete {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let missing = (0..data.n())
        .map(|_| {
            (0..data.rows())
                .filter(|_| rng.random::<f64>() < p)
                .collect()
        })
        .collect();
    Incomplete::new(data.clone(), missing).unwrap()
}

/// Writes `inc` as a CSV with its missing cells empty.
pub fn write_with_gaps(path: &Path, inc: &Incomplete) {
    let d = inc.data();
    let mask = inc.mask();
    let mut s = d.names().join(",");
    s.push('\n');
    for r in 0..d.rows() {
        let cells: Vec<&str> = (0..d.n())
            .map(|v| {
                if mask[r * d.n() + v] {
                    ""
                } else {
                    d.label(r, v)
                }
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}
