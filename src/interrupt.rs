//! Interrupts: Ctrl-C (SIGINT), SIGTERM (what Slurm and `kill` send at a time limit) and SIGHUP.
//! The first asks every run to stop at its current step and keep what it has (`status:
//! interrupted`); a second one also abandons writing, leaving the old results as they were.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// The process's interrupt state, shared by every run and writer.
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    /// Set by the first signal: runs stop at their current step.
    stop: Arc<AtomicBool>,
    /// Set by the second: writers stop too.
    abandon: Arc<AtomicBool>,
}

impl Interrupt {
    /// The process-wide interrupt, with its signal handler installed on first use.
    pub fn installed() -> Self {
        static GLOBAL: OnceLock<Interrupt> = OnceLock::new();
        GLOBAL
            .get_or_init(|| {
                let flag = Interrupt::default();
                let setter = flag.clone();
                // fails only when a handler is already installed (a library user's own)
                let _ = ctrlc::set_handler(move || setter.signal());
                flag
            })
            .clone()
    }

    /// Records one signal, as the handler does.
    pub fn signal(&self) {
        if self.stop.swap(true, Ordering::SeqCst) {
            self.abandon.store(true, Ordering::SeqCst);
        }
    }

    /// Whether runs should stop.
    pub fn requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Whether writing should stop too (a second signal).
    pub fn abandoned(&self) -> bool {
        self.abandon.load(Ordering::Relaxed)
    }

    /// The flag that runs poll at each step.
    pub fn stop_flag(&self) -> &AtomicBool {
        &self.stop
    }

    /// The flag that writers poll.
    pub fn abandon_flag(&self) -> &AtomicBool {
        &self.abandon
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_signal_stops_runs_and_the_second_abandons_writing() {
        let i = Interrupt::default();
        assert!(!i.requested() && !i.abandoned());
        i.signal();
        assert!(i.requested() && !i.abandoned());
        i.signal();
        assert!(i.abandoned());
    }
}
