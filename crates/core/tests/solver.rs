//! The phase-plane solver on problems with known answers.

mod common;
use common::*;
use cotopp::topp::{self, SwitchKind, ToppError, Trajectory};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn point_mass_with_bounded_force_takes_2_sqrt_l_over_a() {
    // s is the position along a line of length L; |m·s̈| ≤ F: T = 2√(L/a), a = F/m.
    let (l, m, f) = (2.5, 3.0, 12.0);
    let co = move |_s: f64| vec![[m, 0.0, 0.0, 0.0]];
    let c = constraints(&co, &[-f], &[f], 0.0, l, 50);
    let p = topp::solve(&c, 0.0, 0.0, &Default::default()).unwrap();
    let t = Trajectory::from_profile(&p).unwrap();
    let exact = 2.0 * (l / (f / m)).sqrt();
    assert!(rel(t.duration, exact) < 1e-12, "{} vs {exact}", t.duration);
    // One switch, mid-way, where the two parabolas meet.
    assert_eq!(p.switches.len(), 1);
    assert!((p.switches[0].s - l / 2.0).abs() < 1e-9);
    assert_eq!(p.switches[0].kind, SwitchKind::Intersection);
    // The sampled trajectory is the exact bang-bang motion.
    for i in 0..=20 {
        let tt = t.duration * i as f64 / 20.0;
        let smp = t.sample(tt);
        let a = f / m;
        let (s_ex, v_ex) = if tt <= exact / 2.0 {
            (0.5 * a * tt * tt, a * tt)
        } else {
            let r = exact - tt;
            (l - 0.5 * a * r * r, a * r)
        };
        assert!((smp.s - s_ex).abs() < 1e-10 && (smp.sd - v_ex).abs() < 1e-9, "t={tt}: {smp:?}");
    }
}

/// Pendulum: link of mass m, COM at r, inertia I about the joint; q(s) = q0 + s·Δ.
fn pendulum(s: f64) -> Vec<[f64; 4]> {
    let (m, r, i, g, q0, dq) = (2.0, 0.4, 0.5, 9.81, -1.2, 2.0);
    let q = q0 + s * dq;
    vec![[i * dq, 0.0, m * g * r * q.cos(), 0.0]]
}

#[test]
fn pendulum_matches_brute_force_time_integration() {
    let (m, r, i, g, q0, dq, tmax) = (2.0, 0.4, 0.5, 9.81, -1.2, 2.0, 12.0);
    let c = constraints(&pendulum, &[-tmax], &[tmax], 0.0, 1.0, 400);
    let t_cotopp = cotopp_time(&c, 0.0, 0.0);
    // Brute force: accelerate from q0 with +τmax, and (in reverse time) decelerate into
    // q0 + dq with −τmax; the motion switches where the two phase curves meet.
    let acc = |q: f64, tau: f64| (tau - m * g * r * q.cos()) / i;
    let dt = 2e-6;
    let integrate = |q_start: f64, tau: f64, dir: f64| -> Vec<(f64, f64, f64)> {
        let (mut q, mut v, mut t) = (q_start, 0.0_f64, 0.0);
        let mut out = vec![(q, v, t)];
        while (q - q0) * (q0 + dq - q) >= -1e-12 && out.len() < 10_000_000 {
            // RK4 on (q, v), time running backwards when dir < 0.
            let f = |q: f64, v: f64| (dir * v, dir * acc(q, tau));
            let (k1q, k1v) = f(q, v);
            let (k2q, k2v) = f(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v);
            let (k3q, k3v) = f(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v);
            let (k4q, k4v) = f(q + dt * k3q, v + dt * k3v);
            q += dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            t += dt;
            out.push((q, v, t));
        }
        out
    };
    let up = integrate(q0, tmax, 1.0);
    let down = integrate(q0 + dq, -tmax, -1.0);
    // Find the crossing: for each q on the decel branch, the accel branch's speed.
    let speed_up = |q: f64| -> (f64, f64) {
        let k = up.partition_point(|p| p.0 < q).clamp(1, up.len() - 1);
        let (a, b) = (up[k - 1], up[k]);
        let w = (q - a.0) / (b.0 - a.0);
        (a.1 + w * (b.1 - a.1), a.2 + w * (b.2 - a.2))
    };
    let mut best = None;
    for w in down.windows(2) {
        let (q, v_down, t_down) = w[0];
        if q > up.last().unwrap().0 || q < q0 {
            continue;
        }
        let (v_up, t_up) = speed_up(q);
        if v_up >= v_down {
            best = Some(t_up + t_down);
        } else if best.is_some() {
            break;
        }
    }
    let t_brute = best.expect("branches cross");
    assert!(rel(t_cotopp, t_brute) < 1e-5, "cotopp {t_cotopp} vs brute force {t_brute}");
}

#[test]
fn viscous_friction_is_handled_exactly() {
    // m·s̈ + k·ṡ within ±F (velocity-dependent, the d·ṡ term), plus |ṡ²| ≤ 6 (a
    // zero-inertia speed limit) on a line of length 3: the reference is an independent
    // reachability solve on a grid 400× finer.
    let co = |_s: f64| vec![[1.0, 0.0, 0.0, 0.8], [0.0, 1.0, 0.0, 0.0]];
    let (lo, hi) = ([-2.0, -6.0], [2.0, 6.0]);
    let c = constraints(&co, &lo, &hi, 0.0, 3.0, 500);
    let t = cotopp_time(&c, 0.0, 0.0);
    let brute = reachability_time(&co, &lo, &hi, 0.0, 3.0, 0.0, 0.0, 200_000);
    assert!(rel(t, brute) < 2e-4, "{t} vs {brute}");
    // Analytic check of the accelerating arc: ṡ(t) = (F/k)(1 − e^{−kt/m}) until the cap.
    let p = topp::solve(&c, 0.0, 0.0, &Default::default()).unwrap();
    let tr = Trajectory::from_profile(&p).unwrap();
    let smp = tr.sample(0.5);
    let exact = 2.0 / 0.8 * (1.0 - (-0.8_f64 * 0.5).exp());
    assert!((smp.sd - exact).abs() < 1e-6, "{} vs {exact}", smp.sd);
}

#[test]
fn zero_inertia_point_matches_reachability() {
    // Constraint 1's inertia a = (s − 0.5) changes sign where it caps the MVC; the
    // paper's method assumes M̂ ≠ 0 and cannot pass such a point.
    let co = |s: f64| vec![[s - 0.5, 1.0, 0.2, 0.0], [1.0, 0.3 * (3.0 * s).sin(), 0.0, 0.0]];
    let (lo, hi) = ([-1.0, -1.5], [1.0, 1.5]);
    let c = constraints(&co, &lo, &hi, 0.0, 1.0, 1000);
    let p = topp::solve(&c, 0.0, 0.0, &Default::default()).unwrap();
    let t = Trajectory::from_profile(&p).unwrap().duration;
    let brute = reachability_time(&co, &lo, &hi, 0.0, 1.0, 0.0, 0.0, 200_000);
    assert!(rel(t, brute) < 5e-4, "{t} vs {brute}");
    assert!(p.switches.iter().any(|s| s.kind != SwitchKind::Intersection), "{:?}", p.switches);
}

#[test]
fn profile_follows_a_velocity_limit_along_the_mvc() {
    // |s̈| ≤ 1 and a speed limit x ≤ m(s) = 0.3 + 4(s − 0.5)² (zero-inertia, a smooth dip).
    // Exact solution: accelerate (x = 2s) to where it meets m at s_a, follow m while
    // |m'/2| ≤ 1, leave on the decelerating parabola x = 2(1 − s) at s_b.
    let mvc = |s: f64| 0.3 + 4.0 * (s - 0.5) * (s - 0.5);
    let co = move |s: f64| vec![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0 / mvc(s), 0.0, 0.0]];
    let (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
    let c = constraints(&co, &lo, &hi, 0.0, 1.0, 800);
    let p = topp::solve(&c, 0.0, 0.0, &Default::default()).unwrap();
    let t = Trajectory::from_profile(&p).unwrap().duration;
    let s_a = (6.0 - (36.0_f64 - 20.8).sqrt()) / 8.0; // 2s = m(s)
    let s_b = (2.0 + (4.0_f64 + 11.2).sqrt()) / 8.0; // 2(1 − s) = m(s)
    let arc = |s: f64| 0.5 * (2.0 * (s - 0.5) / 0.3_f64.sqrt()).asinh(); // ∫ ds/√m
    let exact = (2.0 * s_a).sqrt() + arc(s_b) - arc(s_a) + (2.0 * (1.0 - s_b)).sqrt();
    assert!(rel(t, exact) < 1e-5, "{t} vs {exact}");
    let arcs: Vec<_> = p.switches.iter().filter(|s| s.kind == SwitchKind::MvcArc).collect();
    assert_eq!(arcs.len(), 2, "{:?}", p.switches);
    assert!((arcs[0].s - s_a).abs() < 2e-3 && (arcs[1].s - s_b).abs() < 2e-3, "{arcs:?} vs {s_a} {s_b}");
}

#[test]
fn tangent_switch_point_matches_reachability() {
    // Two joints whose torques share a velocity term: the MVC comes from pairs of torque
    // bounds (α = β on it), so it can only be touched, and a dip forces a tangent point.
    let co = |s: f64| {
        let k = 1.0 + 3.0 * (-40.0 * (s - 0.55) * (s - 0.55)).exp();
        vec![[1.0, 0.2 * k, 0.1, 0.0], [-0.6, k, 0.0, 0.0]]
    };
    let (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
    let c = constraints(&co, &lo, &hi, 0.0, 1.0, 1000);
    let p = topp::solve(&c, 0.0, 0.0, &Default::default()).unwrap();
    let t = Trajectory::from_profile(&p).unwrap().duration;
    let brute = reachability_time(&co, &lo, &hi, 0.0, 1.0, 0.0, 0.0, 200_000);
    assert!(rel(t, brute) < 2e-4, "{t} vs {brute}");
    assert!(p.switches.iter().any(|s| s.kind == SwitchKind::Tangent), "{:?}", p.switches);
}

#[test]
fn convergence_is_fast_in_the_grid() {
    let co = |s: f64| vec![[1.0 + 0.5 * (2.0 * s).sin(), 0.4 * s.cos(), 0.3 * s, 0.0], [0.2 * s - 0.1, 1.0, 0.0, 0.0]];
    let (lo, hi) = ([-1.0, -0.8], [1.2, 0.8]);
    let t = |n| cotopp_time(&constraints(&co, &lo, &hi, 0.0, 1.0, n), 0.0, 0.0);
    let (t1, t2, t3) = (t(100), t(400), t(1600));
    // Error shrinks at least quadratically: 16× per 4× refinement would be h², we ask 8×.
    assert!((t2 - t3).abs() * 8.0 < (t1 - t3).abs().max(1e-13), "{t1} {t2} {t3}");
}

#[test]
fn infeasible_at_rest_names_s() {
    // Two joints pull against each other: u ≤ 1 − 2s and u ≥ 2s − 1, empty for s > 0.5.
    let co = |s: f64| vec![[1.0, 0.0, 2.0 * s, 0.0], [1.0, 0.0, -2.0 * s, 0.0]];
    let c = constraints(&co, &[-1.0, -1.0], &[1.0, 1.0], 0.0, 1.0, 100);
    match topp::solve(&c, 0.0, 0.0, &Default::default()) {
        Err(ToppError::InfeasibleAtRest { s, .. }) => assert!((s - 0.5).abs() <= 0.011, "{s}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn infeasible_at_rest_names_the_first_such_s_on_a_fine_grid() {
    // Empty at rest on 0.2 < s < 0.21 and beyond s = 0.8; on 6 000 intervals the nodes'
    // maximum velocities are found in parts, and the error still names the first.
    let f = |s: f64| if (0.2..0.21).contains(&s) || s > 0.8 { 1.5 } else { 0.0 };
    let co = move |s: f64| vec![[1.0, 0.0, f(s), 0.0], [1.0, 0.0, -f(s), 0.0]];
    let c = constraints(&co, &[-1.0, -1.0], &[1.0, 1.0], 0.0, 1.0, 6000);
    match topp::solve(&c, 0.0, 0.0, &Default::default()) {
        Err(ToppError::InfeasibleAtRest { s, .. }) => assert!((0.2..0.21).contains(&s), "{s}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_coefficients_are_rejected_not_propagated() {
    let co = |s: f64| vec![[1.0, 0.0, if s > 0.5 { f64::NAN } else { 0.0 }, 0.0]];
    let c = constraints(&co, &[-1.0], &[1.0], 0.0, 1.0, 10);
    assert!(
        matches!(topp::solve(&c, 0.0, 0.0, &Default::default()), Err(ToppError::NonFinite { s, constraint: 0 }) if s == 0.6)
    );
    let co = |_s: f64| vec![[1.0, 0.0, 0.0, 0.0]];
    let c = constraints(&co, &[1.0], &[-1.0], 0.0, 1.0, 10);
    assert!(matches!(topp::solve(&c, 0.0, 0.0, &Default::default()), Err(ToppError::BadInput(_))));
}

#[test]
fn end_velocity_above_the_mvc_is_an_error() {
    let co = |_s: f64| vec![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
    let c = constraints(&co, &[-1.0, -1.0], &[1.0, 1.0], 0.0, 1.0, 10);
    assert!(matches!(topp::solve(&c, 0.0, 4.0, &Default::default()), Err(ToppError::BoundaryVelocity { .. })));
}

/// Rest to rest along length `l` with s̈ + k·ṡ within ±f (a mass with viscous
/// friction and a bounded force): full force, then full braking, in closed form.
/// Accelerating from rest ṡ = (f/k)(1 − e^{−kt}); braking from ṡ = v it stops in
/// ln(1 + kv/f)/k after v/k − (f/k²)·ln(1 + kv/f). The switch by bisection.
fn viscous_rest_to_rest_time(l: f64, k: f64, f: f64) -> f64 {
    let run = |t: f64| (f / k) * t - (f / (k * k)) * (1.0 - (-k * t).exp());
    let speed = |t: f64| (f / k) * (1.0 - (-k * t).exp());
    let brake = |v: f64| v / k - (f / (k * k)) * (1.0 + k * v / f).ln();
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if run(mid) + brake(speed(mid)) < l { lo = mid } else { hi = mid }
    }
    lo + (1.0 + k * speed(lo) / f).ln() / k
}

#[test]
fn viscous_friction_from_rest_converges_fast() {
    // From rest dx/ds = 2s̈ has a √x term (k·ṡ), which RK4 in s and a cubic timing
    // law miss: T converged at first order, 2.9e-9 off at N = 1000. Now the steps
    // next to rest are integrated in time, the step from rest has knots at 1/64,
    // 1/16 and 1/4 of it, and the intervals next to rest are timed with that term:
    // 7e-12 at N = 1000, and less at every finer grid.
    let (l, k, f) = (3.0, 0.8, 2.0);
    let exact = viscous_rest_to_rest_time(l, k, f);
    let co = |_s: f64| vec![[1.0, 0.0, 0.0, k]];
    let err = |n: usize| (cotopp_time(&constraints(&co, &[-f], &[f], 0.0, l, n), 0.0, 0.0) - exact) / exact;
    let e: Vec<f64> = [250, 500, 1000, 2000].into_iter().map(err).collect();
    assert!(e.windows(2).all(|w| w[1].abs() < w[0].abs()), "errors {e:?} (T = {exact})");
    assert!(e[2].abs() < 2e-11, "errors {e:?} (T = {exact})");
}

#[test]
fn limits_at_the_end_of_double_precision_are_refused_by_both_solvers() {
    // |m·s̈| ≤ F with F so small that ṡ² ≤ 2(F/m)L stays near 1e-301 (a force limit of
    // 1e-300 N, as a scale of 1e-300 would give): both solvers refuse it, naming the
    // speed; at 1e-180 N (ṡ² about 1e-180) both still plan, and agree with 2√(L/a).
    let (l, m) = (2.5, 3.0);
    let co = move |_s: f64| vec![[m, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
    for (f, x_max, plans) in [(1e-300, 1e-301, false), (1e-180, 1e-180, true)] {
        let c = constraints(&co, &[-f, -x_max], &[f, x_max], 0.0, l, 50);
        let pp = topp::solve(&c, 0.0, 0.0, &Default::default());
        let ra = topp::reachability::solve(&c, 0.0, 0.0);
        if plans {
            let t = Trajectory::from_profile(&pp.unwrap()).unwrap().duration;
            let exact = 2.0 * (l / (f / m)).sqrt();
            assert!(rel(t, exact) < 1e-9, "{t} vs {exact}");
            assert!(ra.is_ok(), "{ra:?}");
            continue;
        }
        for r in [pp.map(|_| ()), ra.map(|_| ())] {
            match r {
                Err(ToppError::BadInput(msg)) => {
                    assert!(msg.contains("at most ṡ = ") && msg.contains("double precision"), "{msg}")
                }
                other => panic!("{other:?}"),
            }
        }
    }
}

#[test]
fn ramps_from_and_to_rest_shorter_than_s_resolves_keep_the_rest_at_both_ends() {
    // |s̈| ≤ A with a speed limit ṡ ≤ V on [s0, s0 + 1]: T = 1/V + V/A. The ramps are
    // V²/(2A) long: at A = 1e15, 5e-16, under the 1e-12 below which the envelope drops
    // a piece (the profile started on the speed limit: ṡ = 1 at t = 0, a plan that
    // fails its audit); at 1e18 and beyond, under one ulp of s = 1 too (it ended on
    // the speed limit), and of s = 5 or 1e6 at the start, where a ramp one ulp long
    // overshot the limit 42-fold. A ramp at an end is kept, one ulp long at least, its
    // s̈ the mean that stops it there (within A), its speed within V.
    let v = 1.0;
    for (s0, a) in [(0.0, 1e15), (0.0, 1e18), (0.0, 1e30), (5.0, 1e18), (-7.0, 1e20), (1e6, 1e12)] {
        let co = |_s: f64| vec![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
        let c = constraints(&co, &[-a, f64::NEG_INFINITY], &[a, v * v], s0, s0 + 1.0, 100);
        let p = topp::solve(&c, 0.0, 0.0, &Default::default()).unwrap();
        let (first, last) = (p.knots[0], *p.knots.last().unwrap());
        let case = format!("s0 = {s0}, A = {a}");
        assert_eq!((first.s, first.x, last.s, last.x), (s0, 0.0, s0 + 1.0, 0.0), "{case}: {:?}", &p.knots[..3]);
        let t = Trajectory::from_profile(&p).unwrap();
        // Each ramp takes at most two ulps of s at ṡ ≤ V more than its own.
        let ulp = (s0.abs() + 1.0) * f64::EPSILON;
        let exact = 1.0 / v + v / a;
        assert!(t.duration >= exact * (1.0 - 1e-15) && t.duration <= exact + 4.0 * ulp / v, "{case}: {}", t.duration);
        for at in [0.0, t.duration] {
            let end = t.sample(at);
            assert!(end.sd == 0.0 && end.sdd.abs() <= a * (1.0 + 1e-12), "{case}, t = {at}: {end:?}");
        }
        let fastest = (0..=20_000).map(|k| t.sample(t.duration * k as f64 / 2e4).sd).fold(0.0, f64::max);
        assert!(fastest <= v * (1.0 + 1e-12), "{case}: ṡ up to {fastest}");
        let mid = t.sample(0.5 * t.duration);
        assert!((mid.sd - v).abs() < 1e-12 && (mid.s - s0 - 0.5).abs() < 1e-9, "{case}: {mid:?}");
    }
}
