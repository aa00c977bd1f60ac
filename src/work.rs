//! Progress and cancellation of long computations.
//!
//! A [`Work`] handle is passed by reference into every computation that can run for more
//! than a moment (integrations, prediction runs over many days, evaluations, nightly
//! runs). The computation calls [`Work::check`] inside its loops and reports how far it
//! is with [`Work::report`]; whoever started it (the HTTP job runner, the command line's
//! progress bar, a timeout) reads [`Work::progress`] and may call [`Work::cancel`] from
//! another thread. A cancelled computation returns [`Cancelled`] at its next check, so
//! its CPU work stops within one loop step.
//!
//! Independent parts of one computation run over the process's thread budget with
//! [`map_parallel`] ([`compute_threads`]).
//!
//! This module sits at the bottom of the layers with [`crate::units`]: plain atomics and
//! scoped threads, no IO, no async, so that the physics core may check a handle too.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The computation was cancelled (by a client, a timeout or a shutdown) before it ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the computation was cancelled")]
pub struct Cancelled;

/// How far a computation is: the fraction done in [0, 1] and the name of its stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Fraction of the work done, 0 ≤ f ≤ 1.
    pub fraction: f64,
    /// What the computation is doing now, in the operator's words ("integrating",
    /// "SCD1: scoring forecasts"…); empty before the first report.
    pub stage: String,
}

#[derive(Debug, Default)]
struct Inner {
    cancelled: AtomicBool,
    /// Cancelled because the process is stopping ([`Work::interrupt`]).
    interrupted: AtomicBool,
    /// `f64::to_bits` of the fraction done.
    fraction_bits: AtomicU64,
    stage: Mutex<String>,
}

/// A shared handle on one computation's progress and cancellation (cheap to clone; every
/// clone sees the same state).
///
/// A handle may be a *part* of another ([`Work::part`]): it shares the cancellation and
/// the progress of the whole, and maps the fraction it reports into its slice of the
/// whole's range. Every computation therefore takes the one type `&Work`, whether it is
/// the whole job or a step of it.
///
/// A handle may also be *cancellable alone* ([`Work::cancellable_alone`]): it shares the
/// progress, the cancel and the interrupt of the whole, and its own [`Work::cancel`]
/// stops only what runs under it (one nightly job among the scheduler's runs).
#[derive(Debug, Clone)]
pub struct Work {
    inner: Arc<Inner>,
    /// Where this part's fraction 0 lands in the whole's range.
    start: f64,
    /// Width of this part in the whole's range (1 for the whole).
    span: f64,
    /// The cancel of a handle cancellable alone (and of its clones and parts).
    alone: Option<Arc<AtomicBool>>,
}

impl Default for Work {
    fn default() -> Self {
        Work {
            inner: Arc::default(),
            start: 0.0,
            span: 1.0,
            alone: None,
        }
    }
}

impl Work {
    /// A fresh handle: not cancelled, nothing done.
    pub fn new() -> Work {
        Work::default()
    }

    /// Asks the computation to stop at its next [`Work::check`]; on a handle cancellable
    /// alone, only what runs under it.
    pub fn cancel(&self) {
        match &self.alone {
            Some(alone) => alone.store(true, Ordering::Relaxed),
            None => self.inner.cancelled.store(true, Ordering::Relaxed),
        }
    }

    /// Whether [`Work::cancel`] (or [`Work::interrupt`]) was called on this handle or a
    /// clone, or on the whole of a handle cancellable alone.
    pub fn is_cancelled(&self) -> bool {
        self.inner.cancelled.load(Ordering::Relaxed)
            || self
                .alone
                .as_ref()
                .is_some_and(|a| a.load(Ordering::Relaxed))
    }

    /// A handle on this computation that can be cancelled alone: it reports into the
    /// same progress and sees this handle's cancel and interrupt, while its own
    /// [`Work::cancel`] (or a clone's, a part's) leaves this handle running. For a
    /// sequence of jobs under one handle (a scheduler's, a recovery's) of which one may
    /// be cancelled.
    pub fn cancellable_alone(&self) -> Work {
        Work {
            inner: Arc::clone(&self.inner),
            start: self.start,
            span: self.span,
            alone: Some(Arc::new(AtomicBool::new(false))),
        }
    }

    /// Stops the computation at its next [`Work::check`] because the process is stopping
    /// (a shutdown), not because its result is unwanted: the computation sees the same
    /// [`Cancelled`], and whoever keeps its state records an interruption, which the next
    /// start takes up again, rather than a cancel, which is final.
    pub fn interrupt(&self) {
        self.inner.interrupted.store(true, Ordering::Relaxed);
        self.cancel();
    }

    /// Whether [`Work::interrupt`] was called on this handle or a clone.
    pub fn is_interrupted(&self) -> bool {
        self.inner.interrupted.load(Ordering::Relaxed)
    }

    /// `Err(Cancelled)` once the computation was cancelled; computations call this inside
    /// their loops and return the error at once.
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }

    /// Records how far the computation is. `fraction` is clamped to [0, 1] (NaN counts
    /// as 0) and mapped into this part's range; the stage is kept until the next report.
    pub fn report(&self, fraction: f64, stage: &str) {
        self.set_fraction(fraction);
        if let Ok(mut s) = self.inner.stage.lock()
            && s.as_str() != stage
        {
            s.clear();
            s.push_str(stage);
        }
    }

    /// Records the fraction done without changing the stage (for tight loops).
    pub fn set_fraction(&self, fraction: f64) {
        let f = if fraction.is_nan() {
            0.0
        } else {
            fraction.clamp(0.0, 1.0)
        };
        let whole = (self.start + self.span * f).clamp(0.0, 1.0);
        self.inner
            .fraction_bits
            .store(whole.to_bits(), Ordering::Relaxed);
    }

    /// The latest report (of the whole computation).
    pub fn progress(&self) -> Progress {
        let fraction = f64::from_bits(self.inner.fraction_bits.load(Ordering::Relaxed));
        let stage = self
            .inner
            .stage
            .lock()
            .map(|s| s.clone())
            .unwrap_or_default();
        Progress { fraction, stage }
    }

    /// A handle on the part `[start, start + span)` of this computation (fractions of
    /// this handle's own range): a sub-computation reports its own fraction 0…1 and the
    /// whole's fraction moves through the part. Cancelling either cancels both.
    pub fn part(&self, start: f64, span: f64) -> Work {
        let start = start.clamp(0.0, 1.0);
        let span = span.clamp(0.0, 1.0 - start);
        Work {
            inner: Arc::clone(&self.inner),
            start: self.start + self.span * start,
            span: self.span * span,
            alone: self.alone.clone(),
        }
    }
}

/// Computes `f(i)` for every i in `0..n` on at most `threads` threads (the calling thread
/// among them; scoped, so none outlives the call), each taking the next index in turn, and
/// returns the results in index order. `work` is checked before every index: a
/// cancellation stops every thread at its next index (`E::from(Cancelled)`). With
/// an error, the threads stop taking indices and the error of the lowest failed index is
/// returned. Each `f(i)` is computed exactly as it would be alone, so the results do not
/// depend on `threads`.
pub fn map_parallel<T, E, F>(n: usize, threads: usize, work: &Work, f: F) -> Result<Vec<T>, E>
where
    T: Send,
    E: From<Cancelled> + Send,
    F: Fn(usize) -> Result<T, E> + Sync,
{
    let threads = threads.clamp(1, n.max(1));
    if threads == 1 {
        return (0..n)
            .map(|i| {
                work.check()?;
                f(i)
            })
            .collect();
    }
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let worker = || {
        let mut done: Vec<(usize, Result<T, E>)> = Vec::new();
        loop {
            if failed.load(Ordering::Relaxed) {
                break;
            }
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                break;
            }
            let r = work.check().map_err(E::from).and_then(|()| f(i));
            if r.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            done.push((i, r));
        }
        done
    };
    let mut done: Vec<(usize, Result<T, E>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (1..threads).map(|_| scope.spawn(worker)).collect();
        let mut all = worker();
        for h in handles {
            all.extend(h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        }
        all
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// The threads of this machine (`std::thread::available_parallelism`, 1 when unknown).
pub fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The thread budget of one long computation; 0: the machine's.
static COMPUTE_THREADS: AtomicUsize = AtomicUsize::new(0);

/// Sets the most threads one long computation splits its independent parts over (the
/// `filter`'s candidates and past forecasts, the record pairs of a `combined` fit; at
/// least 1), so that the computations running side by side in the server's slots share
/// the cores instead of each taking all of them. Results never depend on it. Default:
/// every core ([`available_threads`]).
pub fn set_compute_threads(threads: usize) {
    COMPUTE_THREADS.store(threads.max(1), Ordering::Relaxed);
}

/// The thread budget of one long computation ([`set_compute_threads`]).
pub fn compute_threads() -> usize {
    match COMPUTE_THREADS.load(Ordering::Relaxed) {
        0 => available_threads(),
        n => n,
    }
}

#[cfg(test)]
mod parallel_tests {
    use super::*;
    use std::collections::HashSet;
    use std::time::Duration;

    /// A failure of index `i`, or a cancellation.
    #[derive(Debug, PartialEq)]
    enum Failure {
        Cancelled,
        At(usize),
    }

    impl From<Cancelled> for Failure {
        fn from(_: Cancelled) -> Self {
            Failure::Cancelled
        }
    }

    #[test]
    fn the_thread_budget_bounds_the_threads_used() {
        for threads in [1, 2, 3] {
            let running = AtomicUsize::new(0);
            let most = AtomicUsize::new(0);
            let ids = Mutex::new(HashSet::new());
            let out = map_parallel::<_, Failure, _>(24, threads, &Work::new(), |i| {
                let now = running.fetch_add(1, Ordering::SeqCst) + 1;
                most.fetch_max(now, Ordering::SeqCst);
                ids.lock().unwrap().insert(std::thread::current().id());
                std::thread::sleep(Duration::from_millis(5));
                running.fetch_sub(1, Ordering::SeqCst);
                Ok(i * 2)
            })
            .unwrap();
            assert_eq!(out, (0..24).map(|i| i * 2).collect::<Vec<_>>());
            let used = ids.lock().unwrap().len();
            assert!(used <= threads, "{used} threads for a budget of {threads}");
            assert!(most.load(Ordering::SeqCst) <= threads);
            if threads == 1 {
                assert!(ids.lock().unwrap().contains(&std::thread::current().id()));
            }
        }
    }

    #[test]
    fn a_cancellation_stops_every_thread_at_its_next_index() {
        let work = Work::new();
        let started = AtomicUsize::new(0);
        let out = map_parallel::<_, Failure, _>(200, 2, &work, |i| {
            started.fetch_add(1, Ordering::SeqCst);
            if i == 3 {
                work.cancel();
            }
            std::thread::sleep(Duration::from_millis(2));
            Ok(i)
        });
        assert_eq!(out, Err(Failure::Cancelled));
        let started = started.load(Ordering::SeqCst);
        assert!(
            started <= 6,
            "{started} indices started after the cancellation"
        );
    }

    #[test]
    fn an_error_stops_the_threads_and_the_lowest_failed_index_is_returned() {
        let out: Result<Vec<usize>, _> = map_parallel(50, 3, &Work::new(), |i| {
            if i >= 7 { Err(Failure::At(i)) } else { Ok(i) }
        });
        assert_eq!(out, Err(Failure::At(7)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cancel_on_one_clone_is_seen_by_every_clone() {
        let w = Work::new();
        let seen_by_worker = w.clone();
        assert_eq!(seen_by_worker.check(), Ok(()));
        w.cancel();
        assert_eq!(seen_by_worker.check(), Err(Cancelled));
        assert!(!seen_by_worker.is_interrupted());
    }

    #[test]
    fn an_interrupt_cancels_and_is_seen_by_parts() {
        let w = Work::new();
        let part = w.part(0.5, 0.5);
        w.interrupt();
        assert_eq!(part.check(), Err(Cancelled));
        assert!(part.is_cancelled() && part.is_interrupted());
    }

    #[test]
    fn a_handle_cancelled_alone_stops_its_job_and_not_the_whole() {
        let whole = Work::new();
        let one_job = whole.cancellable_alone();
        let its_step = one_job.part(0.5, 0.5);
        its_step.report(0.5, "SCD1: computing runs");
        assert!((whole.progress().fraction - 0.75).abs() < 1e-12);
        one_job.cancel();
        assert_eq!(its_step.check(), Err(Cancelled));
        assert_eq!(whole.check(), Ok(()), "the whole runs on");
        assert_eq!(
            whole.cancellable_alone().check(),
            Ok(()),
            "the next job too"
        );
        // the whole's interrupt (a shutdown) reaches every job under it
        let next_job = whole.cancellable_alone();
        whole.interrupt();
        assert_eq!(next_job.check(), Err(Cancelled));
        assert!(next_job.is_interrupted());
    }

    #[test]
    fn progress_is_clamped_and_parts_map_into_the_parent_range() {
        let w = Work::new();
        w.report(1.5, "integrating");
        assert_eq!(w.progress().fraction, 1.0);
        w.report(f64::NAN, "integrating");
        assert_eq!(w.progress().fraction, 0.0);
        let second_half = w.part(0.5, 0.5);
        second_half.report(0.5, "scoring");
        let p = w.progress();
        assert!((p.fraction - 0.75).abs() < 1e-12);
        assert_eq!(p.stage, "scoring");
        // A part of a part maps into the part's range.
        let last_quarter = second_half.part(0.5, 0.5);
        last_quarter.set_fraction(0.0);
        assert!((w.progress().fraction - 0.75).abs() < 1e-12);
        last_quarter.set_fraction(1.0);
        assert!((w.progress().fraction - 1.0).abs() < 1e-12);
        last_quarter.cancel();
        assert_eq!(w.check(), Err(Cancelled));
    }
}
