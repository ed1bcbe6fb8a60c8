//! One descent: the flight computer wired to a configuration, the event loop that flies it
//! against the truth model, what a run reports, the soft envelope, the log of the flight
//! software's calls and its replay, and the references a run is measured against (the
//! point-mass phase (a) and the minimum time of model §12).

pub mod computer;
pub mod descent;
pub mod envelope;
pub mod fsw_log;
pub mod optimality;
pub mod record;
pub mod reference;
pub mod touchdown;

pub use computer::{
    ActiveSolution, ControlOutput, Measurement, PhaseASample, flight_computer, flight_computer_params,
};
pub use descent::fly;
pub use envelope::{EnvelopeMisses, check_envelope};
pub use record::{Flight, GuidanceWork, HistoryRow, PhaseChange, RunRecord};
pub use touchdown::{PadVelocity, Touchdown};

pub use crate::model::initial::InitialState;
