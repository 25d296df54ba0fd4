//! Kinematics and dynamics of the arm model, checked against independent computations.

use cotopp::math::{JVec, Mat3, Vec3};
use cotopp::robot::chain::{Chain, ChainFrames};
use cotopp::robot::dh::{self, Dh};
use cotopp::robot::dynamics::{mass_geometry, mass_matrix, rnea};
use cotopp::robot::ik::{self, IkOptions, Target};
use cotopp::robot::kinematics::{forward, jacobian, velocity_product};
use cotopp::robot::{JointKind, Link, Robot, panda, puma560, puma560_3dof, ur5e};

fn q6(v: [f64; 6]) -> JVec {
    let mut q = JVec::zeros();
    for i in 0..6 {
        q[i] = v[i];
    }
    q
}

/// Six joints in the general form, nothing like DH: joint frames at random poses, axes
/// in random directions, joints 2 and 5 prismatic, full random inertia tensors, a
/// flange and a tool offset — for every check below that holds for any chain.
fn general_robot() -> Robot {
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut unit = || loop {
        let v = Vec3::new(rnd(), rnd(), rnd());
        if v.norm() > 0.3 && v.norm() < 1.0 {
            return v.normalize();
        }
    };
    let mut rnd2 = {
        let mut y = 0x2545_F491_4F6C_DD1Du64;
        move || {
            y ^= y << 13;
            y ^= y >> 7;
            y ^= y << 17;
            (y >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    };
    let links = (0..6)
        .map(|j| {
            let a = unit();
            let rot = cotopp::math::axis_rotation(&unit(), 1.3 * rnd2());
            let m = Mat3::new(rnd2(), rnd2(), rnd2(), rnd2(), rnd2(), rnd2(), rnd2(), rnd2(), rnd2());
            Link {
                origin_position: Vec3::new(0.3 * rnd2(), 0.3 * rnd2(), 0.3 * rnd2()),
                origin_rotation: rot,
                axis: a,
                kind: if j == 1 || j == 4 { JointKind::Prismatic } else { JointKind::Revolute },
                offset: 0.2 * rnd2(),
                mass: 1.0 + rnd2().abs() * 3.0,
                com: Vec3::new(0.1 * rnd2(), 0.1 * rnd2(), 0.1 * rnd2()),
                inertia: m * m.transpose() * 0.05 + Mat3::identity() * 0.01,
                jm: 1e-4,
                gear: 20.0,
                ..Link::default()
            }
        })
        .collect();
    Robot {
        name: "general".into(),
        links,
        base_position: Vec3::new(0.1, -0.2, 0.3),
        base_rotation: cotopp::math::rot_z(0.3) * cotopp::math::rot_x(0.2),
        flange_position: Vec3::new(0.05, 0.0, 0.1),
        flange_rotation: cotopp::math::rot_y(0.4),
        tool_position: Vec3::new(0.0, 0.02, 0.07),
        tool_rotation: cotopp::math::rot_x(-0.3),
    }
}

const CONFIGS: [[f64; 6]; 3] =
    [[0.3, -0.4, 0.9, 0.2, -0.7, 1.1], [1.2, -0.16, -3.4, 0.9, 1.0, -2.6], [-1.0, 0.7, -1.5, -0.5, 0.4, 0.3]];

#[test]
fn jacobian_matches_finite_differences_of_forward_kinematics() {
    for robot in [puma560().with_base(Vec3::new(0.1, 1.0, -0.2), cotopp::math::rot_z(0.4)), general_robot()] {
        for c in CONFIGS {
            let q = q6(c);
            let j = jacobian(&robot, &forward(&robot, &q));
            for k in 0..6 {
                let e = 1e-6;
                let (mut qp, mut qm) = (q, q);
                qp[k] += e;
                qm[k] -= e;
                let (fp, fm) = (forward(&robot, &qp), forward(&robot, &qm));
                let dp = (fp.tool_pos - fm.tool_pos) / (2.0 * e);
                // Angular: the rotation vector of R(q+e)·R(q−e)ᵀ over 2e.
                let dw = cotopp::math::rotation_vector(&(fp.tool_rot * fm.tool_rot.transpose())) / (2.0 * e);
                for r in 0..3 {
                    assert!((j[(r, k)] - dp[r]).abs() < 1e-8, "lin {r},{k}: {} vs {}", j[(r, k)], dp[r]);
                    assert!((j[(r + 3, k)] - dw[r]).abs() < 1e-8, "ang {r},{k}");
                }
            }
        }
    }
}

#[test]
fn velocity_product_is_the_time_derivative_of_jacobian_times_rates() {
    // J̇q̇ = d/dt (J(q(t))·q̇) along q(t) = q + t·q̇ at t = 0.
    let qd = q6([0.7, -1.1, 0.4, 2.0, -0.9, 1.3]);
    for (robot, c) in [puma560(), general_robot()].into_iter().flat_map(|r| CONFIGS.map(|c| (r.clone(), c))) {
        let q = q6(c);
        let e = 1e-6;
        let v = |t: f64| jacobian(&robot, &forward(&robot, &(q + qd * t))) * qd;
        let fd = (v(e) - v(-e)) / (2.0 * e);
        let (lin, ang) = velocity_product(&forward(&robot, &q), &qd);
        for r in 0..3 {
            assert!((lin[r] - fd[r]).abs() < 1e-6 && (ang[r] - fd[r + 3]).abs() < 1e-6, "{lin:?} {ang:?} vs {fd:?}");
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for robot in [puma560(), puma560_3dof(), general_robot(), ur5e(), panda()] {
        for c in CONFIGS {
            let m = mass_matrix(&robot, &forward(&robot, &q6(c)));
            assert!((&m - m.transpose()).abs().max() < 1e-10 * m.abs().max(), "{m}");
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "{eig}");
        }
    }
}

/// Kinetic (armature included) and potential energy of the arm at (q, q̇).
fn energy(robot: &Robot, q: &JVec, qd: &JVec, g: &Vec3) -> f64 {
    let f = forward(robot, q);
    let m = mass_matrix(robot, &f);
    let act = robot.active_joints();
    let v = nalgebra::DVector::from_iterator(act.len(), act.iter().map(|&j| qd[j]));
    let geo = mass_geometry(robot, &f);
    let pot: f64 = robot.links.iter().enumerate().map(|(j, l)| -l.mass * g.dot(&geo.com[j])).sum();
    0.5 * v.dot(&(&m * &v)) + pot
}

#[test]
fn inverse_dynamics_balances_energy_along_a_motion() {
    // Power in = rate of change of energy: τ·q̇ = dE/dt. This checks the Coriolis and
    // gravity terms of RNEA against the mass matrix and the link heights alone.
    let g = Vec3::new(0.0, 0.0, -9.81);
    for robot in [puma560(), puma560_3dof(), general_robot(), ur5e(), panda()] {
        let act = robot.active_joints();
        let traj = |t: f64| -> (JVec, JVec, JVec) {
            let (mut q, mut qd, mut qdd) = (JVec::zeros(), JVec::zeros(), JVec::zeros());
            for &j in act.iter() {
                let (a, w, p) = (0.6 + 0.1 * j as f64, 1.3 + 0.4 * j as f64, 0.2 * j as f64);
                q[j] = CONFIGS[0][j % 6] + a * (w * t + p).sin();
                qd[j] = a * w * (w * t + p).cos();
                qdd[j] = -a * w * w * (w * t + p).sin();
            }
            (q, qd, qdd)
        };
        for t in [0.0, 0.37, 1.1] {
            let (q, qd, qdd) = traj(t);
            let f = forward(&robot, &q);
            let tau = rnea(&robot, &f, &mass_geometry(&robot, &f), &qd, &qdd, &g);
            let power: f64 = act.iter().map(|&j| tau[j] * qd[j]).sum();
            let e = 1e-5;
            let (qp, qdp, _) = traj(t + e);
            let (qm, qdm, _) = traj(t - e);
            let de = (energy(&robot, &qp, &qdp, &g) - energy(&robot, &qm, &qdm, &g)) / (2.0 * e);
            assert!((power - de).abs() < 1e-5 * (1.0 + power.abs()), "{}: {power} vs {de}", robot.name);
        }
    }
}

#[test]
fn single_link_pendulum_matches_the_textbook_formula() {
    // One link of length a, point-like mass m at its tip region: τ = (I + m r² + Jm G²)q̈ + m g r cos q.
    let link = Link {
        mass: 2.0,
        com: Vec3::new(-0.2, 0.0, 0.0), // in the DH frame at the tip: r = 0.3 from the joint axis
        inertia: nalgebra::Matrix3::from_diagonal(&Vec3::new(0.01, 0.02, 0.03)),
        ..puma560().links[0].clone()
    };
    let robot = dh::robot("pendulum", &[(Dh { d: 0.0, a: 0.5, alpha: 0.0 }, link)]);
    // Joint axis is z of the base: rotate the base so that gravity acts in the link plane.
    let robot = robot.with_base(Vec3::zeros(), cotopp::math::rot_x(std::f64::consts::FRAC_PI_2));
    let l = &robot.links[0];
    let (q, qd, qdd) = (0.4, 0.7, -1.3);
    let f = forward(&robot, &q6([q, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let mut v = JVec::zeros();
    v[0] = qd;
    let mut a = JVec::zeros();
    a[0] = qdd;
    let tau = rnea(&robot, &f, &mass_geometry(&robot, &f), &v, &a, &Vec3::new(0.0, 0.0, -9.81))[0];
    let r = 0.3;
    let expect = (0.03 + l.mass * r * r + l.armature()) * qdd + l.mass * 9.81 * r * q.cos();
    assert!((tau - expect).abs() < 1e-12, "{tau} vs {expect}");
}

#[test]
fn ik_reaches_targets_and_reports_why_it_cannot() {
    let robot = puma560_3dof();
    let seed = q6([69f64.to_radians(), -9f64.to_radians(), -196f64.to_radians(), 0.0, 0.0, 0.0]);
    let target = Vec3::new(0.22, 0.16, 0.22);
    let q = ik::solve(&robot, &Target::Point(target), &seed, &IkOptions::default()).unwrap();
    assert!((forward(&robot, &q).tool_pos - target).norm() < 1e-12);
    // Nearest solution: it stays on the seed's branch.
    assert!((q - seed).amax() < 0.3, "{q:?}");
    // Out of reach: a clear error, not a NaN.
    let far = ik::solve(&robot, &Target::Point(Vec3::new(3.0, 0.0, 0.5)), &seed, &IkOptions::default());
    assert!(matches!(far, Err(ik::IkError::NoConvergence { .. }) | Err(ik::IkError::Singular { .. })), "{far:?}");
    // A reachable point whose solution near the seed breaks a joint limit.
    let mut tight = robot.clone();
    tight.links[2].q_min = -3.0;
    let lim = ik::solve(&tight, &Target::Point(target), &seed, &IkOptions::default());
    assert!(matches!(lim, Err(ik::IkError::JointLimit { joint: 3, .. })), "{lim:?}");
}

#[test]
fn ik_from_a_seed_that_fails_finds_the_solution_within_the_limits_nearest_it() {
    // The PUMA 560's three joints at a point in reach: Newton from the zero pose lands
    // on a branch with joint 2 outside [-45°, 225°] (the error a script without a seed
    // got at s = 0). Joints 1 and 3 widened to ±350°: two branches within the limits,
    // in several turns each, to choose from.
    let mut robot = puma560_3dof();
    for j in [0, 2] {
        (robot.links[j].q_min, robot.links[j].q_max) = ((-350f64).to_radians(), 350f64.to_radians());
    }
    let chain = Chain::new(&robot);
    let target = Target::Point(Vec3::new(0.22, 0.16, 0.22));
    let (opt, zero) = (IkOptions::default(), JVec::zeros());
    let plain = ik::solve(&robot, &target, &zero, &opt);
    assert!(matches!(plain, Err(ik::IkError::JointLimit { joint: 2, .. })), "{plain:?}");
    let q = ik::solve_near(&chain, &target, &zero, &opt, &mut ik::IkData::default()).unwrap();
    assert!((forward(&robot, &q).tool_pos - Vec3::new(0.22, 0.16, 0.22)).norm() < 1e-12);
    ik::check_limits(&chain, &q).unwrap();
    // Every solution within the limits, found apart from it (Newton from every 30°
    // of the joint box, each turned by whole turns wherever that stays within the
    // limits), is at least as far from the seed.
    let turns = |v: f64, lo: f64, hi: f64| {
        (-2..=2).map(move |k| v + f64::from(k) * std::f64::consts::TAU).filter(move |w| (lo..=hi).contains(w))
    };
    let mut nearest = f64::INFINITY;
    let steps: Vec<f64> = (0..12).map(|k| (-180.0 + 30.0 * f64::from(k)).to_radians()).collect();
    for &a in &steps {
        for &b in &steps {
            for &c in &steps {
                let Ok(p) = ik::solve(&robot, &target, &q6([a, b, c, 0.0, 0.0, 0.0]), &opt) else { continue };
                let per_joint: Vec<f64> = (0..3)
                    .map(|j| {
                        let (lo, hi) = chain.limits[j];
                        turns(p[j], lo, hi).map(|w| w * w).fold(f64::INFINITY, f64::min)
                    })
                    .collect();
                nearest = nearest.min(per_joint.iter().sum());
            }
        }
    }
    assert!(nearest.is_finite(), "no solution within the limits from the grid");
    let d = q.norm_squared();
    assert!(d <= nearest * (1.0 + 1e-9), "|q − seed|² = {d}, a solution at {nearest}");
    // A seed that converges keeps its own branch (the paper's seed: as ik::solve).
    let seed = q6([69f64.to_radians(), -9f64.to_radians(), -196f64.to_radians(), 0.0, 0.0, 0.0]);
    let near = ik::solve_near(&chain, &target, &seed, &opt, &mut ik::IkData::default()).unwrap();
    assert_eq!(near, ik::solve(&robot, &target, &seed, &opt).unwrap());
    // Out of reach from anywhere: the seed's error, and how many other starts failed.
    let far = ik::solve_near(&chain, &Target::Point(Vec3::new(3.0, 0.0, 0.5)), &zero, &opt, &mut Default::default());
    match far {
        Err(ik::IkError::NoneNear { starts, .. }) => assert_eq!(starts, ik::RESTARTS),
        other => panic!("{other:?}"),
    }
}

/// Robots whose locked joints sit at the start, in the middle and at the end of the
/// chain, with tool offsets and a turned base, for the moving-joint form's tests.
fn locked_variants() -> Vec<Robot> {
    let tool = |mut r: Robot| {
        r.tool_position = Vec3::new(0.02, -0.03, 0.11);
        r.tool_rotation = cotopp::math::rot_y(0.3) * cotopp::math::rot_x(-0.2);
        r.with_base(Vec3::new(0.1, 1.0, -0.2), cotopp::math::rot_z(0.4) * cotopp::math::rot_x(0.1))
    };
    let mut first = puma560();
    first.links[0].locked = Some(0.4);
    let mut middle = puma560();
    middle.links[2].locked = Some(-1.1);
    middle.links[3].locked = Some(0.5);
    middle.links[1].offset = 0.2;
    let mut tail = puma560_3dof();
    tail.links[4].locked = Some(0.7);
    // The general chain with a prismatic and a revolute joint locked.
    let mut general = general_robot();
    general.links[1].locked = Some(0.15);
    general.links[3].locked = Some(-0.6);
    vec![
        puma560(),
        puma560_3dof(),
        tool(puma560_3dof()),
        tool(first),
        tool(middle),
        tool(tail),
        general_robot(),
        general,
    ]
}

/// The configuration `c` with every locked joint at its locked value.
fn at_locks(robot: &Robot, c: [f64; 6]) -> JVec {
    let mut q = q6(c);
    for (j, l) in robot.links.iter().enumerate() {
        if let Some(v) = l.locked {
            q[j] = v;
        }
    }
    q
}

#[test]
fn moving_joint_form_equals_the_full_chain() {
    // Kinematics, Jacobian, J̇q̇ and the three fused path passes of the reduced chain
    // against the full DH chain's forward kinematics and three separate RNEA calls.
    let g = Vec3::new(0.3, -0.2, -9.81);
    for robot in locked_variants() {
        let chain = Chain::new(&robot);
        let act = robot.active_joints();
        assert_eq!(chain.len(), act.len());
        for c in CONFIGS {
            let q = at_locks(&robot, c);
            let full = forward(&robot, &q);
            let mut fr = ChainFrames::default();
            chain.forward(&q, &mut fr);
            assert!(
                (fr.tool_pos - full.tool_pos).norm() < 1e-14 && (fr.tool_rot - full.tool_rot).amax() < 1e-14,
                "{}",
                robot.name
            );
            let mut jac = cotopp::math::Jacobian::zeros();
            chain.jacobian(&fr, &mut jac);
            assert!((jac - jacobian(&robot, &full)).amax() < 1e-14, "{}", robot.name);
            let (mut dq, mut ddq) = (JVec::zeros(), JVec::zeros());
            for &j in act.iter() {
                dq[j] = 0.3 + 0.2 * j as f64;
                ddq[j] = -0.7 + 0.5 * j as f64;
            }
            let (l0, a0) = velocity_product(&full, &dq);
            let (l1, a1) = chain.velocity_product(&fr, &dq);
            assert!((l0 - l1).norm() < 1e-13 && (a0 - a1).norm() < 1e-13, "{}", robot.name);
            let geo = mass_geometry(&robot, &full);
            let z = JVec::zeros();
            let mut bodies = cotopp::robot::chain::BodyGeometry::default();
            chain.geometry(&fr, &mut bodies);
            let [a, b, cc] = chain.rnea_path(&fr, &bodies, &dq, &ddq, &g);
            let ea = rnea(&robot, &full, &geo, &z, &dq, &Vec3::zeros());
            let eb = rnea(&robot, &full, &geo, &dq, &ddq, &Vec3::zeros());
            let ec = rnea(&robot, &full, &geo, &z, &z, &g);
            for &j in act.iter() {
                let scale = 1.0 + ea[j].abs() + eb[j].abs() + ec[j].abs();
                assert!(
                    (a[j] - ea[j]).abs() < 1e-12 * scale,
                    "{} joint {}: a {} vs {}",
                    robot.name,
                    j + 1,
                    a[j],
                    ea[j]
                );
                assert!(
                    (b[j] - eb[j]).abs() < 1e-12 * scale,
                    "{} joint {}: b {} vs {}",
                    robot.name,
                    j + 1,
                    b[j],
                    eb[j]
                );
                assert!(
                    (cc[j] - ec[j]).abs() < 1e-12 * scale,
                    "{} joint {}: c {} vs {}",
                    robot.name,
                    j + 1,
                    cc[j],
                    ec[j]
                );
            }
        }
    }
}

#[test]
fn the_ur5e_stands_where_universal_robots_says_at_zero() {
    // UR's DH table puts the flange at (a2 + a3, −(d4 + d6), d1 − d5) at q = 0.
    let p = forward(&ur5e(), &JVec::zeros()).tool_pos;
    assert!((p - Vec3::new(-0.425 - 0.3922, -0.1333 - 0.0996, 0.1625 - 0.0997)).norm() < 1e-15, "{p}");
    // …and the Panda's at (a7, 0, d1 + d3 + d5 − d_flange) pointing down, at q = 0.
    let f = forward(&panda(), &JVec::zeros());
    assert!((f.tool_pos - Vec3::new(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107)).norm() < 1e-15, "{}", f.tool_pos);
}

#[test]
fn a_prismatic_joint_out_of_its_range_is_named_in_metres() {
    let mut robot = general_robot();
    robot.links[1].q_min = -0.05;
    robot.links[1].q_max = 0.05;
    let mut q = JVec::zeros();
    q[1] = 0.07;
    let e = ik::check_limits(&Chain::new(&robot), &q).unwrap_err();
    assert_eq!(e.to_string(), "joint 2 at 0.070000 m is outside its limits [-0.0500 m, 0.0500 m]");
    q[1] = 0.0;
    q[0] = 10.0;
    robot.links[0].q_max = 3.0;
    let e = ik::check_limits(&Chain::new(&robot), &q).unwrap_err().to_string();
    assert!(e.starts_with("joint 1 at 572.958°"), "{e}");
}
