//! The offset table of `trihex bench --lut` / `--lut-proxy`: measured beside the run without
//! table (tile centroids), interleaved, so the cost of reading a table is a ratio of the same
//! run.
//!
//! A proxy is a table of a key design built in memory with deterministic pseudo-random
//! offsets spread over the whole stored range (±100 of the ±127 fixed-point steps per axis).
//! A lookup costs the same whatever the values, and a non-zero offset makes the sampler
//! evaluate the density at the moved position as a real table does: a proxy measures the
//! layout and the size of a table, not its quality (its points are noise).

use anyhow::{Context, Result};
use trihex::DVec2;
use trihex::lut::bake::initial_offsets;
use trihex::lut::table::{entries_per_row, entry, quantum};
use trihex::lut::{KeyDesign, LutMeta, OffsetLut};
use trihex::sampling::OffsetTable;
use trihex::seed::splitmix64;
use trihex::tiling::RuleLibrary;

use crate::cli::lut_args;

/// Largest proxy offset per axis, in fixed-point steps (of [`trihex::lut::table::MAX_STEPS`]).
const PROXY_STEPS: u64 = 100;

/// Seed of the proxy's offsets.
const PROXY_SEED: u64 = 0x7472_6968_6578_4c55;

/// The key design of `--lut-proxy`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProxyDesign {
    /// Rows keyed by the grandparent's shape and the parent's rank (the large table).
    Position,
    /// Rows keyed by the parent's shape.
    Shape,
}

impl ProxyDesign {
    /// The key design.
    pub fn design(self) -> KeyDesign {
        match self {
            ProxyDesign::Position => KeyDesign::Position,
            ProxyDesign::Shape => KeyDesign::Shape,
        }
    }
}

/// The table measured with, and how the report names it.
pub struct Lut {
    /// What the sampler reads.
    pub table: Box<dyn OffsetTable>,
    /// One line for the report: `file PATH` or `position proxy (… rows, … MiB)`.
    pub label: String,
}

/// The table of `--lut value` (through the resolver `sample` uses), or of
/// `--lut-proxy design`; `None` for no table (`--lut none` and no proxy).
pub fn select(value: &str, proxy: Option<ProxyDesign>, library: &RuleLibrary) -> Result<Option<Lut>> {
    if let Some(p) = proxy {
        let lut = proxy_table(library, p.design())?;
        let label = format!(
            "{} proxy ({} rows, {:.1} MiB; pseudo-random offsets: speed, not quality)",
            p.design().name(),
            lut.rows(),
            lut.stored_bytes() as f64 / (1024.0 * 1024.0)
        );
        return Ok(Some(Lut { table: Box::new(lut), label }));
    }
    if lut_args::is_none(value) {
        return Ok(None);
    }
    let table = lut_args::resolve(value, library)?;
    Ok(Some(Lut { table, label: lut_args::describe(value) }))
}

/// A table of `design` for `library` whose every stored offset is its start
/// ([`initial_offsets`]) moved by a pseudo-random whole number of fixed-point steps
/// ([`quantum`]) in −[`PROXY_STEPS`] … [`PROXY_STEPS`] per axis (deterministic).
pub fn proxy_table(library: &RuleLibrary, design: KeyDesign) -> Result<OffsetLut> {
    let lambda = library.subdivision().lambda() as usize;
    let per_row = entries_per_row(lambda);
    let mut offsets = initial_offsets(library, design);
    let rows = offsets.len() / per_row;
    let span = 2 * PROXY_STEPS + 1;
    let step = |bits: u64| ((bits % span) as f64) - PROXY_STEPS as f64;
    for column in 1..lambda {
        let q = quantum(library, column);
        for row in 0..rows {
            for rank in 0..column {
                let index = row * per_row + entry(column, rank);
                let h = splitmix64(PROXY_SEED ^ index as u64);
                offsets[index] += DVec2::new(step(h), step(h >> 32)) * q;
            }
        }
    }
    OffsetLut::from_offsets(library, design, &offsets, LutMeta::default())
        .with_context(|| format!("{} proxy table", design.name()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proxies_fill_the_stored_range_and_are_deterministic() {
        let lib =
            trihex::tiling::library(trihex::tiling::LibraryKey { lambda: 7, polyhex: 3, regular: false })
                .expect("λ = 7 library");
        for design in KeyDesign::ALL {
            let a = proxy_table(lib, design).unwrap();
            assert_eq!(a, proxy_table(lib, design).unwrap());
            let steps: Vec<i8> = a.fixed().iter().flatten().copied().collect();
            assert!(steps.iter().all(|s| s.unsigned_abs() as u64 <= PROXY_STEPS));
            assert!(steps.iter().any(|&s| s >= 90) && steps.iter().any(|&s| s <= -90));
            assert!(steps.iter().filter(|&&s| s == 0).count() * 20 < steps.len());
        }
        assert!(select("none", None, lib).unwrap().is_none());
        let l = select("none", Some(ProxyDesign::Shape), lib).unwrap().expect("a proxy");
        assert!(l.label.starts_with("shape proxy"), "{}", l.label);
        let e = select("no/such.thl", None, lib).err().expect("missing file").to_string();
        assert!(e.contains("no/such.thl"), "{e}");
    }
}
