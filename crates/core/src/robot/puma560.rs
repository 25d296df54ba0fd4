//! The PUMA 560 of the reference task (docs/reference-task.md) (Armstrong, Khatib & Burdick 1986; Corke & Armstrong-Hélouvry 1994).

use super::dh::{self, Dh};
use super::model::{Link, Robot};
use crate::math::{Mat3, Vec3};
use std::f64::consts::FRAC_PI_2;

/// The six-joint PUMA 560, base frame on the mounting surface (0.6718 m below the shoulder).
pub fn puma560() -> Robot {
    struct Row {
        d: f64,
        a: f64,
        alpha: f64,
        lim: (f64, f64),
        m: f64,
        r: [f64; 3],
        i: [f64; 3],
        jm: f64,
        g: f64,
        b: f64,
        tc: (f64, f64),
        tau: f64,
    }
    let rows = [
        Row {
            d: 0.6718,
            a: 0.0,
            alpha: FRAC_PI_2,
            lim: (-160.0, 160.0),
            m: 0.0,
            r: [0.0, 0.0, 0.0],
            i: [0.0, 0.35, 0.0],
            jm: 200e-6,
            g: -62.6111,
            b: 1.48e-3,
            tc: (0.395, -0.435),
            tau: 97.6,
        },
        Row {
            d: 0.0,
            a: 0.4318,
            alpha: 0.0,
            lim: (-45.0, 225.0),
            m: 17.4,
            r: [-0.3638, 0.006, 0.2275],
            i: [0.13, 0.524, 0.539],
            jm: 200e-6,
            g: 107.815,
            b: 0.817e-3,
            tc: (0.126, -0.071),
            tau: 186.4,
        },
        Row {
            d: 0.15005,
            a: 0.0203,
            alpha: -FRAC_PI_2,
            lim: (-225.0, 45.0),
            m: 4.8,
            r: [-0.0203, -0.0141, 0.070],
            i: [0.066, 0.086, 0.0125],
            jm: 200e-6,
            g: -53.7063,
            b: 1.38e-3,
            tc: (0.132, -0.105),
            tau: 89.4,
        },
        Row {
            d: 0.4318,
            a: 0.0,
            alpha: FRAC_PI_2,
            lim: (-110.0, 170.0),
            m: 0.82,
            r: [0.0, 0.019, 0.0],
            i: [1.8e-3, 1.3e-3, 1.8e-3],
            jm: 33e-6,
            g: 76.0364,
            b: 71.2e-6,
            tc: (11.2e-3, -16.9e-3),
            tau: 24.2,
        },
        Row {
            d: 0.0,
            a: 0.0,
            alpha: -FRAC_PI_2,
            lim: (-100.0, 100.0),
            m: 0.34,
            r: [0.0, 0.0, 0.0],
            i: [0.3e-3, 0.4e-3, 0.3e-3],
            jm: 33e-6,
            g: 71.923,
            b: 82.6e-6,
            tc: (9.26e-3, -14.5e-3),
            tau: 20.1,
        },
        Row {
            d: 0.0,
            a: 0.0,
            alpha: 0.0,
            lim: (-266.0, 266.0),
            m: 0.09,
            r: [0.0, 0.0, 0.032],
            i: [0.15e-3, 0.15e-3, 0.04e-3],
            jm: 33e-6,
            g: 76.686,
            b: 36.7e-6,
            tc: (3.96e-3, -10.5e-3),
            tau: 21.3,
        },
    ];
    let rows: Vec<(Dh, Link)> = rows
        .iter()
        .map(|r| {
            let link = Link {
                q_min: r.lim.0.to_radians(),
                q_max: r.lim.1.to_radians(),
                mass: r.m,
                com: Vec3::from(r.r),
                inertia: Mat3::from_diagonal(&Vec3::from(r.i)),
                jm: r.jm,
                gear: r.g,
                viscous: r.b,
                coulomb_pos: r.tc.0,
                coulomb_neg: r.tc.1,
                torque_limit: r.tau,
                ..Link::default()
            };
            (Dh { d: r.d, a: r.a, alpha: r.alpha }, link)
        })
        .collect();
    dh::robot("puma560", &rows)
}

/// The paper's three-joint PUMA 560: joints 4–6 locked at 0, their links riding on link 3.
/// The tool frame is frame 6, whose origin is the wrist centre (frame 3 + d4 along z3).
pub fn puma560_3dof() -> Robot {
    let mut r = puma560();
    r.name = "puma560-3dof".into();
    for l in &mut r.links[3..] {
        l.locked = Some(0.0);
    }
    r
}
