//! The shipped offset tables (`resources/lut/`), embedded in the binary and decoded on first
//! use (validated like any table file: a damaged embedded table is an error, never a silent
//! fallback).
//!
//! | name | target | key | baked by |
//! |---|---|---|---|
//! | `blue` | Gaussian blue noise | position | `trihex bake --target gbn -o resources/lut/blue.thl` |
//! | `step` | step, ν0 = 0.4·√N | shape | `trihex bake --target step:0.4 --key shape -o resources/lut/step.thl` |
//!
//! Both are for the default tiling (λ = 37, m = 3); the exact commands, with seeds and
//! parameters, are recorded in each file's metadata and in the README.

use std::sync::OnceLock;

use super::file::{LutFileError, decode};
use super::table::OffsetLut;
use crate::tiling::RuleLibrary;
use crate::tiling::shipped::{LibraryKey, library};

/// A shipped table: its name and embedded bytes.
struct Shipped {
    name: &'static str,
    bytes: &'static [u8],
}

const SHIPPED: [Shipped; 2] = [
    Shipped { name: "blue", bytes: include_bytes!("../../../resources/lut/blue.thl") },
    Shipped { name: "step", bytes: include_bytes!("../../../resources/lut/step.thl") },
];

/// Names of the shipped tables.
pub fn names() -> Vec<&'static str> {
    SHIPPED.iter().map(|s| s.name).collect()
}

/// The library every shipped table is baked for.
pub fn table_library() -> &'static RuleLibrary {
    library(LibraryKey::default()).expect("the default library is shipped and valid")
}

/// The embedded bytes of table `name`, if shipped.
pub fn bytes(name: &str) -> Option<&'static [u8]> {
    SHIPPED.iter().find(|s| s.name == name).map(|s| s.bytes)
}

/// The shipped table `name`, decoded and validated once per process, or `None` if no table
/// has that name. Errors: the embedded file is damaged (a broken build).
pub fn table(name: &str) -> Option<Result<&'static OffsetLut, &'static LutFileError>> {
    static DECODED: [OnceLock<Result<OffsetLut, LutFileError>>; 2] = [OnceLock::new(), OnceLock::new()];
    let index = SHIPPED.iter().position(|s| s.name == name)?;
    let decoded = DECODED[index].get_or_init(|| decode(table_library(), SHIPPED[index].bytes));
    Some(decoded.as_ref())
}
