//! Campaign-level tests: determinism across threads and chunkings, failure isolation, and the
//! paper's statistics (Tables 1 and 2) on the default 100-run campaign.

use lander_sim::report::write_campaign;
use lander_sim::{CampaignOptions, Config, fly_run, run_campaign, run_range};

fn opts(threads: usize) -> CampaignOptions<'static> {
    CampaignOptions { threads: Some(threads), ..CampaignOptions::default() }
}

#[test]
fn the_default_campaign_reproduces_the_papers_tables() {
    let cfg = Config::default();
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
    // The campaign is a pure function of (config, seed, runs): libm for every transcendental
    // function, Box-Muller draws, no fused multiply-add, so the same bits on any IEEE-754
    // machine. The values are pinned to those of this build; the tolerance, 1e-9 of each
    // quantity's unit, only absorbs last-digit differences (a different compiler's libm
    // rounding, say), while any change of behaviour moves a mean by 1e-5 or more (one pulse
    // more or less in one run). Paper, for comparison: -0.603 +/- 0.182, 1.14e-2 +/- 5.86e-2,
    // tilt std 0.195 deg, rate std 0.385 deg/s, 378.3 +/- 5.8 s.
    let pinned = |name: &str, got: f64, want: f64| {
        assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{name}: {got} (pinned {want})");
    };
    pinned("v_r mean", v_r.mean, -0.6989955544589108);
    pinned("v_r std", v_r.std, 0.18310576005040524);
    pinned("v_t_rel mean", v_t.mean, 0.0057089567711751865);
    pinned("v_t_rel std", v_t.std, 0.05156137692765726);
    pinned("tilt mean", tilt.mean, -0.027768058104788808);
    pinned("tilt std", tilt.std, 0.10564970113520326);
    pinned("rate mean", rate.mean, -0.04967927885229627);
    pinned("rate std", rate.std, 0.23038159334837346);
    pinned("t_f mean", tof.mean, 375.80775763085995);
    pinned("t_f std", tof.std, 5.056893404218167);
    let prop = t.propellant_kg.unwrap();
    pinned("propellant mean", prop.mean, 583.4509072494258);
    pinned("propellant std", prop.std, 7.85728607677937);
    pinned("pad 3 v_r min", s.pads[2].v_r.unwrap().min, -0.9889643051051253);
    pinned("pad 4 v_r min", s.pads[3].v_r.unwrap().min, -0.9940194105019197);
    pinned("phase (a) mean", s.phase_change.duration_s.unwrap().mean, 365.74699758826546);
    // Pads 1 and 2 are out of the plane: identical to each other (Table 2).
    assert_eq!(s.pads[0], s.pads[1]);
    for p in &s.pads {
        assert!((p.v_r.unwrap().mean - v_r.mean).abs() < 0.05);
    }
    assert!(s.success_ci95[0] > 0.95 && s.success_ci95[1] == 1.0);
}

#[test]
fn a_campaign_is_the_same_on_one_thread_and_on_two_and_in_any_chunking() {
    let cfg = Config::default();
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
    let mut cfg = Config::default();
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
    let cfg = Config::default();
    let e = run_campaign(&cfg, 1, 0, &CampaignOptions::default()).unwrap_err().to_string();
    assert!(e.contains("runs"), "{e}");
    let o = CampaignOptions { dispersion_scale: f64::NAN, ..CampaignOptions::default() };
    let e = run_campaign(&cfg, 1, 3, &o).unwrap_err().to_string();
    assert!(e.contains("dispersion_scale"), "{e}");
    let mut bad = Config::default();
    bad.vehicle.mass = -1.0;
    let e = run_campaign(&bad, 1, 3, &CampaignOptions::default()).unwrap_err().to_string();
    assert!(e.contains("vehicle.mass"), "{e}");
}

/// Each way a run can fail is recorded as that run's failure, with its reason code, and the
/// campaign carries on: an invalid dispersed start, a guidance failure, a non-finite state,
/// propellant exhausted, the time limit. (A panic is injected in the unit tests of
/// `montecarlo`, which can replace the flight of one run.)
#[test]
fn every_failure_path_of_a_run_is_recorded() {
    fn campaign(change: impl Fn(&mut Config)) -> lander_sim::Campaign {
        let mut cfg = Config::default();
        change(&mut cfg);
        run_campaign(&cfg, 1, 6, &opts(2)).unwrap()
    }
    let only = |c: &lander_sim::Campaign, code: &str| {
        assert_eq!(c.summary.runs, 6);
        for r in &c.records {
            let f = r.failure.as_ref().unwrap_or_else(|| panic!("run {} did not fail", r.index));
            assert_eq!(f.code(), code, "run {}: {f}", r.index);
            assert!(!r.success && r.touchdown.is_none());
        }
        assert_eq!(c.summary.failures_by_reason.get(code), Some(&6), "{:?}", c.summary.failures_by_reason);
        assert_eq!(c.summary.failed_runs, (0..6).collect::<Vec<u64>>());
    };

    // Dispersions of 10,000 km in r0: half the starts are inside the Moon.
    let c = campaign(|c| c.dispersions.r0_sigma = 1e7);
    let invalid: Vec<_> = c
        .records
        .iter()
        .filter(|r| r.failure.as_ref().is_some_and(|f| f.code() == "invalid_initial"))
        .collect();
    assert!(!invalid.is_empty() && invalid.len() < 6, "{} invalid starts", invalid.len());
    for r in invalid {
        assert!(r.initial.r < 1_737_400.0 + 50.0 && r.end_time == 0.0 && r.phase_change.is_none());
        assert!(r.failure.as_ref().unwrap().to_string().contains("initial.r"), "{:?}", r.failure);
    }

    // One Newton iteration cannot meet 1e-6 m from the paper's guess: the first sample fails.
    let c = campaign(|c| c.phase_a.flat.max_iterations = 1);
    only(&c, "guidance");
    assert!(c.records.iter().all(|r| r.end_time == 0.0 && r.guidance_solves == 0));

    // J2 at the largest finite value: the J2 acceleration overflows in the first step.
    let c = campaign(|c| c.moon.j2 = f64::MAX);
    only(&c, "non_finite");
    assert!(
        c.records
            .iter()
            .all(|r| r.end_time == 0.0 && r.failure.as_ref().unwrap().to_string().contains("t = 0.000"))
    );

    // 40 kg of propellant lasts 25 s at 1.58 kg/s.
    let c = campaign(|c| c.vehicle.dry_mass = c.vehicle.mass - 40.0);
    only(&c, "mass_depleted");
    for r in &c.records {
        assert!((r.propellant_kg - 40.0).abs() < 0.1 && (24.0..26.0).contains(&r.end_time), "{r:?}");
    }

    // Phase (a) takes over 350 s: a 100 s limit stops every run in flight.
    let c = campaign(|c| c.integrator.time_limit = 100.0);
    only(&c, "time_limit");
    assert!(c.records.iter().all(|r| (100.0..100.2).contains(&r.end_time)));
}
