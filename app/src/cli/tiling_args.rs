//! The flags that choose a tiling system, shared by every subcommand that uses one.

use anyhow::{Context, Result, bail};
use trihex::tiling::{LibraryKey, MAX_POLYHEX_CELLS, RuleLibrary, library};

/// `--lambda L --polyhex M [--regular]`: which (λ, m, shuffled or regular) system.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct TilingArgs {
    /// Subdivision factor λ: 7, 19, 37 or 61.
    #[arg(long, value_name = "L", default_value_t = 37)]
    pub lambda: u32,
    /// Polyhex size m (hexes per tile): 1 to 4 (3: trihexes).
    #[arg(long, value_name = "M", default_value_t = 3)]
    pub polyhex: u32,
    /// The regular tiling (no border shuffling): the control with spectral peaks.
    #[arg(long)]
    pub regular: bool,
}

impl TilingArgs {
    /// The key, after checking λ and m (the error names the flag).
    pub fn key(&self) -> Result<LibraryKey> {
        let key = LibraryKey { lambda: self.lambda, polyhex: self.polyhex, regular: self.regular };
        key.subdivision().with_context(|| format!("--lambda {}", self.lambda))?;
        if !(1..=MAX_POLYHEX_CELLS).contains(&self.polyhex) {
            bail!("--polyhex {}: the polyhex size m must be 1 to {MAX_POLYHEX_CELLS}", self.polyhex);
        }
        Ok(key)
    }

    /// The rule library of the key (shipped, or generated on first use).
    pub fn library(&self) -> Result<&'static RuleLibrary> {
        let key = self.key()?;
        library(key).with_context(|| format!("rule library for {key}"))
    }
}
