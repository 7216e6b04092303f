//! Start-up benchmarks (issue "the whole job at the walk's speed"): what a process pays before
//! its first sample, each part on its own.
//!
//! - `table/blue`, `table/step`: a shipped offset table decoded from the embedded bytes as
//!   start-up decodes it (checksum, index range, largest offset, column λ), uncached.
//! - `rule_library/default`: the default rule library decoded from its embedded file (checksum
//!   and fields; the rules and the hextiling are validated by the tests, not here).
//!
//! ```text
//! cargo bench -p trihex-tests --bench startup
//! ```
//!
//! The whole command (`trihex sample --count 10`, process start and exit included) is timed
//! by interleaved runs of the binary; see docs/performance.md.

use std::hint::black_box;
use std::time::Duration;

use criterion::Criterion;
use trihex::lut::shipped::decode_uncached;
use trihex::tiling::shipped::shipped_library;
use trihex::tiling::{LibraryKey, library};

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let default = library(LibraryKey::default()).expect("the default library");
    let mut group = c.benchmark_group("table");
    group.measurement_time(Duration::from_secs(5));
    for name in ["blue", "step"] {
        group.bench_function(name, |b| b.iter(|| black_box(decode_uncached(name, default).expect(name))));
    }
    group.finish();
    let mut group = c.benchmark_group("rule_library");
    group.bench_function("default", |b| {
        b.iter(|| black_box(shipped_library(LibraryKey::default()).expect("shipped").expect("decodes")))
    });
    group.finish();
    c.final_summary();
}
