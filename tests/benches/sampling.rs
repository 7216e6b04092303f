//! Sampling benchmarks (METRICS.md §5, ALGORITHM.md §7): the tile sampler (λ = 37, m = 3,
//! `--lut none`) on its hot paths, fixed seed 1, realistic sizes, with the i.i.d. baseline in
//! the same group.
//!
//! - `image_2048_1e6`: camera.png upscaled to 2048² (nearest neighbour), 10⁶ points, with 1
//!   and 2 threads and both thresholds; `iid/1t` is the white-noise baseline of the same
//!   density (its alias table is built per call, as in `trihex bench`).
//! - `image_2048_1e6_lut`: the same density and N, parent-mean threshold, 1 thread, without
//!   table (`none/1t`, [`CentroidOffsets`]) and with a position-layout proxy table
//!   (`position-proxy/1t`: [`KeyDesign::Position`], 15 059 rows ≈ 20 MB, deterministic
//!   pseudo-random offsets over the stored range, as `trihex bench --lut-proxy position`). It
//!   measures the cost of reading a table (layout, size, density at moved positions), not a
//!   table's quality; the speed target is a throughput ratio ≥ 0.8.
//! - `uniform_1e6`: the constant density on the unit square, 10⁶ points, 1 and 2 threads.
//! - `sparse_1e6`: a 16384² page, white except for camera.png in a top-left block covering
//!   5 % of it, against the 2048² image of the first group, both to 10⁶ points with 1 thread
//!   (target: sparse ≤ 2× dense).
//!
//! The thread count is rayon's global pool, fixed per process (and this crate does not
//! depend on rayon to build pools of its own): `main` runs the benchmarks twice as child
//! processes of itself, with `RAYON_NUM_THREADS` = 1 and 2, and the benchmark ids carry it
//! (`…/1t`, `…/2t`). The baseline and the sparse case run in the 1-thread child only.
//!
//! ```text
//! cargo bench -p trihex-tests --bench sampling                    # ≈ 1–2 min
//! cargo bench -p trihex-tests --bench sampling -- uniform_1e6     # one group
//! TRIHEX_BENCH_SKIP_LARGE=1 cargo bench -p trihex-tests --bench sampling  # without 16384²
//! ```
//!
//! Throughput is in points produced (about N). Building the 16384² density takes a few
//! seconds and ≈ 3 GiB; it is not part of any measurement (see `trihex bench` for build
//! times).

use std::hint::black_box;
use std::time::Duration;

use std::process::{Command, ExitCode};

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, Throughput};
use trihex::DVec2;
use trihex::baseline::density_iid;
use trihex::density::{Density, DensityGrid, DensityMapping, ImageDensity, ImageLimits, Procedural};
use trihex::lut::bake::initial_offsets;
use trihex::lut::table::{entries_per_row, entry, quantum};
use trihex::lut::{KeyDesign, LutMeta, OffsetLut};
use trihex::sampling::{CentroidOffsets, OffsetTable, Request, SampleBuffers, Sampler, Threshold};
use trihex::seed::splitmix64;
use trihex::tiling::{LibraryKey, library};

/// Points requested in every case.
const N: usize = 1_000_000;
/// Side of the upscaled image, pixels.
const DENSE_SIDE: usize = 2048;
/// Side of the sparse page, pixels.
const SPARSE_SIDE: usize = 16_384;
/// Fraction of the sparse page the image covers.
const SPARSE_FRACTION: f64 = 0.05;

/// camera.png (512², darkness) with the default mapping.
fn camera() -> ImageDensity {
    let path = trihex_tests::workspace_root().join("resources/images/camera.png");
    ImageDensity::load(&path, &DensityMapping::default(), ImageLimits::default()).expect("camera.png")
}

/// `src` (a square image on the unit square) resampled to `side`² by nearest neighbour.
fn upscaled(src: &ImageDensity, side: usize) -> ImageDensity {
    ImageDensity::from_fn(side, side, |p| src.value(p)).expect("upscaled image")
}

/// A `side`² page that is 0 except for `src` in the top-left block of `fraction` of its area.
fn sparse(src: &ImageDensity, side: usize, fraction: f64) -> ImageDensity {
    let f = fraction.sqrt();
    ImageDensity::from_fn(side, side, |p| {
        if p.x < f && p.y >= 1.0 - f { src.value(DVec2::new(p.x / f, (p.y - (1.0 - f)) / f)) } else { 0.0 }
    })
    .expect("sparse page")
}

/// Set in the child processes of `main`.
const CHILD: &str = "TRIHEX_BENCH_SAMPLING_CHILD";
/// The thread counts the children run with.
const THREADS: [usize; 2] = [1, 2];

/// Threads of this process's rayon pool, as `main` set them for the child (1 if unset).
fn threads() -> usize {
    std::env::var("RAYON_NUM_THREADS").ok().and_then(|t| t.parse().ok()).unwrap_or(1)
}

/// The tile sampler, its offset table and reused buffers.
struct Tile {
    sampler: Sampler<'static>,
    offsets: CentroidOffsets,
    buffers: SampleBuffers,
}

impl Tile {
    fn new() -> Tile {
        let lib = library(LibraryKey::default()).expect("rule library");
        Tile {
            sampler: Sampler::new(lib).expect("sampler"),
            offsets: CentroidOffsets::new(lib),
            buffers: SampleBuffers::default(),
        }
    }

    /// Samples `density` to [`N`] points with `threshold`; returns the count.
    fn run<D: Density + ?Sized>(&mut self, density: &D, threshold: Threshold) -> usize {
        let request = Request { threshold, ..Request::count(N) };
        self.sampler
            .sample_into(black_box(density), &self.offsets, &request, &mut self.buffers)
            .expect("sampling");
        self.buffers.samples.len()
    }

    /// As [`Tile::run`] with the offset table `offsets`.
    fn run_with<D: Density + ?Sized, O: OffsetTable>(
        &mut self,
        density: &D,
        offsets: &O,
        threshold: Threshold,
    ) -> usize {
        let request = Request { threshold, ..Request::count(N) };
        self.sampler.sample_into(black_box(density), offsets, &request, &mut self.buffers).expect("sampling");
        self.buffers.samples.len()
    }

    /// Adds the benchmark `name/<threads>t` of sampling `density`, throughput in the points
    /// one run produces.
    fn bench<D: Density + ?Sized>(
        &mut self,
        g: &mut BenchmarkGroup<'_, WallTime>,
        name: &str,
        density: &D,
        threshold: Threshold,
    ) {
        let points = self.run(density, threshold);
        g.throughput(Throughput::Elements(points as u64));
        g.bench_function(BenchmarkId::new(name, format!("{}t", threads())), |b| {
            b.iter(|| self.run(density, threshold))
        });
    }
}

fn settings(g: &mut BenchmarkGroup<'_, WallTime>) {
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5));
}

fn image(c: &mut Criterion) {
    let dense = upscaled(&camera(), DENSE_SIDE);
    let mut tile = Tile::new();
    let mut g = c.benchmark_group("image_2048_1e6");
    settings(&mut g);
    tile.bench(&mut g, "trihex-childpoint", &dense, Threshold::ChildPoint);
    if threads() == 1 {
        tile.bench(&mut g, "trihex-parentmean", &dense, Threshold::ParentMean);
        let values = dense.mip().base().iter().map(|&v| f64::from(v)).collect();
        let grid = DensityGrid::new(DENSE_SIDE, DENSE_SIDE, values).expect("grid");
        g.throughput(Throughput::Elements(N as u64));
        g.bench_function(BenchmarkId::new("iid", "1t"), |b| {
            b.iter(|| density_iid(black_box(&grid), N, 1).expect("iid").len())
        });
    }
    g.finish();
    if threads() == 1 {
        with_table(c, &mut tile, &dense);
    }
}

/// The `image_2048_1e6_lut` group on `dense`: parent-mean without table and with the
/// position-layout proxy, 1 thread.
fn with_table(c: &mut Criterion, tile: &mut Tile, dense: &ImageDensity) {
    let lib = library(LibraryKey::default()).expect("rule library");
    let proxy = proxy_table(lib, KeyDesign::Position);
    let centroids = CentroidOffsets::new(lib);
    let mut g = c.benchmark_group("image_2048_1e6_lut");
    settings(&mut g);
    let points = tile.run_with(dense, &centroids, Threshold::ParentMean);
    g.throughput(Throughput::Elements(points as u64));
    g.bench_function(BenchmarkId::new("none", "1t"), |b| {
        b.iter(|| tile.run_with(dense, &centroids, Threshold::ParentMean))
    });
    let points = tile.run_with(dense, &proxy, Threshold::ParentMean);
    g.throughput(Throughput::Elements(points as u64));
    g.bench_function(BenchmarkId::new("position-proxy", "1t"), |b| {
        b.iter(|| tile.run_with(dense, &proxy, Threshold::ParentMean))
    });
    g.finish();
}

/// A table of `design` whose every stored offset is its start moved by a pseudo-random whole
/// number of fixed-point steps in −100 … 100 per axis (deterministic; the proxy of `trihex
/// bench --lut-proxy`): the speed of a lookup does not depend on the values.
fn proxy_table(lib: &trihex::tiling::RuleLibrary, design: KeyDesign) -> OffsetLut {
    let lambda = lib.subdivision().lambda() as usize;
    let per_row = entries_per_row(lambda);
    let mut offsets = initial_offsets(lib, design);
    let rows = offsets.len() / per_row;
    let step = |bits: u64| (bits % 201) as f64 - 100.0;
    for column in 1..lambda {
        let q = quantum(lib, column);
        for row in 0..rows {
            for rank in 0..column {
                let index = row * per_row + entry(column, rank);
                let h = splitmix64(0x7472_6968_6578_4c55 ^ index as u64);
                offsets[index] += DVec2::new(step(h), step(h >> 32)) * q;
            }
        }
    }
    OffsetLut::from_offsets(lib, design, &offsets, LutMeta::default()).expect("proxy table")
}

fn uniform(c: &mut Criterion) {
    let density = Procedural::Constant(1.0);
    let mut tile = Tile::new();
    let mut g = c.benchmark_group("uniform_1e6");
    settings(&mut g);
    tile.bench(&mut g, "trihex-childpoint", &density, Threshold::ChildPoint);
    g.finish();
}

fn sparse_against_dense(c: &mut Criterion) {
    if threads() != 1 || std::env::var_os("TRIHEX_BENCH_SKIP_LARGE").is_some() {
        return;
    }
    let camera = camera();
    let mut tile = Tile::new();
    let mut g = c.benchmark_group("sparse_1e6");
    settings(&mut g);
    let dense = upscaled(&camera, DENSE_SIDE);
    tile.bench(&mut g, &format!("dense-{DENSE_SIDE}"), &dense, Threshold::ChildPoint);
    drop(dense);
    let page = sparse(&camera, SPARSE_SIDE, SPARSE_FRACTION);
    tile.bench(&mut g, &format!("sparse-{SPARSE_SIDE}"), &page, Threshold::ChildPoint);
    g.finish();
}

/// In the parent: runs this benchmark binary once per entry of [`THREADS`], same arguments.
/// In a child: the benchmarks.
fn main() -> ExitCode {
    if std::env::var_os(CHILD).is_some() {
        let mut c = Criterion::default().configure_from_args();
        image(&mut c);
        uniform(&mut c);
        sparse_against_dense(&mut c);
        c.final_summary();
        return ExitCode::SUCCESS;
    }
    let exe = std::env::current_exe().expect("path of this benchmark");
    for t in THREADS {
        let status = Command::new(&exe)
            .args(std::env::args_os().skip(1))
            .env(CHILD, "1")
            .env("RAYON_NUM_THREADS", t.to_string())
            .status()
            .expect("benchmark child process");
        if !status.success() {
            eprintln!("sampling benchmarks with {t} thread(s) failed: {status}");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
