//! Flight algorithms of Pontani, Celani & Carletta (2022), "Explicit Near-Optimal Guidance and
//! Pulse-Modulated Control for Lunar Descent and Touchdown".
//!
//! Every function here takes measurements and returns commands; none of it knows the simulator.
//!
//! "model §n" in the documentation of this crate is section n of `docs/model.md` in the
//! repository, which states the equations the code implements.
//!
//! The crate is laid out by the parts of the flight:
//!
//! - [`guidance`], in the order the descent flies it:
//!   - [`guidance::coast`]: the coast before ignition with a landing site (model §13.4): when to
//!     ignite ([`guidance::coast::ignition`]: the reach predicted by the minimum-time solver, the
//!     coast rate between samples, the latest ignition, the coast limit) and the raise of a
//!     sinking start ([`guidance::coast::raise`]);
//!   - [`guidance::phase_a`]: periselenium (or the ignition) to the hover point, the law chosen
//!     by configuration behind [`PhaseAGuidance`]: the locally-flat minimum-time law with
//!     closed-form costates ([`guidance::phase_a::flat`], paper Eqs. 3-20), its form to a fixed
//!     final downrange ([`guidance::phase_a::flat_site`], model §13), the true minimum-time law
//!     by indirect shooting ([`guidance::phase_a::optimal`], model §12);
//!   - [`guidance::phase_b`]: the hover point to touchdown: predictive bang-off-bang of the main
//!     engine and the side jets ([`guidance::phase_b::bang_off_bang`], paper Sect. 3.2) and the
//!     hold of a landing site ([`guidance::phase_b::site_hold`], model §13.5).
//! - [`control`]: adaptive attitude tracking that does not know the inertia
//!   ([`control::adaptive`], paper Eqs. 21-24) and the side jets' pulse-width modulation
//!   ([`control::pwm`], paper Eq. 25).
//! - [`estimation`]: the main-engine thrust ([`estimation::thrust`]) and delays
//!   ([`estimation::delays`]) from the accelerometer (model §11), the along-track position
//!   relative to a site ([`estimation::along_track`], model §13.5).
//! - [`computer`]: the flight computer, the descent's timeline: it owns the state of all of the
//!   above and steps from one mode to the next (coast, raise, phase (a), hover, phase (b)) at
//!   their rates.
//! - [`numerics`]: what they share: angle wrapping and the attitude command
//!   ([`numerics::math`]), the globalised Newton method of both phase (a) laws (model §10).
//! - [`measurement`]: what the flight software measures, the input of every mode;
//!   [`constants`]: the Moon and the paper's vehicle, written once; [`error`]: the errors.
//!
//! The crate root re-exports the public types of every module, so that users name them as
//! `gnc_core::FlightComputer`, `gnc_core::FlatGuidance`, ... wherever they live.
//!
//! The crate is `no_std` without its default `std` feature; floating-point functions then come
//! from `libm`.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod computer;
pub mod constants;
pub mod control;
pub mod error;
pub mod estimation;
pub mod guidance;
pub mod measurement;
pub mod numerics;

pub use computer::{
    ActiveSolution, ControlOutput, FlightComputer, FlightComputerParams, MAX_TIME, Mode, MoonModel,
    PhaseASample, SiteAbandon, SiteGivenUp, SiteTarget, VehicleModel,
};
pub use control::adaptive::{AdaptiveAttitude, AdaptiveGains, ControlParams};
pub use control::pwm::{Pwm, PwmParams, PwmPulse};
pub use error::{GncError, GuidanceError};
pub use estimation::along_track::{AlongTrackEstimator, AlongTrackParams};
pub use estimation::delays::{DelayEstimationParams, DelayEstimator};
pub use estimation::thrust::{ThrustEstimationParams, ThrustEstimator};
pub use guidance::coast::ignition::{
    CoastGuidance, IgnitionDecision, IgnitionParams, IgnitionReason, IgnitionScheduler, ReachPrediction,
    RecoastParams, coast, predict_reach, reach_solver,
};
pub use guidance::coast::raise::{RaiseParams, RaiseSolution};
pub use guidance::phase_a::flat::{
    FlatGuess, FlatGuidance, FlatProblem, FlatSolution, FlatSolverSettings, FlatState,
    mean_thrust_acceleration,
};
pub use guidance::phase_a::flat_site::{
    FlatSiteGuess, FlatSiteGuidance, FlatSiteProblem, FlatSiteSettings, FlatSiteSolution, FlatSiteState,
    RangeModel, ThrustModel,
};
pub use guidance::phase_a::optimal::{
    NearJacobian, OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSettings, OptimalSite,
    OptimalSiteGuess, OptimalSiteProblem, OptimalSolution, OptimalState, TiltLimit,
};
pub use guidance::phase_a::{
    GuidanceLaw, PhaseAGuidance, PhaseAParams, PhaseAProblem, PhaseASite, PhaseASolution, PhaseATarget,
};
pub use guidance::phase_b::bang_off_bang::{
    BangOffBang, BangOffBangCommand, BangOffBangParams, JetAllocation, JetRule, KnowledgeMargin,
    MainEngineRule,
};
pub use guidance::phase_b::site_hold::{SiteHoldParams, reference_velocity};
pub use measurement::DescentMeasurement;
pub use numerics::math::{AttitudeCommand, wrap_pi};
