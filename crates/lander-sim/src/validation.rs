//! A configuration fit to fly: its fields within their bounds ([`crate::config`]) and what
//! needs the model to check, a landing site the nominal start reaches
//! ([`crate::model::site::unreachable_site`]); and the TOML loaders, which return only such a
//! configuration.

use std::path::Path;

use crate::config::Config;
use crate::config::messages::tidy;
use crate::error::ConfigError;
use crate::model::site::unreachable_site;

impl Config {
    /// Checks every value for physical sense, and a landing site against the nominal start's
    /// reach; the error lists each offending field with its bound.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut errors = self.field_errors();
        if errors.is_empty()
            && let Some(why) = unreachable_site(self)
        {
            errors.push(why);
        }
        if errors.is_empty() { Ok(()) } else { Err(ConfigError::Invalid(tidy(errors))) }
    }

    /// Validates the configuration with its error sigmas and delays multiplied by
    /// `error_scale` (finite, >= 0): the scaled delays must stay below phase_b.dt.
    pub fn validate_scaled(&self, error_scale: f64) -> Result<(), ConfigError> {
        self.validate()?;
        if !(error_scale.is_finite() && error_scale >= 0.0) {
            return Err(ConfigError::Argument {
                name: "error_scale",
                value: error_scale.to_string(),
                bound: "must be finite and >= 0".into(),
            });
        }
        let errors = self.delay_errors(error_scale);
        if errors.is_empty() { Ok(()) } else { Err(ConfigError::Invalid(tidy(errors))) }
    }

    /// Parses a TOML document; absent fields take the default values. The result is validated.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml_str_over(&Config::default(), text)
    }

    /// Parses a TOML document over `base`: fields the document gives replace the base's, the
    /// others keep the base's values (with `base` = [`Config::default`] this is
    /// [`Config::from_toml_str`]). The result is validated.
    pub fn from_toml_str_over(base: &Config, text: &str) -> Result<Self, ConfigError> {
        let cfg = Config::parse_toml_over(base, text)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Loads and validates a TOML file over `base` (see [`Config::from_toml_str_over`]).
    pub fn from_toml_file_over(base: &Config, path: &Path) -> Result<Self, ConfigError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ConfigError::Io(format!("{}: {e}", path.display())))?;
        Self::from_toml_str_over(base, &text).map_err(|e| match e {
            ConfigError::Parse(m) => ConfigError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Loads and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ConfigError> {
        Self::from_toml_file_over(&Config::default(), path)
    }
}

#[cfg(test)]
mod tests;
