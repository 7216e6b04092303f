//! Tests of the sampler: counts, zero and step densities, thresholds against density error,
//! continuity, determinism, numerical stress.

use std::path::Path;
use std::time::Instant;

use super::*;
use crate::density::{DensityMapping, ImageDensity, ImageLimits, Procedural};
use crate::sampling::CentroidOffsets;
use crate::tiling::{LibraryKey, library};

fn default_library() -> &'static RuleLibrary {
    library(LibraryKey::default()).unwrap()
}

fn image(name: &str) -> ImageDensity {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../resources/images").join(name);
    ImageDensity::load(&path, &DensityMapping::default(), ImageLimits::default()).unwrap()
}

#[test]
#[ignore = "probe: prints counts and timings"]
fn speed_probe() {
    let lib = default_library();
    let sampler = Sampler::new(lib).unwrap();
    let offsets = CentroidOffsets::new(lib);
    let small = image("camera.png");
    let side = std::env::var("PROBE_SIDE").ok().and_then(|s| s.parse().ok()).unwrap_or(512);
    let cam = ImageDensity::from_fn(side, side, |p| small.value(p)).unwrap();
    for threshold in [Threshold::ParentMean, Threshold::ChildPoint] {
        let mut buffers = SampleBuffers::default();
        let reps: usize = std::env::var("PROBE_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
        for n in [10_000usize, 100_000].into_iter().chain(std::iter::repeat_n(1_000_000, reps)) {
            let t = Instant::now();
            let r = sampler
                .sample_into(&cam, &offsets, &Request { threshold, ..Request::count(n) }, &mut buffers)
                .unwrap();
            let dt = t.elapsed().as_secs_f64();
            let r = Sampling { samples: buffers.samples.clone(), summary: r };
            println!(
                "{threshold:?} n={n} got={} ({:+.3}%) {:.1} ms {:.2e} pts/s {:?}",
                r.samples.len(),
                100.0 * (r.samples.len() as f64 / n as f64 - 1.0),
                dt * 1e3,
                r.samples.len() as f64 / dt,
                r.summary.stats
            );
        }
    }
    let _ = Procedural::Constant(1.0);
}
