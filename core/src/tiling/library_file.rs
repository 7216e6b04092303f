//! Rule-library files (`.thr`): a [`RuleLibrary`] as a versioned little-endian binary file
//! with a checksum, so that the costly generation ([`RuleLibrary::generate`], seconds to
//! minutes) runs once and the result ships in `resources/rules/` (see [`super::shipped`]).
//!
//! # Layout (format version 1)
//!
//! All integers little-endian; λ = subdivision factor, S = shape count:
//!
//! ```text
//! offset     size    field
//! 0          8       magic b"TRIHEXRL"
//! 8          4       format version (u32) = 1
//! 12         4       λ (u32: 7, 19, 37 or 61)
//! 16         4       m, polyhex size = RuleParams::cells_per_tile (u32, 1..=4)
//! 20         4       S (u32) = FIXED_POLYHEX_COUNTS[m − 1]·λ (orientations × classes)
//! 24         1       modifier pattern (u8): 0 regular, 1 standard, 2 talk figure,
//!                    3 other (the triplets alone define it)
//! 25         3       zero
//! 28         8       modifier seed (u64): ShuffleMode::Standard's seed for pattern 1, else 0
//! 36         6·λ     triplets, class 0..λ−1: words a, b, c (u16 each, bit k = cell k)
//! 36+6λ      75      RuleParams:
//!                      candidates u64, seed u64,
//!                      ccvt: coset_penalty, max_swaps_per_cell, perturbation_swaps,
//!                            max_perturbations, max_restarts, max_cover_nodes (u32 each),
//!                      selection: present u8 (0/1), local_weight f64, rounds u32, passes u32,
//!                      ranks: present u8 (0/1), score u8 (0 Min, 1 Mean),
//!                             max_parents u64, min_parents_per_patch u64
//!                    (an absent option has all its bytes zero)
//! 111+6λ     10·S·λ  rules, shape 0..S−1, each λ children in rank order:
//!                      shape index u16, reference q i32, r i32 (level-(k+1) offset from
//!                      α·(parent's reference hex), lattice units)
//! end−4      4       CRC-32 (IEEE) of every byte before it
//! ```
//!
//! The energy of each rule (m·E) is not stored: [`RuleLibrary::from_rules`] recomputes it
//! from the children (it depends on their shapes only).
//!
//! # Decoding
//!
//! [`decode`] checks, in this order: the magic, the version, the length the header's λ and
//! S call for (a damaged count cannot cause a large allocation: S must equal its value for
//! (λ, m) before anything is allocated), the checksum, every field's range, then rebuilds the
//! hextiling with [`Hextiling::from_triplets`] (which validates it), checks that the stored
//! pattern tag and seed are the ones [`encode`] derives from the triplets, and rebuilds the
//! library with [`RuleLibrary::from_rules`], which validates every rule. The encoding is
//! canonical: whatever `decode` accepts, [`encode`] turns back into the same bytes. The files
//! embedded in the build are decoded at start-up without the rules' validation (the checksum
//! and every other check still run), and without the hextiling's: the tests validate each
//! of them in full.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::hextile::ShuffleMode;
use super::partition::CcvtParams;
use super::polyhex::{FIXED_POLYHEX_COUNTS, MAX_POLYHEX_CELLS};
use super::ranks::{RankParams, RankScore};
use super::rules::{Child, RuleError, RuleLibrary, RuleParams, SelectionParams};
use super::{EdgeWord, Hextiling, ShapeId, TilingError, Triplet};
use crate::lattice::{Cell, LatticeError, Subdivision};

/// Magic bytes opening a rule-library file.
pub const MAGIC: &[u8; 8] = b"TRIHEXRL";
/// The format version this build writes and reads.
pub const VERSION: u32 = 1;

/// Bytes before the triplets (magic … seed).
const FIXED_HEADER: usize = 36;
/// Bytes of one triplet (three u16 words).
const TRIPLET_BYTES: usize = 6;
/// Bytes of the RuleParams block.
const PARAMS_BYTES: usize = 75;
/// Bytes of one child (u16 shape index, i32 q, i32 r).
const CHILD_BYTES: usize = 10;
/// Bytes of the checksum.
const CRC_BYTES: usize = 4;

/// Errors reading, writing or decoding a rule-library file; each names the problem and
/// carries the offending value.
#[derive(Debug, thiserror::Error)]
pub enum LibraryFileError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A decoding error of the named file.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with its content.
        source: Box<LibraryFileError>,
    },
    /// The bytes do not start with [`MAGIC`].
    #[error("not a trihex rule library: magic {found:?}, expected {:?}", String::from_utf8_lossy(MAGIC))]
    BadMagic {
        /// The first (up to 8) bytes, lossily as text.
        found: String,
    },
    /// A format version this build cannot read.
    #[error("unsupported version {version} (this build reads {VERSION})")]
    UnsupportedVersion {
        /// The stored version.
        version: u32,
    },
    /// Fewer bytes than the header calls for.
    #[error("truncated: {len} bytes, the header calls for {needed}")]
    Truncated {
        /// Bytes present.
        len: usize,
        /// Bytes needed (a lower bound while the header itself is incomplete).
        needed: usize,
    },
    /// More bytes than the header calls for.
    #[error("{extra} extra bytes after the {expected} bytes the header calls for")]
    TrailingBytes {
        /// Bytes beyond the expected length.
        extra: usize,
        /// The expected length.
        expected: usize,
    },
    /// The stored CRC-32 is not that of the content.
    #[error("checksum mismatch: stored {stored:08x}, computed {computed:08x}")]
    Checksum {
        /// The stored CRC-32.
        stored: u32,
        /// The CRC-32 of the bytes before it.
        computed: u32,
    },
    /// A header field outside its range.
    #[error("bad header field {field} = {value}: {reason}")]
    Field {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: u64,
        /// What it should be.
        reason: String,
    },
    /// The stored modifier pattern does not make a valid hextiling.
    #[error("invalid modifier pattern: {0}")]
    Hextiling(#[source] TilingError),
    /// The pattern tag and seed are not the ones the stored triplets give.
    #[error("the header says {stored} but the stored triplets are {derived}")]
    PatternMismatch {
        /// The stored tag and seed.
        stored: String,
        /// What the triplets give.
        derived: String,
    },
    /// A valid library, but not the one of the key it was loaded for (other parameters or
    /// hextiles).
    #[error("the file does not hold the library of {key} (other parameters or hextiles)")]
    KeyMismatch {
        /// The key, as text.
        key: String,
    },
    /// The stored rules do not make a valid library.
    #[error("invalid rules: {0}")]
    Rules(#[source] RuleError),
}

/// The modifier-pattern tag of the header (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pattern {
    Regular,
    Standard { seed: u64 },
    TalkFigure,
    Other,
}

impl Pattern {
    /// The tag of `hextiles`: the first of regular, standard (seed
    /// [`ShuffleMode::STANDARD_SEED`]), talk figure whose triplets equal its own.
    fn of(hextiles: &Hextiling) -> Pattern {
        let s = hextiles.subdivision();
        // Compared by triplets (a tiling is built from them alone), no tiling built.
        let same = |mode| Hextiling::triplets_of(s, mode).is_ok_and(|t| t == hextiles.triplets());
        if same(ShuffleMode::Regular) {
            Pattern::Regular
        } else if same(ShuffleMode::STANDARD) {
            Pattern::Standard { seed: ShuffleMode::STANDARD_SEED }
        } else if s.lambda() == 37 && same(ShuffleMode::TalkFigure) {
            Pattern::TalkFigure
        } else {
            Pattern::Other
        }
    }

    /// (tag byte, seed).
    fn encode(self) -> (u8, u64) {
        match self {
            Pattern::Regular => (0, 0),
            Pattern::Standard { seed } => (1, seed),
            Pattern::TalkFigure => (2, 0),
            Pattern::Other => (3, 0),
        }
    }

    fn decode(tag: u8, seed: u64) -> Result<Pattern, LibraryFileError> {
        let pattern = match tag {
            0 => Pattern::Regular,
            1 => Pattern::Standard { seed },
            2 => Pattern::TalkFigure,
            3 => Pattern::Other,
            _ => return Err(field("pattern", tag.into(), "0 regular, 1 standard, 2 talk figure, 3 other")),
        };
        if !matches!(pattern, Pattern::Standard { .. }) && seed != 0 {
            return Err(field("modifier seed", seed, "0 unless the pattern is standard"));
        }
        Ok(pattern)
    }
}

impl std::fmt::Display for Pattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Pattern::Regular => write!(f, "the regular pattern"),
            Pattern::Standard { seed } => write!(f, "the standard pattern with seed {seed}"),
            Pattern::TalkFigure => write!(f, "the talk-figure pattern"),
            Pattern::Other => write!(f, "another pattern"),
        }
    }
}

fn field(field: &'static str, value: u64, reason: impl Into<String>) -> LibraryFileError {
    LibraryFileError::Field { field, value, reason: reason.into() }
}

/// The total file length for λ and S shapes.
fn file_len(lambda: usize, shapes: usize) -> usize {
    FIXED_HEADER + TRIPLET_BYTES * lambda + PARAMS_BYTES + CHILD_BYTES * shapes * lambda + CRC_BYTES
}

/// The bytes of `library` in the format of the [module docs](self); deterministic (the same
/// library always gives the same bytes).
pub fn encode(library: &RuleLibrary) -> Vec<u8> {
    let hextiles = library.hextiles();
    let lambda = hextiles.subdivision().class_count();
    let shapes = library.shapes().len();
    let mut buf = Vec::with_capacity(file_len(lambda, shapes));
    let (tag, seed) = Pattern::of(hextiles).encode();
    let params = library.params();
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&VERSION.to_le_bytes());
    buf.extend_from_slice(&(lambda as u32).to_le_bytes());
    buf.extend_from_slice(&params.cells_per_tile.to_le_bytes());
    buf.extend_from_slice(&(shapes as u32).to_le_bytes());
    buf.extend_from_slice(&[tag, 0, 0, 0]);
    buf.extend_from_slice(&seed.to_le_bytes());
    for t in hextiles.triplets() {
        for w in [t.a(), t.b(), t.c()] {
            buf.extend_from_slice(&w.bits().to_le_bytes());
        }
    }
    encode_params(params, &mut buf);
    for rule in library.rules() {
        for c in rule.children() {
            // Shape indices are below FIXED_POLYHEX_COUNTS[3]·61 = 2684, and child references
            // lie within a few cells of α·reference: both fit (checked again by decode).
            buf.extend_from_slice(&(c.shape.index() as u16).to_le_bytes());
            buf.extend_from_slice(&(c.reference.q() as i32).to_le_bytes());
            buf.extend_from_slice(&(c.reference.r() as i32).to_le_bytes());
        }
    }
    let crc = crc32fast::hash(&buf);
    buf.extend_from_slice(&crc.to_le_bytes());
    debug_assert_eq!(buf.len(), file_len(lambda, shapes));
    buf
}

/// Appends the [`PARAMS_BYTES`] bytes of the params block (`cells_per_tile` is in the header).
fn encode_params(params: &RuleParams, buf: &mut Vec<u8>) {
    // Exhaustive destructuring: a new field of RuleParams (or of its parts) fails to compile
    // here until the format (and its version) says how to store it.
    let RuleParams { cells_per_tile: _, candidates, seed, ccvt, selection, ranks } = *params;
    let CcvtParams {
        coset_penalty,
        max_swaps_per_cell,
        perturbation_swaps,
        max_perturbations,
        max_restarts,
        max_cover_nodes,
    } = ccvt;
    buf.extend_from_slice(&(candidates as u64).to_le_bytes());
    buf.extend_from_slice(&seed.to_le_bytes());
    for v in [
        coset_penalty,
        max_swaps_per_cell,
        perturbation_swaps,
        max_perturbations,
        max_restarts,
        max_cover_nodes,
    ] {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    match selection {
        Some(SelectionParams { local_weight, rounds, passes }) => {
            buf.push(1);
            buf.extend_from_slice(&local_weight.to_bits().to_le_bytes());
            buf.extend_from_slice(&rounds.to_le_bytes());
            buf.extend_from_slice(&passes.to_le_bytes());
        }
        None => buf.extend_from_slice(&[0; 17]),
    }
    match ranks {
        Some(RankParams { score, max_parents, min_parents_per_patch }) => {
            buf.push(1);
            buf.push(match score {
                RankScore::Min => 0,
                RankScore::Mean => 1,
            });
            buf.extend_from_slice(&(max_parents as u64).to_le_bytes());
            buf.extend_from_slice(&(min_parents_per_patch as u64).to_le_bytes());
        }
        None => buf.extend_from_slice(&[0; 18]),
    }
}

/// Reads fixed-size little-endian fields from a slice whose length was checked before.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let out: [u8; N] = self.bytes[self.pos..self.pos + N].try_into().expect("length checked");
        self.pos += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn usize(&mut self, name: &'static str) -> Result<usize, LibraryFileError> {
        let v = self.u64();
        usize::try_from(v).map_err(|_| field(name, v, "does not fit in this machine's usize"))
    }
    /// Reads a presence flag (0 or 1).
    fn flag(&mut self, name: &'static str) -> Result<bool, LibraryFileError> {
        match self.u8() {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(field(name, v.into(), "must be 0 (absent) or 1 (present)")),
        }
    }
    /// Skips `n` bytes that must be zero.
    fn zeros(&mut self, n: usize, name: &'static str) -> Result<(), LibraryFileError> {
        let bytes = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        match bytes.iter().find(|&&b| b != 0) {
            None => Ok(()),
            Some(&b) => Err(field(name, b.into(), "must be zero")),
        }
    }
}

/// Decodes and validates a rule library (see the [module docs](self) for every check).
pub fn decode(bytes: &[u8]) -> Result<RuleLibrary, LibraryFileError> {
    decode_checked(bytes, true)
}

/// [`decode`] with every check but the rules' and the hextiling's validation ([`RuleLibrary::validate`], most of
/// the decoding time): for the files embedded in this build ([`super::shipped`]), which the
/// tests decode with [`decode`]; the checksum still refuses a damaged file.
pub(crate) fn decode_embedded(bytes: &[u8]) -> Result<RuleLibrary, LibraryFileError> {
    decode_checked(bytes, false)
}

/// [`decode`], validating the rules only if `validate`.
fn decode_checked(bytes: &[u8], validate: bool) -> Result<RuleLibrary, LibraryFileError> {
    // Magic and version.
    let head = &bytes[..bytes.len().min(MAGIC.len())];
    if head != &MAGIC[..head.len()] {
        return Err(LibraryFileError::BadMagic { found: String::from_utf8_lossy(head).into_owned() });
    }
    if bytes.len() < FIXED_HEADER {
        return Err(LibraryFileError::Truncated { len: bytes.len(), needed: FIXED_HEADER });
    }
    let mut r = Reader { bytes, pos: MAGIC.len() };
    let version = r.u32();
    if version != VERSION {
        return Err(LibraryFileError::UnsupportedVersion { version });
    }
    // The counts, hence the length.
    let lambda_raw = r.u32();
    let s = Subdivision::from_lambda(lambda_raw)
        .map_err(|e: LatticeError| field("λ", lambda_raw.into(), e.to_string()))?;
    let lambda = s.class_count();
    let m = r.u32();
    if !(1..=MAX_POLYHEX_CELLS).contains(&m) {
        return Err(field("m", m.into(), format!("polyhex size must be in 1..={MAX_POLYHEX_CELLS}")));
    }
    let shapes = r.u32();
    let expected_shapes = FIXED_POLYHEX_COUNTS[m as usize - 1] * lambda;
    if shapes as usize != expected_shapes {
        return Err(field(
            "shape count",
            shapes.into(),
            format!("λ = {lambda}, m = {m} has {expected_shapes} shapes"),
        ));
    }
    let expected = file_len(lambda, expected_shapes);
    if bytes.len() < expected {
        return Err(LibraryFileError::Truncated { len: bytes.len(), needed: expected });
    }
    if bytes.len() > expected {
        return Err(LibraryFileError::TrailingBytes { extra: bytes.len() - expected, expected });
    }
    let (body, crc) = bytes.split_at(expected - CRC_BYTES);
    let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
    let computed = crc32fast::hash(body);
    if stored != computed {
        return Err(LibraryFileError::Checksum { stored, computed });
    }
    // Pattern and triplets.
    let tag = r.u8();
    r.zeros(3, "reserved bytes 25..28")?;
    let seed = r.u64();
    let pattern = Pattern::decode(tag, seed)?;
    let mut triplets = Vec::with_capacity(lambda);
    for _ in 0..lambda {
        let [a, b, c] = [r.u16(), r.u16(), r.u16()].map(EdgeWord::from_bits);
        triplets.push(Triplet::new(s.n(), a, b, c).map_err(LibraryFileError::Hextiling)?);
    }
    let hextiles = if validate {
        Hextiling::from_triplets(s, triplets)
    } else {
        Hextiling::from_trusted_triplets(s, triplets)
    }
    .map_err(LibraryFileError::Hextiling)?;
    let derived = Pattern::of(&hextiles);
    if derived != pattern {
        return Err(LibraryFileError::PatternMismatch {
            stored: pattern.to_string(),
            derived: derived.to_string(),
        });
    }
    let params = decode_params(&mut r, m)?;
    // Rules.
    let mut rules = Vec::with_capacity(expected_shapes);
    for _ in 0..expected_shapes {
        let mut children = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let shape = ShapeId::from_index_unchecked(r.u16().into());
            let (q, rr) = (r.i32(), r.i32());
            // |i32| ≪ Cell::COORD_MAX: always a valid cell.
            let reference =
                Cell::try_new(q.into(), rr.into()).map_err(|e| field("child reference", 0, e.to_string()))?;
            children.push(Child { shape, reference });
        }
        rules.push(children);
    }
    debug_assert_eq!(r.pos, body.len());
    if validate {
        RuleLibrary::from_rules(&hextiles, params, rules)
    } else {
        RuleLibrary::from_trusted_rules(&hextiles, params, rules)
    }
    .map_err(LibraryFileError::Rules)
}

/// Reads the params block; `m` from the header.
fn decode_params(r: &mut Reader<'_>, m: u32) -> Result<RuleParams, LibraryFileError> {
    let candidates = r.usize("candidates")?;
    if candidates == 0 {
        return Err(field("candidates", 0, "at least 1 candidate per shape"));
    }
    let seed = r.u64();
    let ccvt = CcvtParams {
        coset_penalty: r.u32(),
        max_swaps_per_cell: r.u32(),
        perturbation_swaps: r.u32(),
        max_perturbations: r.u32(),
        max_restarts: r.u32(),
        max_cover_nodes: r.u32(),
    };
    let selection = if r.flag("selection present")? {
        let bits = r.u64();
        let local_weight = f64::from_bits(bits);
        if !local_weight.is_finite() {
            return Err(field("selection local weight", bits, format!("{local_weight} is not finite")));
        }
        Some(SelectionParams { local_weight, rounds: r.u32(), passes: r.u32() })
    } else {
        r.zeros(16, "absent selection")?;
        None
    };
    let ranks = if r.flag("ranks present")? {
        let score = match r.u8() {
            0 => RankScore::Min,
            1 => RankScore::Mean,
            v => return Err(field("rank score", v.into(), "0 (min) or 1 (mean)")),
        };
        Some(RankParams {
            score,
            max_parents: r.usize("rank max parents")?,
            min_parents_per_patch: r.usize("rank min parents per patch")?,
        })
    } else {
        r.zeros(17, "absent ranks")?;
        None
    };
    Ok(RuleParams { cells_per_tile: m, candidates, seed, ccvt, selection, ranks })
}

/// Writes `library` to `path` ([`encode`]) through a temporary file renamed into place, so
/// a failure leaves `path` as it was.
pub fn write_library(path: &Path, library: &RuleLibrary) -> Result<(), LibraryFileError> {
    let bytes = encode(library);
    crate::atomic_write::write_atomically(path, |w| w.write_all(&bytes))
        .map_err(|source| LibraryFileError::Io { path: path.to_owned(), source })
}

/// Reads and [`decode`]s the library in `path`; errors name the file.
pub fn read_library(path: &Path) -> Result<RuleLibrary, LibraryFileError> {
    let bytes =
        std::fs::read(path).map_err(|source| LibraryFileError::Io { path: path.to_owned(), source })?;
    decode(&bytes).map_err(|e| LibraryFileError::File { path: path.to_owned(), source: Box::new(e) })
}

#[cfg(test)]
mod tests {
    use std::sync::OnceLock;

    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    use super::*;
    use crate::tiling::RuleDefect;
    use crate::tiling::rules::tests::{hextiles, quick, small_library};

    /// λ = 7 libraries for m = 1..4 (4 candidates per shape), generated once.
    fn libraries() -> &'static [RuleLibrary] {
        static LIBS: OnceLock<Vec<RuleLibrary>> = OnceLock::new();
        LIBS.get_or_init(|| {
            let h = hextiles(Subdivision::new(2).unwrap());
            (1..=4).map(|m| RuleLibrary::generate(&h, quick(m, 4)).unwrap()).collect()
        })
    }

    /// Replaces the CRC of `bytes` by the right one for its content.
    fn reseal(bytes: &mut [u8]) {
        let n = bytes.len();
        let crc = crc32fast::hash(&bytes[..n - 4]).to_le_bytes();
        bytes[n - 4..].copy_from_slice(&crc);
    }

    #[test]
    fn round_trip_for_every_polyhex_size() {
        for (lib, m) in libraries().iter().zip(1..) {
            let bytes = encode(lib);
            assert_eq!(bytes.len(), file_len(7, FIXED_POLYHEX_COUNTS[m - 1] * 7), "m = {m}");
            let back = decode(&bytes).unwrap_or_else(|e| panic!("m = {m}: {e}"));
            assert_eq!(&back, lib, "m = {m}");
            // The energies are restored too (PartialEq covers them; checked explicitly).
            let energies = |l: &RuleLibrary| l.rules().iter().map(|r| r.energy()).collect::<Vec<_>>();
            assert_eq!(energies(&back), energies(lib));
            assert_eq!(encode(&back), bytes, "canonical encoding, m = {m}");
        }
        // Libraries differing in m encode differently (a control for the comparison above).
        assert_ne!(encode(&libraries()[2]), encode(&libraries()[3]));
    }

    /// Regular hextiles, no selection, no ranks, plain CCVT: the other tags and absent
    /// options round-trip too.
    #[test]
    fn round_trip_of_the_other_variants() {
        let s = Subdivision::new(2).unwrap();
        let params = RuleParams {
            selection: None,
            ranks: None,
            ccvt: CcvtParams { coset_penalty: 0, ..CcvtParams::default() },
            ..quick(2, 3)
        };
        let lib = RuleLibrary::generate(&Hextiling::regular(s).unwrap(), params).unwrap();
        let bytes = encode(&lib);
        assert_eq!(bytes[24], 0, "regular tag");
        assert_eq!(decode(&bytes).unwrap(), lib);
        assert_eq!(encode(&libraries()[0])[24], 1, "standard tag");
        let ranked = RuleParams {
            ranks: Some(RankParams { score: RankScore::Mean, ..RankParams::default() }),
            ..quick(1, 1)
        };
        let lib = RuleLibrary::generate(&hextiles(s), ranked).unwrap();
        assert_eq!(decode(&encode(&lib)).unwrap(), lib);
    }

    #[test]
    fn files_round_trip_and_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("trihex-library-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("lib.thr");
        let lib = small_library();
        write_library(&path, lib).unwrap();
        assert_eq!(&read_library(&path).unwrap(), lib);
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[200] ^= 0x10;
        std::fs::write(&path, &bytes).unwrap();
        let e = read_library(&path).unwrap_err().to_string();
        assert!(e.contains("lib.thr") && e.contains("checksum mismatch"), "{e}");
        let missing = dir.join("none.thr");
        let e = read_library(&missing).unwrap_err().to_string();
        assert!(e.contains("none.thr"), "{e}");
        // A failed write (missing folder) leaves nothing behind.
        assert!(write_library(&dir.join("no-folder").join("x.thr"), lib).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Each damage class is rejected with its own error; the undamaged bytes decode
    /// (the control).
    #[test]
    fn damaged_bytes_are_rejected_with_the_right_error() {
        let lib = small_library();
        let good = encode(lib);
        assert_eq!(&decode(&good).unwrap(), lib);
        let children_start = FIXED_HEADER + TRIPLET_BYTES * 7 + PARAMS_BYTES;

        // A flipped byte in the rules: checksum.
        let mut flipped = good.clone();
        flipped[children_start + 123] ^= 0x04;
        let e = decode(&flipped).unwrap_err();
        assert!(matches!(e, LibraryFileError::Checksum { .. }), "{e}");
        assert!(e.to_string().starts_with("checksum mismatch: stored "), "{e}");
        // The CRC itself damaged.
        let mut crc = good.clone();
        *crc.last_mut().unwrap() ^= 1;
        assert!(matches!(decode(&crc), Err(LibraryFileError::Checksum { .. })));

        // Truncated: by one byte, to the header only, to nothing.
        for len in [good.len() - 1, 40, 20, 5, 0] {
            let e = decode(&good[..len]).unwrap_err();
            assert!(matches!(e, LibraryFileError::Truncated { len: l, .. } if l == len), "{len}: {e}");
        }
        // Extra bytes.
        let mut longer = good.clone();
        longer.extend_from_slice(&[0, 0]);
        assert!(matches!(decode(&longer), Err(LibraryFileError::TrailingBytes { extra: 2, .. })));

        // Wrong magic (another trihex format).
        let mut magic = good.clone();
        magic[..8].copy_from_slice(b"TRIHEXPT");
        let e = decode(&magic).unwrap_err();
        assert!(matches!(e, LibraryFileError::BadMagic { .. }), "{e}");
        assert!(e.to_string().contains("TRIHEXPT"), "{e}");

        // Wrong version, even with a correct checksum.
        let mut version = good.clone();
        version[8..12].copy_from_slice(&7u32.to_le_bytes());
        reseal(&mut version);
        let e = decode(&version).unwrap_err();
        assert_eq!(e.to_string(), "unsupported version 7 (this build reads 1)");

        // A child reference moved by one cell, checksum recomputed: validation.
        let mut moved = good.clone();
        let q_at = children_start + 5 * 7 * CHILD_BYTES + 2 * CHILD_BYTES + 2;
        let q = i32::from_le_bytes(moved[q_at..q_at + 4].try_into().unwrap());
        moved[q_at..q_at + 4].copy_from_slice(&(q + 1).to_le_bytes());
        reseal(&mut moved);
        // The embedded files' decoding leaves the rules to the tests: it takes the moved
        // child, but not the same file unsealed (its checksum).
        assert!(decode_embedded(&moved).is_ok());
        let mut unsealed = moved.clone();
        let n = unsealed.len();
        unsealed[n - 4..].copy_from_slice(&good[n - 4..]);
        assert!(matches!(decode_embedded(&unsealed), Err(LibraryFileError::Checksum { .. })));
        let e = decode(&moved).unwrap_err();
        assert!(
            matches!(
                e,
                LibraryFileError::Rules(RuleError::InvalidRule {
                    defect: RuleDefect::Outside { .. } | RuleDefect::Overlap { .. },
                    ..
                })
            ),
            "{e}"
        );
        // A child shape index beyond the shapes, resealed: validation.
        let mut shape = good.clone();
        shape[children_start..children_start + 2].copy_from_slice(&500u16.to_le_bytes());
        reseal(&mut shape);
        assert!(matches!(decode(&shape), Err(LibraryFileError::Rules(RuleError::InvalidRule { .. }))));

        // Header fields, resealed: λ, m, shape count, pattern tag, a triplet.
        let cases: [(usize, &[u8], &str); 6] = [
            (12, &8u32.to_le_bytes(), "bad header field λ = 8"),
            (16, &5u32.to_le_bytes(), "bad header field m = 5"),
            (20, &78u32.to_le_bytes(), "bad header field shape count = 78"),
            (24, &[0; 12], "the header says the regular pattern but the stored triplets are the standard"),
            (24, &[9], "bad header field pattern = 9"),
            (FIXED_HEADER, &[0xff, 0xff], "invalid modifier pattern"),
        ];
        for (at, patch, needle) in cases {
            let mut b = good.clone();
            b[at..at + patch.len()].copy_from_slice(patch);
            reseal(&mut b);
            let e = decode(&b).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
        // An absent option with nonzero bytes is refused (canonical encoding).
        let lib_plain = RuleLibrary::generate(
            &hextiles(Subdivision::new(2).unwrap()),
            RuleParams { ranks: None, ..quick(1, 1) },
        )
        .unwrap();
        let mut b = encode(&lib_plain);
        let ranks_at = FIXED_HEADER + TRIPLET_BYTES * 7 + 40 + 17;
        assert_eq!(b[ranks_at], 0);
        b[ranks_at + 5] = 1;
        reseal(&mut b);
        assert!(decode(&b).unwrap_err().to_string().contains("absent ranks"));
    }

    /// Every single-byte change, at every offset, with the checksum left alone or
    /// recomputed: never a panic; without a recomputed checksum always an error; with one,
    /// either an error or a library whose encoding is exactly the changed bytes (nothing is
    /// silently lost).
    #[test]
    fn single_byte_changes_never_panic() {
        let lib = small_library();
        let good = encode(lib);
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let (mut accepted, mut refused) = (0, 0);
        for at in 0..good.len() {
            let mut b = good.clone();
            b[at] ^= rng.random_range(1..=255u8);
            assert!(decode(&b).is_err(), "byte {at} changed, accepted");
            if at >= good.len() - CRC_BYTES {
                continue; // resealing would restore the original
            }
            reseal(&mut b);
            match decode(&b) {
                Ok(other) => {
                    assert_eq!(encode(&other), b, "byte {at}");
                    assert_ne!(&other, lib, "byte {at}");
                    accepted += 1;
                }
                Err(_) => refused += 1,
            }
        }
        // Only parameter bytes can change without breaking the library (at most the 75 of
        // the params block), so nearly every change is refused.
        assert!(accepted <= PARAMS_BYTES, "{refused} refused, {accepted} accepted");
        assert!(refused > good.len() * 9 / 10, "{refused} refused, {accepted} accepted");
    }
}
