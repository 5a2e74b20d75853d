//! What a rayon join costs after a serial gap, with the pool's other worker allowed to sleep
//! and with it kept awake by `particles::hot_pool::hot` (docs/results.md, session 20):
//! `cargo run --release -p particles --example worker_wakeup`.

use std::time::{Duration, Instant};

/// Spin for `d` (no sleep, so the thread stays on its core).
fn busy(d: Duration) {
    let t = Instant::now();
    while t.elapsed() < d {
        std::hint::spin_loop();
    }
}

fn main() -> Result<(), rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build()?;
    let work = Duration::from_micros(100);
    let n = 2000;
    println!(
        "a serial gap, then a join of two {} us tasks, {n} times",
        work.as_micros()
    );
    for kept_awake in [false, true] {
        for gap_us in [0u64, 10, 30, 100, 300, 1000] {
            let gap = Duration::from_micros(gap_us);
            let body = || {
                let t = Instant::now();
                for _ in 0..n {
                    busy(gap);
                    rayon::join(|| busy(work), || busy(work));
                }
                t.elapsed()
            };
            let t = pool.install(|| {
                if kept_awake {
                    particles::hot_pool::hot(body)
                } else {
                    body()
                }
            });
            let per = t.as_secs_f64() / n as f64 * 1e6;
            let extra = per - (gap + work).as_secs_f64() * 1e6;
            println!("kept awake {kept_awake:5}, gap {gap_us:4} us: {per:7.1} us per iteration, {extra:6.1} us more than the work");
        }
    }
    Ok(())
}
