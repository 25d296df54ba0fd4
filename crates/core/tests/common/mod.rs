//! Independent references for the solver tests. Nothing here calls cotopp's solver:
//! it re-derives the acceleration bounds and integrates on its own.
#![allow(dead_code)]

pub mod audit;
pub mod paths;
pub mod rng;

/// Coefficients (a, b, c, d) of every constraint at one s.
pub type Coeffs = Vec<[f64; 4]>;

/// u-interval [β, α] at (s, x) for lo ≤ a·u + b·x + c + d·√x ≤ hi; None if empty.
pub fn bounds(co: &Coeffs, lo: &[f64], hi: &[f64], x: f64) -> Option<(f64, f64)> {
    let y = x.max(0.0).sqrt();
    let (mut beta, mut alpha) = (f64::NEG_INFINITY, f64::INFINITY);
    for (k, [a, b, c, d]) in co.iter().enumerate() {
        let rest = b * x + c + d * y;
        if *a == 0.0 {
            if rest < lo[k] - 1e-12 || rest > hi[k] + 1e-12 {
                return None;
            }
            continue;
        }
        let (p, q) = ((hi[k] - rest) / a, (lo[k] - rest) / a);
        let (up, dn) = if *a > 0.0 { (p, q) } else { (q, p) };
        alpha = alpha.min(up);
        beta = beta.max(dn);
    }
    (beta <= alpha).then_some((beta, alpha))
}

/// Largest feasible x at one s, by bisection (assumes the feasible set is [0, x_max]).
fn x_max(co: &Coeffs, lo: &[f64], hi: &[f64]) -> f64 {
    let (mut a, mut b) = (0.0, 1.0);
    while bounds(co, lo, hi, b).is_some() && b < 1e12 {
        b *= 2.0;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if bounds(co, lo, hi, m).is_some() { a = m } else { b = m }
    }
    a
}

/// Travel time by first-order discrete reachability (u constant per stage,
/// constraints at the stage start): backward controllable sets, then a greedy
/// forward pass. Converges at O(h) to the continuous optimum.
#[allow(
    clippy::too_many_arguments,
    reason = "the problem (coefficients, bounds, range, boundary speeds) and the stage count, as in the papers"
)]
pub fn reachability_time(
    coeffs: &dyn Fn(f64) -> Coeffs,
    lo: &[f64],
    hi: &[f64],
    s0: f64,
    s1: f64,
    x0: f64,
    x1: f64,
    m: usize,
) -> f64 {
    let h = (s1 - s0) / m as f64;
    let s: Vec<f64> = (0..=m).map(|i| s0 + h * i as f64).collect();
    let co: Vec<Coeffs> = s.iter().map(|&v| coeffs(v)).collect();
    let xm: Vec<f64> = co.iter().map(|c| x_max(c, lo, hi)).collect();
    let mut big = vec![0.0; m + 1];
    big[m] = x1;
    for i in (0..m).rev() {
        // Largest x ≤ xm_i that can still reach [0, big_{i+1}].
        let ok = |x: f64| {
            bounds(&co[i], lo, hi, x)
                .is_some_and(|(beta, alpha)| x + 2.0 * h * beta <= big[i + 1] && x + 2.0 * h * alpha >= 0.0)
        };
        let (mut a, mut b) = (0.0, xm[i]);
        if ok(b) {
            big[i] = b;
            continue;
        }
        for _ in 0..100 {
            let mid = 0.5 * (a + b);
            if ok(mid) { a = mid } else { b = mid }
        }
        big[i] = a;
    }
    let mut x = x0;
    let mut t = 0.0;
    for i in 0..m {
        let (_, alpha) = bounds(&co[i], lo, hi, x).expect("forward pass left the feasible set");
        let next = (x + 2.0 * h * alpha).min(big[i + 1]).max(0.0);
        t += 2.0 * h / (x.sqrt() + next.sqrt());
        x = next;
    }
    t
}

/// Builds cotopp's constraint arrays from a coefficient function on `n` intervals.
pub fn constraints(
    coeffs: &dyn Fn(f64) -> Coeffs,
    lo: &[f64],
    hi: &[f64],
    s0: f64,
    s1: f64,
    n: usize,
) -> cotopp::topp::Constraints {
    let s: Vec<f64> = (0..=n).map(|i| s0 + (s1 - s0) * i as f64 / n as f64).collect();
    let mut c = cotopp::topp::Constraints::new(s.clone(), lo.to_vec(), hi.to_vec());
    for (i, &si) in s.iter().enumerate() {
        for (k, [a, b, cc, d]) in coeffs(si).into_iter().enumerate() {
            let idx = i * c.k + k;
            c.a[idx] = a;
            c.b[idx] = b;
            c.c[idx] = cc;
            c.d[idx] = d;
        }
    }
    c
}

/// Duration of the cotopp phase-plane solution.
pub fn cotopp_time(c: &cotopp::topp::Constraints, x0: f64, x1: f64) -> f64 {
    let p = cotopp::topp::solve(c, x0, x1, &Default::default()).expect("solve");
    cotopp::topp::Trajectory::from_profile(&p).expect("time").duration
}
