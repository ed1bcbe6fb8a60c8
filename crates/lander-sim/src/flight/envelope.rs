//! The soft-touchdown envelope (model §5): the bounds every pad and the centre of mass must meet.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::config::Config;
use crate::flight::touchdown::Touchdown;

/// The bounds of the envelope, each named by the `runs.csv` column of the value it bounds:
/// the centre of mass's `v_r` and `v_t_rel`, each pad's (`pad1_v_r` ... `pad4_v_t_rel`), the
/// `tilt_deg` and the `rate_deg_s` at touchdown.
pub const BOUNDS: [&str; 12] = [
    "v_r",
    "v_t_rel",
    "pad1_v_r",
    "pad1_v_t_rel",
    "pad2_v_r",
    "pad2_v_t_rel",
    "pad3_v_r",
    "pad3_v_t_rel",
    "pad4_v_r",
    "pad4_v_t_rel",
    "tilt_deg",
    "rate_deg_s",
];

/// The envelope bounds a touchdown missed: one bit per entry of [`BOUNDS`] (empty for a soft
/// touchdown, or a run that did not touch down). Its serde form is the list of their names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EnvelopeMisses(u16);

impl EnvelopeMisses {
    /// No bound missed.
    pub const NONE: EnvelopeMisses = EnvelopeMisses(0);

    fn insert(&mut self, bound: usize) {
        self.0 |= 1 << bound;
    }

    /// Whether no bound was missed.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The names of the missed bounds, in the order of [`BOUNDS`].
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        BOUNDS.iter().enumerate().filter(move |(i, _)| self.0 & (1 << i) != 0).map(|(_, n)| *n)
    }

    /// The names joined by `;` (the `missed_bounds` cell of `runs.csv`; empty when none).
    pub fn joined(self) -> String {
        self.names().collect::<Vec<_>>().join(";")
    }
}

impl Serialize for EnvelopeMisses {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.names())
    }
}

impl<'de> Deserialize<'de> for EnvelopeMisses {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let names = Vec::<String>::deserialize(d)?;
        let mut m = EnvelopeMisses::NONE;
        for n in names {
            let i = BOUNDS.iter().position(|b| *b == n).ok_or_else(|| {
                serde::de::Error::custom(format!("`{n}` is not an envelope bound ({})", BOUNDS.join(", ")))
            })?;
            m.insert(i);
        }
        Ok(m)
    }
}

/// Checks a touchdown against the soft envelope; the error lists every violated bound, in
/// words and as [`EnvelopeMisses`].
pub fn check_envelope(cfg: &Config, td: &Touchdown) -> Result<(), (String, EnvelopeMisses)> {
    let e = &cfg.envelope;
    let mut bad = Vec::new();
    let mut misses = EnvelopeMisses::NONE;
    let mut velocity = |who: &str, first: usize, v_r: f64, v_t_rel: f64| {
        if !(e.v_r_min..=e.v_r_max).contains(&v_r) {
            bad.push(format!("{who}v_r = {v_r:.4} m/s outside [{}, {}]", e.v_r_min, e.v_r_max));
            misses.insert(first);
        }
        if v_t_rel.abs() > e.v_t_rel_max {
            bad.push(format!("{who}|v_t_rel| = {:.4} m/s > {}", v_t_rel.abs(), e.v_t_rel_max));
            misses.insert(first + 1);
        }
    };
    velocity("", 0, td.v_r, td.v_t_rel);
    for (i, p) in td.pads.iter().enumerate() {
        velocity(&format!("pad {} ", i + 1), 2 + 2 * i, p.v_r, p.v_t_rel);
    }
    if td.tilt_deg.abs() > e.tilt_max_deg {
        bad.push(format!("|tilt| = {:.3} deg > {}", td.tilt_deg.abs(), e.tilt_max_deg));
        misses.insert(10);
    }
    if td.rate_deg_s.abs() > e.rate_max_deg_s {
        bad.push(format!("|rate| = {:.3} deg/s > {}", td.rate_deg_s.abs(), e.rate_max_deg_s));
        misses.insert(11);
    }
    if bad.is_empty() { Ok(()) } else { Err((bad.join(", "), misses)) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::touchdown::PadVelocity;

    fn soft() -> Touchdown {
        let pad = PadVelocity { v_r: -0.6, v_t_rel: 0.0 };
        Touchdown {
            time_of_flight_s: 378.0,
            v_r: -0.6,
            v_t_rel: 0.0,
            tilt_deg: 0.0,
            rate_deg_s: 0.0,
            propellant_kg: 500.0,
            pads: [pad; 4],
        }
    }

    #[test]
    fn every_missed_bound_is_named_by_its_column() {
        let cfg = Config::default();
        assert_eq!(check_envelope(&cfg, &soft()), Ok(()));
        let e = &cfg.envelope;
        let mut td = soft();
        td.pads[1].v_r = e.v_r_min - 0.006;
        td.rate_deg_s = -(e.rate_max_deg_s + 0.5);
        let (why, misses) = check_envelope(&cfg, &td).unwrap_err();
        assert_eq!(misses.names().collect::<Vec<_>>(), ["pad2_v_r", "rate_deg_s"], "{why}");
        assert_eq!(misses.joined(), "pad2_v_r;rate_deg_s");
        let mut td = soft();
        td.v_r = e.v_r_min - 0.3;
        td.v_t_rel = e.v_t_rel_max + 0.1;
        td.tilt_deg = e.tilt_max_deg + 1.0;
        let (_, misses) = check_envelope(&cfg, &td).unwrap_err();
        assert_eq!(misses.joined(), "v_r;v_t_rel;tilt_deg");
        let json = serde_json::to_string(&misses).unwrap();
        assert_eq!(json, r#"["v_r","v_t_rel","tilt_deg"]"#);
        assert_eq!(serde_json::from_str::<EnvelopeMisses>(&json).unwrap(), misses);
        assert!(serde_json::from_str::<EnvelopeMisses>(r#"["speed"]"#).is_err());
        assert!(EnvelopeMisses::NONE.is_empty() && EnvelopeMisses::NONE.joined().is_empty());
    }
}
