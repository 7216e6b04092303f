//! The shipped resources stay within their budget: `resources/` ≤ 40 MiB (the offset tables
//! with their path sets are most of it; resources/lut/MANIFEST.md).

use trihex_tests::workspace_root;

/// Bytes of every file under `dir`, recursively.
fn bytes_under(dir: &std::path::Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| {
            let entry = entry.unwrap();
            let meta = entry.metadata().unwrap();
            if meta.is_dir() { bytes_under(&entry.path()) } else { meta.len() }
        })
        .sum()
}

#[test]
fn resources_stay_within_40_mib() {
    let root = workspace_root().join("resources");
    let total = bytes_under(&root);
    let tables = bytes_under(&root.join("lut"));
    eprintln!("resources/: {total} bytes ({:.1} MiB), of which tables {tables}", total as f64 / 1048576.0);
    assert!(total <= 40 << 20, "resources/ holds {total} bytes, over 40 MiB");
    // Control: the walk sees the tables (both shipped tables are megabytes).
    assert!(tables > 10 << 20 && tables < total, "tables {tables} of {total}");
}
