//! Deep random descents through the rule libraries, checked against independent slow
//! references (ALGORITHM.md §9: "parent/child round-trips exact; a deep level stays exact").
//!
//! For λ = 7, 19, 37 and 61 a random path from a level-0 tile down to the deepest supported
//! level ([`Subdivision::max_level`]: 34, 22, 18, 16) is followed one child at a time. At every
//! step:
//!
//! - **child → parent by ownership**: every hex of every child, asked "which level-k hex
//!   owns you" ([`Hextiling::irregular_parent`], the hextile query and not the rule), answers
//!   a hex of the parent tile, and every hex of the parent owns some child hex;
//! - **child reference cell**: α·(parent reference) + stored offset, recomputed in i128 with
//!   the Eisenstein product written out, equals the production value;
//! - **area**: the child's irregular region has m·λ cells like every tile of every level.
//!
//! At the end the deep tile's level-0 centroid (f64, [`crate::lattice::LevelFrame`]) is
//! compared with an exact rational recomputation from the i128 reference cells.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::rules::tests::{hextiles, quick};
use super::{Hextiling, RuleLibrary, RuleParams, Tile};
use crate::DVec2;
use crate::lattice::{Cell, Subdivision};

/// α·z + d in i128, the product written out (α = n + (n−1)ω, ω² = −1 − ω).
fn reference_child(s: Subdivision, z: (i128, i128), d: Cell) -> (i128, i128) {
    let (a0, a1) = (i128::from(s.n()), i128::from(s.n()) - 1);
    let (q, r) = z;
    (a0 * q - a1 * r + i128::from(d.q()), a0 * r + a1 * q + a1 * r + i128::from(d.r()))
}

/// Exact level-0 position of the level-k cell (q, r) = α^{-k}·w, from the i128 numerator
/// w·conj(α^k) and λ^k, rounded once at the end per component (up to 3 roundings).
fn reference_position(s: Subdivision, w: (i128, i128), k: u32) -> DVec2 {
    let a = s.alpha_pow(k).unwrap().conj();
    let (c, d) = (i128::from(a.q()), i128::from(a.r()));
    let (nq, nr) = (w.0 * c - w.1 * d, w.0 * d + w.1 * c + w.1 * d);
    let l = u128::from(s.lambda()).pow(k) as f64;
    DVec2::new((2 * nq + nr) as f64 / (2.0 * l), nr as f64 * 3f64.sqrt() / (2.0 * l))
}

/// The ownership round trip of one subdivision step, asked of `h`: `Err` names the first
/// child hex whose owner is not a hex of the parent, or a parent hex owning no child hex.
fn ownership_defect(h: &Hextiling, lib: &RuleLibrary, tile: &Tile) -> Result<(), String> {
    let parent_hexes = lib.tile_hexes(tile);
    let mut owners_hit = vec![false; parent_hexes.len()];
    for c in lib.children(tile).unwrap() {
        for x in lib.tile_hexes(&c) {
            let owner = h.irregular_parent(x);
            match parent_hexes.iter().position(|&p| p == owner) {
                Some(i) => owners_hit[i] = true,
                None => {
                    return Err(format!("level {}: hex {x} is owned by {owner}, not the parent", c.level));
                }
            }
        }
    }
    match owners_hit.iter().position(|&b| !b) {
        Some(i) => Err(format!("parent hex {} owns no child hex", parent_hexes[i])),
        None => Ok(()),
    }
}

fn descend_and_check(lib: &RuleLibrary, seed: u64) {
    let s = lib.subdivision();
    let shapes = lib.shapes();
    let lambda = s.class_count();
    let m = shapes.polyhexes().cell_count();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let root_ref = Cell::new(rng.random_range(-3..=3), rng.random_range(-3..=3));
    let orientation = shapes.polyhexes().orientation(rng.random_range(0..shapes.polyhexes().len())).unwrap();
    let mut tile =
        Tile { level: 0, shape: shapes.id(orientation, s.class_of(root_ref)), reference: root_ref };
    let mut exact = (i128::from(root_ref.q()), i128::from(root_ref.r()));
    while tile.level < s.max_level() {
        ownership_defect(lib.hextiles(), lib, &tile).unwrap();
        let children: Vec<Tile> = lib.children(&tile).unwrap().collect();
        assert_eq!(children.len(), lambda);
        for c in &children {
            assert_eq!(shapes.get(c.shape).cells().len(), m * lambda, "equal areas");
            assert_eq!(shapes.get(c.shape).class(), s.class_of(c.reference));
        }
        let rank = rng.random_range(0..lambda);
        let offset = lib.rule(tile.shape).children()[rank].reference;
        exact = reference_child(s, exact, offset);
        tile = children[rank];
        assert_eq!((i128::from(tile.reference.q()), i128::from(tile.reference.r())), exact);
    }
    // The lattice refuses to go deeper.
    assert!(lib.children(&tile).is_err());
    let frame = s.level_frame(tile.level).unwrap();
    let got = frame.level0_from_cell(tile.reference);
    let want = reference_position(s, exact, tile.level);
    let tol = 16.0 * f64::EPSILON * want.length().max(1.0);
    assert!((got - want).length() <= tol, "{got:?} vs {want:?}");
}

#[test]
fn deep_random_descents_are_exact_for_every_lambda() {
    for n in 2..=5 {
        let s = Subdivision::new(n).unwrap();
        let lib = RuleLibrary::generate(&hextiles(s), RuleParams { ranks: None, ..quick(3, 1) }).unwrap();
        for seed in 0..4 {
            descend_and_check(&lib, seed);
        }
    }
}

/// Control: the same round trip asked of the regular hextiling (which does not own the
/// swapped cells the shuffled rules were built on) fails on some tile of the first levels.
#[test]
fn ownership_by_the_wrong_hextiling_is_caught() {
    let lib = super::rules::tests::small_library();
    let regular = Hextiling::regular(lib.subdivision()).unwrap();
    let mut tiles: Vec<Tile> = lib
        .shapes()
        .ids()
        .map(|shape| Tile { level: 0, shape, reference: Cell::ORIGIN })
        .filter(|t| lib.shapes().get(t.shape).class() == lib.subdivision().class_of(Cell::ORIGIN))
        .collect();
    assert!(tiles.iter().all(|t| ownership_defect(lib.hextiles(), lib, t).is_ok()));
    let mut failures = 0;
    for _ in 0..2 {
        failures += tiles.iter().filter(|t| ownership_defect(&regular, lib, t).is_err()).count();
        tiles = tiles.iter().flat_map(|t| lib.children(t).unwrap()).collect();
    }
    assert!(failures > 0);
}
