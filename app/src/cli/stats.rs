//! `trihex stats`: the counts of one tiling system (ALGORITHM.md §8, supplement Tables 1–2),
//! each computed, none stored: admissible triplets by enumeration, shapes and rules from the
//! rule library (validated in full), collared ids by closure under subdivision, structural
//! index and LUT sizes from them.

use anyhow::{Context, Result};
use serde_json::json;
use trihex::tiling::admissible_triplets;
use trihex::tiling::collar::CollarSet;

use super::tiling_args::TilingArgs;

/// Arguments of `trihex stats`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    tiling: TilingArgs,
    /// Print one JSON object on stdout (else an aligned table).
    #[arg(long)]
    json: bool,
}

/// Largest side length n whose admissible triplets are listed (Table 1: n = 1..7).
const TABLE1_MAX_N: u32 = 7;

/// Runs `trihex stats`.
pub fn run(args: &Args) -> Result<()> {
    let key = args.tiling.key()?;
    let triplets: Vec<usize> =
        (1..=TABLE1_MAX_N).map(|n| admissible_triplets(n).map(|t| t.len())).collect::<Result<_, _>>()?;
    let lib = args.tiling.library()?;
    let report = lib.validate();
    let rules_valid = report.is_ok();
    let collars = CollarSet::build(lib).with_context(|| format!("collared ids for {key}"))?;
    let counts = collars.structural_index_counts();
    let lut = collars.lut_entries();
    let balance = lib.balance();
    let value = json!({
        "lambda": key.lambda,
        "polyhex": key.polyhex,
        "regular": key.regular,
        "admissible_triplets": triplets,
        "modifier_pattern": lib.hextiles().triplets().iter().map(ToString::to_string).collect::<Vec<_>>(),
        "hextile_classes": lib.hextiles().shapes().len(),
        "polyhex_orientations": lib.shapes().polyhexes().len(),
        "shapes": lib.shapes().len(),
        "rules": lib.rules().len(),
        "children": lib.rules().iter().map(|r| r.children().len()).sum::<usize>(),
        "collared_ids": collars.len(),
        "structural_indices": { "l0": counts.l0, "l1": counts.l1, "l2": counts.l2 },
        "lut_entries": { "l0": lut.l0, "l1": lut.l1, "l2": lut.l2 },
        "predicted_shell_amplitude": balance.max_shell_amplitude,
        "rules_valid": rules_valid,
    });
    super::print_object(&value, args.json);
    if let Err(e) = report {
        anyhow::bail!("the rule library of {key} is invalid: {e}");
    }
    Ok(())
}
