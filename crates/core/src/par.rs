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

/// Consecutive ranges that cover `0..len`, one per thread but with `min` items each
/// at least (a thread costs tens of µs): how [`map_ranges`] cuts.
pub fn split(len: usize, min: usize) -> Vec<Range<usize>> {
    let parts = threads().min(len / min.max(1)).max(1);
    (0..parts).map(|p| p * len / parts..(p + 1) * len / parts).collect()
}

/// `f` on consecutive ranges that cover `0..len` ([`split`]); the results in order.
pub fn map_ranges<T: Send>(len: usize, min: usize, f: impl Fn(Range<usize>) -> T + Sync) -> Vec<T> {
    map_parts(split(len, min), f)
}

/// `f` on the consecutive ranges of `chunk` items (the last may be shorter) that
/// cover `0..len`, spread over threads ([`map_ranges`] over the chunks); the results
/// in order. What each call sees does not depend on the number of threads: for work
/// whose results depend, by rounding, on where its warm starts begin.
pub fn map_chunks<T: Send>(len: usize, chunk: usize, f: impl Fn(Range<usize>) -> T + Sync) -> Vec<T> {
    let chunk = chunk.max(1);
    let parts =
        map_ranges(len.div_ceil(chunk), 1, |r| r.map(|k| f(k * chunk..((k + 1) * chunk).min(len))).collect::<Vec<T>>());
    parts.into_iter().flatten().collect()
}

/// `f` on each of `parts`, each on a thread of its own but the only one (on the
/// caller's); the results in order. For parts the caller cut, e.g. with the pieces
/// of an output each part writes ([`split`] says how many threads are worth it).
pub fn map_parts<P: Send, T: Send>(parts: Vec<P>, f: impl Fn(P) -> T + Sync) -> Vec<T> {
    if parts.len() <= 1 {
        return parts.into_iter().map(f).collect();
    }
    std::thread::scope(|scope| {
        let f = &f;
        // A part whose thread cannot be had (a host that limits them) runs here: it
        // waits in a slot its thread empties, and is taken back if there is none.
        let handles: Vec<_> = parts
            .into_iter()
            .map(|p| {
                let slot = std::sync::Arc::new(std::sync::Mutex::new(Some(p)));
                let mine = std::sync::Arc::clone(&slot);
                let take = |s: &std::sync::Mutex<Option<P>>| s.lock().unwrap_or_else(|e| e.into_inner()).take();
                std::thread::Builder::new()
                    .spawn_scoped(scope, move || f(take(&mine).expect("a part runs once")))
                    .map_err(|_| take(&slot).expect("a part that did not start is still in its slot"))
            })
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

    #[test]
    fn parts_the_caller_cut_run_once_each_and_come_back_in_order() {
        // More parts than cores, each owning a piece of one output it writes.
        let mut out = vec![0usize; 10];
        let pieces: Vec<(usize, &mut [usize])> = out.chunks_mut(2).enumerate().collect();
        let sums = map_parts(pieces, |(p, piece)| {
            piece.iter_mut().for_each(|v| *v = p + 1);
            p * 10
        });
        assert_eq!(sums, [0, 10, 20, 30, 40]);
        assert_eq!(out, [1, 1, 2, 2, 3, 3, 4, 4, 5, 5]);
        assert_eq!(map_parts(vec![7], |x| x + 1), [8]);
        assert!(map_parts(Vec::<usize>::new(), |x| x).is_empty());
    }

    #[test]
    fn chunks_are_the_same_whatever_the_threads() {
        for threads in [1, 2, 5] {
            set_threads(threads);
            assert_eq!(map_chunks(10, 4, |r| r), [0..4, 4..8, 8..10], "{threads} threads");
            assert_eq!(map_chunks(8, 4, |r| r), [0..4, 4..8]);
            assert!(map_chunks(0, 4, |r| r).is_empty());
        }
    }
}
