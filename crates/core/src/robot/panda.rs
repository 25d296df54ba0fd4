//! The Franka Emika Panda, a seven-joint arm, to its flange (no hand).
//!
//! Sources of the numbers:
//! - kinematics: the joint frames of Franka's documented Denavit–Hartenberg table
//!   (Craig's convention: a = 0.0825 at joints 4 and 5 (−), 0.088 at joint 7;
//!   d = 0.333, 0.316, 0.384; the flange 0.107 beyond joint 7), as franka_ros's
//!   franka_description writes them (each joint frame = Tx(a)·Ty/Tz(d)·Rx(α) in the
//!   previous link's frame);
//! - position ranges, joint torque, speed and acceleration limits: libfranka's
//!   `include/franka/rate_limiting.h` (kMaxJointVelocity, kMaxJointAcceleration,
//!   torque limits 87 / 12 N m) and Franka's robot specifications;
//! - masses, centres of mass and inertias (about the centre, link axes): franka_ros's
//!   franka_description inertials, as distributed in example-robot-data 6.0.0
//!   (`robots/panda_description/urdf/panda.urdf`), which the Python suite loads into
//!   Pinocchio to check this preset against.
//!
//! Franka publishes no motor inertia, gear ratio or friction: none here.

use super::dh::Dh;
use super::model::{Link, Robot};
use crate::math::{Mat3, Vec3};
use std::f64::consts::FRAC_PI_2;

/// One joint: its frame in the previous link's (translation, then Rx(roll)), range,
/// limits, and its link's mass properties.
struct Row {
    xyz: [f64; 3],
    roll: f64,
    range: (f64, f64),
    torque: f64,
    speed: f64,
    accel: f64,
    mass: f64,
    com: [f64; 3],
    /// ixx, ixy, ixz, iyy, iyz, izz.
    inertia: [f64; 6],
}

/// The seven-joint Panda, base frame at panda_link0, flange at panda_link8.
pub fn panda() -> Robot {
    let rows = [
        Row {
            xyz: [0.0, 0.0, 0.333],
            roll: 0.0,
            range: (-2.8973, 2.8973),
            torque: 87.0,
            speed: 2.175,
            accel: 15.0,
            mass: 4.970684,
            com: [0.003875, 0.002081, -0.04762],
            inertia: [0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117],
        },
        Row {
            xyz: [0.0, 0.0, 0.0],
            roll: -FRAC_PI_2,
            range: (-1.7628, 1.7628),
            torque: 87.0,
            speed: 2.175,
            accel: 7.5,
            mass: 0.646926,
            com: [-0.003141, -0.02872, 0.003495],
            inertia: [0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995],
        },
        Row {
            xyz: [0.0, -0.316, 0.0],
            roll: FRAC_PI_2,
            range: (-2.8973, 2.8973),
            torque: 87.0,
            speed: 2.175,
            accel: 10.0,
            mass: 3.228604,
            com: [2.7518e-02, 3.9252e-02, -6.6502e-02],
            inertia: [0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083],
        },
        Row {
            xyz: [0.0825, 0.0, 0.0],
            roll: FRAC_PI_2,
            range: (-3.0718, -0.0698),
            torque: 87.0,
            speed: 2.175,
            accel: 12.5,
            mass: 3.587895,
            com: [-5.317e-02, 1.04419e-01, 2.7454e-02],
            inertia: [0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323],
        },
        Row {
            xyz: [-0.0825, 0.384, 0.0],
            roll: -FRAC_PI_2,
            range: (-2.8973, 2.8973),
            torque: 12.0,
            speed: 2.61,
            accel: 15.0,
            mass: 1.225946,
            com: [-1.1953e-02, 4.1065e-02, -3.8437e-02],
            inertia: [0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627],
        },
        Row {
            xyz: [0.0, 0.0, 0.0],
            roll: FRAC_PI_2,
            range: (-0.0175, 3.7525),
            torque: 12.0,
            speed: 2.61,
            accel: 20.0,
            mass: 1.666555,
            com: [6.0149e-02, -1.4117e-02, -1.0517e-02],
            inertia: [0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433],
        },
        Row {
            xyz: [0.088, 0.0, 0.0],
            roll: FRAC_PI_2,
            range: (-2.8973, 2.8973),
            torque: 12.0,
            speed: 2.61,
            accel: 20.0,
            mass: 0.735522,
            com: [1.0517e-02, -4.252e-03, 6.1597e-02],
            inertia: [0.012516, -0.000428, -0.001196, 0.010027, -0.000741, 0.004815],
        },
    ];
    let links = rows
        .iter()
        .map(|r| {
            let [xx, xy, xz, yy, yz, zz] = r.inertia;
            Link {
                origin_position: Vec3::from(r.xyz),
                // Rx(±π/2) exactly, as a DH twist.
                origin_rotation: Dh { d: 0.0, a: 0.0, alpha: r.roll }.transform().0,
                q_min: r.range.0,
                q_max: r.range.1,
                torque_limit: r.torque,
                velocity_limit: r.speed,
                acceleration_limit: r.accel,
                mass: r.mass,
                com: Vec3::from(r.com),
                inertia: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
                ..Link::default()
            }
        })
        .collect();
    Robot {
        name: "panda".into(),
        links,
        base_position: Vec3::zeros(),
        base_rotation: Mat3::identity(),
        flange_position: Vec3::new(0.0, 0.0, 0.107),
        flange_rotation: Mat3::identity(),
        tool_position: Vec3::zeros(),
        tool_rotation: Mat3::identity(),
    }
}
