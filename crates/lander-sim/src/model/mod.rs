//! The truth model (model §2, §6, §7, §11): the dynamics and their integrator, the actuators and
//! the sensors as they really are, the error model's per-run draws and the samplers they use; and,
//! standalone, the settling of the lander after its first pad contact (model §14).
//! Nothing here knows the flight software.

pub mod actuators;
pub mod draws;
pub mod dynamics;
pub mod error_model;
pub mod initial;
pub mod sampling;
pub mod sensors;
pub mod settling;
pub mod site;
