//! The settling check after the first pad contact (docs/terrain.md, "Does it stay up?"): one
//! contact simulation of the paper's vehicle, a touchdown of the envelope's kind (0.7 m/s down,
//! 0.3 m/s along a 5 deg slope, upright: it settles on both pads) and one that tips (1.8 m/s
//! along a 10 deg slope, aligned, the downhill pad caught): the cost of calling it from a run.

use criterion::{Criterion, criterion_group, criterion_main};
use lander_sim::Config;
use lander_sim::settling::{FirstContact, touchdown_outcome};
use std::hint::black_box;

fn settling(c: &mut Criterion) {
    let cfg = Config::default();
    let soft = FirstContact {
        slope_deg: 5.0,
        v_tangential: 0.3,
        v_normal: 0.7,
        tilt_deg: 0.0,
        rate_deg_s: 0.0,
        pad_catches: true,
    };
    let tips = FirstContact { slope_deg: 10.0, v_tangential: 1.8, v_normal: 0.0, tilt_deg: 10.0, ..soft };
    assert!(!touchdown_outcome(&cfg, &soft).unwrap().tipped);
    assert!(touchdown_outcome(&cfg, &tips).unwrap().tipped);
    c.bench_function("settling/settles_5_deg", |b| {
        b.iter(|| black_box(touchdown_outcome(&cfg, &soft).unwrap()))
    });
    c.bench_function("settling/tips_10_deg", |b| {
        b.iter(|| black_box(touchdown_outcome(&cfg, &tips).unwrap()))
    });
}

criterion_group!(benches, settling);
criterion_main!(benches);
