//! Any valid configuration and any dispersion give a record, never a panic or a non-finite
//! number: failures are recorded with their reason.

use lander_sim::table::{Cell, RUN_COLUMNS};
use lander_sim::{Config, fly_run};
use proptest::prelude::*;

/// Cases per property: `default`, or `PROPTEST_CASES` when set (`scripts/soak.sh` runs many
/// more, from fresh random seeds; `scripts/test.sh` pins `PROPTEST_RNG_SEED`).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(48), ..ProptestConfig::default() })]

    #[test]
    fn every_run_ends_in_a_finite_record(
        seed in 0u64..1_000_000,
        index in 0u64..1_000_000,
        scale in 0.0f64..6.0,
        thrust_factor in 0.6f64..1.6,
        inertia_factor in 0.5f64..2.0,
        estimate_factor in 0.5f64..1.5,
        anti_windup in any::<bool>(),
        terminal_horizon in prop_oneof![Just(0.0), 0.0f64..1.0],
    ) {
        let mut cfg = Config::default();
        cfg.vehicle.thrust *= thrust_factor;
        cfg.vehicle.inertia_zz *= inertia_factor;
        cfg.control.inertia_estimate_factor = estimate_factor;
        cfg.control.freeze_adaptation_when_saturated = anti_windup;
        cfg.phase_b.terminal_jet_horizon = terminal_horizon;
        let r = fly_run(&cfg, seed, index, scale, false).unwrap().record;
        prop_assert_eq!(r.success, r.failure.is_none());
        prop_assert!(!r.success || r.touchdown.is_some());
        for col in RUN_COLUMNS {
            if let Cell::Float(Some(x)) = (col.get)(&r) {
                prop_assert!(x.is_finite(), "{} = {} in {:?}", col.name, x, r);
            }
        }
        if let Some(td) = r.touchdown {
            prop_assert!(td.time_of_flight_s > 0.0 && td.propellant_kg >= 0.0);
            prop_assert!(r.propellant_kg <= cfg.vehicle.mass);
        }
    }
}
