//! Both solvers on arbitrary coefficient arrays (NaN and infinities included): a
//! profile or an error, never a panic; a profile times to a finite trajectory.
#![no_main]

use cotopp::topp::{self, Constraints, Trajectory};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let k = 1 + data[0] as usize % 3;
    let n = 3 + data[1] as usize % 30;
    let m = (data[2] % 3 == 0) as usize;
    let (x0, x1) = (if data[3] & 1 == 1 { 0.5 } else { 0.0 }, if data[3] & 2 == 2 { 0.3 } else { 0.0 });
    let mut words = data[4..].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap()));
    let mut next = || words.next().unwrap_or(1.0);
    let s: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let mut c = Constraints::new(s, vec![-1.0; k], vec![1.0; k]);
    for i in 0..n * k {
        c.a[i] = next();
        c.b[i] = next();
        c.c[i] = next();
        c.d[i] = if m == 0 { next() } else { 0.0 };
        let (lo, hi) = (next(), next());
        c.lo[i] = lo.min(hi);
        c.hi[i] = lo.max(hi);
    }
    let pp = topp::solve(&c, x0, x1, &Default::default());
    c.d.iter_mut().for_each(|d| *d = 0.0);
    if m == 1 {
        c.m = 1;
        c.e = (0..n * k).map(|_| next()).collect();
    }
    let ra = topp::reachability::solve(&c, x0, x1);
    for p in [pp, ra].into_iter().flatten() {
        if let Ok(t) = Trajectory::from_profile(&p) {
            assert!(t.duration.is_finite() && t.duration >= 0.0);
            let smp = t.sample(0.5 * t.duration);
            assert!(smp.s.is_finite() && smp.sd.is_finite() && smp.sdd.is_finite());
        }
    }
});
