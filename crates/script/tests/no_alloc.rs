//! The FMU's step and the CSV's rows come from `Plan::write_outputs`, which must not
//! allocate (an FMI host calls it at every step, perhaps from a real-time thread):
//! counted here, on the shipped tasks with the most rows and internal forces, where
//! scratch that spills from the stack would show.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use cotopp::plan::{LoadSharing, PlanOptions};

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

/// Counts the allocations of the thread that makes them.
struct Counting;

// SAFETY: forwards every call to the system allocator; only a thread-local counter
// (const-initialised, without a destructor) is touched besides.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn allocations() -> usize {
    COUNT.with(|c| c.get())
}

#[test]
fn writing_the_outputs_allocates_nothing() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let mut scripts: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
        .collect();
    scripts.sort();
    // Among them two seven-joint arms (42 rows), six internal forces (rigid grasps) and
    // three arms; with friction for the static friction at rest.
    assert!(scripts.len() >= 9, "the shipped scripts are found");
    for (path, sharing) in scripts.iter().flat_map(|p| [(p, LoadSharing::MinNorm), (p, LoadSharing::Optimal)]) {
        let name = path.file_name().unwrap().to_string_lossy();
        let mut task = cotopp_script::load(path).unwrap();
        task.friction = true;
        let opt = PlanOptions { grid: 300, load_sharing: sharing, ..Default::default() };
        let p = cotopp::plan::plan(&task, &opt).unwrap();
        let mut out = vec![0.0; p.layout().len()];
        let steps = 500;
        let before = allocations();
        for k in 0..=steps {
            let t = -0.01 + (p.duration() + 0.02) * k as f64 / steps as f64;
            p.write_outputs(t, &mut out);
        }
        let made = allocations() - before;
        assert_eq!(made, 0, "{name} ({sharing:?}): {made} allocations in {} steps", steps + 1);
        assert!(out.iter().all(|v| v.is_finite()), "{name}: the outputs are written");
    }
}
