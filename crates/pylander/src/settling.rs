//! Does it stay up? The settling of the lander after its first pad contact on a slope
//! (docs/model.md §14, docs/terrain.md).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use lander_sim::model::settling::{self, FirstContact};

use crate::config::Config;
use crate::errors::PyLResult;

/// The settling of the configuration's vehicle after its first pad contact on a slope of
/// ``slope_deg`` (in [0, 60)): ``v_tangential`` along the terrain (m/s, > 0 downhill),
/// ``v_normal`` into it (m/s, >= 0), ``tilt_deg`` from the local vertical (0 upright,
/// ``slope_deg`` aligned with the terrain; positive leaning downhill), ``rate_deg_s`` (positive
/// turning downhill), ``pad_catches`` whether the leading pad catches on something (friction 5)
/// or slips (0.6). A dict: ``tipped`` (bool, by the planar contact simulation),
/// ``resting_tilt_deg`` (the tilt from the local vertical at rest, or where the tip was found)
/// and ``tip_margin`` (the energy method's ratio of the kinetic energy after a plastic catch to
/// the barrier; below 1 stays up; infinite on a slope beyond the static tip angle). An input out
/// of its bound raises ``ValueError`` naming it.
#[pyfunction]
#[pyo3(
    signature = (config = None, *, slope_deg, v_tangential, v_normal, tilt_deg = 0.0, rate_deg_s = 0.0, pad_catches = true),
    text_signature = "(config=None, *, slope_deg, v_tangential, v_normal, tilt_deg=0.0, rate_deg_s=0.0, pad_catches=True)"
)]
#[allow(clippy::too_many_arguments)]
pub fn touchdown_outcome<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    slope_deg: f64,
    v_tangential: f64,
    v_normal: f64,
    tilt_deg: f64,
    rate_deg_s: f64,
    pad_catches: bool,
) -> PyLResult<Bound<'py, PyDict>> {
    let cfg = Config::resolve(config)?;
    let contact = FirstContact { slope_deg, v_tangential, v_normal, tilt_deg, rate_deg_s, pad_catches };
    let outcome = py.detach(|| settling::touchdown_outcome(&cfg, &contact))?;
    let d = PyDict::new(py);
    d.set_item("tipped", outcome.tipped)?;
    d.set_item("resting_tilt_deg", outcome.resting_tilt_deg)?;
    d.set_item("tip_margin", outcome.tip_margin)?;
    Ok(d)
}

/// Registers the functions of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(touchdown_outcome, m)?)?;
    Ok(())
}
