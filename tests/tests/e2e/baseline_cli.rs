//! `trihex baseline`: reference point sets follow the point-file convention and are seeded.

use trihex_tests::{read_xy, shared_dir, stderr, trihex};

#[test]
fn sets_are_deterministic_and_in_the_domain() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["white", "jitter", "dart", "hex", "grid"] {
        let a = dir.path().join(format!("{kind}_a.csv"));
        let b = dir.path().join(format!("{kind}_b.csv"));
        let c = dir.path().join(format!("{kind}_c.csv"));
        for (path, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
            let o = trihex(&["baseline", kind, "-n", "400", "--seed", seed, "-o", path.to_str().unwrap()]);
            assert!(o.status.success(), "{kind}: {}", stderr(&o));
        }
        let (pa, pb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert_eq!(pa, pb, "{kind}: same seed, different bytes");
        let pts = read_xy(&a);
        assert!(
            pts.iter().all(|(x, y)| (0.0..1.0).contains(x) && (0.0..1.0).contains(y)),
            "{kind}: outside [0,1)²"
        );
        assert!((300..=500).contains(&pts.len()), "{kind}: {} points for 400", pts.len());
        if kind != "hex" && kind != "grid" {
            assert_ne!(pa, std::fs::read(&c).unwrap(), "{kind}: the seed changes nothing");
        }
    }
}

#[test]
fn density_sets_follow_the_image_domain_with_y_up() {
    let dir = tempfile::tempdir().unwrap();
    // coffee.png is 600×400: domain [0, 1) × [0, 2/3).
    let coffee = shared_dir().join("images/coffee.png");
    let out = dir.path().join("c.csv");
    let o = trihex(&[
        "baseline",
        "white",
        "-n",
        "3000",
        "--density",
        coffee.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let pts = read_xy(&out);
    assert_eq!(pts.len(), 3000);
    assert!(pts.iter().all(|(x, y)| (0.0..1.0).contains(x) && (0.0..2.0 / 3.0).contains(y)));
    let o = trihex(&[
        "baseline",
        "hex",
        "-n",
        "100",
        "--density",
        coffee.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "a lattice of a density is refused");
    let o = trihex(&["baseline", "white", "-n", "0", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "N = 0 is refused");
}
