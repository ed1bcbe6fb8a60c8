//! `manifest.json`: what a campaign directory's runs are a function of, sealed with its
//! checksum, and what differs between two manifests (a `--resume` against its directory).

use std::fs;
use std::io;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::campaign::montecarlo::BLOCK;
use crate::config::Config;
use crate::output::dir_error::DirError;
use crate::output::fs::{path_error, write_atomically};
use crate::output::integrity::Damage;
use crate::output::runs_file::RunsFormat;
use crate::output::sealed::{Sealed, Unsealed};
use crate::output::table::RUN_COLUMNS;

/// The manifest's file name.
pub const MANIFEST_FILE: &str = "manifest.json";

/// The version of the directory layout (`manifest_version`).
pub const MANIFEST_VERSION: u32 = 2;

fn unit_scale() -> f64 {
    1.0
}

/// `manifest.json`: everything a campaign directory's runs are a function of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_VERSION`].
    pub manifest_version: u32,
    /// The lander-sim version that wrote the directory.
    pub lander_sim_version: String,
    /// Campaign seed.
    pub seed: u64,
    /// Number of runs.
    pub runs: u64,
    /// Dispersion scale factor.
    pub dispersion_scale: f64,
    /// Error-model scale factor (model §11; 1: the configured errors).
    #[serde(default = "unit_scale")]
    pub error_scale: f64,
    /// Runs file format.
    pub format: RunsFormat,
    /// Runs per block (per checkpoint, and per file of runs.parquet).
    pub block_runs: u64,
    /// The runs file's columns (`RUN_COLUMNS`).
    pub columns: Vec<String>,
    /// The configuration (its serde form, as `Config::to_json`).
    pub config: serde_json::Value,
}

impl Manifest {
    /// The manifest of a new campaign, in blocks of [`BLOCK`] runs.
    pub fn new(cfg: &Config, seed: u64, runs: u64, dispersion_scale: f64, format: RunsFormat) -> Self {
        Self::with_blocks(cfg, seed, runs, dispersion_scale, format, BLOCK)
    }

    /// The manifest of a new campaign in blocks of `block_runs` runs (a distributed campaign's
    /// chunks).
    pub fn with_blocks(
        cfg: &Config,
        seed: u64,
        runs: u64,
        dispersion_scale: f64,
        format: RunsFormat,
        block_runs: u64,
    ) -> Self {
        Manifest {
            manifest_version: MANIFEST_VERSION,
            lander_sim_version: env!("CARGO_PKG_VERSION").to_string(),
            seed,
            runs,
            dispersion_scale,
            error_scale: 1.0,
            format,
            block_runs,
            columns: RUN_COLUMNS.iter().map(|c| c.name.to_string()).collect(),
            config: config_value(cfg),
        }
    }

    /// What differs between this manifest (the directory's) and `other` (the campaign asked
    /// for), one "what: DIR's value vs asked value" line each; empty when they agree. The block
    /// size is the directory's and not compared.
    pub fn differences(&self, other: &Manifest) -> Vec<String> {
        let mut out = Vec::new();
        let mut cmp = |what: &str, a: String, b: String| {
            if a != b {
                out.push(format!("{what}: {a} in the directory, {b} asked"));
            }
        };
        cmp("manifest_version", self.manifest_version.to_string(), other.manifest_version.to_string());
        cmp("lander_sim_version", self.lander_sim_version.clone(), other.lander_sim_version.clone());
        cmp("seed", self.seed.to_string(), other.seed.to_string());
        cmp("runs", self.runs.to_string(), other.runs.to_string());
        cmp(
            "dispersion_scale",
            format!("{:?}", self.dispersion_scale),
            format!("{:?}", other.dispersion_scale),
        );
        cmp("error_scale", format!("{:?}", self.error_scale), format!("{:?}", other.error_scale));
        cmp("format", self.format.name().into(), other.format.name().into());
        cmp("columns", self.columns.join(","), other.columns.join(","));
        let mut paths = Vec::new();
        json_differences("config", &self.config, &other.config, &mut paths);
        out.extend(paths.into_iter().map(|(p, a, b)| format!("{p}: {a} in the directory, {b} asked")));
        out
    }

    /// Writes `dir/manifest.json` atomically (and `dir`), sealed with its checksum
    /// ([`crate::output::sealed`]); returns the checksum.
    pub fn write(&self, dir: &Path) -> io::Result<u32> {
        fs::create_dir_all(dir).map_err(path_error(dir))?;
        let sealed = Sealed::of(self)?;
        write_atomically(&dir.join(MANIFEST_FILE), &sealed.to_bytes(true))?;
        Ok(sealed.crc32c())
    }

    /// Reads `dir/manifest.json` ([`Manifest::read_checked`] without the checksum).
    pub fn read(dir: &Path) -> Result<Manifest, DirError> {
        Self::read_checked(dir).map(|(m, _)| m)
    }

    /// Reads `dir/manifest.json` and its checksum: [`Damage`] naming it when it is missing, has
    /// no checksum or another one than its content's, or does not hold a manifest whose
    /// configuration deserialises and validates under its error scale.
    pub fn read_checked(dir: &Path) -> Result<(Manifest, u32), DirError> {
        let path = dir.join(MANIFEST_FILE);
        let Some(sealed) = Unsealed::read(&path, "a manifest")? else {
            return Err(Damage::new(&path, "missing: the directory holds no campaign").into());
        };
        let manifest: Manifest = sealed.parse(&path, "a manifest")?;
        manifest.configuration().map_err(|e| Damage::new(&path, e))?;
        Ok((manifest, sealed.crc32c))
    }

    /// The configuration the manifest records, validated under its error scale; the message
    /// names the bad field.
    pub fn configuration(&self) -> Result<Config, String> {
        let cfg: Config = serde_json::from_value(self.config.clone())
            .map_err(|e| format!("its config is not a configuration: {e}"))?;
        cfg.validate_scaled(self.error_scale).map_err(|e| format!("its config: {e}"))?;
        Ok(cfg)
    }
}

/// The configuration's serde form, as parsed back from its JSON text (so that it compares equal
/// to a manifest read from disk).
fn config_value(cfg: &Config) -> serde_json::Value {
    let text = serde_json::to_string(cfg).expect("a Config always serialises");
    serde_json::from_str(&text).expect("JSON text parses")
}

fn json_differences(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    out: &mut Vec<(String, String, String)>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = format!("{path}.{k}");
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => json_differences(&p, u, v, out),
                    (u, v) => out.push((p, show(u), show(v))),
                }
            }
        }
        _ if a != b => out.push((path.to_string(), a.to_string(), b.to_string())),
        _ => {}
    }
}

fn show(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "absent".to_string(), ToString::to_string)
}
