//! The unit torus [0, 1)², where the optimizers and the spectra treat point sets as
//! periodic: wrapping coordinates into it, minimum-image differences and distances. Lengths
//! are in unit-torus units.

use crate::DVec2;

/// Wraps a coordinate into [0, 1) (`rem_euclid` can round tiny negatives up to exactly 1).
#[inline]
pub fn wrap_unit(t: f64) -> f64 {
    let w = t.rem_euclid(1.0);
    if w >= 1.0 { 0.0 } else { w }
}

/// Wraps a point into [0, 1)² coordinate by coordinate (see [`wrap_unit`]).
#[inline]
pub fn wrap_point(p: DVec2) -> DVec2 {
    DVec2::new(wrap_unit(p.x), wrap_unit(p.y))
}

/// The minimum-image representative of a difference vector on the unit torus: each coordinate
/// reduced to [−1/2, 1/2] (ties at exactly ±1/2 keep either sign), in unit-torus units.
#[inline]
pub fn minimum_image(d: DVec2) -> DVec2 {
    DVec2::new(nearest_image(d.x), nearest_image(d.y))
}

/// t − round(t), bit for bit, without calling `round` where |t| < 3/2 (the difference of two
/// wrapped coordinates): on x86-64 without SSE4.1 `round` is a library call, and this is the
/// innermost step of every neighbour search (a fifth of a pair-correlation bake's time).
#[inline(always)]
fn nearest_image(t: f64) -> f64 {
    if t >= 0.5 {
        if t < 1.5 { t - 1.0 } else { t - t.round() }
    } else if t <= -0.5 {
        if t > -1.5 { t + 1.0 } else { t - t.round() }
    } else {
        // + 0.0 turns −0 into +0, as t − round(t) does.
        t + 0.0
    }
}

/// Squared toroidal (minimum-image) distance of two points already wrapped into [0, 1)².
#[inline]
pub fn torus_dist2(a: DVec2, b: DVec2) -> f64 {
    let dx = (a.x - b.x).abs();
    let dy = (a.y - b.y).abs();
    let (dx, dy) = (dx.min(1.0 - dx), dy.min(1.0 - dy));
    dx * dx + dy * dy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_lands_in_the_unit_interval_and_images_are_nearest() {
        // rem_euclid rounds −1e−17 up to exactly 1; wrap_unit gives 0.
        assert_eq!((-1e-17f64).rem_euclid(1.0), 1.0);
        assert_eq!(wrap_unit(-1e-17), 0.0);
        assert_eq!(wrap_point(DVec2::new(1.25, -0.25)), DVec2::new(0.25, 0.75));
        for t in [-3.7, -1.2, -0.6, -0.2, 0.0, 0.3, 0.7, 1.4, 2.6] {
            let m = minimum_image(DVec2::new(t, -t));
            assert_eq!(m.x, t - t.round(), "{t}");
            assert!(m.x.abs() <= 0.5 && m.y.abs() <= 0.5);
        }
        let (a, b) = (DVec2::new(0.05, 0.5), DVec2::new(0.95, 0.5));
        assert!((torus_dist2(a, b) - 0.01).abs() < 1e-15);
        assert_eq!(torus_dist2(a, b), minimum_image(a - b).length_squared());
    }

    /// The branch form of the minimum image is t − round(t) bit for bit, signed zeros, ties
    /// and the far range included; control: plain t differs.
    #[test]
    fn nearest_image_is_t_minus_round_t_bit_for_bit() {
        let mut values = vec![0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 0.49999999999999994, 1.0, -1.0, 2.7, -3.2];
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push((x >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0);
        }
        for t in values {
            assert_eq!(nearest_image(t).to_bits(), (t - t.round()).to_bits(), "{t}");
        }
        assert_ne!((0.75f64).to_bits(), nearest_image(0.75).to_bits());
    }
}
