//! Flight algorithms of Pontani, Celani & Carletta (2022), "Explicit Near-Optimal Guidance and
//! Pulse-Modulated Control for Lunar Descent and Touchdown".
//!
//! Every function here takes measurements and returns commands; none of it knows the simulator.
//!
//! "model §n" in the documentation of this crate is section n of `docs/model.md` in the
//! repository, which states the equations the code implements.
//!
//! - [`flat`]: phase (a), locally-flat minimum-time guidance with closed-form costates
//!   (paper Eqs. 3-20), solved by a globalised Newton method.
//! - [`flat_site`]: phase (a) to a fixed final downrange (a landing site) in the locally-flat
//!   frame (model §13): the bilinear tangent law in primer form, closed form in turned axes.
//! - [`ignition`]: when to ignite for a landing site (model §13): the reach predicted by the
//!   minimum-time solver, the coast rate between samples, the latest ignition, the coast limit.
//! - [`raise`]: the raise of a sinking start (model §13.4): the sink arrested by a vertical
//!   burn, then the coast again.
//! - [`bang_off_bang`]: phase (b), predictive bang-off-bang guidance of the main engine and
//!   allocation of the side jets (paper Sect. 3.2).
//! - [`site_hold`]: phase (b) holding a landing site (model §13): the bounded reference
//!   horizontal velocity and the along-track position estimate.
//! - [`adaptive`]: adaptive attitude tracking that does not know the inertia (paper Eqs. 21-24).
//! - [`pwm`]: pulse-width modulation of the side jets (paper Eq. 25).
//! - [`optimal`]: the true minimum-time phase (a) of a point mass (model §12), by indirect
//!   shooting: the reference of the optimality gap and the optimal guidance law.
//! - [`phase_a`]: the phase (a) law chosen by configuration (`flat`, the default, or `optimal`).
//! - [`thrust_estimation`]: the main-engine thrust estimated from the accelerometer (model §11).
//! - [`delay_estimation`]: the main engine's ignition and shutdown delays identified from the
//!   accelerometer (model §11).
//! - [`computer`]: the flight computer that runs them at their rates and keeps their state.
//! - [`measurement`]: what the flight software measures, the input of every phase.
//! - [`constants`]: the Moon and the paper's vehicle, written once.
//!
//! The crate is `no_std` without its default `std` feature; floating-point functions then come
//! from `libm`.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod adaptive;
pub mod bang_off_bang;
pub mod computer;
pub mod constants;
pub mod delay_estimation;
pub mod error;
pub mod flat;
pub mod flat_site;
pub mod ignition;
pub mod math;
pub mod measurement;
mod newton;
pub mod optimal;
pub mod phase_a;
pub mod pwm;
pub mod raise;
pub mod site_hold;
pub mod thrust_estimation;

pub use adaptive::{AdaptiveAttitude, AdaptiveGains, ControlParams};
pub use bang_off_bang::{
    BangOffBang, BangOffBangCommand, BangOffBangParams, JetAllocation, JetRule, KnowledgeMargin,
    MainEngineRule,
};
pub use computer::{FlightComputer, FlightComputerParams, MoonModel, SiteAbandon, SiteTarget, VehicleModel};
pub use delay_estimation::{DelayEstimationParams, DelayEstimator};
pub use error::{GncError, GuidanceError};
pub use flat::{
    FlatGuess, FlatGuidance, FlatProblem, FlatSolution, FlatSolverSettings, FlatState,
    mean_thrust_acceleration,
};
pub use flat_site::{
    FlatSiteGuess, FlatSiteGuidance, FlatSiteProblem, FlatSiteSettings, FlatSiteSolution, FlatSiteState,
    RangeModel, ThrustModel,
};
pub use ignition::{
    CoastGuidance, IgnitionDecision, IgnitionParams, IgnitionReason, IgnitionScheduler, ReachPrediction,
    RecoastParams, coast, predict_reach, reach_solver,
};
pub use math::AttitudeCommand;
pub use measurement::DescentMeasurement;
pub use optimal::{
    NearJacobian, OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSettings, OptimalSite,
    OptimalSiteGuess, OptimalSiteProblem, OptimalSolution, OptimalState,
};
pub use phase_a::{GuidanceLaw, PhaseAGuidance, PhaseAParams, PhaseASite, PhaseASolution, PhaseATarget};
pub use pwm::{Pwm, PwmParams, PwmPulse};
pub use raise::{RaiseParams, RaiseSolution};
pub use site_hold::{AlongTrackEstimator, AlongTrackParams, SiteHoldParams, reference_velocity};
pub use thrust_estimation::{ThrustEstimationParams, ThrustEstimator};
