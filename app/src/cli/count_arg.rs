//! Counts on the command line (`--count`, `--parents`, `--sizes`, …): a whole number written
//! as an integer (`250000`) or in scientific notation (`2.5e5`, `1e6`).
//!
//! Only the notation is checked here; each command checks its own range (a count of 0 or
//! above its limit gets an error naming the flag, e.g. [`super::output::check_point_count`]).
//! A number is accepted only if it is exactly a whole number within 2⁵³ (where every whole
//! f64 is exact), so `1.5e0` and `1e300` are refused rather than rounded.

/// The largest count accepted in scientific notation: 2⁵³, below which f64 holds every whole
/// number exactly.
const MAX_EXACT: f64 = 9_007_199_254_740_992.0;

/// Parses a count: decimal digits, or a finite number that is whole and within 2⁵³.
pub fn parse_count(text: &str) -> Result<usize, String> {
    let text = text.trim();
    if !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()) {
        return text.parse().map_err(|_| format!("{text:?}: too large a count"));
    }
    let v: f64 = text.parse().map_err(|_| format!("{text:?} is not a number (e.g. 250000 or 2.5e5)"))?;
    if !v.is_finite() || v < 0.0 || v.fract() != 0.0 {
        return Err(format!("{text:?} is not a whole, non-negative number"));
    }
    if v > MAX_EXACT {
        return Err(format!("{text:?}: too large a count"));
    }
    usize::try_from(v as u64).map_err(|_| format!("{text:?}: too large a count"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both notations give the same count; a fraction, a sign, a non-number, infinity and
    /// counts past 2⁵³ are refused (control: each is refused with a message naming it).
    #[test]
    fn counts_parse_in_either_notation_and_only_whole_numbers() {
        assert_eq!(parse_count("1000000"), Ok(1_000_000));
        assert_eq!(parse_count("1e6"), Ok(1_000_000));
        assert_eq!(parse_count("2.5e5"), Ok(250_000));
        assert_eq!(parse_count("1E3"), Ok(1000));
        assert_eq!(parse_count(" 42 "), Ok(42));
        assert_eq!(parse_count("0"), Ok(0));
        for bad in ["1.5", "-3", "-1e3", "x", "inf", "NaN", "", "1e300", "2.5e-1", "99999999999999999999999"]
        {
            let e = parse_count(bad).expect_err(bad);
            assert!(e.contains(bad.trim()), "{bad:?}: {e}");
        }
    }
}
