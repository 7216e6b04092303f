//! Spectrum benchmarks (METRICS.md §1, §5): the exact periodogram, the NUFFT fast path and the
//! largest peak amplitude at realistic sizes, fixed seeds, plus a comparison group of the three
//! periodogram evaluations (naive reference, exact, fast) on one small set in the same run.
//!
//! ```text
//! cargo bench -p trihex-tests --bench spectrum                       # all threads
//! RAYON_NUM_THREADS=1 cargo bench -p trihex-tests --bench spectrum   # one thread
//! cargo bench -p trihex-tests --bench spectrum -- fast/1000000       # one case
//! TRIHEX_BENCH_SKIP_LARGE=1 cargo bench -p trihex-tests --bench spectrum  # without N = 10⁶
//! ```
//!
//! The N = 10⁶ fast case takes ≈ 1.5 s per run (≈ 25 s with warm-up and 10 samples).

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use trihex::DVec2;
use trihex::spectrum::{Method, max_peak_amplitude, periodogram, periodogram_naive};

/// `n` uniform points on the unit square from a fixed seed.
fn white(n: usize, seed: u64) -> Vec<DVec2> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n).map(|_| DVec2::new(rng.random(), rng.random())).collect()
}

/// ceil(c·√n): the frequency radius of the benchmarks (METRICS.md §1: 5√N exact, ≥ 2.5√N).
fn radius(c: f64, n: usize) -> usize {
    (c * (n as f64).sqrt()).ceil() as usize
}

fn exact(c: &mut Criterion) {
    let mut g = c.benchmark_group("periodogram_exact");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for n in [1024, 4096] {
        let pts = white(n, 1);
        let kmax = radius(5.0, n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new(format!("kmax{kmax}"), n), &pts, |b, pts| {
            b.iter(|| periodogram(&[black_box(pts)], kmax, Method::Exact))
        });
    }
    g.finish();
}

fn fast(c: &mut Criterion) {
    let mut g = c.benchmark_group("periodogram_fast");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    let large = std::env::var_os("TRIHEX_BENCH_SKIP_LARGE").is_none();
    for n in [65_536, 1_000_000] {
        if n > 65_536 && !large {
            continue;
        }
        let pts = white(n, 2);
        let kmax = radius(2.5, n);
        g.throughput(Throughput::Elements(n as u64));
        if n > 65_536 {
            g.measurement_time(Duration::from_secs(20));
        }
        g.bench_with_input(BenchmarkId::new(format!("kmax{kmax}"), n), &pts, |b, pts| {
            b.iter(|| periodogram(&[black_box(pts)], kmax, Method::Fast))
        });
    }
    g.finish();
}

fn peak(c: &mut Criterion) {
    let mut g = c.benchmark_group("peak_amplitude");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    let n = 16_384;
    let sets: Vec<Vec<DVec2>> = (0..5).map(|r| white(n, 10 + r)).collect();
    let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
    let k_hi = 3.0 * (n as f64).sqrt();
    g.throughput(Throughput::Elements((5 * n) as u64));
    g.bench_function(BenchmarkId::new("5x", n), |b| {
        b.iter(|| max_peak_amplitude(black_box(&refs), 3.0, k_hi))
    });
    g.finish();
}

/// Baselines in the same run: the naive direct sum against the exact and fast paths on one
/// small set (N = 256, kmax = 40 = 2.5√N).
fn comparison(c: &mut Criterion) {
    let mut g = c.benchmark_group("periodogram_compare_n256_kmax40");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    let pts = white(256, 3);
    g.bench_function("naive", |b| b.iter(|| periodogram_naive(&[black_box(&pts)], 40)));
    g.bench_function("exact", |b| b.iter(|| periodogram(&[black_box(&pts)], 40, Method::Exact)));
    g.bench_function("fast", |b| b.iter(|| periodogram(&[black_box(&pts)], 40, Method::Fast)));
    g.finish();
}

criterion_group!(benches, comparison, exact, fast, peak);
criterion_main!(benches);
