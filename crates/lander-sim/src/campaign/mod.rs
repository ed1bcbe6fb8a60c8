//! Monte Carlo campaigns (model §7): runs flown in parallel from their own streams, in memory or
//! streamed in blocks, batches of given starts, and the statistics of a campaign.

pub mod batch;
pub(crate) mod f64_bits;
pub mod montecarlo;
pub mod site_window;
pub mod sketch;
pub mod stats;
