//! Golden checksums: the sampled sets of several densities, tables, thresholds and
//! transitions, byte for byte, with 1 and 2 threads. A change to the walk, the tables or the
//! `.thp` writer that moves any point fails here; a deliberate change updates the constants
//! (and says why in its commit). The checksum is the `.thp` file's own CRC-32 (its last four
//! bytes, over the header and every value). The constants were written by the build of
//! `2d1dc97`, before the tables were read in place and the writers were parallelized.

use trihex_tests::{stderr, trihex, workspace_root};

/// (what, `trihex sample` arguments, the CRC-32 of its `.thp` file).
const CASES: [(&str, &[&str], u32); 6] = [
    ("blue, camera, paths", &["--lut", "blue", "--density", "IMAGES/camera.png", "-n", "10000"], 0xb50a5e97),
    (
        "step, chelsea, child-point",
        &["--lut", "step", "--density", "IMAGES/chelsea.png", "-n", "8000", "--threshold", "child-point"],
        0x2e773d23,
    ),
    ("none, uniform", &["--lut", "none", "--density-fn", "constant", "-n", "5000"], 0x6870bab2),
    (
        "blue, uniform, per-parent, between columns",
        &["--lut", "blue", "--density-fn", "constant", "-n", "2600", "--transition", "per-parent"],
        0x8072cf84,
    ),
    (
        "blue, coffee, a window, blend",
        &[
            "--lut",
            "blue",
            "--density",
            "IMAGES/coffee.png",
            "-n",
            "8000",
            "--window",
            "0.2",
            "0.1",
            "0.4",
            "--transition",
            "blend",
        ],
        0x3fca5488,
    ),
    (
        "blue, uniform, level transition (ρ ≈ 36.3: column λ)",
        &["--lut", "blue", "--density-fn", "constant", "-n", "1720", "--seed", "9"],
        0x06a58940,
    ),
];

/// The CRC-32 of the `.thp` file `trihex sample ARGS --threads T` writes.
fn checksum(dir: &std::path::Path, args: &[&str], threads: &str) -> u32 {
    let images = workspace_root().join("resources/images");
    let out = dir.join(format!("t{threads}.thp"));
    let mut full: Vec<String> = vec!["sample".into()];
    full.extend(args.iter().map(|a| a.replace("IMAGES", images.to_str().unwrap())));
    full.extend(["--threads".into(), threads.into(), "-o".into(), out.to_str().unwrap().into()]);
    let o = trihex(&full);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap())
}

#[test]
fn sampled_sets_match_their_golden_checksums_on_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (what, args, golden) in CASES {
        let (one, two) = (checksum(dir.path(), args, "1"), checksum(dir.path(), args, "2"));
        assert_eq!(one, two, "{what}: the thread count changed the set");
        if one != golden {
            failures.push(format!("{what}: {one:#010x}, golden {golden:#010x}"));
        }
    }
    assert!(failures.is_empty(), "sampled sets changed:\n{}", failures.join("\n"));
    // Control: another seed is another set, which the checksum sees.
    let (_, args, golden) = CASES[0];
    let other = checksum(dir.path(), &[args, &["--seed", "2"]].concat(), "2");
    assert_ne!(other, golden, "a different set has the golden checksum");
}
