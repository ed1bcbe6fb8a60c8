//! Guidance, in the order the descent flies it:
//!
//! - [`coast`]: before ignition, with a landing site (model §13.4): when to ignite
//!   ([`coast::ignition`]), and the raise of a start that sinks ([`coast::raise`]).
//! - [`phase_a`]: periselenium (or the ignition) to the hover point at 50 m: the law chosen by
//!   configuration behind one seam ([`phase_a::PhaseAGuidance`]), the paper's locally-flat law
//!   ([`phase_a::flat`], paper Eqs. 3-20) and its fixed-downrange form ([`phase_a::flat_site`],
//!   model §13), or the true minimum-time law ([`phase_a::optimal`], model §12).
//! - [`phase_b`]: the hover point to touchdown: predictive bang-off-bang of the main engine and
//!   the side jets ([`phase_b::bang_off_bang`], paper Sect. 3.2), and the hold of a landing
//!   site ([`phase_b::site_hold`], model §13.5).

pub mod coast;
pub mod phase_a;
pub mod phase_b;
