//! A global allocator wrapper that counts the bytes live on each thread, so the
//! script sandbox can stop a script at its memory budget with an error instead of
//! the process aborting when an allocation fails. The library cannot choose the
//! process's allocator: the CLI, the FMU and the Python extension install it; elsewhere the count stays 0
//! and the memory budget is not enforced.

use std::alloc::{GlobalAlloc, Layout};
use std::cell::Cell;

thread_local! {
    // Const-initialised without a destructor: reading it never allocates, so the
    // allocator itself may use it.
    static LIVE: Cell<isize> = const { Cell::new(0) };
}

/// Bytes allocated minus bytes freed on this thread since it started.
pub fn thread_live_bytes() -> isize {
    LIVE.try_with(|c| c.get()).unwrap_or(0)
}

fn add(n: isize) {
    let _ = LIVE.try_with(|c| c.set(c.get().wrapping_add(n)));
}

/// Counts every allocation of the wrapped allocator `A` (see the module doc).
pub struct Counting<A>(pub A);

// SAFETY: every call is forwarded to `A` unchanged; only a thread-local counter is
// updated besides.
unsafe impl<A: GlobalAlloc> GlobalAlloc for Counting<A> {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { self.0.alloc(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { self.0.alloc_zeroed(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { self.0.dealloc(ptr, layout) };
        add(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { self.0.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            add(new_size as isize - layout.size() as isize);
        }
        p
    }
}
