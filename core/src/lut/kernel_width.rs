//! The Gaussian blue-noise kernel width of a bake, per rank-range column.
//!
//! A table's samples cannot order as freely as the GBN optimizer's points: at rank range r
//! every point of a parent moves with one table entry shared by all parents of its row, and
//! the fewer points a parent has, the less of its neighbourhood its entry can fit. The same
//! kernel width σ therefore gives a lower radial peak at low r than at high r. A bake can
//! give each column its own σ so that every rank range comes out near the optimizer's own
//! curve: [`KernelWidth`] is one σ for all columns, or knots (column, σ) interpolated
//! linearly between them.
//!
//! Text form (`trihex bake --gbn-sigma`): `S` (every column), or `C:S,C:S,…` with increasing
//! columns C ≥ 1; σ is held at the first knot's value below it and at the last one's above.
//! Every σ is in [[`KernelWidth::MIN`], [`KernelWidth::MAX`]] mean spacings.

/// σ in mean point spacings of a column (σ·√N), per column.
///
/// Invariant: at least one knot; columns strictly increasing and ≥ 1; every σ finite and in
/// [`KernelWidth::MIN`, `KernelWidth::MAX`].
#[derive(Clone, Debug, PartialEq)]
pub struct KernelWidth {
    /// (column, σ). A single knot at column 1 is the constant width.
    knots: Vec<(usize, f64)>,
}

/// Why a kernel-width text or value was refused (each variant names the offending part).
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum KernelWidthError {
    /// A σ is not a number in [MIN, MAX].
    #[error("kernel width {0:?} is not a number in [{min}, {max}] mean spacings", min = KernelWidth::MIN, max = KernelWidth::MAX)]
    Width(String),
    /// A knot is not `COLUMN:SIGMA` with a column ≥ 1.
    #[error("knot {0:?} is not COLUMN:SIGMA with a column of at least 1")]
    Knot(String),
    /// The knots' columns do not increase.
    #[error("knot columns must increase: {0} after {1}")]
    Order(usize, usize),
}

impl KernelWidth {
    /// The smallest σ accepted, mean spacings.
    pub const MIN: f64 = 0.1;
    /// The largest σ accepted, mean spacings (at about 1.2 GBN's points already pair up).
    pub const MAX: f64 = 2.0;

    /// The same σ for every column.
    pub fn constant(sigma: f64) -> Result<KernelWidth, KernelWidthError> {
        Self::from_knots(vec![(1, sigma)])
    }

    /// Knots (column, σ), columns increasing from 1 on.
    pub fn from_knots(knots: Vec<(usize, f64)>) -> Result<KernelWidth, KernelWidthError> {
        if knots.is_empty() {
            return Err(KernelWidthError::Knot(String::new()));
        }
        for (i, &(column, sigma)) in knots.iter().enumerate() {
            if !(sigma.is_finite() && (Self::MIN..=Self::MAX).contains(&sigma)) {
                return Err(KernelWidthError::Width(sigma.to_string()));
            }
            if column == 0 {
                return Err(KernelWidthError::Knot(format!("{column}:{sigma}")));
            }
            if i > 0 && column <= knots[i - 1].0 {
                return Err(KernelWidthError::Order(column, knots[i - 1].0));
            }
        }
        Ok(KernelWidth { knots })
    }

    /// Parses `S` or `C:S,C:S,…` (see the module docs).
    pub fn parse(text: &str) -> Result<KernelWidth, KernelWidthError> {
        let text = text.trim();
        if !text.contains(':') {
            let sigma = text.parse().map_err(|_| KernelWidthError::Width(text.to_string()))?;
            return Self::constant(sigma);
        }
        let knots = text
            .split(',')
            .map(|knot| {
                let (column, sigma) =
                    knot.split_once(':').ok_or_else(|| KernelWidthError::Knot(knot.into()))?;
                let column = column.trim().parse().map_err(|_| KernelWidthError::Knot(knot.into()))?;
                let sigma = sigma.trim().parse().map_err(|_| KernelWidthError::Width(sigma.trim().into()))?;
                Ok((column, sigma))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_knots(knots)
    }

    /// σ of `column`: the knots interpolated linearly, held beyond the first and last.
    pub fn at(&self, column: usize) -> f64 {
        let (first, last) = (self.knots[0], self.knots[self.knots.len() - 1]);
        if column <= first.0 {
            return first.1;
        }
        if column >= last.0 {
            return last.1;
        }
        let i = self.knots.partition_point(|&(c, _)| c <= column);
        let ((c0, s0), (c1, s1)) = (self.knots[i - 1], self.knots[i]);
        s0 + (s1 - s0) * (column - c0) as f64 / (c1 - c0) as f64
    }

    /// The text form: `S` for one knot, `C:S,…` otherwise (parses back to the same value).
    pub fn to_text(&self) -> String {
        match self.knots.as_slice() {
            [(_, sigma)] => sigma.to_string(),
            knots => knots.iter().map(|(c, s)| format!("{c}:{s}")).collect::<Vec<_>>().join(","),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knots_interpolate_and_hold_and_the_text_round_trips() {
        let w = KernelWidth::parse("1:0.5, 9:0.6,36:0.66").unwrap();
        assert_eq!(w.at(1), 0.5);
        assert!((w.at(5) - 0.55).abs() < 1e-12, "{}", w.at(5));
        assert_eq!(w.at(9), 0.6);
        assert!((w.at(27) - 0.64).abs() < 1e-12, "{}", w.at(27));
        assert_eq!(w.at(36), 0.66);
        assert_eq!(w.at(100), 0.66);
        assert_eq!(KernelWidth::parse(&w.to_text()).unwrap(), w);
        let held = KernelWidth::parse("5:0.55,9:0.6").unwrap();
        assert_eq!((held.at(1), held.at(4)), (0.55, 0.55));
        let c = KernelWidth::parse("0.7").unwrap();
        assert_eq!((c.at(1), c.at(36), c.to_text().as_str()), (0.7, 0.7, "0.7"));
        // Control: a schedule is not a constant.
        assert_ne!(w.at(1), w.at(36));
    }

    #[test]
    fn bad_widths_and_knots_are_refused() {
        for (text, error) in [
            ("0.05", KernelWidthError::Width("0.05".into())),
            ("NaN", KernelWidthError::Width("NaN".into())),
            ("wide", KernelWidthError::Width("wide".into())),
            ("", KernelWidthError::Width("".into())),
            ("1:0.5,1:0.6", KernelWidthError::Order(1, 1)),
            ("9:0.5,3:0.6", KernelWidthError::Order(3, 9)),
            ("0:0.5", KernelWidthError::Knot("0:0.5".into())),
            ("x:0.5", KernelWidthError::Knot("x:0.5".into())),
            ("1:0.5,9", KernelWidthError::Knot("9".into())),
            ("1:0.5,9:3", KernelWidthError::Width("3".into())),
        ] {
            assert_eq!(KernelWidth::parse(text), Err(error), "{text:?}");
        }
    }
}
