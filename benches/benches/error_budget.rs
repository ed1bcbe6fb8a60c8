//! The cost of the error model in one benchmark run: the paper's ideal campaign and the same
//! campaign under the reference error budget (`configs/error-budget.toml`), flown alternately on
//! one thread so that a change in the machine's speed falls on both, and the budget's
//! throughput as a fraction of the ideal one's, round by round and as the median.
//!
//! `cargo bench -p lunar-benches --bench error_budget [-- RUNS ROUNDS]` (default 500 runs of
//! seed 1, 7 rounds).

use std::time::Instant;

use lander_sim::{CampaignOptions, Config, run_campaign};

fn runs_per_second(cfg: &Config, runs: u64, opts: &CampaignOptions<'_>) -> f64 {
    let start = Instant::now();
    let campaign = run_campaign(cfg, 1, runs, opts).expect("the campaign runs");
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(campaign.summary.soft_touchdowns);
    runs as f64 / seconds
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let runs = args.first().copied().unwrap_or(500);
    let rounds = args.get(1).copied().unwrap_or(7).max(1);
    let ideal = Config::default();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/error-budget.toml");
    let budget = Config::from_toml_file(std::path::Path::new(path)).expect("configs/error-budget.toml");
    let opts = CampaignOptions { threads: Some(1), ..CampaignOptions::default() };
    // One round of each to warm the caches and the ziggurat's table.
    runs_per_second(&ideal, runs.min(50), &opts);
    runs_per_second(&budget, runs.min(50), &opts);
    let (mut ratios, mut ideal_rates, mut budget_rates) = (Vec::new(), Vec::new(), Vec::new());
    println!("{runs} runs of seed 1 per campaign, one thread, {rounds} rounds");
    for round in 1..=rounds {
        let i = runs_per_second(&ideal, runs, &opts);
        let b = runs_per_second(&budget, runs, &opts);
        println!("round {round}: ideal {i:7.1} runs/s, error budget {b:7.1} runs/s, ratio {:.3}", b / i);
        ratios.push(b / i);
        ideal_rates.push(i);
        budget_rates.push(b);
    }
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
    println!(
        "median: ideal {:.1} runs/s, error budget {:.1} runs/s; budget/ideal {:.3} (rounds {lo:.3}-{hi:.3})",
        median(ideal_rates),
        median(budget_rates),
        median(ratios)
    );
}
