//! One complete dispersed descent (periselenium to touchdown, about 7,600 PWM-limited segments)
//! and a 100-run campaign on one thread: the simulator's throughput per core; and the same
//! campaign with the reference error budget (`configs/error-budget.toml`: the error model on the
//! truth side, the thrust estimator, known delays and knowledge margin in the flight software),
//! whose time against `campaign/100_runs_1_thread` is the cost of the error model.

use criterion::{Criterion, criterion_group, criterion_main};
use lander_sim::{CampaignOptions, Config, fly_run, run_campaign};
use std::hint::black_box;

fn descent(c: &mut Criterion) {
    let cfg = Config::default();
    c.bench_function("descent/nominal", |b| {
        b.iter(|| black_box(fly_run(&cfg, 1, 0, 0.0, false).unwrap().record.touchdown))
    });
    c.bench_function("descent/dispersed_run_7", |b| {
        b.iter(|| black_box(fly_run(&cfg, 1, 7, 1.0, false).unwrap().record.touchdown))
    });
    let mut group = c.benchmark_group("campaign");
    group.sample_size(10);
    let one_thread = CampaignOptions { threads: Some(1), ..CampaignOptions::default() };
    group.bench_function("100_runs_1_thread", |b| {
        b.iter(|| black_box(run_campaign(&cfg, 1, 100, &one_thread).unwrap().summary.soft_touchdowns))
    });
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/error-budget.toml");
    let budget = Config::from_toml_file(std::path::Path::new(path)).unwrap();
    group.bench_function("100_runs_1_thread_error_budget", |b| {
        b.iter(|| black_box(run_campaign(&budget, 1, 100, &one_thread).unwrap().summary.soft_touchdowns))
    });
    group.finish();
}

criterion_group!(benches, descent);
criterion_main!(benches);
