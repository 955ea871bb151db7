//! `[integration]` and `[relax]`: the time step and skin, and when a settling bed is at rest.

use super::{Checks, ConfigError, POSITIVE};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Integration {
    /// The time step is t_c / steps_per_contact, t_c the contact time of two grains of the
    /// smallest size (1.771 us for the paper's 160 um grains).
    pub steps_per_contact: f64,
    /// Verlet skin as a fraction of the smallest diameter.
    pub skin_fraction: f64,
}

impl Default for Integration {
    fn default() -> Self {
        Integration {
            steps_per_contact: 20.0,
            skin_fraction: 0.25,
        }
    }
}

impl Integration {
    /// steps_per_contact >= 5; skin_fraction in (0, 2].
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "integration");
        c.number(
            "steps_per_contact",
            self.steps_per_contact,
            self.steps_per_contact >= 5.0,
            "must be >= 5 (the contact must be resolved by several steps)",
        )?;
        c.number(
            "skin_fraction",
            self.skin_fraction,
            self.skin_fraction > 0.0 && self.skin_fraction <= 2.0,
            "must be in (0, 2]",
        )
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Relax {
    /// The bed is at rest when every grain is slower than this (m/s) ...
    pub max_speed: f64,
    /// ... and every grain touches another grain or the floor ...
    pub require_contact: bool,
    /// ... and the floor carries the bed's weight: |sum of floor forces / weight - 1| below this.
    pub max_force_imbalance: f64,
    /// The criterion is checked every this many steps.
    pub check_every: u64,
    /// Give up after this much physical time (s).
    pub max_time: f64,
}

impl Default for Relax {
    fn default() -> Self {
        Relax {
            max_speed: 1e-5,
            require_contact: true,
            max_force_imbalance: 1e-4,
            check_every: 1000,
            max_time: 1.0,
        }
    }
}

impl Relax {
    /// max_speed, max_time, max_force_imbalance > 0; check_every >= 1.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "relax");
        c.number("max_speed", self.max_speed, self.max_speed > 0.0, POSITIVE)?;
        c.number("max_time", self.max_time, self.max_time > 0.0, POSITIVE)?;
        c.number(
            "max_force_imbalance",
            self.max_force_imbalance,
            self.max_force_imbalance > 0.0,
            POSITIVE,
        )?;
        if self.check_every == 0 {
            return Err(c.invalid("check_every", "0", "must be >= 1 (steps)"));
        }
        Ok(())
    }
}
