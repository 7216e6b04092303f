//! Edge words and edge-modifier triplets (supplement §1, Lemma 1 and 2, Table 1).

use std::fmt;

use serde::{Deserialize, Serialize};

use super::TilingError;

/// Longest edge word [`admissible_triplets`] enumerates: n = 8 gives 2.9·10⁵ triplets
/// (n = 9: 2.3·10⁶); the hierarchy needs n ≤ 5.
pub const MAX_ENUMERATED_WORD_LEN: u32 = 8;

/// Longest edge word [`EdgeWord`] and [`lemma2_count`] support.
pub const MAX_WORD_LEN: u32 = 16;

/// A binary edge word of length n (stored without n): bit k (value 1 << k) is l(cell k), the
/// membership switch of boundary cell k counted from the triple point (k = 0 touches it).
///
/// Written as in the supplement, cell 0 first: the word with bits 1 and 2 set, n = 4, is
/// "0110" ([`EdgeWord::to_string_len`], [`EdgeWord::parse`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct EdgeWord(u16);

impl EdgeWord {
    /// The word that switches nothing.
    pub const ZERO: EdgeWord = EdgeWord(0);

    /// The word with bit pattern `bits` (bit k = cell k).
    pub const fn from_bits(bits: u16) -> EdgeWord {
        EdgeWord(bits)
    }

    /// The bit pattern (bit k = cell k).
    pub const fn bits(self) -> u16 {
        self.0
    }

    /// Whether cell k switches.
    pub const fn bit(self, k: u32) -> bool {
        k < 16 && (self.0 >> k) & 1 == 1
    }

    /// Number of switching cells (the word's count of 1s).
    pub const fn ones(self) -> u32 {
        self.0.count_ones()
    }

    /// Whether the word fits in n cells (no bit at k ≥ n).
    pub const fn fits(self, n: u32) -> bool {
        n >= 16 || self.0 >> n == 0
    }

    /// Whether the length-n word ends in "01": cell n − 1 switches, cell n − 2 does not
    /// (forbidden by Lemma 1 (b)). A length-1 word has no such suffix.
    pub const fn ends_with_01(self, n: u32) -> bool {
        n >= 2 && self.bit(n - 1) && !self.bit(n - 2)
    }

    /// Parses a word written cell 0 first ("0110"), of length 1..=[`MAX_WORD_LEN`].
    pub fn parse(text: &str) -> Result<EdgeWord, TilingError> {
        let n = text.chars().count();
        if n == 0 || n > MAX_WORD_LEN as usize {
            return Err(TilingError::BadWord(text.to_owned()));
        }
        let mut bits = 0u16;
        for (k, ch) in text.chars().enumerate() {
            match ch {
                '0' => {}
                '1' => bits |= 1 << k,
                _ => return Err(TilingError::BadWord(text.to_owned())),
            }
        }
        Ok(EdgeWord(bits))
    }

    /// The word as n characters, cell 0 first.
    pub fn to_string_len(self, n: u32) -> String {
        (0..n).map(|k| if self.bit(k) { '1' } else { '0' }).collect()
    }
}

/// An edge-modifier triplet (w_A, w_B, w_C) for side length n, as set at one triple point:
/// w_A for sequence A, w_B for B, w_C for C (their cells are placed by
/// [`super::hextile::Sequence`]).
///
/// Invariant: every word fits in n ≤ [`MAX_WORD_LEN`] cells. Admissibility (Lemma 1) is a
/// separate property ([`Triplet::is_admissible`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Triplet {
    n: u8,
    a: EdgeWord,
    b: EdgeWord,
    c: EdgeWord,
}

impl Triplet {
    /// The triplet (a, b, c) for side length n, or [`TilingError::WordLength`] /
    /// [`TilingError::WordTooLong`].
    pub fn new(n: u32, a: EdgeWord, b: EdgeWord, c: EdgeWord) -> Result<Triplet, TilingError> {
        check_len(n, MAX_WORD_LEN)?;
        for w in [a, b, c] {
            if !w.fits(n) {
                return Err(TilingError::WordTooLong { bits: w.bits(), n });
            }
        }
        Ok(Triplet { n: n as u8, a, b, c })
    }

    /// The triplet of three words written cell 0 first, e.g. ("0110", "0011", "1100"); all
    /// three must have the same length n.
    pub fn parse(a: &str, b: &str, c: &str) -> Result<Triplet, TilingError> {
        let n = a.chars().count();
        if b.chars().count() != n || c.chars().count() != n {
            return Err(TilingError::BadWord(format!("{a} {b} {c}")));
        }
        Triplet::new(n as u32, EdgeWord::parse(a)?, EdgeWord::parse(b)?, EdgeWord::parse(c)?)
    }

    /// The trivial triplet (nothing switches) for side length n.
    pub fn trivial(n: u32) -> Result<Triplet, TilingError> {
        Triplet::new(n, EdgeWord::ZERO, EdgeWord::ZERO, EdgeWord::ZERO)
    }

    /// Side length n (cells per word).
    pub const fn n(self) -> u32 {
        self.n as u32
    }

    /// w_A.
    pub const fn a(self) -> EdgeWord {
        self.a
    }

    /// w_B.
    pub const fn b(self) -> EdgeWord {
        self.b
    }

    /// w_C.
    pub const fn c(self) -> EdgeWord {
        self.c
    }

    /// The three words in the order (A, B, C).
    pub const fn words(self) -> [EdgeWord; 3] {
        [self.a, self.b, self.c]
    }

    /// Lemma 1 (a): the three words have equal numbers of 1s (each hextile keeps λ cells).
    pub const fn balanced(self) -> bool {
        self.a.ones() == self.b.ones() && self.b.ones() == self.c.ones()
    }

    /// Lemma 1 (b): no word ends in "01".
    pub const fn no_01_suffix(self) -> bool {
        let n = self.n as u32;
        !self.a.ends_with_01(n) && !self.b.ends_with_01(n) && !self.c.ends_with_01(n)
    }

    /// Admissible (Lemma 1): balanced and no word ends in "01".
    pub const fn is_admissible(self) -> bool {
        self.balanced() && self.no_01_suffix()
    }

    /// Whether nothing switches.
    pub const fn is_trivial(self) -> bool {
        self.a.0 == 0 && self.b.0 == 0 && self.c.0 == 0
    }

    /// Number of 1s per word (equal in all three for an admissible triplet; here w_A's).
    pub const fn ones(self) -> u32 {
        self.a.ones()
    }

    /// Whether some word switches cell n − 1, the cell next to the far (unmodified) triple
    /// point.
    pub const fn uses_last_cell(self) -> bool {
        let k = self.n as u32 - 1;
        self.a.bit(k) || self.b.bit(k) || self.c.bit(k)
    }
}

impl fmt::Display for Triplet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.n();
        write!(f, "({}, {}, {})", self.a.to_string_len(n), self.b.to_string_len(n), self.c.to_string_len(n))
    }
}

fn check_len(n: u32, max: u32) -> Result<(), TilingError> {
    if (1..=max).contains(&n) { Ok(()) } else { Err(TilingError::WordLength { n, max }) }
}

/// The admissible words of length n with `ones` 1s (no "01" suffix), by increasing bits.
fn admissible_words(n: u32, ones: u32) -> impl Iterator<Item = EdgeWord> {
    (0..1u32 << n).map(|b| EdgeWord(b as u16)).filter(move |w| w.ones() == ones && !w.ends_with_01(n))
}

/// Every admissible triplet for side length n = 1..=[`MAX_ENUMERATED_WORD_LEN`], by direct
/// enumeration of Lemma 1: for each count k = 0..n of 1s, all (w_A, w_B, w_C) of admissible
/// words with k ones. Order: by k, then w_A, w_B, w_C by increasing bits (so the trivial
/// triplet comes first). Errors: [`TilingError::WordLength`].
///
/// Counts for n = 1..7: 2, 3, 18, 120, 816, 5658, 39876 (supplement Table 1 prints 1 for
/// n = 1; its own Lemma 2 sum and the rules give 2: "1" has no "01" suffix, so (1, 1, 1)
/// is admissible. Only n ≥ 2 is used by the hierarchy).
pub fn admissible_triplets(n: u32) -> Result<Vec<Triplet>, TilingError> {
    check_len(n, MAX_ENUMERATED_WORD_LEN)?;
    let mut out = Vec::new();
    for k in 0..=n {
        let words: Vec<EdgeWord> = admissible_words(n, k).collect();
        for &a in &words {
            for &b in &words {
                for &c in &words {
                    out.push(Triplet { n: n as u8, a, b, c });
                }
            }
        }
    }
    Ok(out)
}

/// The supplement's count of admissible triplets (Lemma 2, Eq. 6): Σ_k (m_k)³ with
/// m_0 = 1, m_n = 1 and m_k = C(n−1, k) + C(n−2, k−2) for 1 ≤ k ≤ n − 1 (m_1 = n − 1), the
/// number of length-n words with k ones not ending in "01". For n = 1 the sum is 2
/// (m_0 = m_1 = 1). Errors: [`TilingError::WordLength`] beyond [`MAX_WORD_LEN`].
pub fn lemma2_count(n: u32) -> Result<u64, TilingError> {
    check_len(n, MAX_WORD_LEN)?;
    let binom = |n: i64, k: i64| -> u64 {
        if k < 0 || n < 0 || k > n {
            return 0;
        }
        (0..k).fold(1u64, |acc, i| acc * (n - i) as u64 / (i + 1) as u64)
    };
    let n = i64::from(n);
    Ok((0..=n)
        .map(|k| {
            let m = if k == 0 || k == n { 1 } else { binom(n - 1, k) + binom(n - 2, k - 2) };
            m * m * m
        })
        .sum())
}

/// Which admissible triplets the border shuffling draws from (a documented, selectable
/// option; a "choice" item of ALGORITHM.md §3, to be settled by centroid spectra).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TripletCandidates {
    /// Every admissible triplet, the trivial one included (120 for n = 4).
    All,
    /// Admissible with at least one 1 (119 for n = 4).
    NonTrivial,
    /// Admissible, at least one 1, and no word switching cell n − 1 (55 for n = 4): the set
    /// the authors' 37 hextiles were drawn from (recovered from their figure). For n = 2 it
    /// is the single triplet ("10", "10", "10").
    #[default]
    NonTrivialLastBitClear,
}

impl TripletCandidates {
    /// Whether an admissible triplet belongs to this set.
    pub fn admits(self, t: Triplet) -> bool {
        t.is_admissible()
            && match self {
                TripletCandidates::All => true,
                TripletCandidates::NonTrivial => !t.is_trivial(),
                TripletCandidates::NonTrivialLastBitClear => !t.is_trivial() && !t.uses_last_cell(),
            }
    }

    /// The candidates for side length n, in the order of [`admissible_triplets`].
    pub fn triplets(self, n: u32) -> Result<Vec<Triplet>, TilingError> {
        Ok(admissible_triplets(n)?.into_iter().filter(|&t| self.admits(t)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 1 (with 2 for n = 1, see [`admissible_triplets`]).
    const TABLE_1: [usize; 7] = [2, 3, 18, 120, 816, 5658, 39876];

    #[test]
    fn table_1_counts_by_enumeration() {
        for (n, &count) in (1..=7).zip(TABLE_1.iter()) {
            let all = admissible_triplets(n).unwrap();
            assert_eq!(all.len(), count, "n = {n}");
            assert_eq!(lemma2_count(n).unwrap(), count as u64, "n = {n}");
            assert!(all.iter().all(|t| t.is_admissible()));
            assert!(all.windows(2).all(|w| (w[0].ones(), w[0]) < (w[1].ones(), w[1])), "sorted, distinct");
            assert!(all[0].is_trivial());
        }
        assert!(admissible_triplets(0).is_err());
        assert!(admissible_triplets(MAX_ENUMERATED_WORD_LEN + 1).is_err());
    }

    /// Independent check: all 2^{3n} word triples filtered by the two rules written out on
    /// the printed words.
    #[test]
    fn enumeration_matches_brute_force_on_strings() {
        for n in 1..=5u32 {
            let words: Vec<String> = (0..1u16 << n).map(|b| EdgeWord(b).to_string_len(n)).collect();
            let ok = |w: &str| !w.ends_with("01");
            let ones = |w: &str| w.matches('1').count();
            let mut brute = 0;
            for a in &words {
                for b in &words {
                    for c in &words {
                        if ones(a) == ones(b) && ones(b) == ones(c) && ok(a) && ok(b) && ok(c) {
                            brute += 1;
                            assert!(Triplet::parse(a, b, c).unwrap().is_admissible());
                        }
                    }
                }
            }
            assert_eq!(brute, admissible_triplets(n).unwrap().len());
        }
    }

    #[test]
    fn candidate_sets() {
        let sizes: Vec<usize> = [
            TripletCandidates::All,
            TripletCandidates::NonTrivial,
            TripletCandidates::NonTrivialLastBitClear,
        ]
        .iter()
        .map(|c| c.triplets(4).unwrap().len())
        .collect();
        assert_eq!(sizes, [120, 119, 55]);
        // 55 = Σ_{k=1..3} C(3, k)³: words "xxx0" with k ones.
        assert_eq!(
            TripletCandidates::NonTrivialLastBitClear.triplets(2).unwrap(),
            [Triplet::parse("10", "10", "10").unwrap()]
        );
    }

    #[test]
    fn words_print_cell_zero_first() {
        let t = Triplet::parse("0110", "0011", "1100").unwrap();
        assert_eq!(t.a().bits(), 0b0110);
        assert_eq!(t.b().bits(), 0b1100);
        assert!(!t.b().ends_with_01(4) && EdgeWord::parse("0001").unwrap().ends_with_01(4));
        assert_eq!(t.to_string(), "(0110, 0011, 1100)");
        assert!(t.is_admissible());
        // Supplement Fig. 2(c): 0001 is not admissible.
        assert!(!Triplet::parse("0001", "0001", "0001").unwrap().is_admissible());
        assert!(Triplet::parse("0001", "0001", "0001").unwrap().balanced());
        assert!(EdgeWord::parse("01a").is_err());
        assert!(matches!(
            Triplet::new(3, EdgeWord::from_bits(8), EdgeWord::ZERO, EdgeWord::ZERO),
            Err(TilingError::WordTooLong { .. })
        ));
    }
}
