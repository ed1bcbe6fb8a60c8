//! Campaign-level tests: determinism across threads and chunkings, failure isolation, and the
//! default 100-run campaign's statistics (pinned to this build, and against the paper's Tables 1
//! and 2 within sampling error).

mod pinned;

use lander_sim::report::write_campaign;
use lander_sim::{CampaignOptions, Config, fly_run, run_campaign, run_range};
use pinned::Pinned;

fn opts(threads: usize) -> CampaignOptions<'static> {
    CampaignOptions { threads: Some(threads), ..CampaignOptions::default() }
}

/// The paper's default campaign: seed 1, 100 runs, every run a soft touchdown.
fn default_campaign() -> lander_sim::Campaign {
    let c = run_campaign(&Config::default(), 1, 100, &CampaignOptions::default()).unwrap();
    assert_eq!(
        c.summary.soft_touchdowns,
        100,
        "failed runs {:?}: {:?}",
        c.summary.failed_runs,
        c.records.iter().filter_map(|r| r.failure.as_ref()).collect::<Vec<_>>()
    );
    c
}

/// The statistics of the default campaign are those of this build, pinned in
/// `tests/data/pinned/campaign_100_seed1.json` (see `pinned` for the tolerance;
/// `LANDER_BLESS=1 cargo test -p lander-sim --test campaign` rewrites it).
#[test]
fn the_default_campaign_keeps_this_builds_pinned_statistics() {
    let c = default_campaign();
    let s = &c.summary;
    let t = &s.touchdown;
    let mut pinned = Pinned::open("campaign_100_seed1");
    for (name, stats) in [
        ("v_r", t.v_r),
        ("v_t_rel", t.v_t_rel),
        ("tilt", t.tilt_deg),
        ("rate", t.rate_deg_s),
        ("t_f", t.time_of_flight_s),
        ("propellant", t.propellant_kg),
        ("phase (a)", s.phase_change.duration_s),
    ] {
        let stats = stats.unwrap();
        pinned.check(&format!("{name} mean"), stats.mean);
        pinned.check(&format!("{name} std"), stats.std);
    }
    for (i, pad) in s.pads.iter().enumerate() {
        let v_r = pad.v_r.unwrap();
        pinned.check(&format!("pad {} v_r min", i + 1), v_r.min);
    }
    pinned.finish();
    // Pads 1 and 2 are out of the plane: identical to each other (Table 2).
    assert_eq!(s.pads[0], s.pads[1]);
    assert!(s.success_ci95[0] > 0.95 && s.success_ci95[1] == 1.0);
}

/// The paper's Tables 1 and 2 (model §8), 100 runs, beside this campaign's 100 runs of another
/// random stream: both are samples, so a mean differs from the paper's by sampling error of
/// standard deviation sqrt(s_paper^2 + s_ours^2) / sqrt(100), and a standard deviation (of a
/// near-Gaussian quantity) by sqrt((s_paper^2 + s_ours^2) / (2 * 100)). Each comparison allows
/// 4 such standard errors (a false alarm once in 16,000 comparisons for a faithful model).
/// The tilt and rate spreads are not compared: the paper's 0.195 deg and 0.385 deg/s are larger
/// than this model's (and than the independent SciPy implementation's, 0.066 deg and 0.236
/// deg/s), a departure docs/model.md §8 documents; the check is that ours are the smaller.
#[test]
fn the_default_campaign_agrees_with_the_papers_tables_within_sampling_error() {
    const N: f64 = 100.0;
    const K: f64 = 4.0;
    let c = default_campaign();
    let t = &c.summary.touchdown;
    let mean_agrees = |name: &str, ours: lander_sim::stats::Stats, paper_mean: f64, paper_std: f64| {
        let se = ((paper_std * paper_std + ours.std * ours.std) / N).sqrt();
        let z = (ours.mean - paper_mean) / se;
        assert!(
            z.abs() <= K,
            "{name} mean: {} vs the paper's {paper_mean} ({z:.2} standard errors)",
            ours.mean
        );
    };
    let std_agrees = |name: &str, ours: lander_sim::stats::Stats, paper_std: f64| {
        let se = ((paper_std * paper_std + ours.std * ours.std) / (2.0 * N)).sqrt();
        let z = (ours.std - paper_std) / se;
        assert!(z.abs() <= K, "{name} std: {} vs the paper's {paper_std} ({z:.2} standard errors)", ours.std);
    };
    // Table 1: (mean, std) of v_r,f, v_t,R,f, psi_f error, psi'_f and t_f.
    let table_1 = [
        ("v_r", t.v_r, -0.603, 0.182),
        ("v_t_rel", t.v_t_rel, 1.14e-2, 5.86e-2),
        ("tilt", t.tilt_deg, -2.82e-3, 0.195),
        ("rate", t.rate_deg_s, 1.29e-2, 0.385),
        ("t_f", t.time_of_flight_s, 378.3, 5.8),
    ];
    for (name, ours, mean, std) in table_1 {
        mean_agrees(name, ours.unwrap(), mean, std);
    }
    for (name, ours, _, std) in &table_1[..2] {
        std_agrees(name, ours.unwrap(), *std);
    }
    std_agrees("t_f", t.time_of_flight_s.unwrap(), 5.8);
    assert!(t.tilt_deg.unwrap().std < 0.195 && t.rate_deg_s.unwrap().std < 0.385);
    // Table 2, per pad: v_r,f -0.603 on all four, std 0.182/0.182/0.184/0.181; v_t,R,f 1.12e-2
    // on all four, std 5.84e-2/5.84e-2/5.85e-2/5.84e-2.
    let v_r_std = [0.182, 0.182, 0.184, 0.181];
    let v_t_std = [5.84e-2, 5.84e-2, 5.85e-2, 5.84e-2];
    for (i, pad) in c.summary.pads.iter().enumerate() {
        let name = format!("pad {}", i + 1);
        mean_agrees(&format!("{name} v_r"), pad.v_r.unwrap(), -0.603, v_r_std[i]);
        std_agrees(&format!("{name} v_r"), pad.v_r.unwrap(), v_r_std[i]);
        mean_agrees(&format!("{name} v_t_rel"), pad.v_t_rel.unwrap(), 1.12e-2, v_t_std[i]);
        std_agrees(&format!("{name} v_t_rel"), pad.v_t_rel.unwrap(), v_t_std[i]);
    }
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

    // 558 kg of propellant (the configuration takes no dry mass above 731 kg: the rest could
    // not brake the start at all) lasts 354 s at 1.58 kg/s, less what the side jets use, and
    // phase (a) outlasts it.
    let c = campaign(|c| c.vehicle.dry_mass = 725.0);
    only(&c, "mass_depleted");
    for r in &c.records {
        assert!((r.propellant_kg - 558.0).abs() < 0.1 && (350.0..354.0).contains(&r.end_time), "{r:?}");
    }

    // Phase (a) takes over 352 s (the configuration takes no limit under 350.1 s, the least
    // braking time): a 352 s limit stops every run in flight.
    let c = campaign(|c| c.integrator.time_limit = 352.0);
    only(&c, "time_limit");
    assert!(c.records.iter().all(|r| (352.0..352.2).contains(&r.end_time)));
}

/// docs/results.md, "Larger campaigns": 10,000 runs of seed 1 at the paper's dispersions, every
/// one soft, no pad below -0.9948 m/s (rounded there to 4 decimals).
#[test]
#[ignore = "10,000 descents (about a minute of a debug build): the slow tier, scripts/test.sh --slow"]
fn ten_thousand_runs_at_the_papers_dispersions_all_land_soft() {
    let c = run_campaign(&Config::default(), 1, 10_000, &CampaignOptions::default()).unwrap();
    assert_eq!(c.summary.soft_touchdowns, 10_000, "failures {:?}", c.summary.failures_by_reason);
    let lowest_pad = c.summary.pads.iter().map(|p| p.v_r.unwrap().min).fold(f64::INFINITY, f64::min);
    assert!((lowest_pad - -0.9948).abs() < 5e-5, "lowest pad v_r {lowest_pad}");
}
