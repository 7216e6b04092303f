//! One background computation at a time, keyed by its inputs (the eframe/rerun pattern of
//! STYLE.md): a worker thread per job, a job id, a cancel flag, the result through a channel,
//! and `request_repaint()` from the worker when it is done.
//!
//! Invariants: at most one job is *current* (the last one started); a result is delivered only
//! if it comes from the current job (its id matches), so a stale result of a replaced job is
//! never shown; starting a job, or dropping the [`Job`], sets the previous job's cancel flag.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant};

/// The cancel flag a job's work polls between its stages.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Whether the job was replaced, cancelled or its owner dropped: the work should stop and
    /// return `None`.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    fn set(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// What [`Job::poll`] found.
#[derive(Debug)]
pub enum Polled<T> {
    /// No job is running and no new result arrived.
    Idle,
    /// The current job is running, for this long.
    Running(Duration),
    /// The current job finished with this result (delivered once).
    Done(T),
    /// The current job's thread ended without a result (it panicked): a message for the user.
    Lost(String),
}

/// The current background job computing a `T` from inputs identified by a key `K`.
#[derive(Debug)]
pub struct Job<K, T> {
    /// The key of the last job started (None: none yet).
    key: Option<K>,
    /// Id of the current job (0: none yet), increasing.
    id: u64,
    cancel: Cancel,
    receiver: Option<Receiver<(u64, T)>>,
    started: Instant,
}

impl<K: PartialEq, T: Send + 'static> Default for Job<K, T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<K: PartialEq, T: Send + 'static> Job<K, T> {
    /// No job yet.
    pub fn new() -> Self {
        Job { key: None, id: 0, cancel: Cancel::default(), receiver: None, started: Instant::now() }
    }

    /// The key of the last job started (running, done or cancelled).
    pub fn key(&self) -> Option<&K> {
        self.key.as_ref()
    }

    /// Whether the last job started had this key (it is running, done or cancelled).
    pub fn has_key(&self, key: &K) -> bool {
        self.key.as_ref() == Some(key)
    }

    /// Starts `work` on a new thread unless the last job started had the same key; cancels
    /// the previous job. `work` returns `None` when it saw the cancel flag. The worker calls
    /// `ctx.request_repaint()` when it has sent its result. Errors: the thread could not be
    /// spawned (the key is kept, so it is not retried until the key changes).
    pub fn ensure(
        &mut self,
        ctx: &egui::Context,
        key: K,
        work: impl FnOnce(&Cancel) -> Option<T> + Send + 'static,
    ) -> Result<(), String> {
        if self.has_key(&key) {
            return Ok(());
        }
        self.cancel.set();
        self.key = Some(key);
        self.id += 1;
        let id = self.id;
        let cancel = Cancel::default();
        self.cancel = cancel.clone();
        let (sender, receiver) = channel();
        self.receiver = Some(receiver);
        self.started = Instant::now();
        let ctx = ctx.clone();
        let spawned = std::thread::Builder::new().name(format!("trihex-view-job-{id}")).spawn(move || {
            if let Some(result) = work(&cancel) {
                // The receiver is gone when a newer job replaced this one: nothing to do.
                if sender.send((id, result)).is_ok() {
                    ctx.request_repaint();
                }
            }
        });
        if let Err(e) = spawned {
            self.receiver = None;
            return Err(format!("cannot start a background thread: {e}"));
        }
        Ok(())
    }

    /// Cancels the current job (its result will not be delivered). The key is kept, so the
    /// same inputs are not recomputed until they change or [`Job::forget`] is called.
    pub fn cancel(&mut self) {
        self.cancel.set();
        self.receiver = None;
    }

    /// The state of the current job; a finished job's result is returned once.
    pub fn poll(&mut self) -> Polled<T> {
        let Some(receiver) = &self.receiver else { return Polled::Idle };
        match receiver.try_recv() {
            Ok((id, result)) if id == self.id => {
                self.receiver = None;
                Polled::Done(result)
            }
            // Channels are per job, so another id cannot arrive; treat it as still running.
            Ok(_) | Err(TryRecvError::Empty) => Polled::Running(self.started.elapsed()),
            Err(TryRecvError::Disconnected) => {
                self.receiver = None;
                if self.cancel.is_cancelled() {
                    Polled::Idle
                } else {
                    Polled::Lost("the background computation stopped unexpectedly".into())
                }
            }
        }
    }
}

impl<K: PartialEq, R: Send + 'static> Job<K, Result<R, String>> {
    /// [`Job::poll`] for a job that can fail: a finished result is given to `done` and clears
    /// `error`; a failure or a lost job sets `error`. Returns how long the job has been
    /// running, while it runs.
    pub fn poll_into(&mut self, error: &mut Option<String>, done: impl FnOnce(R)) -> Option<Duration> {
        match self.poll() {
            Polled::Done(Ok(result)) => {
                *error = None;
                done(result);
                None
            }
            Polled::Done(Err(e)) | Polled::Lost(e) => {
                *error = Some(e);
                None
            }
            Polled::Running(t) => Some(t),
            Polled::Idle => None,
        }
    }
}

impl<K, T> Drop for Job<K, T> {
    fn drop(&mut self) {
        self.cancel.set();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Polls until the job is no longer running (at most ~10 s).
    fn settle<T: Send + 'static>(job: &mut Job<u32, T>) -> Polled<T> {
        for _ in 0..1000 {
            match job.poll() {
                Polled::Running(_) => std::thread::sleep(Duration::from_millis(10)),
                other => return other,
            }
        }
        Polled::Lost("timeout".into())
    }

    #[test]
    fn same_key_runs_once_and_a_new_key_replaces_the_result() {
        let ctx = egui::Context::default();
        let mut job: Job<u32, u32> = Job::new();
        job.ensure(&ctx, 1, |_| Some(10)).expect("spawn");
        assert!(matches!(settle(&mut job), Polled::Done(10)));
        // Same key: no new job, nothing more delivered.
        job.ensure(&ctx, 1, |_| Some(11)).expect("spawn");
        assert!(matches!(job.poll(), Polled::Idle));
        // A slow job replaced by a fast one: only the fast one's result arrives.
        job.ensure(&ctx, 2, |cancel| {
            while !cancel.is_cancelled() {
                std::thread::sleep(Duration::from_millis(1));
            }
            Some(20)
        })
        .expect("spawn");
        job.ensure(&ctx, 3, |_| Some(30)).expect("spawn");
        assert!(matches!(settle(&mut job), Polled::Done(30)));
    }

    #[test]
    fn a_panicking_job_is_reported_and_a_cancelled_one_is_not() {
        let ctx = egui::Context::default();
        let mut job: Job<u32, u32> = Job::new();
        job.ensure(&ctx, 1, |_| -> Option<u32> { panic!("test panic in a worker") }).expect("spawn");
        assert!(matches!(settle(&mut job), Polled::Lost(_)));
        job.ensure(&ctx, 2, |cancel| {
            while !cancel.is_cancelled() {
                std::thread::sleep(Duration::from_millis(1));
            }
            None
        })
        .expect("spawn");
        job.cancel();
        assert!(matches!(settle(&mut job), Polled::Idle));
    }
}
