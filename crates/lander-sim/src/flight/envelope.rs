//! The soft-touchdown envelope (model §5): the bounds every pad and the centre of mass must meet.

use crate::config::Config;
use crate::flight::record::Touchdown;

/// Checks a touchdown against the soft envelope; the error lists every violated bound.
pub fn check_envelope(cfg: &Config, td: &Touchdown) -> Result<(), String> {
    let e = &cfg.envelope;
    let mut bad = Vec::new();
    let mut velocity = |who: &str, v_r: f64, v_t_rel: f64| {
        if !(e.v_r_min..=e.v_r_max).contains(&v_r) {
            bad.push(format!("{who}v_r = {v_r:.4} m/s outside [{}, {}]", e.v_r_min, e.v_r_max));
        }
        if v_t_rel.abs() > e.v_t_rel_max {
            bad.push(format!("{who}|v_t_rel| = {:.4} m/s > {}", v_t_rel.abs(), e.v_t_rel_max));
        }
    };
    velocity("", td.v_r, td.v_t_rel);
    for (i, p) in td.pads.iter().enumerate() {
        velocity(&format!("pad {} ", i + 1), p.v_r, p.v_t_rel);
    }
    if td.tilt_deg.abs() > e.tilt_max_deg {
        bad.push(format!("|tilt| = {:.3} deg > {}", td.tilt_deg.abs(), e.tilt_max_deg));
    }
    if td.rate_deg_s.abs() > e.rate_max_deg_s {
        bad.push(format!("|rate| = {:.3} deg/s > {}", td.rate_deg_s.abs(), e.rate_max_deg_s));
    }
    if bad.is_empty() { Ok(()) } else { Err(bad.join(", ")) }
}
