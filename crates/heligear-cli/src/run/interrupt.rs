//! SIGINT, SIGTERM and SIGHUP, treated alike: the first asks the run to
//! stop (the flag the study and its kernel read after every mesh period);
//! a second exits at once, as a kill would (the folder stays resumable).

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::Arc;

/// Which signal asked the run to stop, once one has.
pub(crate) struct Interrupt {
    signal: Arc<AtomicI32>,
}

#[cfg(unix)]
const SIGNALS: [(i32, &str); 3] = [
    (signal_hook::consts::SIGINT, "SIGINT"),
    (signal_hook::consts::SIGTERM, "SIGTERM"),
    (signal_hook::consts::SIGHUP, "SIGHUP"),
];

/// Starts watching the signals: the first sets `stop`.
#[cfg(unix)]
pub(crate) fn watch(stop: Arc<AtomicBool>) -> Interrupt {
    let signal = Arc::new(AtomicI32::new(0));
    if let Ok(mut signals) = signal_hook::iterator::Signals::new(SIGNALS.map(|(s, _)| s)) {
        let seen = signal.clone();
        std::thread::spawn(move || {
            for s in signals.forever() {
                if stop.swap(true, Ordering::SeqCst) {
                    std::process::exit(128 + s);
                }
                seen.store(s, Ordering::SeqCst);
            }
        });
    }
    Interrupt { signal }
}

/// Starts watching Ctrl-C: the first sets `stop`.
#[cfg(not(unix))]
pub(crate) fn watch(stop: Arc<AtomicBool>) -> Interrupt {
    let signal = Arc::new(AtomicI32::new(0));
    let seen = signal.clone();
    let _ = ctrlc::set_handler(move || {
        if stop.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        seen.store(2, Ordering::SeqCst);
    });
    Interrupt { signal }
}

impl Interrupt {
    /// The signal's name, once one came.
    pub(crate) fn name(&self) -> Option<&'static str> {
        let s = self.signal.load(Ordering::SeqCst);
        #[cfg(unix)]
        {
            SIGNALS.iter().find(|(n, _)| *n == s).map(|(_, name)| *name)
        }
        #[cfg(not(unix))]
        {
            (s != 0).then_some("Ctrl-C")
        }
    }

    /// The exit code of a run it stopped: 128 + the signal (130 for Ctrl-C;
    /// 130 when the run stopped for another reason).
    pub(crate) fn exit_code(&self) -> u8 {
        match self.signal.load(Ordering::SeqCst) {
            0 => 130,
            s => u8::try_from(128 + s).unwrap_or(130),
        }
    }
}
