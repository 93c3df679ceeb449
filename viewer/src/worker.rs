//! Long requests (loading a scene, planning a tour or shots, exporting) run on a worker
//! thread, one at a time, with progress and a cancel flag, so the UI stays responsive.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::Arc;
use std::time::Instant;

/// How far a job is, and whether the UI asked it to stop.
#[derive(Default)]
pub struct JobControl {
    done: AtomicU64,
    total: AtomicU64,
    cancel: AtomicBool,
}

impl JobControl {
    /// Records progress; answers `Break` once the UI has cancelled (what the host's
    /// progress callbacks return to stop planning).
    pub fn report(&self, done: u64, total: u64) -> ControlFlow<()> {
        self.done.store(done, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
        if self.cancelled() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }

    /// Whether cancel was pressed.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A running job whose answer is a `T`.
pub struct Job<T> {
    /// What it does, for the progress bar ("planning a tour").
    pub label: String,
    control: Arc<JobControl>,
    answer: Receiver<T>,
    started: Instant,
}

impl<T: Send + 'static> Job<T> {
    /// Runs `work` on a new thread; `wake` is called when it ends, to repaint the UI.
    pub fn spawn(label: impl Into<String>, wake: impl Fn() + Send + 'static, work: impl FnOnce(&JobControl) -> T + Send + 'static) -> Self {
        let control = Arc::new(JobControl::default());
        let (tx, answer) = mpsc::channel();
        let thread_control = control.clone();
        std::thread::Builder::new()
            .name("gait-viewer-job".into())
            .spawn(move || {
                lower_this_threads_priority();
                let _ = tx.send(work(&thread_control));
                wake();
            })
            .expect("the OS starts a thread");
        Self { label: label.into(), control, answer, started: Instant::now() }
    }

    /// The answer, once the job has ended.
    pub fn poll(&self) -> Option<T> {
        self.answer.try_recv().ok()
    }

    /// Share done in [0, 1], or `None` before the first report.
    pub fn fraction(&self) -> Option<f32> {
        let total = self.control.total.load(Ordering::Relaxed);
        (total > 0).then(|| self.control.done.load(Ordering::Relaxed) as f32 / total as f32)
    }

    /// Seconds since it started.
    pub fn seconds(&self) -> f32 {
        self.started.elapsed().as_secs_f32()
    }

    /// Asks the job to stop at its next progress report.
    pub fn cancel(&self) {
        self.control.cancel.store(true, Ordering::Relaxed);
    }
}

/// Gives the calling thread a lower CPU priority (nice +10), so that on a machine with
/// few cores the UI's frames win over planning. The runtime's renderer threads (lavapipe's
/// workers when the GPU is a software one) start from the first job that renders and
/// inherit it; the UI's own device is created on the main thread and keeps its priority.
pub fn lower_this_threads_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: plain system calls on the calling thread's id; a failure only leaves the
    // priority as it was.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 10);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_reports_progress_and_stops_when_cancelled() {
        let (go, wait) = mpsc::channel::<()>();
        let job = Job::spawn("count", || {}, move |control| {
            let _ = control.report(1, 4);
            wait.recv().unwrap();
            (0..1000).find(|&i| control.report(i, 1000).is_break())
        });
        while job.fraction().is_none() {
            std::thread::yield_now();
        }
        assert_eq!(job.fraction(), Some(0.25));
        job.cancel();
        go.send(()).unwrap();
        let answer = loop {
            if let Some(a) = job.poll() {
                break a;
            }
            std::thread::yield_now();
        };
        assert_eq!(answer, Some(0), "the first report after cancel breaks");
    }
}
