//! cotopp: time-optimal motion of cooperating robot arms carrying one object along
//! a Cartesian path under joint-torque limits (Cho & Jeon 1989).
//!
//! Layers, each depending only on those above it:
//! - [`math`]: shared types;
//! - [`robot`]: serial-arm model, kinematics, inverse kinematics, inverse dynamics;
//! - [`topp`]: the generic constraint form and the phase-plane solver (knows no robots);
//! - [`task`]: object, path, grasps, load sharing → constraint coefficients;
//! - [`plan`]: the solved task as a trajectory that can be sampled at any t;
//! - [`plot`]: figures and an animated page of a plan.

pub mod fmi;
pub mod math;
pub mod plan;
pub mod plot;
pub mod robot;
pub mod script;
pub mod task;
pub mod topp;
