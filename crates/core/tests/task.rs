//! The cooperative-task layer: grasp map, joint paths and the torque decomposition.

use cotopp::math::{Vec3, Vec6};
use cotopp::robot::kinematics::forward;
use cotopp::task::reference::{paper1989, paper1989_6dof};
use cotopp::task::{Grasp, GraspMap, Task};

fn tasks() -> Vec<Task> {
    vec![paper1989(), paper1989_6dof()]
}

#[test]
fn load_split_reproduces_the_object_wrench_along_the_path() {
    for task in tasks() {
        let grasps: Vec<Grasp> = task.arms.iter().map(|a| a.grasp).collect();
        let gm = GraspMap::new(&grasps);
        assert_eq!(gm.rank, if grasps[0].dim() == 3 { 5 } else { 6 });
        let mut shares = vec![Vec6::zeros(); grasps.len()];
        for i in 0..=20 {
            let s = i as f64 / 20.0;
            let p = task.path.eval(s).unwrap();
            // Any wrench the path asks for: gravity, and accelerations about world z.
            let f_o = Vec6::new(0.3, -1.2, 9.81, 0.01, -0.02, 0.2 * s);
            let f_o = if grasps[0].dim() == 3 {
                // Point grasps cannot make a moment about the grasp line: project it out.
                let line = (p.rot * (grasps[1].position() - grasps[0].position())).normalize();
                let mut v = f_o;
                let m: Vec3 = f_o.fixed_rows::<3>(3).into_owned();
                v.fixed_rows_mut::<3>(3).copy_from(&(m - line * line.dot(&m)));
                v
            } else {
                f_o
            };
            let miss = gm.distribute(&p.rot, &f_o, &mut shares);
            assert!(miss.norm() < 1e-12, "s={s}: {miss:?}");
            // W·F = F_o, with W built directly in the world frame.
            let w = gm.matrix(&p.rot);
            let mut f = nalgebra::DVector::zeros(w.ncols());
            let mut c = 0;
            for (g, sh) in grasps.iter().zip(&shares) {
                for k in 0..g.dim() {
                    f[c + k] = sh[k];
                }
                c += g.dim();
            }
            let back = &w * &f;
            for r in 0..6 {
                assert!((back[r] - f_o[r]).abs() < 1e-12, "s={s} row {r}");
            }
            // Minimum norm ⟺ F has no internal (null-space) component.
            if grasps[0].dim() == 3 {
                // Point grasps: the only internal force squeezes along the grasp line.
                let d = (p.rot * (grasps[1].position() - grasps[0].position())).normalize();
                let squeeze = (f.fixed_rows::<3>(0) - f.fixed_rows::<3>(3)).dot(&d);
                assert!(squeeze.abs() < 1e-12 * (1.0 + f.norm()), "{} s={s}: squeeze {squeeze}", task.name);
            } else {
                // Rigid grasps: W has full row rank, so F must equal Wᵀ(WWᵀ)⁻¹W·F.
                let y = (&w * w.transpose()).cholesky().unwrap().solve(&(&w * &f));
                let back = w.transpose() * y;
                assert!((back - &f).norm() < 1e-12 * (1.0 + f.norm()), "{} s={s}", task.name);
            }
        }
    }
}

#[test]
fn joint_paths_reach_the_grasps_and_their_derivatives_match_finite_differences() {
    for task in tasks() {
        let n = 2000;
        let pd = task.sample(n, 1.0).unwrap();
        let h = 1.0 / n as f64;
        for (a, arm) in task.arms.iter().enumerate() {
            let jp = &pd.joints[a];
            for i in (1..n).step_by(97) {
                let p = task.path.eval(pd.s[i]).unwrap();
                let tool = forward(&arm.robot, &jp.q[i]);
                assert!((tool.tool_pos - (p.pos + p.rot * arm.grasp.position())).norm() < 1e-11);
                if let Grasp::Rigid(_, r) = arm.grasp {
                    assert!((tool.tool_rot - p.rot * r).abs().max() < 1e-11);
                }
                let fd1 = (jp.q[i + 1] - jp.q[i - 1]) / (2.0 * h);
                let fd2 = (jp.q[i + 1] - jp.q[i] * 2.0 + jp.q[i - 1]) / (h * h);
                assert!(
                    (fd1 - jp.dq[i]).amax() < 1e-5 * (1.0 + jp.dq[i].amax()),
                    "arm {a} s={}: {fd1:?} vs {:?}",
                    pd.s[i],
                    jp.dq[i]
                );
                assert!((fd2 - jp.ddq[i]).amax() < 1e-4 * (1.0 + jp.ddq[i].amax()), "arm {a} s={}", pd.s[i]);
                // Continuity: consecutive solutions are close (no branch jumps).
                assert!((jp.q[i + 1] - jp.q[i]).amax() < 10.0 * h * (1.0 + jp.dq[i].amax()));
            }
        }
    }
}

#[test]
fn torque_coefficients_equal_a_direct_evaluation() {
    // a·s̈ + b·ṡ² + c + d·ṡ at a node must equal one full Newton–Euler pass with the
    // actual joint rates, the actual object wrench and the actual friction.
    for mut task in tasks() {
        for friction in [false, true] {
            task.friction = friction;
            let pd = task.sample(200, 1.0).unwrap();
            let c = &pd.constraints;
            for &i in &[1usize, 57, 123, 199] {
                for (sd, sdd) in [(0.7, 3.1), (5.0, -40.0), (2.2, 0.0)] {
                    let guess: Vec<_> = pd.joints.iter().map(|j| j.q[i]).collect();
                    let states = task.evaluate(pd.s[i], sd, sdd, &guess, &[]).unwrap();
                    // The sampled rows evaluated at the node, as the plan evaluates them.
                    let mut rows = vec![0.0; c.k];
                    pd.rows_at(&pd.at(i, pd.s[i]), sd, sdd, 0..c.k, &[], &mut rows);
                    let mut row = 0;
                    for (a, arm) in task.arms.iter().enumerate() {
                        for j in arm.robot.active_joints() {
                            let idx = i * c.k + row;
                            let dq = pd.joints[a].dq[i][j];
                            let coul = if dq > 0.0 { pd.coulomb(row).0 } else { pd.coulomb(row).1 };
                            let tau = c.a[idx] * sdd + c.b[idx] * sd * sd + pd.rigid_c(i, row) + coul + c.d[idx] * sd;
                            // Away from reversals the solver's c already holds that Coulomb term;
                            // at one, its bounds are tightened by both signs instead.
                            let rev = (c.hi[idx] - pd.labels[row].limit).abs() > 0.0;
                            if rev {
                                assert_eq!(c.c[idx], pd.rigid_c(i, row));
                                assert!((c.hi[idx] - (pd.labels[row].limit - pd.coulomb(row).0)).abs() < 1e-12);
                                assert!((c.lo[idx] - (-pd.labels[row].limit - pd.coulomb(row).1)).abs() < 1e-12);
                            } else {
                                assert!(
                                    (c.c[idx] - (pd.rigid_c(i, row) + if friction { coul } else { 0.0 })).abs() < 1e-12
                                );
                            }
                            let direct = states[a].tau[j];
                            assert!(
                                (rows[row] - direct).abs() < 1e-9 * (1.0 + direct.abs()),
                                "rows_at, arm {} joint {}: {} vs {direct}",
                                a + 1,
                                j + 1,
                                rows[row]
                            );
                            assert!(
                                (tau - direct).abs() < 1e-9 * (1.0 + direct.abs()),
                                "{} friction={friction} arm {a} joint {j}: {tau} vs {direct}",
                                task.name
                            );
                            row += 1;
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_object_wrench_is_carried_by_both_arms() {
    // Static check at rest: total vertical grasp force = m·g, shared about the COM
    // in inverse proportion to the lever arms (0.06 and 0.09 m) — a property of the
    // minimum-norm split only in the vertical-force/tilt-moment subspace.
    let task = paper1989();
    let pd = task.sample(10, 1.0).unwrap();
    let w3: Vec<Vec6> = (0..2).map(|a| pd.grasp_wrench_terms(a, 0)[2]).collect();
    let fz = w3[0][2] + w3[1][2];
    assert!((fz - 9.81).abs() < 1e-12, "{fz}");
    // Moment balance about the COM: r1 × f1 + r2 × f2 = 0 (the object is not spun).
    let r1 = Vec3::new(0.0, -0.06, 0.0);
    let r2 = Vec3::new(0.0, 0.09, 0.0);
    let f1: Vec3 = w3[0].fixed_rows::<3>(0).into_owned();
    let f2: Vec3 = w3[1].fixed_rows::<3>(0).into_owned();
    assert!((r1.cross(&f1) + r2.cross(&f2)).norm() < 1e-12);
    assert!((f1.z - 9.81 * 0.09 / 0.15).abs() < 1e-12 && (f2.z - 9.81 * 0.06 / 0.15).abs() < 1e-12, "{f1} {f2}");
}

/// Frames a Rust user sets by hand are checked like the script's: a NaN base or tool
/// rotation, a non-rotation grasp frame or a NaN seed is refused naming the arm.
#[test]
fn non_finite_frames_are_refused_by_validate() {
    use cotopp::math::Mat3;
    let refuse = |t: &Task, words: &str| {
        let e = t.validate().expect_err("refused").to_string();
        assert!(e.contains("arm 2") && e.contains(words), "{e}");
    };
    let mut t = paper1989();
    t.arms[1].robot.base_rotation[(0, 1)] = f64::NAN;
    refuse(&t, "its base is not finite or not a rotation");
    let mut t = paper1989();
    t.arms[1].robot.tool_rotation = Mat3::identity() * 2.0;
    refuse(&t, "its tool frame is not finite or not a rotation");
    let mut t = paper1989();
    t.arms[1].robot.base_position.y = f64::INFINITY;
    refuse(&t, "its base is not finite");
    let mut t = paper1989();
    t.arms[1].grasp = Grasp::Rigid(cotopp::math::Vec3::zeros(), -Mat3::identity());
    refuse(&t, "the grasp is not finite or its orientation is not a rotation");
    let mut t = paper1989();
    t.arms[1].seed[0] = f64::NAN;
    refuse(&t, "the IK seed is not finite");
    let mut t = paper1989();
    t.arms[1].grasp_force_limit = Some(0.0);
    refuse(&t, "grasp force limit");
    paper1989().validate().unwrap();
}

/// A refined grid sampled from an earlier sampling (only its new nodes computed)
/// is the grid sampled afresh: every coefficient, bound and joint path, with
/// friction (reversal brackets, Coulomb rows) and without.
#[test]
fn refining_a_sampling_equals_sampling_the_refined_grid() {
    for mut task in tasks() {
        for friction in [false, true] {
            task.friction = friction;
            let d = task.sample(40, 1.0).unwrap();
            let mut grid = d.s.clone();
            grid.extend((5..25).filter(|&i| !d.constraints.breaks.contains(&i)).map(|i| 0.5 * (d.s[i] + d.s[i + 1])));
            grid.sort_by(f64::total_cmp);
            let refined = task.refine(&d, grid.clone(), 1.0).unwrap();
            let fresh = task.resample(grid, &d.break_brackets(), 1.0).unwrap();
            let what = format!("{} (friction {friction})", task.name);
            assert_eq!(refined.s, fresh.s, "{what}");
            assert_eq!(refined.constraints.breaks, fresh.constraints.breaks, "{what}");
            let (r, f) = (&refined.constraints, &fresh.constraints);
            for (name, x, y) in [
                ("a", &r.a, &f.a),
                ("b", &r.b, &f.b),
                ("c", &r.c, &f.c),
                ("d", &r.d, &f.d),
                ("lo", &r.lo, &f.lo),
                ("hi", &r.hi, &f.hi),
            ] {
                for (k, (u, v)) in x.iter().zip(y).enumerate() {
                    assert!((u - v).abs() <= 1e-9 * (1.0 + v.abs()), "{what}: {name}[{k}] {u} vs {v}");
                }
            }
            for (jr, jf) in refined.joints.iter().zip(&fresh.joints) {
                for i in 0..refined.s.len() {
                    let gap =
                        (jr.q[i] - jf.q[i]).amax() + (jr.dq[i] - jf.dq[i]).amax() + (jr.ddq[i] - jf.ddq[i]).amax();
                    assert!(gap < 1e-9, "{what}: node {i}: joint path off by {gap}");
                }
            }
        }
    }
}

/// The reference arms on a C² spline through four points of the paper's path, turned
/// by a rotation spline: the path's third derivative jumps at the inner knots
/// (chord length at the inner waypoints, and the middle of the rotation spline),
/// where the coefficients have kinks.
fn spline_task() -> Task {
    use cotopp::math::rot_z;
    use cotopp::task::segments::{NativePath, Orientation, Segment, Spline3};
    use std::f64::consts::PI;
    let mut task = paper1989();
    task.name = "spline".into();
    let at = |s: f64| Vec3::new(0.11 * s + 0.22, 0.33 * (PI * s / 3.0).sin() + 0.22, 0.22);
    let points: Vec<Vec3> = [0.0, 0.3, 0.7, 1.0].into_iter().map(at).collect();
    let mut path = NativePath::compose(vec![Segment::Spline(Spline3::new(&points).unwrap())]).unwrap();
    path.orientation = Orientation::spline(&[rot_z(0.0), rot_z(PI / 20.0), rot_z(PI / 6.0)]).unwrap();
    task.s_end = path.length();
    task.path = std::sync::Arc::new(path);
    task
}

/// The knots are nodes that interpolation never reaches across (a stencil there
/// would round the kink off, O(h) instead of O(h⁴)): no refinement is needed around
/// them, even on a fine grid (as nodes only, the plan added 190 at N = 1000, and took
/// a round per halving), and T at N = 1000 is T at N = 16 000.
#[test]
fn a_splines_knots_are_nodes_that_bound_the_interpolation() {
    use cotopp::plan::{PlanOptions, plan};
    let task = spline_task();
    let knots = task.path.knots();
    assert_eq!(knots.len(), 3, "{knots:?}");
    for friction in [false, true] {
        let mut task = task.clone();
        task.friction = friction;
        let d = task.sample(1000, 1.0).unwrap();
        for x in &knots {
            let i = d.s.binary_search_by(|v| v.total_cmp(x)).unwrap_or_else(|_| panic!("no node at knot {x}"));
            assert!(d.constraints.kinks.contains(&i), "knot {x} (node {i}) is not a stencil boundary");
        }
        let mut t = Vec::new();
        for grid in [1000, 4000, 16_000] {
            let p = plan(&task, &PlanOptions { grid, ..Default::default() }).unwrap();
            assert!(p.fallback.is_none(), "N = {grid}: {:?}", p.fallback);
            let sampled = task.sample(grid, 1.0).unwrap().s.len();
            assert_eq!(p.dynamics.s.len(), sampled, "friction {friction}, N = {grid}: the plan refined the grid");
            t.push(p.duration());
        }
        assert!(((t[0] - t[2]) / t[2]).abs() < 1e-7, "friction {friction}: T {t:?}");
    }
}

#[test]
fn a_sampling_without_internal_forces_has_the_same_rows_and_none_of_them() {
    for task in tasks() {
        let m = task.internal_dim();
        assert!(m > 0);
        let (with, without) = (task.sample(40, 1.0).unwrap(), task.sample_with(40, 1.0, false).unwrap());
        assert_eq!((with.internal_dim(), without.internal_dim()), (m, 0));
        let (a, b) = (&with.constraints, &without.constraints);
        assert_eq!((&a.a, &a.b, &a.c, &a.d, &a.lo, &a.hi), (&b.a, &b.b, &b.c, &b.d, &b.lo, &b.hi));
        assert_eq!(without.with_free_internal_forces().m, 0);
        assert_eq!(with.with_free_internal_forces().m, m);
        // A refinement keeps what it refines: with its internal forces or without.
        let finer: Vec<f64> = (0..=80).map(|i| i as f64 / 80.0).collect();
        let (rw, rn) = (task.refine(&with, finer.clone(), 1.0).unwrap(), task.refine(&without, finer, 1.0).unwrap());
        assert_eq!((rw.internal_dim(), rn.internal_dim()), (m, 0));
        assert_eq!(rw.constraints.c, rn.constraints.c);
    }
}

/// The reference path over s in [s0, s0 + len] (P(s) = paper path at (s − s0)/len).
fn rescaled(s0: f64, len: f64) -> Task {
    use cotopp::task::path::{FnPath, PaperPath};
    let mut t = paper1989();
    t.path = std::sync::Arc::new(FnPath(move |s: f64| {
        let p = PaperPath.point((s - s0) / len);
        cotopp::task::PathPoint {
            dpos: p.dpos / len,
            ddpos: p.ddpos / (len * len),
            omega: p.omega / len,
            domega: p.domega / (len * len),
            ..p
        }
    }));
    (t.s_start, t.s_end) = (s0, s0 + len);
    t
}

#[test]
fn any_s_range_the_solvers_resolve_plans_alike_and_a_shorter_one_is_refused() {
    use cotopp::{PlanError, PlanOptions, plan};
    // Both solvers (the reachability solver's box of ṡ² ≤ 10⁹ bounded the long
    // ranges, where ṡ ~ 10⁹ / T: T 10⁵ times too long, no error).
    for algorithm in [cotopp::Solver::PhasePlane, cotopp::Solver::Reachability] {
        let opt = PlanOptions { grid: 4000, algorithm, ..Default::default() };
        let reference = plan(&paper1989(), &opt).unwrap().duration();
        for (s0, len) in [(0.0, 1e-5), (0.0, 1e-3), (0.0, 1e3), (0.0, 1e9), (-2.0, 0.5), (1e3, 1.0)] {
            let t = plan(&rescaled(s0, len), &opt).unwrap().duration();
            // The reachability solver takes ṡ² in a unit of its own, not s̈: over 10⁹
            // of s, s̈ is 10⁻⁹ of ṡ² there, near its LPs' tolerances (1.5e-8 measured).
            let tol = if algorithm == cotopp::Solver::Reachability && len >= 1e9 { 1e-7 } else { 1e-9 };
            assert!(
                (t - reference).abs() < tol * reference,
                "{algorithm:?} [{s0}, {s0} + {len}]: T = {t} against {reference}"
            );
        }
    }
    let opt = PlanOptions { grid: 4000, ..Default::default() };
    // Below 1e-6 of 1 + |s|: plans there come out wrong (an empty profile at 1e-14).
    for (s0, len) in [(0.0, 1e-7), (0.0, 1e-14), (1e4, 1e-3)] {
        match plan(&rescaled(s0, len), &opt) {
            Err(PlanError::Task(e)) => {
                assert!(e.to_string().contains("long, shorter than 1e-6·(1 + its largest |s|)"), "{e}")
            }
            other => panic!("[{s0}, {s0} + {len}]: {:?}", other.map(|p| p.duration())),
        }
    }
}
