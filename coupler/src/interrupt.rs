//! SIGINT and SIGTERM: the handler only notes the signal; the run loop sees the flag at its
//! next wake-up (the signal also ends its wait early), stops the solvers, removes the run's
//! shared memory, writes `summary.json` with status `interrupted` and exits 128 + signal.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, OnceLock};

static SIGNAL: AtomicI32 = AtomicI32::new(0);
static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

extern "C" fn on_signal(sig: libc::c_int) {
    SIGNAL.store(sig, Ordering::SeqCst);
    if let Some(f) = FLAG.get() {
        f.store(true, Ordering::SeqCst);
    }
}

/// Install the handlers for SIGINT and SIGTERM; returns the flag they set.
pub fn install() -> Arc<AtomicBool> {
    let flag = FLAG
        .get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone();
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores into atomics, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
    flag
}

/// The signal that interrupted the run (0 if none).
pub fn signal() -> i32 {
    SIGNAL.load(Ordering::SeqCst)
}

/// Name of the signal that interrupted the run.
pub fn signal_name() -> &'static str {
    match signal() {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// Conventional exit code of a process ended by the signal: 128 + its number (130, 143).
pub fn exit_code() -> u8 {
    match signal() {
        s @ 1..=127 => 128 + s as u8,
        _ => 130,
    }
}
