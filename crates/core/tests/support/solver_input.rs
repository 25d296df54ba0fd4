//! How the `solvers` fuzz target (fuzz/fuzz_targets/solvers.rs) turns bytes into
//! constraint sets; shared with tests/regressions.rs so a found input replays exactly.

use cotopp::topp::Constraints;

/// (phase-plane constraints, reachability constraints (no ṡ term, maybe one free
/// variable), x_start, x_end) from fuzz input bytes (at least 4).
pub fn decode(data: &[u8]) -> (Constraints, Constraints, f64, f64) {
    let k = 1 + data[0] as usize % 3;
    let n = 3 + data[1] as usize % 30;
    let m = data[2].is_multiple_of(3) as usize;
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
