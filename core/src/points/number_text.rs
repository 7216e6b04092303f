//! Numbers as text for point files and page exports: each value written as the shortest
//! decimal that reads back to the same f64 (zmij: Schubfach with Żmij's digit generation), an
//! integer-valued one as an integer (`3`, not `3.0`, as the level and rank columns always
//! were); and page coordinates with two decimals ([`push_fixed2`], the bytes of std's
//! `{:.2}` without its formatting machinery).
//!
//! Chosen by `cargo bench -p trihex-tests --bench writers` (zmij against ryu and std's
//! `Display`, on sample coordinates; docs/performance.md has the numbers). Invariant:
//! `text.parse::<f64>()` gives back the value's exact bits for every finite value (`-0` stays
//! `-0.0`); non-finite values come out as `NaN`, `inf`, `-inf` (point files hold none).

/// Largest magnitude written through the integer path: every integer below it is exact.
const EXACT_INTEGER: f64 = 9_007_199_254_740_992.0; // 2⁵³

/// Reused digit buffers for [`NumberText::push`].
#[derive(Default)]
pub struct NumberText {
    float: zmij::Buffer,
    integer: itoa::Buffer,
}

impl NumberText {
    /// A writer with fresh buffers.
    pub fn new() -> NumberText {
        NumberText::default()
    }

    /// Appends `v` to `out` (module docs).
    #[inline]
    pub fn push(&mut self, out: &mut Vec<u8>, v: f64) {
        if v.abs() < EXACT_INTEGER && v.trunc() == v && !(v == 0.0 && v.is_sign_negative()) {
            out.extend_from_slice(self.integer.format(v as i64).as_bytes());
        } else {
            out.extend_from_slice(self.float.format(v).as_bytes());
        }
    }
}

/// Appends `v` with exactly two decimals, rounded as std's `format!("{v:.2}")` rounds (the
/// exact binary value to the nearest hundredth, ties to even), with the same bytes, for
/// |v| < 2⁵³/100 (page millimetres); other values through std.
#[inline]
pub fn push_fixed2(out: &mut Vec<u8>, v: f64) {
    const LIMIT: f64 = 9.0e13;
    if v.is_nan() || v.abs() >= LIMIT {
        use std::io::Write as _;
        let _ = write!(out, "{v:.2}");
        return;
    }
    // v = ±m·2^e exactly; 100·v rounded to the nearest integer, ties to even, in integers.
    let bits = v.to_bits();
    let negative = bits >> 63 == 1;
    let exponent = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    let (m, e) = if exponent == 0 { (fraction, -1074) } else { (fraction | (1 << 52), exponent - 1075) };
    let scaled = u128::from(m) * 100;
    let hundredths: u128 = if e >= 0 {
        scaled << e
    } else if e > -120 {
        let shift = (-e) as u32;
        let (q, r) = (scaled >> shift, scaled & ((1u128 << shift) - 1));
        let half = 1u128 << (shift - 1);
        if r > half || (r == half && q & 1 == 1) { q + 1 } else { q }
    } else {
        0
    };
    if negative {
        out.push(b'-');
    }
    let mut integer = itoa::Buffer::new();
    out.extend_from_slice(integer.format(hundredths / 100).as_bytes());
    let cents = (hundredths % 100) as u8;
    out.extend_from_slice(&[b'.', b'0' + cents / 10, b'0' + cents % 10]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fixed2(v: f64) -> String {
        let mut out = Vec::new();
        push_fixed2(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn two_decimals_are_std_s_bytes_at_ties_and_edges() {
        for v in [
            0.0, -0.0, 0.005, 0.015, 0.125, 0.375, 2.5, 1.005, -1.005, 0.001, -0.001, 999.995, 1e-300,
            123456.785,
        ] {
            assert_eq!(fixed2(v), format!("{v:.2}"), "{v}");
        }
        for k in -4000..4000 {
            let v = f64::from(k) / 800.0; // many exact ties
            assert_eq!(fixed2(v), format!("{v:.2}"), "{v}");
        }
        // Control: not a truncation.
        assert_eq!(fixed2(0.999), "1.00");
    }

    proptest! {
        /// The bytes of std's `{:.2}` on page-sized values.
        #[test]
        fn two_decimals_match_std(v in -2.0e4f64..2.0e4) {
            prop_assert_eq!(fixed2(v), format!("{v:.2}"));
        }

        #[test]
        fn two_decimals_match_std_on_any_bits(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assume!(v.is_finite());
            prop_assert_eq!(fixed2(v), format!("{v:.2}"));
        }
    }

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        NumberText::new().push(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn integers_have_no_fraction_and_fractions_are_shortest() {
        assert_eq!(text(3.0), "3");
        assert_eq!(text(0.0), "0");
        assert_eq!(text(-0.0), "-0.0");
        assert_eq!(text(-36.0), "-36");
        assert_eq!(text(0.1), "0.1");
        assert_eq!(text(0.30000000000000004), "0.30000000000000004");
        assert_eq!(text(1e-7).parse::<f64>().unwrap(), 1e-7);
        assert_eq!(text(2f64.powi(60)).parse::<f64>().unwrap(), 2f64.powi(60));
        assert_eq!(text(f64::NAN), "NaN");
        // Control: the shortest form is not std's 17 significant digits.
        assert_ne!(text(0.1), format!("{:.17}", 0.1));
    }

    proptest! {
        /// Every finite f64 reads back to its own bits.
        #[test]
        fn every_finite_value_round_trips(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assume!(v.is_finite());
            let back: f64 = text(v).parse().unwrap();
            prop_assert_eq!(back.to_bits(), v.to_bits(), "{} → {}", v, text(v));
        }

        /// So does every value a point file holds: coordinates in [0, 1), radii, small integers.
        #[test]
        fn point_file_values_round_trip(x in 0.0f64..1.0, r in 0.0f32..0.1, level in 0u8..30) {
            for v in [x, f64::from(r), f64::from(level)] {
                let back: f64 = text(v).parse().unwrap();
                prop_assert_eq!(back.to_bits(), v.to_bits());
            }
        }
    }
}
