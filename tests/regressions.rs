//! Inputs the fuzzers (fuzz/) found that once broke an invariant, kept as tests.

use cotopp::topp::{self, Constraints, Trajectory};

/// The `solvers` fuzz target's decoding of its input into a constraint set.
fn decode(data: &[u8]) -> (Constraints, Constraints, f64, f64) {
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
    let pp = c.clone();
    c.d.iter_mut().for_each(|d| *d = 0.0);
    if m == 1 {
        c.m = 1;
        c.e = (0..n * k).map(|_| next()).collect();
    }
    (pp, c, x0, x1)
}

fn check(data: &[u8]) {
    let (pp, ra, x0, x1) = decode(data);
    let profiles = [("phase plane", topp::solve(&pp, x0, x1, &Default::default())), ("reachability", topp::reachability::solve(&ra, x0, x1))];
    for (name, p) in profiles {
        let Ok(p) = p else { continue };
        if let Ok(t) = Trajectory::from_profile(&p) {
            assert!(t.duration.is_finite() && t.duration >= 0.0, "{name}: T = {}", t.duration);
            for f in [0.0, 0.25, 0.5, 0.75, 1.0] {
                let smp = t.sample(f * t.duration);
                assert!(smp.s.is_finite() && smp.sd.is_finite() && smp.sdd.is_finite(), "{name}: sample at {f}·T = {smp:?}, knots {:?}", p.knots);
            }
        }
    }
}

/// Inertia 1e-192 at rest: the profile reached ṡ ≈ 1e94 and the timing law sampled NaN;
/// now an error that says the coefficients are out of scale.
#[test]
fn fuzz_solvers_crash_1c37db7d() {
    check(&[
        0x00, 0x00, 0x00, 0x0a, 0x47, 0x26, 0x18, 0x18, 0x18, 0x18, 0x18, 0x18, 0x18, 0x18, 0x18, 0x0a, 0x00, 0x00, 0x00, 0x00, 0x25, 0x00, 0x00, 0x00, 0x1e, 0x1e, 0x41, 0x26,
        0x0a, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x03, 0x47,
    ]);
}
