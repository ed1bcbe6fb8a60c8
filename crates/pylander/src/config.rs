//! `pylander.Config`: the simulator configuration (lander_sim::Config) with one attribute per
//! section (`cfg.vehicle.thrust`), each field readable and settable; every change is validated
//! at once and an invalid value raises `ValueError` naming the field.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{extract_field, to_py};
use crate::errors::{Error, PyLResult};

/// The whole configuration of a simulation or campaign (every parameter of docs/model.md).
///
/// ``Config()`` and ``Config.paper()`` give the paper's scenario. Sections are attributes
/// (``cfg.vehicle``, ``cfg.phase_a``, ...) whose fields can be read and set; every change is
/// validated immediately and an invalid value raises ``ValueError`` naming the field (e.g.
/// ``vehicle.mass``), leaving the configuration unchanged. Use :meth:`update` to change several
/// interdependent fields at once. Angles are in degrees here (fields ending in ``_deg`` or
/// ``_deg_s``), everything else in SI units.
#[pyclass(module = "pylander._pylander", name = "Config", eq)]
#[derive(Clone, PartialEq)]
pub struct Config {
    pub(crate) inner: lander_sim::Config,
}

impl Config {
    /// Applies `edit` to a copy, validates it and keeps it only when valid.
    fn modify(&mut self, edit: impl FnOnce(&mut lander_sim::Config)) -> PyLResult<()> {
        let mut new = self.inner.clone();
        edit(&mut new);
        new.validate()?;
        self.inner = new;
        Ok(())
    }

    fn merge_dict(cfg: &mut lander_sim::Config, d: &Bound<'_, PyAny>) -> PyLResult<()> {
        let d = d
            .cast::<PyDict>()
            .map_err(|_| Error::Type("a configuration dict must map section names to dicts".into()))?;
        for (key, value) in d.iter() {
            let section: String = key
                .extract()
                .map_err(|_| Error::Type(format!("configuration keys must be str, not {key}")))?;
            if !SECTIONS.contains(&section.as_str()) {
                return Err(Error::argument(
                    section.clone(),
                    format!("unknown configuration section; expected one of {}", SECTIONS.join(", ")),
                ));
            }
            let fields = value
                .cast::<PyDict>()
                .map_err(|_| Error::Type(format!("configuration section `{section}` must be a dict")))?;
            for (field, v) in fields.iter() {
                let field: String = field.extract().map_err(|_| {
                    Error::Type(format!("keys of section `{section}` must be str, not {field}"))
                })?;
                set_named(cfg, &section, &field, &v)?;
            }
        }
        Ok(())
    }

    /// A configuration from a dict (partial: the rest from the paper), validated.
    pub fn from_py_dict(d: &Bound<'_, PyAny>) -> PyLResult<Self> {
        let mut cfg = lander_sim::Config::paper();
        Self::merge_dict(&mut cfg, d)?;
        cfg.validate()?;
        Ok(Config { inner: cfg })
    }

    /// Accepts a `Config`, a (partial) dict, a path to a TOML file, or `None` (the paper's).
    pub fn resolve(obj: Option<&Bound<'_, PyAny>>) -> PyLResult<lander_sim::Config> {
        let Some(obj) = obj.filter(|o| !o.is_none()) else {
            return Ok(lander_sim::Config::paper());
        };
        if let Ok(c) = obj.cast::<Config>() {
            return Ok(c.borrow().inner.clone());
        }
        if obj.is_instance_of::<PyDict>() {
            return Ok(Self::from_py_dict(obj)?.inner);
        }
        if let Ok(path) = obj.extract::<PathBuf>() {
            return Ok(lander_sim::Config::from_toml_file(&path)?);
        }
        Err(Error::Type(format!(
            "config must be a pylander.Config, a dict, a path to a TOML file or None, not {}",
            obj.get_type().name()?
        )))
    }

    fn json(&self) -> String {
        serde_json::to_string(&self.inner).expect("a Config always serialises to JSON")
    }
}

#[pymethods]
impl Config {
    /// The paper's scenario (same as :meth:`paper`).
    #[new]
    fn new() -> Self {
        Config { inner: lander_sim::Config::paper() }
    }

    /// The paper's scenario: Peregrine-like lander from a 15 x 100 km orbit (paper Sect. 6).
    #[staticmethod]
    fn paper() -> Self {
        Self::new()
    }

    /// Loads and validates a TOML file; absent fields take the paper's values, unknown keys
    /// raise ``ValueError``.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyLResult<Self> {
        Ok(Config { inner: lander_sim::Config::from_toml_file(&path)? })
    }

    /// Parses and validates a TOML document (partial documents take the rest from the paper).
    #[staticmethod]
    fn from_toml_string(text: &str) -> PyLResult<Self> {
        Ok(Config { inner: lander_sim::Config::from_toml_str(text)? })
    }

    /// A validated configuration from a nested dict ``{section: {field: value}}``, as
    /// :meth:`to_dict` gives; absent sections and fields take the paper's values, unknown keys
    /// raise ``ValueError``, values of the wrong type ``TypeError``.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyLResult<Self> {
        Self::from_py_dict(d)
    }

    /// Parses the JSON of :meth:`to_json` (validated; absent fields take the paper's values).
    #[staticmethod]
    fn from_json(text: &str) -> PyLResult<Self> {
        let inner: lander_sim::Config =
            serde_json::from_str(text).map_err(|e| lander_sim::ConfigError::Parse(e.to_string()))?;
        inner.validate()?;
        Ok(Config { inner })
    }

    /// The whole configuration as a nested dict ``{section: {field: value}}``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner)
    }

    /// The whole configuration as a TOML document (readable by :meth:`from_toml` and the CLI's
    /// ``--config``).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The whole configuration as compact JSON (exact round trip through :meth:`from_json`).
    fn to_json(&self) -> String {
        self.json()
    }

    /// Sets several fields at once from a nested dict (as :meth:`from_dict`), validating the
    /// result as a whole: on error nothing changes.
    fn update(&mut self, d: &Bound<'_, PyAny>) -> PyLResult<()> {
        let mut new = self.inner.clone();
        Self::merge_dict(&mut new, d)?;
        new.validate()?;
        self.inner = new;
        Ok(())
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let ctor = py.get_type::<Config>().getattr("from_json")?;
        Ok((ctor, PyTuple::new(py, [self.json()])?))
    }

    /// Nominal periselenium speed from vis-viva, m/s.
    fn periselenium_speed(&self) -> f64 {
        self.inner.periselenium_speed()
    }

    /// The fields that differ from the paper's scenario, as ``"section.field=value"``.
    fn __repr__(&self) -> String {
        let paper = serde_json::to_value(lander_sim::Config::paper()).expect("serialisable");
        let ours = serde_json::to_value(&self.inner).expect("serialisable");
        let mut diffs = Vec::new();
        if let (Some(p), Some(o)) = (paper.as_object(), ours.as_object()) {
            for (section, fields) in o {
                if let (Some(fields), Some(pf)) =
                    (fields.as_object(), p.get(section).and_then(|v| v.as_object()))
                {
                    for (k, v) in fields {
                        if pf.get(k) != Some(v) {
                            diffs.push(format!("{section}.{k}={v}"));
                        }
                    }
                }
            }
        }
        if diffs.is_empty() {
            "Config.paper()".into()
        } else {
            format!("Config(paper with {})", diffs.join(", "))
        }
    }

    /// Moon constants.
    #[getter]
    fn moon(slf: &Bound<'_, Self>) -> MoonSection {
        MoonSection { parent: slf.clone().unbind() }
    }
    /// Vehicle, main engine and side jets.
    #[getter]
    fn vehicle(slf: &Bound<'_, Self>) -> VehicleSection {
        VehicleSection { parent: slf.clone().unbind() }
    }
    /// Initial orbit and nominal attitude at periselenium.
    #[getter]
    fn orbit(slf: &Bound<'_, Self>) -> OrbitSection {
        OrbitSection { parent: slf.clone().unbind() }
    }
    /// Phase (a) guidance.
    #[getter]
    fn phase_a(slf: &Bound<'_, Self>) -> PhaseASection {
        PhaseASection { parent: slf.clone().unbind() }
    }
    /// Phase (b) guidance.
    #[getter]
    fn phase_b(slf: &Bound<'_, Self>) -> PhaseBSection {
        PhaseBSection { parent: slf.clone().unbind() }
    }
    /// Adaptive attitude control.
    #[getter]
    fn control(slf: &Bound<'_, Self>) -> ControlSection {
        ControlSection { parent: slf.clone().unbind() }
    }
    /// Pulse-width modulation of the side jets.
    #[getter]
    fn pwm(slf: &Bound<'_, Self>) -> PwmSection {
        PwmSection { parent: slf.clone().unbind() }
    }
    /// Monte Carlo dispersions (1-sigma).
    #[getter]
    fn dispersions(slf: &Bound<'_, Self>) -> DispersionsSection {
        DispersionsSection { parent: slf.clone().unbind() }
    }
    /// Soft-touchdown envelope.
    #[getter]
    fn envelope(slf: &Bound<'_, Self>) -> EnvelopeSection {
        EnvelopeSection { parent: slf.clone().unbind() }
    }
    /// Integrator and run limits.
    #[getter]
    fn integrator(slf: &Bound<'_, Self>) -> IntegratorSection {
        IntegratorSection { parent: slf.clone().unbind() }
    }
}

macro_rules! sections {
    ($( $section:ident : $cls:ident = $pyname:literal, $sdoc:literal {
        $( $field:ident / $setter:ident : $ty:ty = $fdoc:literal ),* $(,)?
    } )*) => {
        /// Names of the configuration sections, in order.
        pub const SECTIONS: &[&str] = &[$(stringify!($section)),*];

        $(
            #[doc = $sdoc]
            ///
            /// A view of one section of its :class:`Config`: setting a field changes the
            /// configuration it came from (validated at once).
            #[pyclass(frozen, module = "pylander._pylander", name = $pyname)]
            pub struct $cls {
                parent: Py<Config>,
            }

            #[pymethods]
            impl $cls {
                $(
                    #[doc = $fdoc]
                    #[getter]
                    fn $field(&self, py: Python<'_>) -> $ty {
                        self.parent.borrow(py).inner.$section.$field
                    }

                    #[setter]
                    fn $setter(&self, py: Python<'_>, value: Bound<'_, PyAny>) -> PyLResult<()> {
                        let v = extract_field(&value, concat!(stringify!($section), ".", stringify!($field)))?;
                        self.parent.borrow_mut(py).modify(|c| c.$section.$field = v)
                    }
                )*

                /// This section as a dict ``{field: value}``.
                fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    to_py(py, &self.parent.borrow(py).inner.$section)
                }

                fn __repr__(&self, py: Python<'_>) -> String {
                    let c = self.parent.borrow(py);
                    let s = &c.inner.$section;
                    let fields: Vec<String> = vec![$(format!("{}={:?}", stringify!($field), s.$field)),*];
                    format!("{}({})", $pyname, fields.join(", "))
                }
            }
        )*
    };
}

sections! {
    moon: MoonSection = "MoonSection", "Moon constants (model §1)." {
        mu / set_mu: f64 = "Gravitational parameter mu, m^3/s^2.",
        radius / set_radius: f64 = "Equatorial radius R_M, m.",
        j2 / set_j2: f64 = "Oblateness J2 (0 switches the J2 term off).",
        rotation_rate / set_rotation_rate: f64 = "Rotation rate omega_M, rad/s.",
    }
    vehicle: VehicleSection = "VehicleSection", "Vehicle, main engine and side jets (model §2)." {
        mass / set_mass: f64 = "Initial mass m0, kg.",
        dry_mass / set_dry_mass: f64 = "Dry mass, kg: a run whose mass falls to it has exhausted its propellant.",
        inertia_zz / set_inertia_zz: f64 = "Initial moment of inertia about z_b, I_zz,0, kg m^2.",
        diameter / set_diameter: f64 = "Cylinder diameter D, m (lever of the side-jet couple).",
        cm_height / set_cm_height: f64 = "Height of the centre of mass above the pads, m.",
        pad_offset / set_pad_offset: f64 = "Half-distance of the in-plane pads 3 and 4 from the axis, m.",
        thrust / set_thrust: f64 = "Main-engine thrust T, N.",
        main_exhaust_velocity / set_main_exhaust_velocity: f64 = "Main-engine exhaust velocity c_M, m/s.",
        jet_thrust / set_jet_thrust: f64 = "Thrust of one side jet at t = 0, N.",
        jet_blowdown_time / set_jet_blowdown_time: f64 = "Blow-down time constant of the side jets, s.",
        jet_exhaust_velocity / set_jet_exhaust_velocity: f64 = "Side-jet exhaust velocity c_SJ, m/s.",
    }
    orbit: OrbitSection = "OrbitSection", "Initial orbit and nominal attitude at periselenium." {
        periselenium_altitude / set_periselenium_altitude: f64 = "Periselenium altitude, m.",
        aposelenium_altitude / set_aposelenium_altitude: f64 = "Aposelenium altitude, m.",
        psi0_deg / set_psi0_deg: f64 = "Nominal initial attitude psi_0, deg (-90: against the velocity).",
        rate0_deg_s / set_rate0_deg_s: f64 = "Nominal initial rate, deg/s.",
    }
    phase_a: PhaseASection = "PhaseASection", "Phase (a) flat guidance (model §3.1)." {
        hover_altitude / set_hover_altitude: f64 = "Altitude of the hover point that ends phase (a), m.",
        dt / set_dt: f64 = "Guidance sampling interval dt_a, s.",
        theta0_guess_deg / set_theta0_guess_deg: f64 = "theta_0 of the first guess (Eq. 19), deg.",
        thetaf_guess_deg / set_thetaf_guess_deg: f64 = "theta_f of the first guess (Eq. 19), deg.",
        tolerance / set_tolerance: f64 = "Newton tolerance on the max-abs residual, m and m/s.",
        max_iterations / set_max_iterations: u32 = "Newton iteration limit.",
    }
    phase_b: PhaseBSection = "PhaseBSection", "Phase (b) bang-off-bang guidance (model §3.2)." {
        dt / set_dt: f64 = "Guidance sampling interval dt_b, s.",
        v_r_threshold / set_v_r_threshold: f64 = "v_r,th, m/s (negative).",
        r11_attitude / set_r11_attitude: f64 = "R11 below which attitude has priority.",
        r11_vertical / set_r11_vertical: f64 = "R11 above which the body counts as vertical.",
        v_t_rel_tolerance / set_v_t_rel_tolerance: f64 = "|v_t,R| tolerance, m/s.",
        rate_gate_deg_s / set_rate_gate_deg_s: f64 = "Rate gate of step 5(a), deg/s; negative switches it off.",
        surface_relative_eta / set_surface_relative_eta: bool = "eta_M with the surface-relative velocity (True) or the inertial one.",
        pad_lever / set_pad_lever: f64 = "Pad margin of step 6, m: the lower threshold becomes v_r,th + pad_lever |psi'| (0: the paper's rule).",
        v_r_guard / set_v_r_guard: f64 = "Guard band of step 6, m/s, raising the lower threshold (0: the paper's rule).",
        terminal_jet_horizon / set_terminal_jet_horizon: f64 = "No torque pulse in an interval whose sample predicts touchdown within this time, s (0: the paper's rule).",
    }
    control: ControlSection = "ControlSection", "Adaptive attitude control (model §4)." {
        damping / set_damping: f64 = "Damping ratio zeta of the error dynamics.",
        natural_frequency / set_natural_frequency: f64 = "Natural frequency omega_n, 1/s.",
        gamma / set_gamma: f64 = "Adaptation gain gamma.",
        inertia_estimate_factor / set_inertia_estimate_factor: f64 = "Initial J_z estimate as a fraction of I_zz,0.",
        inertia_rate_estimate / set_inertia_rate_estimate: f64 = "Initial J_z' estimate, kg m^2/s.",
        freeze_adaptation_when_saturated / set_freeze_adaptation_when_saturated: bool = "Anti-windup: skip the adaptation in cycles whose torque command saturates the jets (False: the paper's law).",
    }
    pwm: PwmSection = "PwmSection", "Pulse-width modulation (model §5)." {
        duty_cycle / set_duty_cycle: f64 = "Duty cycle DC (also the control period), s.",
        min_on_time / set_min_on_time: f64 = "Minimum on-time t_on,min, s.",
    }
    dispersions: DispersionsSection = "DispersionsSection", "Monte Carlo dispersions, 1-sigma, zero mean (model §7)." {
        r0_sigma / set_r0_sigma: f64 = "Initial radius, m.",
        v0_sigma / set_v0_sigma: f64 = "Magnitude of the initial velocity error, m/s.",
        psi0_sigma_deg / set_psi0_sigma_deg: f64 = "Initial attitude, deg.",
        rate0_sigma_deg_s / set_rate0_sigma_deg_s: f64 = "Initial rate, deg/s.",
    }
    envelope: EnvelopeSection = "EnvelopeSection", "Soft-touchdown envelope (every pad included)." {
        v_r_min / set_v_r_min: f64 = "Lowest radial velocity, m/s.",
        v_r_max / set_v_r_max: f64 = "Highest radial velocity, m/s.",
        v_t_rel_max / set_v_t_rel_max: f64 = "Largest |v_t,R|, m/s.",
        tilt_max_deg / set_tilt_max_deg: f64 = "Largest tilt from vertical, deg.",
        rate_max_deg_s / set_rate_max_deg_s: f64 = "Largest |psi'|, deg/s.",
    }
    integrator: IntegratorSection = "IntegratorSection", "Integrator and run limits (model §6)." {
        max_step / set_max_step: f64 = "Largest RK4 step between events, s.",
        time_limit / set_time_limit: f64 = "A run that has not touched down by then fails, s.",
        touchdown_tolerance / set_touchdown_tolerance: f64 = "Touchdown root-finding tolerance on the altitude, m.",
    }
}

fn toml_kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::Float(_) => "float",
        toml::Value::Integer(_) => "int",
        toml::Value::Boolean(_) => "bool",
        toml::Value::String(_) => "str",
        _ => "table",
    }
}

/// Sets `section.field` of `cfg` from a Python value, generically through serde (so every field
/// lander_sim::Config has is reachable): unknown keys are a `ValueError`, a value of the wrong
/// type a `TypeError`, both naming the field. Not validated here.
fn set_named(
    cfg: &mut lander_sim::Config,
    section: &str,
    field: &str,
    value: &Bound<'_, PyAny>,
) -> PyLResult<()> {
    let name = format!("{section}.{field}");
    let mut root = toml::Value::try_from(&*cfg).expect("a Config always serialises to TOML");
    let table = root
        .get_mut(section)
        .and_then(toml::Value::as_table_mut)
        .ok_or_else(|| Error::argument(section, "unknown configuration section"))?;
    let Some(current) = table.get(field) else {
        let known: Vec<&str> = table.keys().map(String::as_str).collect();
        return Err(Error::argument(
            name,
            format!("unknown configuration key; section `{section}` has {}", known.join(", ")),
        ));
    };
    let type_error = || {
        Error::Type(format!(
            "`{name}` must be a {}, not {}",
            toml_kind(current),
            value.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    };
    let new = match current {
        toml::Value::Boolean(_) => toml::Value::Boolean(extract_field::<bool>(value, &name)?),
        toml::Value::Float(_) => toml::Value::Float(extract_field::<f64>(value, &name)?),
        toml::Value::Integer(_) => {
            if value.is_instance_of::<pyo3::types::PyBool>() || !value.is_instance_of::<pyo3::types::PyInt>()
            {
                return Err(type_error());
            }
            let i: i64 =
                value.extract().map_err(|_| Error::argument(&name, format!("{value} is out of range")))?;
            toml::Value::Integer(i)
        }
        toml::Value::String(_) => toml::Value::String(value.extract().map_err(|_| type_error())?),
        _ => return Err(type_error()),
    };
    table.insert(field.to_string(), new);
    *cfg = root.try_into().map_err(|e: toml::de::Error| Error::argument(&name, e.message().to_string()))?;
    Ok(())
}

/// Registers the classes of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Config>()?;
    m.add_class::<MoonSection>()?;
    m.add_class::<VehicleSection>()?;
    m.add_class::<OrbitSection>()?;
    m.add_class::<PhaseASection>()?;
    m.add_class::<PhaseBSection>()?;
    m.add_class::<ControlSection>()?;
    m.add_class::<PwmSection>()?;
    m.add_class::<DispersionsSection>()?;
    m.add_class::<EnvelopeSection>()?;
    m.add_class::<IntegratorSection>()?;
    Ok(())
}
