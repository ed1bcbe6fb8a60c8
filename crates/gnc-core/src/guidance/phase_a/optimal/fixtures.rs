//! The problems the unit tests of the optimal law solve.

use super::{OptimalProblem, OptimalSettings, TiltLimit};

/// The paper's periselenium start without a tilt limit (the minimum-time problem).
pub(super) fn nominal() -> OptimalProblem {
    OptimalProblem {
        r0: 1_752_400.0,
        v_r0: 0.0,
        v_t0: 1692.338352097378,
        m0: 1283.0,
        mu: 4.902800066e12,
        radius: 1_737_400.0,
        j2: 2.033e-4,
        thrust: 4730.0,
        exhaust_velocity: 3000.0,
        r_f: 1_737_450.0,
        v_t_f: 2.6617e-6 * 1_737_400.0,
        tilt_limit: TiltLimit::NONE,
    }
}

/// The default settings' terminal tilt limit on the nominal start.
pub(super) fn limited() -> OptimalProblem {
    OptimalProblem { tilt_limit: OptimalSettings::default().tilt_limit(), ..nominal() }
}
