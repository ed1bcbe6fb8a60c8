//! Values of deterministic runs pinned to those of this build, in `tests/data/pinned/<name>.json`
//! (a JSON object of name -> number, shortest round-trip decimals). `LANDER_BLESS=1 cargo test
//! -p lander-sim --test <test>` rewrites the files from the values computed.
//!
//! A flight is a pure function of its configuration and start (libm for every transcendental
//! function, no fused multiply-add): the same bits on any IEEE-754 machine. The tolerance, 1e-9
//! of each quantity's unit (or of the value, when larger), only absorbs a last-digit difference
//! of another compiler's libm, while any change of behaviour moves a pinned value by 1e-5 or
//! more (one PWM pulse more or less).

use std::collections::BTreeMap;
use std::path::PathBuf;

/// The relative (and, below one unit, absolute) tolerance of a pinned value.
pub const TOLERANCE: f64 = 1e-9;

/// The pinned values of one file: `check` each quantity, then `finish`.
pub struct Pinned {
    name: String,
    path: PathBuf,
    bless: bool,
    want: BTreeMap<String, f64>,
    got: BTreeMap<String, f64>,
    mismatches: Vec<String>,
}

impl Pinned {
    /// Opens `tests/data/pinned/<name>.json` (missing only when blessing).
    pub fn open(name: &str) -> Self {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/pinned")
            .join(format!("{name}.json"));
        let bless = std::env::var("LANDER_BLESS").is_ok_and(|v| v == "1");
        let want = match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
            Err(_) if bless => BTreeMap::new(),
            Err(e) => panic!("{}: {e} (create it with LANDER_BLESS=1)", path.display()),
        };
        Pinned { name: name.to_string(), path, bless, want, got: BTreeMap::new(), mismatches: Vec::new() }
    }

    /// Compares `got` with the value pinned under `key`.
    pub fn check(&mut self, key: &str, got: f64) {
        assert!(self.got.insert(key.to_string(), got).is_none(), "{key} checked twice");
        match self.want.get(key) {
            Some(&want) if (got - want).abs() <= TOLERANCE * want.abs().max(1.0) => {}
            Some(&want) => self.mismatches.push(format!("{key}: {got:?} (pinned {want:?})")),
            None => self.mismatches.push(format!("{key}: {got:?} (not pinned)")),
        }
    }

    /// Writes the file when blessing; otherwise fails naming every mismatch and every pinned
    /// value that was not checked.
    pub fn finish(self) {
        if self.bless {
            let text = serde_json::to_string_pretty(&self.got).expect("numbers serialise") + "\n";
            std::fs::write(&self.path, text).unwrap_or_else(|e| panic!("{}: {e}", self.path.display()));
            return;
        }
        let mut problems = self.mismatches;
        problems.extend(
            self.want
                .keys()
                .filter(|k| !self.got.contains_key(*k))
                .map(|k| format!("{k}: pinned, not checked")),
        );
        assert!(
            problems.is_empty(),
            "tests/data/pinned/{}.json:\n  {}\nafter an intended change of behaviour, regenerate and commit it: \
             LANDER_BLESS=1 cargo test -p lander-sim --test <this test>",
            self.name,
            problems.join("\n  ")
        );
    }
}
