//! Work split over threads within one plan, where it is independent: the nodes the
//! projection searches for bounding rows, the segments the plan's check between
//! knots samples. Scoped threads, joined before the call returns, so nothing outlives
//! a plan or is left running in an FMU's host (and a part whose thread cannot be had
//! runs on the caller's); how many: [`set_threads`] (by default the machine's cores),
//! and 1 inside [`serial`]: where plans already run in parallel, one per thread.

use std::cell::Cell;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads per split; 0 until set: the machine's cores.
static THREADS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread runs its plans without splitting them ([`serial`]).
    static SERIAL: Cell<bool> = const { Cell::new(false) };
}

/// Sets how many threads a plan may split its work over (at least 1).
pub fn set_threads(n: usize) {
    THREADS.store(n.max(1), Ordering::Relaxed);
}

/// How many threads a plan may split its work over.
pub fn threads() -> usize {
    if SERIAL.with(Cell::get) {
        return 1;
    }
    match THREADS.load(Ordering::Relaxed) {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
}

/// `f` with the plans it makes on this thread unsplit: for callers that run many
/// plans on a pool of their own (sweeps, `plan_many`), where splitting one plan
/// would only add threads to busy cores. Other threads are not affected.
pub fn serial<R>(f: impl FnOnce() -> R) -> R {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            SERIAL.with(|s| s.set(self.0));
        }
    }
    let _restore = Restore(SERIAL.with(|s| s.replace(true)));
    f()
}

/// `f` on consecutive ranges that cover `0..len`, one per thread but with `min`
/// items each at least (a thread costs tens of µs); the results in order.
pub fn map_ranges<T: Send>(len: usize, min: usize, f: impl Fn(Range<usize>) -> T + Sync) -> Vec<T> {
    let parts = threads().min(len / min.max(1)).max(1);
    if parts == 1 {
        return vec![f(0..len)];
    }
    let bounds: Vec<usize> = (0..=parts).map(|p| p * len / parts).collect();
    std::thread::scope(|scope| {
        let f = &f;
        // A part whose thread cannot be had (a host that limits them) runs here.
        let handles: Vec<_> = bounds
            .windows(2)
            .map(|w| std::thread::Builder::new().spawn_scoped(scope, move || f(w[0]..w[1])).map_err(|_| w[0]..w[1]))
            .collect();
        // A panic in a part is the plan's own (its catch_unwind boundary is the caller's).
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)),
                Err(part) => f(part),
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serial_holds_on_its_thread_only_and_ends_with_its_call() {
        set_threads(4);
        assert_eq!(serial(|| (threads(), std::thread::spawn(threads).join().unwrap())), (1, 4));
        assert_eq!(threads(), 4);
        // Also after a panic inside.
        let _ = std::panic::catch_unwind(|| serial(|| panic!("inside")));
        assert_eq!(threads(), 4);
    }

    #[test]
    fn the_ranges_cover_everything_once_and_in_order() {
        for (len, min) in [(0, 1), (1, 1), (7, 1), (1000, 64), (1000, 400), (5, 10)] {
            let parts = map_ranges(len, min, |r| r);
            let flat: Vec<usize> = parts.iter().flat_map(|r| r.clone()).collect();
            assert_eq!(flat, (0..len).collect::<Vec<_>>(), "len {len}, min {min}");
            assert!(parts.len() == 1 || parts.iter().all(|r| r.len() >= min), "{parts:?}");
        }
    }
}
