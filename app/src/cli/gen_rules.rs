//! `trihex gen-rules`: generates the rule library of one (λ, m, regular) key and writes it
//! as a `.thr` file (the shipped files in `resources/rules/` are made by this command).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use trihex::tiling::library_file::{encode, write_library};

use super::tiling_args::TilingArgs;

/// Arguments of `trihex gen-rules`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    tiling: TilingArgs,
    /// Output file (default: resources/rules/lambda<L>_m<M>[_regular].thr).
    #[arg(short = 'o', long = "output", value_name = "FILE.thr")]
    output: Option<PathBuf>,
}

/// Runs `trihex gen-rules`.
pub fn run(args: &Args) -> Result<()> {
    let key = args.tiling.key()?;
    let path = args.output.clone().unwrap_or_else(|| Path::new("resources/rules").join(key.file_name()));
    let start = Instant::now();
    let library = key.generate().with_context(|| format!("generating the rules of {key}"))?;
    let seconds = start.elapsed().as_secs_f64();
    write_library(&path, &library)?;
    let bytes = encode(&library);
    println!(
        "{key}: {} shapes, generated in {seconds:.1} s; wrote {} ({} bytes, CRC-32 {:08x})",
        library.shapes().len(),
        path.display(),
        bytes.len(),
        crc32(&bytes),
    );
    Ok(())
}

/// The CRC-32 stored in the last 4 bytes of an encoded library.
fn crc32(bytes: &[u8]) -> u32 {
    let tail: [u8; 4] = bytes[bytes.len() - 4..].try_into().expect("an encoded library ends in its CRC");
    u32::from_le_bytes(tail)
}
