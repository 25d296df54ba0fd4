//! Both solvers on arbitrary coefficient arrays (NaN and infinities included): a
//! profile or an error, never a panic; a profile times to a finite trajectory.
#![no_main]

use cotopp::topp::{self, Trajectory};
use libfuzzer_sys::fuzz_target;

#[path = "../../crates/core/tests/support/solver_input.rs"]
mod solver_input;
use solver_input::decode;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let (pp, c, x0, x1) = decode(data);
    let pp = topp::solve(&pp, x0, x1, &Default::default());
    let ra = topp::reachability::solve(&c, x0, x1);
    for p in [pp, ra].into_iter().flatten() {
        if let Ok(t) = Trajectory::from_profile(&p) {
            assert!(t.duration.is_finite() && t.duration >= 0.0);
            let smp = t.sample(0.5 * t.duration);
            assert!(smp.s.is_finite() && smp.sd.is_finite() && smp.sdd.is_finite());
        }
    }
});
