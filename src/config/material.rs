//! `[material]`: the grains' density and gravity.

use super::{Checks, ConfigError, NON_NEGATIVE, POSITIVE};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Grain density rho_p (kg/m^3).
    pub density: f64,
    /// Gravitational acceleration g (m/s^2), along -z.
    pub gravity: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            density: 2500.0,
            gravity: 9.81,
        }
    }
}

impl Material {
    /// density > 0, gravity >= 0.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "material");
        c.number("density", self.density, self.density > 0.0, POSITIVE)?;
        c.number("gravity", self.gravity, self.gravity >= 0.0, NON_NEGATIVE)
    }
}
