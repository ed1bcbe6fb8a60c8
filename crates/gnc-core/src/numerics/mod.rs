//! The numerics the flight algorithms share: angle wrapping and the attitude command triple
//! ([`math`]), and the globalised Newton method of both phase (a) laws and of the coast's reach
//! predictions (`newton`, model §10).

pub mod math;
pub(crate) mod newton;
