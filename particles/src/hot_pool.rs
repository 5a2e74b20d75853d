//! A region's worker threads kept awake while it steps. [`hot`] runs a closure on the calling
//! worker while every other worker of the pool waits for work without sleeping: it takes each
//! job as it is queued ([`rayon::yield_now`]) and otherwise yields its core to any other
//! runnable thread. Which worker runs which job changes no result (every parallel pass is
//! deterministic for any split).

use rayon::Yield;
use std::sync::atomic::{AtomicBool, Ordering};

/// Sets the flag when dropped: on return and on unwinding alike.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// Run `f` on the current worker of the current pool with the pool's other workers kept
/// awake until it returns or panics (the panic then propagates).
pub fn hot<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let others = rayon::current_num_threads().saturating_sub(1);
    if others == 0 {
        return f();
    }
    let done = AtomicBool::new(false);
    rayon::scope(|s| {
        for _ in 0..others {
            s.spawn(|_| {
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(Yield::Executed) {
                        std::thread::yield_now();
                    }
                }
            });
        }
        // the waiting workers stop when `f` returns or unwinds, so a panic is not a hang
        let _stop = SetOnDrop(&done);
        f()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// Nested parallel work inside `hot` gives the serial result and returns, on pools of one
    /// (no other worker), two and three threads.
    #[test]
    fn nested_parallel_work_completes_with_the_serial_result() {
        let v: Vec<u64> = (0..100_000).collect();
        let serial: u64 = v.iter().map(|x| x * x % 7).sum();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool");
            let sums = pool.install(|| {
                hot(|| {
                    (0..50)
                        .map(|_| {
                            v.par_chunks(1000)
                                .map(|c| c.iter().map(|x| x * x % 7).sum::<u64>())
                                .sum::<u64>()
                        })
                        .collect::<Vec<_>>()
                })
            });
            assert!(sums.iter().all(|&s| s == serial), "{threads} threads");
        }
    }

    /// A panic inside `hot` reaches the caller instead of leaving the other workers waiting.
    #[test]
    fn a_panic_inside_propagates() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a thread pool");
        let r = pool.install(|| {
            std::panic::catch_unwind(|| {
                hot(|| {
                    let s: u64 = (0..10_000u64).into_par_iter().sum();
                    if s > 0 {
                        panic!("inside hot");
                    }
                    s
                })
            })
        });
        assert!(r.is_err());
    }
}
