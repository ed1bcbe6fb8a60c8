//! Does it stay up? The settling of the lander after its first pad contact on a slope
//! (docs/model.md §14, docs/terrain.md): the energy method of a plastic catch at one pad, and a
//! planar rigid-body contact simulation of the seconds after the first contact.
//!
//! Everything here is in the terrain frame of the plane of the two in-plane pads: `x` along the
//! terrain, positive downhill, `z` along the terrain's outward normal. The body angle `phi` is the
//! angle of the body's axis from the terrain normal, counter-clockwise (a body leaning downhill has
//! `phi < 0`); the pads are at `(+a, -h)` (the downhill pad) and `(-a, -h)` (the uphill pad) in the
//! body frame, `a` = `vehicle.pad_offset`, `h` = `vehicle.cm_height`. A tilt from the local vertical
//! (`tilt_deg`, positive leaning downhill) is the body's angle from the terrain normal plus the
//! slope: an upright lander (`tilt_deg = 0`) on a slope theta leans theta uphill of the terrain
//! normal, so its uphill pad touches first; a lander aligned with the terrain has
//! `tilt_deg = slope_deg`.
//!
//! The catching pad is the leading pad: the downhill one when the speed along the terrain is
//! `>= 0`, the uphill one otherwise. Nothing here is part of a flight: it is a standalone check.

use crate::config::Config;
use crate::error::ConfigError;

/// The planar mass geometry that decides the settling (docs/model.md §14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Half-span of the in-plane pads from the axis, a, m (`vehicle.pad_offset`).
    pub pad_offset: f64,
    /// Height of the centre of mass above the pads, h, m (`vehicle.cm_height`).
    pub cm_height: f64,
    /// Moment of inertia about the centre of mass per unit mass, J/m, m^2
    /// (`vehicle.inertia_zz / vehicle.mass`, constant as the inertia scales with the mass).
    pub inertia_per_mass: f64,
}

impl Geometry {
    /// The geometry of the configuration's vehicle.
    pub fn of(cfg: &Config) -> Geometry {
        let v = &cfg.vehicle;
        Geometry { pad_offset: v.pad_offset, cm_height: v.cm_height, inertia_per_mass: v.inertia_zz / v.mass }
    }

    /// Every field finite and > 0, or an error naming the configuration field.
    pub fn check(&self) -> Result<(), ConfigError> {
        let fields = [
            ("vehicle.pad_offset", self.pad_offset),
            ("vehicle.cm_height", self.cm_height),
            ("vehicle.inertia_zz / vehicle.mass", self.inertia_per_mass),
        ];
        for (name, value) in fields {
            if !(value.is_finite() && value > 0.0) {
                return Err(argument(name, value, "must be finite and > 0 for the settling check"));
            }
        }
        Ok(())
    }

    /// Distance from a pad to the centre of mass, |r| = sqrt(a^2 + h^2), m.
    pub fn pad_to_cm(&self) -> f64 {
        self.pad_offset.hypot(self.cm_height)
    }

    /// The static tip angle atan(a / h), rad: the tilt from the local vertical at which the centre
    /// of mass is above a pad.
    pub fn static_tip_angle(&self) -> f64 {
        libm::atan2(self.pad_offset, self.cm_height)
    }
}

/// Surface gravity of the configuration's Moon, g = mu / R^2, m/s^2.
pub fn surface_gravity(cfg: &Config) -> f64 {
    cfg.moon.mu / (cfg.moon.radius * cfg.moon.radius)
}

/// The barrier angle of a catch, beta = atan(a / h) - theta at the downhill pad and
/// atan(a / h) + theta at the uphill one (docs/model.md §14), rad, for a body aligned with a
/// terrain of slope `slope` (rad): the rotation about the catching pad that brings the centre of
/// mass above it. Zero or negative on a slope at or beyond the static tip angle.
pub fn barrier_angle(geom: &Geometry, slope: f64, downhill: bool) -> f64 {
    if downhill { geom.static_tip_angle() - slope } else { geom.static_tip_angle() + slope }
}

/// The barrier energy per unit mass, g |r| (1 - cos beta), J/kg: the work against gravity that
/// brings the centre of mass above the catching pad (docs/model.md §14); 0 for beta <= 0.
pub fn barrier_energy(geom: &Geometry, gravity: f64, slope: f64, downhill: bool) -> f64 {
    let beta = barrier_angle(geom, slope, downhill);
    if beta <= 0.0 { 0.0 } else { gravity * geom.pad_to_cm() * (1.0 - libm::cos(beta)) }
}

/// The energy method's critical speed along the terrain, m/s (docs/model.md §14): the speed
/// `|u|` above which a plastic catch at the leading pad (angular momentum about it conserved) of
/// a body aligned with the terrain, not rotating and moving `v_normal` (m/s, >= 0) into the
/// terrain, leaves more kinetic energy than the barrier:
///
/// u_crit = sqrt(2 g |r| (1 - cos beta) (J/m + a^2 + h^2)) / h + a w / h,
///
/// which for w = 0 is u_crit^2 = 2 g |r| (1 - cos beta) (J/m + a^2 + h^2) / h^2. `slope` in rad,
/// `downhill` the sense of the motion along the terrain. Zero where beta <= 0 (the body tips at
/// rest).
pub fn critical_speed(geom: &Geometry, gravity: f64, slope: f64, v_normal: f64, downhill: bool) -> f64 {
    if barrier_angle(geom, slope, downhill) <= 0.0 {
        return 0.0;
    }
    let (a, h) = (geom.pad_offset, geom.cm_height);
    let inertia_pad = geom.inertia_per_mass + a * a + h * h;
    (2.0 * barrier_energy(geom, gravity, slope, downhill) * inertia_pad).sqrt() / h + a * v_normal / h
}

/// The energy method's tip margin (docs/model.md §14): the kinetic energy after a plastic catch
/// at the leading pad, 0.5 (h |u| - a w)^2 / (J/m + a^2 + h^2) per unit mass (0 when the speed
/// into the terrain turns the catch away from tipping), over the barrier energy. Below 1 the
/// body stays up by this method; infinite on a slope at or beyond the static tip angle of the
/// leading pad (no barrier) with any kinetic energy or none. Body aligned with the terrain, not
/// rotating; `slope` in rad, `v_tangential` > 0 downhill, `v_normal` >= 0 into the terrain.
pub fn tip_margin(geom: &Geometry, gravity: f64, slope: f64, v_tangential: f64, v_normal: f64) -> f64 {
    let downhill = v_tangential >= 0.0;
    let barrier = barrier_energy(geom, gravity, slope, downhill);
    if barrier <= 0.0 {
        return f64::INFINITY;
    }
    let (a, h) = (geom.pad_offset, geom.cm_height);
    let moment = (h * v_tangential.abs() - a * v_normal).max(0.0);
    0.5 * moment * moment / (geom.inertia_per_mass + a * a + h * h) / barrier
}

/// The contact model of the settling simulation (docs/terrain.md): at each pad that penetrates
/// the terrain a normal force, stiff up to the leg's preload and soft beyond it (the leg strokes),
/// with a damper; regularised Coulomb friction; fixed-step semi-implicit Euler integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    /// Natural frequency of one pad's stiff contact with the vehicle's whole mass on it, Hz: the
    /// stiffness is m (2 pi f)^2 per pad up to the preload.
    pub pad_frequency_hz: f64,
    /// The force of one pad at which its leg begins to stroke, in units of the vehicle's weight
    /// m g.
    pub leg_preload: f64,
    /// Natural frequency of a stroking leg with the vehicle's whole mass on it, Hz: beyond the
    /// preload the force grows by m (2 pi f)^2 per metre.
    pub leg_frequency_hz: f64,
    /// Damping ratio of the leg's damper at the stroke's frequency: c = 2 zeta m (2 pi f_leg).
    pub damping_ratio: f64,
    /// Friction coefficient of a catching pad (a pad held by a rock, a crater rim or a berm).
    pub catch_friction: f64,
    /// Friction coefficient of a pad that does not catch (a pad on rigid smooth ground).
    pub slip_friction: f64,
    /// Slip speed of the regularised friction, m/s: below it the friction force grows linearly
    /// with the pad's speed along the terrain up to mu N.
    pub slip_speed: f64,
    /// Integration step, s.
    pub step: f64,
    /// Longest simulated time after the first contact, s.
    pub duration: f64,
}

impl Default for ContactModel {
    fn default() -> Self {
        ContactModel {
            pad_frequency_hz: 20.0,
            leg_preload: 1.0,
            leg_frequency_hz: 0.75,
            damping_ratio: 0.5,
            catch_friction: 5.0,
            slip_friction: 0.6,
            slip_speed: 0.02,
            step: 1e-4,
            duration: 6.0,
        }
    }
}

/// The most integration steps one settling simulation may take (duration / step).
pub const MAX_STEPS: f64 = 2e6;

impl ContactModel {
    /// Every field in its bound, or an error naming it.
    pub fn check(&self) -> Result<(), ConfigError> {
        let positive = [
            ("pad_frequency_hz", self.pad_frequency_hz),
            ("leg_frequency_hz", self.leg_frequency_hz),
            ("damping_ratio", self.damping_ratio),
            ("slip_speed", self.slip_speed),
            ("step", self.step),
            ("duration", self.duration),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(argument(name, value, "must be finite and > 0"));
            }
        }
        for (name, value) in [("catch_friction", self.catch_friction), ("slip_friction", self.slip_friction)]
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(argument(name, value, "must be finite and >= 0"));
            }
        }
        if self.leg_frequency_hz > self.pad_frequency_hz {
            return Err(argument("leg_frequency_hz", self.leg_frequency_hz, "must be <= pad_frequency_hz"));
        }
        if self.step * 2.0 * std::f64::consts::PI * self.pad_frequency_hz > 0.1 {
            return Err(argument("step", self.step, "must be <= 0.1 / (2 pi pad_frequency_hz)"));
        }
        if self.duration / self.step > MAX_STEPS {
            return Err(argument("duration", self.duration, "duration / step must be <= 2e6 steps"));
        }
        Ok(())
    }
}

/// The state of the lander at its first pad contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstContact {
    /// Slope of the terrain at pad scale, deg, in [0, 60).
    pub slope_deg: f64,
    /// Speed along the terrain, m/s, positive downhill, |v| <= 10.
    pub v_tangential: f64,
    /// Speed into the terrain, m/s, in [0, 10].
    pub v_normal: f64,
    /// Tilt of the body's axis from the local vertical, deg, positive leaning downhill (0:
    /// upright; `slope_deg`: aligned with the terrain), in (-60, 60), and within 60 deg of the
    /// terrain normal.
    pub tilt_deg: f64,
    /// Rotation rate, deg/s, positive turning downhill, |rate| <= 90.
    pub rate_deg_s: f64,
    /// Whether the leading pad catches (friction `catch_friction`) or slips like the other
    /// (`slip_friction`).
    pub pad_catches: bool,
}

impl FirstContact {
    /// Every field in its bound, or an error naming it and the bound.
    pub fn check(&self) -> Result<(), ConfigError> {
        let finite = |name: &'static str, v: f64| {
            if v.is_finite() { Ok(()) } else { Err(argument(name, v, "must be finite")) }
        };
        finite("slope_deg", self.slope_deg)?;
        if !(0.0..60.0).contains(&self.slope_deg) {
            return Err(argument("slope_deg", self.slope_deg, "must be in [0, 60) deg"));
        }
        finite("v_tangential", self.v_tangential)?;
        if self.v_tangential.abs() > 10.0 {
            return Err(argument("v_tangential", self.v_tangential, "must be in [-10, 10] m/s"));
        }
        finite("v_normal", self.v_normal)?;
        if !(0.0..=10.0).contains(&self.v_normal) {
            return Err(argument("v_normal", self.v_normal, "must be in [0, 10] m/s (into the terrain)"));
        }
        finite("tilt_deg", self.tilt_deg)?;
        if self.tilt_deg.abs() >= 60.0 {
            return Err(argument("tilt_deg", self.tilt_deg, "must be in (-60, 60) deg"));
        }
        if (self.tilt_deg - self.slope_deg).abs() >= 60.0 {
            return Err(argument(
                "tilt_deg",
                self.tilt_deg,
                "must be within 60 deg of the terrain normal: |tilt_deg - slope_deg| < 60",
            ));
        }
        finite("rate_deg_s", self.rate_deg_s)?;
        if self.rate_deg_s.abs() > 90.0 {
            return Err(argument("rate_deg_s", self.rate_deg_s, "must be in [-90, 90] deg/s"));
        }
        Ok(())
    }
}

/// How the settling ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The lander tipped over: its centre of mass passed beyond a pad with the rotation carrying it
    /// further.
    pub tipped: bool,
    /// Tilt from the local vertical, deg, positive leaning downhill: at rest (or at the end of
    /// the simulated time) when it stays up, the pad-scale slope once both pads are down; when it
    /// tips, the tilt at which the tip was found (beyond the static tip angle).
    pub resting_tilt_deg: f64,
    /// The energy method's [`tip_margin`] of the touchdown's speeds.
    pub tip_margin: f64,
}

/// The settling of the configuration's vehicle after its first pad contact on the Moon's surface
/// gravity, with the default [`ContactModel`]: [`settle`].
pub fn touchdown_outcome(cfg: &Config, contact: &FirstContact) -> Result<Outcome, ConfigError> {
    settle(&Geometry::of(cfg), surface_gravity(cfg), contact, &ContactModel::default())
}

/// The settling of a lander of geometry `geom` under gravity `gravity` (m/s^2) from `contact`
/// (docs/model.md §14): the contact simulation decides `tipped` and the resting tilt, the energy
/// method gives the margin. The simulation starts with the lowest pad at the terrain surface,
/// and ends when the lander tips, when it rests on both pads (speeds below 1 mm/s and 1 mrad/s
/// for 0.2 s), or after `model.duration`. Inputs out of their bounds are an error naming them.
pub fn settle(
    geom: &Geometry,
    gravity: f64,
    contact: &FirstContact,
    model: &ContactModel,
) -> Result<Outcome, ConfigError> {
    geom.check()?;
    if !(gravity.is_finite() && gravity > 0.0) {
        return Err(argument("moon.mu / moon.radius^2", gravity, "must be finite and > 0"));
    }
    contact.check()?;
    model.check()?;
    let slope = contact.slope_deg.to_radians();
    let (tipped, tilt) = simulate(geom, gravity, contact, model);
    let margin = tip_margin(geom, gravity, slope, contact.v_tangential, contact.v_normal);
    Ok(Outcome { tipped, resting_tilt_deg: tilt.to_degrees(), tip_margin: margin })
}

/// The lowest speed along the terrain, m/s, at which the contact simulation finds the lander
/// tipping from `contact` (its `v_tangential` sets only the sense: downhill when >= 0):
/// bisection in `iterations` halvings between 0 and `limit` (<= 10 m/s). 0 when it tips at rest;
/// `None` when it stays up at `limit`. The outcome need not be monotonic in the speed (docs/terrain.md):
/// the bisection finds one speed where it changes.
pub fn critical_contact_speed(
    geom: &Geometry,
    gravity: f64,
    contact: &FirstContact,
    model: &ContactModel,
    limit: f64,
    iterations: u32,
) -> Result<Option<f64>, ConfigError> {
    let sense = if contact.v_tangential >= 0.0 { 1.0 } else { -1.0 };
    let tips = |u: f64| -> Result<bool, ConfigError> {
        Ok(settle(geom, gravity, &FirstContact { v_tangential: sense * u, ..*contact }, model)?.tipped)
    };
    if !tips(limit)? {
        return Ok(None);
    }
    if tips(0.0)? {
        return Ok(Some(0.0));
    }
    let (mut lo, mut hi) = (0.0, limit);
    for _ in 0..iterations.min(60) {
        let mid = 0.5 * (lo + hi);
        if tips(mid)? { hi = mid } else { lo = mid }
    }
    Ok(Some(0.5 * (lo + hi)))
}

/// The rigid body in the terrain frame: centre of mass (x, z), body angle phi (counter-clockwise
/// from the terrain normal) and their rates.
#[derive(Debug, Clone, Copy)]
struct Body {
    x: f64,
    z: f64,
    phi: f64,
    vx: f64,
    vz: f64,
    omega: f64,
}

impl Body {
    /// Offset of pad `side` (+1 downhill, -1 uphill) from the centre of mass in the terrain frame.
    fn pad(&self, geom: &Geometry, side: f64) -> (f64, f64) {
        let (s, c) = libm::sincos(self.phi);
        let (px, pz) = (side * geom.pad_offset, -geom.cm_height);
        (c * px - s * pz, s * px + c * pz)
    }
}

/// The contact simulation: (tipped, tilt from the local vertical, rad, positive downhill).
fn simulate(geom: &Geometry, gravity: f64, td: &FirstContact, model: &ContactModel) -> (bool, f64) {
    let slope = td.slope_deg.to_radians();
    let two_pi = 2.0 * std::f64::consts::PI;
    let stiffness = (two_pi * model.pad_frequency_hz).powi(2);
    let leg_stiffness = (two_pi * model.leg_frequency_hz).powi(2);
    let damping = 2.0 * model.damping_ratio * two_pi * model.leg_frequency_hz;
    let preload = model.leg_preload * gravity;
    let preload_depth = preload / stiffness;
    // Per unit mass: stiff up to the preload, the leg's stroke beyond.
    let spring = |depth: f64| {
        if depth < preload_depth {
            stiffness * depth
        } else {
            preload + leg_stiffness * (depth - preload_depth)
        }
    };
    let (sin_t, cos_t) = libm::sincos(slope);
    let weight = (gravity * sin_t, -gravity * cos_t);
    let leading = if td.v_tangential >= 0.0 { 1.0 } else { -1.0 };
    let friction = |side: f64| {
        if td.pad_catches && side == leading { model.catch_friction } else { model.slip_friction }
    };
    let jm = geom.inertia_per_mass;
    let mut b = Body {
        x: 0.0,
        z: 0.0,
        phi: -(td.tilt_deg - td.slope_deg).to_radians(),
        vx: td.v_tangential,
        vz: -td.v_normal,
        omega: -td.rate_deg_s.to_radians(),
    };
    // The lowest pad at the surface.
    b.z = -b.pad(geom, 1.0).1.min(b.pad(geom, -1.0).1);
    let tilt = |b: &Body| slope - b.phi;
    let dt = model.step;
    let steps = (model.duration / dt).ceil() as u64;
    let quiet_steps = (0.2 / dt).ceil() as u64;
    let mut quiet = 0;
    for _ in 0..steps {
        let (mut fx, mut fz, mut torque) = (weight.0, weight.1, 0.0);
        let mut contacts = 0;
        for side in [1.0, -1.0] {
            let (rx, rz) = b.pad(geom, side);
            let depth = -(b.z + rz);
            if depth <= 0.0 {
                continue;
            }
            contacts += 1;
            let (pvx, pvz) = (b.vx - b.omega * rz, b.vz + b.omega * rx);
            let normal = (spring(depth) - damping * pvz).max(0.0);
            // Regularised Coulomb friction, implicit in the pad's speed: a viscous law of
            // coefficient mu N / slip_speed, stepped so that it cannot reverse the pad's slip in one
            // step (the pad's effective mass along the terrain: 1 / (1 + rz^2 / (J/m))), capped
            // at mu N.
            let limit = friction(side) * normal;
            let viscous = limit / model.slip_speed;
            let mass_t = 1.0 / (1.0 + rz * rz / jm);
            let ft = (-viscous * pvx / (1.0 + viscous * dt / mass_t)).clamp(-limit, limit);
            fx += ft;
            fz += normal;
            torque += rx * normal - rz * ft;
        }
        b.vx += fx * dt;
        b.vz += fz * dt;
        b.omega += torque / jm * dt;
        b.x += b.vx * dt;
        b.z += b.vz * dt;
        b.phi += b.omega * dt;
        if tipping(geom, &b, cos_t, sin_t) {
            return (true, tilt(&b));
        }
        let still = b.vx.hypot(b.vz) < 1e-3 && b.omega.abs() < 1e-3;
        quiet = if contacts == 2 && still { quiet + 1 } else { 0 };
        if quiet >= quiet_steps {
            break;
        }
    }
    (false, tilt(&b))
}

/// Whether the centre of mass is beyond a pad, along the horizontal, with the rotation carrying
/// it further (or not turning back): past that, gravity's torque about the pad only adds to the
/// tip.
fn tipping(geom: &Geometry, b: &Body, cos_t: f64, sin_t: f64) -> bool {
    let horizontal = |(rx, rz): (f64, f64)| rx * cos_t + rz * sin_t;
    let beyond_downhill = horizontal(b.pad(geom, 1.0)) < 0.0;
    let beyond_uphill = horizontal(b.pad(geom, -1.0)) > 0.0;
    (beyond_downhill && b.omega <= 0.0) || (beyond_uphill && b.omega >= 0.0)
}

fn argument(name: &'static str, value: f64, bound: &'static str) -> ConfigError {
    ConfigError::Argument { name, value: value.to_string(), bound: bound.into() }
}
