//! SIGINT, SIGTERM and SIGHUP, treated alike: the first asks the run to
//! stop (the flag the study and its kernel read after every mesh period);
//! a second exits at once, as a kill would (the folder stays resumable).
//!
//! A signal the process was started with ignored stays ignored: `nohup`
//! ignores SIGHUP so that a run outlives its terminal, and a shell starts
//! background jobs with SIGINT ignored so that Ctrl-C reaches only the
//! foreground. heligear keeps both promises.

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

/// Whether `signal` is ignored (`SIG_IGN`) in this process now.
#[cfg(unix)]
fn ignored(signal: i32) -> bool {
    // SAFETY: a query only (a null new action); `old` is a plain C struct
    // that sigaction fills in.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
    }
}

/// The signals to watch: those of [`SIGNALS`] not ignored at the start.
#[cfg(unix)]
fn watched() -> Vec<i32> {
    SIGNALS
        .iter()
        .map(|(s, _)| *s)
        .filter(|s| !ignored(*s))
        .collect()
}

/// Starts watching the signals that are not ignored: the first sets `stop`.
#[cfg(unix)]
pub(crate) fn watch(stop: Arc<AtomicBool>) -> Interrupt {
    let signal = Arc::new(AtomicI32::new(0));
    if let Ok(mut signals) = signal_hook::iterator::Signals::new(watched()) {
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

    /// `" by NAME"` once a signal came, for the message that says so; empty
    /// before.
    pub(crate) fn by(&self) -> String {
        self.name().map(|n| format!(" by {n}")).unwrap_or_default()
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
