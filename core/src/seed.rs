//! Seed mixing: deriving independent, reproducible seeds from a user's seed.

/// The SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix, used to derive
/// per-stream, per-shape and per-root seeds from one seed.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}
