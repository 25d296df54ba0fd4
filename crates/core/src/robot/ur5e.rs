//! The Universal Robots UR5e, a six-joint arm, to its flange (tool0).
//!
//! Sources of the numbers:
//! - kinematics (standard DH: d, a, alpha), link masses and centres of mass (in the
//!   DH frames): Universal Robots, "DH parameters for calculations of kinematics and
//!   dynamics" (support article, UR5e table);
//! - inertias: UR publishes none; these are the cylinder approximations of
//!   Universal_Robots_ROS2_Description (`config/ur5e/physical_parameters.yaml`),
//!   turned from its link frames into the DH frames;
//! - position ranges (±360°), torque limits (150 N m for the base, shoulder and elbow,
//!   28 N m for the wrists) and speed limits (180°/s): the UR5e user manual, as
//!   Universal_Robots_ROS2_Description's `config/ur5e/joint_limits.yaml` cites it.
//!   UR publishes no acceleration limits, motor inertias, gear ratios or friction: none
//!   here (a script sets them where known, `acceleration_limit(..)` and kin).

use super::dh::{self, Dh};
use super::model::{Link, Robot};
use crate::math::{Mat3, Vec3};
use std::f64::consts::{FRAC_PI_2, PI};

/// The six-joint UR5e, base frame UR's (DH frame 0), flange at DH frame 6.
pub fn ur5e() -> Robot {
    // d, a, alpha, mass, centre of mass, principal inertias (DH frame), torque limit.
    type Row = (f64, f64, f64, f64, [f64; 3], [f64; 3], f64);
    let rows: [Row; 6] = [
        (0.1625, 0.0, FRAC_PI_2, 3.761, [0.0, -0.02561, 0.00193], [0.0102675, 0.00666, 0.0102675], 150.0),
        (0.0, -0.425, 0.0, 8.058, [0.2125, 0.0, 0.11336], [0.0151074, 0.13388583541666665, 0.13388583541666665], 150.0),
        (0.0, -0.3922, 0.0, 2.846, [0.15, 0.0, 0.0265], [0.004095, 0.03120936758333333, 0.03120936758333333], 150.0),
        (0.1333, 0.0, FRAC_PI_2, 1.37, [0.0, -0.0018, 0.01634], [0.0025599, 0.0021942, 0.0025599], 28.0),
        (0.0997, 0.0, -FRAC_PI_2, 1.3, [0.0, 0.0018, 0.01634], [0.0025599, 0.0021942, 0.0025599], 28.0),
        (
            0.0996,
            0.0,
            0.0,
            0.365,
            [0.0, 0.0, -0.001159],
            [9.890414008333333e-05, 9.890414008333333e-05, 0.0001321171875],
            28.0,
        ),
    ];
    let rows: Vec<(Dh, Link)> = rows
        .iter()
        .map(|&(d, a, alpha, mass, com, inertia, torque)| {
            let link = Link {
                q_min: -2.0 * PI,
                q_max: 2.0 * PI,
                mass,
                com: Vec3::from(com),
                inertia: Mat3::from_diagonal(&Vec3::from(inertia)),
                torque_limit: torque,
                velocity_limit: PI,
                ..Link::default()
            };
            (Dh { d, a, alpha }, link)
        })
        .collect();
    dh::robot("ur5e", &rows)
}
