//! The one background thread that samples and exports, so the UI thread never waits.
//!
//! Jobs carry increasing ids. The UI sends them and polls replies each frame; the worker wakes
//! the UI with `request_repaint()` after each reply. Sampling jobs that arrive while the worker
//! is busy are coalesced: only the newest one runs (a dragged slider does not queue a sampling
//! per frame). Cancel marks every job up to an id as cancelled: the worker checks between
//! stages, drops the result and, for an export, removes what it wrote.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use super::export::{ExportJob, run_export};
use super::pipeline::{Pipeline, SampleSpec, Stipples};

/// A job's id; later jobs have larger ids.
pub type JobId = u64;

/// Work for the worker.
pub enum Job {
    /// Sample as the spec says.
    Sample(Box<SampleSpec>),
    /// Write a file.
    Export(Box<ExportJob>),
}

/// What the worker sends back.
pub enum Reply {
    /// New stipples.
    Sampled {
        /// The job.
        id: JobId,
        /// When the UI asked (for the latency the status bar shows).
        asked: Instant,
        /// The result.
        stipples: Box<Stipples>,
    },
    /// An export finished; the text says what was written.
    Exported {
        /// The job.
        id: JobId,
        /// One line for the window.
        message: String,
    },
    /// A job failed; the previous work stays.
    Failed {
        /// The job.
        id: JobId,
        /// What failed and why, on one line.
        message: String,
    },
    /// A job was cancelled before it finished.
    Cancelled {
        /// The job.
        id: JobId,
    },
}

/// What the worker is doing, for the progress bar.
#[derive(Clone, Debug)]
pub struct Progress {
    /// The job.
    pub id: JobId,
    /// The stage, e.g. "sampling".
    pub stage: String,
    /// Fraction done in [0, 1], when known.
    pub fraction: Option<f32>,
    /// When the job started.
    pub started: Instant,
}

/// The shared cancellation mark and progress.
#[derive(Default)]
pub struct Shared {
    /// Every job with an id ≤ this is cancelled.
    cancelled_up_to: AtomicU64,
    /// The running job's progress (None when idle).
    progress: Mutex<Option<Progress>>,
}

impl Shared {
    /// Whether job `id` was cancelled.
    pub fn is_cancelled(&self, id: JobId) -> bool {
        id <= self.cancelled_up_to.load(Ordering::Acquire)
    }

    /// Sets the running job's stage and fraction.
    pub fn set_progress(&self, id: JobId, stage: &str, fraction: Option<f32>) {
        if let Ok(mut p) = self.progress.lock() {
            let started = p.as_ref().filter(|p| p.id == id).map_or_else(Instant::now, |p| p.started);
            *p = Some(Progress { id, stage: stage.to_string(), fraction, started });
        }
    }

    fn clear_progress(&self) {
        if let Ok(mut p) = self.progress.lock() {
            *p = None;
        }
    }
}

/// The UI's handle on the worker thread.
pub struct Worker {
    jobs: Option<Sender<(JobId, Instant, Job)>>,
    replies: Receiver<Reply>,
    shared: Arc<Shared>,
    next_id: JobId,
    thread: Option<JoinHandle<()>>,
}

impl Worker {
    /// Starts the thread; `wake` is called after every reply (the UI's `request_repaint`).
    pub fn start(wake: impl Fn() + Send + 'static) -> Worker {
        let (job_tx, job_rx) = mpsc::channel::<(JobId, Instant, Job)>();
        let (reply_tx, reply_rx) = mpsc::channel();
        let shared = Arc::new(Shared::default());
        let thread_shared = shared.clone();
        let thread = std::thread::Builder::new()
            .name("trihex-worker".into())
            .spawn(move || run(job_rx, reply_tx, thread_shared, wake))
            .ok();
        Worker { jobs: Some(job_tx), replies: reply_rx, shared, next_id: 1, thread }
    }

    /// Queues `job`; returns its id.
    pub fn submit(&mut self, job: Job) -> JobId {
        let id = self.next_id;
        self.next_id += 1;
        if let Some(tx) = &self.jobs {
            // A send fails only when the thread is gone; poll() then reports it.
            let _ = tx.send((id, Instant::now(), job));
        }
        id
    }

    /// Cancels every job queued or running so far.
    pub fn cancel_all(&self) {
        self.shared.cancelled_up_to.store(self.next_id - 1, Ordering::Release);
    }

    /// The replies that arrived since the last call.
    pub fn poll(&self) -> Vec<Reply> {
        self.replies.try_iter().collect()
    }

    /// The running job's progress, if any.
    pub fn progress(&self) -> Option<Progress> {
        self.shared.progress.lock().ok().and_then(|p| p.clone())
    }

    /// Whether the worker thread could not start or has stopped.
    pub fn is_dead(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.cancel_all();
        self.jobs = None; // closes the channel: the thread ends after its current job
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The thread's loop: newest sampling wins, exports run in order.
fn run(jobs: Receiver<(JobId, Instant, Job)>, replies: Sender<Reply>, shared: Arc<Shared>, wake: impl Fn()) {
    let mut pipeline = match Pipeline::new() {
        Ok(p) => Some(p),
        Err(e) => {
            let _ = replies.send(Reply::Failed { id: 0, message: crate::cli::one_line(&e) });
            wake();
            None
        }
    };
    while let Ok(first) = jobs.recv() {
        let mut batch = vec![first];
        batch.extend(jobs.try_iter());
        let newest_sample =
            batch.iter().rposition(|(_, _, j)| matches!(j, Job::Sample(_))).unwrap_or(usize::MAX);
        for (index, (id, asked, job)) in batch.into_iter().enumerate() {
            let reply = match job {
                Job::Sample(_) if index != newest_sample => continue,
                _ if shared.is_cancelled(id) => Reply::Cancelled { id },
                Job::Sample(spec) => match pipeline.as_mut() {
                    None => Reply::Failed { id, message: "the sampler could not start".into() },
                    Some(p) => {
                        let result = p.sample(&spec, &mut |stage| shared.set_progress(id, stage, None));
                        match result {
                            _ if shared.is_cancelled(id) => Reply::Cancelled { id },
                            Ok(stipples) => Reply::Sampled { id, asked, stipples: Box::new(stipples) },
                            Err(e) => Reply::Failed { id, message: crate::cli::one_line(&e) },
                        }
                    }
                },
                Job::Export(job) => match run_export(&job, id, &shared) {
                    Ok(Some(message)) => Reply::Exported { id, message },
                    Ok(None) => Reply::Cancelled { id },
                    Err(e) => Reply::Failed { id, message: crate::cli::one_line(&e) },
                },
            };
            shared.clear_progress();
            if replies.send(reply).is_err() {
                return;
            }
            wake();
        }
    }
}
