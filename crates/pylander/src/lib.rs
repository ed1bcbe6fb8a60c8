//! Python bindings of the lunar descent GNC simulator (built by maturin as `pylander._pylander`;
//! the Python package `pylander` re-exports it).
//!
//! - [`config`]: `Config` with validated section attributes.
//! - [`flat`]: phase (a) flat guidance, `solve_flat_guidance`, `mean_thrust_acceleration`.
//! - [`optimal`]: the minimum-time phase (a) of one start, `optimal_phase_a` (model §12).
//! - [`sim`]: one descent, `simulate` and `Run`.
//! - [`settling`]: does it stay up after the first pad contact, `touchdown_outcome`.
//! - [`campaign`]: Monte Carlo campaigns, `monte_carlo`, `Campaign`, `run_chunk`, `summarize`.
//! - [`batch`]: descents from given starts in parallel, `fly_batch`.
//! - [`stored`]: campaign directories of distributed campaigns, `prepare_campaign_dir`,
//!   `run_chunk_to_dir`, `finish_campaign_dir`.
//! - [`args`]: the checks of the arguments the campaign functions share (runs, ranges, threads).
//! - [`interrupt`]: long computations with the GIL released that Ctrl-C stops.
//! - [`errors`]: the one mapping from Rust errors to Python exceptions.

pub mod args;
pub mod batch;
pub mod campaign;
pub mod config;
pub mod convert;
pub mod errors;
pub mod flat;
pub mod interrupt;
pub mod optimal;
pub mod settling;
pub mod sim;
pub mod stored;

use pyo3::prelude::*;

use lander_sim::table::{HISTORY_COLUMNS, RUN_COLUMNS};

/// Lunar descent GNC simulator (Pontani, Celani & Carletta 2022): native extension.
#[pymodule]
fn _pylander(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GuidanceError", py.get_type::<errors::GuidanceError>())?;
    config::register(m)?;
    flat::register(m)?;
    sim::register(m)?;
    campaign::register(m)?;
    batch::register(m)?;
    stored::register(m)?;
    optimal::register(m)?;
    settling::register(m)?;
    m.add("HISTORY_COLUMNS", convert::column_names(HISTORY_COLUMNS))?;
    m.add("RUN_COLUMNS", convert::column_names(RUN_COLUMNS))?;
    m.add("RUN_COLUMN_KINDS", convert::column_kinds(RUN_COLUMNS))?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
