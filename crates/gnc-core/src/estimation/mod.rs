//! What the flight software estimates of itself and of where it is, beside the guidance that
//! uses it: the main-engine thrust ([`thrust`], model §11) and its ignition and shutdown delays
//! ([`delays`], model §11) from the accelerometer, and the along-track position relative to a
//! landing site ([`along_track`], model §13.5).

pub mod along_track;
pub mod delays;
pub mod thrust;
