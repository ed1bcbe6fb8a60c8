//! The landing site's part of a campaign's summary (model §13), recomputed from its records: the
//! touchdowns within 50 m, the runs that gave the site up by reason, the powered descent, and
//! the same statistics from a campaign split in two and merged (as blocks and a resume are).

use lander_sim::campaign::stats::{SITE_MISS_BOUND_M, Stats};
use lander_sim::montecarlo::{CampaignOptions, run_campaign};
use lander_sim::{Config, SummaryAccumulator};
use std::collections::BTreeMap;

/// The error budget with the site of configs/pinpoint-errors.toml, flown by the optimal law at
/// twice the errors with half the ignition margin: some runs find the site short of their reach
/// and give it up (about 4% of them, configs/pinpoint-errors.toml).
fn giving_up() -> Config {
    let text = [
        include_str!("../../../configs/error-budget.toml"),
        include_str!("../../../configs/pinpoint-errors.toml"),
    ]
    .join("\n");
    let mut cfg = Config::from_toml_str(&text).unwrap();
    cfg.phase_a.guidance = gnc_core::GuidanceLaw::Optimal;
    cfg.target.ignition_margin_km = Some(11.0);
    cfg
}

#[test]
fn the_site_summary_counts_what_the_records_hold() {
    let cfg = giving_up();
    let opts = CampaignOptions { error_scale: 2.0, ..CampaignOptions::default() };
    let c = run_campaign(&cfg, 1, 120, &opts).unwrap();
    let site = c.summary.site.as_ref().expect("a site campaign has site statistics");

    let mut given_up = BTreeMap::new();
    for r in &c.records {
        if let Some(reason) = &r.site_given_up {
            *given_up.entry(reason.clone()).or_insert(0usize) += 1;
            assert!(
                r.site_given_up_s.is_some() && r.site_given_up_m.is_some(),
                "run {}: when and how much",
                r.index
            );
        }
    }
    assert!(!given_up.is_empty(), "the campaign exercises the count: some run gives the site up");
    assert_eq!(site.given_up, given_up);

    let within = c.records.iter().filter_map(|r| r.miss_m).filter(|m| m.abs() <= SITE_MISS_BOUND_M).count();
    assert_eq!(site.within_50_m, within);
    assert!(
        within < c.summary.touchdowns,
        "the campaign exercises the bound: some touchdown lands beyond it"
    );

    let powered = Stats::of(
        c.records.iter().filter_map(|r| r.touchdown.map(|t| t.time_of_flight_s - r.coast_s.unwrap())),
    )
    .unwrap();
    let p = site.powered_descent_s.unwrap();
    assert_eq!(p.count, c.summary.touchdowns);
    assert!(
        (p.mean - powered.mean).abs() <= 1e-9 * powered.mean
            && (p.std - powered.std).abs() <= 1e-9 * powered.std
    );
    let coast = site.coast_s.unwrap();
    let tof = c.summary.touchdown.time_of_flight_s.unwrap();
    assert!(p.mean < tof.mean && coast.mean > 0.0, "the powered descent leaves the coast out");

    // Split in two and merged: the same counts.
    let (mut a, mut b) = (SummaryAccumulator::default(), SummaryAccumulator::default());
    let (first, second) = c.records.split_at(50);
    first.iter().for_each(|r| a.push(r));
    second.iter().for_each(|r| b.push(r));
    a.merge(&b);
    let merged = a.finish(1, 1.0, 0.0).site.unwrap();
    assert_eq!((merged.given_up, merged.within_50_m), (site.given_up.clone(), site.within_50_m));
    assert_eq!(merged.powered_descent_s.unwrap().count, p.count);
}

/// The history says from when the site was given up: `site_given_up` 0 until the guidance
/// sample that gave it up (its time the record's `site_given_up_s`), 1 from it to the end; 0
/// throughout for a run that kept its site.
#[test]
fn the_history_marks_the_site_given_up_from_its_sample() {
    let cfg = giving_up();
    let opts = CampaignOptions { error_scale: 2.0, ..CampaignOptions::default() };
    let c = run_campaign(&cfg, 1, 60, &opts).unwrap();
    let given = c.records.iter().find(|r| r.site_given_up.is_some()).expect("a run gives the site up");
    let kept = c.records.iter().find(|r| r.site_given_up.is_none() && r.success).unwrap();
    let scales = lander_sim::Scales { dispersion: 1.0, error: 2.0 };
    for (r, gives_up) in [(given, true), (kept, false)] {
        let flight = lander_sim::montecarlo::fly_run(&cfg, 1, r.index, scales, true).unwrap();
        assert_eq!(&flight.record, r, "the re-flown run is the campaign's");
        let h = flight.history.unwrap();
        let first = h.iter().position(|row| row.site_given_up == 1);
        if !gives_up {
            assert_eq!(first, None, "run {}", r.index);
            continue;
        }
        let first = first.expect("the history marks it");
        let at = r.site_given_up_s.unwrap();
        assert!(
            h[first].t >= at && (first == 0 || h[first - 1].t <= at),
            "run {}: {} vs {at}",
            r.index,
            h[first].t
        );
        assert!(h[first..].iter().all(|row| row.site_given_up == 1), "run {}: marked to the end", r.index);
    }
}
