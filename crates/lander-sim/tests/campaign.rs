//! Campaign-level tests: determinism across threads and chunkings, failure isolation, and the
//! paper's statistics (Tables 1 and 2) on the default 100-run campaign.

use lander_sim::report::write_campaign;
use lander_sim::{CampaignOptions, Config, fly_run, run_campaign, run_range};

fn opts(threads: usize) -> CampaignOptions<'static> {
    CampaignOptions { threads: Some(threads), ..CampaignOptions::default() }
}

#[test]
fn the_default_campaign_reproduces_the_papers_tables() {
    let cfg = Config::paper();
    let c = run_campaign(&cfg, 1, 100, &CampaignOptions::default()).unwrap();
    let s = &c.summary;
    assert_eq!(
        s.soft_touchdowns,
        100,
        "failed runs {:?}: {:?}",
        s.failed_runs,
        c.records.iter().filter_map(|r| r.failure.as_ref()).collect::<Vec<_>>()
    );
    let t = &s.touchdown;
    let v_r = t.v_r.unwrap();
    let v_t = t.v_t_rel.unwrap();
    let tilt = t.tilt_deg.unwrap();
    let rate = t.rate_deg_s.unwrap();
    let tof = t.time_of_flight_s.unwrap();
    // Acceptance bounds of the lander-sim issue. Paper: -0.603 +/- 0.182, 1.14e-2 +/- 5.86e-2,
    // tilt std 0.195 deg, rate std 0.385 deg/s, 378.3 +/- 5.8 s. With 100 runs the standard error
    // of a mean is std/10 (0.018 m/s for v_r, 0.6 s for t_f).
    assert!((-0.8..=-0.4).contains(&v_r.mean) && v_r.std <= 0.25, "v_r {v_r:?}");
    assert!(v_t.mean.abs() <= 0.05 && v_t.std <= 0.10, "v_t,R {v_t:?}");
    assert!(tilt.std <= 0.3, "tilt {tilt:?}");
    assert!(rate.std <= 0.6, "rate {rate:?}");
    assert!((370.0..=386.0).contains(&tof.mean), "t_f {tof:?}");
    // Pads 1 and 2 are out of the plane: identical to each other (Table 2).
    assert_eq!(s.pads[0], s.pads[1]);
    for p in &s.pads {
        assert!((p.v_r.unwrap().mean - v_r.mean).abs() < 0.05);
    }
    assert!(s.success_ci95[0] > 0.95 && s.success_ci95[1] == 1.0);
}

#[test]
fn a_campaign_is_the_same_on_one_thread_and_on_two_and_in_any_chunking() {
    let cfg = Config::paper();
    let one = run_campaign(&cfg, 11, 24, &opts(1)).unwrap();
    let two = run_campaign(&cfg, 11, 24, &opts(2)).unwrap();
    assert_eq!(one.records, two.records);
    let dir = std::env::temp_dir().join(format!("lander-sim-det-{}", std::process::id()));
    write_campaign(&dir.join("a"), &one).unwrap();
    write_campaign(&dir.join("b"), &two).unwrap();
    let a = std::fs::read(dir.join("a/runs.csv")).unwrap();
    let b = std::fs::read(dir.join("b/runs.csv")).unwrap();
    assert_eq!(a, b, "runs.csv bytes differ between 1 and 2 threads");
    std::fs::remove_dir_all(&dir).ok();

    let mut chunks = Vec::new();
    for (start, end) in [(0, 7), (7, 8), (8, 24)] {
        chunks.extend(run_range(&cfg, 11, start, end, &opts(2)).unwrap());
    }
    assert_eq!(chunks, one.records);
    let alone = fly_run(&cfg, 11, 13, 1.0, false).unwrap().record;
    assert_eq!(alone, one.records[13]);
}

#[test]
fn failing_runs_are_recorded_without_aborting_the_campaign() {
    let mut cfg = Config::paper();
    // Runs longer than 372 s hit the time limit; the others land.
    cfg.integrator.time_limit = 372.0;
    let c = run_campaign(&cfg, 1, 12, &CampaignOptions::default()).unwrap();
    let s = &c.summary;
    assert_eq!(s.runs, 12);
    assert!(s.soft_touchdowns > 0 && s.soft_touchdowns < 12, "{} soft", s.soft_touchdowns);
    assert_eq!(s.failed_runs.len(), 12 - s.soft_touchdowns);
    assert_eq!(s.failures_by_reason.get("time_limit").copied(), Some(s.failed_runs.len()));
    for r in &c.records {
        assert_eq!(r.success, r.failure.is_none());
        assert_eq!(r.touchdown.is_some(), r.success);
    }
    assert_eq!(c.records.iter().map(|r| r.index).collect::<Vec<_>>(), (0..12).collect::<Vec<_>>());
}

#[test]
fn bad_arguments_are_errors_naming_them() {
    let cfg = Config::paper();
    let e = run_campaign(&cfg, 1, 0, &CampaignOptions::default()).unwrap_err().to_string();
    assert!(e.contains("runs"), "{e}");
    let o = CampaignOptions { dispersion_scale: f64::NAN, ..CampaignOptions::default() };
    let e = run_campaign(&cfg, 1, 3, &o).unwrap_err().to_string();
    assert!(e.contains("dispersion_scale"), "{e}");
    let mut bad = Config::paper();
    bad.vehicle.mass = -1.0;
    let e = run_campaign(&bad, 1, 3, &CampaignOptions::default()).unwrap_err().to_string();
    assert!(e.contains("vehicle.mass"), "{e}");
}
