//! Lunar descent simulator for the flight algorithms of `gnc-core` (Pontani, Celani & Carletta
//! 2022): truth dynamics with J2, mass depletion and side-jet blow-down, event-driven RK4 flight,
//! the paper's scenario, and Monte Carlo campaigns with per-run streams.
//!
//! "model §n" in the documentation of this crate is section n of `docs/model.md` in the
//! repository, which states the equations the code implements.
//!
//! ```no_run
//! use lander_sim::{Config, montecarlo::{run_campaign, CampaignOptions}};
//! let campaign = run_campaign(&Config::default(), 1, 100, &CampaignOptions::default()).unwrap();
//! println!("{} / {} soft", campaign.summary.soft_touchdowns, campaign.summary.runs);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod config;
pub mod error;
pub mod flight;
pub mod model;
pub mod output;
pub mod validation;

// The crate's modules at their flat paths (`lander_sim::montecarlo`, `lander_sim::sim`, ...), so
// that code written against them keeps compiling.
pub use campaign::{batch, montecarlo, stats};
pub use flight as sim;
pub use flight::{fsw_log, optimality, reference};
pub use model::{actuators, draws, dynamics, error_model, sampling, sensors, settling};
#[cfg(feature = "parquet")]
pub use output::parquet_runs;
pub use output::{campaign_dir, report, table};

pub use batch::fly_batch;
pub use config::Config;
pub use draws::{RunDraws, Scales, dispersed_initial};
pub use error::{ConfigError, FailureReason};
pub use error_model::ErrorDraws;
pub use montecarlo::{
    Campaign, CampaignError, CampaignOptions, MAX_IN_MEMORY_RUNS, MAX_RUNS, fly_from, fly_run,
    fly_run_logged, run_campaign, run_range, stream_campaign, stream_runs,
};
pub use sim::{Flight, GuidanceWork, HistoryRow, InitialState, RunRecord, Touchdown, fly};
pub use stats::{Summary, SummaryAccumulator};
