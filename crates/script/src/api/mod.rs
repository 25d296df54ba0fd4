//! What task scripts can call, by concern. Every function checks its arguments and
//! returns a script error (with the caller's line) instead of panicking.

mod files;
pub(crate) mod math;
mod objects;
mod paths;
mod robots;
mod task;

pub(crate) use files::Files;
pub(crate) use task::{PathSpec, TaskBuilder};

use crate::values::Rotation;
use cotopp::robot::Robot;
use cotopp::task::jet::{Jet, JetRot};
use cotopp::task::segments::{NativePath, Orientation, Segment};
use cotopp::task::{Grasp, Object};
use rhai::Engine;

/// Registers the whole task API; files the script reads are confined by `files`.
pub(crate) fn register(e: &mut Engine, files: Files) {
    e.register_type_with_name::<Jet>("Jet")
        .register_type_with_name::<JetRot>("PathRotation")
        .register_type_with_name::<Rotation>("Rotation")
        .register_type_with_name::<Robot>("Robot")
        .register_type_with_name::<Object>("Object")
        .register_type_with_name::<Grasp>("Grasp")
        .register_type_with_name::<Segment>("Segment")
        .register_type_with_name::<NativePath>("Path")
        .register_type_with_name::<Orientation>("Orientation")
        .register_type_with_name::<TaskBuilder>("Task");
    math::register_units(e);
    math::register_jets(e);
    math::register_rotations(e);
    robots::register(e);
    files::register(e, files);
    objects::register(e);
    paths::register(e);
    task::register(e);
}
