//! Wall-clock timing for `trihex bench`: medians of repeated runs inside a rayon pool of a
//! given size, after one untimed warm-up run (so buffers are allocated and pages faulted in).

use std::time::Instant;

use anyhow::{Context, Result};

/// The median wall time of a repeated run and what the run produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Median wall time of one run, in milliseconds.
    pub median_ms: f64,
    /// Points the last run produced (the same every run for the seeded methods measured).
    pub points: usize,
}

impl Timing {
    /// Throughput in points per second (0 for a run too short to time).
    pub fn points_per_second(&self) -> f64 {
        if self.median_ms > 0.0 { self.points as f64 / (self.median_ms * 1e-3) } else { 0.0 }
    }
}

/// The number of threads "all threads" means here: [`std::thread::available_parallelism`]
/// (1 if it cannot be determined).
pub fn all_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The 1-minute load average (Linux `/proc/loadavg`; `None` elsewhere): above the CPU count,
/// other processes competed for the CPUs and the all-threads times are unreliable.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

/// Runs `run` once untimed, then `reps` ≥ 1 times timed, all inside a fresh rayon pool of
/// `threads` threads. Returns the median wall time in milliseconds and the last run's
/// output; the previous output is dropped before each timed run starts, so freeing it is
/// not timed.
pub fn time_in_pool<T, F>(threads: usize, reps: usize, mut run: F) -> Result<(f64, T)>
where
    T: Send,
    F: FnMut() -> Result<T> + Send,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .with_context(|| format!("cannot start a pool of {threads} thread(s)"))?;
    pool.install(|| {
        let mut last = run()?;
        let mut ms = Vec::with_capacity(reps);
        for _ in 0..reps.max(1) {
            drop(last);
            let start = Instant::now();
            let out = run()?;
            ms.push(start.elapsed().as_secs_f64() * 1e3);
            last = out;
        }
        Ok((median(&mut ms), last))
    })
}

/// The median of `values` (the mean of the middle two for an even count; NaN if empty).
pub fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let mid = values.len() / 2;
    if values.len() % 2 == 1 { values[mid] } else { 0.5 * (values[mid - 1] + values[mid]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn runs_warm_up_plus_reps_in_a_pool_of_the_given_size() {
        let mut calls = 0;
        let (ms, last) = time_in_pool(1, 3, || {
            calls += 1;
            assert_eq!(rayon::current_num_threads(), 1);
            Ok(calls)
        })
        .unwrap();
        assert_eq!(calls, 4);
        assert_eq!(last, 4);
        assert!(ms >= 0.0);
    }
}
