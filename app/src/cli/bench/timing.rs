//! Wall-clock timing for `trihex bench`: the thread pools measured with, single timed runs,
//! medians, and the machine's load (the bench's own noise indicator).

use std::time::Instant;

use anyhow::{Context, Result};

/// The median wall time of a repeated run and what the run produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Median wall time of one run, in milliseconds.
    pub median_ms: f64,
    /// Points a run produced (the same every run: the methods measured are seeded).
    pub points: usize,
}

impl Timing {
    /// Throughput in points per second (0 for a run too short to time).
    pub fn points_per_second(&self) -> f64 {
        if self.median_ms > 0.0 { self.points as f64 / (self.median_ms * 1e-3) } else { 0.0 }
    }
}

/// A rayon pool and its size.
pub struct Pool {
    /// Number of threads.
    pub threads: usize,
    /// The pool.
    pub pool: rayon::ThreadPool,
}

/// The pools every measurement runs in: 1 thread, and all threads
/// ([`std::thread::available_parallelism`]) when that is more than 1.
pub fn pools() -> Result<Vec<Pool>> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let sizes = if all > 1 { vec![1, all] } else { vec![1] };
    sizes
        .into_iter()
        .map(|threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .with_context(|| format!("cannot start a pool of {threads} thread(s)"))?;
            Ok(Pool { threads, pool })
        })
        .collect()
}

/// Runs `run` once; its wall time in milliseconds and its output.
pub fn timed<T>(run: impl FnOnce() -> Result<T>) -> Result<(f64, T)> {
    let start = Instant::now();
    let out = run()?;
    Ok((start.elapsed().as_secs_f64() * 1e3, out))
}

/// The median of `values` (the mean of the middle two for an even count; NaN if empty).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let mid = v.len() / 2;
    if v.len() % 2 == 1 { v[mid] } else { 0.5 * (v[mid - 1] + v[mid]) }
}

/// The 1-minute load average (Linux `/proc/loadavg`; `None` elsewhere). Well above 0 before
/// a run means other processes were competing for the CPUs.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn pools_start_with_one_thread() {
        let p = pools().unwrap();
        assert_eq!(p[0].threads, 1);
        assert_eq!(p[0].pool.install(rayon::current_num_threads), 1);
        assert!(p.iter().all(|p| p.pool.current_num_threads() == p.threads));
        let (ms, out) = timed(|| Ok(7)).unwrap();
        assert_eq!(out, 7);
        assert!(ms >= 0.0);
    }
}
