//! Output benchmarks (issue "the whole job at the walk's speed"): shortest round-trip float
//! formatting, then the point-file writers end to end.
//!
//! - `float_text`: 10⁶ values as a point file holds them (sample coordinates in [0, 1), f32
//!   radii widened to f64), formatted by std's `Display`, `ryu` and `zmij` into one buffer.
//!   The point writers use the fastest ([`trihex::points::number_text`]).
//! - `points_csv` / `points_thp`: `write_points_csv` and `write_points_binary` of 10⁵ and
//!   10⁶ points of five columns (`x,y,radius,level,rank`, as `trihex sample` writes them) to
//!   a temporary folder, with the thread count of rayon's global pool.
//!
//! ```text
//! cargo bench -p trihex-tests --bench writers
//! cargo bench -p trihex-tests --bench writers -- float_text
//! ```

use std::hint::black_box;
use std::io::Write as _;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use trihex::points::number_text::NumberText;
use trihex::points::{write_points_binary, write_points_csv};
use trihex::seed::splitmix64;

/// `n` points of five columns: x, y in [0, 1), an f32 radius, a level and a rank.
fn rows(n: usize) -> Vec<[f64; 5]> {
    let mut state = 7u64;
    let mut unit = || {
        state = splitmix64(state);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|i| [unit(), unit(), f64::from((0.002 * unit()) as f32), (3 + i % 3) as f64, (i % 37) as f64])
        .collect()
}

fn float_text(c: &mut Criterion) {
    let values: Vec<f64> = rows(500_000).iter().flat_map(|r| [r[0], r[2]]).collect();
    let mut group = c.benchmark_group("float_text");
    group.throughput(Throughput::Elements(values.len() as u64));
    group.measurement_time(Duration::from_secs(4));
    let mut out = Vec::with_capacity(values.len() * 24);
    group.bench_function("std", |b| {
        b.iter(|| {
            out.clear();
            for v in &values {
                write!(out, "{v}").unwrap();
            }
            black_box(out.len())
        })
    });
    group.bench_function("ryu", |b| {
        let mut buf = ryu::Buffer::new();
        b.iter(|| {
            out.clear();
            for &v in &values {
                out.extend_from_slice(buf.format(v).as_bytes());
            }
            black_box(out.len())
        })
    });
    group.bench_function("zmij", |b| {
        let mut buf = zmij::Buffer::new();
        b.iter(|| {
            out.clear();
            for &v in &values {
                out.extend_from_slice(buf.format(v).as_bytes());
            }
            black_box(out.len())
        })
    });
    group.bench_function("number_text", |b| {
        let mut text = NumberText::new();
        b.iter(|| {
            out.clear();
            for &v in &values {
                text.push(&mut out, v);
            }
            black_box(out.len())
        })
    });
    group.finish();
}

fn writers(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temporary folder");
    let columns = ["x", "y", "radius", "level", "rank"];
    for (name, ext) in [("points_csv", "csv"), ("points_thp", "thp")] {
        let mut group = c.benchmark_group(name);
        group.sample_size(10);
        group.measurement_time(Duration::from_secs(5));
        for n in [100_000, 1_000_000] {
            let data = rows(n);
            let path = dir.path().join(format!("p.{ext}"));
            group.throughput(Throughput::Elements(n as u64));
            group.bench_with_input(BenchmarkId::from_parameter(n), &data, |b, data| {
                b.iter(|| {
                    let fill = |i: usize, row: &mut [f64]| row.copy_from_slice(&data[i]);
                    if ext == "csv" {
                        write_points_csv(&path, &columns, data.len(), fill).unwrap()
                    } else {
                        write_points_binary(&path, &columns, data.len(), fill).unwrap()
                    }
                })
            });
        }
        group.finish();
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    float_text(&mut c);
    writers(&mut c);
    c.final_summary();
}
