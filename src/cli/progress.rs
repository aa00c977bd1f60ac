//! The command line's progress bar: a long computation runs with a [`Work`] handle and,
//! when standard error is a terminal and `--quiet` is not given, a thread draws the
//! handle's [`Work::progress`] as a bar on stderr (indicatif) until the computation
//! returns. In a pipe or a file nothing is drawn, so logs and captured output stay clean.

use std::io::IsTerminal;
use std::sync::mpsc;
use std::time::Duration;

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::work::Work;

/// How often the bar reads the handle.
const POLL_INTERVAL: Duration = Duration::from_millis(100);
/// Steps of the bar (the fraction done is shown in thousandths).
const BAR_STEPS: u64 = 1000;

/// The `--quiet` flag of the long commands.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Args)]
pub struct ProgressArgs {
    /// No progress bar on stderr (none is drawn when stderr is not a terminal either).
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

impl ProgressArgs {
    /// Whether a bar is drawn: stderr is a terminal and `--quiet` was not given.
    pub fn shown(&self) -> bool {
        !self.quiet && std::io::stderr().is_terminal()
    }
}

/// Runs `f` with a fresh [`Work`] handle, drawing its progress on stderr when `args`
/// says so ([`ProgressArgs::shown`]); the bar is cleared when `f` returns.
pub fn run_with_progress<T>(args: ProgressArgs, label: &str, f: impl FnOnce(&Work) -> T) -> T {
    let work = Work::new();
    if !args.shown() {
        return f(&work);
    }
    let bar = ProgressBar::with_draw_target(Some(BAR_STEPS), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% {elapsed} {wide_msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_owned());
    let (stop_tx, stop_rx) = mpsc::channel::<()>();
    let drawer = {
        let (work, bar) = (work.clone(), bar.clone());
        std::thread::spawn(move || {
            // Until the computation returns (a message, or the sender dropped).
            loop {
                let p = work.progress();
                bar.set_position((p.fraction * BAR_STEPS as f64).round() as u64);
                bar.set_message(p.stage);
                if !matches!(
                    stop_rx.recv_timeout(POLL_INTERVAL),
                    Err(mpsc::RecvTimeoutError::Timeout)
                ) {
                    break;
                }
            }
        })
    };
    let out = f(&work);
    let _ = stop_tx.send(());
    let _ = drawer.join();
    bar.finish_and_clear();
    out
}
