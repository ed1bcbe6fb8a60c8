//! The bounds of a configuration's fields (model §1-9): each value checked for physical sense,
//! every violation reported with the field's name and its bound.

use gnc_core::GncError;

use super::{Config, MAX_STEPS_PER_RUN};

struct Check<'a> {
    errors: &'a mut Vec<String>,
}

impl Check<'_> {
    fn finite(&mut self, name: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.errors.push(format!("{name} = {v}: must be finite"));
            false
        }
    }
    fn positive(&mut self, name: &str, v: f64) {
        if self.finite(name, v) && v <= 0.0 {
            self.errors.push(format!("{name} = {v}: must be > 0"));
        }
    }
    fn non_negative(&mut self, name: &str, v: f64) {
        if self.finite(name, v) && v < 0.0 {
            self.errors.push(format!("{name} = {v}: must be >= 0"));
        }
    }
    /// A finite `v` above `hi` (a non-finite one is another check's).
    fn at_most(&mut self, name: &str, v: f64, hi: f64, why: &str) {
        if v.is_finite() && v > hi {
            self.errors.push(format!("{name} = {v}: must be <= {hi} {why}"));
        }
    }
    fn range(&mut self, name: &str, v: f64, lo: f64, hi: f64) {
        if self.finite(name, v) && !(lo..=hi).contains(&v) {
            self.errors.push(format!("{name} = {v}: must be in [{lo}, {hi}]"));
        }
    }
    /// The violations a gnc-core section reports, as `section.field = value: must be bound`.
    fn section(&mut self, section: &str, check: impl FnOnce(&mut dyn FnMut(GncError))) {
        check(&mut |e: GncError| {
            self.errors.push(format!("{section}.{} = {}: must be {}", e.name, e.value, e.bound));
        });
    }
    fn require(&mut self, ok: bool, msg: impl FnOnce() -> String) {
        if !ok {
            self.errors.push(msg());
        }
    }
}

impl Config {
    /// Every field out of its physical bound, each message naming the field and the bound
    /// (model §1-9): what needs no model. [`Config::validate`] adds the checks that do.
    pub(crate) fn field_errors(&self) -> Vec<String> {
        let mut errors = Vec::new();
        let mut c = Check { errors: &mut errors };
        let m = &self.moon;
        c.positive("moon.mu", m.mu);
        c.positive("moon.radius", m.radius);
        c.non_negative("moon.j2", m.j2);
        c.finite("moon.rotation_rate", m.rotation_rate);

        let v = &self.vehicle;
        c.positive("vehicle.mass", v.mass);
        c.non_negative("vehicle.dry_mass", v.dry_mass);
        c.require(v.dry_mass < v.mass || v.dry_mass.is_nan() || v.mass.is_nan(), || {
            format!("vehicle.dry_mass = {}: must be < vehicle.mass = {}", v.dry_mass, v.mass)
        });
        c.positive("vehicle.inertia_zz", v.inertia_zz);
        c.positive("vehicle.diameter", v.diameter);
        c.positive("vehicle.cm_height", v.cm_height);
        c.non_negative("vehicle.pad_offset", v.pad_offset);
        c.positive("vehicle.thrust", v.thrust);
        c.positive("vehicle.main_exhaust_velocity", v.main_exhaust_velocity);
        c.positive("vehicle.jet_thrust", v.jet_thrust);
        c.positive("vehicle.jet_blowdown_time", v.jet_blowdown_time);
        c.positive("vehicle.jet_exhaust_velocity", v.jet_exhaust_velocity);
        c.non_negative("vehicle.engine_arm", v.engine_arm);
        if [v.thrust, v.mass, m.mu, m.radius].iter().all(|x| x.is_finite() && *x > 0.0) {
            let g_surface = m.mu / (m.radius * m.radius);
            let accel = v.thrust / v.mass;
            c.require(accel > g_surface, || {
                format!(
                    "vehicle.thrust = {}: too weak to hover, thrust/mass = {accel:.4} m/s^2 must exceed \
                     surface gravity mu/R_M^2 = {g_surface:.4} m/s^2",
                    v.thrust
                )
            });
        }

        let o = &self.orbit;
        c.positive("orbit.periselenium_altitude", o.periselenium_altitude);
        c.finite("orbit.aposelenium_altitude", o.aposelenium_altitude);
        c.require(
            o.aposelenium_altitude >= o.periselenium_altitude || !o.aposelenium_altitude.is_finite(),
            || {
                format!(
                    "orbit.aposelenium_altitude = {}: must be >= orbit.periselenium_altitude = {}",
                    o.aposelenium_altitude, o.periselenium_altitude
                )
            },
        );
        c.finite("orbit.psi0_deg", o.psi0_deg);
        c.finite("orbit.rate0_deg_s", o.rate0_deg_s);

        let a = &self.phase_a;
        let b = &self.phase_b;
        let p = &self.pwm;
        c.section("phase_a", |r| a.check(r));
        c.section("phase_b", |r| b.check(r));
        c.section("control", |r| self.control.check(r));
        c.section("pwm", |r| p.check(r));
        c.section("thrust_estimation", |r| self.thrust_estimation.check(r));
        c.section("delay_estimation", |r| self.delay_estimation.check(r));
        c.section("target.hold", |r| self.target.hold.check(r));
        c.section("target.along_track", |r| self.target.along_track.check(r));
        // The filter squares these (variances): beyond the Moon's size its estimate overflows.
        let along = &self.target.along_track;
        let moon = "(the Moon's circumference is 1.09e7 m)";
        c.at_most("target.along_track.initial_error_m", along.initial_error_m, 1e7, moon);
        c.at_most("target.along_track.fix_noise_m", along.fix_noise_m, 1e7, moon);
        c.at_most(
            "target.along_track.velocity_noise_m_s",
            along.velocity_noise_m_s,
            1e3,
            "(an orbit is 1.7e3 m/s)",
        );
        c.section("target.recoast", |r| self.target.recoast_params(self.phase_a.guidance).check(r));
        c.section("target.raise_burn", |r| self.target.raise_burn.check(r));
        let hold = &self.target.hold;
        c.require(
            hold.hover_altitude_m <= a.hover_altitude || hold.hover_altitude_m.is_nan() || a.hover_altitude.is_nan(),
            || {
            format!(
                "target.hold.hover_altitude_m = {}: must be <= phase_a.hover_altitude = {} (phase (b) hovers below phase (a)'s hover point)",
                hold.hover_altitude_m, a.hover_altitude
            )
            },
        );
        c.require(
            a.hover_altitude > v.cm_height || a.hover_altitude.is_nan() || v.cm_height.is_nan(),
            || {
                format!(
                    "phase_a.hover_altitude = {}: must be > vehicle.cm_height = {}",
                    a.hover_altitude, v.cm_height
                )
            },
        );
        c.require(
            a.hover_altitude < o.periselenium_altitude
                || a.hover_altitude.is_nan()
                || o.periselenium_altitude.is_nan(),
            || {
                format!(
                    "phase_a.hover_altitude = {}: must be < orbit.periselenium_altitude = {}",
                    a.hover_altitude, o.periselenium_altitude
                )
            },
        );
        if [v.thrust, v.mass, v.main_exhaust_velocity, a.dt].iter().all(|x| x.is_finite() && *x > 0.0) {
            c.require(v.thrust / v.mass * a.dt < v.main_exhaust_velocity, || {
                format!(
                    "phase_a.dt = {}: thrust/mass * dt must be < vehicle.main_exhaust_velocity (Eq. 20)",
                    a.dt
                )
            });
        }
        if p.duty_cycle > 0.0 && p.duty_cycle.is_finite() {
            for (name, dt) in [("phase_a.dt", a.dt), ("phase_b.dt", b.dt)] {
                let n = dt / p.duty_cycle;
                c.require(n.is_finite() && n >= 1.0 && (n - n.round()).abs() < 1e-9, || {
                    format!(
                        "{name} = {dt}: must be a whole multiple of pwm.duty_cycle = {} (samples fall on control cycles)",
                        p.duty_cycle
                    )
                });
            }
        }

        let d = &self.dispersions;
        c.non_negative("dispersions.r0_sigma", d.r0_sigma);
        c.non_negative("dispersions.v0_sigma", d.v0_sigma);
        c.non_negative("dispersions.psi0_sigma_deg", d.psi0_sigma_deg);
        c.non_negative("dispersions.rate0_sigma_deg_s", d.rate0_sigma_deg_s);

        let e = &self.envelope;
        c.finite("envelope.v_r_min", e.v_r_min);
        c.finite("envelope.v_r_max", e.v_r_max);
        c.require(e.v_r_min <= e.v_r_max || e.v_r_min.is_nan() || e.v_r_max.is_nan(), || {
            format!("envelope.v_r_min = {}: must be <= envelope.v_r_max = {}", e.v_r_min, e.v_r_max)
        });
        c.non_negative("envelope.v_t_rel_max", e.v_t_rel_max);
        c.non_negative("envelope.tilt_max_deg", e.tilt_max_deg);
        c.non_negative("envelope.rate_max_deg_s", e.rate_max_deg_s);

        for (name, sigma) in self.navigation.fields() {
            c.non_negative(name, sigma);
        }
        for (name, sigma) in self.actuators.fields() {
            c.non_negative(name, sigma);
        }
        c.non_negative("mass_properties.inertia_bias_rel", self.mass_properties.inertia_bias_rel);
        self.check_delays(&mut c, 1.0);

        let t = &self.target;
        if let Some(site) = t.site_downrange_km {
            c.positive("target.site_downrange_km", site);
        }
        c.range("target.coast_limit_s", t.coast_limit_s, 1.0, 1000.0);
        // Only with a site: a free-range descent never coasts.
        c.require(
            t.site_downrange_km.is_none()
                || t.coast_limit_s < self.integrator.time_limit
                || t.coast_limit_s.is_nan()
                || self.integrator.time_limit.is_nan(),
            || {
                format!(
                    "target.coast_limit_s = {}: must be < integrator.time_limit = {}",
                    t.coast_limit_s, self.integrator.time_limit
                )
            },
        );
        if let Some(margin) = t.ignition_margin_km {
            c.range("target.ignition_margin_km", margin, -50.0, 50.0);
        }
        c.finite("target.ignition_floor_m", t.ignition_floor_m);
        if let Some(horizon) = t.site_horizon_s {
            c.range("target.site_horizon_s", horizon, 0.0, 300.0);
        }
        c.require(
            (0.0..a.hover_altitude).contains(&t.ignition_floor_m)
                || t.ignition_floor_m.is_nan()
                || a.hover_altitude.is_nan(),
            || {
                format!(
                    "target.ignition_floor_m = {}: must be in [0, phase_a.hover_altitude = {})",
                    t.ignition_floor_m, a.hover_altitude
                )
            },
        );

        let i = &self.integrator;
        c.range("integrator.max_step", i.max_step, 1e-6, 1.0);
        c.positive("integrator.time_limit", i.time_limit);
        let steps = i.time_limit / i.max_step + 3.0 * i.time_limit / p.duty_cycle;
        c.require(steps.is_nan() || steps <= MAX_STEPS_PER_RUN, || {
            let longest = MAX_STEPS_PER_RUN / (1.0 / i.max_step + 3.0 / p.duty_cycle);
            format!(
                "integrator.time_limit = {}: must be <= {longest:.2} s, so that time_limit / integrator.max_step \
                 + 3 time_limit / pwm.duty_cycle <= {MAX_STEPS_PER_RUN:e} steps (the work and history of \
                 one run)",
                i.time_limit
            )
        });
        c.range("integrator.touchdown_tolerance", i.touchdown_tolerance, 1e-9, 1e-3);
        if c.errors.is_empty() {
            self.check_braking(&mut c);
        }
        errors
    }

    /// The engine delays that, multiplied by `error_scale`, are not shorter than phase_b.dt.
    pub(crate) fn delay_errors(&self, error_scale: f64) -> Vec<String> {
        let mut errors = Vec::new();
        self.check_delays(&mut Check { errors: &mut errors }, error_scale);
        errors
    }

    /// The nominal start must be brakeable: within the time limit at full thrust
    /// ([`Config::min_braking_time`]), and with the propellant above the dry mass
    /// (c ln(m0 / m_dry) >= v0). Called on an otherwise valid configuration.
    fn check_braking(&self, c: &mut Check<'_>) {
        let v = &self.vehicle;
        let v0 = self.braking_speed();
        let limit = self.integrator.time_limit;
        let t_min = self.min_braking_time();
        c.require(t_min < limit, || {
            let thrust_min = v.mass * v.main_exhaust_velocity * -libm::expm1(-v0 / v.main_exhaust_velocity) / limit;
            format!(
                "vehicle.thrust = {}: cannot brake the nominal start within integrator.time_limit = {limit} s: \
                 removing the surface-relative speed v0 = {v0:.1} m/s takes at least (m0 c / T)(1 - exp(-v0 / c)) \
                 = {t_min:.1} s at full thrust; must be > {thrust_min:.1} N (or a longer time limit)",
                v.thrust
            )
        });
        if v.dry_mass > 0.0 {
            let dv = v.main_exhaust_velocity * libm::log(v.mass / v.dry_mass);
            c.require(dv > v0, || {
                format!(
                    "vehicle.dry_mass = {}: the propellant cannot brake the nominal start: its velocity change \
                     c ln(m0 / m_dry) = {dv:.1} m/s must exceed the surface-relative speed v0 = {v0:.1} m/s, \
                     so dry_mass must be < {:.1} kg",
                    v.dry_mass,
                    v.mass * libm::exp(-v0 / v.main_exhaust_velocity)
                )
            });
        }
    }

    /// Checks that the engine delays, multiplied by `error_scale`, stay shorter than phase_b.dt:
    /// a command then takes effect before the next one (the simulator holds one pending
    /// engine transition).
    fn check_delays(&self, c: &mut Check<'_>, error_scale: f64) {
        let dt = self.phase_b.dt;
        for (name, delay) in [
            ("actuators.ignition_delay", self.actuators.ignition_delay),
            ("actuators.shutdown_delay", self.actuators.shutdown_delay),
        ] {
            let scaled = delay * error_scale;
            c.require(scaled < dt || scaled.is_nan() || dt.is_nan(), || {
                if error_scale == 1.0 {
                    format!("{name} = {delay}: must be < phase_b.dt = {dt}")
                } else {
                    format!(
                        "{name} = {delay}: times the error scale {error_scale} must be < phase_b.dt = {dt}"
                    )
                }
            });
        }
    }
}
