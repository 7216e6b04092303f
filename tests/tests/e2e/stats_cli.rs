//! `trihex stats`: the counts of a tiling system, computed on every run.

use trihex_tests::{assert_refused, stderr, stdout, trihex};

fn stats(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["stats", "--json"];
    all.extend_from_slice(args);
    let o = trihex(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).expect("one JSON object")
}

#[test]
fn default_system_has_the_contract_keys_and_counts() {
    let v = stats(&[]);
    for key in [
        "admissible_triplets",
        "hextile_classes",
        "shapes",
        "rules",
        "collared_ids",
        "structural_indices",
        "lut_entries",
        "rules_valid",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    let triplets: Vec<u64> = serde_json::from_value(v["admissible_triplets"].clone()).unwrap();
    assert_eq!(triplets, [2, 3, 18, 120, 816, 5658, 39876]);
    assert_eq!(v["hextile_classes"], 37);
    assert_eq!(v["shapes"], 407);
    assert_eq!(v["rules"], 407);
    assert_eq!(v["rules_valid"], true);
    let ids = v["collared_ids"].as_u64().unwrap();
    // The authors report ≈ 138k for the same (λ, m); ours must be of that order.
    assert!((100_000..200_000).contains(&ids), "{ids}");
    let s = &v["structural_indices"];
    assert_eq!(s["l0"].as_u64().unwrap(), ids);
    assert_eq!(s["l1"].as_u64().unwrap(), ids * 37);
    assert_eq!(s["l2"].as_u64().unwrap(), ids * 37 * 37);
    for l in ["l0", "l1", "l2"] {
        assert_eq!(v["lut_entries"][l].as_u64().unwrap(), s[l].as_u64().unwrap() * 18);
    }
}

#[test]
fn other_systems_and_errors() {
    let v = stats(&["--lambda", "7", "--polyhex", "2"]);
    assert_eq!(v["shapes"], 21);
    assert_eq!(v["hextile_classes"], 7);
    let regular = stats(&["--lambda", "19", "--polyhex", "1", "--regular"]);
    assert_eq!(regular["collared_ids"], 19, "single hexes make the periodic tiling: one collar per class");
    for bad in [&["--lambda", "8"][..], &["--polyhex", "0"], &["--polyhex", "5"], &["--lambda", "x"]] {
        let mut args = vec!["stats"];
        args.extend_from_slice(bad);
        assert_refused(&trihex(&args), &format!("{bad:?}"));
    }
}
