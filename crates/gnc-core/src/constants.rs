//! Physical constants (model §1) and the paper's vehicle (model §2): the one place in the
//! workspace where these numbers are written. Configurations take their defaults from here.

/// The Moon (model §1).
pub mod moon {
    /// Gravitational parameter mu, m^3/s^2.
    pub const MU: f64 = 4.902800066e12;
    /// Equatorial radius R_M, m.
    pub const RADIUS: f64 = 1_737_400.0;
    /// Oblateness J2.
    pub const J2: f64 = 2.0330e-4;
    /// Rotation rate omega_M, rad/s.
    pub const ROTATION_RATE: f64 = 2.6617e-6;
}

/// The paper's Peregrine-like vehicle (model §2).
pub mod vehicle {
    /// Initial mass m0, kg.
    pub const MASS: f64 = 1283.0;
    /// Initial moment of inertia about z_b, I_zz,0, kg m^2.
    pub const INERTIA_ZZ: f64 = 819.0;
    /// Cylinder diameter D, m (the lever of the side-jet couple).
    pub const DIAMETER: f64 = 2.0;
    /// Height of the centre of mass above the pads, m.
    pub const CM_HEIGHT: f64 = 0.95;
    /// Distance of the in-plane pads 3 and 4 from the axis, m.
    pub const PAD_OFFSET: f64 = 1.0;
    /// Main-engine thrust T, N.
    pub const THRUST: f64 = 4730.0;
    /// Main-engine effective exhaust velocity c_M, m/s.
    pub const MAIN_EXHAUST_VELOCITY: f64 = 3000.0;
    /// Thrust of one side jet at t = 0, N.
    pub const JET_THRUST: f64 = 200.0;
    /// Blow-down time constant of the side jets, s.
    pub const JET_BLOWDOWN_TIME: f64 = 7027.0;
    /// Side-jet effective exhaust velocity c_SJ, m/s.
    pub const JET_EXHAUST_VELOCITY: f64 = 2158.0;
}

/// The paper's scenario (model §3).
pub mod scenario {
    /// Altitude of the hover point that ends phase (a), H_int, m.
    pub const HOVER_ALTITUDE: f64 = 50.0;
}
