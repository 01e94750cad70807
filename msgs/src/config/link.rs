//! `[link]`: the off-board Zenoh link's security (README "Telecommands").
//! Paths are relative to the mission file; "" = not given.

use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Link {
    /// PEM of the certificate authority both ends' certificates come from
    /// (a `tls/` endpoint needs it, with `cert` and `key`).
    pub ca_cert: String,
    /// This process's certificate (PEM), signed by `ca_cert`.
    pub cert: String,
    /// Its private key (PEM). Never commit one.
    pub key: String,
    /// Allow plain TCP on a non-loopback address (anyone who reaches the
    /// port reads the telemetry) and telecommands over plain TCP. Default
    /// false: refused with an error.
    pub allow_insecure: bool,
}

impl Link {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        let given = [&self.ca_cert, &self.cert, &self.key].iter().filter(|p| !p.is_empty()).count();
        if given != 0 && given != 3 {
            return Err(c.bad("link", "ca_cert, cert and key go together (all three or none)".into()));
        }
        Ok(())
    }

    /// All three TLS files are named.
    pub fn has_tls(&self) -> bool {
        !self.ca_cert.is_empty() && !self.cert.is_empty() && !self.key.is_empty()
    }
}
