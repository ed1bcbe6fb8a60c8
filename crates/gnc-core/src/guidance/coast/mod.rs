//! The coast before ignition with a landing site (model §13.4): the vehicle coasts on its orbit
//! while the flight software predicts the reach of the braking arc and decides when to ignite
//! ([`ignition`]); a start that sinks first raises its orbit by a vertical burn ([`raise`]).

pub mod ignition;
pub mod raise;
