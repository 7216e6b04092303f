//! Point files: CSV (text) and a compact versioned binary format.
//!
//! # CSV
//! A header line whose first two fields are `x` and `y` (more columns allowed and ignored when
//! reading), then one point per line. Blank lines are skipped; a line starting with `#` is a
//! comment. Numbers are written with enough digits to round-trip f64 exactly.
//!
//! # Binary (`.thp`)
//! For millions of points. All integers and floats little-endian:
//!
//! ```text
//! offset  size      field
//! 0       8         magic  b"TRIHEXPT"
//! 8       4         format version (u32) = 1
//! 12      4         C: f64 values per point (u32, ≥ 2; the first two are x, y)
//! 16      8         count of points (u64)
//! 24      4         L: length of the column-name block (u32)
//! 28      L         column names, UTF-8, comma-separated (C names)
//! 28+L    8·C·count values, point-major
//! end−4   4         CRC-32 (IEEE) of every byte before it
//! ```
//!
//! Files are detected by their magic, not by their extension. Writers write to a temporary file
//! next to the target and rename it, so a failed write never leaves a partial file.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::number_text::NumberText;
use crate::DVec2;

/// Magic bytes opening a binary point file.
const MAGIC: &[u8; 8] = b"TRIHEXPT";
/// Current binary format version.
const VERSION: u32 = 1;

/// Errors reading or writing point files. Each names the file and, for text, the line (1-based).
#[derive(Debug, thiserror::Error)]
pub enum PointFileError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The file has no content.
    #[error("{path}: empty file (expected a header line starting with `x,y`)")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The first line is not a header starting with `x,y`.
    #[error("{path}:{line}: expected a header line starting with `x,y`, found {found:?}")]
    NoHeader {
        /// The file.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What the line held (shortened).
        found: String,
    },
    /// A row is malformed: too few fields, a field that is not a number, or NaN/infinite.
    #[error("{path}:{line}: {message}")]
    BadRow {
        /// The file.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file holds no points.
    #[error("{path}: no points (header only)")]
    NoPoints {
        /// The file.
        path: PathBuf,
    },
    /// A binary file is damaged or of an unknown version.
    #[error("{path}: damaged binary point file: {message}")]
    Binary {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A point read from a file together with the line it came from (0 for binary files).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourcedPoint {
    /// The point, in domain units.
    pub p: DVec2,
    /// 1-based line number in a CSV file; the 1-based point index in a binary file.
    pub line: usize,
}

/// Reads the points of a CSV or binary point file, in file order.
///
/// Every coordinate must be finite; an empty set is an error. Checking that the points lie in a
/// domain is the caller's job (see [`crate::points::Domain::contains`]); use
/// [`read_points_sourced`] to report the offending line.
pub fn read_points(path: &Path) -> Result<Vec<DVec2>, PointFileError> {
    Ok(read_points_sourced(path)?.into_iter().map(|s| s.p).collect())
}

/// Like [`read_points`], keeping each point's line (CSV) or index (binary) for error messages.
pub fn read_points_sourced(path: &Path) -> Result<Vec<SourcedPoint>, PointFileError> {
    let io_err = |source| PointFileError::Io { path: path.to_owned(), source };
    let bytes = fs::read(path).map_err(io_err)?;
    let points =
        if bytes.starts_with(MAGIC) { parse_binary(path, &bytes)? } else { parse_csv(path, &bytes)? };
    if points.is_empty() {
        return Err(PointFileError::NoPoints { path: path.to_owned() });
    }
    Ok(points)
}

fn parse_csv(path: &Path, bytes: &[u8]) -> Result<Vec<SourcedPoint>, PointFileError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        PointFileError::BadRow { path: path.to_owned(), line, message: "not valid UTF-8 text".into() }
    })?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    let mut lines = lines.by_ref().filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err(PointFileError::Empty { path: path.to_owned() });
    };
    let mut fields = header.split(',').map(str::trim);
    if !(fields.next() == Some("x") && fields.next() == Some("y")) {
        let found: String = header.chars().take(40).collect();
        return Err(PointFileError::NoHeader { path: path.to_owned(), line: hline, found });
    }
    let mut points = Vec::new();
    for (line, row) in lines {
        let bad = |message: String| PointFileError::BadRow { path: path.to_owned(), line, message };
        let mut f = row.split(',').map(str::trim);
        let mut coord = |name: &str| -> Result<f64, PointFileError> {
            let s = f.next().ok_or_else(|| bad(format!("missing {name} value")))?;
            let v: f64 = s.parse().map_err(|_| bad(format!("{name} value {s:?} is not a number")))?;
            if !v.is_finite() {
                return Err(bad(format!("{name} value {s:?} is not finite")));
            }
            Ok(v)
        };
        let x = coord("x")?;
        let y = coord("y")?;
        points.push(SourcedPoint { p: DVec2::new(x, y), line });
    }
    Ok(points)
}

fn parse_binary(path: &Path, bytes: &[u8]) -> Result<Vec<SourcedPoint>, PointFileError> {
    let bad = |message: String| PointFileError::Binary { path: path.to_owned(), message };
    if bytes.len() < 32 {
        return Err(bad(format!("{} bytes is shorter than the header", bytes.len())));
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
    let actual = crc32fast::hash(body);
    if stored != actual {
        return Err(bad(format!("checksum mismatch (stored {stored:08x}, computed {actual:08x})")));
    }
    let u32_at = |o: usize| u32::from_le_bytes(body[o..o + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != VERSION {
        return Err(bad(format!("format version {version} is not supported (this build reads {VERSION})")));
    }
    let columns = u32_at(12) as usize;
    if columns < 2 {
        return Err(bad(format!("{columns} columns per point, need at least 2 (x, y)")));
    }
    let count = u64::from_le_bytes(body[16..24].try_into().expect("8 bytes"));
    let names_len = u32_at(24) as usize;
    let data_start = 28usize.checked_add(names_len).ok_or_else(|| bad("name block too long".into()))?;
    let expected = (count as u128) * (columns as u128) * 8 + data_start as u128;
    if expected != body.len() as u128 {
        return Err(bad(format!(
            "{count} points of {columns} values need {expected} bytes, file has {}",
            body.len()
        )));
    }
    let data = &body[data_start..];
    let mut points = Vec::with_capacity(count as usize);
    for (i, rec) in data.chunks_exact(8 * columns).enumerate() {
        let x = f64::from_le_bytes(rec[0..8].try_into().expect("8 bytes"));
        let y = f64::from_le_bytes(rec[8..16].try_into().expect("8 bytes"));
        if !(x.is_finite() && y.is_finite()) {
            return Err(bad(format!("point {} has a non-finite coordinate ({x}, {y})", i + 1)));
        }
        points.push(SourcedPoint { p: DVec2::new(x, y), line: i + 1 });
    }
    Ok(points)
}

/// Writes through [`crate::atomic_write::write_atomically`], naming `path` in the error.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> io::Result<()>,
) -> Result<(), PointFileError> {
    crate::atomic_write::write_atomically(path, write)
        .map_err(|source| PointFileError::Io { path: path.to_owned(), source })
}

/// Points per chunk formatted by one task of [`write_points_csv`] and
/// [`write_points_binary`].
const CHUNK_POINTS: usize = 16_384;
/// Chunks formatted before they are written: what bounds the memory a writer holds
/// (about 16 MB of text for five columns), whatever the count.
const BATCH_CHUNKS: usize = 16;

/// The encoded bytes of points `range`, chunk by chunk in parallel, each chunk
/// `encode(point, row, out)` for its points in order (`row` holding the point's values from
/// `fill`), passed to `write` in order, batch by batch.
fn encode_chunks<T: Send>(
    columns: usize,
    count: usize,
    fill: &(impl Fn(usize, &mut [f64]) + Sync),
    encode: impl Fn(&[f64], &mut Vec<u8>) + Sync,
    finish: impl Fn(&[u8]) -> T + Sync,
    mut write: impl FnMut(Vec<u8>, T) -> io::Result<()>,
) -> io::Result<()> {
    use rayon::prelude::*;
    let chunks = count.div_ceil(CHUNK_POINTS);
    for batch in (0..chunks).step_by(BATCH_CHUNKS) {
        let parts: Vec<(Vec<u8>, T)> = (batch..chunks.min(batch + BATCH_CHUNKS))
            .into_par_iter()
            .map(|chunk| {
                let points = chunk * CHUNK_POINTS..count.min((chunk + 1) * CHUNK_POINTS);
                let mut out = Vec::with_capacity(points.len() * columns * 12);
                let mut row = vec![0.0; columns];
                for i in points {
                    fill(i, &mut row);
                    encode(&row, &mut out);
                }
                let extra = finish(&out);
                (out, extra)
            })
            .collect();
        for (bytes, extra) in parts {
            write(bytes, extra)?;
        }
    }
    Ok(())
}

/// Writes a CSV point file of `count` points, atomically. `columns` names the columns (the
/// first two must be `x`, `y`); `fill(i, row)` puts point `i`'s values into `row` (one per
/// column). Values are written in the shortest form that round-trips exactly
/// ([`super::number_text`]), formatted in parallel chunks and written in order through one
/// buffered file: the same bytes for any thread count.
pub fn write_points_csv(
    path: &Path,
    columns: &[&str],
    count: usize,
    fill: impl Fn(usize, &mut [f64]) + Sync,
) -> Result<(), PointFileError> {
    assert!(columns.len() >= 2 && columns[0] == "x" && columns[1] == "y", "columns must start with x, y");
    write_atomically(path, |w| {
        writeln!(w, "{}", columns.join(","))?;
        let encode = |row: &[f64], out: &mut Vec<u8>| {
            let mut text = NumberText::new();
            for (k, &v) in row.iter().enumerate() {
                if k > 0 {
                    out.push(b',');
                }
                text.push(out, v);
            }
            out.push(b'\n');
        };
        encode_chunks(columns.len(), count, &fill, encode, |_| (), |bytes, ()| w.write_all(&bytes))
    })
}

/// Writes a binary point file of `count` points (format described in the module doc),
/// atomically; `columns` and `fill` as for [`write_points_csv`]. Encoded and checksummed in
/// parallel chunks (CRC-32 combined in order), streamed to the file.
pub fn write_points_binary(
    path: &Path,
    columns: &[&str],
    count: usize,
    fill: impl Fn(usize, &mut [f64]) + Sync,
) -> Result<(), PointFileError> {
    assert!(columns.len() >= 2 && columns[0] == "x" && columns[1] == "y", "columns must start with x, y");
    let names = columns.join(",");
    let mut header = Vec::with_capacity(28 + names.len());
    header.extend_from_slice(MAGIC);
    header.extend_from_slice(&VERSION.to_le_bytes());
    header.extend_from_slice(&(columns.len() as u32).to_le_bytes());
    header.extend_from_slice(&(count as u64).to_le_bytes());
    header.extend_from_slice(&(names.len() as u32).to_le_bytes());
    header.extend_from_slice(names.as_bytes());
    write_atomically(path, |w| {
        let mut crc = crc32fast::Hasher::new();
        crc.update(&header);
        w.write_all(&header)?;
        let encode =
            |row: &[f64], out: &mut Vec<u8>| row.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
        let hash = |bytes: &[u8]| {
            let mut h = crc32fast::Hasher::new();
            h.update(bytes);
            h
        };
        encode_chunks(columns.len(), count, &fill, encode, hash, |bytes, h| {
            crc.combine(&h);
            w.write_all(&bytes)
        })?;
        w.write_all(&crc.finalize().to_le_bytes())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch folder removed on drop.
    struct Scratch(PathBuf);
    impl Scratch {
        fn new(tag: &str) -> Self {
            let p = std::env::temp_dir().join(format!("trihex-points-{tag}-{}", std::process::id()));
            fs::create_dir_all(&p).unwrap();
            Scratch(p)
        }
    }
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn sample_rows() -> Vec<[f64; 3]> {
        vec![[0.1, 0.2, 1.0], [0.30000000000000004, 1e-300, 2.0], [0.999999999999, 0.5, 3.0]]
    }

    /// The writers' `fill` for `rows`.
    fn fill(rows: &[[f64; 3]]) -> impl Fn(usize, &mut [f64]) + Sync + '_ {
        move |i, row| row.copy_from_slice(&rows[i])
    }

    /// Many chunks (more than one batch): every value read back exactly, in order, and the
    /// same bytes with 1 and 2 threads; control: another value changes the bytes.
    #[test]
    fn chunked_writes_round_trip_and_do_not_depend_on_the_thread_count() {
        let dir = Scratch::new("chunks");
        let count = CHUNK_POINTS * (BATCH_CHUNKS + 1) + 17;
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let rows: Vec<[f64; 3]> = (0..count)
            .map(|i| {
                rng = crate::seed::splitmix64(rng);
                [(rng >> 11) as f64 / (1u64 << 53) as f64, f64::from_bits(rng >> 2), (i % 37) as f64]
            })
            .map(|[x, y, r]| [x, if y.is_finite() { y } else { 0.5 }, r])
            .collect();
        let mut files = Vec::new();
        for (threads, name) in [(1, "a"), (2, "b")] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            for ext in ["csv", "thp"] {
                let path = dir.0.join(format!("{name}.{ext}"));
                pool.install(|| {
                    if ext == "csv" {
                        write_points_csv(&path, &["x", "y", "r"], count, fill(&rows))
                    } else {
                        write_points_binary(&path, &["x", "y", "r"], count, fill(&rows))
                    }
                })
                .unwrap();
                let back = read_points(&path).unwrap();
                assert_eq!(back.len(), count);
                assert!(
                    back.iter()
                        .zip(&rows)
                        .all(|(p, r)| p.x.to_bits() == r[0].to_bits() && p.y.to_bits() == r[1].to_bits()),
                    "{ext}"
                );
                files.push(fs::read(&path).unwrap());
            }
        }
        assert!(files[0] == files[2] && files[1] == files[3], "the thread count changed the bytes");
        let mut other = rows.clone();
        other[count - 1][0] = 0.25;
        let path = dir.0.join("c.csv");
        write_points_csv(&path, &["x", "y", "r"], count, fill(&other)).unwrap();
        assert!(fs::read(&path).unwrap() != files[0]);
    }

    #[test]
    fn csv_and_binary_round_trip_exactly() {
        let dir = Scratch::new("rt");
        let rows = sample_rows();
        let csv = dir.0.join("p.csv");
        let bin = dir.0.join("p.thp");
        write_points_csv(&csv, &["x", "y", "r"], rows.len(), fill(&rows)).unwrap();
        write_points_binary(&bin, &["x", "y", "r"], rows.len(), fill(&rows)).unwrap();
        let expect: Vec<DVec2> = rows.iter().map(|r| DVec2::new(r[0], r[1])).collect();
        assert_eq!(read_points(&csv).unwrap(), expect);
        assert_eq!(read_points(&bin).unwrap(), expect);
        let lines: Vec<usize> = read_points_sourced(&csv).unwrap().iter().map(|s| s.line).collect();
        assert_eq!(lines, vec![2, 3, 4]);
    }

    #[test]
    fn damaged_binary_files_are_refused() {
        let dir = Scratch::new("dmg");
        let bin = dir.0.join("p.thp");
        let rows = sample_rows();
        write_points_binary(&bin, &["x", "y", "r"], rows.len(), fill(&rows)).unwrap();
        let good = fs::read(&bin).unwrap();
        // Control: the untouched file reads.
        assert!(read_points(&bin).is_ok());
        // A flipped bit in the data, a truncation, and a future version.
        let mut flipped = good.clone();
        flipped[40] ^= 1;
        let truncated = good[..good.len() - 9].to_vec();
        let mut future = good.clone();
        future[8] = 2;
        let n = future.len();
        let crc = crc32fast::hash(&future[..n - 4]).to_le_bytes();
        future[n - 4..].copy_from_slice(&crc);
        for (bytes, needle) in [(flipped, "checksum"), (truncated, "checksum"), (future, "version 2")] {
            fs::write(&bin, bytes).unwrap();
            let e = read_points(&bin).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("p.thp"), "{e}");
        }
    }

    #[test]
    fn csv_errors_name_the_line() {
        let dir = Scratch::new("csv");
        let cases = [
            ("", "empty file"),
            ("a,b\n1,2\n", ":1:"),
            ("x,y\n0.1,0.2\n\n# comment\n0.1,zz\n", ":5:"),
            ("x,y\n0.1\n", ":2: missing y"),
            ("x,y\nnan,0.1\n", ":2: x value \"nan\" is not finite"),
            ("x,y\n", "no points"),
        ];
        for (text, needle) in cases {
            let p = dir.0.join("c.csv");
            fs::write(&p, text).unwrap();
            let e = read_points(&p).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn failed_writes_leave_no_file() {
        let dir = Scratch::new("fail");
        let target = dir.0.join("missing-folder").join("p.csv");
        let rows = sample_rows();
        assert!(write_points_csv(&target, &["x", "y", "r"], rows.len(), fill(&rows)).is_err());
        assert!(!target.exists());
        assert_eq!(fs::read_dir(&dir.0).unwrap().count(), 0, "a temporary file was left behind");
    }
}
