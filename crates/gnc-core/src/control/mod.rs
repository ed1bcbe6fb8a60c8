//! Attitude control, in both phases and the coast: adaptive tracking of the commanded attitude
//! that does not know the inertia ([`adaptive`], paper Eqs. 21-24), and the pulse-width
//! modulation of the side jets that delivers its torque ([`pwm`], paper Eq. 25).

pub mod adaptive;
pub mod pwm;
